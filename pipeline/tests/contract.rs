//! A stage kind added through the public contract only: typed params parsed once in
//! `resolve`, declared outputs that a consumer names through their declaration and that the
//! runner checks before it publishes anything, the sweep assignment carried with each input,
//! and an isolated kind run by a worker process (a shell script speaking the protocol).

use std::sync::atomic::AtomicBool;

use mmots_pipeline::progress::Quiet;
use mmots_pipeline::{
    plan, InputSpec, Kinds, LocalExecutor, Outcome, OutputSpec, ParamError, Publish, RunOptions, RunReport, Runner,
    SpecFile, StageContext, StageError, StageKind, StageOutput, Store, Worker,
};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// What `greet` writes.
const GREETING: OutputSpec = OutputSpec::file("greeting.txt");
/// What `gather` writes.
const ALL: OutputSpec = OutputSpec::file("all.txt");
/// What `greet` writes when asked to.
const NOTE: OutputSpec = OutputSpec::optional("note-*.txt");

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GreetParams {
    name: String,
    #[serde(default = "one")]
    times: u32,
    #[serde(default)]
    note: bool,
    /// A file the kind does not declare (to see the runner refuse it).
    #[serde(default)]
    stray: bool,
    /// Leave out the declared greeting.
    #[serde(default)]
    forget: bool,
}

fn one() -> u32 {
    1
}

fn parse(p: &Value) -> Result<GreetParams, ParamError> {
    let g: GreetParams = serde_json::from_value(p.clone()).map_err(ParamError::from_serde)?;
    if !(1..=10).contains(&g.times) {
        return Err(ParamError::new("times", format!("expected 1..=10, found {}", g.times)));
    }
    Ok(g)
}

struct Greet;

impl StageKind for Greet {
    fn name(&self) -> &'static str {
        "greet"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[GREETING, NOTE]
    }
    fn resolve(&self, p: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse(p)?).unwrap())
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let p = parse(ctx.params).map_err(|e| e.message)?;
        let w = |f: &str, s: String| std::fs::write(ctx.out_dir.join(f), s).map_err(|e| e.to_string());
        if !p.forget {
            w(GREETING.name, format!("hello {}\n", p.name).repeat(p.times as usize))?;
        }
        if p.note {
            w("note-1.txt", "a note".into())?;
        }
        if p.stray {
            w("stray.bin", "?".into())?;
        }
        Ok(StageOutput::default())
    }
}

/// Reads every greeting with the axes of the instance that wrote it.
struct Gather;

impl StageKind for Gather {
    fn name(&self) -> &'static str {
        "gather"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "greetings", all: true, optional: false }]
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[ALL]
    }
    fn publish(&self) -> Publish {
        Publish::Print("all.txt")
    }
    fn resolve(&self, _: &Value) -> Result<Value, ParamError> {
        Ok(Value::Null)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let mut s = String::new();
        for a in &ctx.inputs["greetings"] {
            let text = std::fs::read_to_string(a.file(GREETING.name)?).map_err(|e| e.to_string())?;
            s += &format!("{} {:?}: {}", a.stage, a.axes, text.lines().next().unwrap_or(""));
            s.push('\n');
        }
        std::fs::write(ctx.out_dir.join("all.txt"), s).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

/// Runs in the worker: this process has no `run` for it.
struct Remote;

impl StageKind for Remote {
    fn name(&self) -> &'static str {
        "remote"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[GREETING]
    }
    fn isolated(&self, _: &Value) -> bool {
        true
    }
    fn resolve(&self, p: &Value) -> Result<Value, ParamError> {
        Ok(p.clone())
    }
    fn run(&self, _: &StageContext<'_>) -> Result<StageOutput, StageError> {
        Err("runs in the worker only".into())
    }
}

fn run(dir: &std::path::Path, spec: &str, kinds: &Kinds) -> (RunReport, Store) {
    std::fs::write(dir.join("t.yaml"), spec).unwrap();
    let file = SpecFile::read(&dir.join("t.yaml")).unwrap();
    let p = plan(&file, None, kinds).unwrap();
    let store = Store::open(dir.join("store")).unwrap();
    let cancel = AtomicBool::new(false);
    let r = Runner { plan: &p, kinds, store: &store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
        .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), None)
        .unwrap();
    (r, store)
}

fn kinds() -> Kinds {
    Kinds::new().with(Greet).with(Gather).with(Remote)
}

fn failure(r: &RunReport, id: &str) -> String {
    typed_failure(r, id).to_string()
}

fn typed_failure(r: &RunReport, id: &str) -> StageError {
    match &r.instances.iter().find(|i| i.id == id).unwrap().outcome {
        Outcome::Failed(e) => e.clone(),
        other => panic!("{id}: {other:?}"),
    }
}

