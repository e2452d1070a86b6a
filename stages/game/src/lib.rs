//! The pursuit-evasion game's stages for the pipeline, without libtorch: `scenario` (a preset
//! and its overrides resolved), `rollout` (a policy's games to a registered Parquet data
//! set), `evaluate` (per-episode results with fixed evaluation seeds) and `summary` (one table
//! over every evaluation). Also the episode runner and the built-in policies that `mmots sim`
//! shares. Trained policies come in through [`policy::ModelLoader`], which the training crate
//! provides in the worker process.

pub mod episode;
pub mod evaluate;
pub mod game;
pub mod policy;
pub mod rollout;
pub mod scenario;
pub mod summary;
pub mod table;

/// The code identity of this crate's kinds (part of their keys only).
pub const CODE: &str = concat!("mmots-game ", env!("CARGO_PKG_VERSION"));

/// The kinds of this crate as the planning process has them, with the trained policies'
/// names `trained` (`mmots_kinds::trained_policies`): rollouts and evaluations of trained
/// policies are isolated (they run in the worker, whose kinds have a loader).
pub fn kinds(trained: &[&'static str]) -> mmots_pipeline::Kinds {
    with_loader(None, trained)
}

/// The kinds of this crate, the trained policies `trained` opened by `loader`.
pub fn with_loader(
    loader: Option<std::sync::Arc<dyn policy::ModelLoader>>,
    trained: &[&'static str],
) -> mmots_pipeline::Kinds {
    mmots_pipeline::Kinds::new()
        .with(scenario::ScenarioKind)
        .with(rollout::RolloutKind { loader: loader.clone(), trained: trained.to_vec() })
        .with(evaluate::EvaluateKind { loader, trained: trained.to_vec() })
        .with(summary::SummaryKind)
}
