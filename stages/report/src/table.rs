//! The evaluation table (every evaluation's Parquet file, read with `mmots_game::table`) and
//! Fig 13: mean and variance of the pursuers' total reward per policy, scenario and number of
//! pursuers, with the interquartile mean and its 95 % stratified-bootstrap interval (Agarwal et
//! al. 2021).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use mmots_pipeline::{InputArtifact, StageError};
use mmots_plot::lines::{draw_lines, Chart, Series};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::claims::Facts;
use crate::{both, source, Figure};

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRow {
    /// Scenario name.
    pub scenario: String,
    /// Pursuer policy (with " + filter" when filtered).
    pub policy: String,
    /// Number of pursuers.
    pub pursuers: u32,
    /// Episodes.
    pub episodes: usize,
    /// Mean total pursuer reward.
    pub mean: f64,
    /// Its variance (n - 1).
    pub var: f64,
    /// Interquartile mean.
    pub iqm: f64,
    /// 95 % interval of the interquartile mean.
    pub ci: (f64, f64),
    /// Share of episodes with a capture.
    pub capture_rate: f64,
    /// Collisions per episode.
    pub collisions: f64,
    /// 95 % Wilson interval of the capture rate.
    pub capture_ci: (f64, f64),
    /// Ends by contact (collision, boundary, vortex core), all pursuers, per episode.
    pub contact_ends: f64,
    /// Mean per episode of the pursuers' weighted reward terms [r_C, r_E1, r_E2, r_T].
    pub terms: [f64; 4],
    /// Mean per episode of the pursuers' steps with the collision and the vortex penalty.
    pub penalty_steps: [f64; 2],
}

pub use mmots_traj::stats::{iqm, wilson};

/// The 95 % percentile interval of the IQM over `reps` stratified resamples: each stratum is
/// resampled with replacement on its own, and the IQM taken over their union.
pub fn stratified_bootstrap_iqm(strata: &[Vec<f64>], reps: usize, seed: u64) -> (f64, f64) {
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
        stats.push(iqm(&buf));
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
        rows.push(EvalRow {
            scenario,
            policy,
            pursuers,
            episodes: n,
            mean,
            var,
            iqm: iqm(&all),
            ci,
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
    // Fig 13: reward against pursuers, one line per scenario and policy (bars: one standard deviation).
    // Only the offline learners, as in the paper (every policy stays in the table).
    let offline = |p: &str| ["maidt", "bc", "cql"].iter().any(|a| p == *a || p.starts_with(&format!("{a} ")));
    let mut lines: BTreeMap<String, Vec<&EvalRow>> = BTreeMap::new();
    for r in rows.iter().filter(|r| offline(&r.policy)) {
        lines.entry(format!("{} ({})", r.policy, r.scenario)).or_default().push(r);
    }
    let series: Vec<Series> = lines
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(label, v)| Series {
            label: label.clone(),
            points: v.iter().map(|r| (r.pursuers as f64, r.mean)).collect(),
            band: v.iter().map(|r| (r.pursuers as f64, r.mean - r.var.sqrt(), r.mean + r.var.sqrt())).collect(),
            markers: true,
        })
        .collect();
    if !series.is_empty() {
        let chart = Chart {
            title: "MAIDT, BC and CQL: total pursuer reward against the number of pursuers",
            x: "pursuers",
            y: "mean total reward",
            log_y: false,
        };
        both(out, "reward-vs-pursuers", |p| {
            draw_lines(p, &chart, &series).map_err(|e| StageError::new(e.to_string()))
        })?;
        let _ = writeln!(md, "![reward against pursuers](reward-vs-pursuers.png)\n");
        figures.push(Figure {
            name: "reward-vs-pursuers".into(),
            caption: "MAIDT, BC and CQL, mean total reward with 1 to 4 pursuers, bars one standard deviation (Fig 13)"
                .into(),
            sources: arts.iter().map(source).collect(),
        });
    }
    facts.evals = rows;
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
