//! Parameters shared by the stages that play the game (rollout and evaluation): how many
//! pursuers, which stage of MMOTS, which policies, and a step limit, applied on top of the
//! scenario that comes in.

use mmots_pipeline::ParamError;
use mmots_sim::{Error as SimError, ScenarioConfig};

use crate::policy::PolicyChoice;
use serde::{Deserialize, Serialize};

/// The game settings of a stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Game {
    /// Episodes to play.
    pub episodes: u32,
    /// Policy of the pursuers: scripted, random, or a trained policy's name (which needs a
    /// `model` input).
    #[serde(default = "scripted")]
    pub policy: PolicyChoice,
    /// Policy of the evaders (default: the pursuers').
    #[serde(default)]
    pub evader_policy: Option<PolicyChoice>,
    /// Number of pursuers (default: the scenario's).
    #[serde(default)]
    pub pursuers: Option<usize>,
    /// Stage of MMOTS, 1 or 2 (default: the scenario's).
    #[serde(default)]
    pub stage: Option<u8>,
    /// Step limit (default: the scenario's).
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Largest evader speed (default: the scenario's; stage 1's evaders are slow).
    #[serde(default)]
    pub evader_v_max: Option<f64>,
}

fn scripted() -> PolicyChoice {
    PolicyChoice::Scripted
}

impl Game {
    /// Check ranges, and that each trained policy is one of `trained` (the names the kind's
    /// loader resolves); errors name the key below `params`.
    pub fn check(&self, trained: &[&str]) -> Result<(), ParamError> {
        self.policy.check(trained).map_err(|m| ParamError::new("policy", m))?;
        if let Some(e) = self.evader_policy {
            e.check(trained).map_err(|m| ParamError::new("evader_policy", m))?;
        }
        if !(1..=1_000_000).contains(&self.episodes) {
            return Err(ParamError::new("episodes", format!("expected 1..=1000000, found {}", self.episodes)));
        }
        if let Some(n) = self.pursuers {
            if !(1..=16).contains(&n) {
                return Err(ParamError::new("pursuers", format!("expected 1..=16, found {n}")));
            }
        }
        if let Some(s) = self.stage {
            if !(1..=2).contains(&s) {
                return Err(ParamError::new("stage", format!("expected 1 or 2, found {s}")));
            }
        }
        if let Some(v) = self.evader_v_max {
            if !(v.is_finite() && v > 0.0 && v <= 20.0) {
                return Err(ParamError::new("evader_v_max", format!("expected 0 < v <= 20 m/s, found {v}")));
            }
        }
        if self.max_steps == Some(0) {
            return Err(ParamError::new("max_steps", "expected at least 1"));
        }
        Ok(())
    }

    /// The evaders' policy.
    pub fn evader(&self) -> PolicyChoice {
        self.evader_policy.unwrap_or(self.policy)
    }

    /// Whether a policy needs the `model` input.
    pub fn needs_model(&self) -> bool {
        self.policy.needs_model() || self.evader().needs_model()
    }

    /// The scenario with this game's settings applied.
    pub fn apply(&self, mut c: ScenarioConfig) -> Result<ScenarioConfig, String> {
        if let Some(n) = self.pursuers {
            c.pursuers = n;
        }
        if let Some(s) = self.stage {
            c.stage = s;
        }
        if let Some(m) = self.max_steps {
            c.max_steps = m;
        }
        if let Some(v) = self.evader_v_max {
            c.evader.v_max = v;
        }
        c.validate().map_err(|e: SimError| e.to_string())?;
        Ok(c)
    }
}

/// Lower-case name of a policy.
pub fn policy_name(p: impl Into<PolicyChoice>) -> &'static str {
    p.into().name()
}
