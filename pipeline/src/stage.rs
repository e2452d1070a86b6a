//! How stages plug into the pipeline: a [`StageKind`] checks its parameters before anything
//! runs and, given its inputs' files, writes its output files into a fresh folder. The
//! pipeline knows nothing else about what a stage does.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::progress::StageProgress;

/// One named input of a kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputSpec {
    /// Name under `inputs:` in the spec.
    pub name: &'static str,
    /// Whether the stage takes every instance of the upstream stage (a fan-in, e.g. a summary
    /// over a sweep) rather than the one that matches it.
    pub all: bool,
    /// Whether a spec may leave it out.
    pub optional: bool,
}

/// One output file of a kind, as it declares it. Consumers name a file through its
/// declaration (`EVAL_TABLE.name`), and the runner checks a stage's files against its kind's
/// declarations before it ingests them: a file nobody declared, or a required one missing, fails
/// the stage and publishes nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSpec {
    /// File name, or a pattern with one `*` standing for a non-empty part (`expert-*.safetensors`,
    /// one a vehicle).
    pub name: &'static str,
    /// Whether the stage may leave it out (with some params).
    pub optional: bool,
}

impl OutputSpec {
    /// A file every instance writes.
    pub const fn file(name: &'static str) -> Self {
        Self { name, optional: false }
    }

    /// A file some instances write.
    pub const fn optional(name: &'static str) -> Self {
        Self { name, optional: true }
    }

    /// Whether `file` is this output.
    pub fn matches(&self, file: &str) -> bool {
        match self.name.split_once('*') {
            None => self.name == file,
            Some((pre, post)) => file.len() > pre.len() + post.len() && file.starts_with(pre) && file.ends_with(post),
        }
    }
}

/// Check the files a stage of a kind declaring `declared` wrote (none declared: not checked).
pub fn check_outputs<'a>(declared: &[OutputSpec], written: impl IntoIterator<Item = &'a str>) -> Result<(), String> {
    if declared.is_empty() {
        return Ok(());
    }
    let names = || declared.iter().map(|o| o.name).collect::<Vec<_>>().join(", ");
    let written: Vec<&str> = written.into_iter().collect();
    if let Some(f) = written.iter().find(|f| !declared.iter().any(|o| o.matches(f))) {
        return Err(format!("wrote '{f}', which its kind does not declare (it declares: {})", names()));
    }
    if let Some(o) = declared.iter().find(|o| !o.optional && !written.iter().any(|f| o.matches(f))) {
        return Err(format!("did not write '{}', which its kind declares", o.name));
    }
    Ok(())
}

/// What the command line does with a kind's artifacts after a run, besides storing them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Publish {
    /// Nothing (the default).
    #[default]
    Nothing,
    /// Print this output file, a table, after the run.
    Print(&'static str),
    /// Copy every output file to the reports folder (`reports/<spec name>/`), and name this one
    /// as where to start reading.
    Folder {
        /// The entry file.
        entry: &'static str,
    },
}

/// A parameter problem found by a kind; `path` is relative to the stage's `params`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamError {
    /// Key path below `params`, e.g. `episodes` (empty for the whole block).
    pub path: String,
    /// What was expected and what was found.
    pub message: String,
}

impl ParamError {
    /// A problem at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self { path: path.into(), message: message.into() }
    }

    /// From a serde error on the params block (unknown keys, wrong types).
    pub fn from_serde(e: impl std::fmt::Display) -> Self {
        Self { path: String::new(), message: e.to_string() }
    }
}

/// Why a stage failed, as it crosses the boundary from the stage to the runner (and from the
/// worker process to the runner, whole, as JSON): what went wrong and, where the kind knows
/// them, the file it concerns, the 1-based line in it and the key path (e.g.
/// `inputs.model` or `params.target_return`). A plain message converts into one with no
/// location, so `?` on a `Result<_, String>` works inside a stage.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StageError {
    /// The file concerned, when known (a path a user can open).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// 1-based line in `file`, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// Dotted key path, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// What went wrong.
    pub message: String,
    /// The run was cancelled: the stage stopped because it was asked to, not because
    /// something went wrong ([`StageError::cancelled`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub cancelled: bool,
}

impl StageError {
    /// The error of a stage that stopped because the run was cancelled.
    pub fn cancelled() -> Self {
        Self { message: "cancelled".into(), cancelled: true, ..Self::default() }
    }

    /// Whether the stage stopped because the run was cancelled.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled
    }

    /// An error with no location yet.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into(), ..Self::default() }
    }

    /// The same, concerning `file`.
    pub fn in_file(mut self, file: impl std::fmt::Display) -> Self {
        self.file = Some(file.to_string());
        self
    }

    /// The same, at 1-based `line` of its file.
    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    /// The same, at key path `path`.
    pub fn at_path(mut self, path: impl Into<String>) -> Self {
        self.path = Some(path.into());
        self
    }

    /// A JSON file that does not parse or does not fit its type: the file, serde's line, and
    /// its message.
    pub fn json(file: impl std::fmt::Display, e: &serde_json::Error) -> Self {
        let s = Self::new(e.to_string()).in_file(file);
        if e.line() > 0 {
            s.at_line(e.line())
        } else {
            s
        }
    }
}

