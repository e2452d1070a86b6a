//! Running a plan: every instance's key from its inputs' content digests, the action cache
//! looked up before anything runs, a per-key lock around each computation, outputs ingested
//! into the store and the manifest published last, data sets registered, the lockfile written.
//! `status` answers, without running anything, what is cached and why the rest would run.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::executor::{Executor, TaskState};
use crate::key::{KeyMaterial, KEY_FORMAT};
use crate::lockfile::{LockedInstance, Lockfile, LOCK_FORMAT};
use crate::plan::{Instance, Plan};
use crate::progress::Progress;
use crate::registry::{now_unix, DatasetFile, DatasetManifest, Producer, Registry, DATASET_FORMAT};
use crate::stage::{InputArtifact, Kinds, StageContext, StageError};
use crate::store::{Manifest, Store};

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

/// The key material of `inst` given its inputs' manifests.
pub fn material(plan: &Plan, inst: &Instance, kinds: &Kinds, inputs: &BTreeMap<String, Vec<&Manifest>>) -> KeyMaterial {
    let kind = kinds.get(&inst.kind).expect("planned kinds exist");
    let input_ids = kind.reads_input_ids().then(|| {
        inst.inputs
            .iter()
            .map(|(k, v)| (k.clone(), v.iter().map(|&i| plan.instances[i].id.clone()).collect()))
            .collect()
    });
    KeyMaterial {
        format: KEY_FORMAT,
        kind: inst.kind.clone(),
        kind_version: kind.version(),
        code: kinds.code_identity().to_string(),
        params: inst.params.clone(),
        seed: inst.seed,
        scenario: inst.scenario.clone(),
        inputs: inputs.iter().map(|(k, v)| (k.clone(), v.iter().map(|m| m.output_digest.clone()).collect())).collect(),
        input_ids,
        numeric: kind.numeric(&inst.params).then(|| kinds.numeric_identity().cloned()).flatten(),
    }
}

/// The key of instance `i` when the manifest of every input is in `stored` (indexed like the
/// plan's instances).
pub fn key_if_stored(plan: &Plan, kinds: &Kinds, i: usize, stored: &[Option<Manifest>]) -> Option<String> {
    let inst = &plan.instances[i];
    Some(material(plan, inst, kinds, &inputs_of(inst, stored)?).key())
}

/// The manifests of `inst`'s inputs by input name, when all of them are in `manifests`.
fn inputs_of<'m>(inst: &Instance, manifests: &'m [Option<Manifest>]) -> Option<BTreeMap<String, Vec<&'m Manifest>>> {
    let mut out = BTreeMap::new();
    for (name, ups) in &inst.inputs {
        let ms: Option<Vec<&Manifest>> = ups.iter().map(|&u| manifests[u].as_ref()).collect();
        out.insert(name.clone(), ms?);
    }
    Some(out)
}

/// The manifests of the plan's instances that `store` holds, found by walking the plan (the
/// instances below a missing one stay `None`).
pub fn stored_manifests(plan: &Plan, kinds: &Kinds, store: &Store) -> Vec<Option<Manifest>> {
    let Ok(ms) = manifests_by(plan, kinds, |k| Ok::<_, std::convert::Infallible>(store.cached(k)));
    ms
}

/// The manifests of the plan's instances that `find` gives by key, found by walking the plan
/// (the instances below a missing one stay `None`); the first error of `find` is returned.
pub fn manifests_by<E>(
    plan: &Plan,
    kinds: &Kinds,
    mut find: impl FnMut(&str) -> std::result::Result<Option<Manifest>, E>,
) -> std::result::Result<Vec<Option<Manifest>>, E> {
    let mut ms: Vec<Option<Manifest>> = vec![None; plan.instances.len()];
    for i in 0..plan.instances.len() {
        ms[i] = match key_if_stored(plan, kinds, i, &ms) {
            Some(k) => find(&k)?,
            None => None,
        };
    }
    Ok(ms)
}

