//! From a spec to a plan: sweeps expand into stage instances in dependency order, every
//! parameter block is checked by its kind, references and cycles are checked. Nothing runs and
//! nothing is written here.
//!
//! A stage has the sweep axes that set its own parameters (`stages.<it>.params...`), the
//! `seed` axis, and every axis of the inputs it maps over. A fan-in input (a summary over a sweep) takes every upstream instance
//! that agrees with it on the axes they share.

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

use crate::error::SpecError;
use crate::kinds::Kinds;
use crate::resources::Request;
use crate::spec::{check_override_path, set_path, Spec, SpecFile};

/// One stage instance of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Unique id: the stage name, plus its axis values, e.g. `eval[pursuers=2,seed=1]`.
    pub id: String,
    /// Stage name in the spec.
    pub stage: String,
    /// Kind name.
    pub kind: String,
    /// Axis path -> value for the axes this instance has.
    pub assignment: BTreeMap<String, Value>,
    /// Parameters resolved by the kind (what enters the key).
    pub params: Value,
    /// Seed.
    pub seed: u64,
    /// Input name -> indices of the upstream instances in [`Plan::instances`].
    pub inputs: BTreeMap<String, Vec<usize>>,
    /// What it asks a cluster scheduler for (not part of its key).
    pub resources: Request,
}

impl Instance {
    /// Its sweep assignment as its id labels it: (axis, value) pairs in the id's order.
    pub fn axes(&self) -> Vec<(String, String)> {
        labels(&self.stage, &self.assignment)
    }
}

fn labels(stage: &str, assignment: &BTreeMap<String, Value>) -> Vec<(String, String)> {
    assignment.iter().map(|(k, v)| (axis_label(stage, k), value_label(v))).collect()
}

/// The expanded, checked plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Experiment name.
    pub name: String,
    /// Profile applied, if any.
    pub profile: Option<String>,
    /// Instances in dependency order: every input comes before its user.
    pub instances: Vec<Instance>,
}

fn axis_label(stage: &str, path: &str) -> String {
    let own = format!("stages.{stage}.params.");
    path.strip_prefix(&own).map(str::to_string).unwrap_or_else(|| path.rsplit('.').next().unwrap_or(path).to_string())
}

fn value_label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Expand and check `file` with `profile` against the known kinds.
pub fn plan(file: &SpecFile, profile: Option<&str>, kinds: &Kinds) -> Result<Plan, SpecError> {
    let spec: Spec = file.with_profile(profile)?;
    check_stages(file, &spec, kinds)?;
    let order = topo_order(file, &spec)?;
    check_sweeps(file, &spec)?;
    let mut axes_of: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    let mut instances: Vec<Instance> = Vec::new();
    let mut index_of: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for name in &order {
        let st = &spec.stages[name.as_str()];
        let kind = kinds.get(&st.kind).expect("checked above");
        let own_prefix = format!("stages.{name}.params.");
        let request = spec.resources.for_stage(&kind.resources(), &st.kind, name).request().map_err(|(field, m)| {
            let mut e = file.error(&spec.resources.origin(name, &st.kind, field), m);
            if let Some(p) = profile {
                e.message = format!("{} (with profile {p})", e.message);
            }
            e
        })?;
        let mut axes: BTreeSet<String> =
            spec.sweeps.keys().filter(|p| *p == "seed" || p.starts_with(&own_prefix)).cloned().collect();
        for (input, ups) in &st.inputs {
            let fan_in = kind.inputs().iter().any(|i| i.name == input && i.all);
            if !fan_in {
                for upstream in ups.stages() {
                    axes.extend(axes_of[upstream].iter().cloned());
                }
            }
        }
        let combos = combinations(&spec.sweeps, &axes);
        if combos.len() > 100_000 {
            return Err(
                file.error("sweeps", format!("stage '{name}' would have {} instances (limit 100000)", combos.len()))
            );
        }
        let mut mine = Vec::new();
        for assignment in combos {
            let mut params = st.params.clone();
            let mut seed = spec.seed;
            for (path, v) in &assignment {
                if let Some(rest) = path.strip_prefix(&own_prefix) {
                    set_path(&mut params, rest, v.clone()).map_err(|m| file.error(&format!("sweeps.{path}"), m))?;
                } else if path == "seed" {
                    seed = v.as_u64().expect("checked above");
                }
            }
            let resolved = kind.resolve(&params).map_err(|e| resolve_error(file, name, &assignment, e))?;
            for need in kind.required_inputs(&resolved) {
                if !st.inputs.contains_key(need) {
                    return Err(
                        file.error(&format!("stages.{name}.inputs"), format!("these params need input '{need}'"))
                    );
                }
            }
            let mut inputs = BTreeMap::new();
            for (input, names) in &st.inputs {
                let fan_in = kind.inputs().iter().any(|i| i.name == input && i.all);
                let ups: Vec<usize> = names
                    .stages()
                    .into_iter()
                    .flat_map(|upstream| index_of[upstream].iter().copied())
                    .filter(|&u| {
                        instances[u].assignment.iter().all(|(k, v)| assignment.get(k).is_none_or(|mine| mine == v))
                    })
                    .collect();
                debug_assert!(fan_in || ups.len() == 1, "a mapped input matches exactly one instance");
                inputs.insert(input.clone(), ups);
            }
            let id = if assignment.is_empty() {
                name.clone()
            } else {
                let labels: Vec<String> = labels(name, &assignment).iter().map(|(k, v)| format!("{k}={v}")).collect();
                format!("{name}[{}]", labels.join(","))
            };
            mine.push(instances.len());
            instances.push(Instance {
                id,
                stage: name.clone(),
                kind: st.kind.clone(),
                assignment,
                params: resolved,
                seed,
                inputs,
                resources: request.clone(),
            });
        }
        axes_of.insert(name.as_str(), axes);
        index_of.insert(name.as_str(), mine);
    }
    Ok(Plan { name: spec.name.clone(), profile: profile.map(str::to_string), instances })
}

