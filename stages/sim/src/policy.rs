//! Scripted and random policies: the baselines that need no learning (issue: pure pursuit
//! with obstacle and vortex avoidance; an evader that flees the nearest pursuer and heads for
//! its target point; uniform random commands).
//!
//! The scripted vehicles steer along a potential field built from the map: they know the
//! obstacles and, through the HADCP's long-range profile (paper section III), the vortex
//! centres. They also steer against the measured current.

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dynamics::wrap_angle;
use crate::env::{Action, Env, Role};

/// Something that turns the environment's state into a command for one agent.
pub trait Policy {
    /// The command for agent `agent` now.
    fn act(&mut self, env: &Env, agent: usize) -> Action;
    /// Called at the start of each episode with that episode's seed.
    fn reset(&mut self, _seed: u64) {}
    /// The command now, or `None` from a policy that computes with others in one batch: it
    /// has queued its request, and after the runner has flushed the batches,
    /// [`Policy::deferred`] gives the command. By default, the command now.
    fn request(&mut self, env: &Env, agent: usize) -> Option<Action> {
        Some(self.act(env, agent))
    }
    /// The command of a request that returned `None`, after the flush.
    fn deferred(&mut self, env: &Env, agent: usize) -> Action {
        self.act(env, agent)
    }
}

/// The policies that need no training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BuiltinPolicy {
    /// [`ScriptedPursuer`] or [`ScriptedEvader`] by role.
    Scripted,
    /// [`RandomPolicy`].
    Random,
}

impl BuiltinPolicy {
    /// Build one policy for an agent of `role`; `seed` seeds the random one.
    pub fn build(self, role: Role, seed: u64) -> Box<dyn Policy + Send> {
        match (self, role) {
            (BuiltinPolicy::Scripted, Role::Pursuer) => Box::new(ScriptedPursuer::default()),
            (BuiltinPolicy::Scripted, Role::Evader) => Box::new(ScriptedEvader::default()),
            (BuiltinPolicy::Random, _) => Box::new(RandomPolicy::new(seed)),
        }
    }
}

/// Uniform commands over the role's action box.
#[derive(Debug, Clone)]
pub struct RandomPolicy {
    rng: ChaCha8Rng,
    seed: u64,
}

impl RandomPolicy {
    /// A random policy with its own stream.
    pub fn new(seed: u64) -> Self {
        Self { rng: ChaCha8Rng::seed_from_u64(seed), seed }
    }
}

impl Policy for RandomPolicy {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        let l = env.limits(env.role(agent));
        Action::new(self.rng.random_range(l.v_min..=l.v_max), self.rng.random_range(-l.w_max..=l.w_max))
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed ^ seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    }
}

/// Gains of the potential field shared by both scripted roles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Avoidance {
    /// Distance kept from obstacle surfaces, walls and other vehicles, and beyond a vortex's
    /// dangerous region (m); a little more than the safe distance of eq 18.
    pub keep_out: f64,
    /// Obstacles and walls repel within this distance beyond `keep_out` (m).
    pub obstacle_range: f64,
    /// Vortices repel within this distance beyond `keep_out` (m).
    pub vortex_range: f64,
    /// Other vehicles repel within this distance beyond `keep_out` (m).
    pub vehicle_range: f64,
    /// Strength of the repulsion relative to the unit goal direction.
    pub gain: f64,
    /// Yaw-rate gain on the heading error (1/s).
    pub heading_gain: f64,
}

impl Default for Avoidance {
    fn default() -> Self {
        Self {
            keep_out: 20.0,
            obstacle_range: 25.0,
            vortex_range: 20.0,
            vehicle_range: 12.0,
            gain: 2.0,
            heading_gain: 2.0,
        }
    }
}

