//! Captures, respawns, new target points, contacts and terminations (eqs 17-21).

use super::*;

impl Env {
    /// Captures, respawns, new target points and terminations, after the rewards are known.
    pub(super) fn resolve_events(&mut self) -> Result<()> {
        let n = self.n_agents();
        let np = self.cfg.pursuers;
        let target_distance = self.cfg.reward.target_distance;
        let mut game_over = false;
        for i in 0..np {
            let g = self.agents[i].goal;
            if !(self.agents[i].active && self.agents[g].active) || self.infos[i].goal_distance > target_distance {
                continue;
            }
            self.infos[i].captures += 1;
            self.infos[g].captures += 1;
            match self.capture {
                OnCapture::Respawn => {
                    if !self.infos[g].respawned {
                        self.respawn(g)?;
                    }
                }
                OnCapture::End => game_over = true,
            }
        }
        for i in np..n {
            if !self.agents[i].active {
                continue;
            }
            // Stage 1's evaders are targets to chase: a crash places them anew.
            if self.infos[i].end.is_some() && self.capture == OnCapture::Respawn && !game_over {
                self.infos[i].end = None;
                if !self.infos[i].respawned {
                    self.respawn(i)?;
                }
            }
            if self.agents[i].active && !self.infos[i].respawned && self.infos[i].goal_distance <= target_distance {
                self.agents[i].target = self.new_target(i)?;
                let p = self.agents[i].state.position();
                self.agents[i].prev_goal_distance = (self.agents[i].target - p).norm();
            }
        }
        if game_over {
            for i in 0..n {
                if self.agents[i].active && self.infos[i].end.is_none() {
                    self.infos[i].end = Some(EndReason::Captured);
                }
            }
        }
        for i in 0..n {
            if self.agents[i].active && self.infos[i].end.is_some() {
                self.agents[i].active = false;
                self.terminated[i] = true;
            }
        }
        // A respawned evader changed position: its pursuers measure progress from there.
        for i in 0..np {
            let g = self.agents[i].goal;
            if self.infos[g].respawned && self.agents[i].active {
                let d = (self.agents[g].state.position() - self.agents[i].state.position()).norm();
                self.agents[i].prev_goal_distance = d;
            }
        }
        Ok(())
    }

    pub(super) fn respawn(&mut self, e: usize) -> Result<()> {
        let others: Vec<Vector2<f64>> = (0..self.n_agents())
            .filter(|&j| j != e && self.agents[j].active)
            .map(|j| self.agents[j].state.position())
            .collect();
        let pursuers: Vec<Vector2<f64>> = (0..self.cfg.pursuers)
            .filter(|&j| self.agents[j].active)
            .map(|j| self.agents[j].state.position())
            .collect();
        let p = self.free_point(&others, &pursuers, "a respawned evader")?;
        let psi = self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let a = &mut self.agents[e];
        a.state = VehicleState { eta: Vector3::new(p.x, p.y, psi), nu: Vector3::zeros() };
        a.current_true = self.field.velocity(p);
        a.current_measured = self.cfg.hadcp.measure(a.current_true, &mut self.rng);
        a.in_danger = false;
        self.infos[e].respawned = true;
        self.agents[e].target = self.new_target(e)?;
        self.agents[e].prev_goal_distance = (self.agents[e].target - p).norm();
        Ok(())
    }

    pub(super) fn new_target(&mut self, e: usize) -> Result<Vector2<f64>> {
        let me = [self.agents[e].state.position()];
        self.free_point(&[], &me, "an evader's target point")
    }

    /// A random point clear of walls, obstacles and vortices, at least twice the safe distance
    /// from `near` and at least `spawn.min_separation` from `far_from`.
    pub(super) fn free_point(
        &mut self,
        near: &[Vector2<f64>],
        far_from: &[Vector2<f64>],
        what: &str,
    ) -> Result<Vector2<f64>> {
        let s = self.cfg.spawn;
        let [w, h] = self.cfg.area;
        let keep = 2.0 * self.cfg.reward.safe_distance;
        for _ in 0..s.max_tries {
            let p = Vector2::new(
                self.rng.random_range(s.wall_margin..w - s.wall_margin),
                self.rng.random_range(s.wall_margin..h - s.wall_margin),
            );
            let clear_near = near.iter().all(|q| (p - q).norm() >= keep);
            let clear_far = far_from.iter().all(|q| (p - q).norm() >= s.min_separation);
            if clear_near && clear_far && self.clear_of_hazards(p) {
                return Ok(p);
            }
        }
        Err(Error::Spawn { what: what.into(), tries: s.max_tries })
    }

