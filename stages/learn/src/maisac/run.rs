//! MAISAC's training loop: rounds of games stepped side by side, the replay buffers, the
//! updates of every vehicle, the optional shield, and the records of every episode.
//!
//! With one game it is the paper's loop: a step of the game, then the step's updates, which
//! see its transitions. With several games the games run on a second thread (one for the
//! whole training) in blocks: a block is the rounds (one step of every running game) that make
//! at least one update due. While the games play block b, acting with a copy of the actors as
//! they were after the updates of block b - 2 ([`Actors`]), this thread runs the updates of
//! block b - 1, on batches drawn and stacked at its end. What either computes never depends
//! on the other's timing, so the same seed gives the same bytes, and the update thread does
//! little but updates.

use super::snapshot::restore;
use super::*;
use crate::replay::Batch;

/// Mixed into the training's seed for the draws of the act pass on the games' thread (see
/// [`crate::on_stream`]): "act_pass".
const ACT_STREAM: u64 = 0x6163_745f_7061_7373;

/// The updates a block of rounds made due: for each, every group with its members' batches
/// stacked.
type Work = Vec<Vec<(usize, Batch)>>;

/// Every game of a round and what the learners collect from them: all that the games' thread
/// owns while the updates run.
struct Games {
    envs: Vec<Env>,
    sizes: Vec<usize>,
    /// Each game's vehicles: the learner that drives it, or none (scripted). The driven
    /// vehicles come first.
    drivers: Vec<Vec<Option<usize>>>,
    /// Each game's scripted vehicles and their policies.
    scripted: Vec<Vec<(usize, Box<dyn Policy + Send>)>>,
    acts: Vec<Vec<Action>>,
    raw: Vec<Vec<[f32; 2]>>,
    phi: Vec<Vec<f64>>,
    correction: Vec<Vec<f64>>,
    before: Vec<Vec<Vec<f32>>>,
    active: Vec<Vec<bool>>,
    buffers: Vec<Replay>,
    tallies: Vec<Tally>,
    /// The warm-up's random actions.
    rng: ChaCha8Rng,
    /// Environment steps so far, all games together.
    steps: usize,
    /// Updates earned and not yet due (`utd` per game step).
    credit: f64,
}

