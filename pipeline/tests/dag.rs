//! The DAG runner with toy kinds: sweeps and fan-in, warm re-runs, early cutoff, concurrent
//! runs, interruption, corruption.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use mmots_pipeline::progress::Quiet;
use mmots_pipeline::{
    plan, InputSpec, Kinds, LocalExecutor, Outcome, ParamError, Plan, RunOptions, RunReport, Runner, SpecFile,
    StageContext, StageError, StageKind, StageOutput, Store, Verdict, VerifyLine,
};
use serde_json::Value;

/// How many times each (kind, params) ran, over all tests of this file.
static RUNS: Mutex<BTreeMap<String, u32>> = Mutex::new(BTreeMap::new());

fn count(tag: &str) -> u32 {
    RUNS.lock().unwrap_or_else(|e| e.into_inner()).get(tag).copied().unwrap_or(0)
}

/// Writes `text` (repeated `n` times) to out.txt.
struct Text {
    version: u32,
    sleep_ms: u64,
}

impl StageKind for Text {
    fn name(&self) -> &'static str {
        "text"
    }
    fn version(&self) -> u32 {
        self.version
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn resolve(&self, p: &Value) -> Result<Value, ParamError> {
        let text = p.get("text").and_then(Value::as_str).ok_or_else(|| ParamError::new("text", "expected a string"))?;
        let n = p
            .get("n")
            .map(|v| v.as_u64().ok_or_else(|| ParamError::new("n", format!("expected an integer, found {v}"))))
            .transpose()?;
        if let Some(k) = p.as_object().and_then(|m| m.keys().find(|k| *k != "text" && *k != "n" && *k != "tag")) {
            return Err(ParamError::new(k.clone(), "unknown key"));
        }
        Ok(serde_json::json!({"text": text, "n": n.unwrap_or(1), "tag": p.get("tag").cloned().unwrap_or(Value::Null)}))
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        *RUNS.lock().unwrap_or_else(|e| e.into_inner()).entry(format!("text:{}", ctx.params)).or_default() += 1;
        std::thread::sleep(std::time::Duration::from_millis(self.sleep_ms));
        if ctx.cancelled() {
            return Err("cancelled".into());
        }
        let s = ctx.params["text"].as_str().unwrap().repeat(ctx.params["n"].as_u64().unwrap() as usize);
        std::fs::write(ctx.out_dir.join("out.txt"), s).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

/// Writes the length of its input's text.
struct Len;

impl StageKind for Len {
    fn name(&self) -> &'static str {
        "len"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "src", all: false, optional: false }]
    }
    fn resolve(&self, _: &Value) -> Result<Value, ParamError> {
        Ok(Value::Null)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let src = ctx.input("src")?;
        *RUNS.lock().unwrap_or_else(|e| e.into_inner()).entry(format!("len:{}", src.instance)).or_default() += 1;
        let n = std::fs::read(src.file("out.txt")?).map_err(|e| e.to_string())?.len();
        std::fs::write(ctx.out_dir.join("len.txt"), n.to_string()).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

/// Joins every input's length.
struct Join;

impl StageKind for Join {
    fn name(&self) -> &'static str {
        "join"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "parts", all: true, optional: false }]
    }
    fn resolve(&self, _: &Value) -> Result<Value, ParamError> {
        Ok(Value::Null)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let mut s = String::new();
        for a in &ctx.inputs["parts"] {
            s += &format!(
                "{}={}\n",
                a.instance,
                std::fs::read_to_string(a.file("len.txt")?).map_err(|e| e.to_string())?
            );
        }
        std::fs::write(ctx.out_dir.join("all.txt"), s).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

fn kinds(version: u32, sleep_ms: u64) -> Kinds {
    Kinds::new().with(Text { version, sleep_ms }).with(Len).with(Join)
}

fn spec(tag: &str, n: u32) -> String {
    format!(
        "name: t\nseed: 1\nstages:\n  src:\n    kind: text\n    params: {{text: ab, n: {n}, tag: {tag}}}\n  len:\n    kind: len\n    inputs: {{src: src}}\n  all:\n    kind: join\n    inputs: {{parts: len}}\nsweeps:\n  stages.src.params.text: [ab, xyz, q]\n"
    )
}

fn make_plan(text: &str, k: &Kinds) -> Plan {
    plan(&SpecFile::parse("t.yaml", text).unwrap(), None, k).unwrap()
}

fn run(p: &Plan, k: &Kinds, store: &Store, opts: &RunOptions) -> RunReport {
    let cancel = AtomicBool::new(false);
    Runner { plan: p, kinds: k, store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
        .run(&LocalExecutor { jobs: 2 }, opts, None)
        .unwrap()
}

fn outcomes(r: &RunReport) -> BTreeMap<String, Outcome> {
    r.instances.iter().map(|i| (i.id.clone(), i.outcome.clone())).collect()
}

#[test]
fn sweeps_expand_and_fan_in_gathers() {
    let k = kinds(1, 0);
    let p = make_plan(&spec("sweep", 1), &k);
    let ids: Vec<&str> = p.instances.iter().map(|i| i.id.as_str()).collect();
    // Values in the order the sweep lists them.
    assert_eq!(
        ids,
        ["src[text=ab]", "src[text=xyz]", "src[text=q]", "len[text=ab]", "len[text=xyz]", "len[text=q]", "all"]
    );
    assert_eq!(p.instances[6].inputs["parts"], [3, 4, 5]);
    assert_eq!(p.instances[3].inputs["src"], [0]);
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    let r = run(&p, &k, &store, &RunOptions::default());
    assert_eq!(r.ran(), 7);
    let key = r.instances[6].key.clone().unwrap();
    let m = store.cached(&key).unwrap();
    let all = std::fs::read_to_string(store.blob_path(&m.outputs["all.txt"].sha256)).unwrap();
    assert_eq!(all, "len[text=ab]=2\nlen[text=xyz]=3\nlen[text=q]=1\n");
}

#[test]
fn warm_rerun_executes_nothing() {
    let k = kinds(1, 0);
    let p = make_plan(&spec("warm", 2), &k);
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    assert_eq!(run(&p, &k, &store, &RunOptions::default()).ran(), 7);
    // Only this test's spec (tag "warm"): the other tests run the same kinds at once.
    let mine = || -> std::collections::BTreeMap<String, u32> {
        let runs = RUNS.lock().unwrap_or_else(|e| e.into_inner());
        runs.iter().filter(|(k, _)| k.contains("\"tag\":\"warm\"")).map(|(k, v)| (k.clone(), *v)).collect()
    };
    let before = mine();
    assert_eq!(before.len(), 3, "the warm spec's three sources ran: {before:?}");
    let r = run(&p, &k, &store, &RunOptions::default());
    assert_eq!((r.ran(), r.cached()), (0, 7));
    assert_eq!(mine(), before, "no stage code ran");
}

#[test]
fn early_cutoff_after_a_rerun_with_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    let k1 = kinds(1, 0);
    let p1 = make_plan(&spec("cutoff", 3), &k1);
    run(&p1, &k1, &store, &RunOptions::default());
    // A new version of `text` reruns it; it writes the same bytes, so nothing below reruns.
    let k2 = kinds(2, 0);
    let p2 = make_plan(&spec("cutoff", 3), &k2);
    let o = outcomes(&run(&p2, &k2, &store, &RunOptions::default()));
    assert_eq!(o["src[text=ab]"], Outcome::Ran);
    assert_eq!(o["len[text=ab]"], Outcome::Cached);
    assert_eq!(o["all"], Outcome::Cached);
    // --force likewise.
    let o = outcomes(&run(
        &p2,
        &k2,
        &store,
        &RunOptions { force: BTreeSet::from(["src".to_string()]), only: None, ..Default::default() },
    ));
    assert_eq!(o["src[text=q]"], Outcome::Ran);
    assert_eq!(o["len[text=q]"], Outcome::Cached);
    // A change that alters the bytes goes all the way down.
    let p3 = make_plan(&spec("cutoff", 4), &k2);
    let o = outcomes(&run(&p3, &k2, &store, &RunOptions::default()));
    assert!(o.values().all(|x| *x == Outcome::Ran), "{o:?}");
}

#[test]
fn two_runs_at_once_compute_each_key_once() {
    let dir = tempfile::tempdir().unwrap();
    let k = kinds(1, 150);
    let p = make_plan(&spec("concurrent", 5), &k);
    let reports: Vec<RunReport> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let store = Store::open(dir.path()).unwrap();
                    run(&p, &k, &store, &RunOptions::default())
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for i in &p.instances {
        if i.kind == "text" {
            assert_eq!(count(&format!("text:{}", i.params)), 1, "{} ran more than once", i.id);
        }
    }
    assert_eq!(reports[0].ran() + reports[1].ran(), 7, "each of the 7 keys computed once in all");
    assert!(reports.iter().all(|r| r.ran() + r.cached() == 7), "both runs succeed");
    assert_eq!(
        reports[0].instances.iter().map(|i| &i.key).collect::<Vec<_>>(),
        reports[1].instances.iter().map(|i| &i.key).collect::<Vec<_>>()
    );
}

#[test]
fn interrupted_run_publishes_nothing_partial_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    let k = kinds(1, 300);
    let p = make_plan(&spec("cancel", 6), &k);
    let cancel = AtomicBool::new(false);
    let r = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(std::time::Duration::from_millis(100));
            cancel.store(true, Ordering::SeqCst);
        });
        Runner { plan: &p, kinds: &k, store: &store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
            .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), None)
    });
    assert!(matches!(r, Err(mmots_pipeline::Error::Interrupted(n)) if n == 7), "{r:?}");
    assert_eq!(std::fs::read_dir(dir.path().join("actions")).unwrap().count(), 0, "no manifest published");
    let r = run(&p, &k, &store, &RunOptions::default());
    assert_eq!(r.ran(), 7);
    assert!(store.verify().unwrap().quarantined.is_empty());
}