    /// A pursuer's start under `spawn.pursuer_spread`: between `min` and `max` m from the last
    /// of `placed` (uniform over that ring's area), at least `min` from all of them, and clear
    /// of walls, obstacles and vortices by the spawn margins.
    pub(super) fn point_near(&mut self, placed: &[Vector2<f64>], spread: PursuerSpread) -> Result<Vector2<f64>> {
        let s = self.cfg.spawn;
        let [w, h] = self.cfg.area;
        let centre = *placed.last().expect("pursuer 0 is placed first");
        for _ in 0..s.max_tries {
            let r = self.rng.random_range(spread.min * spread.min..=spread.max * spread.max).sqrt();
            let a = self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let p = centre + Vector2::new(r * a.cos(), r * a.sin());
            let inside = (s.wall_margin..=w - s.wall_margin).contains(&p.x)
                && (s.wall_margin..=h - s.wall_margin).contains(&p.y);
            if inside && self.clear_of_hazards(p) && placed.iter().all(|q| (p - q).norm() >= spread.min) {
                return Ok(p);
            }
        }
        Err(Error::Spawn { what: "a pursuer near its teammate (spawn.pursuer_spread)".into(), tries: s.max_tries })
    }

    /// Whether `p` keeps the spawn margins from obstacles and vortices, and is outside the
    /// dangerous current.
    fn clear_of_hazards(&self, p: Vector2<f64>) -> bool {
        let s = self.cfg.spawn;
        self.cfg.obstacles.iter().all(|o| (p - Vector2::new(o.x, o.y)).norm() - o.radius >= s.obstacle_margin)
            && self
                .cfg
                .vortices
                .iter()
                .zip(&self.danger_radius)
                .all(|(v, r)| *r == 0.0 || (p - Vector2::new(v.x, v.y)).norm() >= r + s.vortex_margin)
            && self.field.speed(p) < self.cfg.reward.safe_current
    }

    /// Agent `i`'s clearance now (m): what eq 18 tests, the smallest distance to an obstacle
    /// surface, a wall or another active vehicle's centre.
    pub fn clearance(&self, i: usize) -> f64 {
        self.clearance_and_contact(i).0
    }

    /// Clearance for eq 18 and what, if anything, the vehicle touched.
    pub(super) fn clearance_and_contact(&self, i: usize) -> (f64, Option<EndReason>) {
        let rad = self.cfg.vehicle_radius;
        let p = self.agents[i].state.position();
        let [w, h] = self.cfg.area;
        let wall = p.x.min(p.y).min(w - p.x).min(h - p.y);
        let mut clearance = wall;
        let mut end = if wall <= rad { Some(EndReason::Boundary) } else { None };
        for o in &self.cfg.obstacles {
            let d = (p - Vector2::new(o.x, o.y)).norm() - o.radius;
            clearance = clearance.min(d);
            if d <= rad {
                end = Some(EndReason::Collision);
            }
        }
        for (j, b) in self.agents.iter().enumerate() {
            if j == i || !b.active {
                continue;
            }
            let d = (p - b.state.position()).norm();
            clearance = clearance.min(d);
            if d <= 2.0 * rad {
                end = Some(EndReason::Collision);
            }
        }
        if end.is_none() && self.agents[i].current_true.norm() >= self.cfg.core_current {
            end = Some(EndReason::Vortex);
        }
        (clearance, end)
    }
}

/// For each vortex, the farthest point of the total field's region above `safe` among the
/// points nearer to that vortex than to any other, found by marching along 64 rays in 0.5 m
/// steps. Superposed vortices bend the regions into crescents that reach beyond a single
/// vortex's radius; the circle of this radius contains that vortex's part.
pub(super) fn danger_radii(field: &CurrentField, safe: f64) -> Vec<f64> {
    let vs = &field.vortices;
    vs.iter()
        .enumerate()
        .map(|(k, v)| {
            let single = v.outer_radius_above(safe);
            let reach = 2.0 * single.max(v.radius) + 100.0;
            let c = Vector2::new(v.x, v.y);
            let mut best: f64 = 0.0;
            for d in 0..64 {
                let a = d as f64 / 64.0 * std::f64::consts::TAU;
                let dir = Vector2::new(a.cos(), a.sin());
                let mut r = 0.5;
                while r <= reach {
                    let p = c + dir * r;
                    let nearest =
                        vs.iter().enumerate().all(|(j, w)| j == k || (p - Vector2::new(w.x, w.y)).norm() >= r);
                    if nearest && field.speed(p) >= safe {
                        best = best.max(r);
                    }
                    r += 0.5;
                }
            }
            best
        })
        .collect()
}
