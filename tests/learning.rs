//! The learning chain through the pipeline, at a tiny scale: MAISAC, an expert data set, MAIDT,
//! BC and CQL on it, evaluations with 1 and 4 pursuers, and a report. Checks that a warm run
//! reruns nothing and republishes the same report bytes, that a fresh store gives the same
//! weights, that every instance records the numeric environment it ran under, and that `mmots
//! verify` recomputes an instance and names one whose locked digest is not what it computes.

mod common;

use std::path::Path;
use std::process::Command;

const SPEC: &str = include_str!("../experiments/tiny.yaml");

fn mmots(dir: &Path, args: &[&str]) -> String {
    mmots_env(dir, args, &[])
}

/// `mmots` with extra environment variables.
fn mmots_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(dir)
        .args(args)
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .env_remove("MMOTS_NUMERIC")
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "mmots {args:?} failed:\n{out}\n{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Every manifest of the store in `dir`.
fn manifests(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_dir(dir.join(".mmots/actions"))
        .unwrap()
        .map(|e| serde_json::from_slice(&std::fs::read(e.unwrap().path()).unwrap()).unwrap())
        .collect()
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
    // Started with another numeric environment than the reproducible mode's: the binary sets
    // its own before libtorch works.
    let cold = mmots_env(
        ws.path(),
        &["run", "tiny.yaml"],
        &[("MKL_CBWR", "AUTO"), ("ATEN_CPU_CAPABILITY", "avx2"), ("OMP_NUM_THREADS", "2")],
    );
    assert!(cold.contains("0 failed"), "{cold}");
    // Every instance records where it ran; the libtorch ones carry the mode in their key.
    for m in manifests(ws.path()) {
        let env = &m["environment"];
        assert_eq!(env["mode"], "reproducible", "{m}");
        assert_eq!(env["mkl_cbwr"], "COMPATIBLE", "{m}");
        assert_eq!(env["aten_capability"], "DEFAULT", "{m}");
        assert_eq!(env["threads"], 1, "{m}");
        let torch = matches!(m["material"]["kind"].as_str(), Some("maisac" | "offline"))
            || m["material"]["params"]["policy"].as_str().is_some_and(|p| p != "scripted" && p != "random");
        assert_eq!(m["material"]["numeric"]["mode"].as_str() == Some("reproducible"), torch, "{m}");
    }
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

    // `verify` recomputes an instance from its stored inputs and finds the locked bytes...
    let v = mmots(ws.path(), &["verify", "tiny.yaml", "--only", "maidt", "--quiet"]);
    assert!(v.lines().any(|l| l.starts_with("maidt ") && l.ends_with(" same")), "{v}");
    assert!(v.contains("1 instance(s) recomputed"), "{v}");
    // ... and names an instance whose locked digest is not what it computes, and fails.
    let mut lock: serde_json::Value = serde_json::from_str(&a).unwrap();
    let entry = lock["instances"].as_array_mut().unwrap().iter_mut().find(|i| i["id"] == "maidt").unwrap();
    entry["output_digest"] = serde_json::json!("0".repeat(64));
    std::fs::write(ws.path().join("tiny.lock"), serde_json::to_string_pretty(&lock).unwrap()).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(ws.path())
        .args(["verify", "tiny.yaml", "--only", "maidt", "--quiet"])
        .output()
        .unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(!o.status.success(), "{out}");
    assert!(err.contains("the first: maidt"), "{err}");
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
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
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

/// The first three columns of a `selection.csv` (an integer and two numbers), without the header.
fn first_three_columns(csv: &str) -> Vec<(u32, f64, f64)> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect()
}

