//! `mmots run`, `status`, `store` and `datasets` end to end on the game's stages.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

struct Ws {
    dir: tempfile::TempDir,
}

impl Ws {
    fn new() -> Self {
        let ws = Self { dir: tempfile::tempdir().unwrap() };
        let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/smoke.yaml")).unwrap();
        std::fs::write(ws.path("smoke.yaml"), spec).unwrap();
        ws
    }
    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
    fn cmd(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mmots"));
        c.current_dir(self.dir.path()).args(args).env_remove("MMOTS_STORE").env_remove("MMOTS_REGISTRY");
        c
    }
    fn run(&self, args: &[&str]) -> Output {
        self.cmd(args).output().unwrap()
    }
    fn ok(&self, args: &[&str]) -> String {
        let o = self.run(args);
        assert!(
            o.status.success(),
            "mmots {args:?} failed:\n{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    }
}

fn ran_cached(out: &str) -> (usize, usize) {
    let line = out.lines().find(|l| l.contains(" ran, ")).unwrap_or_else(|| panic!("no summary line in:\n{out}"));
    let nums: Vec<usize> = line.split_whitespace().filter_map(|w| w.parse().ok()).collect();
    (nums[0], nums[1])
}

#[test]
fn cold_then_warm_then_status_explains_an_edit() {
    let ws = Ws::new();
    let cold = ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let _ = cold;
    let out = ws.ok(&["run", "smoke.yaml", "--profile", "tiny"]);
    assert_eq!(ran_cached(&out), (0, 10), "warm re-run executes nothing:\n{out}");
    assert!(out.contains("| simple | scripted | scripted | 4 |"), "summary table printed:\n{out}");
    assert!(out.contains("| simple | random + filter | scripted | 2 |"), "filtered rows:\n{out}");
    assert!(ws.path("smoke.tiny.lock").exists());
    assert!(ws.path(".mmots/actions").is_dir());
    let st = ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]);
    assert!(st.contains("10 instance(s): 10 cached, 0 would run"), "{st}");
    let edited = std::fs::read_to_string(ws.path("smoke.yaml")).unwrap().replace(
        "{episodes: 6, policy: random, evader_policy: scripted, pursuers: 2}",
        "{episodes: 9, policy: random, evader_policy: scripted, pursuers: 2}",
    );
    std::fs::write(ws.path("smoke.yaml"), edited).unwrap();
    let st = ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]);
    let line = st.lines().find(|l| l.contains("eval-random")).unwrap();
    assert!(line.contains("would run: params changed: episodes 6 -> 9"), "{st}");
    let line = st.lines().find(|l| l.contains(" summary")).unwrap();
    assert!(line.contains("after eval-random"), "{st}");
    let dry = ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--dry-run"]);
    assert!(dry.contains("8 cached, 2 would run"), "{dry}");
    // `outputs` still lists the lockfile's files, and marks those the edited spec would not
    // give: the edited stage's and the summary's, no other.
    let marked = |o: &Output| -> BTreeSet<String> {
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        text.lines().filter(|l| l.contains("  [")).map(|l| l.split_whitespace().next().unwrap().to_string()).collect()
    };
    let o = ws.run(&["outputs", "smoke.yaml", "--profile", "tiny"]);
    assert!(o.status.success());
    let stale = marked(&o);
    assert!(stale.iter().any(|id| id.starts_with("eval-random")) && stale.contains("summary"), "{stale:?}");
    assert!(stale.iter().all(|id| id.starts_with("eval-random") || id == "summary"), "{stale:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 of 10 locked instance(s) are not what smoke.yaml gives now"));
    let out = ws.ok(&["run", "smoke.yaml", "--profile", "tiny"]);
    assert_eq!(ran_cached(&out), (2, 8), "only the edited stage and the summary:\n{out}");
    let o = ws.run(&["outputs", "smoke.yaml", "--profile", "tiny"]);
    assert!(marked(&o).is_empty() && o.stderr.is_empty(), "after the run every file is current");
}

