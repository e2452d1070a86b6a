//! Vehicle motion (paper section III-A, eqs 1-5): the 3-DOF horizontal-plane model of Fossen
//! with REMUS 100 coefficients (Prestero 2001), a low-level velocity controller that turns the
//! commanded (v, w) into a force and moment within limits, and a kinematic mode.
//!
//! The body velocity `nu = [u, v, r]` is relative to the water; the current drifts the vehicle
//! (`eta_dot = J(eta) nu + [V_c; 0]`), Fossen's relative-velocity form for a slowly varying,
//! irrotational current.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{config_err, Result};

/// How the vehicle responds to a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum DynamicsMode {
    /// The body velocity equals the command at once (`nu = [v, 0, w]`).
    Kinematic,
    /// Fossen's model with the velocity controller.
    #[default]
    Fossen,
}

/// Hydrodynamic coefficients and controller settings of one vehicle.
///
/// Defaults: REMUS 100, Prestero (2001), "Verification of a six-degree of freedom simulation
/// model for the REMUS autonomous underwater vehicle", MIT/WHOI, tables 4.2-4.13. The thrust
/// and moment limits are raised above the real vehicle's so that the paper's action box
/// (3 m/s, 2 rad/s) is reachable; see docs/model.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Mass m (kg).
    pub mass: f64,
    /// Yaw moment of inertia I_zz (kg m^2).
    pub izz: f64,
    /// Added mass X_udot (kg).
    pub x_udot: f64,
    /// Added mass Y_vdot (kg).
    pub y_vdot: f64,
    /// Added mass Y_rdot (kg m).
    pub y_rdot: f64,
    /// Added mass N_vdot (kg m).
    pub n_vdot: f64,
    /// Added inertia N_rdot (kg m^2).
    pub n_rdot: f64,
    /// Linear surge damping X_u (kg/s).
    pub x_u: f64,
    /// Linear sway damping Y_v (kg/s).
    pub y_v: f64,
    /// Linear yaw damping N_r (kg m^2/s).
    pub n_r: f64,
    /// Quadratic surge damping X_u|u| (kg/m).
    pub x_uu: f64,
    /// Quadratic sway damping Y_v|v| (kg/m).
    pub y_vv: f64,
    /// Quadratic yaw damping N_r|r| (kg m^2).
    pub n_rr: f64,
    /// Largest surge thrust magnitude (N).
    pub max_thrust: f64,
    /// Largest yaw moment magnitude (N m).
    pub max_moment: f64,
    /// Surge speed loop bandwidth (1/s).
    pub surge_gain: f64,
    /// Yaw-rate loop bandwidth (1/s).
    pub yaw_gain: f64,
    /// Explicit-Euler sub-steps per environment step (eqs 4-5 applied with dt / substeps).
    pub substeps: u32,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass: 30.48,
            izz: 3.45,
            x_udot: -0.93,
            y_vdot: -35.5,
            y_rdot: 1.93,
            n_vdot: 1.93,
            n_rdot: -4.88,
            x_u: -0.5,
            y_v: -5.0,
            n_r: -2.0,
            x_uu: -1.62,
            y_vv: -131.0,
            n_rr: -94.0,
            max_thrust: 40.0,
            max_moment: 500.0,
            surge_gain: 1.0,
            yaw_gain: 4.0,
            substeps: 10,
        }
    }
}

impl VehicleParams {
    /// Check signs and ranges; `path` prefixes key paths.
    pub fn validate(&self, path: &str) -> Result<()> {
        let positive = [
            ("mass", self.mass),
            ("izz", self.izz),
            ("max_thrust", self.max_thrust),
            ("max_moment", self.max_moment),
            ("surge_gain", self.surge_gain),
            ("yaw_gain", self.yaw_gain),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_err(format!("{path}.{k}"), format!("expected a positive number, found {v}")));
            }
        }
        let non_positive = [
            ("x_udot", self.x_udot),
            ("y_vdot", self.y_vdot),
            ("n_rdot", self.n_rdot),
            ("x_u", self.x_u),
            ("y_v", self.y_v),
            ("n_r", self.n_r),
            ("x_uu", self.x_uu),
            ("y_vv", self.y_vv),
            ("n_rr", self.n_rr),
        ];
        for (k, v) in non_positive {
            if !(v.is_finite() && v <= 0.0) {
                return Err(config_err(
                    format!("{path}.{k}"),
                    format!("expected a hydrodynamic derivative <= 0 (SNAME sign convention), found {v}"),
                ));
            }
        }
        if !(1..=1000).contains(&self.substeps) {
            return Err(config_err(format!("{path}.substeps"), format!("expected 1..=1000, found {}", self.substeps)));
        }
        if Fossen::new(self).is_none() {
            return Err(config_err(path, "the inertia matrix M is not positive definite"));
        }
        Ok(())
    }
}