/// Every stage's kind exists, its inputs are the kind's and name existing stages (one each unless
/// the input is a fan-in), the inputs the kind needs are there, and `resources:` names known
/// kinds and stages.
fn check_stages(file: &SpecFile, spec: &Spec, kinds: &Kinds) -> Result<(), SpecError> {
    for (name, st) in &spec.stages {
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(file.error(&format!("stages.{name}"), "stage names use letters, digits, '-' or '_'"));
        }
        let Some(kind) = kinds.get(&st.kind) else {
            return Err(file.error(
                &format!("stages.{name}.kind"),
                format!("unknown kind '{}' (known: {})", st.kind, kinds.names().join(", ")),
            ));
        };
        for (input, ups) in &st.inputs {
            if !kind.inputs().iter().any(|i| i.name == input) {
                let known: Vec<&str> = kind.inputs().iter().map(|i| i.name).collect();
                return Err(file.error(
                    &format!("stages.{name}.inputs.{input}"),
                    format!(
                        "kind '{}' has no input '{input}' (its inputs: {})",
                        st.kind,
                        if known.is_empty() { "none".into() } else { known.join(", ") }
                    ),
                ));
            }
            let fan_in = kind.inputs().iter().any(|i| i.name == input && i.all);
            let names = ups.stages();
            if names.is_empty() || (!fan_in && names.len() != 1) {
                return Err(file.error(
                    &format!("stages.{name}.inputs.{input}"),
                    format!(
                        "expected {}, found {} stage names",
                        if fan_in { "one or more" } else { "exactly one" },
                        names.len()
                    ),
                ));
            }
            for upstream in names {
                if !spec.stages.contains_key(upstream) {
                    let known: Vec<&str> = spec.stages.keys().map(String::as_str).collect();
                    return Err(file.error(
                        &format!("stages.{name}.inputs.{input}"),
                        format!("no stage named '{upstream}' (known: {})", known.join(", ")),
                    ));
                }
            }
        }
        for need in kind.inputs().iter().filter(|i| !i.optional) {
            if !st.inputs.contains_key(need.name) {
                return Err(file.error(
                    &format!("stages.{name}.inputs"),
                    format!("kind '{}' needs input '{}'", st.kind, need.name),
                ));
            }
        }
    }
    for k in spec.resources.kinds.keys() {
        if kinds.get(k).is_none() {
            return Err(file.error(
                &format!("resources.kinds.{k}"),
                format!("unknown kind '{k}' (known: {})", kinds.names().join(", ")),
            ));
        }
    }
    for s in spec.resources.stages.keys() {
        if !spec.stages.contains_key(s) {
            let known: Vec<&str> = spec.stages.keys().map(String::as_str).collect();
            return Err(file.error(
                &format!("resources.stages.{s}"),
                format!("no stage named '{s}' (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(())
}

/// Every sweep axis is a path that can be set, on an existing stage, with 1..=10000 values
/// (non-negative integers for `seed`).
fn check_sweeps(file: &SpecFile, spec: &Spec) -> Result<(), SpecError> {
    for (path, values) in &spec.sweeps {
        check_override_path(path).map_err(|m| file.error(&format!("sweeps.{path}"), m))?;
        if path.starts_with("stages.") {
            let stage = path.split('.').nth(1).unwrap_or("");
            if !spec.stages.contains_key(stage) {
                return Err(file.error(&format!("sweeps.{path}"), format!("no stage named '{stage}'")));
            }
            // A stage `like` this one would keep one instance with the unswept params.
            if let Some((copy, _)) = spec.stages.iter().find(|(_, s)| s.like.as_deref() == Some(stage)) {
                return Err(file.error(
                    &format!("sweeps.{path}"),
                    format!("stage '{copy}' is like '{stage}' and would not follow this sweep; sweep 'seed', or write '{copy}' out"),
                ));
            }
        }
        if values.is_empty() || values.len() > 10_000 {
            return Err(
                file.error(&format!("sweeps.{path}"), format!("expected 1..=10000 values, found {}", values.len()))
            );
        }
        if path == "seed" && values.iter().any(|v| v.as_u64().is_none()) {
            return Err(file.error("sweeps.seed", "expected non-negative integers"));
        }
    }
    Ok(())
}

/// Every assignment of a value to each of `axes` (the product of their sweeps, in axis order).
fn combinations(sweeps: &BTreeMap<String, Vec<Value>>, axes: &BTreeSet<String>) -> Vec<BTreeMap<String, Value>> {
    let mut combos: Vec<BTreeMap<String, Value>> = vec![BTreeMap::new()];
    for a in axes {
        let mut next = Vec::new();
        for c in &combos {
            for v in &sweeps[a] {
                let mut c = c.clone();
                c.insert(a.clone(), v.clone());
                next.push(c);
            }
        }
        combos = next;
    }
    combos
}

/// A kind's refusal of an instance's params as a spec error: the key path below the stage, and
/// the sweep assignment that made the params, if any.
fn resolve_error(
    file: &SpecFile,
    name: &str,
    assignment: &BTreeMap<String, Value>,
    e: crate::stage::ParamError,
) -> SpecError {
    let path =
        if e.path.is_empty() { format!("stages.{name}.params") } else { format!("stages.{name}.params.{}", e.path) };
    let mut err = file.error(&path, e.message.clone());
    err.path = path;
    if !assignment.is_empty() {
        let labels: Vec<String> =
            assignment.iter().map(|(k, v)| format!("{}={}", axis_label(name, k), value_label(v))).collect();
        err.message = format!("{} (with {})", err.message, labels.join(", "));
    }
    err
}

fn upstreams(st: &crate::spec::StageSpec) -> BTreeSet<&str> {
    st.inputs.values().flat_map(|u| u.stages()).collect()
}

/// Stages in dependency order (Kahn's algorithm, ties by name); a cycle is an error that
/// names it.
fn topo_order(file: &SpecFile, spec: &Spec) -> Result<Vec<String>, SpecError> {
    let mut indeg: BTreeMap<&str, usize> = spec.stages.keys().map(|k| (k.as_str(), 0)).collect();
    for (name, st) in &spec.stages {
        *indeg.get_mut(name.as_str()).expect("own stage") = upstreams(st).len();
    }
    let mut ready: BTreeSet<&str> = indeg.iter().filter(|(_, d)| **d == 0).map(|(k, _)| *k).collect();
    let mut order = Vec::new();
    while let Some(n) = ready.pop_first() {
        order.push(n.to_string());
        for (m, st) in &spec.stages {
            if upstreams(st).contains(n) {
                let d = indeg.get_mut(m.as_str()).expect("known stage");
                *d -= 1;
                if *d == 0 {
                    ready.insert(m.as_str());
                }
            }
        }
    }
    if order.len() < spec.stages.len() {
        // Walk back along inputs from a stage left over until a stage repeats.
        let left: BTreeSet<&str> = indeg.iter().filter(|(_, d)| **d > 0).map(|(k, _)| *k).collect();
        let mut path = vec![*left.iter().next().expect("a stage is left")];
        loop {
            let cur = *path.last().expect("non-empty");
            let next = upstreams(&spec.stages[cur]).into_iter().find(|u| left.contains(u)).expect("in a cycle");
            if let Some(pos) = path.iter().position(|p| *p == next) {
                let mut cycle: Vec<&str> = path[pos..].to_vec();
                cycle.reverse();
                cycle.push(cycle[0]);
                return Err(
                    file.error(&format!("stages.{}.inputs", path[pos]), format!("cycle: {}", cycle.join(" -> ")))
                );
            }
            path.push(next);
        }
    }
    Ok(order)
}
