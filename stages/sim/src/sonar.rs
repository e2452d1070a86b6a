//! Active sonar (paper section III-B, eqs 6-10): the echo margin, the detection radius `r_c`
//! found by bisection, and the K beams cast against obstacles, walls and vehicles.
//!
//! Noise sources (eq 9) are added as powers (eq 8): each is turned to linear, summed and
//! turned back to dB. Frequencies are in kHz and distances in metres, as in eq 7.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::{config_err, Result};

/// Parameters of the active sonar equation and the beam layout.
///
/// The paper gives none of SL, TS, DI, DT, f, s or w; the defaults describe a low-power,
/// wide-beam obstacle-avoidance sonar on a small AUV (see docs/model.md) and give
/// `r_c` of about 143 m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SonarConfig {
    /// Centre frequency f (kHz).
    pub frequency_khz: f64,
    /// Source level SL (dB re 1 uPa at 1 m).
    pub source_level_db: f64,
    /// Target strength TS (dB).
    pub target_strength_db: f64,
    /// Directivity index DI (dB).
    pub directivity_index_db: f64,
    /// Detection threshold DT (dB).
    pub detection_threshold_db: f64,
    /// Shipping activity s in [0, 1].
    pub shipping_activity: f64,
    /// Wind speed w (m/s).
    pub wind_speed: f64,
    /// Number of beams K, evenly spaced over the full circle, beam 0 straight ahead.
    pub beams: usize,
}

impl Default for SonarConfig {
    fn default() -> Self {
        Self {
            frequency_khz: 300.0,
            source_level_db: 170.0,
            target_strength_db: -25.0,
            directivity_index_db: 10.0,
            detection_threshold_db: 15.0,
            shipping_activity: 0.5,
            wind_speed: 5.0,
            beams: 16,
        }
    }
}

/// Thorp's absorption a(f) in dB/km, f in kHz (eq 7b).
pub fn thorp_absorption_db_per_km(f_khz: f64) -> f64 {
    let f2 = f_khz * f_khz;
    0.11 * f2 / (1.0 + f2) + 44.0 * f2 / (4100.0 + f2) + 2.75e-4 * f2 + 0.003
}

/// Transmission loss TL(f, d) in dB, d in metres (eq 7a).
pub fn transmission_loss_db(f_khz: f64, d: f64) -> f64 {
    20.0 * d.log10() + d * thorp_absorption_db_per_km(f_khz) * 1e-3
}

/// The four ambient-noise sources of eq 9, in dB: turbulence, shipping, wind, thermal.
pub fn noise_sources_db(f_khz: f64, shipping: f64, wind: f64) -> [f64; 4] {
    let lf = f_khz.log10();
    [
        17.0 - 30.0 * lf,
        30.0 + 20.0 * shipping + 26.0 * lf - 60.0 * (f_khz + 0.03).log10(),
        50.0 + 7.5 * wind.sqrt() + 20.0 * lf - 40.0 * (f_khz + 0.4).log10(),
        -15.0 + 20.0 * lf,
    ]
}

/// Ambient noise level NL(f) in dB: the sources of eq 9 added as powers (eq 8).
pub fn noise_level_db(f_khz: f64, shipping: f64, wind: f64) -> f64 {
    let linear: f64 = noise_sources_db(f_khz, shipping, wind).iter().map(|db| 10f64.powf(db / 10.0)).sum();
    10.0 * linear.log10()
}

