//! The game as a multi-agent environment in the spirit of PettingZoo's parallel API
//! (paper section IV-A): `reset(seed)` gives every agent's observation, `step(actions)` gives
//! observations, rewards, terminated, truncated and info per agent.
//!
//! Agents are indexed: pursuers `0..N`, then the evaders. The observation (eq 14) has a fixed
//! size per role; termination (collision, boundary, vortex core, game over) is kept apart from
//! truncation (the step limit, or the other side has left the game).

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::current::CurrentField;
use crate::dynamics::{wrap_angle, Dynamics, VehicleState};
use crate::error::{Error, Result};
use crate::reward::{RewardInputs, RewardTerms};
use crate::scenario::{Observation, OnCapture, RoleLimits, ScenarioConfig};
use crate::sonar::{circle_distance, wall_distance, Circle};

/// The side a vehicle plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// A pursuer AUV (PAUV).
    Pursuer,
    /// An evader AUV (EAUV).
    Evader,
}

impl Role {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Pursuer => "pursuer",
            Role::Evader => "evader",
        }
    }
}

/// A command: surge speed v (m/s) and yaw rate w (rad/s) (eq 16).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Action {
    /// Commanded surge speed (m/s).
    pub v: f64,
    /// Commanded yaw rate (rad/s).
    pub w: f64,
}

impl Action {
    /// A command.
    pub fn new(v: f64, w: f64) -> Self {
        Self { v, w }
    }

    /// Clamped into a role's action box (eq 15).
    #[inline]
    pub fn clamped(self, l: &RoleLimits) -> Self {
        Self { v: self.v.clamp(l.v_min, l.v_max), w: self.w.clamp(-l.w_max, l.w_max) }
    }
}

/// Why a vehicle's episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndReason {
    /// Touched an obstacle or another vehicle.
    Collision,
    /// Touched the boundary of the area.
    Boundary,
    /// Entered a vortex core (current at or above `core_current`).
    Vortex,
    /// The evader was captured (stage 2): the game is over for everyone.
    Captured,
    /// The step limit was reached (truncation).
    StepLimit,
    /// The other side has left the game (truncation).
    NoOpponent,
}

impl EndReason {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            EndReason::Collision => "collision",
            EndReason::Boundary => "boundary",
            EndReason::Vortex => "vortex",
            EndReason::Captured => "captured",
            EndReason::StepLimit => "step-limit",
            EndReason::NoOpponent => "no-opponent",
        }
    }

    /// Whether this end is a truncation rather than a termination.
    pub fn is_truncation(self) -> bool {
        matches!(self, EndReason::StepLimit | EndReason::NoOpponent)
    }
}

/// Per-agent facts about one step, beyond the reward.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentInfo {
    /// The reward's unweighted terms (eqs 18-21).
    pub terms: RewardTerms,
    /// Clearance to the nearest obstacle surface, wall or vehicle centre (m).
    pub clearance: f64,
    /// Distance to the goal (m): evader for a pursuer, target point for an evader.
    pub goal_distance: f64,
    /// Captures this step (a pursuer's of its evader; an evader's of itself).
    pub captures: u32,
    /// The vehicle entered a region where the true current is at least the safe current.
    pub entered_vortex: bool,
    /// Stage 1: the evader was placed anew (after a capture or a crash).
    pub respawned: bool,
    /// Why the vehicle's episode ended this step, if it did.
    pub end: Option<EndReason>,
}

#[derive(Debug, Clone)]
struct Agent {
    role: Role,
    /// Pursuer: index of its evader. Evader: unused.
    goal: usize,
    /// Evader: its target point.
    target: Vector2<f64>,
    state: VehicleState,
    active: bool,
    prev_goal_distance: f64,
    current_true: Vector2<f64>,
    current_measured: Vector2<f64>,
    in_danger: bool,
    last_action: Action,
}

/// The environment.
#[derive(Debug, Clone)]
pub struct Env {
    cfg: ScenarioConfig,
    dynamics: Dynamics,
    field: CurrentField,
    /// Outer radius of each vortex's region above the safe current (m).
    danger_radius: Vec<f64>,
    beams: Vec<Vector2<f64>>,
    rc: f64,
    area: Vector2<f64>,
    diag: f64,
    capture: OnCapture,
    rng: ChaCha8Rng,
    t: u32,
    running: bool,
    agents: Vec<Agent>,
    obs: Vec<f32>,
    obs_offset: Vec<usize>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<AgentInfo>,
    circles: Vec<Circle>,
}

