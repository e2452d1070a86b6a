//! The pursuit-evasion game's stages for the pipeline: `scenario` (the spec's scenario block
//! resolved), `rollout` (built-in policies to a registered Parquet data set), `evaluate`
//! (per-episode results with fixed evaluation seeds) and `summary` (one table over every
//! evaluation). Also the episode runner that `mmots sim` shares.

pub mod episode;
pub mod evaluate;
pub mod game;
pub mod maisac;
pub mod offline;
pub mod policy;
pub mod rollout;
pub mod scenario;
pub mod summary;

/// Every kind of this crate; the crate version is the code identity in their keys.
pub fn kinds() -> mmots_pipeline::Kinds {
    mmots_pipeline::Kinds::new(concat!("mmots-flow ", env!("CARGO_PKG_VERSION")))
        .with(scenario::ScenarioKind)
        .with(rollout::RolloutKind)
        .with(evaluate::EvaluateKind)
        .with(summary::SummaryKind)
        .with(maisac::MaisacKind)
        .with(offline::OfflineKind)
        .with(maisac::IppoKind)
}