impl SonarConfig {
    /// Check ranges; `path` prefixes the key paths in errors.
    pub fn validate(&self, path: &str) -> Result<()> {
        let finite = [
            ("frequency_khz", self.frequency_khz),
            ("source_level_db", self.source_level_db),
            ("target_strength_db", self.target_strength_db),
            ("directivity_index_db", self.directivity_index_db),
            ("detection_threshold_db", self.detection_threshold_db),
        ];
        for (k, v) in finite {
            if !v.is_finite() {
                return Err(config_err(format!("{path}.{k}"), format!("must be finite, found {v}")));
            }
        }
        if !(0.1..=2000.0).contains(&self.frequency_khz) {
            return Err(config_err(
                format!("{path}.frequency_khz"),
                format!("expected 0.1..=2000 kHz, found {}", self.frequency_khz),
            ));
        }
        if !(0.0..=1.0).contains(&self.shipping_activity) {
            return Err(config_err(
                format!("{path}.shipping_activity"),
                format!("expected 0..=1, found {}", self.shipping_activity),
            ));
        }
        if !(0.0..=100.0).contains(&self.wind_speed) {
            return Err(config_err(
                format!("{path}.wind_speed"),
                format!("expected 0..=100 m/s, found {}", self.wind_speed),
            ));
        }
        if !(1..=256).contains(&self.beams) {
            return Err(config_err(format!("{path}.beams"), format!("expected 1..=256 beams, found {}", self.beams)));
        }
        let r = self.detection_radius();
        if !(1.0..=MAX_RANGE).contains(&r) {
            return Err(config_err(
                path,
                format!("the detection radius r_c = {r:.3} m is outside 1..={MAX_RANGE} m: check SL, TS, DI and DT"),
            ));
        }
        Ok(())
    }

    /// Echo margin EM(d) in dB (eq 6).
    pub fn echo_margin_db(&self, d: f64) -> f64 {
        self.source_level_db - 2.0 * transmission_loss_db(self.frequency_khz, d) + self.target_strength_db
            - noise_level_db(self.frequency_khz, self.shipping_activity, self.wind_speed)
            + self.directivity_index_db
            - self.detection_threshold_db
    }

    /// Detection radius r_c = the largest d with EM(d) >= 0 (eq 10). EM falls monotonically
    /// in d, so bisection on [1 mm, MAX_RANGE] finds the root; the result is clipped to that
    /// interval.
    pub fn detection_radius(&self) -> f64 {
        let (mut lo, mut hi) = (1e-3, MAX_RANGE);
        if self.echo_margin_db(lo) < 0.0 {
            return 0.0;
        }
        if self.echo_margin_db(hi) >= 0.0 {
            return hi;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.echo_margin_db(mid) >= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Unit beam directions in the body frame (beam 0 along the surge axis).
    pub fn beam_directions(&self) -> Vec<Vector2<f64>> {
        (0..self.beams)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / self.beams as f64;
                Vector2::new(a.cos(), a.sin())
            })
            .collect()
    }
}

/// Largest detection radius accepted (m).
pub const MAX_RANGE: f64 = 100_000.0;

/// A circle that reflects sonar: an obstacle or another vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre.
    pub centre: Vector2<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// Distance along the unit ray `dir` from `origin` to the first hit with the walls of the
/// box [0, w] x [0, h] or any of `circles`, clipped at `range`. A ray that starts inside a
/// circle or outside the box reads 0.
pub fn cast_ray(origin: Vector2<f64>, dir: Vector2<f64>, range: f64, area: Vector2<f64>, circles: &[Circle]) -> f64 {
    let mut best = wall_distance(origin, dir, area).min(range);
    for c in circles {
        best = best.min(circle_distance(origin, dir, c));
    }
    best.max(0.0)
}

/// Distance to the box walls along `dir`, from a point inside the box.
#[inline]
pub fn wall_distance(o: Vector2<f64>, d: Vector2<f64>, area: Vector2<f64>) -> f64 {
    if o.x < 0.0 || o.y < 0.0 || o.x > area.x || o.y > area.y {
        return 0.0;
    }
    let tx = if d.x > 0.0 {
        (area.x - o.x) / d.x
    } else if d.x < 0.0 {
        -o.x / d.x
    } else {
        f64::INFINITY
    };
    let ty = if d.y > 0.0 {
        (area.y - o.y) / d.y
    } else if d.y < 0.0 {
        -o.y / d.y
    } else {
        f64::INFINITY
    };
    tx.min(ty)
}