#[test]
fn the_expert_picked_by_playing_is_the_best_candidate() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("select.yaml"), SELECT).unwrap();
    mmots(ws.path(), &["run", "select.yaml", "--quiet"]);
    let csv = std::fs::read_to_string(output(ws.path(), "select.yaml", "train", "selection.csv")).unwrap();
    let rows = first_three_columns(&csv);
    let episodes: Vec<u32> = rows.iter().map(|r| r.0).collect();
    // Every second checkpoint, and every training record (the first episode is one).
    for e in [0, 1, 3] {
        assert!(episodes.contains(&e), "candidate {e} missing: {csv}");
    }
    let card: serde_json::Value =
        serde_json::from_slice(&std::fs::read(output(ws.path(), "select.yaml", "train", "model.json")).unwrap())
            .unwrap();
    let best = rows.iter().fold(rows[0], |b, r| if r.2 > b.2 { *r } else { b });
    assert_eq!(card["type"], "maisac", "the card names its kind of model: {card}");
    assert_eq!(card["expert"][0].as_u64(), Some(best.0 as u64), "{card}\n{csv}");
    assert_eq!(card["selection"]["candidates"].as_array().map(Vec::len), Some(rows.len()), "{card}");
    assert_eq!(card["selection"]["picked"].as_u64(), Some(best.0 as u64), "{card}");
    assert!((card["selection"]["reward"].as_f64().unwrap() - best.2).abs() < 1e-3, "{card}");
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

const OFFLINE_SELECT: &str = r#"
name: offline-select
seed: 3
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  data:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 3, policy: scripted, pursuers: 2, max_steps: 60}
  picked:
    kind: offline
    inputs: {data: data, selection: scenario}
    params:
      {algo: maidt, steps: 150, batch: 8, context: 4, width: 16, layers: 1, roles: [pursuer],
       select: {every: 50, episodes: 2, pursuers: [1, 2], max_steps: 40, score: capture}}
  last:
    kind: offline
    inputs: {data: data}
    params: {algo: maidt, steps: 150, batch: 8, context: 4, width: 16, layers: 1, roles: [pursuer]}
"#;

#[test]
fn the_offline_model_picked_by_playing_is_the_best_candidate() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("pick.yaml"), OFFLINE_SELECT).unwrap();
    mmots(ws.path(), &["run", "pick.yaml", "--quiet"]);
    let read = |inst: &str, file: &str| std::fs::read(output(ws.path(), "pick.yaml", inst, file)).unwrap();
    let csv = String::from_utf8(read("picked", "selection.csv")).unwrap();
    let rows = first_three_columns(&csv);
    // Every 50 steps, the last included.
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), [50, 100, 150], "{csv}");
    // The first of the highest capture rate, ties by the higher reward.
    let best = rows.iter().fold(rows[0], |b, r| if r.1 > b.1 || (r.1 == b.1 && r.2 > b.2) { *r } else { b });
    let card: serde_json::Value = serde_json::from_slice(&read("picked", "model.json")).unwrap();
    assert_eq!((&card["type"], &card["settings"]["algo"]), (&"offline".into(), &"maidt".into()), "{card}");
    assert_eq!(card["selection"]["picked"].as_u64(), Some(best.0 as u64), "{card}\n{csv}");
    assert_eq!(card["selection"]["candidates"], serde_json::json!([50, 100, 150]), "{card}");
    assert_eq!(card["selection"]["score"], "capture", "{card}");
    assert!((card["selection"]["capture"].as_f64().unwrap() - best.1).abs() < 1e-6, "{card}");
    // The training is the one without `select`: the same loss curve; the written networks
    // are the last step's exactly when that step was picked.
    assert_eq!(read("picked", "loss.csv"), read("last", "loss.csv"));
    let last_card: serde_json::Value = serde_json::from_slice(&read("last", "model.json")).unwrap();
    assert!(last_card.get("selection").is_none(), "{last_card}");
    for net in ["maidt-pursuer_0.safetensors", "maidt-pursuer_1.safetensors"] {
        assert_eq!(read("picked", net) == read("last", net), best.0 == 150, "{net}: picked step {}\n{csv}", best.0);
    }
    // A learner without candidates, and a step count the training cannot keep, are refused
    // with their key paths before anything runs.
    for (from, to, key, what) in [
        (
            "algo: maidt, steps: 150, batch: 8, context: 4, width: 16, layers: 1, roles: [pursuer],\n       select",
            "algo: bc, steps: 150, batch: 8, roles: [pursuer],\n       select",
            "stages.picked.params.select",
            "not a setting of bc",
        ),
        ("every: 50,", "every: 30,", "stages.picked.params.select.every", "multiple of 50"),
    ] {
        let bad = OFFLINE_SELECT.replace(from, to);
        assert_ne!(bad, OFFLINE_SELECT);
        std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
            .current_dir(ws.path())
            .args(["run", "bad.yaml", "--store", "bad-store"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("bad.yaml") && err.contains(key) && err.contains(what), "{err}");
        assert!(!ws.path().join("bad-store").exists(), "nothing ran");
    }
}

