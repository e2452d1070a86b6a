//! The kinds a pipeline knows, by name, with what every run of them shares: the numeric
//! identity and environment, and the worker process for the isolated ones.

use std::collections::BTreeMap;

use serde_json::Value;

use crate::stage::StageKind;
use crate::worker::Worker;

/// The kinds a pipeline knows, by name.
#[derive(Default)]
pub struct Kinds {
    kinds: BTreeMap<&'static str, Box<dyn StageKind>>,
    numeric: Option<Value>,
    environment: Option<Value>,
    worker: Option<Worker>,
}

impl Kinds {
    /// An empty set.
    pub fn new() -> Self {
        Self { kinds: BTreeMap::new(), numeric: None, environment: None, worker: None }
    }

    /// The numeric environment: `identity` joins the key of every kind whose floats depend on
    /// it ([`StageKind::numeric`]), so an artifact made under one is never served for another;
    /// `environment`, a fuller description of where this process computes (versions, kernels
    /// read back, processor), is recorded in every manifest it publishes and in the lockfile.
    pub fn with_numeric(mut self, identity: Value, environment: Option<Value>) -> Self {
        self.numeric = Some(identity);
        self.environment = environment;
        self
    }

    /// The identity that numeric kinds' keys carry, if set.
    pub fn numeric_identity(&self) -> Option<&Value> {
        self.numeric.as_ref()
    }

    /// What this process records about where it computes, if set.
    pub fn environment(&self) -> Option<&Value> {
        self.environment.as_ref()
    }

    /// The worker process that runs [`StageKind::isolated`] instances.
    pub fn with_worker(mut self, worker: Worker) -> Self {
        self.worker = Some(worker);
        self
    }

    /// The worker, if set.
    pub fn worker(&self) -> Option<&Worker> {
        self.worker.as_ref()
    }

    /// Add a kind.
    pub fn with(mut self, k: impl StageKind + 'static) -> Self {
        self.kinds.insert(k.name(), Box::new(k));
        self
    }

    /// A kind by name.
    pub fn get(&self, name: &str) -> Option<&dyn StageKind> {
        self.kinds.get(name).map(|b| b.as_ref())
    }

    /// Names, for error messages.
    pub fn names(&self) -> Vec<&'static str> {
        self.kinds.keys().copied().collect()
    }
}
