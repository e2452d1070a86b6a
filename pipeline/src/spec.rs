//! Experiment specs in YAML: name, seed, stages (name -> kind, params, inputs; the scenario is
//! the params of a `scenario` stage like any other), sweeps (a grid over parameter paths,
//! `seed` included) and profiles (named sets of overrides). Parsing checks the structure with
//! serde (unknown keys and wrong types come with line and column); [`crate::plan`] checks the
//! rest before anything runs.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::SpecError;
use crate::resources::ResourceSpec;

/// A whole spec as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Name of the experiment (letters, digits, `-`, `_`).
    pub name: String,
    /// Base seed of every stage.
    #[serde(default)]
    pub seed: u64,
    /// Stages by name.
    pub stages: BTreeMap<String, StageSpec>,
    /// Grid axes: a parameter path and its values. Paths are `seed` or
    /// `stages.<stage>.params.<...>`.
    #[serde(default)]
    pub sweeps: BTreeMap<String, Vec<Value>>,
    /// Named sets of overrides (path -> value), applied with `--profile`.
    #[serde(default)]
    pub profiles: BTreeMap<String, BTreeMap<String, Value>>,
    /// What each stage asks a cluster scheduler for (never part of a key); see
    /// [`crate::resources`].
    #[serde(default, skip_serializing_if = "ResourceSpec::is_empty")]
    pub resources: ResourceSpec,
    /// Where `mmots run` runs the instances unless `--executor` says: `local` (the default)
    /// or `slurm`. Never part of a key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executor: Option<ExecutorChoice>,
}

/// An executor a spec can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExecutorChoice {
    /// Threads on this machine.
    Local,
    /// One Slurm batch job per instance.
    Slurm,
}

/// One stage as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// Kind of stage (`scenario`, `rollout`, ...); with `like`, the other stage's, and it may
    /// be left out.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub kind: String,
    /// Another stage this one copies: its kind, inputs and params, as a profile leaves them,
    /// with this stage's `params` merged over them (mappings key by key, any other value
    /// replaced) and its `inputs` replacing theirs by name. So that two stages that must train
    /// the same way are written once (quick.yaml's `train-suboptimal: {like: train, params:
    /// {stop: suboptimal}}`). The other stage may not itself be `like` a third, nor be swept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub like: Option<String>,
    /// Parameters, checked by the kind.
    #[serde(default = "empty_object")]
    pub params: Value,
    /// Inputs by name: the upstream stage's name, or a list of names for a fan-in input.
    #[serde(default)]
    pub inputs: BTreeMap<String, Upstream>,
}

/// The stage or stages an input reads.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Upstream {
    /// One stage.
    One(String),
    /// Several stages (only for fan-in inputs).
    Many(Vec<String>),
}