#[test]
fn corrupted_blob_is_detected_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path()).unwrap();
    let k = kinds(1, 0);
    let p = make_plan(&spec("corrupt", 7), &k);
    let r = run(&p, &k, &store, &RunOptions::default());
    let m = store.cached(r.instances[0].key.as_ref().unwrap()).unwrap();
    let blob = store.blob_path(&m.outputs["out.txt"].sha256);
    let len = std::fs::metadata(&blob).unwrap().len() as usize;
    std::fs::write(&blob, "x".repeat(len)).unwrap();
    let v = store.verify().unwrap();
    assert!(v.quarantined.iter().any(|(p, _)| p == &blob), "{v:?}");
    let o = outcomes(&run(&p, &k, &store, &RunOptions::default()));
    assert_eq!(o["src[text=ab]"], Outcome::Ran);
    assert_eq!(o["len[text=ab]"], Outcome::Cached, "same bytes again: early cutoff");
    assert!(store.verify().unwrap().quarantined.is_empty());
}

#[test]
fn semantic_errors_name_the_path_and_line() {
    let k = kinds(1, 0);
    let cases = [
        (
            "name: t\nstages:\n  a:\n    kind: nope\n",
            "t.yaml:4: stages.a.kind: unknown kind 'nope' (known: join, len, text)",
        ),
        (
            "name: t\nstages:\n  a:\n    kind: len\n    inputs: {src: b}\n",
            "t.yaml:5: stages.a.inputs.src: no stage named 'b' (known: a)",
        ),
        (
            "name: t\nstages:\n  a:\n    kind: len\n    inputs: {src: b}\n  b:\n    kind: len\n    inputs: {src: a}\n",
            "t.yaml:5: stages.a.inputs: cycle: b -> a -> b",
        ),
        (
            "name: t\nstages:\n  a:\n    kind: text\n    params: {text: 1}\n",
            "t.yaml:5: stages.a.params.text: expected a string",
        ),
        (
            "name: t\nstages:\n  a:\n    kind: text\n    params: {text: a}\nsweeps:\n  stages.a.params.n: [1, x]\n",
            "stages.a.params.n: expected an integer, found \"x\" (with n=x)",
        ),
    ];
    for (text, want) in cases {
        let e = plan(&SpecFile::parse("t.yaml", text).unwrap(), None, &k).unwrap_err().to_string();
        assert!(e.contains(want), "expected '{want}' in '{e}'");
    }
}

