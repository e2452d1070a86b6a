//! The `distill` stage: the safety filter taught to a MAISAC expert's pursuer actors by DAgger
//! (the contract and its reasons: `mmots_kinds::distill`; docs/model.md, "Distilling the
//! safety filter into the expert").
//!
//! Teacher: the input's expert actor of each trained pursuer, its command through the CBF-QP
//! filter. Student: a copy of that actor. Each round plays games (round 0 with the teacher's
//! filtered commands, later rounds with the student's own mean action, unfiltered), records in
//! every pursuer step the observation and the teacher's filtered action in the normalised
//! action space, adds them to the trained pursuer's set, and fits the student's mean action
//! to the whole set (`Actor::fit_mean_with`; with `barrier_weight`, each row's half-planes
//! from the filter's rows too). Pursuer k of a game is driven by trained pursuer k mod P, as
//! in the evaluations.

use std::fmt::Write;

use mmots_kinds::distill::{DistillParams, StudentInit, BARRIER_ROWS, DISTILL_CSV, DISTILL_SEED_OFFSET, REROLL_STRIDE};
use mmots_kinds::maisac::MODEL_CARD;
use mmots_learn::maisac::{from_command, to_command};
use mmots_learn::sac::{Actor, Barrier};
use mmots_pipeline::{StageContext, StageError, StageOutput};
use mmots_sim::{EndReason, Env, Role};

pub use crate::cards::DistillCard;
use crate::policy::{Card, ModelCard};

/// The filter's rows at a state as half-planes `c . x <= d` of the normalised action x
/// (`to_command`'s map is affine), each scaled to a unit c and moved out, where the teacher's
/// action `label` leaves it (a step where the filter relaxed its rows), to pass through the
/// label; the [`BARRIER_ROWS`] nearest the label, then all-zero half-planes, appended to `out`.
fn half_planes(rows: &[mmots_safety::barrier::Row], lim: &mmots_sim::RoleLimits, label: &[f32; 2], out: &mut Vec<f32>) {
    let half = 0.5 * (lim.v_max - lim.v_min);
    let mut planes: Vec<(f64, [f64; 3])> = rows
        .iter()
        .filter_map(|r| {
            let c = [r.a[0] * half, r.a[1] * lim.w_max];
            let norm = c[0].hypot(c[1]);
            if norm < 1e-9 {
                return None;
            }
            let c = [c[0] / norm, c[1] / norm];
            let at_label = c[0] * label[0] as f64 + c[1] * label[1] as f64;
            let d = ((r.b - r.a[0] * (lim.v_min + half)) / norm).max(at_label);
            Some((d - at_label, [c[0], c[1], d]))
        })
        .collect();
    planes.sort_by(|x, y| x.0.total_cmp(&y.0));
    for k in 0..BARRIER_ROWS {
        match planes.get(k) {
            Some((_, p)) => out.extend(p.iter().map(|&v| v as f32)),
            None => out.extend([0f32; 3]),
        }
    }
}

/// `distill.csv`'s columns: per round, its games, their capture rate, mean total pursuer
/// reward (eq 22), collision penalty steps and contact ends a game, the share of pursuer steps
/// whose teacher command the filter changed, the rows fitted on so far (a corrected row as
/// often as `corrected_weight` puts it in), and the fit's loss
/// before and after (mean over the distilled pursuers).
const CSV_HEADER: &str = "round,games,capture_rate,mean_reward,penalty_steps_per_game,contact_ends_per_game,\
                          corrected_share,samples,loss_before,loss_after\n";

/// What one round's games came to, summed over its games.
#[derive(Debug, Default)]
struct RoundTally {
    games: u32,
    captured: u32,
    reward: f64,
    penalty_steps: u64,
    contact_ends: u32,
    pursuer_steps: u64,
    corrected: u64,
}

