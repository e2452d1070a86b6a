//! The safety filter's settings, which the barrier rows and the CBF-QP both read.

use serde::{Deserialize, Serialize};

/// Settings of the filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterConfig {
    /// Linear class-K gain (1/s): h_dot >= -gain h.
    pub gain: f64,
    /// Look-ahead distance l of the barrier point (m).
    pub lookahead: f64,
    /// Extra distance added to every inflated radius (m).
    pub margin: f64,
    /// Distance kept from obstacle surfaces, walls and other vehicles (m); `None`: the
    /// scenario's safe distance (eq 18), so that the filter also avoids the collision penalty.
    pub clearance: Option<f64>,
    /// Hazards farther than this beyond their inflated radius get no row (m).
    pub range: f64,
    /// The current at the look-ahead point is kept this much below the safe current (m/s);
    /// it covers the change of the current between q and the vehicle.
    pub current_margin: f64,
    /// Weight of the linear penalty on the slack; large enough that the slack is zero
    /// whenever the hard problem is feasible (rows are scaled to unit-size coefficients).
    pub slack_penalty: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            gain: 0.5,
            lookahead: 2.0,
            margin: 1.0,
            clearance: None,
            range: 40.0,
            current_margin: 0.2,
            slack_penalty: 1e4,
        }
    }
}

impl FilterConfig {
    /// Check ranges; errors name the field.
    pub fn check(&self) -> Result<(), (String, String)> {
        let pos = [
            ("gain", self.gain),
            ("lookahead", self.lookahead),
            ("range", self.range),
            ("slack_penalty", self.slack_penalty),
        ];
        for (k, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err((k.into(), format!("expected a positive number, found {v}")));
            }
        }
        if !(self.current_margin.is_finite() && self.current_margin >= 0.0) {
            return Err(("current_margin".into(), format!("expected a number >= 0, found {}", self.current_margin)));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(("margin".into(), format!("expected a number >= 0, found {}", self.margin)));
        }
        if let Some(c) = self.clearance {
            if !(c.is_finite() && c >= 0.0) {
                return Err(("clearance".into(), format!("expected a number >= 0, found {c}")));
            }
        }
        Ok(())
    }
}
