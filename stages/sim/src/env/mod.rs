//! The game as a multi-agent environment in the spirit of PettingZoo's parallel API
//! (paper section IV-A): `reset(seed)` gives every agent's observation, `step(actions)` gives
//! observations, rewards, terminated, truncated and info per agent.
//!
//! Agents are indexed: pursuers `0..N`, then the evaders. The observation (eq 14) has a fixed
//! size per role; termination (collision, boundary, vortex core, game over) is kept apart from
//! truncation (the step limit, or the other side has left the game).
//!
//! This file has the types, construction, reset and the accessors; `step` the step,
//! `events` captures, respawns and contacts, `observe` the observation (eq 14).

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::current::CurrentField;
use crate::dynamics::{wrap_angle, Dynamics, VehicleState};
use crate::error::{Error, Result};
use crate::reward::{RewardInputs, RewardTerms};
use crate::scenario::{Observation, OnCapture, PursuerSpread, RoleLimits, ScenarioConfig};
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
            let p = match self.cfg.spawn.pursuer_spread {
                Some(spread) if i > 0 && i < np => self.point_near(&placed, spread)?,
                _ => self.free_point(&placed, &far_from, "a vehicle")?,
            };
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
}

mod events;
mod observe;
mod step;

use events::danger_radii;
pub use observe::{obs_names, obs_size};