/// Observation entries shared by both roles after the K beams (eq 14).
const COMMON: usize = 7;

/// What one step returns, owned (the PettingZoo-style form).
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// Next observation per agent.
    pub observations: Vec<Vec<f32>>,
    /// Reward per agent (eq 22).
    pub rewards: Vec<f64>,
    /// The agent's episode really ended.
    pub terminated: Vec<bool>,
    /// The agent's episode was cut off.
    pub truncated: Vec<bool>,
    /// Extra facts per agent.
    pub infos: Vec<AgentInfo>,
}

impl Env {
    /// Build an environment; validates the scenario.
    pub fn new(cfg: ScenarioConfig) -> Result<Self> {
        cfg.validate()?;
        let dynamics = Dynamics::new(cfg.dynamics.mode, &cfg.dynamics.vehicle)?;
        let field = CurrentField { vortices: cfg.vortices.clone() };
        let danger_radius = danger_radii(&field, cfg.reward.safe_current);
        let area = Vector2::new(cfg.area[0], cfg.area[1]);
        let n = cfg.pursuers + cfg.evaders();
        let mut agents = Vec::with_capacity(n);
        for i in 0..n {
            let role = if i < cfg.pursuers { Role::Pursuer } else { Role::Evader };
            let goal = if role == Role::Pursuer {
                if cfg.stage == 1 {
                    cfg.pursuers + i
                } else {
                    cfg.pursuers
                }
            } else {
                i
            };
            agents.push(Agent {
                role,
                goal,
                target: Vector2::zeros(),
                state: VehicleState::default(),
                active: false,
                prev_goal_distance: 0.0,
                current_true: Vector2::zeros(),
                current_measured: Vector2::zeros(),
                in_danger: false,
                last_action: Action::default(),
            });
        }
        let k = cfg.sonar.beams;
        let kind = cfg.observation;
        let mut obs_offset = Vec::with_capacity(n + 1);
        let mut off = 0;
        for a in &agents {
            obs_offset.push(off);
            off += obs_size(a.role, k, kind);
        }
        obs_offset.push(off);
        Ok(Self {
            beams: cfg.sonar.beam_directions(),
            rc: cfg.sonar.detection_radius(),
            capture: cfg.capture_rule(),
            diag: area.norm(),
            area,
            dynamics,
            field,
            danger_radius,
            rng: ChaCha8Rng::seed_from_u64(0),
            t: 0,
            running: false,
            agents,
            obs: vec![0.0; off],
            obs_offset,
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![AgentInfo::default(); n],
            circles: Vec::with_capacity(cfg.obstacles.len() + n),
            cfg,
        })
    }

    /// The scenario, resolved.
    pub fn config(&self) -> &ScenarioConfig {
        &self.cfg
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }

    /// Role of agent `i`.
    pub fn role(&self, i: usize) -> Role {
        self.agents[i].role
    }

    /// Names in PettingZoo style: `pursuer_0`, ..., `evader_0`, ...
    pub fn agent_names(&self) -> Vec<String> {
        let np = self.cfg.pursuers;
        (0..self.n_agents())
            .map(|i| if i < np { format!("pursuer_{i}") } else { format!("evader_{}", i - np) })
            .collect()
    }

    /// Observation size of a role.
    pub fn obs_size(&self, role: Role) -> usize {
        obs_size(role, self.cfg.sonar.beams, self.cfg.observation)
    }

    /// The action box of a role.
    pub fn limits(&self, role: Role) -> &RoleLimits {
        match role {
            Role::Pursuer => &self.cfg.pursuer,
            Role::Evader => &self.cfg.evader,
        }
    }

    /// Sonar detection radius r_c (m, eq 10).
    pub fn detection_radius(&self) -> f64 {
        self.rc
    }

    /// The current field.
    pub fn current_field(&self) -> &CurrentField {
        &self.field
    }

