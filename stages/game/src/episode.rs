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
    /// The observation after the step, when the vehicle's episode ended with it (terminated
    /// or truncated): the final observation of its trajectory.
    pub final_obs: Option<&'a [f32]>,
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
    /// Each vehicle's eq-22 reward split by term, weighted (delta x r): [r_C, r_E1, r_E2, r_T]
    /// in that order; the four sum to the vehicle's reward.
    pub terms: Vec<[f64; 4]>,
    /// Steps per vehicle with the collision penalty (eq 18) in its reward.
    pub collision_steps: Vec<u32>,
    /// Steps per vehicle with the vortex penalty (eq 21) in its reward.
    pub vortex_steps: Vec<u32>,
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
    let mut s = EpisodeSummary::start(env);
    while env.running() {
        buf.before(env);
        for (i, (act, pol)) in buf.acts.iter_mut().zip(policies.iter_mut()).enumerate() {
            *act = if buf.active[i] { pol.act(env, i) } else { Action::default() };
        }
        let step = env.t();
        env.step_in_place(&buf.acts)?;
        s.after(env, buf, step, &mut sink)?;
    }
    s.steps = env.t();
    Ok(s)
}

/// Run one episode in each of `envs` side by side, game g from `seeds[g]` with
/// `policies[g]`: every step asks every vehicle of every running game for its command
/// ([`Policy::request`]), then `flush` computes the batched requests at once (a Decision
/// Transformer's for all its vehicles of all games) and the deferred commands are collected.
/// Each game's summary is the one [`run_episode`] gives, up to the batched computation's
/// rounding.
pub fn run_episodes(
    envs: &mut [Env],
    policies: &mut [Vec<Box<dyn Policy + Send>>],
    seeds: &[u64],
    flush: &dyn Fn(),
) -> Result<Vec<EpisodeSummary>> {
    let mut bufs: Vec<Buffers> = envs.iter().map(|_| Buffers::default()).collect();
    let mut sums = Vec::with_capacity(envs.len());
    for (env, &seed) in envs.iter_mut().zip(seeds) {
        env.reset_in_place(seed)?;
        sums.push(EpisodeSummary::start(env));
    }
    let mut waiting: Vec<Vec<bool>> = envs.iter().map(|e| vec![false; e.n_agents()]).collect();
    while envs.iter().any(Env::running) {
        for (g, env) in envs.iter().enumerate().filter(|(_, e)| e.running()) {
            let buf = &mut bufs[g];
            buf.before(env);
            for (i, pol) in policies[g].iter_mut().enumerate() {
                let req = if buf.active[i] { pol.request(env, i) } else { Some(Action::default()) };
                waiting[g][i] = req.is_none();
                buf.acts[i] = req.unwrap_or_default();
            }
        }
        flush();
        for (g, env) in envs.iter_mut().enumerate().filter(|(_, e)| e.running()) {
            for (i, pol) in policies[g].iter_mut().enumerate() {
                if waiting[g][i] {
                    bufs[g].acts[i] = pol.deferred(env, i);
                }
            }
            let step = env.t();
            env.step_in_place(&bufs[g].acts)?;
            sums[g].after(env, &mut bufs[g], step, &mut |_| Ok(()))?;
            if !env.running() {
                sums[g].steps = env.t();
            }
        }
    }
    Ok(sums)
}

impl Buffers {
    /// What the step records need from before the step.
    fn before(&mut self, env: &Env) {
        let n = env.n_agents();
        self.acts.resize(n, Action::default());
        self.active.clear();
        self.active.extend((0..n).map(|i| env.active(i)));
        self.before.clear();
        self.before.extend((0..n).map(|i| *env.state(i)));
        self.currents.clear();
        self.currents.extend((0..n).map(|i| env.true_current(i)));
        self.obs.clear();
        self.obs.extend_from_slice(env.obs_flat());
    }
}

impl EpisodeSummary {
    /// Nothing counted yet for the vehicles of `env`.
    fn start(env: &Env) -> Self {
        let n = env.n_agents();
        EpisodeSummary {
            rewards: vec![0.0; n],
            captures: vec![0; n],
            vortex_entries: vec![0; n],
            ends: vec![None; n],
            terms: vec![[0.0; 4]; n],
            collision_steps: vec![0; n],
            vortex_steps: vec![0; n],
            ..EpisodeSummary::default()
        }
    }

