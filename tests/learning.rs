//! The learning chain through the pipeline, at a tiny scale: MAISAC, an expert data set, MAIDT,
//! BC and CQL on it, evaluations with 1 and 4 pursuers, and a report. Checks that a warm run
//! reruns nothing and republishes the same report bytes, and that a fresh store gives the same
//! weights.

use std::path::Path;
use std::process::Command;

const SPEC: &str = r#"
name: tiny
seed: 3
scenario: {base: simple, overrides: {spawn: {min_separation: 40}}}
stages:
  scenario: {kind: scenario}
  train:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 2, max_steps: 80, hidden: 16, batch: 16, warmup: 40, replay: 1000}
  data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 2, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 80, dataset: tiny-expert}
  maidt:
    kind: offline
    inputs: {data: data}
    params: {algo: maidt, steps: 6, batch: 4, context: 4, width: 16, layers: 1}
  bc:
    kind: offline
    inputs: {data: data}
    params: {algo: bc, steps: 20, hidden: 16, batch: 16}
  cql:
    kind: offline
    inputs: {data: data}
    params: {algo: cql, steps: 5, hidden: 16, batch: 16}
  eval-maidt:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt}
    params: {episodes: 2, policy: maidt, evader_policy: scripted, max_steps: 60}
  eval-bc:
    kind: evaluate
    inputs: {scenario: scenario, model: bc}
    params: {episodes: 2, policy: bc, evader_policy: scripted, max_steps: 60, filter: true}
  eval-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql}
    params: {episodes: 2, policy: cql, evader_policy: scripted, max_steps: 60}
  tracks:
    kind: rollout
    inputs: {scenario: scenario, model: maidt}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 60}
  report:
    kind: report
    inputs: {histories: [train], losses: [maidt, bc, cql], evals: [eval-maidt, eval-bc, eval-cql], tracks: [tracks]}
    params: {title: Tiny, smooth: 1, bootstrap: 200}
sweeps:
  stages.eval-maidt.params.pursuers: [1, 4]
  stages.eval-bc.params.pursuers: [1, 4]
  stages.eval-cql.params.pursuers: [1, 4]
"#;

fn mmots(dir: &Path, args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(dir)
        .args(args)
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "mmots {args:?} failed:\n{out}\n{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn the_chain_runs_reports_and_reruns_warm_with_the_same_bytes() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("tiny.yaml"), SPEC).unwrap();
    let cold = mmots(ws.path(), &["run", "tiny.yaml"]);
    assert!(cold.contains("0 failed"), "{cold}");
    let report = ws.path().join("reports/tiny");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    for want in [
        "# Tiny",
        "## Learning curves",
        "## Training losses",
        "## Evaluation",
        "## Trajectories",
        "## Beside the paper",
    ] {
        assert!(md.contains(want), "report lacks {want}:\n{md}");
    }
    assert!(md.contains("| simple | bc + filter | 4 |"), "{md}");
    for f in ["learning", "loss", "reward-vs-pursuers", "tracks-tracks"] {
        for ext in ["png", "svg"] {
            let p = report.join(format!("{f}.{ext}"));
            assert!(std::fs::metadata(&p).map(|m| m.len() > 1000).unwrap_or(false), "{} missing or empty", p.display());
        }
    }
    let before = files(&report);
    let warm = mmots(ws.path(), &["run", "tiny.yaml"]);
    assert!(warm.lines().any(|l| l.starts_with("0 ran, ")), "{warm}");
    assert_eq!(files(&report), before, "a warm run republishes the same bytes");

    // The same spec in a fresh store: the same weights (every stage's output digest).
    let other = tempfile::tempdir().unwrap();
    std::fs::write(other.path().join("tiny.yaml"), SPEC).unwrap();
    mmots(other.path(), &["run", "tiny.yaml", "--quiet"]);
    let a = std::fs::read_to_string(ws.path().join("tiny.lock")).unwrap();
    let b = std::fs::read_to_string(other.path().join("tiny.lock")).unwrap();
    assert_eq!(a, b, "same spec and seed, same artifacts");
    assert_eq!(files(&other.path().join("reports/tiny")), before);
}

#[test]
fn offline_settings_of_another_learner_are_refused() {
    let ws = tempfile::tempdir().unwrap();
    let bad = SPEC.replace("{algo: bc, steps: 20, hidden: 16, batch: 16}", "{algo: bc, steps: 20, context: 4}");
    std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "bad.yaml"]).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.yaml") && err.contains("stages.bc.params.context") && err.contains("not a setting of bc"),
        "{err}"
    );
    assert!(!ws.path().join(".mmots").exists(), "nothing ran");
}