    /// Radius around vortex `k` that holds every point nearer to it than to any other
    /// vortex where the total current is at least the safe current (m; 0 if none).
    pub fn danger_radius(&self, k: usize) -> f64 {
        self.danger_radius[k]
    }

    /// Steps taken in this episode.
    pub fn t(&self) -> u32 {
        self.t
    }

    /// Whether the episode is still going.
    pub fn running(&self) -> bool {
        self.running
    }

    /// Whether agent `i` is still in the game.
    pub fn active(&self, i: usize) -> bool {
        self.agents[i].active
    }

    /// Pose and body velocity of agent `i`.
    pub fn state(&self, i: usize) -> &VehicleState {
        &self.agents[i].state
    }

    /// The evader agent `i` chases (pursuers) or `i` itself (evaders).
    pub fn goal_agent(&self, i: usize) -> usize {
        self.agents[i].goal
    }

    /// Where agent `i` is heading for: its evader (pursuer) or its target point (evader).
    pub fn goal_position(&self, i: usize) -> Vector2<f64> {
        let a = &self.agents[i];
        match a.role {
            Role::Pursuer => self.agents[a.goal].state.position(),
            Role::Evader => a.target,
        }
    }

    /// True current at agent `i`'s position.
    pub fn true_current(&self, i: usize) -> Vector2<f64> {
        self.agents[i].current_true
    }

    /// Current at agent `i` as its HADCP measured it.
    pub fn measured_current(&self, i: usize) -> Vector2<f64> {
        self.agents[i].current_measured
    }

    /// The last command agent `i` executed (clamped).
    pub fn last_action(&self, i: usize) -> Action {
        self.agents[i].last_action
    }

    /// Observation of agent `i`.
    pub fn obs(&self, i: usize) -> &[f32] {
        &self.obs[self.obs_offset[i]..self.obs_offset[i + 1]]
    }

    /// Every agent's observation, back to back.
    pub fn obs_flat(&self) -> &[f32] {
        &self.obs
    }

    /// Rewards of the last step.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Terminated flags of the last step (true from the step the agent's episode ended).
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Truncated flags of the last step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    /// Infos of the last step.
    pub fn infos(&self) -> &[AgentInfo] {
        &self.infos
    }

    /// Start an episode from `seed`; returns every agent's observation.
    pub fn reset(&mut self, seed: u64) -> Result<Vec<Vec<f32>>> {
        self.reset_in_place(seed)?;
        Ok((0..self.n_agents()).map(|i| self.obs(i).to_vec()).collect())
    }

