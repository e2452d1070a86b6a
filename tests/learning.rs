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
    params: {algo: maidt, steps: 6, batch: 4, context: 4, width: 16, layers: 1, roles: [pursuer]}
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
    // `roles: [pursuer]`: a model per pursuer, none for the evader.
    let listing = mmots(ws.path(), &["outputs", "tiny.yaml"]);
    assert!(listing.contains("maidt-pursuer_1.safetensors") && !listing.contains("maidt-evader_0"), "{listing}");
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

const SELECT: &str = r#"
name: select
seed: 5
scenario: {base: simple, overrides: {spawn: {min_separation: 40}}}
stages:
  scenario: {kind: scenario}
  train:
    kind: maisac
    inputs: {scenario: scenario, selection: scenario}
    params:
      {episodes: 5, max_steps: 60, hidden: 16, batch: 16, warmup: 40, replay: 1000, learn_evaders: false,
       select: {every: 2, episodes: 2, pursuers: [1, 3], max_steps: 50}}
"#;

/// The path in the store of one output file of a spec's last run.
fn output(dir: &Path, spec: &str, instance: &str, file: &str) -> std::path::PathBuf {
    let listing = mmots(dir, &["outputs", spec]);
    let line = listing
        .lines()
        .find(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() >= 2 && w[0] == instance && w[1] == file
        })
        .unwrap_or_else(|| panic!("no {instance} {file} in:\n{listing}"));
    dir.join(line.split_whitespace().last().unwrap())
}

#[test]
fn the_expert_picked_by_playing_is_the_best_candidate() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("select.yaml"), SELECT).unwrap();
    mmots(ws.path(), &["run", "select.yaml", "--quiet"]);
    let csv = std::fs::read_to_string(output(ws.path(), "select.yaml", "train", "selection.csv")).unwrap();
    let rows: Vec<(u32, f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    let episodes: Vec<u32> = rows.iter().map(|r| r.0).collect();
    // Every second checkpoint, and every training record (the first episode is one).
    for e in [0, 1, 3] {
        assert!(episodes.contains(&e), "candidate {e} missing: {csv}");
    }
    let card: serde_json::Value =
        serde_json::from_slice(&std::fs::read(output(ws.path(), "select.yaml", "train", "model.json")).unwrap())
            .unwrap();
    let best = rows.iter().fold(rows[0], |b, r| if r.2 > b.2 { *r } else { b });
    assert_eq!(card["expert"][0].as_u64(), Some(best.0 as u64), "{card}\n{csv}");
    assert_eq!(card["selection"]["candidates"].as_u64(), Some(rows.len() as u64));
    assert!((card["selection"]["expert_reward"].as_f64().unwrap() - best.2).abs() < 1e-3, "{card}");
    assert_eq!(card["selection"]["pursuers"], serde_json::json!([1, 3]), "{card}");
    // Without the scenario it plays in, the spec is refused before anything runs.
    let bad = SELECT.replace("inputs: {scenario: scenario, selection: scenario}", "inputs: {scenario: scenario}");
    std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "bad.yaml"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("bad.yaml") && err.contains("selection"), "{err}");
    // An empty list of pursuers is refused with its key path.
    std::fs::write(ws.path().join("empty.yaml"), SELECT.replace("pursuers: [1, 3]", "pursuers: []")).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "empty.yaml"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("empty.yaml") && err.contains("select.pursuers"), "{err}");
}
