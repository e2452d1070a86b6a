//! The reward of one vehicle for one step (paper section IV-C, eqs 18-22).
//!
//! `ceil(x)` in the paper is the indicator `[x >= 1]`, so each term is a threshold test:
//! eq 18 fires when the clearance is at most the safe distance, eq 20 when the goal is within
//! the target distance, eq 21 when the measured current is at least the safe current.

use serde::{Deserialize, Serialize};

use crate::error::{config_err, Result};

/// Weights, magnitudes and thresholds of the reward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// delta_C, weight of the collision term (eq 22; Fig 6 sweeps 0.25-2.5).
    pub w_collision: f64,
    /// delta_E1, weight of the approach term (Fig 6 sweeps 0.05-0.2).
    pub w_approach: f64,
    /// delta_E2, weight of the capture term (Fig 6 sweeps 0.5-2.0).
    pub w_capture: f64,
    /// delta_T, weight of the vortex term.
    pub w_vortex: f64,
    /// Magnitude of the collision penalty (eq 18: 400).
    pub collision_penalty: f64,
    /// Magnitude of the approach reward (eq 19: 0.25).
    pub approach_reward: f64,
    /// Magnitude of the capture reward (eq 20: 900).
    pub capture_reward: f64,
    /// Magnitude of the vortex penalty (eq 21: 400).
    pub vortex_penalty: f64,
    /// Safe distance l_min (m; Table I: 15).
    pub safe_distance: f64,
    /// Target distance l_max (m; Table I: 25).
    pub target_distance: f64,
    /// Safe current speed V_max^C (m/s; Table I: 1.8).
    pub safe_current: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            w_collision: 1.0,
            w_approach: 0.1,
            w_capture: 1.0,
            w_vortex: 1.0,
            collision_penalty: 400.0,
            approach_reward: 0.25,
            capture_reward: 900.0,
            vortex_penalty: 400.0,
            safe_distance: 15.0,
            target_distance: 25.0,
            safe_current: 1.8,
        }
    }
}

impl RewardConfig {
    /// Check ranges; `path` prefixes key paths.
    pub fn validate(&self, path: &str) -> Result<()> {
        for (k, v) in [
            ("w_collision", self.w_collision),
            ("w_approach", self.w_approach),
            ("w_capture", self.w_capture),
            ("w_vortex", self.w_vortex),
            ("collision_penalty", self.collision_penalty),
            ("approach_reward", self.approach_reward),
            ("capture_reward", self.capture_reward),
            ("vortex_penalty", self.vortex_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(format!("{path}.{k}"), format!("expected a finite number >= 0, found {v}")));
            }
        }
        for (k, v) in [
            ("safe_distance", self.safe_distance),
            ("target_distance", self.target_distance),
            ("safe_current", self.safe_current),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_err(format!("{path}.{k}"), format!("expected a positive number, found {v}")));
            }
        }
        Ok(())
    }

    /// The four terms for one vehicle and step.
    #[inline]
    pub fn terms(&self, x: &RewardInputs) -> RewardTerms {
        RewardTerms {
            // eq 18
            collision: if x.clearance <= self.safe_distance { -self.collision_penalty } else { 0.0 },
            // eq 19: no reward when the distance did not change.
            approach: if x.goal_distance < x.prev_goal_distance {
                self.approach_reward
            } else if x.goal_distance > x.prev_goal_distance {
                -self.approach_reward
            } else {
                0.0
            },
            // eq 20
            capture: if x.goal_distance <= self.target_distance { self.capture_reward } else { 0.0 },
            // eq 21
            vortex: if x.measured_current >= self.safe_current { -self.vortex_penalty } else { 0.0 },
        }
    }

    /// Weighted total (eq 22).
    #[inline]
    pub fn total(&self, t: &RewardTerms) -> f64 {
        self.w_collision * t.collision
            + self.w_approach * t.approach
            + self.w_capture * t.capture
            + self.w_vortex * t.vortex
    }

    /// The weighted terms of eq 22, [delta_C r_C, delta_E1 r_E1, delta_E2 r_E2, delta_T r_T]:
    /// what each term adds to [`Self::total`].
    #[inline]
    pub fn weighted(&self, t: &RewardTerms) -> [f64; 4] {
        [
            self.w_collision * t.collision,
            self.w_approach * t.approach,
            self.w_capture * t.capture,
            self.w_vortex * t.vortex,
        ]
    }
}

