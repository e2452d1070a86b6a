//! MAISAC's training loop: rounds of games stepped side by side, the replay buffers, the
//! updates of every vehicle, the optional shield, and the records of every episode.

use super::snapshot::restore;
use super::*;

pub(super) fn train_seeded(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    resume: Option<&Path>,
    mut shield: Option<&mut dyn Shield>,
    mut round_end: impl FnMut(&TrainSnapshot<'_>) -> Result<(), String>,
    mut after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    let n = env.n_agents();
    let ng = cfg.games.max(1);
    // Learners first (every vehicle, or the pursuers only); the others are scripted.
    let learners = if cfg.learn_evaders { n } else { env.config().pursuers };
    let mut agents = Learners::new(env, learners, cfg.sac).map_err(|e| e.to_string())?;
    let mut buffers: Vec<Replay> = (0..learners)
        .map(|i| Replay::new(cfg.replay, env.obs_size(env.role(i)), 2, seed.wrapping_add(i as u64)))
        .collect();
    if cfg.stage2_games > ng || (cfg.stage2_games > 0 && cfg.learn_evaders) {
        return Err(format!(
            "stage2_games: expected at most games ({ng}), with scripted evaders; found {}",
            cfg.stage2_games
        ));
    }
    let mut envs: Vec<Env> = Vec::with_capacity(ng);
    for g in 0..ng {
        if g < ng - cfg.stage2_games {
            envs.push(env.clone());
        } else {
            let mut c = env.config().clone();
            c.stage = 2;
            c.on_capture = None;
            c.evader.v_max = cfg.stage2_evader_v_max;
            envs.push(Env::new(c).map_err(|e| format!("stage2_games: {e}"))?);
        }
    }
    if cfg.shield.is_some() != shield.is_some() {
        return Err("shield: the training's settings and its filter must come together".into());
    }
    let sizes: Vec<usize> = envs.iter().map(Env::n_agents).collect();
    let mut scripted: Vec<Vec<Box<dyn Policy + Send>>> = envs
        .iter()
        .map(|e| (learners..e.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(e.role(i), 0)).collect())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gamma = cfg.sac.gamma;
    let mut steps = 0usize;
    let mut credit = 0.0f64;
    let mut history = Vec::new();
    let mut acts = vec![vec![Action::default(); n]; ng];
    let mut raw: Vec<Vec<[f32; 2]>> = vec![vec![[0.0; 2]; n]; ng];
    let mut phi = vec![vec![0.0f64; n]; ng];
    let mut correction = vec![vec![0.0f64; n]; ng];
    let mut before: Vec<Vec<Vec<f32>>> = vec![vec![Vec::new(); n]; ng];
    let mut active = vec![vec![false; n]; ng];
    let mut round = 0u32;
    if let Some(dir) = resume {
        let r = restore(dir, &mut agents, &mut buffers, &mut rng)?;
        round = r.round;
        steps = r.steps;
        credit = r.credit;
        history = r.history;
    }
    while round * (ng as u32) < cfg.episodes {
        let first = round * ng as u32;
        let here = (cfg.episodes - first).min(ng as u32) as usize;
        let mut tallies: Vec<Tally> = (0..here).map(|g| Tally::new(sizes[g])).collect();
        let share = cfg.shaping.penalty_share(first);
        for g in 0..here {
            let ep_seed = seed.wrapping_mul(1_000_003).wrapping_add((first as usize + g) as u64);
            envs[g].reset_in_place(ep_seed).map_err(|e| e.to_string())?;
            for p in scripted[g].iter_mut() {
                p.reset(ep_seed);
            }
            for (i, p) in phi[g].iter_mut().enumerate().take(learners) {
                *p = cfg.shaping.potential(&envs[g], i);
            }
        }
        while envs[..here].iter().any(Env::running) {
            let running: Vec<usize> = (0..here).filter(|&g| envs[g].running()).collect();
            for &g in &running {
                let e = &envs[g];
                let n = sizes[g];
                for i in 0..n {
                    before[g][i].clear();
                    before[g][i].extend_from_slice(e.obs(i));
                    active[g][i] = e.active(i);
                }
                for i in learners..n {
                    if active[g][i] {
                        acts[g][i] = scripted[g][i - learners].act(e, i);
                    }
                }
            }
            // One pass per group for every learner of every running game; a vehicle that has
            // left ignores its action.
            let policy_acts = if steps < cfg.warmup {
                None
            } else {
                let obs: Vec<Vec<&[f32]>> =
                    (0..learners).map(|i| running.iter().map(|&g| before[g][i].as_slice()).collect()).collect();
                Some(agents.act_games(&obs, false))
            };
            for (r, &g) in running.iter().enumerate() {
                for i in 0..learners {
                    if !active[g][i] {
                        continue;
                    }
                    let a = match &policy_acts {
                        None => [rng.random_range(-1.0..1.0f32), rng.random_range(-1.0..1.0f32)],
                        Some(p) => p[i][r],
                    };
                    raw[g][i] = a;
                    let lim = envs[g].limits(envs[g].role(i));
                    acts[g][i] = to_command(&a, lim);
                    if let (Some(sc), Some(sh)) = (&cfg.shield, shield.as_deref_mut()) {
                        let u = sh.safe(&envs[g], i, acts[g][i]);
                        let f = from_command(u, lim);
                        let d = (a[0] - f[0]).powi(2) + (a[1] - f[1]).powi(2);
                        correction[g][i] = sc.penalty * d as f64;
                        if sc.execute {
                            acts[g][i] = u;
                        }
                    }
                }
            }
            // The games' step and the buffers' new transitions (a closure, so that with several
            // games it can run on a second core while the updates run on this one).
            let step_games = |envs: &mut [Env],
                              buffers: &mut [Replay],
                              tallies: &mut [Tally],
                              phi: &mut [Vec<f64>]|
             -> Result<(), String> {
                for &g in &running {
                    let e = &mut envs[g];
                    let n = sizes[g];
                    e.step_in_place(&acts[g][..n]).map_err(|err| err.to_string())?;
                    for i in 0..n {
                        if !active[g][i] {
                            continue;
                        }
                        tallies[g].see(e, i);
                        if i >= learners {
                            continue;
                        }
                        let (r, next_phi) = cfg.shaping.reward(e, i, phi[g][i], gamma, share);
                        let r = r - correction[g][i];
                        phi[g][i] = next_phi;
                        tallies[g].shaped(i, r - e.rewards()[i]);
                        // Truncation is not an end: the learner bootstraps through it.
                        buffers[i].push(
                            &before[g][i],
                            &raw[g][i],
                            (r * cfg.reward_scale) as f32,
                            e.obs(i),
                            e.terminated()[i],
                        );
                    }
                }
                Ok(())
            };
            steps += running.len();
            // `utd` updates per vehicle per game step (every vehicle of a group at once, each
            // on its own batch), once the warm-up is over and every buffer of the group holds
            // a batch.
            let mut due = 0;
            if steps >= cfg.warmup {
                credit += cfg.utd * running.len() as f64;
                while credit >= 1.0 - 1e-9 {
                    credit -= 1.0;
                    due += 1;
                }
            }
            if ng == 1 {
                // The paper's loop: the step, then the updates, which see its transitions.
                step_games(&mut envs, &mut buffers, &mut tallies, &mut phi)?;
                for _ in 0..due {
                    for (ens, members) in agents.groups.iter_mut() {
                        if members.iter().all(|&i| buffers[i].len() >= cfg.batch) {
                            let batches: Vec<_> = members.iter().map(|&i| buffers[i].sample(cfg.batch)).collect();
                            ens.update(&batches);
                        }
                    }
                }
            } else {
                // Games side by side: the updates' batches are drawn first, from the buffers
                // as they were before this step; then the games step on a second thread while
                // the updates run on this one (torch stays on the thread of `seeded`). The
                // same seed gives the same bytes: every draw happens in a fixed order.
                let mut work: Vec<Vec<(usize, Vec<crate::replay::Batch>)>> = Vec::with_capacity(due);
                for _ in 0..due {
                    let mut round_work = Vec::new();
                    for (k, (_, members)) in agents.groups.iter().enumerate() {
                        if members.iter().all(|&i| buffers[i].len() >= cfg.batch) {
                            round_work.push((k, members.iter().map(|&i| buffers[i].sample(cfg.batch)).collect()));
                        }
                    }
                    work.push(round_work);
                }
                let groups = &mut agents.groups;
                std::thread::scope(|sc| {
                    let stepper = sc.spawn(|| step_games(&mut envs, &mut buffers, &mut tallies, &mut phi));
                    for round_work in &work {
                        for (k, batches) in round_work {
                            groups[*k].0.update(batches);
                        }
                    }
                    stepper.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
                })?;
            }
        }
        for (g, tally) in tallies.into_iter().enumerate() {
            let rec = tally.finish_padded(first + g as u32, envs[g].t(), envs[g].config().stage, n);
            after(&rec, &agents)?;
            history.push(rec);
        }
        round += 1;
        round_end(&TrainSnapshot {
            agents: &agents,
            buffers: &buffers,
            rng: &rng,
            steps,
            credit,
            round,
            episodes: (round * ng as u32).min(cfg.episodes),
            history: &history,
        })?;
    }
    Ok((agents, history))
}