const EXTRA_DATA: &str = r#"
name: extra-data
seed: 3
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  scripted:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 2, policy: scripted, pursuers: 2, max_steps: 60}
  random:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 3, policy: random, pursuers: 2, max_steps: 60}
  alone:
    kind: offline
    inputs: {data: scripted}
    params: {algo: bc, steps: 20, batch: 8, hidden: 8, roles: [pursuer]}
  other:
    kind: offline
    inputs: {data: random}
    params: {algo: bc, steps: 20, batch: 8, hidden: 8, roles: [pursuer]}
  both:
    kind: offline
    inputs: {data: scripted, extra_data: random}
    params: {algo: bc, steps: 20, batch: 8, hidden: 8, roles: [pursuer]}
"#;

#[test]
fn an_offline_learner_learns_from_a_second_data_set_of_the_same_game() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("extra.yaml"), EXTRA_DATA).unwrap();
    mmots(ws.path(), &["run", "extra.yaml", "--quiet"]);
    let card = |inst: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(output(ws.path(), "extra.yaml", inst, "model.json")).unwrap()).unwrap()
    };
    let (alone, other, both) = (card("alone"), card("other"), card("both"));
    assert!(alone.get("extra_data").is_none(), "{alone}");
    assert_eq!(both["data"], alone["data"], "the first data set is `data`");
    assert_eq!(both["extra_data"], other["data"], "the second is named as `extra_data`");
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    // Each vehicle's best episode is the better of the two sets' best, and its observation
    // mean lies between theirs: both sets' rows were learnt from.
    for i in 0..2 {
        let best = num(&both["best_returns"][i]);
        assert_eq!(best, num(&alone["best_returns"][i]).max(num(&other["best_returns"][i])), "vehicle {i}");
        let mean =
            |c: &serde_json::Value| c["norms"][i]["mean"].as_array().unwrap().iter().map(num).collect::<Vec<_>>();
        let (a, o, b) = (mean(&alone), mean(&other), mean(&both));
        for k in 0..a.len() {
            let (lo, hi) = (a[k].min(o[k]), a[k].max(o[k]));
            assert!(b[k] >= lo - 1e-4 && b[k] <= hi + 1e-4, "vehicle {i} entry {k}: {} not in [{lo}, {hi}]", b[k]);
        }
        assert!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-3), "vehicle {i}: the mean is the first set's alone");
    }
    // A second data set of another game (three pursuers) is refused with the input's name and
    // its file, and nothing is published for the stage.
    let bad = EXTRA_DATA.replace(
        "params: {episodes: 3, policy: random, pursuers: 2, max_steps: 60}",
        "params: {episodes: 3, policy: random, pursuers: 3, max_steps: 60}",
    );
    assert_ne!(bad, EXTRA_DATA);
    std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(ws.path())
        .args(["run", "bad.yaml", "--quiet"])
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("inputs.extra_data") && err.contains("another scenario") && err.contains(".mmots/blobs/"),
        "{err}"
    );
    let listing = mmots(ws.path(), &["outputs", "bad.yaml"]);
    assert!(!listing.lines().any(|l| l.starts_with("both ")), "{listing}");
}

