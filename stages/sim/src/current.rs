//! Ocean current: a superposition of Lamb-Oseen vortices (paper section III-C, eqs 11-13)
//! and the HADCP that measures it (section III, 1 % of the speed +- 5 mm/s).
//!
//! Eq 12b is printed with the wrong sign (that field is a saddle, not a vortex); we use the
//! corrected, divergence-free form whose circulation tends to the strength far from the core.

use nalgebra::Vector2;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One Lamb-Oseen vortex.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Circulation Gamma (m^2/s); positive turns counter-clockwise.
    pub strength: f64,
    /// Core radius delta (m).
    pub radius: f64,
}

/// Where `(1 - exp(-x^2)) / x` peaks: the speed maximum lies at `r = PEAK_X * delta`.
const PEAK_X: f64 = 1.120_906_422_778_7;

impl Vortex {
    /// Current velocity induced at `p` (eq 12, sign of 12b corrected).
    #[inline]
    pub fn velocity(&self, p: Vector2<f64>) -> Vector2<f64> {
        let dx = p.x - self.x;
        let dy = p.y - self.y;
        let r2 = dx * dx + dy * dy;
        let d2 = self.radius * self.radius;
        // The profile is smooth at the centre: (1 - e^{-r^2/d^2}) / r^2 -> 1/d^2.
        let k = if r2 < 1e-9 * d2 {
            self.strength / (2.0 * std::f64::consts::PI * d2)
        } else {
            self.strength * (1.0 - (-r2 / d2).exp()) / (2.0 * std::f64::consts::PI * r2)
        };
        Vector2::new(-k * dy, k * dx)
    }

    /// Vorticity at `p` (eq 13).
    pub fn vorticity(&self, p: Vector2<f64>) -> f64 {
        let r2 = (p - Vector2::new(self.x, self.y)).norm_squared();
        let d2 = self.radius * self.radius;
        self.strength / (std::f64::consts::PI * d2) * (-r2 / d2).exp()
    }

    /// Speed of this vortex alone at distance `r` from its centre.
    pub fn speed_at(&self, r: f64) -> f64 {
        self.velocity(Vector2::new(self.x + r, self.y)).norm()
    }

    /// The largest speed of this vortex alone, reached at `r = 1.1209 delta`.
    pub fn peak_speed(&self) -> f64 {
        self.speed_at(PEAK_X * self.radius)
    }