#[test]
fn a_stage_like_another_copies_it_as_the_profile_leaves_it() {
    let k = kinds(1, 0);
    let text = "name: t\nseed: 1\nstages:\n  src:\n    kind: text\n    params: {text: ab, n: 2, tag: {a: 1, b: 2}}\n  copy:\n    like: src\n    params: {n: 3, tag: {b: 5}}\n  len:\n    kind: len\n    inputs: {src: src}\n  len2:\n    like: len\n    inputs: {src: copy}\nprofiles:\n  big:\n    stages.src.params.text: xyz\n";
    let file = SpecFile::parse("t.yaml", text).unwrap();
    for (profile, want) in [(None, "ab"), (Some("big"), "xyz")] {
        let p = plan(&file, profile, &k).unwrap();
        let inst = |id: &str| p.instances.iter().find(|i| i.id == id).unwrap();
        // The other stage's params as the profile leaves them, this one's merged over them.
        assert_eq!(inst("copy").kind, "text");
        assert_eq!(inst("copy").params, serde_json::json!({"text": want, "n": 3, "tag": {"a": 1, "b": 5}}));
        assert_eq!(inst("src").params["n"], 2, "the original is left as it was");
        // Inputs: the other stage's, replaced by name.
        let at = |id: &str| p.instances.iter().position(|i| i.id == id).unwrap();
        assert_eq!(inst("len2").inputs["src"], [at("copy")]);
        assert_eq!(inst("len").inputs["src"], [at("src")]);
    }
    let bad = |from: &str, to: &str| {
        let t = text.replace(from, to);
        plan(&SpecFile::parse("t.yaml", &t).unwrap(), None, &k).unwrap_err().to_string()
    };
    let cases = [
        (
            "like: src\n    params: {n: 3",
            "like: nope\n    params: {n: 3",
            "t.yaml:8: stages.copy.like: no stage named 'nope'",
        ),
        (
            "like: src\n    params: {n: 3",
            "like: copy\n    params: {n: 3",
            "stages.copy.like: a stage cannot be like itself",
        ),
        ("like: len\n", "like: copy\n", "stages.len2.like: stage 'copy' is itself like 'src': name 'src'"),
        (
            "like: src\n",
            "like: src\n    kind: len\n",
            "stages.copy.kind: expected 'text', the kind of 'src' (or leave it out)",
        ),
        (
            "kind: len\n    inputs: {src: src}",
            "inputs: {src: src}",
            "t.yaml:10: stages.len: expected `kind: <kind>` or `like: <stage>`",
        ),
        (
            "profiles:",
            "sweeps:\n  stages.src.params.n: [1, 2]\nprofiles:",
            "sweeps.stages.src.params.n: stage 'copy' is like 'src' and would not follow this sweep",
        ),
    ];
    for (from, to, want) in cases {
        let e = bad(from, to);
        assert!(e.contains(want), "expected '{want}' in '{e}'");
    }
}