#[test]
fn a_toy_kind_declares_its_outputs_and_its_users_get_the_assignment() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "name: t\nseed: 3\nstages:\n  hi:\n    kind: greet\n    params: {name: ada, note: true}\n  all:\n    kind: gather\n    inputs: {greetings: hi}\nsweeps:\n  stages.hi.params.times: [1, 2]\n";
    let (r, store) = run(dir.path(), spec, &kinds());
    assert_eq!(r.ran(), 3, "{r:?}");
    let all = r.instances.iter().find(|i| i.id == "all").unwrap();
    let m = store.cached(all.key.as_deref().unwrap()).unwrap();
    let text = std::fs::read_to_string(store.blob_path(&m.outputs["all.txt"].sha256)).unwrap();
    assert_eq!(text, "hi [(\"times\", \"1\")]: hello ada\nhi [(\"times\", \"2\")]: hello ada\n");
    assert_eq!(kinds().get("gather").unwrap().publish(), Publish::Print("all.txt"));
    // The typed params refuse an unknown key and a bad value, naming it, before anything runs.
    for (params, want) in [("{name: ada, loud: true}", "unknown field `loud`"), ("{name: ada, times: 11}", "times")] {
        let spec = format!("name: t\nstages:\n  hi:\n    kind: greet\n    params: {params}\n");
        std::fs::write(dir.path().join("bad.yaml"), spec).unwrap();
        let e = plan(&SpecFile::read(&dir.path().join("bad.yaml")).unwrap(), None, &kinds()).unwrap_err().to_string();
        assert!(e.contains("bad.yaml") && e.contains("stages.hi.params") && e.contains(want), "{e}");
    }
}

#[test]
fn a_file_nobody_declared_or_a_declared_one_missing_publishes_nothing() {
    for (params, want) in [
        (
            "{name: bob, stray: true}",
            "hi (greet) wrote 'stray.bin', which its kind does not declare (it declares: greeting.txt, note-*.txt)",
        ),
        ("{name: bob, forget: true, note: true}", "hi (greet) did not write 'greeting.txt', which its kind declares"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let spec = format!("name: t\nstages:\n  hi:\n    kind: greet\n    params: {params}\n");
        let (r, store) = run(dir.path(), &spec, &kinds());
        let e = failure(&r, "hi");
        assert_eq!(e, want);
        // Checked before anything enters the store: no manifest, no blob.
        let v = store.verify().unwrap();
        assert_eq!((v.manifests, v.blobs), (0, 0), "nothing published for {params}");
    }
}

/// A worker that writes the greeting into the request's output folder, or misbehaves.
fn script(body: &str) -> Worker {
    Worker {
        program: "sh".into(),
        args: vec!["-c".into(), body.into()],
        env: vec![("GREETING".into(), Some("hi from the worker".into()))],
    }
}

const GOOD: &str = r#"req=$(cat); dir=$(printf '%s' "$req" | sed 's/.*"out_dir":"\([^"]*\)".*/\1/'); echo "$GREETING" > "$dir/greeting.txt"; echo '{"progress":[1,"wrote it"]}'; echo '{"output":{"datasets":[]}}'"#;

#[test]
fn an_isolated_kind_runs_in_the_worker_and_a_worker_that_fails_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "name: t\nstages:\n  far:\n    kind: remote\n    params: {x: 1}\n";
    let (r, store) = run(dir.path(), spec, &kinds().with_worker(script(GOOD)));
    assert_eq!(r.ran(), 1, "{r:?}");
    let m = store.cached(r.instances[0].key.as_deref().unwrap()).unwrap();
    assert_eq!(
        std::fs::read_to_string(store.blob_path(&m.outputs["greeting.txt"].sha256)).unwrap(),
        "hi from the worker\n"
    );
    // Without a worker the kind's own `run` is used (here: it refuses).
    let dir = tempfile::tempdir().unwrap();
    let (r, _) = run(dir.path(), spec, &kinds());
    assert_eq!(failure(&r, "far"), "runs in the worker only");
    for (body, want) in [
        ("cat >/dev/null; echo '{\"error\":{\"message\":\"no libtorch here\"}}'", "no libtorch here".to_string()),
        ("cat >/dev/null; exit 3", "the worker sh ended (exit status: 3) without an answer".to_string()),
        ("cat >/dev/null; echo 'not json'", "the worker sh answered 'not json'".to_string()),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (r, store) = run(dir.path(), spec, &kinds().with_worker(script(body)));
        let e = failure(&r, "far");
        assert!(e.starts_with(&want), "{e}");
        assert_eq!(store.verify().unwrap().manifests, 0);
    }
    // A typed error crosses the process boundary whole: file, line and key path as fields.
    let body = r#"cat >/dev/null; echo '{"error":{"file":"in.json","line":3,"path":"params.x","message":"no"}}'"#;
    let dir = tempfile::tempdir().unwrap();
    let (r, _) = run(dir.path(), spec, &kinds().with_worker(script(body)));
    let e = typed_failure(&r, "far");
    assert_eq!(e, StageError::new("no").in_file("in.json").at_line(3).at_path("params.x"), "the fields, not a string");
    assert_eq!(e.to_string(), "in.json:3: params.x: no");
    let missing = Worker { program: "/nonexistent/mmots-worker".into(), args: vec![], env: vec![] };
    let dir = tempfile::tempdir().unwrap();
    let (r, _) = run(dir.path(), spec, &kinds().with_worker(missing));
    assert!(failure(&r, "far").starts_with("cannot start the worker /nonexistent/mmots-worker: "), "{r:?}");
}