    /// Outer radius beyond which this vortex alone is slower than `speed` (0 when it never is
    /// that fast). The speed falls monotonically outside the peak, so bisection finds it.
    pub fn outer_radius_above(&self, speed: f64) -> f64 {
        let peak_r = PEAK_X * self.radius;
        if self.speed_at(peak_r) < speed {
            return 0.0;
        }
        let (mut lo, mut hi) = (peak_r, peak_r * 2.0);
        while self.speed_at(hi) >= speed {
            hi *= 2.0;
        }
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.speed_at(mid) >= speed {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The whole current field: the sum of its vortices.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CurrentField {
    /// The vortices, summed.
    pub vortices: Vec<Vortex>,
}

impl CurrentField {
    /// True current velocity at `p`.
    #[inline]
    pub fn velocity(&self, p: Vector2<f64>) -> Vector2<f64> {
        self.vortices.iter().fold(Vector2::zeros(), |acc, v| acc + v.velocity(p))
    }

    /// True current speed at `p`.
    pub fn speed(&self, p: Vector2<f64>) -> f64 {
        self.velocity(p).norm()
    }
}

/// The HADCP's error model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HadcpConfig {
    /// Relative error bound on the measured speed (paper: 0.01).
    pub relative_error: f64,
    /// Absolute error bound per component (m/s; paper: 0.005).
    pub absolute_error: f64,
}

impl Default for HadcpConfig {
    fn default() -> Self {
        Self { relative_error: 0.01, absolute_error: 0.005 }
    }
}

impl HadcpConfig {
    /// One measurement of `truth`: a scale error drawn uniformly in `+-relative_error` and an
    /// offset per component drawn uniformly in `+-absolute_error`.
    #[inline]
    pub fn measure<R: Rng + ?Sized>(&self, truth: Vector2<f64>, rng: &mut R) -> Vector2<f64> {
        let scale = 1.0 + self.relative_error * (2.0 * rng.random::<f64>() - 1.0);
        let ex = self.absolute_error * (2.0 * rng.random::<f64>() - 1.0);
        let ey = self.absolute_error * (2.0 * rng.random::<f64>() - 1.0);
        truth * scale + Vector2::new(ex, ey)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn vortex() -> Vortex {
        Vortex { x: 155.0, y: 146.0, strength: 500.0, radius: 20.0 }
    }

    /// Central-difference divergence of the field at `p`.
    fn divergence(f: &CurrentField, p: Vector2<f64>, h: f64) -> f64 {
        let dx = Vector2::new(h, 0.0);
        let dy = Vector2::new(0.0, h);
        (f.velocity(p + dx).x - f.velocity(p - dx).x) / (2.0 * h)
            + (f.velocity(p + dy).y - f.velocity(p - dy).y) / (2.0 * h)
    }

    #[test]
    fn rotates_counter_clockwise_for_positive_strength() {
        let v = vortex();
        // East of the centre the flow goes north.
        let u = v.velocity(Vector2::new(v.x + 30.0, v.y));
        assert!(u.y > 0.0 && u.x.abs() < 1e-12);
    }

    #[test]
    fn circulation_tends_to_strength() {
        let v = vortex();
        let field = CurrentField { vortices: vec![v] };
        for (radius, tol) in [(20.0, 0.5), (60.0, 1e-3), (200.0, 1e-9)] {
            let n = 4000;
            let mut circ = 0.0;
            for k in 0..n {
                let th = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
                let p = Vector2::new(v.x + radius * th.cos(), v.y + radius * th.sin());
                let tangent = Vector2::new(-th.sin(), th.cos());
                circ += field.velocity(p).dot(&tangent) * radius * 2.0 * std::f64::consts::PI / n as f64;
            }
            // Inside the core the circulation is G (1 - e^{-r^2/d^2}), far away it is G.
            let expected = v.strength * (1.0 - (-(radius * radius) / (v.radius * v.radius)).exp());
            assert_relative_eq!(circ, expected, max_relative = 1e-6);
            assert!((circ - v.strength).abs() <= tol * v.strength, "r={radius}: {circ}");
        }
    }

    #[test]
    fn vorticity_integrates_to_strength() {
        // eq 13 is the curl of eq 12: its integral over the plane is Gamma.
        let v = vortex();
        let (n, half) = (400, 100.0);
        let h = 2.0 * half / n as f64;
        let mut total = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = Vector2::new(v.x - half + (i as f64 + 0.5) * h, v.y - half + (j as f64 + 0.5) * h);
                total += v.vorticity(p) * h * h;
            }
        }
        assert_relative_eq!(total, v.strength, max_relative = 1e-6);
    }

    #[test]
    fn peak_speed_and_outer_radius() {
        let v = vortex();
        // 0.1016 G / delta is the textbook Lamb-Oseen peak.
        assert_relative_eq!(v.peak_speed(), 0.101_58 * v.strength / v.radius, max_relative = 1e-3);
        let r = v.outer_radius_above(1.8);
        assert_relative_eq!(v.speed_at(r), 1.8, max_relative = 1e-9);
        assert!(v.speed_at(r * 1.01) < 1.8);
        // Table I's vortex never reaches the safe current.
        let table_i = Vortex { strength: 8.0, radius: 160.0, ..v };
        assert!(table_i.peak_speed() < 0.006);
        assert_eq!(table_i.outer_radius_above(1.8), 0.0);
    }

    #[test]
    fn hadcp_error_within_bounds() {
        use rand::SeedableRng;
        let cfg = HadcpConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let truth = Vector2::new(1.2, -0.7);
        for _ in 0..10_000 {
            let m = cfg.measure(truth, &mut rng);
            let bound = 0.01 * truth.x.abs().max(truth.y.abs()) + 0.005 + 1e-12;
            assert!((m - truth).x.abs() <= bound && (m - truth).y.abs() <= bound);
        }
    }

    proptest! {
        #[test]
        fn field_is_divergence_free(
            x in 0.0..400.0f64, y in 0.0..400.0f64,
            g1 in -800.0..800.0f64, g2 in -800.0..800.0f64,
            d1 in 5.0..200.0f64, d2 in 5.0..200.0f64,
        ) {
            let field = CurrentField { vortices: vec![
                Vortex { x: 155.0, y: 146.0, strength: g1, radius: d1 },
                Vortex { x: 212.0, y: 245.0, strength: g2, radius: d2 },
            ]};
            let p = Vector2::new(x, y);
            let scale = field.velocity(p).norm().max(1e-3);
            let div = divergence(&field, p, 1e-3);
            prop_assert!(div.abs() <= 1e-5 * scale.max(1.0), "div = {div}");
        }

        #[test]
        fn speed_is_bounded_by_peak(r in 0.0..1000.0f64, g in 1.0..1000.0f64, d in 1.0..300.0f64) {
            let v = Vortex { x: 0.0, y: 0.0, strength: g, radius: d };
            prop_assert!(v.speed_at(r) <= v.peak_speed() * (1.0 + 1e-9));
        }
    }
}