fn verify(p: &Plan, k: &Kinds, store: &Store, lock: &mmots_pipeline::Lockfile, only: Option<&str>) -> Vec<VerifyLine> {
    let cancel = AtomicBool::new(false);
    let scratch_dir = tempfile::tempdir().unwrap();
    let scratch = Store::open(scratch_dir.path()).unwrap();
    let selected: Vec<bool> = p.instances.iter().map(|i| only.is_none_or(|o| o == i.id)).collect();
    Runner { plan: p, kinds: k, store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
        .verify(lock, &selected, &scratch, &LocalExecutor { jobs: 2 })
        .unwrap()
}

#[test]
fn verify_recomputes_from_the_lockfile_and_names_what_diverges() {
    let k = kinds(1, 0);
    let p = make_plan(&spec("verify", 2), &k);
    let dir = tempfile::tempdir().unwrap();
    let lock_path = dir.path().join("t.lock");
    let store = Store::open(dir.path().join("store")).unwrap();
    let cancel = AtomicBool::new(false);
    Runner { plan: &p, kinds: &k, store: &store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
        .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), Some(&lock_path))
        .unwrap();
    let lock = mmots_pipeline::Lockfile::read(&lock_path).unwrap();
    let manifests_before = std::fs::read_dir(store.root().join("actions")).unwrap().count();

    // From an empty store everything is recomputed and matches.
    let empty = Store::open(dir.path().join("empty")).unwrap();
    let lines = verify(&p, &k, &empty, &lock, None);
    assert_eq!(lines.len(), 7);
    assert!(lines.iter().all(|l| l.verdict == Verdict::Same && l.selected), "{lines:?}");

    // One instance, its input read from the store: only it is recomputed.
    let lines = verify(&p, &k, &store, &lock, Some("len[text=xyz]"));
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!((lines[0].id.as_str(), &lines[0].verdict), ("len[text=xyz]", &Verdict::Same));
    assert_eq!(std::fs::read_dir(store.root().join("actions")).unwrap().count(), manifests_before, "nothing published");

    // A lockfile whose digest for one instance was changed: that one diverges, with its file
    // named, and what reads it from the recomputation cannot be compared.
    let mut bad = lock.clone();
    let e = bad.instances.iter_mut().find(|i| i.id == "len[text=xyz]").unwrap();
    e.output_digest = "0".repeat(64);
    e.outputs.get_mut("len.txt").unwrap().sha256 = "f".repeat(64);
    let lines = verify(&p, &k, &empty, &bad, None);
    let by: BTreeMap<&str, &Verdict> = lines.iter().map(|l| (l.id.as_str(), &l.verdict)).collect();
    let Verdict::Diverged(files) = by["len[text=xyz]"] else { panic!("{lines:?}") };
    assert_eq!(files.len(), 1);
    assert!(files[0].starts_with("len.txt: ffffffffffff -> "), "{files:?}");
    assert_eq!(by["len[text=ab]"], &Verdict::Same);
    assert_eq!(by["all"], &Verdict::InputDiverged("len[text=xyz]".into()));
    // A lockfile made under another key (its code identity, say) but the same bytes: the key
    // change is named with "the same bytes" (no file), and what reads it is compared as usual.
    let mut old = lock.clone();
    let e = old.instances.iter_mut().find(|i| i.id == "len[text=xyz]").unwrap();
    e.key = "0".repeat(64);
    e.material.code = "older".into();
    let lines = verify(&p, &k, &empty, &old, None);
    let by: BTreeMap<&str, &Verdict> = lines.iter().map(|l| (l.id.as_str(), &l.verdict)).collect();
    let Verdict::KeyChanged(why, files) = by["len[text=xyz]"] else { panic!("{lines:?}") };
    assert_eq!((why.as_slice(), files.len()), (["code changed (older v1 -> test v1)".to_string()].as_slice(), 0));
    assert!(by["len[text=xyz]"].same_bytes() && by["all"] == &Verdict::Same, "{lines:?}");
    // With other bytes as well, those files are named too.
    let e = old.instances.iter_mut().find(|i| i.id == "len[text=xyz]").unwrap();
    e.outputs.get_mut("len.txt").unwrap().sha256 = "f".repeat(64);
    let lines = verify(&p, &k, &empty, &old, Some("len[text=xyz]"));
    let line = lines.iter().find(|l| l.id == "len[text=xyz]").unwrap();
    let Verdict::KeyChanged(_, files) = &line.verdict else { panic!("{lines:?}") };
    assert!(files.len() == 1 && files[0].starts_with("len.txt: ffffffffffff -> ") && !line.verdict.same_bytes());
    // With the true inputs in the store, `all` itself is compared, and matches.
    let lines = verify(&p, &k, &store, &bad, Some("all"));
    assert_eq!(lines.iter().map(|l| (&l.id[..], &l.verdict)).collect::<Vec<_>>(), [("all", &Verdict::Same)]);
}