/// Pose and velocity of one vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    /// Position and heading `eta = [x, y, psi]` (m, m, rad).
    pub eta: Vector3<f64>,
    /// Body velocity relative to the water `nu = [u, v, r]` (m/s, m/s, rad/s).
    pub nu: Vector3<f64>,
}

impl VehicleState {
    /// Position in the plane.
    #[inline]
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.eta.x, self.eta.y)
    }

    /// Heading psi (rad), wrapped to [-pi, pi].
    #[inline]
    pub fn heading(&self) -> f64 {
        self.eta.z
    }
}

/// Rotation from body to world, J(eta) of eq 3.
#[inline]
pub fn rotation(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Wrap an angle to [-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut x = (a + std::f64::consts::PI) % two_pi;
    if x < 0.0 {
        x += two_pi;
    }
    x - std::f64::consts::PI
}

/// Fossen's model built from [`VehicleParams`].
#[derive(Debug, Clone)]
pub struct Fossen {
    p: VehicleParams,
    m: Matrix3<f64>,
    m_inv: Matrix3<f64>,
}

impl Fossen {
    /// Build the model; `None` when M is singular or not positive definite.
    pub fn new(p: &VehicleParams) -> Option<Self> {
        // M = M_RB + M_A, centre of gravity at the body origin (x_g = y_g = 0).
        let m = Matrix3::new(
            p.mass - p.x_udot,
            0.0,
            0.0,
            0.0,
            p.mass - p.y_vdot,
            -p.y_rdot,
            0.0,
            -p.n_vdot,
            p.izz - p.n_rdot,
        );
        m.cholesky()?;
        let m_inv = m.try_inverse()?;
        Some(Self { p: *p, m, m_inv })
    }

    /// The inertia matrix M_U of eq 2 (rigid body plus added mass).
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.m
    }

    /// Coriolis-centripetal matrix C_U(nu) = C_RB(nu) + C_A(nu) (eq 2; Fossen 2011, ch. 6, with the
    /// added-mass derivatives' SNAME signs).
    #[inline]
    pub fn coriolis(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let p = &self.p;
        let (u, v, r) = (nu.x, nu.y, nu.z);
        let a = p.y_vdot * v + p.y_rdot * r;
        let b = p.x_udot * u;
        Matrix3::new(0.0, 0.0, -p.mass * v + a, 0.0, 0.0, p.mass * u - b, p.mass * v - a, -p.mass * u + b, 0.0)
    }

    /// Damping matrix D_U(nu): linear plus quadratic, diagonal (eq 2).
    #[inline]
    pub fn damping(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let p = &self.p;
        Matrix3::from_diagonal(&Vector3::new(
            -(p.x_u + p.x_uu * nu.x.abs()),
            -(p.y_v + p.y_vv * nu.y.abs()),
            -(p.n_r + p.n_rr * nu.z.abs()),
        ))
    }

    /// The velocity controller: feedback on surge speed and yaw rate plus feed-forward of
    /// C and D, clipped to the thrust and moment limits. Sway is not actuated.
    #[inline]
    pub fn controller(&self, nu: &Vector3<f64>, surge_cmd: f64, yaw_rate_cmd: f64) -> Vector3<f64> {
        let bias = self.coriolis(nu) * nu + self.damping(nu) * nu;
        let tau_u = self.m[(0, 0)] * self.p.surge_gain * (surge_cmd - nu.x) + bias.x;
        let tau_r = self.m[(2, 2)] * self.p.yaw_gain * (yaw_rate_cmd - nu.z) + bias.z;
        Vector3::new(
            tau_u.clamp(-self.p.max_thrust, self.p.max_thrust),
            0.0,
            tau_r.clamp(-self.p.max_moment, self.p.max_moment),
        )
    }

    /// Advance one environment step of length `dt` under the command and a current that is
    /// held constant over the step; eqs 4-5 with `substeps` explicit-Euler sub-steps.
    pub fn step(&self, s: &mut VehicleState, surge_cmd: f64, yaw_rate_cmd: f64, current: Vector2<f64>, dt: f64) {
        let h = dt / self.p.substeps as f64;
        for _ in 0..self.p.substeps {
            let tau = self.controller(&s.nu, surge_cmd, yaw_rate_cmd);
            // eq 5: F = tau - C nu - D nu (G = 0 for a neutrally buoyant vehicle in the plane).
            let f = tau - self.coriolis(&s.nu) * s.nu - self.damping(&s.nu) * s.nu;
            let nu_next = s.nu + self.m_inv * f * h;
            // eq 4 (with the current's drift).
            kinematic_update(s, current, h);
            s.nu = nu_next;
        }
        s.eta.z = wrap_angle(s.eta.z);
    }
}