impl std::fmt::Display for StageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.file, self.line) {
            (Some(file), Some(l)) => write!(f, "{file}:{l}: ")?,
            (Some(file), None) => write!(f, "{file}: ")?,
            _ => {}
        }
        if let Some(p) = &self.path {
            write!(f, "{p}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for StageError {}

impl From<String> for StageError {
    fn from(message: String) -> Self {
        Self::new(message)
    }
}

impl From<ParamError> for StageError {
    /// A parameter problem found at run time: its path below `params`, as a key path.
    fn from(e: ParamError) -> Self {
        let s = Self::new(e.message);
        if e.path.is_empty() {
            s.at_path("params")
        } else {
            s.at_path(format!("params.{}", e.path))
        }
    }
}

impl From<&str> for StageError {
    fn from(message: &str) -> Self {
        Self::new(message)
    }
}

/// A data set that a stage asks the registry to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetOut {
    /// Registry name.
    pub name: String,
    /// Output file names that make up the data set.
    pub files: Vec<String>,
    /// Number of rows.
    pub rows: u64,
    /// Number of episodes.
    pub episodes: u64,
    /// Column names and types.
    pub schema: Value,
    /// Anything else worth recording (scenario, policy, seeds, training reward...).
    pub info: Value,
}

/// What a stage reports besides its files.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StageOutput {
    /// Data sets to register.
    pub datasets: Vec<DatasetOut>,
}

/// One upstream artifact as a stage sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputArtifact {
    /// Instance id of the producer.
    pub instance: String,
    /// The producer's stage name.
    pub stage: String,
    /// The producer's sweep assignment, as its id labels it: (axis, value) pairs in the id's
    /// order, e.g. `[("seed", "1"), ("pursuers", "2")]` for `eval[seed=1,pursuers=2]`.
    pub axes: Vec<(String, String)>,
    /// The producer's stage key (its cache address).
    pub key: String,
    /// Data sets the producer registered, by name.
    pub datasets: Vec<String>,
    /// Its files, by name, as read-only paths in the store.
    pub files: BTreeMap<String, PathBuf>,
}

impl InputArtifact {
    /// Path of file `name`, or an error naming what exists.
    pub fn file(&self, name: &str) -> Result<&Path, StageError> {
        self.files.get(name).map(PathBuf::as_path).ok_or_else(|| {
            StageError::new(format!(
                "input {} has no file '{name}' (has: {})",
                self.instance,
                self.files.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })
    }

    /// Read file `name` as JSON of type `T`; an error names the file (its path in the store and
    /// the instance that wrote it) and the line.
    pub fn read_json<T: serde::de::DeserializeOwned>(&self, name: &str) -> Result<T, StageError> {
        let p = self.file(name)?;
        let text = std::fs::read_to_string(p)
            .map_err(|e| StageError::new(format!("{name} of {}: {e}", self.instance)).in_file(p.display()))?;
        serde_json::from_str(&text).map_err(|e| {
            let mut s = StageError::json(p.display(), &e);
            s.message = format!("{name} of {}: {}", self.instance, s.message);
            s
        })
    }
}

/// Everything a running stage gets.
pub struct StageContext<'a> {
    /// The instance id.
    pub instance: &'a str,
    /// Resolved parameters (as returned by [`StageKind::resolve`]).
    pub params: &'a Value,
    /// The instance's seed.
    pub seed: u64,
    /// Inputs by name; a single artifact unless the input is a fan-in.
    pub inputs: BTreeMap<String, Vec<InputArtifact>>,
    /// Empty folder where the stage writes its output files (flat, no sub-folders).
    pub out_dir: &'a Path,
    /// Progress of this stage.
    pub progress: &'a dyn StageProgress,
    /// Set when the run is interrupted; long stages check it and return early.
    pub cancel: &'a AtomicBool,
    /// A folder of this instance's key, outside the published artifacts and kept when the
    /// stage fails or is killed, where a long stage may keep a checkpoint to go on from when
    /// it is run again (created by the stage if it wants one; removed once the artifact is
    /// published). A checkpoint must never change the bytes of the artifact.
    pub checkpoint: &'a Path,
}

impl StageContext<'_> {
    /// Whether the run was interrupted.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The single artifact of input `name`.
    pub fn input(&self, name: &str) -> Result<&InputArtifact, StageError> {
        let path = format!("inputs.{name}");
        match self.inputs.get(name).map(Vec::as_slice) {
            Some([one]) => Ok(one),
            Some(v) => Err(StageError::new(format!("{} artifacts, expected one", v.len())).at_path(path)),
            None => Err(StageError::new("no such input").at_path(path)),
        }
    }
}

