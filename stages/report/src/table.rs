//! The evaluation table (every evaluation's Parquet file, read with `mmots_game::table`) and
//! Fig 13: mean and variance of the pursuers' total reward per policy, scenario and number of
//! pursuers, with the interquartile mean and its 95 % stratified-bootstrap interval (Agarwal et
//! al. 2021).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use mmots_kinds::offline::Algo;
use mmots_pipeline::{InputArtifact, StageError};
use mmots_plot::bars::{draw_bars, BarChart, BarPanel, BarSeries};
use mmots_plot::lines::MAX_SERIES;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::facts::{EvalRow, Facts};
use crate::{both, source, Figure};

pub use mmots_traj::stats::{iqm, wilson};

/// The 95 % percentile interval of the IQM over `reps` stratified resamples: each stratum is
/// resampled with replacement on its own, and the IQM taken over their union.
pub fn stratified_bootstrap_iqm(strata: &[Vec<f64>], reps: usize, seed: u64) -> (f64, f64) {
    stratified_bootstrap(strata, reps, seed, iqm)
}

/// The 95 % percentile interval of the mean, resampled as [`stratified_bootstrap_iqm`].
pub fn stratified_bootstrap_mean(strata: &[Vec<f64>], reps: usize, seed: u64) -> (f64, f64) {
    stratified_bootstrap(strata, reps, seed, |v| v.iter().sum::<f64>() / v.len() as f64)
}

fn stratified_bootstrap(strata: &[Vec<f64>], reps: usize, seed: u64, stat: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(reps);
    let mut buf = Vec::new();
    for _ in 0..reps {
        buf.clear();
        for s in strata.iter().filter(|s| !s.is_empty()) {
            for _ in 0..s.len() {
                buf.push(s[rng.random_range(0..s.len())]);
            }
        }
        stats.push(stat(&buf));
    }
    stats.sort_by(f64::total_cmp);
    let at = |q: f64| stats[((q * (reps - 1) as f64).round() as usize).min(reps - 1)];
    (at(0.025), at(0.975))
}

/// Read every evaluation (`mmots_game::table`) and summarise it: one row per scenario, policy
/// and number of pursuers, the evaluations of one cell (several seeds of a spec) pooled and
/// kept apart as the bootstrap's strata, in the order of their instance ids.
pub fn summarise(arts: &[InputArtifact], reps: usize, seed: u64) -> Result<Vec<EvalRow>, StageError> {
    // Per (scenario, policy, pursuers, instance): the rewards in episode order, the captures,
    // collisions, and the sums of the weighted terms, penalty steps and contact ends.
    type Group = (Vec<f64>, f64, f64, [f64; 7]);
    let mut groups: BTreeMap<(String, String, u32, String), Group> = BTreeMap::new();
    for a in arts {
        for r in mmots_game::table::read(a.file(mmots_game::evaluate::EVAL_TABLE.name)?)? {
            let g = groups.entry((r.scenario, r.policy, r.pursuers, a.instance.clone())).or_default();
            g.0.push(r.pursuer_reward);
            g.1 += f64::from(u8::from(r.captured));
            g.2 += f64::from(r.collisions);
            let contact = f64::from(r.collisions) + f64::from(r.boundary) + f64::from(r.vortex_ends);
            let row = [
                r.terms[0],
                r.terms[1],
                r.terms[2],
                r.terms[3],
                f64::from(r.penalty_steps[0]),
                f64::from(r.penalty_steps[1]),
                contact,
            ];
            for (acc, v) in g.3.iter_mut().zip(row) {
                *acc += v;
            }
        }
    }
    // Pool the instances of one cell, keeping them as strata.
    type Cell = (Vec<Vec<f64>>, f64, f64, [f64; 7]);
    let mut cells: BTreeMap<(String, String, u32), Cell> = BTreeMap::new();
    for ((scenario, policy, pursuers, _), (rewards, caps, cols, sums)) in groups {
        let e = cells.entry((scenario, policy, pursuers)).or_insert((Vec::new(), 0.0, 0.0, [0.0; 7]));
        e.0.push(rewards);
        e.1 += caps;
        e.2 += cols;
        for (acc, c) in e.3.iter_mut().zip(sums) {
            *acc += c;
        }
    }
    let mut rows = Vec::new();
    for (k, ((scenario, policy, pursuers), (strata, caps, cols, sum))) in cells.into_iter().enumerate() {
        let all: Vec<f64> = strata.iter().flatten().copied().collect();
        let n = all.len();
        if n == 0 {
            continue;
        }
        let mean = all.iter().sum::<f64>() / n as f64;
        let var = if n > 1 { all.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64 } else { 0.0 };
        let ci = stratified_bootstrap_iqm(&strata, reps, seed.wrapping_add(k as u64));
        // Its own stream, so that the IQM's interval keeps its draws.
        let mean_ci = stratified_bootstrap_mean(&strata, reps, seed.wrapping_add(k as u64) ^ 0x6d65_616e);
        rows.push(EvalRow {
            scenario,
            policy,
            pursuers,
            episodes: n,
            mean,
            var,
            iqm: iqm(&all),
            ci,
            mean_ci,
            capture_rate: caps / n as f64,
            collisions: cols / n as f64,
            capture_ci: wilson(caps, n),
            contact_ends: sum[6] / n as f64,
            terms: [sum[0], sum[1], sum[2], sum[3]].map(|x| x / n as f64),
            penalty_steps: [sum[4], sum[5]].map(|x| x / n as f64),
        });
    }
    Ok(rows)
}