/// What one vehicle's reward depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs {
    /// Smallest distance to an obstacle surface, a wall or another vehicle's centre (m).
    pub clearance: f64,
    /// Distance to the goal now (m): the evader for a pursuer, the target point for the evader.
    pub goal_distance: f64,
    /// Distance to the same goal one step earlier (m).
    pub prev_goal_distance: f64,
    /// Current speed measured by the HADCP (m/s).
    pub measured_current: f64,
}

/// The unweighted terms r_C, r_E1, r_E2, r_T of eqs 18-21.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// r_C (eq 18).
    pub collision: f64,
    /// r_E1 (eq 19).
    pub approach: f64,
    /// r_E2 (eq 20).
    pub capture: f64,
    /// r_T (eq 21).
    pub vortex: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn inputs(clearance: f64, goal: f64, prev: f64, current: f64) -> RewardInputs {
        RewardInputs { clearance, goal_distance: goal, prev_goal_distance: prev, measured_current: current }
    }

    #[test]
    fn each_term_fires_at_its_threshold() {
        let c = RewardConfig::default();
        let far = 100.0;
        assert_eq!(c.terms(&inputs(15.0, far, far, 0.0)).collision, -400.0);
        assert_eq!(c.terms(&inputs(15.0 + 1e-9, far, far, 0.0)).collision, 0.0);
        assert_eq!(c.terms(&inputs(far, 25.0, 25.0, 0.0)).capture, 900.0);
        assert_eq!(c.terms(&inputs(far, 25.0 + 1e-9, 25.0, 0.0)).capture, 0.0);
        assert_eq!(c.terms(&inputs(far, far, far, 1.8)).vortex, -400.0);
        assert_eq!(c.terms(&inputs(far, far, far, 1.8 - 1e-9)).vortex, 0.0);
        assert_eq!(c.terms(&inputs(far, 50.0, 50.1, 0.0)).approach, 0.25);
        assert_eq!(c.terms(&inputs(far, 50.1, 50.0, 0.0)).approach, -0.25);
        assert_eq!(c.terms(&inputs(far, 50.0, 50.0, 0.0)).approach, 0.0);
    }

    #[test]
    fn capture_ring_pays_only_between_15_and_25_m() {
        // A pursuer whose only neighbour is its evader: clearance = goal distance.
        let c = RewardConfig::default();
        let net = |d: f64| {
            let t = c.terms(&inputs(d, d, d, 0.0));
            t.collision + t.capture
        };
        assert_eq!(net(30.0), 0.0);
        assert_eq!(net(25.0), 900.0);
        assert_eq!(net(20.0), 900.0);
        assert_eq!(net(15.0 + 1e-6), 900.0);
        assert_eq!(net(15.0), 500.0);
        assert_eq!(net(10.0), 500.0);
    }

    #[test]
    fn weights_scale_terms() {
        let c = RewardConfig {
            w_collision: 2.0,
            w_approach: 0.1,
            w_capture: 0.5,
            w_vortex: 0.0,
            ..RewardConfig::default()
        };
        let t = c.terms(&inputs(1.0, 10.0, 11.0, 3.0));
        assert!((c.total(&t) - (-800.0 + 0.025 + 450.0)).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn weighted_terms_sum_to_the_total(
            cl in 0.0..500.0f64, g in 0.0..600.0f64, p in 0.0..600.0f64, cur in 0.0..5.0f64,
            wc in 0.0..3.0f64, we1 in 0.0..30.0f64, we2 in 0.0..3.0f64, wt in 0.0..3.0f64,
        ) {
            let c = RewardConfig { w_collision: wc, w_approach: we1, w_capture: we2, w_vortex: wt, ..RewardConfig::default() };
            let t = c.terms(&inputs(cl, g, p, cur));
            let parts = c.weighted(&t);
            prop_assert!((parts.iter().sum::<f64>() - c.total(&t)).abs() <= 1e-9 * (1.0 + c.total(&t).abs()));
        }

        #[test]
        fn total_is_bounded(cl in 0.0..500.0f64, g in 0.0..600.0f64, p in 0.0..600.0f64, cur in 0.0..5.0f64) {
            let c = RewardConfig::default();
            let r = c.total(&c.terms(&inputs(cl, g, p, cur)));
            prop_assert!((-800.025..=900.025).contains(&r));
        }
    }
}