#[test]
fn a_training_killed_mid_way_resumes_from_its_checkpoint_with_the_same_bytes() {
    let whole = tempfile::tempdir().unwrap();
    std::fs::write(whole.path().join("ck.yaml"), common::RESUMABLE).unwrap();
    mmots(whole.path(), &["run", "ck.yaml", "--quiet"]);
    let want = std::fs::read_to_string(whole.path().join("ck.lock")).unwrap();
    assert!(!whole.path().join(".mmots/checkpoints").read_dir().is_ok_and(|mut d| d.next().is_some()));

    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("ck.yaml"), common::RESUMABLE).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(ws.path())
        .args(["run", "ck.yaml", "--quiet"])
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .env("MMOTS_CHECKPOINT_SECS", "0")
        .spawn()
        .unwrap();
    // Kill it once a checkpoint past the first selection is on disk.
    let ck = ws.path().join(".mmots/checkpoints");
    let started = std::time::Instant::now();
    let episodes_done = || common::checkpointed_episodes(&ws.path().join(".mmots"));
    while episodes_done() < 15 {
        assert!(child.try_wait().unwrap().is_none(), "the training ended before it could be killed");
        assert!(started.elapsed() < std::time::Duration::from_secs(120), "no checkpoint after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at = episodes_done();
    assert!(at < 48, "killed mid-way");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(ws.path())
        .args(["run", "ck.yaml"])
        .env_remove("MMOTS_STORE")
        .env_remove("MMOTS_REGISTRY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resuming from the checkpoint"), "it resumed (killed after {at} episodes):\n{err}");
    assert_eq!(
        std::fs::read_to_string(ws.path().join("ck.lock")).unwrap(),
        want,
        "the resumed training's artifact differs from the uninterrupted one (killed after {at} episodes)"
    );
    assert!(
        !ck.read_dir().is_ok_and(|mut d| d.next().is_some()),
        "the checkpoint is removed once the artifact is published"
    );
}

/// A training with the quick profile's kind of settings and a stage `like` it that stops at
/// its suboptimal checkpoint (as quick.yaml's `train-suboptimal`), and a rollout of each.
const STOPPED: &str = r#"
name: stopped
seed: 3
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  train:
    kind: maisac
    inputs: {scenario: scenario, selection: scenario}
    params: {episodes: 14, max_steps: 80, hidden: 16, batch: 16, warmup: 40, replay: 1000, games: 3, utd: 0.5,
      learn_evaders: false, stage2_games: 1, shaping: {safety: 400}, shield: {penalty: 10}, suboptimal_at: 0.5,
      select: {episodes: 1, pursuers: [2], every: 4, max_steps: 60}}
  early:
    like: train
    params: {stop: suboptimal}
  data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 2, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 60}
  data-early:
    kind: rollout
    inputs: {scenario: scenario, model: early}
    params: {episodes: 2, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 60}
"#;

#[test]
fn a_training_stopped_at_its_suboptimal_checkpoint_gives_that_checkpoints_bytes() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("stopped.yaml"), STOPPED).unwrap();
    mmots(ws.path(), &["run", "stopped.yaml", "--quiet"]);
    let read = |inst: &str, file: &str| std::fs::read(output(ws.path(), "stopped.yaml", inst, file)).unwrap();
    // Episode floor(0.5 x 13) = 6 is in the third round of 3 games, so the stop is after 9.
    let card: serde_json::Value = serde_json::from_slice(&read("early", "model.json")).unwrap();
    assert_eq!(card["suboptimal"][0], 6, "{card}");
    assert!(card.get("expert").is_none() && card.get("selection").is_none(), "no expert: {card}");
    let whole: serde_json::Value = serde_json::from_slice(&read("train", "model.json")).unwrap();
    assert_eq!(whole["suboptimal"], card["suboptimal"], "{whole}");
    for p in ["pursuer_0", "pursuer_1"] {
        let f = format!("suboptimal-{p}.safetensors");
        assert!(read("early", &f) == read("train", &f), "{f} differs from the whole training's");
    }
    assert!(read("data-early", "data.parquet") == read("data", "data.parquet"));
    // Its history is the whole training's first 9 episodes.
    let (h, w) = (
        String::from_utf8(read("early", "history.csv")).unwrap(),
        String::from_utf8(read("train", "history.csv")).unwrap(),
    );
    assert_eq!(h.lines().count(), 1 + 9, "{h}");
    assert!(w.starts_with(&h) && w.lines().count() == 1 + 14, "{h}\n{w}");
    let listing = mmots(ws.path(), &["outputs", "stopped.yaml"]);
    assert!(!listing.lines().any(|l| l.starts_with("early ") && l.contains("expert-")), "{listing}");
    // Its expert is asked for by name, and refused.
    let bad = STOPPED.replace(
        "model: early}\n    params: {episodes: 2, policy: suboptimal",
        "model: early}\n    params: {episodes: 2, policy: expert",
    );
    std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "bad.yaml"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("stopped at its suboptimal checkpoint") && err.contains("data-early"),
        "{err}"
    );
}

