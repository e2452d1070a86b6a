//! What the report's sections measure and hand to the comparison with the paper
//! ([`crate::claims`]): the evaluation table's rows and the facts of the curves.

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
    /// 95 % stratified-bootstrap interval of the mean.
    pub mean_ci: (f64, f64),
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

/// What the sections measured, for the comparison.
#[derive(Debug, Default)]
pub(crate) struct Facts {
    /// (training, mean of the first window, mean of the last quarter, mean over the curve).
    pub learning: Vec<(String, f64, f64, f64)>,
    /// (axis, (value, final reward)) in order of value.
    pub sweeps: Vec<(String, Vec<(f64, f64)>)>,
    /// (model, vehicle, first loss, last loss).
    pub losses: Vec<(String, String, f64, f64)>,
    /// The evaluation table.
    pub evals: Vec<EvalRow>,
}
