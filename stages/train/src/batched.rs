//! Decision Transformers that several vehicles of several games act with in one batched pass:
//! the cache a trained model keeps them in, the batch of queued requests, and the policy of one
//! vehicle that queues its request and reads its answer.

use std::sync::{Arc, Mutex};

use mmots_learn::dt::{DecisionTransformer, DtRow, DtState};
use mmots_learn::maisac::to_command;
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env};

/// The Decision Transformers of a model, by file, loaded once each.
pub type DtCache = Arc<Mutex<std::collections::BTreeMap<String, SharedDt>>>;

/// A Decision Transformer that vehicles of several games act with, one forward pass for all
/// their queued requests ([`Policy::request`], then [`mmots_game::policy::TrainedModel::flush`]).
pub type SharedDt = Arc<Mutex<DtBatch>>;

/// A Decision Transformer and its queue of requests.
pub struct DtBatch {
    dt: DecisionTransformer,
    queue: Vec<DtRow>,
    out: Vec<Vec<f32>>,
}

impl DtBatch {
    /// A network with an empty queue.
    pub fn new(dt: DecisionTransformer) -> Self {
        Self { dt, queue: Vec::new(), out: Vec::new() }
    }

    /// The network.
    pub fn net(&self) -> &DecisionTransformer {
        &self.dt
    }

    /// Compute every queued request in one forward pass.
    pub(crate) fn flush(&mut self) {
        if !self.queue.is_empty() {
            self.out = self.dt.act_rows(&self.queue);
            self.queue.clear();
        }
    }
}

pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A vehicle driven by its Decision Transformer, conditioned on a falling target return. It
/// acts alone (`act`), or queues its context with the other vehicles' of the same network
/// (`request`) for one batched pass.
pub struct DtPolicy {
    shared: SharedDt,
    state: DtState,
    slot: Option<usize>,
}

impl DtPolicy {
    /// A vehicle acting with the shared network `shared` from `state`.
    pub(crate) fn new(shared: SharedDt, state: DtState) -> Self {
        Self { shared, state, slot: None }
    }
}

impl Policy for DtPolicy {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        // The reward of the previous step (0 after a reset) lowers the return still to come.
        let batch = lock(&self.shared);
        let row = self.state.push(&batch.dt, env.obs(agent), env.rewards()[agent]);
        let a = batch.dt.act_rows(std::slice::from_ref(&row)).swap_remove(0);
        self.state.record(&a);
        to_command(&a, env.limits(env.role(agent)))
    }
    fn reset(&mut self, _seed: u64) {
        self.state.reset();
        self.slot = None;
    }
    fn request(&mut self, env: &Env, agent: usize) -> Option<Action> {
        let mut batch = lock(&self.shared);
        let row = self.state.push(&batch.dt, env.obs(agent), env.rewards()[agent]);
        self.slot = Some(batch.queue.len());
        batch.queue.push(row);
        None
    }
    fn deferred(&mut self, env: &Env, agent: usize) -> Action {
        let slot = self.slot.take().expect("a request before the flush");
        let a = lock(&self.shared).out[slot].clone();
        self.state.record(&a);
        to_command(&a, env.limits(env.role(agent)))
    }
}