/// A kind of stage. Raise [`StageKind::version`] on every change of behaviour: it is part of
/// every key of that kind, so old artifacts are not reused.
pub trait StageKind: Send + Sync {
    /// Name used as `kind:` in specs.
    fn name(&self) -> &'static str;
    /// Behaviour version of this kind.
    fn version(&self) -> u32;
    /// Identity of the code that computes it, e.g. `mmots-report 0.1.0` (the crate that runs
    /// it and that crate's version): part of every key of this kind, and of no other kind's.
    fn code(&self) -> &'static str;
    /// The inputs it needs.
    fn inputs(&self) -> &'static [InputSpec] {
        &[]
    }
    /// The files it writes; empty: not declared, not checked (the kinds of this project all
    /// declare theirs).
    fn outputs(&self) -> &'static [OutputSpec] {
        &[]
    }
    /// What the command line does with its artifacts after a run. Default: nothing.
    fn publish(&self) -> Publish {
        Publish::Nothing
    }
    /// Inputs these (resolved) params need, optional ones included when the params call for
    /// them; checked before anything runs.
    fn required_inputs(&self, _params: &Value) -> Vec<&'static str> {
        self.inputs().iter().filter(|i| !i.optional).map(|i| i.name).collect()
    }
    /// Check the parameters and return them resolved, with defaults filled in and only what
    /// the stage uses: that value goes into the key.
    fn resolve(&self, params: &Value) -> Result<Value, ParamError>;
    /// Units of work, for progress (episodes, steps...).
    fn work_units(&self, _params: &Value) -> u64 {
        1
    }
    /// Whether the output depends on the upstream instance ids and keys (a report that labels
    /// its figures with them); if so they join the key. Default: no.
    fn reads_input_ids(&self) -> bool {
        false
    }
    /// Whether, with these (resolved) params, its float results depend on the numeric
    /// environment (the kernels a numeric library picks): then the identity of that
    /// environment ([`crate::Kinds::with_numeric`]) joins its key. Default: no.
    fn numeric(&self, _params: &Value) -> bool {
        false
    }
    /// What one instance asks a cluster scheduler for by default (a spec's `resources:`
    /// overrides it). Default: one cpu, 1 GiB, one hour.
    fn resources(&self) -> crate::resources::Resources {
        crate::resources::Resources::default()
    }
    /// Whether an instance with these (resolved) params runs in the worker process that
    /// [`crate::Kinds::with_worker`] names rather than in this one: its code links a library the
    /// planning process must not load. In a process without a worker (the worker itself) every
    /// instance runs here. Default: no.
    fn isolated(&self, _params: &Value) -> bool {
        false
    }
    /// Run: read the inputs, write the outputs into `ctx.out_dir`.
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn artifact(files: &[(&str, &Path)]) -> InputArtifact {
        InputArtifact {
            instance: "train".into(),
            stage: "train".into(),
            axes: vec![],
            key: "k".into(),
            datasets: vec![],
            files: files.iter().map(|(n, p)| (n.to_string(), p.to_path_buf())).collect(),
        }
    }

    #[test]
    fn a_json_input_that_does_not_parse_names_its_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("blob");
        std::fs::write(&p, "{\n  \"a\": 1,\n  \"b\": oops\n}\n").unwrap();
        let a = artifact(&[("model.json", &p)]);
        let e = a.read_json::<Value>("model.json").unwrap_err();
        assert_eq!(e.file.as_deref(), Some(p.display().to_string().as_str()));
        assert_eq!(e.line, Some(3));
        assert!(e.message.starts_with("model.json of train: "), "{e}");
        assert!(e.to_string().starts_with(&format!("{}:3: model.json of train: ", p.display())), "{e}");
        assert!(a.read_json::<Value>("history.csv").unwrap_err().message.contains("has no file 'history.csv'"));
    }

    #[test]
    fn a_missing_input_names_its_key_path_and_the_error_survives_json() {
        struct Silent;
        impl StageProgress for Silent {
            fn inc(&self, _: u64, _: &str) {}
        }
        let cancel = AtomicBool::new(false);
        let ctx = StageContext {
            instance: "eval",
            params: &Value::Null,
            seed: 0,
            inputs: BTreeMap::new(),
            out_dir: Path::new("/nonexistent"),
            progress: &Silent,
            cancel: &cancel,
            checkpoint: Path::new("/nonexistent"),
        };
        let e = ctx.input("model").unwrap_err();
        assert_eq!(e.path.as_deref(), Some("inputs.model"));
        assert_eq!(e.to_string(), "inputs.model: no such input");
        let back: StageError = serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
        assert_eq!(back, e);
        // A params problem keeps its path below `params`.
        let e = StageError::from(ParamError::new("episodes", "expected at least 1"));
        assert_eq!(e.to_string(), "params.episodes: expected at least 1");
        // A plain message has no location, and reads as itself.
        assert_eq!(StageError::from("boom").to_string(), "boom");
    }
}