impl Games {
    /// One step of every running game among the first `here`: the scripted vehicles act, the
    /// learners act by `policy` (uniformly at random in the warm-up) for every vehicle they
    /// drive, the shield sees their commands, the games step and every learner's buffer takes
    /// the transitions of the vehicles it drives. Gives the updates of every learner it made
    /// due.
    fn round<'s>(
        &mut self,
        cfg: &MaisacConfig,
        here: usize,
        share: f64,
        policy: impl FnOnce(&[Vec<&[f32]>]) -> Vec<Vec<[f32; 2]>>,
        mut shield: Option<&mut (dyn Shield + 's)>,
    ) -> Result<usize, String> {
        let running: Vec<usize> = (0..here).filter(|&g| self.envs[g].running()).collect();
        for &g in &running {
            let e = &self.envs[g];
            for i in 0..self.sizes[g] {
                self.before[g][i].clear();
                self.before[g][i].extend_from_slice(e.obs(i));
                self.active[g][i] = e.active(i);
            }
            for (i, p) in self.scripted[g].iter_mut() {
                if self.active[g][*i] {
                    self.acts[g][*i] = p.act(e, *i);
                }
            }
        }
        // Every learner's rows: the vehicles it drives in the running games, game by game
        // (one a game unless `stage2_pursuers` gives the stage-2 games more), padded with its
        // last row to the longest learner's count, since a group's members act in one pass.
        let mut rows: Vec<Vec<(usize, usize)>> = vec![Vec::new(); self.buffers.len()];
        for &g in &running {
            for (i, d) in self.drivers[g].iter().enumerate() {
                if let Some(k) = d {
                    rows[*k].push((g, i));
                }
            }
        }
        // One pass per group for every driven vehicle of every running game; a vehicle that
        // has left ignores its action.
        let policy_acts = if self.steps < cfg.warmup {
            None
        } else {
            let longest = rows.iter().map(Vec::len).max().unwrap_or(0);
            let obs: Vec<Vec<&[f32]>> = rows
                .iter()
                .map(|r| {
                    let mut o: Vec<&[f32]> = r.iter().map(|&(g, i)| self.before[g][i].as_slice()).collect();
                    while o.len() < longest {
                        o.push(o[o.len() - 1]);
                    }
                    o
                })
                .collect();
            Some(policy(&obs))
        };
        let mut next_row = vec![0usize; rows.len()];
        for &g in &running {
            for i in 0..self.sizes[g] {
                let Some(k) = self.drivers[g][i] else { continue };
                let row = next_row[k];
                next_row[k] += 1;
                if !self.active[g][i] {
                    continue;
                }
                let a = match &policy_acts {
                    None => [self.rng.random_range(-1.0..1.0f32), self.rng.random_range(-1.0..1.0f32)],
                    Some(p) => p[k][row],
                };
                self.raw[g][i] = a;
                let lim = self.envs[g].limits(self.envs[g].role(i));
                self.acts[g][i] = to_command(&a, lim);
                if let (Some(sc), Some(sh)) = (&cfg.shield, shield.as_deref_mut()) {
                    let u = sh.safe(&self.envs[g], i, self.acts[g][i]);
                    let f = from_command(u, lim);
                    let d = (a[0] - f[0]).powi(2) + (a[1] - f[1]).powi(2);
                    self.correction[g][i] = sc.penalty * d as f64;
                    if sc.execute {
                        self.acts[g][i] = u;
                    }
                }
            }
        }
        for &g in &running {
            let e = &mut self.envs[g];
            let n = self.sizes[g];
            e.step_in_place(&self.acts[g][..n]).map_err(|err| err.to_string())?;
            for i in 0..n {
                if !self.active[g][i] {
                    continue;
                }
                self.tallies[g].see(e, i);
                let Some(k) = self.drivers[g][i] else { continue };
                let (r, next_phi) = cfg.shaping.reward(e, i, self.phi[g][i], cfg.sac.gamma, share);
                let r = r - self.correction[g][i];
                self.phi[g][i] = next_phi;
                self.tallies[g].shaped(i, r - e.rewards()[i]);
                // Truncation is not an end: the learner bootstraps through it.
                self.buffers[k].push(
                    &self.before[g][i],
                    &self.raw[g][i],
                    (r * cfg.reward_scale) as f32,
                    e.obs(i),
                    e.terminated()[i],
                );
            }
        }
        self.steps += running.len();
        // `utd` updates per vehicle per game step (every vehicle of a group at once, each on
        // its own batch), once the warm-up is over.
        let mut due = 0;
        if self.steps >= cfg.warmup {
            self.credit += cfg.utd * running.len() as f64;
            while self.credit >= 1.0 - 1e-9 {
                self.credit -= 1.0;
                due += 1;
            }
        }
        Ok(due)
    }

    /// Whether a game among the first `here` is still running.
    fn running(&self, here: usize) -> bool {
        self.envs[..here].iter().any(Env::running)
    }

    /// The batches of `due` updates, drawn in a fixed order: update by update, group by group,
    /// member by member; a group some of whose buffers hold less than a batch is left out.
    fn batches(&mut self, due: usize, groups: &[Vec<usize>], batch: usize) -> Work {
        (0..due)
            .map(|_| {
                let mut work = Vec::new();
                for (k, members) in groups.iter().enumerate() {
                    if members.iter().all(|&i| self.buffers[i].len() >= batch) {
                        let b: Vec<Batch> = members.iter().map(|&i| self.buffers[i].sample(batch)).collect();
                        work.push((k, Batch::stack(&b)));
                    }
                }
                work
            })
            .collect()
    }
}

/// What the games' thread holds while it plays a block: the games, the actors' copy, the
/// draws of its act pass and the shield.
struct Block<'s> {
    games: Games,
    actors: Actors,
    /// The act pass's draws (see [`crate::on_stream`]).
    stream: (u64, u64),
    shield: Option<&'s mut dyn Shield>,
    /// Games of the round of episodes being played, and its share of the penalties.
    here: usize,
    share: f64,
}