const DISTILL: &str = r#"
name: distilled
seed: 4
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  train:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 6, max_steps: 80, hidden: 16, batch: 16, warmup: 40, replay: 1000, games: 3, utd: 0.5,
      learn_evaders: false, suboptimal_at: 0.5}
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params: {rounds: 2, episodes: 1, pursuers: [1, 3], max_steps: 60, steps: 40, batch: 16}
  weighted:
    like: distill
    params: {corrected_weight: 4}
  near:
    like: distill
    params: {near_teammates: {episodes: 1, min: 8, max: 25}}
  far:
    like: distill
    params: {far_teacher: {distance: 1}}
  far-none:
    like: distill
    params: {far_teacher: {distance: 10000}}
  floor:
    like: distill
    params: {far_speed: {distance: 1, min: 3.0}}
  floor-none:
    like: distill
    params: {far_speed: {distance: 10000, min: 3.0}}
  wide:
    like: distill
    params: {student_hidden: 24}
  barrier:
    like: distill
    params: {barrier_weight: 100}
  reroll:
    like: distill
    params: {reroll: 1}
  widened:
    like: distill
    params: {student_hidden: 24, student_init: widened}
  wide-data:
    kind: rollout
    inputs: {scenario: scenario, model: wide}
    params: {episodes: 1, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 60}
  wide-suboptimal:
    kind: rollout
    inputs: {scenario: scenario, model: wide}
    params: {episodes: 1, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 60}
  off:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params: {rounds: 0}
  data:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 1, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 60}
"#;