#[test]
fn datasets_round_trip_through_export_and_import() {
    let ws = Ws::new();
    ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let list = ws.ok(&["datasets", "list"]);
    assert!(list.contains("smoke-scripted") && list.contains("versions [1]"), "{list}");
    let show: serde_json::Value = serde_json::from_str(&ws.ok(&["datasets", "show", "smoke-scripted@1"])).unwrap();
    for k in
        ["id", "version", "format_version", "files", "rows", "episodes", "schema", "producer", "info", "created_unix"]
    {
        assert!(!show[k].is_null(), "manifest lacks {k}");
    }
    assert_eq!(show["episodes"], 1);
    assert_eq!(show["info"]["policy"]["pursuer"], "scripted");
    assert!(ws.ok(&["datasets", "verify", "smoke-scripted"]).contains("2 file(s) verified"));
    ws.ok(&["datasets", "export", "smoke-scripted", "exp"]);
    let exported = ws.path("exp/smoke-scripted-v1");
    assert!(exported.join("data.parquet").is_file() && exported.join("manifest.json").is_file());
    // Import into another store and registry.
    let out = ws.ok(&["datasets", "import", "exp/smoke-scripted-v1", "--store", "other", "--registry", "reg2"]);
    assert!(out.contains("imported smoke-scripted@1"), "{out}");
    assert!(ws
        .ok(&["datasets", "verify", "smoke-scripted@1", "--store", "other", "--registry", "reg2"])
        .contains("verified"));
    // The folder `export` was given imports too (each NAME-vN in it), and a folder without a
    // manifest is refused by name, the OS error said once.
    let out = ws.ok(&["datasets", "import", "exp", "--store", "fourth", "--registry", "reg4"]);
    assert!(out.contains("imported smoke-scripted@1"), "{out}");
    std::fs::create_dir_all(ws.path("empty")).unwrap();
    let o = ws.run(&["datasets", "import", "empty", "--store", "fifth", "--registry", "reg5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("empty") && err.contains("no manifest.json"), "{err}");
    let o = ws.run(&["datasets", "import", "missing", "--store", "fifth", "--registry", "reg5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.matches("os error 2").count() == 1, "{err}");
    assert!(!ws.path("reg5/index.json").exists());
    // A tampered copy is refused and nothing is registered.
    let mut bytes = std::fs::read(exported.join("data.parquet")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(exported.join("data.parquet"), bytes).unwrap();
    let o = ws.run(&["datasets", "import", "exp/smoke-scripted-v1", "--store", "third", "--registry", "reg3"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("expected sha256") && err.contains("not imported"), "{err}");
    assert!(!ws.path("reg3/index.json").exists());
    if let Ok(py) = std::env::var("MMOTS_PYTHON") {
        let o = Command::new(py)
            .args(["-c", "import sys, pyarrow.parquet as pq, json; t = pq.read_table(sys.argv[1]); m = json.load(open(sys.argv[2])); assert t.num_rows == m['rows'], (t.num_rows, m['rows']); print('ok')"])
            .arg(ws.path("other").join("blobs").join(&show["files"][0]["sha256"].as_str().unwrap()[..2]).join(show["files"][0]["sha256"].as_str().unwrap()))
            .arg(ws.path("reg2/smoke-scripted/v1.json"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn two_runs_at_once_both_succeed_and_compute_each_key_once() {
    let ws = Ws::new();
    let a = ws
        .cmd(&["run", "smoke.yaml", "--profile", "tiny"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let b = ws
        .cmd(&["run", "smoke.yaml", "--profile", "tiny"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(oa.status.success() && ob.status.success());
    let (ra, ca) = ran_cached(&String::from_utf8_lossy(&oa.stdout));
    let (rb, cb) = ran_cached(&String::from_utf8_lossy(&ob.stdout));
    assert_eq!(ra + rb, 10, "each of the 10 keys computed once in all");
    assert_eq!((ra + ca, rb + cb), (10, 10));
    assert!(ws.ok(&["store", "verify"]).contains("0 quarantined"));
}

/// Start a run whose data stage takes 60 episodes and return once it has done `at` of them
/// (the plain progress lines come every 10 %), with the rest of its stderr.
fn start_slow_run(ws: &Ws, at: &[&str]) -> (std::process::Child, std::io::Lines<BufReader<std::process::ChildStderr>>) {
    let slow = std::fs::read_to_string(ws.path("smoke.yaml"))
        .unwrap()
        .replace("episodes: 4, pursuers: 2", "episodes: 60, pursuers: 2");
    std::fs::write(ws.path("smoke.yaml"), slow).unwrap();
    let mut child =
        ws.cmd(&["run", "smoke.yaml", "--jobs", "1"]).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    while let Some(l) = lines.next() {
        if at.iter().any(|a| l.as_ref().is_ok_and(|l| l.contains(&format!("data {a}/60")))) {
            return (child, lines);
        }
    }
    let status = child.wait().unwrap();
    panic!("the run ended ({status}) before the data stage got going");
}

#[test]
fn killed_run_resumes_cleanly() {
    let ws = Ws::new();
    // Half-way through the data stage, SIGKILL.
    let (mut child, _lines) = start_slow_run(&ws, &["30", "36"]);
    child.kill().unwrap();
    child.wait().unwrap();
    let actions = || std::fs::read_dir(ws.path(".mmots/actions")).unwrap().count();
    let partial = actions();
    let out = ws.ok(&["run", "smoke.yaml", "--quiet"]);
    let _ = out;
    assert_eq!(actions(), 10, "all 10 instances published after the resume (had {partial})");
    let v = ws.ok(&["store", "verify"]);
    assert!(v.contains("0 quarantined"), "{v}");
    assert_eq!(
        std::fs::read_dir(ws.path(".mmots/tmp")).unwrap().filter_map(|e| e.ok()).filter(|e| e.path().is_dir()).count(),
        0,
        "no scratch left"
    );
    let warm = ws.ok(&["run", "smoke.yaml"]);
    assert_eq!(ran_cached(&warm), (0, 10));
}

#[test]
fn ctrl_c_stops_cleanly_and_the_next_run_resumes() {
    let ws = Ws::new();
    let (mut child, lines) = start_slow_run(&ws, &["12", "18"]);
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(rest.iter().any(|l| l.contains("interrupted")), "{rest:?}");
    let lock: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ws.path("smoke.lock")).unwrap()).unwrap();
    assert!(
        lock["instances"].as_array().unwrap().iter().all(|i| i["id"] != "data"),
        "the data stage was not published"
    );
    assert!(ws.ok(&["store", "verify"]).contains("0 quarantined"));
    let out = ws.ok(&["run", "smoke.yaml"]);
    assert_eq!(ran_cached(&out).0 + ran_cached(&out).1, 10);
}

#[test]
fn only_runs_one_instance_whose_inputs_are_stored() {
    let ws = Ws::new();
    let o = ws.run(&["run", "smoke.yaml", "--profile", "tiny", "--only", "data"]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("inputs not in the store: scenario"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(ran_cached(&ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--only", "scenario"])), (1, 0));
    assert_eq!(ran_cached(&ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--only", "eval[pursuers=3]"])), (1, 0));
    let st = ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]);
    assert!(st.contains("10 instance(s): 2 cached, 8 would run"), "{st}");
}

#[test]
fn corrupted_blob_is_quarantined_and_recomputed() {
    let ws = Ws::new();
    ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let lock: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ws.path("smoke.tiny.lock")).unwrap()).unwrap();
    let data = lock["instances"].as_array().unwrap().iter().find(|i| i["id"] == "data").unwrap();
    let sha = data["outputs"]["data.parquet"]["sha256"].as_str().unwrap();
    let blob = ws.path(".mmots/blobs").join(&sha[..2]).join(sha);
    let mut bytes = std::fs::read(&blob).unwrap();
    bytes[100] ^= 1;
    std::fs::write(&blob, bytes).unwrap();
    let v = ws.ok(&["store", "verify"]);
    assert!(v.contains("quarantined") && v.contains("2 quarantined"), "blob and manifest: {v}");
    let out = ws.ok(&["run", "smoke.yaml", "--profile", "tiny"]);
    assert_eq!(ran_cached(&out), (1, 9), "only the data stage:\n{out}");
    assert!(ws.ok(&["store", "verify"]).contains("0 quarantined"));
    assert!(ws.ok(&["datasets", "verify", "smoke-scripted"]).contains("verified"));
}

#[test]
fn gc_removes_what_no_lockfile_reaches() {
    let ws = Ws::new();
    ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let edited = std::fs::read_to_string(ws.path("smoke.yaml")).unwrap().replace("max_steps: 600", "max_steps: 500");
    std::fs::write(ws.path("smoke.yaml"), edited).unwrap();
    ws.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let gc = ws.ok(&["store", "gc"]);
    // The old scenario and everything below it went; the registry keeps the old data set.
    assert!(gc.contains("kept 10 manifest(s)") && gc.contains("removed 10 manifest(s)"), "{gc}");
    assert!(ws.ok(&["datasets", "verify", "smoke-scripted@1"]).contains("verified"));
    assert!(ws.ok(&["datasets", "verify", "smoke-scripted@2"]).contains("verified"));
    assert_eq!(ran_cached(&ws.ok(&["run", "smoke.yaml", "--profile", "tiny"])), (0, 10));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn malformed_specs_give_one_clear_error_and_leave_the_store_untouched() {
    let ws = Ws::new();
    let base = "name: bad\nstages:\n  scenario:\n    kind: scenario\n    params: {base: simple}\n  data:\n    kind: rollout\n    inputs: {scenario: scenario}\n    params: {episodes: 2}\n";
    let cases: Vec<(&str, String, &str)> = vec![
        ("unknown top-level key", format!("{base}colour: red\n"), "bad.yaml:10:1: unknown field `colour`"),
        ("unknown stage key", base.replace("    params: {episodes: 2}", "    parms: {episodes: 2}"), "bad.yaml:9:5: stages.data: unknown field `parms`"),
        ("wrong type", base.replace("name: bad\n", "name: bad\nseed: minus one\n"), "bad.yaml:2:7: seed: invalid type"),
        ("not yaml", "name: [unclosed\n".to_string(), "bad.yaml:"),
        ("no stages", "name: bad\n".to_string(), "missing field `stages`"),
        ("bad name", base.replace("name: bad", "name: 'a b'"), "bad.yaml:1: name: expected letters"),
        ("unknown kind", base.replace("kind: rollout", "kind: rollover"), "bad.yaml:7: stages.data.kind: unknown kind 'rollover' (known: distill, evaluate, ippo, maisac, offline, report, rollout, scenario, summary)"),
        ("unknown input stage", base.replace("inputs: {scenario: scenario}", "inputs: {scenario: scenery}"), "bad.yaml:8: stages.data.inputs.scenario: no stage named 'scenery' (known: data, scenario)"),
        ("unknown input name", base.replace("inputs: {scenario: scenario}", "inputs: {scenario: scenario, extra: scenario}"), "stages.data.inputs.extra: kind 'rollout' has no input 'extra' (its inputs: scenario, model)"),
        ("missing input", base.replace("    inputs: {scenario: scenario}\n", ""), "stages.data.inputs: kind 'rollout' needs input 'scenario'"),
        ("cycle", format!("{base}  a:\n    kind: summary\n    inputs: {{evals: b}}\n  b:\n    kind: evaluate\n    inputs: {{scenario: a}}\n    params: {{episodes: 1}}\n"), "bad.yaml:12: stages.a.inputs: cycle: b -> a -> b"),
        ("unknown param", base.replace("{episodes: 2}", "{episodes: 2, episdoes: 3}"), "stages.data.params: unknown field `episdoes`"),
        ("out-of-range param", base.replace("{episodes: 2}", "{episodes: 0}"), "bad.yaml:9: stages.data.params.episodes: expected 1..=1000000, found 0"),
        ("bad policy", base.replace("{episodes: 2}", "{episodes: 2, policy: clever}"), "unknown policy `clever`, expected one of `scripted`, `random`, `expert`, `suboptimal`, `maidt`, `bc`, `cql`"),
        ("unknown scenario", base.replace("{base: simple}", "{base: simpel}"), "stages.scenario.params.base: unknown scenario 'simpel' (known: table-i, simple, complex)"),
        ("bad scenario override", base.replace("{base: simple}", "{base: simple, overrides: {dt: -1}}"), "stages.scenario.params.overrides.dt: expected 0 < dt <= 10 s, found -1"),
        ("unknown scenario key", base.replace("{base: simple}", "{base: simple, overrides: {dtt: 1}}"), "unknown field `dtt`"),
        ("top-level scenario", format!("{base}scenario: {{base: simple}}\n"), "bad.yaml:10: scenario: a spec has no top-level scenario block"),
        ("bad sweep path", format!("{base}sweeps:\n  data.episodes: [1, 2]\n"), "sweeps.data.episodes: expected 'seed' or 'stages.<stage>.params.<key>...'"),
        ("sweep of unknown stage", format!("{base}sweeps:\n  stages.eval.params.episodes: [1]\n"), "sweeps.stages.eval.params.episodes: no stage named 'eval'"),
        ("empty sweep", format!("{base}sweeps:\n  seed: []\n"), "sweeps.seed: expected 1..=10000 values, found 0"),
        ("out-of-range sweep value", format!("{base}sweeps:\n  stages.data.params.pursuers: [2, 40]\n"), "stages.data.params.pursuers: expected 1..=16, found 40 (with pursuers=40)"),
    ];
    assert!(cases.len() >= 15);
    for (what, text, want) in &cases {
        write(ws.dir.path(), "bad.yaml", text);
        let o = ws.run(&["run", "bad.yaml"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{what}: succeeded");
        assert!(err.contains(want), "{what}: expected '{want}' in:\n{err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: one error line:\n{err}");
        assert!(!ws.path(".mmots").exists() && !ws.path("datasets").exists(), "{what}: store or registry touched");
        assert!(!ws.path("bad.lock").exists());
    }
    let o = ws.run(&["run", "smoke.yaml", "--profile", "huge"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no profile named 'huge' (known: tiny)"));
    let o = ws.run(&["run", "smoke.yaml", "--force", "nope"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force nope: no stage named 'nope'"));
    assert!(!ws.path(".mmots").exists());
}

#[test]
fn maisac_trains_checkpoints_and_four_pursuers_run_from_two() {
    let ws = Ws::new();
    let spec = "name: mq\nseed: 0\nstages:\n  scenario: {kind: scenario, params: {base: simple}}\n  hard:\n    kind: scenario\n    params: {base: complex, overrides: {max_steps: 50}}\n  eval-hard:\n    kind: evaluate\n    inputs: {scenario: hard, model: train}\n    params: {episodes: 1, policy: expert, pursuers: 2}\n  train:\n    kind: maisac\n    inputs: {scenario: scenario}\n    params: {episodes: 3, max_steps: 80, hidden: 32, warmup: 60, batch: 32, replay: 2000}\n  expert:\n    kind: rollout\n    inputs: {scenario: scenario, model: train}\n    params: {episodes: 1, policy: expert, pursuers: 4, max_steps: 60, dataset: mq-expert}\n  eval:\n    kind: evaluate\n    inputs: {scenario: scenario, model: train}\n    params: {episodes: 2, policy: suboptimal, evader_policy: scripted, pursuers: 4, max_steps: 60}\n";
    std::fs::write(ws.path("mq.yaml"), spec).unwrap();
    let out = ws.ok(&["run", "mq.yaml"]);
    assert_eq!(ran_cached(&out), (6, 0), "{out}");
    let hard = ws.ok(&["outputs", "mq.yaml"]);
    let path = hard.lines().find(|l| l.starts_with("hard ")).unwrap().split_whitespace().last().unwrap().to_string();
    let sc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(ws.path(&path)).unwrap()).unwrap();
    assert_eq!(
        (sc["name"].as_str(), sc["max_steps"].as_u64()),
        (Some("complex"), Some(50)),
        "a stage's own scenario block"
    );
    let lock: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(ws.path("mq.lock")).unwrap()).unwrap();
    let train = lock["instances"].as_array().unwrap().iter().find(|i| i["id"] == "train").unwrap();
    let files: Vec<&String> = train["outputs"].as_object().unwrap().keys().collect();
    for f in [
        "history.csv",
        "model.json",
        "expert-pursuer_0.safetensors",
        "expert-evader_1.safetensors",
        "suboptimal-pursuer_1.safetensors",
    ] {
        assert!(files.iter().any(|x| *x == f), "{f} missing from {files:?}");
    }
    let show: serde_json::Value = serde_json::from_str(&ws.ok(&["datasets", "show", "mq-expert"])).unwrap();
    assert_eq!(show["info"]["pursuers"], 4);
    assert_eq!(show["info"]["policy"]["pursuer"], "expert");
    // Training is deterministic: a fresh store gives the same bytes.
    let digest = train["output_digest"].clone();
    std::fs::remove_dir_all(ws.path(".mmots")).unwrap();
    ws.ok(&["run", "mq.yaml", "--quiet"]);
    let lock: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(ws.path("mq.lock")).unwrap()).unwrap();
    let again = lock["instances"].as_array().unwrap().iter().find(|i| i["id"] == "train").unwrap();
    assert_eq!(again["output_digest"], digest);
    // A trained policy without its model is refused before anything runs.
    let bad = spec.replace(
        "inputs: {scenario: scenario, model: train}\n    params: {episodes: 2",
        "inputs: {scenario: scenario}\n    params: {episodes: 2",
    );
    std::fs::write(ws.path("bad.yaml"), bad).unwrap();
    let o = ws.run(&["run", "bad.yaml"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("stages.eval.inputs: these params need input 'model'"));
}