    /// Start an episode from `seed` without allocating; read observations with [`Env::obs`].
    pub fn reset_in_place(&mut self, seed: u64) -> Result<()> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.t = 0;
        let np = self.cfg.pursuers;
        let mut placed: Vec<Vector2<f64>> = Vec::with_capacity(self.n_agents());
        for i in 0..self.n_agents() {
            let far_from: Vec<Vector2<f64>> = if i < np { Vec::new() } else { placed[..np].to_vec() };
            let p = self.free_point(&placed, &far_from, "a vehicle")?;
            placed.push(p);
            let psi = self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let a = &mut self.agents[i];
            a.state = VehicleState { eta: Vector3::new(p.x, p.y, psi), nu: Vector3::zeros() };
            a.active = true;
            a.in_danger = false;
            a.last_action = Action::default();
        }
        for i in np..self.n_agents() {
            self.agents[i].target = self.new_target(i)?;
        }
        for i in 0..self.n_agents() {
            let p = self.agents[i].state.position();
            let c = self.field.velocity(p);
            let m = self.cfg.hadcp.measure(c, &mut self.rng);
            let g = self.goal_position(i);
            let a = &mut self.agents[i];
            a.current_true = c;
            a.current_measured = m;
            a.prev_goal_distance = (g - p).norm();
        }
        self.rewards.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.infos.fill(AgentInfo::default());
        self.running = true;
        for i in 0..self.n_agents() {
            self.observe(i);
        }
        Ok(())
    }

    /// Put agent `i` at `(x, y)` with heading `psi`, at rest, and refresh what depends on
    /// positions (currents, goal distances, observations). For tests and scripted set-ups;
    /// call after [`Env::reset`].
    pub fn place(&mut self, i: usize, x: f64, y: f64, psi: f64) {
        let p = Vector2::new(x, y);
        let c = self.field.velocity(p);
        let a = &mut self.agents[i];
        a.state = VehicleState { eta: Vector3::new(x, y, wrap_angle(psi)), nu: Vector3::zeros() };
        a.current_true = c;
        a.current_measured = c;
        a.in_danger = c.norm() >= self.cfg.reward.safe_current;
        for j in 0..self.n_agents() {
            let d = (self.goal_position(j) - self.agents[j].state.position()).norm();
            self.agents[j].prev_goal_distance = d;
        }
        for j in 0..self.n_agents() {
            self.observe(j);
        }
    }

    /// Set evader `i`'s target point (for tests and scripted set-ups).
    pub fn set_target(&mut self, i: usize, x: f64, y: f64) {
        self.agents[i].target = Vector2::new(x, y);
        let d = (self.agents[i].target - self.agents[i].state.position()).norm();
        self.agents[i].prev_goal_distance = d;
        self.observe(i);
    }

    /// One step of the game (PettingZoo-style, allocating the result).
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult> {
        self.step_in_place(actions)?;
        Ok(StepResult {
            observations: (0..self.n_agents()).map(|i| self.obs(i).to_vec()).collect(),
            rewards: self.rewards.clone(),
            terminated: self.terminated.clone(),
            truncated: self.truncated.clone(),
            infos: self.infos.clone(),
        })
    }

    /// One step of the game without allocating; read the results with the accessors.
    /// Actions of agents that have left the game are ignored.
    pub fn step_in_place(&mut self, actions: &[Action]) -> Result<()> {
        if !self.running {
            return Err(Error::NotRunning(if self.t == 0 { "not reset" } else { "finished" }));
        }
        let n = self.n_agents();
        if actions.len() != n {
            return Err(Error::Action {
                agent: actions.len(),
                message: format!("expected {n} actions, found {}", actions.len()),
            });
        }
        let dt = self.cfg.dt;
        for (i, act) in actions.iter().enumerate() {
            if !self.agents[i].active {
                continue;
            }
            if !(act.v.is_finite() && act.w.is_finite()) {
                return Err(Error::Action { agent: i, message: format!("not finite: v={} w={}", act.v, act.w) });
            }
            let limits = *self.limits(self.agents[i].role);
            let a = &mut self.agents[i];
            let cmd = act.clamped(&limits);
            a.last_action = cmd;
            // The current is held at its value at the start of the step.
            self.dynamics.step(&mut a.state, cmd.v, cmd.w, a.current_true, dt);
        }
        self.t += 1;
        let safe_current = self.cfg.reward.safe_current;
        for i in 0..n {
            self.rewards[i] = 0.0;
            self.infos[i] = AgentInfo::default();
            let a = &mut self.agents[i];
            if !a.active {
                continue;
            }
            let p = a.state.position();
            a.current_true = self.field.velocity(p);
            a.current_measured = self.cfg.hadcp.measure(a.current_true, &mut self.rng);
            let danger = a.current_true.norm() >= safe_current;
            self.infos[i].entered_vortex = danger && !a.in_danger;
            a.in_danger = danger;
        }
        // Geometry, termination causes and rewards, all from the positions after the move.
        for i in 0..n {
            if !self.agents[i].active {
                continue;
            }
            let (clearance, end) = self.clearance_and_contact(i);
            let p = self.agents[i].state.position();
            let goal_distance = (self.goal_position(i) - p).norm();
            let a = &self.agents[i];
            let inputs = RewardInputs {
                clearance,
                goal_distance,
                prev_goal_distance: a.prev_goal_distance,
                measured_current: a.current_measured.norm(),
            };
            let terms = self.cfg.reward.terms(&inputs);
            self.rewards[i] = self.cfg.reward.total(&terms);
            let info = &mut self.infos[i];
            info.terms = terms;
            info.clearance = clearance;
            info.goal_distance = goal_distance;
            info.end = end;
        }
        for i in 0..n {
            if self.agents[i].active {
                self.agents[i].prev_goal_distance = self.infos[i].goal_distance;
            }
        }
        self.resolve_events()?;
        // Truncation and the end of the episode.
        let pursuers_left = (0..self.cfg.pursuers).any(|i| self.agents[i].active);
        let evaders_left = (self.cfg.pursuers..n).any(|i| self.agents[i].active);
        let cut = if self.t >= self.cfg.max_steps {
            Some(EndReason::StepLimit)
        } else if !pursuers_left || !evaders_left {
            Some(EndReason::NoOpponent)
        } else {
            None
        };
        if let Some(reason) = cut {
            for i in 0..n {
                if self.agents[i].active {
                    self.agents[i].active = false;
                    self.truncated[i] = true;
                    self.infos[i].end = Some(reason);
                }
            }
        }
        self.running = self.agents.iter().any(|a| a.active);
        for i in 0..n {
            if self.infos[i].end.is_some() || self.agents[i].active {
                self.observe(i);
            }
        }
        Ok(())
    }

    /// Captures, respawns, new target points and terminations, after the rewards are known.
    fn resolve_events(&mut self) -> Result<()> {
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

    fn respawn(&mut self, e: usize) -> Result<()> {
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

    fn new_target(&mut self, e: usize) -> Result<Vector2<f64>> {
        let me = [self.agents[e].state.position()];
        self.free_point(&[], &me, "an evader's target point")
    }

    /// A random point clear of walls, obstacles and vortices, at least twice the safe distance
    /// from `near` and at least `spawn.min_separation` from `far_from`.
    fn free_point(&mut self, near: &[Vector2<f64>], far_from: &[Vector2<f64>], what: &str) -> Result<Vector2<f64>> {
        let s = self.cfg.spawn;
        let [w, h] = self.cfg.area;
        let keep = 2.0 * self.cfg.reward.safe_distance;
        for _ in 0..s.max_tries {
            let p = Vector2::new(
                self.rng.random_range(s.wall_margin..w - s.wall_margin),
                self.rng.random_range(s.wall_margin..h - s.wall_margin),
            );
            let clear_obstacles =
                self.cfg.obstacles.iter().all(|o| (p - Vector2::new(o.x, o.y)).norm() - o.radius >= s.obstacle_margin);
            let clear_vortices = self
                .cfg
                .vortices
                .iter()
                .zip(&self.danger_radius)
                .all(|(v, r)| *r == 0.0 || (p - Vector2::new(v.x, v.y)).norm() >= r + s.vortex_margin)
                && self.field.speed(p) < self.cfg.reward.safe_current;
            let clear_near = near.iter().all(|q| (p - q).norm() >= keep);
            let clear_far = far_from.iter().all(|q| (p - q).norm() >= s.min_separation);
            if clear_obstacles && clear_vortices && clear_near && clear_far {
                return Ok(p);
            }
        }
        Err(Error::Spawn { what: what.into(), tries: s.max_tries })
    }

    /// Agent `i`'s clearance now (m): what eq 18 tests, the smallest distance to an obstacle
    /// surface, a wall or another active vehicle's centre.
    pub fn clearance(&self, i: usize) -> f64 {
        self.clearance_and_contact(i).0
    }

    /// Clearance for eq 18 and what, if anything, the vehicle touched.
    fn clearance_and_contact(&self, i: usize) -> (f64, Option<EndReason>) {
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

    /// Write agent `i`'s observation (eq 14; layout in [`obs_names`]).
    fn observe(&mut self, i: usize) {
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
        if self.cfg.observation == Observation::Extended {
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
        }
    }
}

/// For each vortex, the farthest point of the total field's region above `safe` among the
/// points nearer to that vortex than to any other, found by marching along 64 rays in 0.5 m
/// steps. Superposed vortices bend the regions into crescents that reach beyond a single
/// vortex's radius; the circle of this radius contains that vortex's part.
fn danger_radii(field: &CurrentField, safe: f64) -> Vec<f64> {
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

/// Entries the extended observation appends.
const EXTENDED: usize = 15;

/// The scale of the extended observation's goal distance (m): 1 at 100 m and beyond, so the
/// capture distance (25 m) reads 0.25 rather than eq 14's 0.044 of the diagonal.
const NEAR_SCALE: f64 = 100.0;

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
    if kind == Observation::Extended {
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
    v
}
