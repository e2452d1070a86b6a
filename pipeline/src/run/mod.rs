//! Running a plan: every instance's key from its inputs' content digests, the action cache
//! looked up before anything runs, a per-key lock around each computation, outputs ingested
//! into the store and the manifest published last, data sets registered, the lockfile written.
//! `status` answers, without running anything, what is cached and why the rest would run.

mod compute;
mod keys;
mod status;
mod verify;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::executor::{Executor, TaskState};
use crate::key::{KeyMaterial, KEY_FORMAT};
use crate::kinds::Kinds;
use crate::lockfile::{LockedInstance, Lockfile, LOCK_FORMAT};
use crate::plan::{Instance, Plan};
use crate::progress::Progress;
use crate::registry::{now_unix, DatasetFile, DatasetManifest, Producer, Registry, DATASET_FORMAT};
use crate::stage::{InputArtifact, StageContext, StageError};
use crate::store::{Manifest, Store};

use keys::{dependencies, inputs_of, missing_inputs, owned_inputs};
pub use keys::{key_if_stored, manifests_by, material, planned_keys, stored_manifests};
pub use status::StatusLine;
pub use verify::{KeyVerdict, Verdict, VerifyLine};

/// Options of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stage names whose instances are recomputed even when cached.
    pub force: BTreeSet<String>,
    /// Run only this instance id; its inputs must be in the store (what a cluster job does).
    pub only: Option<String>,
    /// Compute nothing: an instance that is not in the store fails (the pass after a cluster
    /// ran the instances, which registers data sets and writes the lockfile).
    pub no_compute: bool,
}

/// How an instance ended in a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Computed now.
    Ran,
    /// Found in the store.
    Cached,
    /// Failed, with why (the file, line and key path where the stage knew them).
    Failed(StageError),
    /// An input did not finish.
    Skipped,
    /// Interrupted before it finished.
    Cancelled,
    /// Not part of this run (`--only`).
    NotSelected,
    /// On the remote cache, and not downloaded: nothing this run computed or published needs
    /// its outputs.
    Remote,
    /// Downloaded from the remote cache (verified) into the store.
    Fetched,
}

/// One instance in a report.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceReport {
    /// Instance id.
    pub id: String,
    /// Its key, when known.
    pub key: Option<String>,
    /// How it ended.
    pub outcome: Outcome,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunReport {
    /// Per instance, in plan order.
    pub instances: Vec<InstanceReport>,
    /// Data sets registered: id and whether the version is new.
    pub datasets: Vec<(String, bool)>,
}

impl RunReport {
    /// Instances that ran.
    pub fn ran(&self) -> usize {
        self.instances.iter().filter(|i| i.outcome == Outcome::Ran).count()
    }

    /// Instances found in the store.
    pub fn cached(&self) -> usize {
        self.instances.iter().filter(|i| i.outcome == Outcome::Cached).count()
    }

    /// Instances found on the remote cache (downloaded or not).
    pub fn remote(&self) -> usize {
        self.instances.iter().filter(|i| matches!(i.outcome, Outcome::Remote | Outcome::Fetched)).count()
    }

    /// Instances downloaded from the remote cache.
    pub fn fetched(&self) -> usize {
        self.instances.iter().filter(|i| i.outcome == Outcome::Fetched).count()
    }
}

/// A second store consulted before an instance would be computed: a remote artifact cache
/// (`mmots run --remote`). Only manifests are read to decide; blobs are downloaded when an
/// instance's outputs are needed.
pub trait SecondStore: Sync {
    /// The manifest it holds for `key`, checked against the key (its material hashes to it and
    /// its output digest matches its outputs); `Err` for a manifest that fails those checks or
    /// a remote that cannot be read.
    fn lookup(&self, key: &str) -> std::result::Result<Option<Manifest>, String>;
    /// Download the blobs of `m` into `store`, each verified against its sha256 and size before
    /// it enters, then publish `m` there. Nothing is published when a blob fails.
    fn fetch(&self, m: &Manifest, store: &Store) -> std::result::Result<(), String>;
}

/// The whole context of a run.
pub struct Runner<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Kinds by name.
    pub kinds: &'a Kinds,
    /// The store.
    pub store: &'a Store,
    /// Where data sets are registered (none: not registered).
    pub registry: Option<&'a Registry>,
    /// Progress reporter.
    pub progress: &'a dyn Progress,
    /// Set on Ctrl-C.
    pub cancel: &'a AtomicBool,
    /// A remote artifact cache consulted before computing (none: compute what is missing).
    pub remote: Option<&'a dyn SecondStore>,
}