/// Distance along the unit ray `d` from `o` to circle `c` (infinite on a miss, 0 inside).
#[inline]
pub fn circle_distance(o: Vector2<f64>, d: Vector2<f64>, c: &Circle) -> f64 {
    let oc = c.centre - o;
    let c2 = oc.norm_squared() - c.radius * c.radius;
    if c2 <= 0.0 {
        return 0.0;
    }
    let b = oc.dot(&d);
    if b <= 0.0 {
        return f64::INFINITY;
    }
    let disc = b * b - c2;
    if disc < 0.0 {
        f64::INFINITY
    } else {
        b - disc.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn thorp_at_10_khz() {
        // The reference value quoted in every text on Thorp's formula.
        assert_relative_eq!(thorp_absorption_db_per_km(10.0), 1.187, epsilon = 5e-4);
    }

    #[test]
    fn noise_sums_as_power() {
        let s = noise_sources_db(300.0, 0.5, 5.0);
        let nl = noise_level_db(300.0, 0.5, 5.0);
        let loudest = s.iter().cloned().fold(f64::MIN, f64::max);
        assert!(nl >= loudest && nl <= loudest + 10.0 * 4f64.log10());
        // Two equal sources add 3 dB.
        let a = 10.0 * (2.0 * 10f64.powf(4.0)).log10();
        assert_relative_eq!(a, 43.0103, epsilon = 1e-3);
    }

    #[test]
    fn default_radius_is_its_root() {
        let cfg = SonarConfig::default();
        let rc = cfg.detection_radius();
        assert!((100.0..200.0).contains(&rc), "r_c = {rc}");
        assert!(cfg.echo_margin_db(rc).abs() < 1e-6);
        assert!(cfg.echo_margin_db(rc * 0.99) > 0.0);
        assert!(cfg.echo_margin_db(rc * 1.01) < 0.0);
    }

    #[test]
    fn rays_hit_walls_and_circles() {
        let area = Vector2::new(400.0, 400.0);
        let o = Vector2::new(100.0, 200.0);
        assert_relative_eq!(cast_ray(o, Vector2::new(-1.0, 0.0), 500.0, area, &[]), 100.0);
        assert_relative_eq!(cast_ray(o, Vector2::new(1.0, 0.0), 50.0, area, &[]), 50.0);
        let c = Circle { centre: Vector2::new(150.0, 200.0), radius: 10.0 };
        assert_relative_eq!(cast_ray(o, Vector2::new(1.0, 0.0), 500.0, area, &[c]), 40.0);
        // A ray pointing away misses.
        assert_relative_eq!(cast_ray(o, Vector2::new(0.0, 1.0), 500.0, area, &[c]), 200.0);
        // Inside a circle reads zero.
        let inside = Vector2::new(145.0, 200.0);
        assert_eq!(cast_ray(inside, Vector2::new(0.0, 1.0), 500.0, area, &[c]), 0.0);
    }

    proptest! {
        #[test]
        fn echo_margin_falls_with_distance(
            d in 1.0..5000.0f64, step in 0.01..500.0f64,
            f in 1.0..500.0f64, sl in 120.0..220.0f64,
        ) {
            let cfg = SonarConfig { frequency_khz: f, source_level_db: sl, ..SonarConfig::default() };
            prop_assert!(cfg.echo_margin_db(d + step) < cfg.echo_margin_db(d));
        }

        #[test]
        fn radius_is_root_for_any_parameters(f in 1.0..500.0f64, sl in 150.0..220.0f64, dt in 0.0..30.0f64) {
            let cfg = SonarConfig { frequency_khz: f, source_level_db: sl, detection_threshold_db: dt, ..SonarConfig::default() };
            let rc = cfg.detection_radius();
            prop_assume!(rc > 1.0 && rc < MAX_RANGE);
            prop_assert!(cfg.echo_margin_db(rc) >= 0.0);
            prop_assert!(cfg.echo_margin_db(rc * (1.0 + 1e-9) + 1e-9) < 1e-6);
        }

        #[test]
        fn ray_is_within_range(x in 1.0..399.0f64, y in 1.0..399.0f64, a in 0.0..6.3f64, r in 1.0..600.0f64) {
            let area = Vector2::new(400.0, 400.0);
            let d = cast_ray(Vector2::new(x, y), Vector2::new(a.cos(), a.sin()), r, area, &[]);
            prop_assert!(d >= 0.0 && d <= r);
            // The hit point is on a wall unless the range clipped it.
            if d < r {
                let p = Vector2::new(x + d * a.cos(), y + d * a.sin());
                let on_wall = p.x.abs() < 1e-6 || p.y.abs() < 1e-6 || (p.x - 400.0).abs() < 1e-6 || (p.y - 400.0).abs() < 1e-6;
                prop_assert!(on_wall);
            }
        }
    }
}
