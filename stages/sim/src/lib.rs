//! Simulator of the multi-AUV underwater pursuit-evasion game of Wang et al. (IEEE IoT J.
//! 2024), sections III-IV: 3-DOF vehicle dynamics, active-sonar detection, Lamb-Oseen vortex
//! currents, obstacles, and the paper's state, action, reward and termination, behind a
//! PettingZoo-style parallel environment. Depends on neither torch nor polars.

pub mod batch;
pub mod current;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod policy;
pub mod reward;
pub mod scenario;
pub mod shaping;
pub mod sonar;

pub use batch::BatchEnv;
pub use current::{CurrentField, HadcpConfig, Vortex};
pub use dynamics::{DynamicsMode, VehicleParams, VehicleState};
pub use env::{obs_names, obs_size, Action, AgentInfo, EndReason, Env, Role, StepResult};
pub use error::{Error, Result};
pub use policy::{BuiltinPolicy, Policy, RandomPolicy, ScriptedEvader, ScriptedPursuer};
pub use reward::{RewardConfig, RewardTerms};
pub use scenario::{Observation, Obstacle, OnCapture, PursuerSpread, RoleLimits, ScenarioConfig, PRESETS};
pub use sonar::SonarConfig;