/// The planned key of every instance: its key material with each input's content digest
/// replaced by that input's planned key. It depends only on the plan and the code (not on
/// what the store holds), so it names a computation before its inputs exist: a cluster job is
/// submitted under it and checks it before running, and two submitters of the same plan find
/// each other's queued jobs by it.
pub fn planned_keys(plan: &Plan, kinds: &Kinds) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(plan.instances.len());
    for inst in &plan.instances {
        let mut mat = material(plan, inst, kinds, &BTreeMap::new());
        mat.inputs = inst
            .inputs
            .iter()
            .map(|(k, v)| (k.clone(), v.iter().map(|&u| format!("planned:{}", out[u])).collect()))
            .collect();
        out.push(mat.key());
    }
    out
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
    /// Compute one instance (or find it cached) given its inputs' manifests.
    fn compute(
        &self,
        inst: &Instance,
        inputs: &BTreeMap<String, Vec<&Manifest>>,
        force: bool,
    ) -> std::result::Result<(Manifest, Outcome), StageError> {
        let mat = material(self.plan, inst, self.kinds, inputs);
        let key = mat.key();
        if !force {
            if let Some(m) = self.store.cached(&key) {
                return Ok((m, Outcome::Cached));
            }
        }
        let started = Instant::now();
        let _lock = self.store.lock(&key).map_err(|e| e.to_string())?;
        if !force {
            // Another run may have computed it while we waited for the lock.
            if let Some(m) = self.store.cached(&key) {
                return Ok((m, Outcome::Cached));
            }
        }
        self.store.clean_scratch(&key);
        let kind = self.kinds.get(&inst.kind).expect("planned kinds exist");
        let scratch = self.store.scratch(&key).map_err(|e| e.to_string())?;
        let stage_inputs = inputs
            .iter()
            .map(|(name, ms)| {
                // The planned instance ids: two instances with the same key share one manifest,
                // whose own `instance` names whichever computed it first.
                let ids = inst.inputs.get(name).map(|v| v.as_slice()).unwrap_or(&[]);
                let arts = ms
                    .iter()
                    .enumerate()
                    .map(|(k, m)| InputArtifact {
                        instance: ids.get(k).map_or_else(|| m.instance.clone(), |&i| self.plan.instances[i].id.clone()),
                        stage: ids.get(k).map_or_else(String::new, |&i| self.plan.instances[i].stage.clone()),
                        axes: ids.get(k).map_or_else(Vec::new, |&i| self.plan.instances[i].axes()),
                        key: m.key.clone(),
                        datasets: m.datasets.iter().map(|d| d.name.clone()).collect(),
                        files: m.outputs.iter().map(|(f, e)| (f.clone(), self.store.blob_path(&e.sha256))).collect(),
                    })
                    .collect();
                (name.clone(), arts)
            })
            .collect();
        let sp = self.progress.start(&inst.id, kind.work_units(&inst.params));
        let checkpoint = self.store.checkpoint_dir(&key);
        let ctx = StageContext {
            instance: &inst.id,
            params: &inst.params,
            seed: inst.seed,
            scenario: &inst.scenario,
            inputs: stage_inputs,
            out_dir: &scratch,
            progress: sp.as_ref(),
            cancel: self.cancel,
            checkpoint: &checkpoint,
        };
        let result = match self.kinds.worker().filter(|_| kind.isolated(&inst.params)) {
            Some(w) => {
                let req = crate::worker::Request {
                    kind: inst.kind.clone(),
                    instance: inst.id.clone(),
                    params: inst.params.clone(),
                    seed: inst.seed,
                    scenario: inst.scenario.clone(),
                    inputs: ctx.inputs.clone(),
                    out_dir: scratch.clone(),
                    checkpoint: checkpoint.clone(),
                };
                w.run(&req, sp.as_ref(), self.cancel)
            }
            None => kind.run(&ctx),
        };
        drop(sp);
        let out = match result {
            Ok(o) => o,
            Err(e) => {
                let _ = std::fs::remove_dir_all(&scratch);
                return Err(e);
            }
        };
        let mut outputs = BTreeMap::new();
        let entries: Vec<_> = std::fs::read_dir(&scratch)
            .map_err(|e| format!("{}: {e}", scratch.display()))?
            .flatten()
            .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
            .collect();
        let refuse = |e: String| {
            let _ = std::fs::remove_dir_all(&scratch);
            format!("{} ({}) {e}", inst.id, inst.kind)
        };
        crate::stage::check_outputs(kind.outputs(), entries.iter().map(|(n, _)| n.as_str())).map_err(refuse)?;
        for (name, path) in entries {
            if !path.is_file() {
                return Err(format!("wrote '{name}', which is not a plain file").into());
            }
            outputs.insert(name, self.store.ingest(&path).map_err(|e| e.to_string())?);
        }
        for d in &out.datasets {
            if let Some(f) = d.files.iter().find(|f| !outputs.contains_key(*f)) {
                return Err(format!("data set {} names file '{f}', which the stage did not write", d.name).into());
            }
        }
        let env = self.kinds.environment().cloned();
        let m = self.store.publish(&key, &inst.id, outputs, out.datasets, mat, env).map_err(|e| e.to_string())?;
        let _ = std::fs::remove_dir_all(&scratch);
        let _ = std::fs::remove_dir_all(&checkpoint);
        self.progress.done(&inst.id, "ran", started.elapsed());
        Ok((m, Outcome::Ran))
    }

    /// Make the outputs of instance `u`, whose manifest is resolved in `manifests`, present
    /// in the store: already there, downloaded from the remote (verified), or, when the
    /// download fails, computed here from its own inputs (materialised the same way).
    fn materialize(
        &self,
        u: usize,
        manifests: &Mutex<Vec<Option<Manifest>>>,
        outcomes: &Mutex<Vec<Option<Outcome>>>,
    ) -> std::result::Result<(), StageError> {
        let inst = &self.plan.instances[u];
        let m = manifests.lock().unwrap_or_else(|e| e.into_inner())[u].clone().ok_or("not resolved")?;
        if self.store.cached(&m.key).is_some() {
            return Ok(());
        }
        let remote = self.remote.ok_or("not in the store")?;
        {
            let started = Instant::now();
            let _lock = self.store.lock(&m.key).map_err(|e| e.to_string())?;
            if self.store.cached(&m.key).is_some() {
                return Ok(());
            }
            match remote.fetch(&m, self.store) {
                Ok(()) => {
                    // Counted once already, as found on the remote.
                    self.progress.note(&format!(
                        "{} fetched from the remote ({:.2} s)",
                        inst.id,
                        started.elapsed().as_secs_f64()
                    ));
                    let mut o = outcomes.lock().unwrap_or_else(|e| e.into_inner());
                    if o[u] == Some(Outcome::Remote) {
                        o[u] = Some(Outcome::Fetched);
                    }
                    return Ok(());
                }
                Err(e) => self.progress.note(&format!("{}: {e}; computing it here", inst.id)),
            }
        }
        for &w in inst.inputs.values().flatten() {
            self.materialize(w, manifests, outcomes)
                .map_err(|e| format!("input {}: {e}", self.plan.instances[w].id))?;
        }
        let owned: BTreeMap<String, Vec<Manifest>> = {
            let all = manifests.lock().unwrap_or_else(|e| e.into_inner());
            inst.inputs
                .iter()
                .map(|(name, ups)| (name.clone(), ups.iter().map(|&w| all[w].clone().expect("materialised")).collect()))
                .collect()
        };
        let inputs: BTreeMap<String, Vec<&Manifest>> =
            owned.iter().map(|(k, v)| (k.clone(), v.iter().collect())).collect();
        let (m, outcome) = self.compute(inst, &inputs, false)?;
        manifests.lock().unwrap_or_else(|e| e.into_inner())[u] = Some(m);
        outcomes.lock().unwrap_or_else(|e| e.into_inner())[u] = Some(outcome);
        Ok(())
    }

    /// Manifests of the instances that are in the store, found by walking the plan (the
    /// instances below a missing one stay `None`).
    pub fn cached_manifests(&self) -> Vec<Option<Manifest>> {
        stored_manifests(self.plan, self.kinds, self.store)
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
        let deps: Vec<Vec<usize>> = self
            .plan
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                if selected[i] && opts.only.is_none() {
                    inst.inputs.values().flatten().copied().collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        self.progress.begin(selected.iter().filter(|s| **s).count());
        let work = |i: usize| -> std::result::Result<(), StageError> {
            if !selected[i] {
                return Ok(());
            }
            let inst = &self.plan.instances[i];
            // Clone only this instance's inputs, under the lock.
            let owned: BTreeMap<String, Vec<Manifest>> = {
                let all = manifests.lock().unwrap_or_else(|e| e.into_inner());
                let missing: Vec<&str> = inst
                    .inputs
                    .values()
                    .flatten()
                    .filter(|&&u| all[u].is_none())
                    .map(|&u| self.plan.instances[u].id.as_str())
                    .collect();
                if !missing.is_empty() {
                    return Err(format!("inputs not in the store: {}", missing.join(", ")).into());
                }
                inst.inputs
                    .iter()
                    .map(|(name, ups)| {
                        (name.clone(), ups.iter().map(|&u| all[u].clone().expect("checked above")).collect())
                    })
                    .collect()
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
                    let all = manifests.lock().unwrap_or_else(|e| e.into_inner());
                    owned_after_fetch = inst
                        .inputs
                        .iter()
                        .map(|(name, ups)| {
                            (name.clone(), ups.iter().map(|&u| all[u].clone().expect("materialised")).collect())
                        })
                        .collect::<BTreeMap<String, Vec<Manifest>>>();
                    drop(all);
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
        let mut states = exec.execute(&deps, &work, self.cancel);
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

    /// What each instance would do now: cached, or why it would run.
    pub fn status(&self, lock: Option<&Lockfile>, force: &BTreeSet<String>) -> Vec<StatusLine> {
        let ms = self.cached_manifests();
        let mut out = Vec::new();
        for (i, inst) in self.plan.instances.iter().enumerate() {
            let Some(inputs) = inputs_of(inst, &ms) else {
                let waits: Vec<String> = inst
                    .inputs
                    .values()
                    .flatten()
                    .filter(|&&u| ms[u].is_none())
                    .map(|&u| self.plan.instances[u].id.clone())
                    .collect();
                out.push(StatusLine {
                    id: inst.id.clone(),
                    key: None,
                    cached: false,
                    why: vec![format!("after {}", waits.join(", "))],
                });
                continue;
            };
            let mat = material(self.plan, inst, self.kinds, &inputs);
            let key = mat.key();
            let cached = ms[i].is_some() && !force.contains(&inst.stage);
            let why = if cached {
                Vec::new()
            } else if force.contains(&inst.stage) && ms[i].is_some() {
                vec!["forced".into()]
            } else {
                match lock.and_then(|l| l.get(&inst.id)) {
                    None => vec!["new: not in the lockfile".into()],
                    Some(old) if old.key == key => vec!["not in the store (removed or quarantined)".into()],
                    Some(old) => mat.diff(&old.material),
                }
            };
            out.push(StatusLine { id: inst.id.clone(), key: Some(key), cached, why });
        }
        out
    }
}

/// One line of `mmots status`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusLine {
    /// Instance id.
    pub id: String,
    /// Key, when its inputs are known.
    pub key: Option<String>,
    /// In the store.
    pub cached: bool,
    /// Why it would run (empty when cached).
    pub why: Vec<String>,
}

/// What `verify` found for one instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Recomputed with the locked key and the locked output digest.
    Same,
    /// Recomputed with the locked key but other bytes: the files that differ, each as
    /// `name: locked sha -> recomputed sha` (`missing` where one side has no such file).
    Diverged(Vec<String>),
    /// Its key is not the locked one (code, params, numeric environment changed): what changed.
    KeyChanged(Vec<String>),
    /// An input it had to recompute did not match the lockfile, so it could not be compared.
    InputDiverged(String),
    /// It failed.
    Failed(StageError),
}

/// One instance `verify` recomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyLine {
    /// Instance id.
    pub id: String,
    /// Whether it was asked for (the rest were recomputed because an asked-for instance needed
    /// them and the store did not have them).
    pub selected: bool,
    /// What was found.
    pub verdict: Verdict,
}

