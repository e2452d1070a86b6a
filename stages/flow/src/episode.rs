//! One episode of the game with given policies, as a stream of per-vehicle step records and a
//! summary; shared by `mmots sim`, the rollout stage and the evaluation stage.

use mmots_sim::policy::Policy;
use mmots_sim::{Action, AgentInfo, EndReason, Env, Result, Role, VehicleState};
use nalgebra::Vector2;

/// One vehicle at one step: the state before the step, the command, and what followed.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// Agent index.
    pub agent: usize,
    /// Its side.
    pub role: Role,
    /// Step index t.
    pub step: u32,
    /// Pose and velocity at t.
    pub state: VehicleState,
    /// True current at the position at t.
    pub current: Vector2<f64>,
    /// Observation at t.
    pub obs: &'a [f32],
    /// The command executed (clamped).
    pub action: Action,
    /// Reward of the step.
    pub reward: f64,
    /// Terminated after the step.
    pub terminated: bool,
    /// Truncated after the step.
    pub truncated: bool,
    /// Facts about the step.
    pub info: AgentInfo,
    /// Position after the step.
    pub position_after: Vector2<f64>,
}

/// What one episode came to, per vehicle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EpisodeSummary {
    /// Steps the episode lasted.
    pub steps: u32,
    /// Total reward per vehicle.
    pub rewards: Vec<f64>,
    /// Captures per vehicle (a pursuer's of its evader, an evader's of itself).
    pub captures: Vec<u32>,
    /// First step with a capture, if any.
    pub first_capture: Option<u32>,
    /// Vortex entries per vehicle.
    pub vortex_entries: Vec<u32>,
    /// How each vehicle's episode ended.
    pub ends: Vec<Option<EndReason>>,
}

/// Reusable buffers for [`run_episode`].
#[derive(Debug, Default)]
pub struct Buffers {
    obs: Vec<f32>,
    active: Vec<bool>,
    before: Vec<VehicleState>,
    currents: Vec<Vector2<f64>>,
    acts: Vec<Action>,
}

/// Run one episode from `seed` (after `reset`), calling `sink` for every vehicle still in the
/// game at every step.
pub fn run_episode(
    env: &mut Env,
    policies: &mut [Box<dyn Policy + Send>],
    seed: u64,
    buf: &mut Buffers,
    mut sink: impl FnMut(&StepRecord<'_>) -> Result<()>,
) -> Result<EpisodeSummary> {
    env.reset_in_place(seed)?;
    let n = env.n_agents();
    let mut s = EpisodeSummary {
        rewards: vec![0.0; n],
        captures: vec![0; n],
        vortex_entries: vec![0; n],
        ends: vec![None; n],
        ..EpisodeSummary::default()
    };
    buf.acts.resize(n, Action::default());
    while env.running() {
        buf.active.clear();
        buf.active.extend((0..n).map(|i| env.active(i)));
        buf.before.clear();
        buf.before.extend((0..n).map(|i| *env.state(i)));
        buf.currents.clear();
        buf.currents.extend((0..n).map(|i| env.true_current(i)));
        buf.obs.clear();
        buf.obs.extend_from_slice(env.obs_flat());
        for (i, (act, pol)) in buf.acts.iter_mut().zip(policies.iter_mut()).enumerate() {
            *act = if buf.active[i] { pol.act(env, i) } else { Action::default() };
        }
        let step = env.t();
        env.step_in_place(&buf.acts)?;
        let mut off = 0;
        for i in 0..n {
            let size = env.obs_size(env.role(i));
            let obs = &buf.obs[off..off + size];
            off += size;
            if !buf.active[i] {
                continue;
            }
            let info = env.infos()[i];
            s.rewards[i] += env.rewards()[i];
            s.captures[i] += info.captures;
            s.vortex_entries[i] += info.entered_vortex as u32;
            if info.captures > 0 && s.first_capture.is_none() {
                s.first_capture = Some(step);
            }
            if info.end.is_some() {
                s.ends[i] = info.end;
            }
            sink(&StepRecord {
                agent: i,
                role: env.role(i),
                step,
                state: buf.before[i],
                current: buf.currents[i],
                obs,
                action: env.last_action(i),
                reward: env.rewards()[i],
                terminated: env.terminated()[i],
                truncated: env.truncated()[i],
                info,
                position_after: env.state(i).position(),
            })?;
        }
    }
    s.steps = env.t();
    Ok(s)
}