/// `distill`: the student's actors are the expert's fitted to the filtered expert (other
/// bytes, the card's record, a row a round), the suboptimal actors pass through, the distilled
/// model plays as an expert; `corrected_weight` repeats the corrected rows; `near_teammates`
/// adds games; `barrier_weight` changes the fit alone; `reroll` is another draw;
/// `far_teacher` hands the far pursuers to the scripted teacher, and one beyond every game is
/// the plain distillation; `far_speed` raises the far teacher's speed, and one beyond every
/// game is the plain distillation; a floor above the top speed is refused; `student_hidden`
/// fits fresh (or, `student_init: widened`, the expert's widened) students of another width,
/// which play as the expert while the suboptimal actors keep the training's; with `rounds: 0`
/// every file is the training's, byte for byte; a model with no expert is refused by name.
#[test]
fn a_distilled_expert_is_the_fitted_student_and_rounds_0_pass_the_model_through() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("distilled.yaml"), DISTILL).unwrap();
    mmots(ws.path(), &["run", "distilled.yaml", "--quiet"]);
    let read = |inst: &str, file: &str| std::fs::read(output(ws.path(), "distilled.yaml", inst, file)).unwrap();
    for p in ["pursuer_0", "pursuer_1"] {
        let (e, s) = (format!("expert-{p}.safetensors"), format!("suboptimal-{p}.safetensors"));
        assert!(read("distill", &e) != read("train", &e), "{e}: the student is the teacher");
        assert!(read("distill", &s) == read("train", &s), "{s} changed");
        assert!(read("off", &e) == read("train", &e) && read("off", &s) == read("train", &s), "rounds 0 changed {p}");
    }
    assert!(read("off", "model.json") == read("train", "model.json"));
    let card: serde_json::Value = serde_json::from_slice(&read("distill", "model.json")).unwrap();
    let trained: serde_json::Value = serde_json::from_slice(&read("train", "model.json")).unwrap();
    let d = &card["distilled"];
    assert_eq!(d["rounds"].as_u64(), Some(2), "{card}");
    assert!(!card.to_string().contains("\"train\""), "an output names no input instance: {card}");
    assert!(d["samples"].as_array().unwrap().iter().all(|n| n.as_u64().unwrap() > 0), "{card}");
    assert_eq!(card["expert"], trained["expert"], "the teacher's episode stays the expert's");
    let csv = String::from_utf8(read("distill", "distill.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2, "{csv}");
    assert_eq!(String::from_utf8(read("off", "distill.csv")).unwrap().lines().count(), 1);
    assert!(!read("data", "data.parquet").is_empty());
    // `corrected_weight: 4`: round 0 plays the teacher in the same games, so its set is the
    // plain one with each corrected row three times more.
    let round0_cols = |inst: &str, names: &[&str]| -> Vec<f64> {
        let csv = String::from_utf8(read(inst, "distill.csv")).unwrap();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let row: Vec<f64> = csv.lines().nth(1).unwrap().split(',').map(|x| x.parse().unwrap()).collect();
        names.iter().map(|name| row[head.iter().position(|h| h == name).unwrap()]).collect()
    };
    let round0 = |inst: &str| -> (f64, f64) {
        let c = round0_cols(inst, &["samples", "corrected_share"]);
        (c[0], c[1])
    };
    let ((plain, share), (weighted, share_w)) = (round0("distill"), round0("weighted"));
    assert_eq!(share, share_w, "round 0 plays the same games");
    assert!(share > 0.0, "the filter corrected nothing in round 0: the test's game says nothing");
    assert_eq!(weighted - plain, 3.0 * (plain * share).round(), "plain {plain}, weighted {weighted}, share {share}");
    let wcard: serde_json::Value = serde_json::from_slice(&read("weighted", "model.json")).unwrap();
    assert_eq!(wcard["distilled"]["corrected_weight"], 4, "{wcard}");
    assert!(d.get("corrected_weight").is_none(), "the default weight is not recorded: {card}");
    assert!(read("weighted", "expert-pursuer_0.safetensors") != read("distill", "expert-pursuer_0.safetensors"));
    // `near_teammates`: one more game a round (3 pursuers; none with 1), so more rows, and the
    // card says so.
    let (games, near_games) = (round0_cols("distill", &["games"])[0], round0_cols("near", &["games"])[0]);
    assert_eq!((games, near_games), (2.0, 3.0));
    assert!(round0_cols("near", &["samples"])[0] > plain);
    let ncard: serde_json::Value = serde_json::from_slice(&read("near", "model.json")).unwrap();
    assert_eq!(ncard["distilled"]["near_teammates"]["max"], 25.0, "{ncard}");
    assert!(d.get("near_teammates").is_none(), "{card}");
    // A far lever from 1 m changes round 0's games and the student, and records the share of
    // the steps it changed; from 10 km it changes none, and the student and `distill.csv` are
    // the plain distillation's, byte for byte; the plain card records neither.
    let far_lever = |near: &str, off: &str, share: &str, least: f64| {
        let c: serde_json::Value = serde_json::from_slice(&read(near, "model.json")).unwrap();
        let s = c["distilled"][share].as_f64().unwrap();
        assert!(s > least && s <= 1.0, "{near}: {c}");
        assert!(read(near, "expert-pursuer_0.safetensors") != read("distill", "expert-pursuer_0.safetensors"));
        assert_ne!(round0_cols(near, &["mean_reward"]), round0_cols("distill", &["mean_reward"]));
        let none: serde_json::Value = serde_json::from_slice(&read(off, "model.json")).unwrap();
        assert_eq!(none["distilled"][share], 0.0, "{none}");
        for p in ["pursuer_0", "pursuer_1"] {
            let e = format!("expert-{p}.safetensors");
            assert!(read(off, &e) == read("distill", &e), "{off}: {e}: no row changed, yet another student");
        }
        assert!(read(off, "distill.csv") == read("distill", "distill.csv"), "{off}");
        assert!(d.get(share).is_none(), "{card}");
        c
    };
    // `far_teacher`: from 1 m the scripted pursuer teaches (nearly) every step.
    let fcard = far_lever("far", "far-none", "far_share", 0.9);
    assert_eq!(fcard["distilled"]["far_teacher"]["distance"], 1.0, "{fcard}");
    assert!(d.get("far_teacher").is_none(), "{card}");
    // `far_speed`: from 1 m at the top speed the floor raises every speed command below it.
    let scard = far_lever("floor", "floor-none", "floored_share", 0.05);
    assert_eq!(scard["distilled"]["far_speed"]["min"], 3.0, "{scard}");
    assert!(d.get("far_speed").is_none(), "{card}");
    // `student_hidden: 24`: fresh students of width 24 (the training's is 16), recorded as
    // the expert's width; they play, and so do the suboptimal actors of width 16.
    let wcard: serde_json::Value = serde_json::from_slice(&read("wide", "model.json")).unwrap();
    assert_eq!((wcard["expert_hidden"].as_i64(), wcard["hidden"].as_i64()), (Some(24), Some(16)), "{wcard}");
    assert_eq!(wcard["distilled"]["student_hidden"], 24, "{wcard}");
    assert!(card.get("expert_hidden").is_none() && d.get("student_hidden").is_none(), "{card}");
    let wide = read("wide", "expert-pursuer_0.safetensors");
    assert!(wide.len() > read("distill", "expert-pursuer_0.safetensors").len(), "a wider student is larger");
    assert!(!read("wide-data", "data.parquet").is_empty() && !read("wide-suboptimal", "data.parquet").is_empty());
    // `student_init: widened`: the students start as the teachers widened to 24 units, acting
    // as they do, so round 0's fit starts from the copies' loss; a fresh student does not.
    let vcard: serde_json::Value = serde_json::from_slice(&read("widened", "model.json")).unwrap();
    assert_eq!(
        (vcard["expert_hidden"].as_i64(), vcard["distilled"]["student_init"].as_str()),
        (Some(24), Some("widened"))
    );
    assert!(wcard["distilled"].get("student_init").is_none(), "{wcard}");
    let start = |inst: &str| round0_cols(inst, &["loss_before"])[0];
    let (copies, widened, fresh) = (start("distill"), start("widened"), start("wide"));
    assert!((widened - copies).abs() <= 1e-4 * copies.max(1e-3), "copies {copies}, widened {widened}");
    assert!((fresh - copies).abs() > 1e-3, "copies {copies}, fresh {fresh}");
    assert!(read("widened", "expert-pursuer_0.safetensors") != wide, "widened and fresh students are other weights");
    // `barrier_weight`: the same round-0 games and set (the teacher plays them), another fit,
    // so other students; the card records the weight, the plain card nothing.
    let bcard: serde_json::Value = serde_json::from_slice(&read("barrier", "model.json")).unwrap();
    assert_eq!(bcard["distilled"]["barrier_weight"], 100.0, "{bcard}");
    assert!(d.get("barrier_weight").is_none(), "{card}");
    let cols = ["mean_reward", "samples", "loss_before"];
    assert_eq!(round0_cols("barrier", &cols), round0_cols("distill", &cols));
    assert!(read("barrier", "expert-pursuer_0.safetensors") != read("distill", "expert-pursuer_0.safetensors"));
    // `reroll: 1`: other games from round 0 on (seeds 100 000 000 on), so another student; the
    // card records the draw and where its games' seeds start.
    let rcard: serde_json::Value = serde_json::from_slice(&read("reroll", "model.json")).unwrap();
    assert_eq!(
        (rcard["distilled"]["reroll"].as_u64(), rcard["distilled"]["seed_offset"].as_u64()),
        (Some(1), Some(104_000_000))
    );
    assert_eq!(d["seed_offset"].as_u64(), Some(4_000_000), "{card}");
    assert!(d.get("reroll").is_none(), "{card}");
    assert_ne!(round0_cols("reroll", &["mean_reward"]), round0_cols("distill", &["mean_reward"]));
    assert!(read("reroll", "expert-pursuer_0.safetensors") != read("distill", "expert-pursuer_0.safetensors"));
    let fast = DISTILL.replace("{far_speed: {distance: 1, min: 3.0}}", "{far_speed: {distance: 1, min: 3.5}}");
    assert!(fast.contains("min: 3.5"));
    std::fs::write(ws.path().join("fast.yaml"), fast).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "fast.yaml"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("far_speed.min") && err.contains("top speed"), "{err}");
    // A training stopped at its suboptimal checkpoint has no expert to distil.
    let bad = DISTILL.replace(
        "  distill:\n    kind: distill\n    inputs: {model: train,",
        "  early:\n    like: train\n    params: {stop: suboptimal}\n  distill:\n    kind: distill\n    inputs: {model: early,",
    );
    assert!(bad.contains("model: early"));
    std::fs::write(ws.path().join("bad.yaml"), bad).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmots")).current_dir(ws.path()).args(["run", "bad.yaml"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("has no expert to distil") && err.contains("inputs.model"), "{err}");
}