impl Runner<'_> {
    /// Manifests of the instances that are in the store, found by walking the plan (the
    /// instances below a missing one stay `None`).
    pub fn cached_manifests(&self) -> Vec<Option<Manifest>> {
        stored_manifests(self.plan, self.kinds, self.store)
    }

    /// The order in which ready instances start ([`crate::executor::ranks`]): each one's
    /// longest chain of users, an instance that runs in the worker (a training or a learned
    /// policy's games, minutes to hours) weighing 100 and any other 1; ties go to the instance
    /// with more work units of its own ([`crate::executor::tie_broken`]). A run's bytes do not
    /// depend on it, only its wall time.
    pub(crate) fn ranks(&self, deps: &[Vec<usize>]) -> Vec<u64> {
        let kind = |inst: &Instance| self.kinds.get(&inst.kind);
        let weight: Vec<u64> = (self.plan.instances.iter())
            .map(|inst| match kind(inst) {
                Some(k) if k.isolated(&inst.params) => 100,
                _ => 1,
            })
            .collect();
        let own: Vec<u64> =
            (self.plan.instances.iter()).map(|inst| kind(inst).map_or(1, |k| k.work_units(&inst.params))).collect();
        crate::executor::tie_broken(&crate::executor::ranks(deps, &weight), &own)
    }

    /// Run the plan with `exec`; writes the lockfile `lock` (if given) with every instance
    /// that has an artifact.
    pub fn run(&self, exec: &impl Executor, opts: &RunOptions, lock: Option<&Path>) -> Result<RunReport> {
        let n = self.plan.instances.len();
        let selected: Vec<bool> = match &opts.only {
            None => vec![true; n],
            Some(id) => {
                if !self.plan.instances.iter().any(|i| &i.id == id) {
                    return Err(Error::Stage {
                        instance: id.clone(),
                        message: "no such instance in the plan (see `mmots status`)".into(),
                    });
                }
                self.plan.instances.iter().map(|i| &i.id == id).collect()
            }
        };
        let pre = if opts.only.is_some() { self.cached_manifests() } else { vec![None; n] };
        let manifests: Mutex<Vec<Option<Manifest>>> = Mutex::new(pre);
        let outcomes: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; n]);
        let deps = dependencies(self.plan, |i| selected[i] && opts.only.is_none(), |_| true);
        self.progress.begin(selected.iter().filter(|s| **s).count());
        let work = |i: usize| -> std::result::Result<(), StageError> {
            if !selected[i] {
                return Ok(());
            }
            let inst = &self.plan.instances[i];
            // Clone only this instance's inputs, under the lock.
            let owned: BTreeMap<String, Vec<Manifest>> = {
                let all = manifests.lock().unwrap_or_else(|e| e.into_inner());
                let missing: Vec<&str> =
                    missing_inputs(inst, &all).map(|u| self.plan.instances[u].id.as_str()).collect();
                if !missing.is_empty() {
                    return Err(format!("inputs not in the store: {}", missing.join(", ")).into());
                }
                owned_inputs(inst, &all)
            };
            let mut inputs: BTreeMap<String, Vec<&Manifest>> =
                owned.iter().map(|(k, v)| (k.clone(), v.iter().collect())).collect();
            let started = Instant::now();
            let force = opts.force.contains(&inst.stage);
            let owned_after_fetch;
            if let (Some(remote), false) = (self.remote, opts.no_compute) {
                let key = material(self.plan, inst, self.kinds, &inputs).key();
                if !force && self.store.cached(&key).is_none() {
                    match remote.lookup(&key) {
                        Ok(Some(m)) => {
                            self.progress.done(&inst.id, "on the remote", started.elapsed());
                            manifests.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(m);
                            outcomes.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(Outcome::Remote);
                            return Ok(());
                        }
                        Ok(None) => {}
                        Err(e) => self.progress.note(&format!("{}: remote: {e}; computing it here", inst.id)),
                    }
                }
                // It runs here (or is cached): its inputs' outputs must be in the store.
                if self.store.cached(&key).is_none() || force {
                    for &u in inst.inputs.values().flatten() {
                        self.materialize(u, &manifests, &outcomes)
                            .map_err(|e| format!("input {}: {e}", self.plan.instances[u].id))?;
                    }
                    owned_after_fetch = owned_inputs(inst, &manifests.lock().unwrap_or_else(|e| e.into_inner()));
                    inputs = owned_after_fetch.iter().map(|(k, v)| (k.clone(), v.iter().collect())).collect();
                }
            }
            if opts.no_compute {
                let key = material(self.plan, inst, self.kinds, &inputs).key();
                let m = self.store.cached(&key).ok_or_else(|| "not computed: not in the store".to_string())?;
                manifests.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(m);
                outcomes.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(Outcome::Cached);
                return Ok(());
            }
            let (m, outcome) = self.compute(inst, &inputs, force).inspect_err(|e| {
                self.progress.done(&inst.id, &format!("failed: {e}"), started.elapsed());
            })?;
            if outcome == Outcome::Cached {
                self.progress.done(&inst.id, "cached", started.elapsed());
            }
            manifests.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(m);
            outcomes.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(outcome);
            Ok(())
        };
        let mut states = exec.execute(&deps, &self.ranks(&deps), &work, self.cancel);
        if self.remote.is_some() {
            // What the run publishes comes down from the remote: the outputs of the instances
            // nothing in the plan reads (reports, final tables) and the data sets to register.
            let mut read = vec![false; n];
            for inst in &self.plan.instances {
                for &u in inst.inputs.values().flatten() {
                    read[u] = true;
                }
            }
            for i in 0..n {
                let remote_only = outcomes.lock().unwrap_or_else(|e| e.into_inner())[i] == Some(Outcome::Remote);
                let registers = self.registry.is_some()
                    && manifests.lock().unwrap_or_else(|e| e.into_inner())[i]
                        .as_ref()
                        .is_some_and(|m| !m.datasets.is_empty());
                if remote_only && (!read[i] || registers) {
                    if let Err(e) = self.materialize(i, &manifests, &outcomes) {
                        states[i] = TaskState::Failed(e);
                    }
                }
            }
        }
        let manifests = manifests.into_inner().unwrap_or_else(|e| e.into_inner());
        let outcomes = outcomes.into_inner().unwrap_or_else(|e| e.into_inner());
        let mut report = RunReport::default();
        for (i, (state, inst)) in states.into_iter().zip(&self.plan.instances).enumerate() {
            let outcome = match state {
                _ if !selected[i] => Outcome::NotSelected,
                TaskState::Done(()) => outcomes[i].clone().unwrap_or(Outcome::Cached),
                TaskState::Failed(e) if self.cancel.load(std::sync::atomic::Ordering::Relaxed) => {
                    let _ = e;
                    Outcome::Cancelled
                }
                TaskState::Failed(e) => Outcome::Failed(e),
                TaskState::Skipped => Outcome::Skipped,
                TaskState::Cancelled => Outcome::Cancelled,
            };
            report.instances.push(InstanceReport {
                id: inst.id.clone(),
                key: manifests[i].as_ref().map(|m| m.key.clone()),
                outcome,
            });
        }
        // Data sets, once their stage is in the store (cached ones too: registering the same
        // content again is a no-op).
        if let Some(reg) = self.registry {
            for (i, m) in manifests.iter().enumerate() {
                let Some(m) = m else { continue };
                // Not selected, or on the remote without its files here (a failed download).
                if !selected[i] || self.store.cached(&m.key).is_none() {
                    continue;
                }
                for d in &m.datasets {
                    let dm = DatasetManifest {
                        id: String::new(),
                        name: d.name.clone(),
                        version: 0,
                        format_version: DATASET_FORMAT,
                        files: d
                            .files
                            .iter()
                            .map(|f| DatasetFile {
                                name: f.clone(),
                                sha256: m.outputs[f].sha256.clone(),
                                size: m.outputs[f].size,
                            })
                            .collect(),
                        rows: d.rows,
                        episodes: d.episodes,
                        schema: d.schema.clone(),
                        producer: Producer {
                            stage_key: m.key.clone(),
                            instance: m.instance.clone(),
                            spec: self.plan.name.clone(),
                        },
                        info: d.info.clone(),
                        created_unix: now_unix(),
                    };
                    let (dm, new) = reg.register(dm)?;
                    report.datasets.push((dm.id, new));
                }
            }
            self.store.add_root(None, Some(reg.dir()))?;
        }
        if let Some(lock) = lock {
            let old = Lockfile::read_optional(lock).ok().flatten();
            let mut instances = Vec::new();
            for (i, inst) in self.plan.instances.iter().enumerate() {
                match &manifests[i] {
                    Some(m) => instances.push(LockedInstance {
                        id: inst.id.clone(),
                        key: m.key.clone(),
                        output_digest: m.output_digest.clone(),
                        outputs: m.outputs.clone(),
                        material: m.material.clone(),
                    }),
                    // Keep what an earlier run locked for instances this run did not reach.
                    None => {
                        if let Some(e) = old.as_ref().and_then(|o| o.get(&inst.id)) {
                            instances.push(e.clone());
                        }
                    }
                }
            }
            // The machine that made the lockfile's content: kept while its instances stay as
            // they were (a warm run, or another machine recomputing the same bytes), so that
            // reproducing a lockfile elsewhere rewrites the same file.
            let computed = report.instances.iter().any(|i| i.outcome == Outcome::Ran);
            let made_on = match old {
                Some(o) if o.made_on.is_some() && (!computed || o.instances == instances) => o.made_on,
                _ => self.kinds.environment().cloned(),
            };
            let lf = Lockfile {
                format: LOCK_FORMAT,
                spec: self.plan.name.clone(),
                profile: self.plan.profile.clone(),
                instances,
                made_on,
            };
            lf.write(lock)?;
            self.store.add_root(Some(lock), None)?;
        }
        let interrupted = report.instances.iter().filter(|i| i.outcome == Outcome::Cancelled).count();
        if interrupted > 0 {
            return Err(Error::Interrupted(interrupted));
        }
        Ok(report)
    }
}
