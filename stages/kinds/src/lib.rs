//! The training stages as the pipeline sees them, without libtorch: `maisac`, `ippo`,
//! `offline` and `distill` with their parameters (parsed and checked once, in [`maisac::parse`] and the
//! like), inputs, versions and resources, and the numeric modes libtorch computes in. The
//! command line plans, keys and shows every stage with these; the trainings themselves are
//! `mmots_train`'s, in the worker process, which gives each contract its `run`.

pub mod distill;
pub mod maisac;
pub mod numeric;
pub mod offline;

/// The code identity of the training kinds (part of their keys only): the crate that runs
/// them, `mmots-train`, which shares this crate's (the workspace's) version.
pub const CODE: &str = concat!("mmots-train ", env!("CARGO_PKG_VERSION"));

use std::sync::Arc;

use mmots_game::policy::ModelLoader;

/// The trained policies a game stage may play, by the name its `model` input's loader
/// resolves: a MAISAC run's checkpoints, then every offline learner of `learners`.
pub fn trained_policies(learners: &[&'static offline::Contract]) -> Vec<&'static str> {
    maisac::POLICIES.iter().copied().chain(learners.iter().map(|c| c.name)).collect()
}

/// What the worker adds to the contracts: the trainings' `run`s and the loader of trained
/// policies (both on libtorch, `mmots_train`'s).
pub struct Runs {
    /// `maisac`.
    pub maisac: maisac::Run<maisac::MaisacParams>,
    /// `ippo`.
    pub ippo: maisac::Run<maisac::IppoParams>,
    /// `offline`.
    pub offline: maisac::Run<offline::OfflineParams>,
    /// `distill`.
    pub distill: maisac::Run<distill::DistillParams>,
    /// Opens the trained policies of a `model` input.
    pub loader: Arc<dyn ModelLoader>,
    /// The offline learners the worker trains ([`offline::LEARNERS`], or more).
    pub learners: Vec<&'static offline::Contract>,
}

/// Every stage kind of the game and the trainings, registered once. Without `runs` (the
/// planning process) the trainings, and rollouts and evaluations of trained policies, are
/// isolated: they run in the worker, whose kinds are these with `runs`.
pub fn kinds(runs: Option<Runs>) -> mmots_pipeline::Kinds {
    let learners = runs.as_ref().map_or_else(|| offline::LEARNERS.to_vec(), |r| r.learners.clone());
    let names = trained_policies(&learners);
    mmots_game::with_loader(runs.as_ref().map(|r| r.loader.clone()), &names)
        .with(maisac::MaisacKind { run: runs.as_ref().map(|r| r.maisac) })
        .with(distill::DistillKind { run: runs.as_ref().map(|r| r.distill) })
        .with(maisac::IppoKind { run: runs.as_ref().map(|r| r.ippo) })
        .with(offline::OfflineKind::new(runs.as_ref().map(|r| r.offline), learners))
}

/// Every stage kind as the planning process has them ([`kinds`] without the `run`s).
pub fn contracts() -> mmots_pipeline::Kinds {
    kinds(None)
}

#[cfg(test)]
mod tests {
    use serde_json::{json, Value};

    #[test]
    fn the_planning_side_has_every_kind_and_isolates_the_trainings() {
        let k = super::contracts();
        assert_eq!(k.names(), ["distill", "evaluate", "ippo", "maisac", "offline", "rollout", "scenario", "summary"]);
        for name in ["maisac", "ippo", "offline", "distill"] {
            let kd = k.get(name).unwrap();
            assert!(kd.isolated(&Value::Null) && kd.numeric(&Value::Null), "{name}");
            assert!(!kd.outputs().is_empty(), "{name} declares its files");
        }
        let offline = k.get("offline").unwrap();
        let e = offline.resolve(&json!({"algo": "bc", "steps": 10, "context": 5})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("context", "not a setting of bc"));
        let e = offline.resolve(&json!({"algo": "maidt", "steps": 10, "cql_gap": 5})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("cql_gap", "not a setting of maidt"));
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "cql_gap": 0})).unwrap_err();
        assert_eq!(e.path, "cql_gap");
        let plain = offline.resolve(&json!({"algo": "cql", "steps": 10})).unwrap();
        assert!(plain.get("cql_gap").is_none(), "the fixed weight has no gap: {plain}");
        assert!(plain.get("cql_tau").is_none(), "the default soft update stays out of the key: {plain}");
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "cql_tau": 1.5})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("cql_tau", "expected 0 < cql_tau <= 1, found 1.5"));
        let e = offline.resolve(&json!({"algo": "bc", "steps": 10, "cql_tau": 0.01})).unwrap_err();
        assert_eq!(e.message, "not a setting of bc");
        assert!(plain.get("bc_start").is_none(), "no warm start stays out of the key: {plain}");
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_start": 11})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("bc_start", "expected 1..=10 (steps), found 11"));
        let warm = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_start": 4})).unwrap();
        assert_eq!(warm["bc_start"], 4);
        assert!(warm.get("bc_fit").is_none(), "the likelihood fit stays out of the key: {warm}");
        let mse = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_start": 4, "bc_fit": "mse"})).unwrap();
        assert_eq!(mse["bc_fit"], "mse");
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_fit": "mse"})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("bc_fit", "a fit of the warm start needs bc_start"));
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_start": 4, "bc_fit": "l2"})).unwrap_err();
        assert!(e.message.contains("unknown variant `l2`, expected `likelihood` or `mse`"), "{}", e.message);
        assert!(plain.get("bc_lambda").is_none(), "no behaviour term stays out of the key: {plain}");
        let e = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_lambda": -1})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("bc_lambda", "expected a positive number, found -1"));
        let e = offline.resolve(&json!({"algo": "bc", "steps": 10, "bc_lambda": 2.5})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("bc_lambda", "not a setting of bc"));
        let kept = offline.resolve(&json!({"algo": "cql", "steps": 10, "bc_lambda": 2.5})).unwrap();
        assert_eq!(kept["bc_lambda"], 2.5);
        // Each learner's own defaults are filled in, under its tag; MAIDT's warm-up is a
        // tenth of its steps.
        assert_eq!((&plain["algo"], &plain["q_lr"], &plain["batch"]), (&json!("cql"), &json!(3e-4), &json!(256)));
        let dt = offline.resolve(&json!({"algo": "maidt", "steps": 3000})).unwrap();
        assert_eq!(
            (&dt["algo"], &dt["batch"], &dt["warmup"], &dt["context"]),
            (&json!("maidt"), &json!(64), &json!(300), &json!(20))
        );
        let bc = offline.resolve(&json!({"algo": "bc", "steps": 10})).unwrap();
        assert_eq!(bc, json!({"algo": "bc", "steps": 10, "batch": 256, "lr": 1e-3, "hidden": 256}));
        let e = offline.resolve(&json!({"algo": "bc", "steps": 10, "select": {"every": 50, "episodes": 2}}));
        assert_eq!(e.unwrap_err().message, "not a setting of bc");
        let e = offline.resolve(&json!({"algo": "bc", "steps": 10, "hiden": 5})).unwrap_err();
        assert!(e.message.contains("unknown field `hiden`"), "{e:?}");
        let e = offline.resolve(&json!({"algo": "dqn", "steps": 10})).unwrap_err();
        assert!(e.message.contains("unknown variant `dqn`"), "{e:?}");
        let e = offline.resolve(&json!({"algo": "maidt", "steps": 10, "width": 64, "heads": 3})).unwrap_err();
        assert_eq!((e.path.as_str(), e.message.as_str()), ("heads", "expected a divisor of width 64, found 3"));
        let e = k.get("maisac").unwrap().resolve(&json!({"episodes": 2, "shaping": {"safety": -1}}));
        assert_eq!(e.unwrap_err().path, "shaping.safety");
        let maisac = k.get("maisac").unwrap();
        let e = maisac.resolve(&json!({"episodes": 2, "shield": {"penalty": -1}})).unwrap_err();
        assert_eq!(e.path, "shield.penalty");
        let e = maisac.resolve(&json!({"episodes": 2, "shield": {"penalty": 1, "filter": {"gain": 0}}}));
        assert_eq!(e.unwrap_err().path, "shield.filter.gain");
        let e = maisac.resolve(&json!({"episodes": 2, "shield": {"penalty": 1, "play": true}}));
        assert!(e.unwrap_err().message.contains("unknown field `play`"));
        let ok = maisac.resolve(&json!({"episodes": 2, "shield": {"penalty": 5}})).unwrap();
        assert_eq!(
            (ok["shield"]["execute"].as_bool(), ok["shield"]["filter"]["gain"].as_f64()),
            (Some(false), Some(0.5))
        );
        // More stage-2 pursuers than the training's, in stage-2 games only; the default is
        // left out of the resolved params (and so of every existing key).
        let s2 = json!({"episodes": 2, "games": 4, "stage2_games": 1, "learn_evaders": false, "stage2_pursuers": 4});
        assert_eq!(maisac.resolve(&s2).unwrap()["stage2_pursuers"].as_u64(), Some(4));
        for bad in [json!({"stage2_pursuers": 1}), json!({"stage2_games": 0}), json!({"stage2_pursuers": 17})] {
            let mut p = s2.clone();
            p.as_object_mut().unwrap().extend(bad.as_object().unwrap().clone());
            assert_eq!(maisac.resolve(&p).unwrap_err().path, "stage2_pursuers", "{p}");
        }
        // The stage-2 games' start separation, likewise.
        let far =
            json!({"episodes": 2, "games": 4, "stage2_games": 1, "learn_evaders": false, "stage2_separation": 150});
        assert_eq!(maisac.resolve(&far).unwrap()["stage2_separation"].as_f64(), Some(150.0));
        for bad in [json!({"stage2_separation": 0}), json!({"stage2_games": 0}), json!({"stage2_separation": 401})] {
            let mut p = far.clone();
            p.as_object_mut().unwrap().extend(bad.as_object().unwrap().clone());
            assert_eq!(maisac.resolve(&p).unwrap_err().path, "stage2_separation", "{p}");
        }
        let ok = k.get("maisac").unwrap().resolve(&json!({"episodes": 2})).unwrap();
        assert_eq!((ok["batch"].as_u64(), ok["hidden"].as_i64()), (Some(256), Some(256)), "defaults filled in: {ok}");
        assert!(ok.get("stage2_pursuers").is_none() && ok.get("stage2_separation").is_none(), "{ok}");
    }

    #[test]
    fn a_selection_ranks_by_its_score_and_keeps_the_keys_of_one_by_reward() {
        use super::maisac::Score;
        // By capture rate first, the reward breaking ties; by reward alone.
        assert!(Score::Capture.better((0.6, -900.0), (0.5, 800.0)));
        assert!(Score::Capture.better((0.5, 10.0), (0.5, 9.0)));
        assert!(!Score::Capture.better((0.5, 9.0), (0.5, 9.0)), "a tie goes to the earlier candidate");
        assert!(Score::Reward.better((0.0, 10.0), (1.0, 9.0)));
        let k = super::contracts();
        let maisac = k.get("maisac").unwrap();
        let sel = json!({"every": 10, "episodes": 2});
        let plain = maisac.resolve(&json!({"episodes": 2, "select": sel})).unwrap();
        assert!(plain["select"].get("score").is_none(), "the default stays out of the key: {plain}");
        let by = json!({"episodes": 2, "select": {"every": 10, "episodes": 2, "score": "capture"}});
        assert_eq!(maisac.resolve(&by).unwrap()["select"]["score"], "capture");
        let bad = json!({"episodes": 2, "select": {"every": 10, "episodes": 2, "score": "wins"}});
        assert!(maisac.resolve(&bad).unwrap_err().message.contains("unknown variant `wins`"));
        let offline = k.get("offline").unwrap();
        let maidt = json!({"algo": "maidt", "steps": 100, "select": {"every": 50, "episodes": 2}});
        assert_eq!(offline.required_inputs(&offline.resolve(&maidt).unwrap()), ["data", "selection"]);
        let plain = offline.resolve(&json!({"algo": "maidt", "steps": 100})).unwrap();
        assert!(plain.get("select").is_none(), "{plain}");
        assert_eq!(offline.required_inputs(&plain), ["data"]);
    }
}