/// Writes a number that depends on the "numeric environment" it is told.
struct Numeric;

impl StageKind for Numeric {
    fn name(&self) -> &'static str {
        "numeric"
    }
    fn version(&self) -> u32 {
        1
    }
    fn code(&self) -> &'static str {
        "test"
    }
    fn resolve(&self, p: &Value) -> Result<Value, ParamError> {
        Ok(p.clone())
    }
    fn numeric(&self, p: &Value) -> bool {
        p["float"].as_bool().unwrap_or(false)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        std::fs::write(ctx.out_dir.join("x.txt"), ctx.params.to_string()).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

#[test]
fn the_numeric_environment_keys_only_the_kinds_that_depend_on_it() {
    let text = "name: n\nseed: 0\nstages:\n  a: {kind: numeric, params: {float: true}}\n  b: {kind: numeric, params: {float: false}}\n";
    let keys = |identity: Option<Value>| {
        let mut k = Kinds::new().with(Numeric);
        if let Some(id) = identity {
            k = k.with_numeric(id, Some(serde_json::json!({"cpu": "test"})));
        }
        let p = make_plan(text, &k);
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let r = run(&p, &k, &store, &RunOptions::default());
        let m: Vec<mmots_pipeline::Manifest> =
            r.instances.iter().map(|i| store.cached(i.key.as_ref().unwrap()).unwrap()).collect();
        (r.instances.iter().map(|i| i.key.clone().unwrap()).collect::<Vec<_>>(), m)
    };
    let (none, _) = keys(None);
    let (repro, m) = keys(Some(serde_json::json!({"mode": "reproducible"})));
    let (fast, _) = keys(Some(serde_json::json!({"mode": "fast", "cpu": "x"})));
    assert_eq!(none[1], repro[1], "a kind that does not depend on it keeps its key");
    assert_eq!(repro[1], fast[1]);
    assert_ne!(none[0], repro[0]);
    assert_ne!(repro[0], fast[0], "a fast artifact is never served as a reproducible one");
    assert_eq!(m[0].material.numeric, Some(serde_json::json!({"mode": "reproducible"})));
    assert_eq!(m[1].material.numeric, None);
    // Every instance records where it ran.
    assert!(m.iter().all(|m| m.environment == Some(serde_json::json!({"cpu": "test"}))));
}

#[test]
fn the_lockfile_keeps_the_machine_that_made_its_content() {
    let dir = tempfile::tempdir().unwrap();
    let lock_path = dir.path().join("t.lock");
    let run_on = |machine: &str, store: &str, text: &str| {
        let k = kinds(1, 0).with_numeric(Value::Null, Some(serde_json::json!({"cpu": machine})));
        let p = make_plan(text, &k);
        let store = Store::open(dir.path().join(store)).unwrap();
        let cancel = AtomicBool::new(false);
        Runner { plan: &p, kinds: &k, store: &store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
            .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), Some(&lock_path))
            .unwrap();
        mmots_pipeline::Lockfile::read(&lock_path).unwrap().made_on
    };
    let spec_a = spec("machine", 1);
    assert_eq!(run_on("a", "s1", &spec_a), Some(serde_json::json!({"cpu": "a"})));
    // Another machine recomputing the same bytes from an empty store keeps it...
    let bytes = std::fs::read(&lock_path).unwrap();
    assert_eq!(run_on("b", "s2", &spec_a), Some(serde_json::json!({"cpu": "a"})));
    assert_eq!(std::fs::read(&lock_path).unwrap(), bytes, "the same lockfile bytes");
    // ... and one that changes what is locked is recorded.
    assert_eq!(run_on("b", "s2", &spec("machine", 2)), Some(serde_json::json!({"cpu": "b"})));
}

