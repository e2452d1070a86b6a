//! The `offline` stage (paper section V-C, Algorithm 1 lines 18-30): one model per vehicle of
//! a rollout's data set, trained by MAIDT (a Decision Transformer per vehicle, eqs 34-37),
//! behaviour cloning or CQL. Every vehicle's model learns from that vehicle's rows only
//! (decentralised). Writes `<algo>-<vehicle>.safetensors` per vehicle, `model.json` (the
//! card: settings, observation statistics, target returns) and `loss.csv` (Fig 8: the loss of
//! every vehicle every 50 updates).
//!
//! The training itself; the kind's contract (params, input, version) is
//! `mmots_kinds::offline`.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use mmots_kinds::maisac::SELECTION_SEED_OFFSET;
use mmots_kinds::offline::{self, OfflineParams};
use mmots_learn::maisac::from_command;
use mmots_learn::offline::{LossCurve, OfflineData, Trajectory};
use mmots_pipeline::{StageContext, StageError, StageOutput};
use mmots_sim::{Action, Role, ScenarioConfig};
use serde_json::Value;

pub use crate::cards::OfflineCard;
use crate::learners::Settings;
use crate::pick::SelectionCard;

/// A rollout's data set split by vehicle: names and roles, and each vehicle's trajectories
/// with actions mapped back to [-1, 1] by its role's limits.
pub struct VehicleData {
    /// Vehicle names and roles, in agent order.
    pub agents: Vec<(String, Role)>,
    /// Each vehicle's data.
    pub data: Vec<OfflineData>,
    /// The scenario the data was recorded in.
    pub scenario: ScenarioConfig,
}

/// Read a trajectory file into per-vehicle data.
pub fn read_vehicle_data(path: &Path) -> Result<VehicleData, StageError> {
    let bad = |m: String| StageError::new(m).in_file(path.display());
    let t = mmots_traj::read(path).map_err(|e| StageError::new(e.to_string()))?;
    let meta: BTreeMap<&str, &str> = t.metadata.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let scenario: ScenarioConfig =
        serde_json::from_str(meta.get("mmots.scenario").ok_or_else(|| bad("no mmots.scenario metadata".into()))?)
            .map_err(|e| bad(format!("mmots.scenario: {e}")))?;
    let n = t.agent.iter().map(|&a| a as usize + 1).max().unwrap_or(0);
    if n == 0 {
        return Err(bad("no rows".into()));
    }
    let np = scenario.pursuers;
    let mut agents = Vec::with_capacity(n);
    let mut data = Vec::with_capacity(n);
    for i in 0..n {
        let role = if i < np { Role::Pursuer } else { Role::Evader };
        let name = if i < np { format!("pursuer_{i}") } else { format!("evader_{}", i - np) };
        agents.push((name, role));
        data.push(OfflineData { obs_dim: 0, act_dim: 2, trajectories: Vec::new() });
    }
    // Rows are in step order within an episode; one open trajectory per vehicle.
    let mut open: Vec<Option<(u32, Trajectory)>> = vec![None; n];
    for r in 0..t.step.len() {
        let i = t.agent[r] as usize;
        let role = agents[i].1;
        if t.role[r] != role.as_str() {
            return Err(bad(format!("row {r}: agent {i} is a {}, the scenario says {}", t.role[r], role.as_str())));
        }
        let limits = if role == Role::Pursuer { &scenario.pursuer } else { &scenario.evader };
        let ep = t.episode[r];
        if open[i].as_ref().is_some_and(|(e, _)| *e != ep) {
            let (_, tr) = open[i].take().expect("checked");
            data[i].trajectories.push(tr);
        }
        let (_, tr) = open[i].get_or_insert_with(|| (ep, Trajectory::default()));
        let obs = &t.obs[r];
        if data[i].obs_dim == 0 {
            data[i].obs_dim = obs.len();
        } else if data[i].obs_dim != obs.len() {
            return Err(bad(format!("row {r}: observation of {} values, earlier {}", obs.len(), data[i].obs_dim)));
        }
        tr.obs.extend_from_slice(obs);
        let a = from_command(Action::new(t.action_v[r], t.action_w[r]), limits);
        tr.act.extend(a.iter().map(|x| x.clamp(-1.0, 1.0)));
        tr.rew.push(t.reward[r] as f32);
        tr.rtg.push(t.return_to_go[r] as f32);
        tr.terminated = t.terminated[r];
    }
    for (i, o) in open.into_iter().enumerate() {
        if let Some((_, tr)) = o {
            data[i].trajectories.push(tr);
        }
    }
    Ok(VehicleData { agents, data, scenario })
}
/// Append `more`'s trajectories to `vd`'s, vehicle by vehicle; both must be recorded in the
/// same scenario, with the same vehicles and observation sizes.
pub fn append(vd: &mut VehicleData, more: VehicleData) -> Result<(), StageError> {
    if more.scenario != vd.scenario {
        return Err(StageError::new("recorded in another scenario than inputs.data's"));
    }
    if more.agents != vd.agents {
        return Err(StageError::new(format!("vehicles {:?}, inputs.data has {:?}", more.agents, vd.agents)));
    }
    for ((name, _), (d, m)) in vd.agents.iter().zip(vd.data.iter_mut().zip(more.data)) {
        if d.obs_dim != m.obs_dim || d.act_dim != m.act_dim {
            return Err(StageError::new(format!(
                "{name}: observations of {} values, inputs.data's of {}",
                m.obs_dim, d.obs_dim
            )));
        }
        d.trajectories.extend(m.trajectories);
    }
    Ok(())
}

