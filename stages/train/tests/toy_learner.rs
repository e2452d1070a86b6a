//! A new offline learner through exactly the seam docs/architecture.md describes: one module
//! on each side of the libtorch line (here both in this file), each registered by one line,
//! and nothing else of the workspace touched. The toy learner plays its data's mean action;
//! a spec trains it on a scripted rollout and evaluates it by its name, and its card, loss and
//! networks are where the kind says.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use mmots_kinds::offline::{Contract, LearnerParams, OfflineParams};
use mmots_learn::maisac::to_command;
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_pipeline::progress::Quiet;
use mmots_pipeline::{plan, LocalExecutor, Outcome, ParamError, RunOptions, Runner, SpecFile, Store};
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env, Role};
use mmots_train::batched::DtCache;
use mmots_train::learners::{fields, Built, Learner, Registration, StepHook};
use serde::{Deserialize, Serialize};
use serde_json::Value;

// ---- The planning side (what would be `stages/kinds/src/offline/toy.rs`). ----

/// The toy's params.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ToyParams {
    steps: u32,
    /// The mean action times this.
    #[serde(default = "one")]
    gain: f64,
    #[serde(default)]
    roles: Option<Vec<Role>>,
}

fn one() -> f64 {
    1.0
}

static TOY_CONTRACT: Contract = Contract { name: "toy", settings: &["steps", "gain", "roles"], parse: parse_toy };

fn parse_toy(v: &Value) -> Result<Box<dyn LearnerParams>, ParamError> {
    let p: ToyParams = serde_json::from_value(v.clone()).map_err(ParamError::from_serde)?;
    if !(p.gain.is_finite() && (0.0..=1.0).contains(&p.gain)) {
        return Err(ParamError::new("gain", format!("expected 0..=1, found {}", p.gain)));
    }
    Ok(Box::new(p))
}