/// A second store backed by another local store; fetching the keys in `broken` fails.
struct Second<'a> {
    store: &'a Store,
    broken: BTreeSet<String>,
    fetched: Mutex<Vec<String>>,
}

impl mmots_pipeline::SecondStore for Second<'_> {
    fn lookup(&self, key: &str) -> Result<Option<mmots_pipeline::Manifest>, String> {
        Ok(self.store.cached(key))
    }
    fn fetch(&self, m: &mmots_pipeline::Manifest, store: &Store) -> Result<(), String> {
        if self.broken.contains(&m.key) {
            return Err("corrupt blob".into());
        }
        self.fetched.lock().unwrap().push(m.instance.clone());
        store.link_from(self.store, m).map_err(|e| e.to_string())?;
        store.adopt(m).map_err(|e| e.to_string())
    }
}

fn run_with(p: &Plan, k: &Kinds, store: &Store, second: &Second<'_>) -> RunReport {
    let cancel = AtomicBool::new(false);
    Runner { plan: p, kinds: k, store, registry: None, progress: &Quiet, cancel: &cancel, remote: Some(second) }
        .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), None)
        .unwrap()
}

#[test]
fn a_second_store_serves_what_it_has_and_only_what_is_needed_comes_down() {
    let k = kinds(1, 0);
    let p = make_plan(&spec("second", 2), &k);
    let dirs: Vec<tempfile::TempDir> = (0..5).map(|_| tempfile::tempdir().unwrap()).collect();
    let a = Store::open(dirs[0].path()).unwrap();
    run(&p, &k, &a, &RunOptions::default());

    // Everything is on the second store: only the leaf comes down, nothing runs.
    let b = Store::open(dirs[1].path()).unwrap();
    let second = Second { store: &a, broken: BTreeSet::new(), fetched: Mutex::new(Vec::new()) };
    let r = run_with(&p, &k, &b, &second);
    assert_eq!((r.ran(), r.remote(), r.fetched()), (0, 7, 1));
    assert_eq!(outcomes(&r)["all"], Outcome::Fetched);
    assert_eq!(outcomes(&r)["len[text=ab]"], Outcome::Remote);
    assert!(b.cached(r.instances.iter().find(|i| i.id == "all").unwrap().key.as_ref().unwrap()).is_some());
    assert!(b.cached(r.instances.iter().find(|i| i.id == "len[text=ab]").unwrap().key.as_ref().unwrap()).is_none());
    assert_eq!(*second.fetched.lock().unwrap(), vec!["all".to_string()]);

    // The leaf is not there: it runs, and its inputs (not theirs) come down.
    let c_store = Store::open(dirs[2].path()).unwrap();
    let without_leaf = Store::open(dirs[4].path()).unwrap();
    for i in r.instances.iter().filter(|i| i.id != "all") {
        without_leaf.link_from(&a, &a.cached(i.key.as_ref().unwrap()).unwrap()).unwrap();
        without_leaf.adopt(&a.cached(i.key.as_ref().unwrap()).unwrap()).unwrap();
    }
    let second = Second { store: &without_leaf, broken: BTreeSet::new(), fetched: Mutex::new(Vec::new()) };
    let r2 = run_with(&p, &k, &c_store, &second);
    assert_eq!((r2.ran(), r2.fetched()), (1, 3), "{:?}", outcomes(&r2));
    assert!(outcomes(&r2).iter().filter(|(id, _)| id.starts_with("src")).all(|(_, o)| *o == Outcome::Remote));

    // A download that fails is computed here instead, from inputs fetched the same way.
    let d = Store::open(dirs[3].path()).unwrap();
    let leaf_key = r.instances.iter().find(|i| i.id == "all").unwrap().key.clone().unwrap();
    let second = Second { store: &a, broken: BTreeSet::from([leaf_key.clone()]), fetched: Mutex::new(Vec::new()) };
    let r3 = run_with(&p, &k, &d, &second);
    assert_eq!(outcomes(&r3)["all"], Outcome::Ran);
    assert_eq!(r3.instances.iter().find(|i| i.id == "all").unwrap().key.as_deref(), Some(leaf_key.as_str()));
    assert_eq!(
        std::fs::read(d.blob_path(&d.cached(&leaf_key).unwrap().outputs["all.txt"].sha256)).unwrap(),
        std::fs::read(a.blob_path(&a.cached(&leaf_key).unwrap().outputs["all.txt"].sha256)).unwrap()
    );
}