/// A data input's `dataset.json` (null if it has none).
fn dataset_info(input: &mmots_pipeline::InputArtifact) -> Result<Value, StageError> {
    Ok(match input.files.get(mmots_game::rollout::DATASET_JSON.name) {
        Some(f) => serde_json::from_slice(&std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?)
            .map_err(|e| format!("{}: {e}", f.display()))?,
        None => Value::Null,
    })
}

/// Train an `offline` instance.
pub fn run_offline(p: &OfflineParams, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
    let input = ctx.input("data")?;
    let mut vd = read_vehicle_data(input.file(mmots_game::rollout::DATA.name)?)?;
    // `extra_data`: a second data set of the same game, its trajectories after the first's
    // (D4RL's "medium-expert" mixing; docs/model.md, "BC and CQL", the second data set).
    let extra = match ctx.inputs.get("extra_data") {
        Some(_) => {
            let more = ctx.input("extra_data")?;
            let path = more.file(mmots_game::rollout::DATA.name)?;
            append(&mut vd, read_vehicle_data(path)?)
                .map_err(|e| e.at_path("inputs.extra_data").in_file(path.display()))?;
            Some(dataset_info(more)?)
        }
        None => None,
    };
    if let Some(roles) = p.roles() {
        let keep: Vec<bool> = vd.agents.iter().map(|(_, r)| roles.contains(r)).collect();
        let mut k = keep.iter();
        vd.agents.retain(|_| *k.next().expect("one flag per vehicle"));
        let mut k = keep.iter();
        vd.data.retain(|_| *k.next().expect("one flag per vehicle"));
        if vd.agents.is_empty() {
            return Err(
                StageError::new(format!("the data set has no vehicle of the roles {roles:?}")).at_path("params.roles")
            );
        }
    }
    let data_info = dataset_info(input)?;
    let out = ctx.out_dir;
    let algo = p.algo();
    let steps = p.steps();
    let settings = Settings::from_params(p, vd.scenario.max_steps as i64)?;
    // `select`: the games first (a bad `selection` input fails before any training), and a
    // clean folder for the candidates, one sub-folder per step.
    let games = match p.select() {
        Some(sel) => Some((sel, crate::pick::SelectionGames::new(ctx, "selection", sel)?)),
        None => None,
    };
    let candidates = games.as_ref().map(|(sel, _)| candidate_steps(sel.every, steps)).unwrap_or_default();
    let kept = ctx.checkpoint.join("candidates");
    if games.is_some() {
        let _ = std::fs::remove_dir_all(&kept);
    }
    let n = vd.agents.len();
    for ((name, _), data) in vd.agents.iter().zip(&vd.data) {
        if data.steps() == 0 {
            return Err(format!("{name} has no step in the data set").into());
        }
    }
    let target_returns = settings.learner().target_returns(&vd.data);
    let mut card = OfflineCard {
        settings: settings.clone(),
        agents: vd.agents.clone(),
        obs_dims: vd.data.iter().map(|d| d.obs_dim).collect(),
        norms: vd.data.iter().map(OfflineData::normaliser).collect(),
        best_returns: vd.data.iter().map(OfflineData::best_return).collect(),
        target_returns,
        data: data_info,
        extra_data: extra,
        selection: None,
    };
    // The vehicles train at once, one thread each (libtorch on one thread in each, its draws
    // seeded per training: `mmots_learn::seeded`), so a stage of two vehicles keeps both
    // cores busy when nothing else runs; each vehicle's bytes are those of training it alone.
    // The bar has steps/50 units for the whole stage: the vehicles' steps so far, summed,
    // over n x steps.
    let total_units = (steps as u64).div_ceil(50);
    let progress = std::sync::Mutex::new((vec![0u64; n], 0u64));
    let advance = |i: usize, s: u64, msg: &str| {
        let mut g = progress.lock().unwrap_or_else(|e| e.into_inner());
        g.0[i] = s;
        let at = (g.0.iter().sum::<u64>() * total_units) / (steps as u64 * n as u64);
        if at > g.1 {
            ctx.progress.inc(at - g.1, msg);
            g.1 = at;
        }
    };
    // `select`: each vehicle's last candidate kept so far; a thread of its own plays every
    // candidate before the last as soon as each vehicle has kept it, beside the trainings
    // (playing draws nothing and reads only the kept files, so the scores are those of
    // playing after the trainings), and the last after them.
    let kept_upto = std::sync::Mutex::new(vec![0u32; n]);
    let kept_more = std::sync::Condvar::new();
    // A vehicle or the selection that fails stops the others.
    let failed = std::sync::atomic::AtomicBool::new(false);
    let stop = || ctx.cancelled() || failed.load(std::sync::atomic::Ordering::Relaxed);
    // A vehicle or the selection that stopped because another failed (or the run was
    // cancelled) says so here, so that the error reported is the first one's own.
    let stopped: Vec<std::sync::atomic::AtomicBool> = (0..=n).map(|_| Default::default()).collect();
    let halt = |who: usize| {
        stopped[who].store(true, std::sync::atomic::Ordering::Relaxed);
        String::from("stopped")
    };
    let train_one = |i: usize, name: &str, data: &OfflineData| -> Result<LossCurve, String> {
        // Each vehicle's seed differs, so that two vehicles with the same data still differ.
        let seed = ctx.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
        let file = out.join(format!("{}-{name}.safetensors", algo.name()));
        let r = settings.learner().train(data, seed, &file, &mut |step, loss, save| {
            if stop() {
                return Err(halt(i));
            }
            // The last step's networks are the stage's own files.
            if step < steps && candidates.contains(&step) {
                let dir = kept.join(step.to_string());
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                save(&dir.join(file.file_name().expect("a file name")))?;
                kept_upto.lock().unwrap_or_else(|e| e.into_inner())[i] = step;
                kept_more.notify_all();
            }
            advance(i, step as u64, &format!("{name}: step {step}, loss {loss:.4}"));
            Ok(())
        });
        if r.is_err() {
            failed.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        // Done: the selection waits on this vehicle no more (a candidate it did not keep is
        // then a missing file, an error, rather than a wait without end).
        kept_upto.lock().unwrap_or_else(|e| e.into_inner())[i] = u32::MAX;
        kept_more.notify_all();
        r
    };
    let early: Vec<u32> = candidates.iter().copied().filter(|&s| s < steps).collect();
    let select_early = |games: &crate::pick::SelectionGames| -> Result<Vec<crate::pick::Scored>, String> {
        let mut scores = Vec::with_capacity(early.len());
        for &step in &early {
            let mut upto = kept_upto.lock().unwrap_or_else(|e| e.into_inner());
            while upto.iter().any(|&s| s < step) {
                if stop() {
                    return Err(halt(n));
                }
                upto = kept_more
                    .wait_timeout(upto, std::time::Duration::from_millis(200))
                    .unwrap_or_else(|e| e.into_inner())
                    .0;
            }
            drop(upto);
            scores.push(play_candidate(step, &kept.join(step.to_string()), games, &card, ctx)?);
        }
        Ok(scores)
    };
    let (results, early_scores) = std::thread::scope(|sc| {
        let handles: Vec<_> = vd
            .agents
            .iter()
            .zip(&vd.data)
            .enumerate()
            .map(|(i, ((name, _), data))| {
                let train_one = &train_one;
                sc.spawn(move || train_one(i, name, data))
            })
            .collect();
        let selection = games.as_ref().map(|(_, g)| {
            let (select_early, failed, kept_more) = (&select_early, &failed, &kept_more);
            sc.spawn(move || {
                let r = select_early(g);
                if r.is_err() {
                    failed.store(true, std::sync::atomic::Ordering::Relaxed);
                    kept_more.notify_all();
                }
                r
            })
        });
        let results: Vec<Result<LossCurve, String>> = handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("a vehicle's training panicked".into())))
            .collect();
        let early_scores = selection.map(|h| h.join().unwrap_or_else(|_| Err("the selection panicked".into())));
        (results, early_scores)
    });
    if ctx.cancelled() {
        return Err(StageError::cancelled());
    }
    // The first vehicle's own error (or the selection's), not the stop it caused in the others.
    let mut curves: Vec<LossCurve> = Vec::with_capacity(n);
    let mut errors = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(c) => curves.push(c),
            Err(e) => errors.push((i, e)),
        }
    }
    let early_scores = match early_scores {
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => {
            errors.push((n, e));
            None
        }
        None => None,
    };
    let own = |(i, _): &&(usize, String)| !stopped[*i].load(std::sync::atomic::Ordering::Relaxed);
    if let Some((_, e)) = errors.iter().find(own).or(errors.first()) {
        return Err(e.clone().into());
    }
    let mut csv = String::from("step");
    for (name, _) in &vd.agents {
        let _ = write!(csv, ",{name}");
    }
    csv.push('\n');
    let rows = curves.iter().map(|c| c.step.len()).min().unwrap_or(0);
    for r in 0..rows {
        let _ = write!(csv, "{}", curves[0].step[r]);
        for c in &curves {
            let _ = write!(csv, ",{:.6}", c.loss[r]);
        }
        csv.push('\n');
    }
    if let Some((sel, games)) = &games {
        let mut scores = early_scores.expect("the selection ran");
        scores.push(play_candidate(steps, out, games, &card, ctx)?);
        card.selection = Some(pick(steps, sel, &candidates, &scores, &card, &kept, ctx)?);
        let _ = std::fs::remove_dir_all(&kept);
    }
    std::fs::write(out.join(offline::LOSS.name), csv).map_err(|e| e.to_string())?;
    let file = crate::policy::Card::Offline(Box::new(card));
    std::fs::write(out.join(offline::MODEL_CARD.name), serde_json::to_vec_pretty(&file).expect("serialisable"))
        .map_err(|e| e.to_string())?;
    Ok(StageOutput::default())
}

