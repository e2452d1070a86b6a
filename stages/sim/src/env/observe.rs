//! The observation of each vehicle (eq 14, and the extended one).

use super::*;

impl Env {
    /// Write agent `i`'s observation (eq 14; layout in [`obs_names`]).
    pub(super) fn observe(&mut self, i: usize) {
        let rc = self.rc;
        let a = &self.agents[i];
        let p = a.state.position();
        let psi = a.state.heading();
        self.circles.clear();
        for o in &self.cfg.obstacles {
            let c = Circle { centre: Vector2::new(o.x, o.y), radius: o.radius };
            if (c.centre - p).norm() <= rc + c.radius {
                self.circles.push(c);
            }
        }
        for (j, b) in self.agents.iter().enumerate() {
            if j != i && b.active {
                let c = Circle { centre: b.state.position(), radius: self.cfg.vehicle_radius };
                if (c.centre - p).norm() <= rc + c.radius {
                    self.circles.push(c);
                }
            }
        }
        let (s, c) = psi.sin_cos();
        let k = self.beams.len();
        let out = &mut self.obs[self.obs_offset[i]..self.obs_offset[i + 1]];
        let mut min_beam = 1.0f32;
        for (slot, b) in out[..k].iter_mut().zip(&self.beams) {
            let dir = Vector2::new(c * b.x - s * b.y, s * b.x + c * b.y);
            let mut d = wall_distance(p, dir, self.area).min(rc);
            for circle in &self.circles {
                d = d.min(circle_distance(p, dir, circle));
            }
            let l = (d.max(0.0) / rc) as f32;
            *slot = l;
            min_beam = min_beam.min(l);
        }
        let bearing_to = |q: Vector2<f64>| {
            let d = q - p;
            (d.norm(), wrap_angle(d.y.atan2(d.x) - psi))
        };
        let (goal_d, goal_b) = match a.role {
            Role::Pursuer => {
                let (d, b) = bearing_to(self.agents[a.goal].state.position());
                (d / self.diag, b)
            }
            Role::Evader => {
                let nearest = self.agents[..self.cfg.pursuers]
                    .iter()
                    .filter(|q| q.active)
                    .map(|q| bearing_to(q.state.position()))
                    .filter(|(d, _)| *d <= rc)
                    .min_by(|x, y| x.0.total_cmp(&y.0));
                match nearest {
                    Some((d, b)) => (d / rc, b),
                    None => (1.0, 0.0),
                }
            }
        };
        let safe = self.cfg.reward.safe_current;
        let done = self.terminated[i] || self.truncated[i];
        let pi = std::f64::consts::PI;
        out[k] = goal_d as f32;
        out[k + 1] = min_beam;
        out[k + 2] = (a.current_measured.x / safe) as f32;
        out[k + 3] = (a.current_measured.y / safe) as f32;
        out[k + 4] = (psi / pi) as f32;
        out[k + 5] = (goal_b / pi) as f32;
        out[k + 6] = if done { 1.0 } else { 0.0 };
        let mut at = k + COMMON;
        if a.role == Role::Evader {
            let (d, b) = bearing_to(a.target);
            out[at] = (d / self.diag) as f32;
            out[at + 1] = (b / pi) as f32;
            at += 2;
        }
        if self.cfg.observation.is_extended() {
            let lim = match a.role {
                Role::Pursuer => &self.cfg.pursuer,
                Role::Evader => &self.cfg.evader,
            };
            let nu = a.state.nu;
            // The current in the body frame, as the beams are.
            let m = a.current_measured;
            let (cb_x, cb_y) = (c * m.x + s * m.y, -s * m.x + c * m.y);
            let goal_raw = match a.role {
                Role::Pursuer => goal_d * self.diag,
                Role::Evader => goal_d * rc,
            };
            let side = |j: usize| self.agents[j].role == a.role;
            let mate = (0..self.agents.len())
                .filter(|&j| j != i && side(j) && self.agents[j].active)
                .map(|j| bearing_to(self.agents[j].state.position()))
                .filter(|(d, _)| *d <= rc)
                .min_by(|x, y| x.0.total_cmp(&y.0));
            let (mate_d, mate_s, mate_c) = match mate {
                Some((d, b)) => (d / rc, b.sin(), b.cos()),
                None => (1.0, 0.0, 0.0),
            };
            let extra = [
                nu.x / lim.v_max.max(1e-9),
                nu.y / lim.v_max.max(1e-9),
                nu.z / lim.w_max,
                psi.sin(),
                psi.cos(),
                goal_b.sin(),
                goal_b.cos(),
                cb_x / safe,
                cb_y / safe,
                2.0 * p.x / self.area.x - 1.0,
                2.0 * p.y / self.area.y - 1.0,
                (goal_raw / NEAR_SCALE).min(1.0),
                mate_d,
                mate_s,
                mate_c,
            ];
            for (slot, v) in out[at..at + EXTENDED].iter_mut().zip(extra) {
                *slot = v as f32;
            }
            at += EXTENDED;
        }
        if self.cfg.observation == Observation::ExtendedVortex {
            // The vortex whose danger region's edge is nearest (inside counts negative).
            let nearest = self
                .field
                .vortices
                .iter()
                .zip(&self.danger_radius)
                .map(|(v, r)| {
                    let (d, b) = bearing_to(Vector2::new(v.x, v.y));
                    (d - r, b)
                })
                .min_by(|x, y| x.0.total_cmp(&y.0));
            let extra = match nearest {
                Some((edge, b)) => [(edge / NEAR_SCALE).clamp(-1.0, 1.0), b.sin(), b.cos()],
                // No vortex: as far as the scale goes, and no bearing.
                None => [1.0, 0.0, 0.0],
            };
            for (slot, v) in out[at..at + VORTEX].iter_mut().zip(extra) {
                *slot = v as f32;
            }
        }
    }
}

