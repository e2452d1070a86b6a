//! A safety filter that the paper does not have: any policy's command (v, w) passes through a
//! control-barrier-function QP, solved with clarabel, that returns the closest command keeping
//! the vehicle out of obstacles, walls, vortex cores and other vehicles (docs/model.md,
//! "Safety filter").

pub mod barrier;
pub mod config;
pub mod filter;

pub use filter::{FilterConfig, FilterStats, Filtered, SafetyFilter, Verdict};