impl Block<'_> {
    /// Rounds until one makes an update due or every game has ended; the batches of the
    /// updates it made due.
    fn play(&mut self, cfg: &MaisacConfig, groups: &[Vec<usize>]) -> Result<Work, String> {
        let Block { games, actors, stream, shield, here, share } = self;
        let mut due = 0;
        crate::on_stream(stream, || {
            while due == 0 && games.running(*here) {
                due = games.round(cfg, *here, *share, |obs| actors.act_games(obs, false), shield.as_deref_mut())?;
            }
            Ok::<(), String>(())
        })?;
        Ok(games.batches(due, groups, cfg.batch))
    }
}

fn update(agents: &mut Learners, work: &Work) {
    for round_work in work {
        for (k, batch) in round_work {
            agents.groups[*k].0.update_stacked(batch);
        }
    }
}

pub(super) fn train_seeded(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    resume: Option<&Path>,
    shield: Option<&mut dyn Shield>,
    mut round_end: impl FnMut(&TrainSnapshot<'_>) -> Result<(), String>,
    mut after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    let n = env.n_agents();
    let ng = cfg.games.max(1);
    // Learners first (every vehicle, or the pursuers only); the others are scripted.
    let learners = if cfg.learn_evaders { n } else { env.config().pursuers };
    let mut agents = Learners::new(env, learners, cfg.sac).map_err(|e| e.to_string())?;
    let buffers: Vec<Replay> = (0..learners)
        .map(|i| Replay::new(cfg.replay, env.obs_size(env.role(i)), 2, seed.wrapping_add(i as u64)))
        .collect();
    if cfg.stage2_games > ng || (cfg.stage2_games > 0 && cfg.learn_evaders) {
        return Err(format!(
            "stage2_games: expected at most games ({ng}), with scripted evaders; found {}",
            cfg.stage2_games
        ));
    }
    if cfg.stage2_pursuers != 0 && cfg.stage2_pursuers < learners {
        return Err(format!(
            "stage2_pursuers: expected 0 (the training's) or at least its pursuers ({learners}); found {}",
            cfg.stage2_pursuers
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
            if cfg.stage2_pursuers != 0 {
                c.pursuers = cfg.stage2_pursuers;
            }
            if let Some(s) = cfg.stage2_separation {
                c.spawn.min_separation = s;
            }
            envs.push(Env::new(c).map_err(|e| format!("stage2_games: {e}"))?);
        }
    }
    if cfg.shield.is_some() != shield.is_some() {
        return Err("shield: the training's settings and its filter must come together".into());
    }
    let sizes: Vec<usize> = envs.iter().map(Env::n_agents).collect();
    // The training's game: vehicle i is learner i's. A stage-2 game with more pursuers: pursuer
    // k is learner k mod pursuers's, as in the evaluations.
    let drivers: Vec<Vec<Option<usize>>> = envs
        .iter()
        .map(|e| {
            let driven = if cfg.learn_evaders { e.n_agents() } else { e.config().pursuers };
            (0..e.n_agents()).map(|i| (i < driven).then_some(i % learners)).collect()
        })
        .collect();
    let scripted = envs
        .iter()
        .zip(&drivers)
        .map(|(e, d)| {
            (0..e.n_agents())
                .filter(|&i| d[i].is_none())
                .map(|i| (i, mmots_sim::BuiltinPolicy::Scripted.build(e.role(i), 0)))
                .collect()
        })
        .collect();
    let games = Games {
        acts: sizes.iter().map(|&m| vec![Action::default(); m]).collect(),
        raw: sizes.iter().map(|&m| vec![[0.0; 2]; m]).collect(),
        phi: sizes.iter().map(|&m| vec![0.0f64; m]).collect(),
        correction: sizes.iter().map(|&m| vec![0.0f64; m]).collect(),
        before: sizes.iter().map(|&m| vec![Vec::new(); m]).collect(),
        active: sizes.iter().map(|&m| vec![false; m]).collect(),
        envs,
        sizes,
        drivers,
        scripted,
        buffers,
        tallies: Vec::new(),
        rng: ChaCha8Rng::seed_from_u64(seed),
        steps: 0,
        credit: 0.0,
    };
    let actors = agents.actors();
    let mut b = Block { games, actors, stream: (seed ^ ACT_STREAM, 0), shield, here: 0, share: 0.0 };
    let mut history = Vec::new();
    let mut round = 0u32;
    if let Some(dir) = resume {
        let r = restore(dir, &mut agents, &mut b.games.buffers, &mut b.games.rng)?;
        round = r.round;
        b.games.steps = r.steps;
        b.games.credit = r.credit;
        history = r.history;
        b.stream.1 = r.act_draws;
        agents.refresh(&mut b.actors);
    }
    let groups: Vec<Vec<usize>> = agents.groups.iter().map(|(_, m)| m.clone()).collect();
    std::thread::scope(|sc| {
        // The games' thread, with several games: it takes a block, plays it and gives it back
        // with the batches of the updates it made due.
        let (to_games, games_rx) = std::sync::mpsc::channel::<Block<'_>>();
        let (games_tx, from_games) = std::sync::mpsc::channel::<(Block<'_>, Result<Work, String>)>();
        if ng > 1 {
            let groups = &groups;
            sc.spawn(move || {
                for mut b in games_rx {
                    let work = b.play(cfg, groups);
                    if games_tx.send((b, work)).is_err() {
                        break;
                    }
                }
            });
        }
        let last = cfg.stop_at.map_or(cfg.episodes, |e| cfg.episodes.min(e));
        while round * (ng as u32) < last {
            let first = round * ng as u32;
            let here = (cfg.episodes - first).min(ng as u32) as usize;
            b.here = here;
            b.share = cfg.shaping.penalty_share(first);
            let games = &mut b.games;
            games.tallies = (0..here).map(|g| Tally::new(games.sizes[g])).collect();
            for g in 0..here {
                let ep_seed = seed.wrapping_mul(1_000_003).wrapping_add((first as usize + g) as u64);
                games.envs[g].reset_in_place(ep_seed).map_err(|e| e.to_string())?;
                for (_, p) in games.scripted[g].iter_mut() {
                    p.reset(ep_seed);
                }
                for (i, p) in games.phi[g].iter_mut().enumerate() {
                    if games.drivers[g][i].is_some() {
                        *p = cfg.shaping.potential(&games.envs[g], i);
                    }
                }
            }
            if ng == 1 {
                // The paper's loop: the step, then the updates, which see its transitions.
                while b.games.running(here) {
                    let due = b.games.round(
                        cfg,
                        here,
                        b.share,
                        |obs| agents.act_games(obs, false),
                        b.shield.as_deref_mut(),
                    )?;
                    let work = b.games.batches(due, &groups, cfg.batch);
                    update(&mut agents, &work);
                }
            } else {
                // Games side by side in blocks (the module's text); the first block of a
                // round of episodes has no updates to run beside it, and the updates of its
                // last run before the round's end, so that a checkpoint holds none pending.
                let mut pending: Work = Vec::new();
                while b.games.running(here) {
                    to_games.send(b).map_err(|_| "the games' thread stopped".to_string())?;
                    update(&mut agents, &pending);
                    let (back, next) = from_games.recv().map_err(|_| "the games' thread stopped".to_string())?;
                    b = back;
                    if !pending.is_empty() {
                        agents.refresh(&mut b.actors);
                    }
                    pending = next?;
                }
                if !pending.is_empty() {
                    update(&mut agents, &pending);
                    agents.refresh(&mut b.actors);
                }
            }
            let games = &mut b.games;
            for (g, tally) in std::mem::take(&mut games.tallies).into_iter().enumerate() {
                let rec = tally.finish_folded(
                    first + g as u32,
                    games.envs[g].t(),
                    games.envs[g].config().stage,
                    &games.drivers[g],
                    n,
                );
                after(&rec, &agents)?;
                history.push(rec);
            }
            round += 1;
            round_end(&TrainSnapshot {
                agents: &agents,
                buffers: &games.buffers,
                rng: &games.rng,
                steps: games.steps,
                credit: games.credit,
                act_draws: b.stream.1,
                round,
                episodes: (round * ng as u32).min(cfg.episodes),
                history: &history,
            })?;
        }
        Ok::<(), String>(())
    })?;
    Ok((agents, history))
}
