//! The training stages on libtorch: the `run` of each training contract of `mmots_kinds`
//! (MAISAC and IPPO online, MAIDT, BC and CQL offline, the distillation of the safety filter into an expert), trained policies for the game's
//! rollouts and evaluations ([`policy::Loader`]), and the numeric environment read back. The
//! worker process runs stages with [`kinds`]; the command line never links this crate.

pub mod distill;
pub mod learners;
pub mod maisac;
pub mod numeric;
pub mod offline;
pub mod pick;
pub mod policy;
mod resume;

use std::sync::Arc;

use mmots_kinds::distill::DistillKind;
use mmots_kinds::maisac::{IppoKind, MaisacKind};
use mmots_kinds::offline::OfflineKind;

/// Every kind of the game and the trainings with its implementation: what the worker runs.
pub fn kinds() -> mmots_pipeline::Kinds {
    mmots_game::with_loader(Some(Arc::new(policy::Loader)))
        .with(MaisacKind { run: Some(maisac::run_maisac) })
        .with(IppoKind { run: Some(maisac::run_ippo) })
        .with(OfflineKind { run: Some(offline::run_offline) })
        .with(DistillKind { run: Some(distill::run_distill) })
}