impl Upstream {
    /// The stage names.
    pub fn stages(&self) -> Vec<&str> {
        match self {
            Upstream::One(s) => vec![s.as_str()],
            Upstream::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

fn empty_object() -> Value {
    Value::Object(Default::default())
}

/// A spec with its file name and text, for error positions.
#[derive(Debug, Clone)]
pub struct SpecFile {
    /// Path as given.
    pub file: String,
    /// The YAML text.
    pub text: String,
    /// The parsed spec.
    pub spec: Spec,
}

impl SpecFile {
    /// Parse `text` read from `file`.
    pub fn parse(file: &str, text: &str) -> Result<Self, SpecError> {
        let spec: Spec = serde_yaml::from_str(text).map_err(|e| {
            // The top-level `scenario` block of earlier specs (refused as an unknown field):
            // say where it went. The text is read a second time on this error path only.
            let top: Option<serde_yaml::Value> = serde_yaml::from_str(text).ok();
            if top.as_ref().and_then(|v| v.get("scenario")).is_some() {
                return SpecError {
                    file: file.into(),
                    line: text.lines().position(|l| l.starts_with("scenario:")).map(|i| i + 1),
                    column: None,
                    path: "scenario".into(),
                    message: "a spec has no top-level scenario block: give it as the params of a stage of kind \
                              `scenario` (`stages: {scenario: {kind: scenario, params: {base: simple, overrides: ...}}}`), \
                              and sweep or override it at `stages.<that stage>.params...`"
                        .into(),
                };
            }
            let loc = e.location();
            // serde_yaml prefixes the path it was at ("stages.x: ..."); keep its message whole.
            SpecError {
                file: file.into(),
                line: loc.as_ref().map(|l| l.line()),
                column: loc.as_ref().map(|l| l.column()),
                path: String::new(),
                message: e.to_string(),
            }
        })?;
        let f = Self { file: file.into(), text: text.into(), spec };
        let ok =
            !f.spec.name.is_empty() && f.spec.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !ok {
            return Err(f.error("name", format!("expected letters, digits, '-' or '_', found '{}'", f.spec.name)));
        }
        Ok(f)
    }

    /// Read and parse a spec file.
    pub fn read(path: &std::path::Path) -> Result<Self, SpecError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError {
            file: file.clone(),
            line: None,
            column: None,
            path: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&file, &text)
    }

    /// An error at key path `path`, with the line where the path's last key is written.
    pub fn error(&self, path: &str, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.clone(),
            line: locate(&self.text, path),
            column: None,
            path: path.into(),
            message: message.into(),
        }
    }

    /// The spec with profile `name` applied, and every stage `like` another resolved into a
    /// stage of its own (kind, inputs, params).
    pub fn with_profile(&self, name: Option<&str>) -> Result<Spec, SpecError> {
        let profiled = self.profiled(name)?;
        self.resolve_likes(profiled)
    }

    /// Every `like` stage with its kind, inputs and params filled in from the stage it names.
    fn resolve_likes(&self, mut spec: Spec) -> Result<Spec, SpecError> {
        let known = || spec.stages.keys().map(String::as_str).collect::<Vec<_>>().join(", ");
        let mut resolved = Vec::new();
        for (name, st) in &spec.stages {
            let Some(of) = &st.like else {
                if st.kind.is_empty() {
                    return Err(self.error(&format!("stages.{name}"), "expected `kind: <kind>` or `like: <stage>`"));
                }
                continue;
            };
            let at = format!("stages.{name}.like");
            let Some(base) = spec.stages.get(of) else {
                return Err(self.error(&at, format!("no stage named '{of}' (known: {})", known())));
            };
            if of == name {
                return Err(self.error(&at, "a stage cannot be like itself"));
            }
            if let Some(third) = &base.like {
                return Err(self.error(&at, format!("stage '{of}' is itself like '{third}': name '{third}'")));
            }
            if !st.kind.is_empty() && st.kind != base.kind {
                return Err(self.error(
                    &format!("stages.{name}.kind"),
                    format!("expected '{}', the kind of '{of}' (or leave it out)", base.kind),
                ));
            }
            if !st.params.is_object() {
                return Err(self.error(&format!("stages.{name}.params"), "expected a mapping"));
            }
            let mut params = base.params.clone();
            merge(&mut params, &st.params);
            let mut inputs = base.inputs.clone();
            inputs.extend(st.inputs.clone());
            resolved
                .push((name.clone(), StageSpec { kind: base.kind.clone(), like: Some(of.clone()), params, inputs }));
        }
        for (name, st) in resolved {
            spec.stages.insert(name, st);
        }
        Ok(spec)
    }

    /// The spec with profile `name`'s overrides set.
    fn profiled(&self, name: Option<&str>) -> Result<Spec, SpecError> {
        let Some(name) = name else { return Ok(self.spec.clone()) };
        let Some(overrides) = self.spec.profiles.get(name) else {
            let known: Vec<&str> = self.spec.profiles.keys().map(String::as_str).collect();
            return Err(SpecError {
                file: self.file.clone(),
                line: None,
                column: None,
                path: "profiles".into(),
                message: format!(
                    "no profile named '{name}' (known: {})",
                    if known.is_empty() { "none".into() } else { known.join(", ") }
                ),
            });
        };
        let mut doc = serde_json::to_value(&self.spec).expect("a spec serialises");
        for (path, value) in overrides {
            // Profiles may also set resources (sweeps may not: they would not change a key).
            let resource = (path.starts_with("resources.") && path.split('.').count() >= 3) || path == "executor";
            if !resource {
                check_override_path(path).map_err(|m| self.error(&format!("profiles.{name}.{path}"), m))?;
            }
            if !self.spec.stages.contains_key(path.split('.').nth(1).unwrap_or("")) && path.starts_with("stages.") {
                return Err(self.error(
                    &format!("profiles.{name}.{path}"),
                    format!("no stage named '{}'", path.split('.').nth(1).unwrap_or("")),
                ));
            }
            set_path(&mut doc, path, value.clone()).map_err(|m| self.error(&format!("profiles.{name}.{path}"), m))?;
        }
        serde_json::from_value(doc)
            .map_err(|e| self.error(&format!("profiles.{name}"), format!("after applying the profile: {e}")))
    }
}

/// `over` merged into `base`: mappings key by key, any other value replaced (a `like`
/// stage's params over the other's, a scenario's overrides over its preset).
pub fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                merge(b.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// Paths that sweeps and profiles may set.
pub(crate) fn check_override_path(path: &str) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    let ok = match parts.as_slice() {
        ["seed"] => true,
        ["stages", _stage, "params", rest @ ..] => !rest.is_empty(),
        _ => false,
    };
    if ok && parts.iter().all(|p| !p.is_empty()) {
        Ok(())
    } else {
        Err(format!(
            "expected 'seed' or 'stages.<stage>.params.<key>...' (profiles also 'resources.<...>'), found '{path}'"
        ))
    }
}

/// Set the value at a dotted path, creating objects below the first segment as needed.
pub fn set_path(doc: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let mut cur = doc;
    let parts: Vec<&str> = path.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        if cur.is_null() {
            *cur = Value::Object(Default::default());
        }
        let Value::Object(map) = cur else {
            return Err(format!("'{}' is not a mapping", parts[..k].join(".")));
        };
        if k + 1 == parts.len() {
            map.insert((*part).to_string(), value);
            return Ok(());
        }
        cur = map.entry((*part).to_string()).or_insert(Value::Null);
    }
    unreachable!("a path has at least one part")
}