impl Avoidance {
    /// Repulsion at agent `i` from everything but the agents in `ignore`: a push away from each
    /// hazard plus a push around it, on the side of `towards`. It grows without bound as the
    /// vehicle nears `keep_out`.
    fn repulsion(&self, env: &Env, i: usize, towards: Vector2<f64>, ignore: &[usize]) -> Vector2<f64> {
        let cfg = env.config();
        let p = env.state(i).position();
        let mut f = Vector2::zeros();
        let keep = self.keep_out;
        let mut push = |centre_dir: Vector2<f64>, surface: f64, range: f64, around: bool| {
            let s = surface - keep;
            if s >= range {
                return;
            }
            let x = (s / range).max(0.05);
            let k = self.gain * (1.0 - x) * (1.0 - x) / x;
            f += centre_dir * k;
            if around {
                let t = Vector2::new(-centre_dir.y, centre_dir.x);
                let t = if t.dot(&towards) >= 0.0 { t } else { -t };
                f += t * k.min(2.0);
            }
        };
        let [w, h] = cfg.area;
        push(Vector2::new(1.0, 0.0), p.x, self.obstacle_range, false);
        push(Vector2::new(-1.0, 0.0), w - p.x, self.obstacle_range, false);
        push(Vector2::new(0.0, 1.0), p.y, self.obstacle_range, false);
        push(Vector2::new(0.0, -1.0), h - p.y, self.obstacle_range, false);
        for o in &cfg.obstacles {
            let d = p - Vector2::new(o.x, o.y);
            let n = d.norm().max(1e-9);
            push(d / n, n - o.radius, self.obstacle_range, true);
        }
        for (k, v) in cfg.vortices.iter().enumerate() {
            let r = env.danger_radius(k);
            if r == 0.0 {
                continue;
            }
            let d = p - Vector2::new(v.x, v.y);
            let n = d.norm().max(1e-9);
            // The dangerous region itself is the hazard; keep_out is added beyond it.
            push(d / n, n - r, self.vortex_range, true);
        }
        for j in 0..env.n_agents() {
            if j == i || !env.active(j) || ignore.contains(&j) {
                continue;
            }
            let d = p - env.state(j).position();
            let n = d.norm().max(1e-9);
            push(d / n, n, self.vehicle_range, true);
        }
        f
    }

    /// Command that makes good the ground direction `dir` at speed `speed`, against the
    /// measured current.
    fn steer(&self, env: &Env, i: usize, dir: Vector2<f64>, speed: f64) -> Action {
        let l = env.limits(env.role(i));
        let n = dir.norm();
        if n < 1e-9 {
            return Action::new(l.v_min, 0.0);
        }
        let water = dir / n * speed - env.measured_current(i);
        let want = water.y.atan2(water.x);
        let err = wrap_angle(want - env.state(i).heading());
        let w = (self.heading_gain * err).clamp(-l.w_max, l.w_max);
        let v = (water.norm().min(l.v_max) * err.cos().max(0.25)).clamp(l.v_min, l.v_max);
        Action::new(v, w)
    }
}

/// Pure pursuit of the evader with obstacle, wall, vortex and vehicle avoidance. It slows
/// down inside the capture ring so as not to come within the safe distance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScriptedPursuer {
    /// The potential field.
    pub avoidance: Avoidance,
}

impl Policy for ScriptedPursuer {
    fn act(&mut self, env: &Env, i: usize) -> Action {
        let p = env.state(i).position();
        let to_goal = env.goal_position(i) - p;
        let d = to_goal.norm().max(1e-9);
        let goal_dir = to_goal / d;
        let g = env.goal_agent(i);
        let dir = goal_dir + self.avoidance.repulsion(env, i, goal_dir, &[g]);
        let l = env.limits(Role::Pursuer);
        let ring = env.config().reward;
        let speed = if d < ring.target_distance {
            l.v_max * ((d - ring.safe_distance) / (ring.target_distance - ring.safe_distance)).clamp(0.0, 1.0)
        } else {
            l.v_max
        };
        self.avoidance.steer(env, i, dir, speed)
    }
}

/// Flees the pursuers it can see and heads for its target point, avoiding hazards.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScriptedEvader {
    /// The potential field.
    pub avoidance: Avoidance,
    /// Weight of fleeing relative to heading for the target.
    pub flee_gain: f64,
}

impl Default for ScriptedEvader {
    fn default() -> Self {
        Self { avoidance: Avoidance::default(), flee_gain: 1.5 }
    }
}

impl Policy for ScriptedEvader {
    fn act(&mut self, env: &Env, i: usize) -> Action {
        let p = env.state(i).position();
        let to_target = env.goal_position(i) - p;
        let mut dir = to_target / to_target.norm().max(1e-9);
        let rc = env.detection_radius();
        let mut pursuers = Vec::new();
        for j in 0..env.config().pursuers {
            if !env.active(j) {
                continue;
            }
            let away = p - env.state(j).position();
            let d = away.norm().max(1e-9);
            if d <= rc {
                dir += away / d * self.flee_gain * (rc / d).min(10.0) / 2.0;
                pursuers.push(j);
            }
        }
        let towards = dir;
        dir += self.avoidance.repulsion(env, i, towards, &pursuers);
        self.avoidance.steer(env, i, dir, env.limits(Role::Evader).v_max)
    }
}