    /// Count step `step` of `env` for every vehicle that was in the game, and give `sink` each
    /// one's record.
    fn after(
        &mut self,
        env: &Env,
        buf: &mut Buffers,
        step: u32,
        sink: &mut dyn FnMut(&StepRecord<'_>) -> Result<()>,
    ) -> Result<()> {
        let weights = env.config().reward;
        let mut off = 0;
        let now = env.obs_flat();
        for i in 0..env.n_agents() {
            let size = env.obs_size(env.role(i));
            let obs = &buf.obs[off..off + size];
            // The environment observes a vehicle once more in the step that ends it.
            let after = &now[off..off + size];
            off += size;
            if !buf.active[i] {
                continue;
            }
            let info = env.infos()[i];
            self.rewards[i] += env.rewards()[i];
            self.captures[i] += info.captures;
            self.vortex_entries[i] += info.entered_vortex as u32;
            for (acc, t) in self.terms[i].iter_mut().zip(weights.weighted(&info.terms)) {
                *acc += t;
            }
            self.collision_steps[i] += u32::from(info.terms.collision != 0.0);
            self.vortex_steps[i] += u32::from(info.terms.vortex != 0.0);
            if info.captures > 0 && self.first_capture.is_none() {
                self.first_capture = Some(step);
            }
            if info.end.is_some() {
                self.ends[i] = info.end;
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
                final_obs: (env.terminated()[i] || env.truncated()[i]).then_some(after),
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mmots_sim::{BuiltinPolicy, ScenarioConfig};
    use proptest::prelude::*;

    /// Games side by side give each game the summary it has alone (policies that do not batch).
    #[test]
    fn side_by_side_games_are_the_games_alone() {
        let mut cfg = ScenarioConfig::preset("simple", 2, 3).unwrap();
        cfg.max_steps = 400;
        let template = Env::new(cfg).unwrap();
        let build = |seed: u64| -> Vec<Box<dyn Policy + Send>> {
            (0..template.n_agents())
                .map(|i| {
                    let p = if i == 1 { BuiltinPolicy::Random } else { BuiltinPolicy::Scripted };
                    let mut b = p.build(template.role(i), seed + i as u64);
                    b.reset(seed);
                    b
                })
                .collect()
        };
        let seeds = [3u64, 4, 5, 6];
        let alone: Vec<EpisodeSummary> = seeds
            .iter()
            .map(|&s| {
                let mut env = template.clone();
                run_episode(&mut env, &mut build(s), s, &mut Buffers::default(), |_| Ok(())).unwrap()
            })
            .collect();
        let mut envs = vec![template.clone(); seeds.len()];
        let mut pols: Vec<_> = seeds.iter().map(|&s| build(s)).collect();
        let together = run_episodes(&mut envs, &mut pols, &seeds, &|| ()).unwrap();
        assert_eq!(alone, together);
        assert!(alone.iter().any(|a| a.steps != alone[0].steps), "the games should end at different steps");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        /// Every vehicle's weighted terms add up to its reward, whatever the weights and the game.
        #[test]
        fn terms_sum_to_each_vehicles_reward(
            seed in 0u64..1_000_000, pursuers in 1usize..5, wc in 0.0..3.0f64, we1 in 0.0..30.0f64, wt in 0.0..3.0f64,
        ) {
            let mut cfg = ScenarioConfig::preset("simple", 2, pursuers).unwrap();
            cfg.max_steps = 300;
            cfg.reward.w_collision = wc;
            cfg.reward.w_approach = we1;
            cfg.reward.w_vortex = wt;
            let mut env = Env::new(cfg).unwrap();
            let mut pols: Vec<Box<dyn Policy + Send>> = (0..env.n_agents())
                .map(|i| {
                    let p = if i < pursuers { BuiltinPolicy::Random } else { BuiltinPolicy::Scripted };
                    p.build(env.role(i), seed + i as u64)
                })
                .collect();
            let s = run_episode(&mut env, &mut pols, seed, &mut Buffers::default(), |_| Ok(())).unwrap();
            for (r, t) in s.rewards.iter().zip(&s.terms) {
                prop_assert!((t.iter().sum::<f64>() - r).abs() <= 1e-6 * (1.0 + r.abs()), "{t:?} vs {r}");
            }
        }
    }
}