/// Entries the extended observation appends.
pub(super) const EXTENDED: usize = 15;

/// Entries the extended-vortex observation appends to the extended one.
pub(super) const VORTEX: usize = 3;

/// The scale of the extended observation's goal distance (m): 1 at 100 m and beyond, so the
/// capture distance (25 m) reads 0.25 rather than eq 14's 0.044 of the diagonal.
pub(super) const NEAR_SCALE: f64 = 100.0;

/// Observation size of a role with `k` beams: K + 7 for a pursuer, K + 9 for an evader (eq
/// 14), and 15 more each in the extended observation.
pub fn obs_size(role: Role, k: usize, kind: Observation) -> usize {
    let paper = match role {
        Role::Pursuer => k + COMMON,
        Role::Evader => k + COMMON + 2,
    };
    match kind {
        Observation::Paper => paper,
        Observation::Extended => paper + EXTENDED,
        Observation::ExtendedVortex => paper + EXTENDED + VORTEX,
    }
}

/// Names of the observation entries of a role with `k` beams, with their scaling.
pub fn obs_names(role: Role, k: usize, kind: Observation) -> Vec<String> {
    let mut v: Vec<String> = (0..k).map(|b| format!("beam_{b}/r_c")).collect();
    match role {
        Role::Pursuer => v.push("evader_distance/diagonal".into()),
        Role::Evader => v.push("nearest_pursuer_distance/r_c".into()),
    }
    v.push("min_beam/r_c".into());
    v.push("current_x_measured/safe_current".into());
    v.push("current_y_measured/safe_current".into());
    v.push("heading/pi".into());
    match role {
        Role::Pursuer => v.push("evader_bearing/pi".into()),
        Role::Evader => v.push("nearest_pursuer_bearing/pi".into()),
    }
    v.push("done".into());
    if role == Role::Evader {
        v.push("target_distance/diagonal".into());
        v.push("target_bearing/pi".into());
    }
    if kind.is_extended() {
        for n in [
            "surge_velocity/v_max",
            "sway_velocity/v_max",
            "yaw_rate/w_max",
            "sin_heading",
            "cos_heading",
            "sin_goal_bearing",
            "cos_goal_bearing",
            "current_surge_measured/safe_current",
            "current_sway_measured/safe_current",
            "x/half_width-1",
            "y/half_height-1",
            "goal_distance/100m",
            "nearest_teammate_distance/r_c",
            "sin_nearest_teammate_bearing",
            "cos_nearest_teammate_bearing",
        ] {
            v.push(n.into());
        }
    }
    if kind == Observation::ExtendedVortex {
        for n in ["vortex_danger_edge_distance/100m", "sin_vortex_bearing", "cos_vortex_bearing"] {
            v.push(n.into());
        }
    }
    v
}