/// `select`: candidate `step`'s networks (in `dir`) played in the selection games.
fn play_candidate(
    step: u32,
    dir: &Path,
    games: &crate::pick::SelectionGames,
    card: &OfflineCard,
    ctx: &StageContext<'_>,
) -> Result<crate::pick::Scored, String> {
    let algo = card.settings.algo();
    // The kind allows `select` for MAIDT only.
    let policy = algo.policy();
    let file = |name: &str| format!("{}-{name}.safetensors", algo.name());
    let files = card.agents.iter().map(|(n, _)| (file(n), dir.join(file(n)))).collect();
    let model = crate::policy::Model::offline(card.clone(), ctx.instance, files);
    let s = games.play(std::sync::Arc::new(model), policy, &|| ctx.cancelled())?;
    ctx.progress.inc(0, &format!("select: step {step}: capture rate {:.2}, reward {:.1}", s.capture, s.reward));
    Ok(s)
}

/// `select`: of the candidates `steps` (the networks kept every `select.every` steps, and the
/// last step's in `ctx.out_dir`) and what each scored in the selection games, write
/// `selection.csv` and put the best candidate's networks in `ctx.out_dir`. Ties go to the
/// earlier candidate.
fn pick(
    last: u32,
    sel: &mmots_kinds::maisac::Selection,
    steps: &[u32],
    scores: &[crate::pick::Scored],
    card: &OfflineCard,
    kept: &Path,
    ctx: &StageContext<'_>,
) -> Result<SelectionCard, String> {
    let file = |name: &str| format!("{}-{name}.safetensors", card.settings.algo().name());
    let mut best = 0;
    for (k, s) in scores.iter().enumerate().skip(1) {
        if sel.score.better((s.capture, s.reward), (scores[best].capture, scores[best].reward)) {
            best = k;
        }
    }
    if steps[best] != last {
        for (n, _) in &card.agents {
            let from = kept.join(steps[best].to_string()).join(file(n));
            std::fs::copy(&from, ctx.out_dir.join(file(n))).map_err(|e| format!("{}: {e}", from.display()))?;
        }
    }
    let mut csv = String::from("step,selection_capture,selection_reward\n");
    for (step, s) in steps.iter().zip(scores) {
        let _ = writeln!(csv, "{step},{:.6},{:.6}", s.capture, s.reward);
    }
    std::fs::write(ctx.out_dir.join(offline::SELECTION_CSV.name), csv).map_err(|e| e.to_string())?;
    Ok(SelectionCard {
        episodes: sel.episodes,
        pursuers: sel.pursuers.clone(),
        seed_offset: SELECTION_SEED_OFFSET,
        score: sel.score,
        candidates: steps.to_vec(),
        picked: steps[best],
        capture: scores[best].capture,
        reward: scores[best].reward,
    })
}

/// The steps whose networks are candidates of `select`: every `every`-th, and the last.
fn candidate_steps(every: u32, steps: u32) -> Vec<u32> {
    (1..).map(|k| k * every).take_while(|&s| s < steps).chain([steps]).collect()
}
