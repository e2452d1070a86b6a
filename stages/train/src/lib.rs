//! The training stages on libtorch: the `run` of each training contract of `mmots_kinds`
//! (MAISAC and IPPO online, MAIDT, BC and CQL offline, the distillation of the safety filter into an expert), trained policies for the game's
//! rollouts and evaluations ([`policy::Loader`]), and the numeric environment read back. The
//! worker process runs stages with [`kinds`]; the command line never links this crate.

pub mod batched;
pub mod cards;
pub mod distill;
pub mod learners;
pub mod maisac;
pub mod numeric;
pub mod offline;
pub mod pick;
pub mod policy;
mod resume;

use std::sync::Arc;

/// Every kind of the game and the trainings with its implementation: what the worker runs,
/// with the offline learners of [`learners::all`].
pub fn kinds() -> mmots_pipeline::Kinds {
    mmots_kinds::kinds(Some(mmots_kinds::Runs {
        maisac: maisac::run_maisac,
        ippo: maisac::run_ippo,
        offline: offline::run_offline,
        distill: distill::run_distill,
        loader: Arc::new(policy::Loader),
        learners: learners::all().iter().map(|r| r.contract).collect(),
    }))
}
