//! Recomputing instances from their locked inputs and comparing their digests.

use super::*;

/// What `verify` found for one instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Recomputed with the locked key and the locked output digest.
    Same,
    /// Recomputed with the locked key but other bytes: the files that differ, each as
    /// `name: locked sha -> recomputed sha` (`missing` where one side has no such file).
    Diverged(Vec<String>),
    /// Its key is not the locked one (code, params, numeric environment changed): what changed,
    /// and the files whose bytes differ from the locked ones as for [`Verdict::Diverged`]
    /// (empty: the same bytes under a new key, as when only the key's encoding or a code
    /// identity moved).
    KeyChanged(Vec<String>, Vec<String>),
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

impl Verdict {
    /// Whether the recomputed bytes are the locked ones (under the locked key or another).
    pub fn same_bytes(&self) -> bool {
        matches!(self, Verdict::Same) || matches!(self, Verdict::KeyChanged(_, f) if f.is_empty())
    }
}

/// The files of `m` whose bytes are not `want`'s, each as `name: locked sha -> recomputed
/// sha` (`missing` where one side has no such file); empty when they are all the same.
fn differing(m: &Manifest, want: &LockedInstance) -> Vec<String> {
    if m.output_digest == want.output_digest && m.outputs == want.outputs {
        return Vec::new();
    }
    let names: BTreeSet<&String> = m.outputs.keys().chain(want.outputs.keys()).collect();
    let sha =
        |e: Option<&crate::store::FileEntry>| e.map_or_else(|| "missing".to_string(), |e| e.sha256[..12].to_string());
    let mut files: Vec<String> = names
        .into_iter()
        .filter(|f| m.outputs.get(*f) != want.outputs.get(*f))
        .map(|f| format!("{f}: {} -> {}", sha(want.outputs.get(f)), sha(m.outputs.get(f))))
        .collect();
    if files.is_empty() {
        // The files match their entries; the locked digest of them does not.
        files.push(format!("output digest: {} -> {}", &want.output_digest[..12], &m.output_digest[..12]));
    }
    files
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
        let deps = dependencies(self.plan, |i| need[i], |u| stored[u].is_none());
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
                            if !v.same_bytes() && tainted.is_none() {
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
            let files = differing(&m, want);
            let verdict = if let Some(u) = tainted {
                Verdict::InputDiverged(u)
            } else if m.key != want.key {
                Verdict::KeyChanged(m.material.diff(&want.material), files)
            } else if files.is_empty() {
                Verdict::Same
            } else {
                Verdict::Diverged(files)
            };
            results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some((m, verdict));
            Ok(())
        };
        let states = exec.execute(&deps, &self.ranks(&deps), &work, self.cancel);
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

/// What `verify --keys` found for one instance: its key recomputed from the lockfile alone.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyVerdict {
    /// The key the code gives now, from the locked output digests of its inputs, is the locked
    /// one.
    Same,
    /// Another key: what changed in its material (empty: only its encoding, e.g. a field
    /// written as `null` that was left out before).
    Changed(Vec<String>),
    /// An input is not in the lockfile, so its key cannot be computed from it.
    NotLocked(String),
}

impl Runner<'_> {
    /// Every instance's key as the code gives it now from its inputs' locked output digests,
    /// against the locked key: whether a change of the code moved a key, with nothing computed
    /// and no store read. An instance of the plan that the lockfile lacks is
    /// [`KeyVerdict::NotLocked`], naming itself.
    pub fn verify_keys(&self, lock: &Lockfile) -> Vec<(String, KeyVerdict)> {
        let locked: Vec<Option<&LockedInstance>> = self.plan.instances.iter().map(|i| lock.get(&i.id)).collect();
        // The manifests an input's digest comes from, as the lockfile has them.
        let manifests: Vec<Option<Manifest>> = locked
            .iter()
            .zip(&self.plan.instances)
            .map(|(l, inst)| {
                l.map(|l| Manifest {
                    format: crate::store::MANIFEST_FORMAT,
                    key: l.key.clone(),
                    instance: inst.id.clone(),
                    outputs: l.outputs.clone(),
                    output_digest: l.output_digest.clone(),
                    datasets: Vec::new(),
                    material: l.material.clone(),
                    environment: None,
                })
            })
            .collect();
        let mut out = Vec::with_capacity(locked.len());
        for (i, inst) in self.plan.instances.iter().enumerate() {
            let verdict = match (locked[i], inputs_of(inst, &manifests)) {
                (None, _) => KeyVerdict::NotLocked(inst.id.clone()),
                (Some(_), None) => {
                    let u = missing_inputs(inst, &manifests).next().expect("an input is missing");
                    KeyVerdict::NotLocked(self.plan.instances[u].id.clone())
                }
                (Some(want), Some(inputs)) => {
                    let mat = material(self.plan, inst, self.kinds, &inputs);
                    if mat.key() == want.key {
                        KeyVerdict::Same
                    } else {
                        KeyVerdict::Changed(mat.diff(&want.material))
                    }
                }
            };
            out.push((inst.id.clone(), verdict));
        }
        out
    }
}
