//! Training-only reward shaping (docs/model.md, "Training levers"): potential terms and a
//! contact penalty a learner may add to eq 22's reward. Histories, data sets and evaluations
//! keep eq 22's. Here, beside the game, so that a spec's `shaping` is checked without a
//! learner.

use crate::Env;

/// Terms that training adds to a learner's eq-22 reward (unscaled, before `reward_scale`);
/// recorded rewards, data sets and evaluations keep eq 22's. All zero: the paper's reward.
///
/// `pursuit` and `safety` are potential-based (Ng, Harada and Russell 1999): the learner is
/// paid F = gamma Phi(s') - Phi(s), with Phi(s') = 0 when s' ends its episode for real, which
/// keeps the game's optimal policies. `contact` is not: it is a penalty on an episode that
/// ends by touching something (a wall, an obstacle, a vehicle, a vortex core), which makes
/// eq 17b's clearance constraint hard; it changes the optimum, towards the constraint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shaping {
    /// Phi_E = pursuit x max(0, 1 - d / pursuit_range), d the distance to the goal (m).
    pub pursuit: f64,
    /// Range of the pursuit potential (m).
    pub pursuit_range: f64,
    /// Phi_C = safety x min(1, clearance / safety_range), clearance as eq 18 measures it.
    pub safety: f64,
    /// Range of the safety potential (m).
    pub safety_range: f64,
    /// Phi_T = current x max(0, 1 - |c| / safe current), c the true current where the vehicle is.
    pub current: f64,
    /// Penalty on a contact end (collision, boundary, vortex core).
    pub contact: f64,
    /// Episodes over which eq 22's penalties (r_C, r_T) are ramped into the training reward:
    /// episode e counts them at min(1, e / penalty_ramp) of their weight (0: from the start).
    pub penalty_ramp: u32,
    /// A last phase with heavier penalties: from episode `penalty_late_from` on, eq 22's
    /// penalties count at `penalty_late` times their training weight (1: no such phase). Left
    /// out of a spec's resolved params when 1, so trainings without it keep their keys.
    #[serde(skip_serializing_if = "is_one")]
    pub penalty_late: f64,
    /// The first episode of the heavier-penalty phase.
    #[serde(skip_serializing_if = "is_zero")]
    pub penalty_late_from: u32,
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

impl Default for Shaping {
    /// No term (the paper's reward), with ranges of 200 m (pursuit) and 30 m (safety).
    fn default() -> Self {
        Self {
            pursuit: 0.0,
            pursuit_range: 200.0,
            safety: 0.0,
            safety_range: 30.0,
            current: 0.0,
            contact: 0.0,
            penalty_ramp: 0,
            penalty_late: 1.0,
            penalty_late_from: 0,
        }
    }
}

impl Shaping {
    /// Whether it is the default (what a spec that does not set it gets).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Check ranges: the first bad field and what is wrong with it.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let scale = |v: f64| v.is_finite() && v >= 0.0;
        let range = |v: f64| v.is_finite() && v > 0.0;
        for (k, ok, v, want) in [
            ("pursuit", scale(self.pursuit), self.pursuit, "a finite number >= 0"),
            ("pursuit_range", range(self.pursuit_range), self.pursuit_range, "a positive distance"),
            ("safety", scale(self.safety), self.safety, "a finite number >= 0"),
            ("safety_range", range(self.safety_range), self.safety_range, "a positive distance"),
            ("current", scale(self.current), self.current, "a finite number >= 0"),
            ("contact", scale(self.contact), self.contact, "a finite number >= 0"),
            ("penalty_late", range(self.penalty_late), self.penalty_late, "a positive multiplier"),
        ] {
            if !ok {
                return Err((k, format!("expected {want}, found {v}")));
            }
        }
        Ok(())
    }

    /// Whether every term is zero.
    pub fn is_none(&self) -> bool {
        self.pursuit == 0.0
            && self.safety == 0.0
            && self.current == 0.0
            && self.contact == 0.0
            && self.penalty_ramp == 0
            && self.penalty_late == 1.0
    }

    /// The share of eq 22's penalties that episode `episode` trains with: the ramp's, times
    /// `penalty_late` in the last phase.
    pub fn penalty_share(&self, episode: u32) -> f64 {
        let ramp = if self.penalty_ramp == 0 { 1.0 } else { (episode as f64 / self.penalty_ramp as f64).min(1.0) };
        if episode >= self.penalty_late_from {
            ramp * self.penalty_late
        } else {
            ramp
        }
    }

    /// Phi of vehicle `i` of `env` now.
    pub fn potential(&self, env: &Env, i: usize) -> f64 {
        let mut phi = 0.0;
        if self.pursuit != 0.0 {
            let d = (env.goal_position(i) - env.state(i).position()).norm();
            phi += self.pursuit * (1.0 - d / self.pursuit_range).max(0.0);
        }
        if self.safety != 0.0 {
            phi += self.safety * (env.clearance(i) / self.safety_range).clamp(0.0, 1.0);
        }
        if self.current != 0.0 {
            let safe = env.config().reward.safe_current;
            phi += self.current * (1.0 - env.true_current(i).norm() / safe).max(0.0);
        }
        phi
    }

    /// The training reward of vehicle `i` after a step of `env` that it was in at the start:
    /// eq 22's reward with its penalties at `share` of their weight, the shaping F from
    /// `phi_before` and the contact penalty. Also gives Phi(s') for the next step.
    pub fn reward(&self, env: &Env, i: usize, phi_before: f64, gamma: f64, share: f64) -> (f64, f64) {
        let mut r = env.rewards()[i];
        if self.is_none() {
            return (r, 0.0);
        }
        if share != 1.0 {
            let w = env.config().reward.weighted(&env.infos()[i].terms);
            r -= (1.0 - share) * (w[0] + w[3]);
        }
        let terminated = env.terminated()[i];
        let phi = if terminated { 0.0 } else { self.potential(env, i) };
        let contact = matches!(
            env.infos()[i].end,
            Some(crate::EndReason::Collision | crate::EndReason::Boundary | crate::EndReason::Vortex)
        );
        let penalty = if contact { self.contact } else { 0.0 };
        (r + gamma * phi - phi_before - penalty, phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_late_phase_multiplies_the_ramp_and_leaves_older_params_as_they_were() {
        let s = Shaping { penalty_ramp: 100, penalty_late: 4.0, penalty_late_from: 300, ..Shaping::default() };
        assert_eq!(s.penalty_share(50), 0.5);
        assert_eq!(s.penalty_share(299), 1.0);
        assert_eq!(s.penalty_share(300), 4.0);
        assert!(!s.is_none());
        assert!(s.check().is_ok());
        assert_eq!(Shaping { penalty_late: 0.0, ..s }.check().unwrap_err().0, "penalty_late");
        // Without the phase the serialised params (a training's key material) have no new field.
        let old = Shaping { safety: 400.0, current: 1000.0, ..Shaping::default() };
        let v = serde_json::to_value(old).unwrap();
        assert!(v.get("penalty_late").is_none() && v.get("penalty_late_from").is_none(), "{v}");
        let with = serde_json::to_value(s).unwrap();
        assert_eq!((with["penalty_late"].as_f64(), with["penalty_late_from"].as_u64()), (Some(4.0), Some(300)));
    }
}