impl Runner<'_> {
    /// Recompute the `selected` instances of the plan from their inputs as the lockfile has
    /// them, into the store `scratch`, and compare every output digest with `lock`'s. An input
    /// whose locked artifact is in this runner's store is read from there; one that is not is
    /// recomputed first (and compared too). Nothing is written to this runner's store. Lines
    /// come in plan order, so the first divergence comes first.
    pub fn verify(
        &self,
        lock: &Lockfile,
        selected: &[bool],
        scratch: &Store,
        exec: &impl Executor,
    ) -> Result<Vec<VerifyLine>> {
        let n = self.plan.instances.len();
        let locked: Vec<Option<&LockedInstance>> = self.plan.instances.iter().map(|i| lock.get(&i.id)).collect();
        let stored: Vec<Option<Manifest>> = locked.iter().map(|l| l.and_then(|l| self.store.cached(&l.key))).collect();
        // What must be recomputed: the selection, and every input of something recomputed
        // whose locked artifact is not in the store.
        let mut need = selected.to_vec();
        for i in (0..n).rev() {
            if need[i] {
                for &u in self.plan.instances[i].inputs.values().flatten() {
                    if stored[u].is_none() {
                        need[u] = true;
                    }
                }
            }
        }
        for (i, inst) in self.plan.instances.iter().enumerate() {
            if need[i] && locked[i].is_none() {
                return Err(Error::Stage {
                    instance: inst.id.clone(),
                    message: "not in the lockfile: nothing to verify against (run the spec first)".into(),
                });
            }
        }
        let inner = Runner {
            plan: self.plan,
            kinds: self.kinds,
            store: scratch,
            registry: None,
            progress: self.progress,
            cancel: self.cancel,
            remote: None,
        };
        let results: Mutex<Vec<Option<(Manifest, Verdict)>>> = Mutex::new(vec![None; n]);
        let deps: Vec<Vec<usize>> = self
            .plan
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                if need[i] {
                    inst.inputs.values().flatten().copied().filter(|&u| stored[u].is_none()).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        self.progress.begin(need.iter().filter(|x| **x).count());
        let work = |i: usize| -> std::result::Result<(), StageError> {
            if !need[i] {
                return Ok(());
            }
            let inst = &self.plan.instances[i];
            let want = locked[i].expect("checked above");
            let mut owned: BTreeMap<String, Vec<Manifest>> = BTreeMap::new();
            let mut tainted = None;
            for (name, ups) in &inst.inputs {
                let mut ms = Vec::new();
                for &u in ups {
                    let m = match &stored[u] {
                        Some(m) => {
                            scratch.link_from(self.store, m).map_err(|e| e.to_string())?;
                            m.clone()
                        }
                        None => {
                            let all = results.lock().unwrap_or_else(|e| e.into_inner());
                            let (m, v) = all[u].clone().ok_or("an input was not recomputed")?;
                            if v != Verdict::Same && tainted.is_none() {
                                tainted = Some(self.plan.instances[u].id.clone());
                            }
                            m
                        }
                    };
                    ms.push(m);
                }
                owned.insert(name.clone(), ms);
            }
            let inputs: BTreeMap<String, Vec<&Manifest>> =
                owned.iter().map(|(k, v)| (k.clone(), v.iter().collect())).collect();
            let (m, _) = inner.compute(inst, &inputs, true)?;
            let verdict = if let Some(u) = tainted {
                Verdict::InputDiverged(u)
            } else if m.key != want.key {
                Verdict::KeyChanged(m.material.diff(&want.material))
            } else if m.output_digest == want.output_digest && m.outputs == want.outputs {
                Verdict::Same
            } else {
                let names: BTreeSet<&String> = m.outputs.keys().chain(want.outputs.keys()).collect();
                let sha = |e: Option<&crate::store::FileEntry>| {
                    e.map_or_else(|| "missing".to_string(), |e| e.sha256[..12].to_string())
                };
                let mut files: Vec<String> = names
                    .into_iter()
                    .filter(|f| m.outputs.get(*f) != want.outputs.get(*f))
                    .map(|f| format!("{f}: {} -> {}", sha(want.outputs.get(f)), sha(m.outputs.get(f))))
                    .collect();
                if files.is_empty() {
                    // The files match their entries; the locked digest of them does not.
                    files.push(format!("output digest: {} -> {}", &want.output_digest[..12], &m.output_digest[..12]));
                }
                Verdict::Diverged(files)
            };
            results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some((m, verdict));
            Ok(())
        };
        let states = exec.execute(&deps, &work, self.cancel);
        let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
        let mut out = Vec::new();
        for (i, (state, inst)) in states.into_iter().zip(&self.plan.instances).enumerate() {
            if !need[i] {
                continue;
            }
            let verdict = match (&results[i], state) {
                (Some((_, v)), _) => v.clone(),
                (None, TaskState::Failed(e)) => Verdict::Failed(e),
                (None, TaskState::Skipped) => Verdict::Failed("an input failed".into()),
                (None, _) => Verdict::Failed("interrupted".into()),
            };
            out.push(VerifyLine { id: inst.id.clone(), selected: selected[i], verdict });
        }
        if self.cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Interrupted(out.iter().filter(|l| matches!(l.verdict, Verdict::Failed(_))).count()));
        }
        Ok(out)
    }
}