/// eq 4: `eta += h (J(eta) nu + [V_c; 0])`.
#[inline]
pub fn kinematic_update(s: &mut VehicleState, current: Vector2<f64>, h: f64) {
    let (sin, cos) = s.eta.z.sin_cos();
    let (u, v, r) = (s.nu.x, s.nu.y, s.nu.z);
    s.eta.x += h * (cos * u - sin * v + current.x);
    s.eta.y += h * (sin * u + cos * v + current.y);
    s.eta.z += h * r;
}

/// A built vehicle model: kinematic or Fossen.
#[derive(Debug, Clone)]
pub enum Dynamics {
    /// Body velocity equals the command.
    Kinematic,
    /// Fossen's model with the controller.
    Fossen(Box<Fossen>),
}

impl Dynamics {
    /// Build from the mode and parameters.
    pub fn new(mode: DynamicsMode, params: &VehicleParams) -> Result<Self> {
        Ok(match mode {
            DynamicsMode::Kinematic => Dynamics::Kinematic,
            DynamicsMode::Fossen => Dynamics::Fossen(Box::new(
                Fossen::new(params).ok_or_else(|| config_err("dynamics.vehicle", "M is not positive definite"))?,
            )),
        })
    }

    /// Advance one step of `dt` seconds.
    #[inline]
    pub fn step(&self, s: &mut VehicleState, surge_cmd: f64, yaw_rate_cmd: f64, current: Vector2<f64>, dt: f64) {
        match self {
            Dynamics::Kinematic => {
                s.nu = Vector3::new(surge_cmd, 0.0, yaw_rate_cmd);
                kinematic_update(s, current, dt);
                s.eta.z = wrap_angle(s.eta.z);
            }
            Dynamics::Fossen(f) => f.step(s, surge_cmd, yaw_rate_cmd, current, dt),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn run(d: &Dynamics, cmd: (f64, f64), current: Vector2<f64>, seconds: f64) -> VehicleState {
        let mut s = VehicleState::default();
        let steps = (seconds / 0.25) as usize;
        for _ in 0..steps {
            d.step(&mut s, cmd.0, cmd.1, current, 0.25);
        }
        s
    }

    #[test]
    fn settles_on_commanded_speed_and_yaw_rate() {
        let d = Dynamics::new(DynamicsMode::Fossen, &VehicleParams::default()).unwrap();
        for cmd in [(1.5, 0.0), (3.0, 0.0), (2.0, 0.3), (1.0, -1.0), (3.0, -0.5), (0.5, 0.05), (0.5, 1.0)] {
            let s = run(&d, cmd, Vector2::zeros(), 60.0);
            assert_relative_eq!(s.nu.x, cmd.0, epsilon = 1e-3);
            assert_relative_eq!(s.nu.z, cmd.1, epsilon = 1e-3);
        }
    }

    #[test]
    fn tight_fast_turns_saturate_thrust_and_keep_the_yaw_rate() {
        // Sway drag in a 2 rad/s turn needs more thrust than the limit: the yaw rate is met,
        // the speed is not (see the envelope in docs/model.md).
        let d = Dynamics::new(DynamicsMode::Fossen, &VehicleParams::default()).unwrap();
        let s = run(&d, (3.0, 2.0), Vector2::zeros(), 60.0);
        assert_relative_eq!(s.nu.z, 2.0, epsilon = 1e-3);
        assert!(s.nu.x < 1.0, "u = {}", s.nu.x);
    }

    #[test]
    fn straight_run_covers_the_expected_distance() {
        let d = Dynamics::new(DynamicsMode::Fossen, &VehicleParams::default()).unwrap();
        let s = run(&d, (2.0, 0.0), Vector2::zeros(), 100.0);
        // A first-order surge loop with a 1 s time constant lags about 1 s behind.
        assert!(s.eta.x > 2.0 * 97.0 && s.eta.x < 2.0 * 100.0, "x = {}", s.eta.x);
        assert!(s.eta.y.abs() < 1e-9 && s.eta.z.abs() < 1e-12);
    }

    #[test]
    fn stopped_vehicle_drifts_with_the_current() {
        let c = Vector2::new(0.4, -0.3);
        for mode in [DynamicsMode::Fossen, DynamicsMode::Kinematic] {
            let d = Dynamics::new(mode, &VehicleParams::default()).unwrap();
            let mut s = VehicleState { nu: Vector3::new(2.0, 0.0, 0.5), ..VehicleState::default() };
            for _ in 0..400 {
                d.step(&mut s, 0.0, 0.0, c, 0.25);
            }
            let before = s.position();
            d.step(&mut s, 0.0, 0.0, c, 0.25);
            let ground = (s.position() - before) / 0.25;
            assert_relative_eq!(ground, c, epsilon = 1e-4);
        }
    }

    #[test]
    fn thrust_and_moment_stay_within_limits() {
        let p = VehicleParams::default();
        let f = Fossen::new(&p).unwrap();
        let tau = f.controller(&Vector3::zeros(), 100.0, -100.0);
        assert_relative_eq!(tau.x, p.max_thrust);
        assert_relative_eq!(tau.z, -p.max_moment);
        assert_eq!(tau.y, 0.0);
    }

    #[test]
    fn coriolis_is_skew_symmetric() {
        // Energy conservation: nu^T C(nu) nu = 0 for the skew-symmetric parametrisation.
        let f = Fossen::new(&VehicleParams::default()).unwrap();
        let nu = Vector3::new(1.3, -0.4, 0.7);
        let c = f.coriolis(&nu);
        assert_relative_eq!(c + c.transpose(), Matrix3::zeros(), epsilon = 1e-12);
        assert_relative_eq!(nu.dot(&(c * nu)), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn bad_parameters_are_named() {
        let p = VehicleParams { y_vv: 3.0, ..VehicleParams::default() };
        let e = p.validate("dynamics.vehicle").unwrap_err().to_string();
        assert!(e.starts_with("dynamics.vehicle.y_vv:"), "{e}");
    }

    proptest! {
        #[test]
        fn wrap_angle_is_in_range(a in -1e4..1e4f64) {
            let w = wrap_angle(a);
            prop_assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&w));
            prop_assert!(((a - w) / (2.0 * std::f64::consts::PI)).round() * 2.0 * std::f64::consts::PI - (a - w) < 1e-6);
        }

        #[test]
        fn speed_stays_bounded(v in 0.0..3.0f64, w in -2.0..2.0f64, cx in -2.0..2.0f64, cy in -2.0..2.0f64) {
            let d = Dynamics::new(DynamicsMode::Fossen, &VehicleParams::default()).unwrap();
            let s = run(&d, (v, w), Vector2::new(cx, cy), 20.0);
            prop_assert!(s.nu.iter().all(|x| x.is_finite()));
            prop_assert!(s.nu.x.abs() <= 3.0 + 1e-6 && s.nu.y.abs() < 3.0);
        }
    }
}