/// Distil a `distill` instance.
pub fn run_distill(p: &DistillParams, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
    let input = ctx.input("model")?;
    let model = crate::policy::Model::open(input)?;
    let Card::Maisac(card) = model.card().clone() else {
        return Err(StageError::new(format!(
            "input model {} is an offline model; distill needs a MAISAC training's expert",
            input.instance
        ))
        .at_path("inputs.model"));
    };
    if card.expert.is_none() {
        return Err(StageError::new(format!(
            "input model {} stopped at its suboptimal checkpoint (`stop: suboptimal`) and has no expert to distil",
            input.instance
        ))
        .at_path("inputs.model"));
    }
    let pursuers: Vec<usize> = (0..card.agents.len()).filter(|&i| card.agents[i].1 == Role::Pursuer).collect();
    if pursuers.is_empty() {
        return Err(
            StageError::new(format!("input model {} has no trained pursuer", input.instance)).at_path("inputs.model")
        );
    }
    let out = ctx.out_dir;
    if p.rounds == 0 {
        // Off: the model as it is, its card and actors byte for byte.
        for (name, src) in &input.files {
            if !(name == MODEL_CARD.name || name.starts_with("expert-") || name.starts_with("suboptimal-")) {
                continue;
            }
            std::fs::copy(src, out.join(name)).map_err(|e| format!("{}: {e}", src.display()))?;
        }
        std::fs::write(out.join(DISTILL_CSV.name), CSV_HEADER).map_err(|e| e.to_string())?;
        return Ok(StageOutput::default());
    }
    // `reroll`: every seed below moves with the draw (the stage seed's for 0).
    let seed0 = ctx.seed.wrapping_add(p.reroll as u64 * REROLL_STRIDE);
    let expert_file = |i: usize| format!("expert-{}.safetensors", card.agents[i].0);
    let load = |i: usize| -> Result<Actor, String> {
        let f = expert_file(i);
        let hidden = card.actor_hidden(true, Role::Pursuer);
        Actor::load(input.file(&f).map_err(|e| e.to_string())?, card.obs_dims[i] as i64, 2, hidden)
            .map_err(|e| format!("{f} of {}: {e}", input.instance))
    };
    let teachers: Vec<Actor> = pursuers.iter().map(|&i| load(i)).collect::<Result<_, _>>()?;
    // The students: copies of the teachers, or (`student_hidden`) actors of that width drawn
    // from the stage seed, fresh or (`student_init: widened`) the teachers widened.
    let mut students: Vec<Actor> = match (p.student_hidden, p.student_init) {
        (None, _) => pursuers.iter().map(|&i| load(i)).collect::<Result<_, _>>()?,
        (Some(h), StudentInit::Fresh) => mmots_learn::seeded(seed0.wrapping_add(DISTILL_SEED_OFFSET), || {
            pursuers.iter().map(|&i| Actor::fresh(card.obs_dims[i] as i64, 2, h)).collect()
        }),
        (Some(h), StudentInit::Widened) => mmots_learn::seeded(seed0.wrapping_add(DISTILL_SEED_OFFSET), || {
            teachers.iter().map(|t| t.widened(h)).collect::<Result<Vec<_>, _>>()
        })
        .map_err(|e| StageError::new(format!("{e}")).at_path("params.student_hidden"))?,
    };
    let base = mmots_game::scenario::read_scenario_from(ctx, "scenario")?;
    let configs = crate::pick::with_pursuers(&base, &p.pursuers, p.max_steps)
        .map_err(|e| StageError::new(e).at_path("params.pursuers"))?;
    // The games of a round: `episodes` of each number of pursuers from the scenario's starts
    // (seeds from 0 in the round's block), then `near_teammates.episodes` of each number above
    // 1 with the pursuers started near each other (seeds after those).
    let mut configs: Vec<(mmots_sim::ScenarioConfig, u32, u64)> =
        configs.into_iter().map(|c| (c, p.episodes, 0)).collect();
    if let Some(t) = p.near_teammates {
        let mut near_base = base.clone();
        near_base.spawn.pursuer_spread = Some(mmots_sim::PursuerSpread { min: t.min, max: t.max });
        let near = crate::pick::with_pursuers(&near_base, &p.near_pursuers(), p.max_steps)
            .map_err(|e| StageError::new(e).at_path("params.near_teammates"))?;
        configs.extend(near.into_iter().map(|c| (c, t.episodes, p.episodes as u64)));
    }
    let mut games = Vec::with_capacity(configs.len());
    for (cfg, episodes, first_seed) in configs {
        let (env, evader) = crate::pick::scripted_game(cfg)?;
        let np = env.config().pursuers;
        if let Some(i) = (0..np).find(|&i| env.obs_size(Role::Pursuer) != card.obs_dims[pursuers[i % pursuers.len()]]) {
            return Err(StageError::new(format!(
                "pursuer {i}: the scenario gives observations of {} values, the model was trained on {}",
                env.obs_size(Role::Pursuer),
                card.obs_dims[pursuers[i % pursuers.len()]]
            ))
            .at_path("inputs.scenario"));
        }
        if let Some(f) = p.far_speed.filter(|f| f.min > env.limits(Role::Pursuer).v_max) {
            return Err(StageError::new(format!(
                "expected a speed at most the pursuers' top speed ({} m/s), found {}",
                env.limits(Role::Pursuer).v_max,
                f.min
            ))
            .at_path("params.far_speed.min"));
        }
        games.push((env, evader, episodes, first_seed));
    }
    let mut filter = mmots_safety::SafetyFilter::new(p.filter);
    let mut scripted = mmots_sim::BuiltinPolicy::Scripted.build(Role::Pursuer, 0);
    let t_n = pursuers.len();
    let mut obs_set: Vec<Vec<f32>> = vec![Vec::new(); t_n];
    let mut label_set: Vec<Vec<f32>> = vec![Vec::new(); t_n];
    // `barrier_weight`: each row's half-planes.
    let barrier = p.barrier_weight > 0.0;
    let mut plane_set: Vec<Vec<f32>> = vec![Vec::new(); t_n];
    let mut csv = String::from(CSV_HEADER);
    // The pursuer steps of all rounds, those the scripted pursuer taught (`far_teacher`) and
    // those whose speed the floor raised (`far_speed`).
    let (mut all_rows, mut far_rows, mut floored_rows) = (0u64, 0u64, 0u64);
    for round in 0..p.rounds {
        let mut tally = RoundTally::default();
        for (env, evader, episodes, first_seed) in games.iter_mut() {
            let np = env.config().pursuers;
            for g in 0..*episodes {
                if ctx.cancelled() {
                    return Err(StageError::cancelled());
                }
                let seed = seed0.wrapping_add(DISTILL_SEED_OFFSET + 10_000 * round as u64 + *first_seed + g as u64);
                let (steps, corrected, far_rows, floored_rows) =
                    (&mut tally.pursuer_steps, &mut tally.corrected, &mut far_rows, &mut floored_rows);
                let act = |env: &Env, i: usize| {
                    let t = i % t_n;
                    let lim = env.limits(Role::Pursuer);
                    let obs = env.obs(i);
                    let distance = (env.goal_position(i) - env.state(i).position()).norm();
                    // `far_teacher`: the scripted pursuer teaches beyond its distance.
                    let far = p.far_teacher.is_some_and(|f| distance > f.distance);
                    let a = if far {
                        *far_rows += 1;
                        from_command(scripted.act(env, i).clamped(lim), lim).to_vec()
                    } else {
                        let a = teachers[t].act(obs);
                        // `far_speed`: beyond its distance the speed command is raised to the
                        // floor; the turn command stays the expert's.
                        let u = to_command(&a, lim);
                        match p.far_speed {
                            Some(f) if distance > f.distance && u.v < f.min => {
                                *floored_rows += 1;
                                from_command(mmots_sim::Action::new(f.min, u.w), lim).to_vec()
                            }
                            _ => a,
                        }
                    };
                    let (u, _) = filter.filter(env, i, to_command(&a, lim));
                    let label = from_command(u, lim);
                    let changed = (label[0] - a[0]).abs() + (label[1] - a[1]).abs() > 1e-6;
                    *steps += 1;
                    *corrected += u64::from(changed);
                    // `barrier_weight`: this state's half-planes, once, then entered with the row.
                    let start = plane_set[t].len();
                    if barrier {
                        half_planes(filter.last_rows(), lim, &label, &mut plane_set[t]);
                    }
                    for k in 0..if changed { p.corrected_weight } else { 1 } {
                        obs_set[t].extend_from_slice(obs);
                        label_set[t].extend_from_slice(&label);
                        if barrier && k > 0 {
                            plane_set[t].extend_from_within(start..start + 3 * BARRIER_ROWS);
                        }
                    }
                    // DAgger: the teacher plays round 0, the student every later one.
                    if round == 0 {
                        u
                    } else {
                        to_command(&students[t].act(obs), lim)
                    }
                };
                let (penalty_steps, contact_ends, reward) =
                    (&mut tally.penalty_steps, &mut tally.contact_ends, &mut tally.reward);
                let stepped = |env: &Env| {
                    for info in &env.infos()[..np] {
                        *penalty_steps += u64::from(info.terms.collision < 0.0);
                        *contact_ends +=
                            u32::from(info.end.is_some_and(|e| !e.is_truncation() && e != EndReason::Captured));
                    }
                    *reward += env.rewards()[..np].iter().sum::<f64>();
                };
                let caught = crate::pick::play_game(env, evader, seed, act, stepped)
                    .map_err(|e| format!("round {round}: game {g} with {np} pursuers (seed {seed}): {e}"))?;
                tally.games += 1;
                tally.captured += u32::from(caught);
            }
        }
        all_rows += tally.pursuer_steps;
        let (mut before, mut after) = (0.0, 0.0);
        for t in 0..t_n {
            let seed = seed0.wrapping_mul(1_000_003).wrapping_add(1000 * round as u64 + t as u64);
            let planes =
                barrier.then(|| Barrier { rows: &plane_set[t], per_row: BARRIER_ROWS, weight: p.barrier_weight });
            let (b, a) = students[t]
                .fit_mean_with(&obs_set[t], &label_set[t], planes, p.steps, p.batch, p.lr, seed)
                .map_err(|e| format!("round {round}: fitting pursuer {t}: {e}"))?;
            before += b / t_n as f64;
            after += a / t_n as f64;
        }
        let n = tally.games.max(1) as f64;
        let _ = writeln!(
            csv,
            "{round},{},{:.6},{:.6},{:.6},{:.6},{:.6},{},{before:.8},{after:.8}",
            tally.games,
            tally.captured as f64 / n,
            tally.reward / n,
            tally.penalty_steps as f64 / n,
            tally.contact_ends as f64 / n,
            tally.corrected as f64 / tally.pursuer_steps.max(1) as f64,
            label_set.iter().map(|l| l.len() / 2).sum::<usize>(),
        );
        ctx.progress.inc(
            p.games_a_round(),
            &format!(
                "round {round}: capture rate {:.2}, reward {:.1}, fit {before:.5} -> {after:.5}",
                tally.captured as f64 / n,
                tally.reward / n
            ),
        );
    }
    for (t, &i) in pursuers.iter().enumerate() {
        let f = out.join(expert_file(i));
        students[t].save(&f).map_err(|e| format!("{}: {e}", f.display()))?;
    }
    // The other trained vehicles (a training's evaders) and the suboptimal actors, as they were.
    for (name, src) in &input.files {
        let expert_other = name.starts_with("expert-") && !pursuers.iter().any(|&i| *name == expert_file(i));
        if name.starts_with("suboptimal-") || expert_other {
            std::fs::copy(src, out.join(name)).map_err(|e| format!("{}: {e}", src.display()))?;
        }
    }
    let distilled = DistillCard {
        rounds: p.rounds,
        episodes: p.episodes,
        pursuers: p.pursuers.clone(),
        seed_offset: DISTILL_SEED_OFFSET + p.reroll as u64 * REROLL_STRIDE,
        reroll: (p.reroll > 0).then_some(p.reroll),
        samples: label_set.iter().map(|l| l.len() / 2).collect(),
        corrected_weight: (p.corrected_weight != 1).then_some(p.corrected_weight),
        near_teammates: p.near_teammates,
        far_teacher: p.far_teacher,
        far_share: p.far_teacher.map(|_| far_rows as f64 / all_rows.max(1) as f64),
        far_speed: p.far_speed,
        floored_share: p.far_speed.map(|_| floored_rows as f64 / all_rows.max(1) as f64),
        student_hidden: p.student_hidden,
        student_init: (p.student_init == StudentInit::Widened).then_some(p.student_init),
        barrier_weight: barrier.then_some(p.barrier_weight),
    };
    // The students' width, where it is not the other actors'.
    let expert_hidden = match p.student_hidden {
        Some(h) => Some(h).filter(|&h| h != card.hidden),
        None => card.expert_hidden,
    };
    let card = ModelCard { distilled: Some(Box::new(distilled)), expert_hidden, ..card };
    std::fs::write(out.join(DISTILL_CSV.name), csv).map_err(|e| e.to_string())?;
    std::fs::write(out.join(MODEL_CARD.name), serde_json::to_vec_pretty(&Card::Maisac(card)).expect("serialisable"))
        .map_err(|e| e.to_string())?;
    Ok(StageOutput::default())
}