/// Best-effort line of a dotted key path in YAML text: each key is looked for below the line
/// of its parent, at a deeper indentation.
pub fn locate(text: &str, path: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let mut from = 0;
    let mut indent: i64 = -1;
    let mut found = None;
    for key in path.split('.') {
        let key = key.split('[').next().unwrap_or(key);
        let mut hit = None;
        for (i, l) in lines.iter().enumerate().skip(from) {
            let t = l.trim_start();
            let ind = (l.len() - t.len()) as i64;
            if i > from && ind <= indent && !t.is_empty() && !t.starts_with('#') && found.is_some() {
                break;
            }
            let t = t.trim_start_matches("- ");
            if ind > indent && (t.starts_with(&format!("{key}:")) || t.starts_with(&format!("\"{key}\":"))) {
                hit = Some((i, ind));
                break;
            }
        }
        match hit {
            Some((i, ind)) => {
                found = Some(i + 1);
                from = i + 1;
                indent = ind;
            }
            None => break,
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = "name: t\nseed: 3\nstages:\n  a:\n    kind: k\n    params:\n      n: 2\n  b:\n    kind: k\n    inputs:\n      x: a\nprofiles:\n  quick:\n    stages.a.params.n: 1\n";

    #[test]
    fn parses_and_applies_profiles() {
        let f = SpecFile::parse("t.yaml", SPEC).unwrap();
        assert_eq!(f.spec.seed, 3);
        assert_eq!(f.spec.stages["b"].inputs["x"].stages(), ["a"]);
        let q = f.with_profile(Some("quick")).unwrap();
        assert_eq!(q.stages["a"].params["n"], 1);
        let e = f.with_profile(Some("paper")).unwrap_err().to_string();
        assert!(e.contains("no profile named 'paper' (known: quick)"), "{e}");
    }

    #[test]
    fn unknown_keys_have_a_position() {
        let e = SpecFile::parse("t.yaml", "name: t\nstages:\n  a:\n    kind: k\n    parms: {}\n").unwrap_err();
        assert_eq!(e.line, Some(5));
        assert!(e.to_string().starts_with("t.yaml:5:"), "{e}");
        assert!(e.message.contains("unknown field `parms`"), "{e}");
    }

    #[test]
    fn a_top_level_scenario_block_says_where_the_scenario_went() {
        // The line is the top-level key's, not that of a stage named `scenario` above it.
        let text = "name: t\nstages:\n  scenario:\n    kind: k\nscenario: {base: simple}\n";
        let e = SpecFile::parse("t.yaml", text).unwrap_err();
        assert_eq!((e.line, e.path.as_str()), (Some(5), "scenario"));
        assert!(e.message.contains("params of a stage of kind `scenario`"), "{e}");
        // A sweep or a profile over the old block is refused with the paths allowed.
        assert!(check_override_path("scenario.overrides.x").unwrap_err().contains("'stages.<stage>.params"));
    }

    #[test]
    fn locates_nested_keys() {
        assert_eq!(locate(SPEC, "stages.a.params.n"), Some(7));
        assert_eq!(locate(SPEC, "stages.b.inputs.x"), Some(11));
        assert_eq!(locate(SPEC, "seed"), Some(2));
    }

    #[test]
    fn set_path_creates_objects() {
        let mut v = serde_json::json!({"stages": {"a": {"params": {}}}});
        set_path(&mut v, "stages.a.params.x.y", serde_json::json!(1)).unwrap();
        assert_eq!(v["stages"]["a"]["params"]["x"]["y"], 1);
        assert!(set_path(&mut v, "stages.a.params.x.y.z", serde_json::json!(1)).is_err());
    }
}
