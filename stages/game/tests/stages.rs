//! The game's kinds run through the pipeline, without libtorch: a scenario, a scripted rollout
//! registered as a data set, evaluations swept over the number of pursuers and a summary over
//! them; the same bytes on a rerun in a fresh store; trained policies isolated (they run in
//! the worker) and refused here.

use std::sync::atomic::AtomicBool;

use mmots_pipeline::progress::Quiet;
use mmots_pipeline::{plan, Kinds, LocalExecutor, Outcome, RunOptions, RunReport, Runner, SpecFile, Store};
use serde_json::json;

const SPEC: &str = "name: g
seed: 5
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {max_steps: 120}}}
  data:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 2, pursuers: 2, dataset: g-data}
  eval:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 3}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 3, policy: random, evader_policy: scripted, pursuers: 2}
  summary:
    kind: summary
    inputs: {evals: [eval, eval-random]}
sweeps:
  stages.eval.params.pursuers: [1, 3]
";

fn kinds() -> Kinds {
    mmots_game::kinds(&["expert", "suboptimal", "maidt", "bc", "cql"])
}

fn run(dir: &std::path::Path) -> (RunReport, Store) {
    std::fs::write(dir.join("g.yaml"), SPEC).unwrap();
    let k = kinds();
    let p = plan(&SpecFile::read(&dir.join("g.yaml")).unwrap(), None, &k).unwrap();
    let store = Store::open(dir.join("store")).unwrap();
    let cancel = AtomicBool::new(false);
    let r =
        Runner { plan: &p, kinds: &k, store: &store, registry: None, progress: &Quiet, cancel: &cancel, remote: None }
            .run(&LocalExecutor { jobs: 2 }, &RunOptions::default(), None)
            .unwrap();
    (r, store)
}

fn file(store: &Store, r: &RunReport, id: &str, name: &str) -> std::path::PathBuf {
    let i = r.instances.iter().find(|i| i.id == id).unwrap_or_else(|| panic!("no {id}"));
    let m = store.cached(i.key.as_deref().unwrap()).unwrap();
    store.blob_path(&m.outputs[name].sha256)
}

#[test]
fn a_scripted_chain_runs_with_its_declared_files_and_reruns_to_the_same_bytes() {
    let a = tempfile::tempdir().unwrap();
    let (r, store) = run(a.path());
    assert_eq!(r.ran(), 6, "{r:?}");
    assert!(r.instances.iter().all(|i| i.outcome == Outcome::Ran), "{r:?}");
    let data = mmots_traj::read(&file(&store, &r, "data", mmots_game::rollout::DATA.name)).unwrap();
    // Two games of two pursuers and an evader: each vehicle's rows, episode 0 and 1 both there.
    assert!(!data.episode.is_empty() && data.episode.contains(&1), "{} rows", data.episode.len());
    assert_eq!(data.agent.iter().copied().max(), Some(2));
    let csv = std::fs::read_to_string(file(&store, &r, "summary", mmots_game::summary::SUMMARY_CSV.name)).unwrap();
    // A header, and one row for each policy pair and number of pursuers: scripted with 1 and 3,
    // random with 2.
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.lines().skip(1).any(|l| l.contains("random")), "{csv}");
    let b = tempfile::tempdir().unwrap();
    let (r2, store2) = run(b.path());
    for i in &r.instances {
        let (m1, m2) = (store.cached(i.key.as_deref().unwrap()).unwrap(), {
            let j = r2.instances.iter().find(|j| j.id == i.id).unwrap();
            store2.cached(j.key.as_deref().unwrap()).unwrap()
        });
        assert_eq!(m1.output_digest, m2.output_digest, "{}", i.id);
    }
}

#[test]
fn trained_policies_are_isolated_and_cannot_run_in_this_process() {
    let k = kinds();
    for kind in ["rollout", "evaluate"] {
        let kd = k.get(kind).unwrap();
        let scripted = kd.resolve(&json!({"episodes": 1})).unwrap();
        let expert = kd.resolve(&json!({"episodes": 1, "policy": "expert"})).unwrap();
        assert!(!kd.isolated(&scripted) && !kd.numeric(&scripted), "{kind}");
        assert!(kd.isolated(&expert) && kd.numeric(&expert), "{kind}");
        assert_eq!(kd.required_inputs(&expert), vec!["scenario", "model"], "{kind}");
    }
    // A spec with a trained policy and no model input is refused before anything runs.
    let dir = tempfile::tempdir().unwrap();
    let spec = SPEC.replace("params: {episodes: 3}\n", "params: {episodes: 3, policy: maidt}\n");
    std::fs::write(dir.path().join("g.yaml"), spec).unwrap();
    let e = plan(&SpecFile::read(&dir.path().join("g.yaml")).unwrap(), None, &k).unwrap_err().to_string();
    assert!(e.contains("stages.eval.inputs") && e.contains("need input 'model'"), "{e}");
}