impl LearnerParams for ToyParams {
    fn steps(&self) -> u32 {
        self.steps
    }
    fn roles(&self) -> Option<&[Role]> {
        self.roles.as_deref()
    }
    fn to_value(&self) -> Value {
        // Declared: nothing enters the key at its default (the toy has no earlier keys).
        mmots_pipeline::key_params(self, &[])
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

// ---- The training side (what would be `stages/train/src/learners/toy.rs`). ----

static TOY: Registration = Registration { contract: &TOY_CONTRACT, from_params, load };

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ToyConfig {
    steps: u32,
    gain: f64,
}

fn from_params(p: &OfflineParams, _: i64) -> Built {
    let t: &ToyParams = p.get().ok_or("toy: params of another learner")?;
    Ok(Box::new(ToyConfig { steps: t.steps, gain: t.gain }))
}

fn load(v: Value) -> Built {
    Ok(Box::new(serde_json::from_value::<ToyConfig>(v).map_err(|e| e.to_string())?))
}

impl Learner for ToyConfig {
    fn settings(&self) -> Vec<(String, Value)> {
        fields(self)
    }
    fn train(&self, data: &OfflineData, _: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String> {
        let n = data.act_dim;
        let mut sum = vec![0.0f64; n];
        let mut rows = 0usize;
        for t in &data.trajectories {
            for a in t.act.chunks(n) {
                for (s, x) in sum.iter_mut().zip(a) {
                    *s += f64::from(*x);
                }
                rows += 1;
            }
        }
        let mean: Vec<f64> = sum.iter().map(|s| self.gain * s / rows.max(1) as f64).collect();
        let save = |p: &Path| std::fs::write(p, serde_json::to_vec(&mean).unwrap()).map_err(|e| e.to_string());
        save(file)?;
        hook(self.steps, 0.0, &save)?;
        Ok(LossCurve { step: vec![self.steps], loss: vec![0.0] })
    }
    fn policy(
        &self,
        file: &Path,
        _: usize,
        _: Normaliser,
        _: Option<f64>,
        _: &DtCache,
    ) -> Result<Box<dyn Policy + Send>, String> {
        let mean: Vec<f32> = serde_json::from_slice(&std::fs::read(file).map_err(|e| e.to_string())?)
            .map_err(|e| format!("{}: {e}", file.display()))?;
        Ok(Box::new(MeanAction(mean)))
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

struct MeanAction(Vec<f32>);

impl Policy for MeanAction {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        to_command(&self.0, env.limits(env.role(agent)))
    }
}

// ---- The test. ----

const SPEC: &str = "name: toy
seed: 2
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {max_steps: 60}}}
  data:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 2, pursuers: 2, policy: scripted}
  toy:
    kind: offline
    inputs: {data: data}
    params: {algo: toy, steps: 5, gain: 0.5, roles: [pursuer]}
  eval:
    kind: evaluate
    inputs: {scenario: scenario, model: toy}
    params: {episodes: 2, pursuers: 2, policy: toy, evader_policy: scripted}
";

#[test]
fn a_toy_learner_plugs_in_with_a_module_on_each_side() {
    mmots_train::learners::register(&TOY); // the one registration line (with TOY_CONTRACT in it)
    let kinds = mmots_train::kinds();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("toy.yaml"), SPEC).unwrap();
    let spec = SpecFile::read(&dir.path().join("toy.yaml")).unwrap();
    let p = plan(&spec, None, &kinds).unwrap();
    // Its params enter the key as every learner's do: `algo` and its fields, defaults filled.
    let toy = p.instances.iter().find(|i| i.id == "toy").unwrap();
    assert_eq!(toy.params["algo"], "toy");
    assert_eq!(toy.params["gain"], 0.5);
    // A setting at its default stays out of the key, with no serde trick.
    let plain = SPEC.replace("gain: 0.5, ", "");
    std::fs::write(dir.path().join("plain.yaml"), plain).unwrap();
    let q = plan(&SpecFile::read(&dir.path().join("plain.yaml")).unwrap(), None, &kinds).unwrap();
    let params = &q.instances.iter().find(|i| i.id == "toy").unwrap().params;
    assert_eq!(params, &serde_json::json!({"algo": "toy", "steps": 5, "roles": ["pursuer"]}));
    // A setting of another learner, and an out-of-range one, are refused by name.
    let bad = SPEC.replace("gain: 0.5", "gain: 0.5, context: 4");
    std::fs::write(dir.path().join("bad.yaml"), bad).unwrap();
    let e = plan(&SpecFile::read(&dir.path().join("bad.yaml")).unwrap(), None, &kinds).unwrap_err().to_string();
    assert!(e.contains("context") && e.contains("not a setting of toy"), "{e}");
    let bad = SPEC.replace("gain: 0.5", "gain: 2");
    std::fs::write(dir.path().join("bad.yaml"), bad).unwrap();
    let e = plan(&SpecFile::read(&dir.path().join("bad.yaml")).unwrap(), None, &kinds).unwrap_err().to_string();
    assert!(e.contains("gain") && e.contains("expected 0..=1, found 2"), "{e}");
    // The planning side without it refuses the learner and its policy.
    let e = plan(&spec, None, &mmots_kinds::contracts()).unwrap_err().to_string();
    assert!(e.contains("unknown variant `toy`"), "{e}");

    let store = Store::open(dir.path().join("store")).unwrap();
    let cancel = AtomicBool::new(false);
    let r = Runner {
        plan: &p,
        kinds: &kinds,
        store: &store,
        registry: None,
        progress: &Quiet,
        cancel: &cancel,
        remote: None,
    }
    .run(&LocalExecutor { jobs: 1 }, &RunOptions::default(), None)
    .unwrap();
    assert!(r.instances.iter().all(|i| i.outcome == Outcome::Ran), "{r:?}");
    let m = |id: &str| store.cached(r.instances.iter().find(|i| i.id == id).unwrap().key.as_deref().unwrap()).unwrap();
    let t = m("toy");
    for f in ["model.json", "loss.csv", "toy-pursuer_0.safetensors", "toy-pursuer_1.safetensors"] {
        assert!(t.outputs.contains_key(f), "{f}: {:?}", t.outputs.keys().collect::<Vec<_>>());
    }
    let card: Value =
        serde_json::from_slice(&std::fs::read(store.blob_path(&t.outputs["model.json"].sha256)).unwrap()).unwrap();
    assert_eq!(card["settings"], serde_json::json!({"algo": "toy", "steps": 5, "gain": 0.5}), "{card}");
    // The evaluation played the toy's mean action: 2 games of 2 pursuers, labelled by its name.
    let table = mmots_game::table::read(&store.blob_path(&m("eval").outputs["eval.parquet"].sha256)).unwrap();
    assert_eq!(table.len(), 2);
    assert!(table.iter().all(|row| row.policy == "toy" && row.pursuers == 2), "{table:?}");
}