/// The table and Fig 13.
pub(crate) fn evaluations(
    out: &Path,
    arts: &[InputArtifact],
    reps: usize,
    seed: u64,
    figures: &mut Vec<Figure>,
    md: &mut String,
    facts: &mut Facts,
) -> Result<(), StageError> {
    let rows = summarise(arts, reps, seed)?;
    let _ = writeln!(md, "## Evaluation\n");
    let _ = writeln!(
        md,
        "Total pursuer reward per episode over fixed evaluation seeds (episode i uses seed base + i for \
         every policy). IQM: interquartile mean, with its 95 % stratified-bootstrap interval ({reps} resamples).\n"
    );
    let _ = writeln!(md, "| scenario | policy | pursuers | episodes | mean | variance | IQM | IQM 95 % CI | capture rate | collisions / ep |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let mut csv =
        String::from("scenario,policy,pursuers,episodes,mean,variance,iqm,iqm_lo,iqm_hi,capture_rate,collisions\n");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.0} | {:.3e} | {:.0} | [{:.0}, {:.0}] | {:.2} | {:.2} |",
            r.scenario,
            r.policy,
            r.pursuers,
            r.episodes,
            r.mean,
            r.var,
            r.iqm,
            r.ci.0,
            r.ci.1,
            r.capture_rate,
            r.collisions
        );
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            r.scenario,
            r.policy,
            r.pursuers,
            r.episodes,
            r.mean,
            r.var,
            r.iqm,
            r.ci.0,
            r.ci.1,
            r.capture_rate,
            r.collisions
        );
    }
    md.push('\n');
    let _ = writeln!(md, "### What the reward is made of\n");
    let _ = writeln!(
        md,
        "Per episode, all pursuers together: the capture rate with its 95 % Wilson interval, ends by contact \
         (collision, boundary, vortex core), eq 22's weighted terms (r_C collision, r_E1 approach, r_E2 capture, \
         r_T vortex; they sum to the mean reward) and the steps that paid the collision and the vortex penalty.\n"
    );
    let _ = writeln!(md, "| scenario | policy | pursuers | episodes | capture rate (95 % CI) | contact ends / ep | r_C | r_E1 | r_E2 | r_T | penalty steps C / T |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} ({:.2}-{:.2}) | {:.2} | {:.0} | {:.1} | {:.0} | {:.0} | {:.1} / {:.1} |",
            r.scenario,
            r.policy,
            r.pursuers,
            r.episodes,
            r.capture_rate,
            r.capture_ci.0,
            r.capture_ci.1,
            r.contact_ends,
            r.terms[0],
            r.terms[1],
            r.terms[2],
            r.terms[3],
            r.penalty_steps[0],
            r.penalty_steps[1]
        );
    }
    md.push('\n');
    std::fs::write(out.join("eval.csv"), csv).map_err(|e| e.to_string())?;
    fig13(out, arts, &rows, figures, md)?;
    facts.evals = rows;
    Ok(())
}

/// The offline learner a policy label names (`"maidt (expert data) + filter"` -> maidt).
fn learner_of(policy: &str) -> Option<&'static str> {
    Algo::all().map(Algo::name).find(|a| policy == *a || policy.starts_with(&format!("{a} ")))
}

