//! Computing one instance into the store, or fetching it from a remote cache.

use super::*;

impl Runner<'_> {
    /// Compute one instance (or find it cached) given its inputs' manifests.
    pub(super) fn compute(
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
    pub(super) fn materialize(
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
}
