//! The CBF-QP: the command closest to the reference that satisfies every barrier row, with one
//! slack shared by the rows and an exact (linear) penalty on it, and the box limits of v and w
//! never relaxed. A reference that already satisfies every row passes unchanged without a
//! solve; a solve that fails falls back to the slowest speed with the yaw rate kept.

use std::sync::{Arc, Mutex};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env};
use serde::{Deserialize, Serialize};

use crate::barrier::{rows, Row};
pub use crate::config::FilterConfig;

/// What the filter did, summed over calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FilterStats {
    /// Commands filtered.
    pub steps: u64,
    /// Commands that were already safe: passed without a solve.
    pub skipped: u64,
    /// QPs solved.
    pub solved: u64,
    /// Solves whose slack was not zero: the hard constraints could not all be met, so safety
    /// is not claimed for that step.
    pub relaxed: u64,
    /// Solves that failed: the fallback command was used.
    pub failed: u64,
}

impl FilterStats {
    /// Add another's counts.
    pub fn add(&mut self, o: &FilterStats) {
        self.steps += o.steps;
        self.skipped += o.skipped;
        self.solved += o.solved;
        self.relaxed += o.relaxed;
        self.failed += o.failed;
    }
}

/// How one command was treated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Already safe, unchanged.
    Passed,
    /// Solved with every barrier met.
    Solved,
    /// Solved with a positive slack (by this much).
    Relaxed(f64),
    /// The solve failed; fallback used.
    Failed,
}

/// The filter.
#[derive(Debug, Clone)]
pub struct SafetyFilter {
    cfg: FilterConfig,
    rows: Vec<Row>,
    stats: FilterStats,
}

impl SafetyFilter {
    /// A filter with these settings.
    pub fn new(cfg: FilterConfig) -> Self {
        Self { cfg, rows: Vec::with_capacity(32), stats: FilterStats::default() }
    }

    /// Counts so far.
    pub fn stats(&self) -> FilterStats {
        self.stats
    }

    /// The barrier rows of the last [`SafetyFilter::filter`] call (its agent's hazards in
    /// range, in command units).
    pub fn last_rows(&self) -> &[Row] {
        &self.rows
    }

    /// The safe command for agent `i` given the reference, and what was done.
    pub fn filter(&mut self, env: &Env, i: usize, reference: Action) -> (Action, Verdict) {
        let lim = *env.limits(env.role(i));
        let clearance = self.cfg.clearance.unwrap_or(env.config().reward.safe_distance);
        rows(env, i, &self.cfg, clearance, &mut self.rows);
        self.stats.steps += 1;
        let boxed = if reference.v.is_finite() && reference.w.is_finite() {
            reference.clamped(&lim)
        } else {
            Action::new(lim.v_min, 0.0)
        };
        if self.rows.iter().all(|r| r.holds(boxed)) {
            self.stats.skipped += 1;
            return (boxed, Verdict::Passed);
        }
        self.stats.solved += 1;
        match solve(&self.rows, boxed, &lim, &self.cfg) {
            Some((u, slack)) if slack > 1e-6 => {
                self.stats.relaxed += 1;
                (u, Verdict::Relaxed(slack))
            }
            Some((u, _)) => (u, Verdict::Solved),
            None => {
                self.stats.failed += 1;
                (Action::new(lim.v_min, boxed.w), Verdict::Failed)
            }
        }
    }
}

/// min (v - v_r)^2 + l^2 (w - w_r)^2 + M s  s.t.  a_k . u - s <= b_k,  s >= 0,  box on (v, w).
fn solve(rows: &[Row], r: Action, lim: &mmots_sim::RoleLimits, cfg: &FilterConfig) -> Option<(Action, f64)> {
    let l2 = cfg.lookahead * cfg.lookahead;
    let p = CscMatrix::new(3, 3, vec![0, 1, 2, 2], vec![0, 1], vec![2.0, 2.0 * l2]);
    let q = vec![-2.0 * r.v, -2.0 * l2 * r.w, cfg.slack_penalty];
    let m = rows.len() + 5;
    // Dense columns: barrier rows, then s >= 0, then the four box rows.
    let mut col_v: Vec<f64> = rows.iter().map(|x| x.a[0]).collect();
    col_v.extend([0.0, 1.0, -1.0, 0.0, 0.0]);
    let mut col_w: Vec<f64> = rows.iter().map(|x| x.a[1]).collect();
    col_w.extend([0.0, 0.0, 0.0, 1.0, -1.0]);
    let mut col_s: Vec<f64> = vec![-1.0; rows.len()];
    col_s.extend([-1.0, 0.0, 0.0, 0.0, 0.0]);
    let mut b: Vec<f64> = rows.iter().map(|x| x.b).collect();
    b.extend([0.0, lim.v_max, -lim.v_min, lim.w_max, lim.w_max]);
    let mut nz = col_v;
    nz.extend(col_w);
    nz.extend(col_s);
    let rowval: Vec<usize> = (0..3).flat_map(|_| 0..m).collect();
    let a = CscMatrix::new(m, 3, vec![0, m, 2 * m, 3 * m], rowval, nz);
    let settings = DefaultSettingsBuilder::default().verbose(false).max_iter(50).build().ok()?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(m)], settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            if !x.iter().all(|v| v.is_finite()) {
                return None;
            }
            // The box is never relaxed: clip the solver's last-digit excursions.
            Some((Action::new(x[0].clamp(lim.v_min, lim.v_max), x[1].clamp(-lim.w_max, lim.w_max)), x[2].max(0.0)))
        }
        _ => None,
    }
}

/// Any policy with its commands passed through the filter; the counts go to a shared cell.
pub struct Filtered {
    inner: Box<dyn Policy + Send>,
    filter: SafetyFilter,
    stats: Arc<Mutex<FilterStats>>,
}

impl Filtered {
    /// Wrap `inner`; every call adds to `stats`.
    pub fn new(inner: Box<dyn Policy + Send>, cfg: FilterConfig, stats: Arc<Mutex<FilterStats>>) -> Self {
        Self { inner, filter: SafetyFilter::new(cfg), stats }
    }
}

impl Filtered {
    /// Filter the reference command and count what the filter did.
    fn pass(&mut self, env: &Env, agent: usize, reference: Action) -> Action {
        let before = self.filter.stats();
        let (u, _) = self.filter.filter(env, agent, reference);
        let after = self.filter.stats();
        let delta = FilterStats {
            steps: after.steps - before.steps,
            skipped: after.skipped - before.skipped,
            solved: after.solved - before.solved,
            relaxed: after.relaxed - before.relaxed,
            failed: after.failed - before.failed,
        };
        self.stats.lock().unwrap_or_else(|e| e.into_inner()).add(&delta);
        u
    }
}

impl Policy for Filtered {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        let reference = self.inner.act(env, agent);
        self.pass(env, agent, reference)
    }

    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }

    fn request(&mut self, env: &Env, agent: usize) -> Option<Action> {
        let reference = self.inner.request(env, agent)?;
        Some(self.pass(env, agent, reference))
    }

    fn deferred(&mut self, env: &Env, agent: usize) -> Action {
        let reference = self.inner.deferred(env, agent);
        self.pass(env, agent, reference)
    }
}