/// Fig 13 as the paper draws it: per number of pursuers a bar per offline learner, its mean
/// with the 95 % bootstrap interval; one panel per game (scenario) and per condition (alone,
/// through the filter); a symmetric-log axis, on which +900 and -200 000 are both read.
fn fig13(
    out: &Path,
    arts: &[InputArtifact],
    rows: &[EvalRow],
    figures: &mut Vec<Figure>,
    md: &mut String,
) -> Result<(), StageError> {
    // (scenario, filtered) -> policy -> pursuers -> row.
    type Cells<'a> = BTreeMap<String, BTreeMap<u32, &'a EvalRow>>;
    let mut panels: BTreeMap<(String, bool), Cells<'_>> = BTreeMap::new();
    for r in rows.iter().filter(|r| learner_of(&r.policy).is_some()) {
        let (policy, filtered) = match r.policy.strip_suffix(" + filter") {
            Some(p) => (p.to_string(), true),
            None => (r.policy.clone(), false),
        };
        panels.entry((r.scenario.clone(), filtered)).or_default().entry(policy).or_default().insert(r.pursuers, r);
    }
    // A panel whose learners each have a single cell says nothing about the number of pursuers.
    panels.retain(|_, cells| cells.values().any(|c| c.len() > 1));
    if panels.is_empty() {
        return Ok(());
    }
    // A row per game, alone on the left and through the filter on the right (blank where a
    // game has no such panel).
    let scenarios: std::collections::BTreeSet<&String> = panels.keys().map(|(s, _)| s).collect();
    let mut drawn = Vec::new();
    for (scenario, filtered) in scenarios.iter().flat_map(|s| [((*s).clone(), false), ((*s).clone(), true)]) {
        let Some(cells) = panels.get(&(scenario.clone(), filtered)) else {
            drawn.push(BarPanel::default());
            continue;
        };
        let counts: Vec<u32> = {
            let mut v: Vec<u32> = cells.values().flat_map(|c| c.keys().copied()).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        // At most six bars a group: the learners in their registry's order, then by label.
        let mut policies: Vec<&String> = cells.keys().collect();
        policies.sort_by_key(|p| (Algo::all().position(|a| Some(a.name()) == learner_of(p)), p.to_string()));
        let series = policies
            .into_iter()
            .take(MAX_SERIES)
            .map(|p| BarSeries {
                label: p.clone(),
                values: counts.iter().map(|n| cells[p].get(n).map(|r| (r.mean, r.mean_ci.0, r.mean_ci.1))).collect(),
            })
            .collect();
        let condition = if filtered { "through the safety filter" } else { "alone" };
        drawn.push(BarPanel {
            title: format!("{scenario}, {condition}"),
            groups: counts.iter().map(|n| n.to_string()).collect(),
            series,
        });
    }
    let chart = BarChart {
        title: "Fig 13: mean total pursuer reward of the offline learners (95 % bootstrap interval)",
        x: "pursuers",
        y: "mean total reward (symmetric log)",
        symlog: Some(100.0),
        columns: 2,
    };
    both(out, "reward-vs-pursuers", |p| draw_bars(p, &chart, &drawn).map_err(|e| StageError::new(e.to_string())))?;
    let _ = writeln!(md, "![reward against pursuers](reward-vs-pursuers.png)\n");
    figures.push(Figure {
        name: "reward-vs-pursuers".into(),
        caption: "the offline learners' mean total reward with 1 to 4 pursuers, a panel per game and condition, \
                  95 % bootstrap intervals, symmetric-log axis (Fig 13)"
            .into(),
        sources: arts.iter().map(source).collect(),
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_drops_a_quarter_at_each_end() {
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 4.0, 100.0, -100.0, 5.0, 6.0]), 3.5);
        assert_eq!(iqm(&[2.0]), 2.0);
    }

    #[test]
    fn bootstrap_interval_holds_the_iqm_and_is_reproducible() {
        let strata = vec![(0..40).map(|i| i as f64).collect::<Vec<_>>(), (0..40).map(|i| 2.0 * i as f64).collect()];
        let all: Vec<f64> = strata.iter().flatten().copied().collect();
        let (lo, hi) = stratified_bootstrap_iqm(&strata, 1000, 3);
        assert!(lo < iqm(&all) && iqm(&all) < hi, "{lo} {hi}");
        assert_eq!((lo, hi), stratified_bootstrap_iqm(&strata, 1000, 3));
        let (a, b) = stratified_bootstrap_iqm(&[vec![5.0; 10]], 200, 1);
        assert_eq!((a, b), (5.0, 5.0));
    }
}
