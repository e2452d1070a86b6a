//! `mmots status`, `outputs`, `numeric` and `verify`.

use super::*;

/// Every instance of `plan`: its key where its inputs are known, cached or not, and why it
/// would run (against `lock`), computed from the store alone.
fn status_lines(
    plan: &Plan,
    kinds: &mmots_pipeline::Kinds,
    store: &Store,
    lock: Option<&Lockfile>,
    force: &BTreeSet<String>,
) -> Vec<mmots_pipeline::StatusLine> {
    let progress = reporter(true);
    let runner =
        Runner { plan, kinds, store, registry: None, progress: progress.as_ref(), cancel: &CANCEL, remote: None };
    runner.status(lock, force)
}

/// `mmots status` (and `run --dry-run`).
pub fn status(a: &StatusArgs, force: &BTreeSet<String>) -> Result<()> {
    let mode = a.numeric.mode()?;
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, None)?;
    // Reading the status must not create a store.
    let store = Store::at(Store::resolve_root(a.places.store.as_deref()));
    let lock = Lockfile::read_optional(&Lockfile::path_for(&a.spec, a.profile.as_deref()))?;
    if let Some(note) = lock.as_ref().and_then(|l| other_machine(l, mode)) {
        say!("{note}");
    }
    let lines = status_lines(&plan, &kinds, &store, lock.as_ref(), force);
    if a.json {
        for (l, inst) in lines.iter().zip(&plan.instances) {
            let r = &inst.resources;
            let v = serde_json::json!({
                "id": l.id, "stage": inst.stage, "kind": inst.kind, "params": inst.params, "seed": inst.seed,
                "key": l.key, "cached": l.cached, "why": l.why,
                "inputs": inst.inputs.iter().map(|(k, v)| {
                    (k.clone(), v.iter().map(|&u| plan.instances[u].id.clone()).collect::<Vec<_>>())
                }).collect::<std::collections::BTreeMap<_, _>>(),
                "resources": {"cpus": r.cpus, "mem_mb": r.mem_mb, "time_min": r.time_min, "partition": r.partition,
                    "account": r.account, "gpus": r.gpus, "extra": r.extra},
            });
            say!("{v}");
        }
        return Ok(());
    }
    let jobs = slurm_states(&store, &plan);
    let mut would = 0;
    for l in &lines {
        let state = if l.cached {
            "cached".to_string()
        } else {
            would += 1;
            format!("would run: {}", l.why.join("; "))
        };
        let job = jobs
            .get(&l.id)
            .filter(|(_, active)| !l.cached || *active)
            .map(|(j, _)| format!("  [slurm job {j}]"))
            .unwrap_or_default();
        say!("{}  {:<40} {state}{job}", short(&l.key), l.id);
    }
    say!("{} instance(s): {} cached, {would} would run", lines.len(), lines.len() - would);
    Ok(())
}

/// Instance id -> "ID STATE" for the spec's Slurm jobs that the queue still knows (nothing
/// when there is no run record or no Slurm here).
pub(crate) fn slurm_states(store: &Store, plan: &Plan) -> std::collections::BTreeMap<String, (String, bool)> {
    use mmots_pipeline::slurm::{self, Scheduler};
    let run = slurm::run_name(&plan.name, plan.profile.as_deref(), store.root());
    let Ok(Some(record)) = slurm::read_record(store, &run) else { return Default::default() };
    let ids: Vec<String> = record.jobs.values().map(|j| j.job.clone()).collect();
    let Ok(states) = slurm::Sbatch.states(&ids) else { return Default::default() };
    let by_id: std::collections::BTreeMap<String, slurm::JobInfo> =
        states.into_iter().map(|j| (j.id.clone(), j)).collect();
    record
        .jobs
        .into_iter()
        .filter_map(|(inst, j)| {
            let info = by_id.get(&j.job)?;
            let why = if info.reason.is_empty() || info.reason == "None" {
                String::new()
            } else {
                format!(" ({})", info.reason)
            };
            Some((inst, (format!("{} {}{why}", j.job, info.state), slurm::is_active(&info.state))))
        })
        .collect()
}

/// A note when the lockfile's artifacts were computed on another processor than this one.
pub(crate) fn other_machine(lock: &Lockfile, mode: Mode) -> Option<String> {
    let made: numeric::Environment = serde_json::from_value(lock.made_on.clone()?).ok()?;
    let (cpu, isa) = (numeric::cpu_model(), numeric::isa());
    if made.cpu == cpu && made.isa == isa {
        return None;
    }
    let consequence = match mode {
        Mode::Reproducible => {
            "instances computed in the reproducible mode should give the locked bytes here (`mmots verify` checks)"
        }
        Mode::Fast => "in the fast mode this machine computes other bytes: its libtorch stages have keys of their own",
    };
    Some(format!(
        "note: the lockfile was made on another machine: {} ({}, MKL auto branch {}, numeric mode {}); this one is {cpu} ({isa}); {consequence}",
        made.cpu,
        made.isa,
        made.mkl_auto_branch.as_deref().unwrap_or("unknown"),
        made.mode,
    ))
}

/// `mmots numeric`: the environment read back from the libraries.
pub fn numeric(a: &NumericArg) -> Result<()> {
    let mode = a.mode()?;
    let (env, key) = worker_numeric(mode)?;
    let out = serde_json::json!({"environment": env, "key": key});
    say!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// `mmots verify`: recompute instances into a scratch store and compare with the lockfile.
pub fn verify(a: &VerifyArgs) -> Result<()> {
    let mode = a.numeric.mode()?;
    if a.keys {
        return verify_keys(a, mode);
    }
    let env = worker_numeric(mode)?.0;
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, Some(&env))?;
    let lock_path = Lockfile::path_for(&a.spec, a.profile.as_deref());
    let lock = Lockfile::read(&lock_path)
        .with_context(|| format!("no lockfile to verify against: run `mmots run {}` first", a.spec.display()))?;
    let locked: Vec<bool> = plan.instances.iter().map(|i| lock.get(&i.id).is_some()).collect();
    let selected: Vec<bool> = if let Some(id) = &a.only {
        if !plan.instances.iter().any(|i| &i.id == id) {
            bail!("--only {id}: no such instance in {} (see `mmots status`)", a.spec.display());
        }
        plan.instances.iter().map(|i| &i.id == id).collect()
    } else if let Some(n) = a.sample {
        // A draw that depends only on the seed and the locked keys.
        let mut order: Vec<(String, usize)> = plan
            .instances
            .iter()
            .enumerate()
            .filter(|(i, _)| locked[*i])
            .map(|(i, inst)| {
                let key = &lock.get(&inst.id).expect("locked").key;
                (mmots_pipeline::key::sha256_hex(format!("{}:{key}", a.sample_seed).as_bytes()), i)
            })
            .collect();
        order.sort();
        let mut s = vec![false; plan.instances.len()];
        for (_, i) in order.into_iter().take(n as usize) {
            s[i] = true;
        }
        s
    } else {
        locked.clone()
    };
    let store = a.places.store()?;
    let scratch_dir = store.root().join("tmp").join(format!("verify.{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch_dir);
    let scratch = Store::open(&scratch_dir)?;
    let progress = reporter(a.quiet);
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::SeqCst));
    let jobs = jobs(a.jobs);
    let runner = Runner {
        plan: &plan,
        kinds: &kinds,
        store: &store,
        registry: None,
        progress: progress.as_ref(),
        cancel: &CANCEL,
        remote: None,
    };
    let started = std::time::Instant::now();
    let result = runner.verify(&lock, &selected, &scratch, &LocalExecutor { jobs });
    let _ = std::fs::remove_dir_all(&scratch_dir);
    let lines = result?;
    let mut bad = Vec::new();
    for l in &lines {
        let what = match &l.verdict {
            Verdict::Same => "same".to_string(),
            Verdict::Diverged(files) => format!("DIVERGED: {}", files.join("; ")),
            Verdict::KeyChanged(why, files) if files.is_empty() => {
                format!("KEY CHANGED, the same bytes: {}", why.join("; "))
            }
            Verdict::KeyChanged(why, files) => {
                format!("KEY CHANGED: {}; DIVERGED: {}", why.join("; "), files.join("; "))
            }
            Verdict::InputDiverged(u) => format!("not compared: its input {u} diverged"),
            Verdict::Failed(e) => format!("FAILED: {e}"),
        };
        if l.verdict != Verdict::Same {
            bad.push(l.id.as_str());
        }
        let why = if l.selected { "" } else { " (an input, recomputed)" };
        say!("{:<40} {what}{why}", l.id);
    }
    say!(
        "{} instance(s) recomputed ({} asked for) in {:.2} s (numeric mode {mode}): {} same, {} not; lockfile {}",
        lines.len(),
        lines.iter().filter(|l| l.selected).count(),
        started.elapsed().as_secs_f64(),
        lines.len() - bad.len(),
        bad.len(),
        lock_path.display()
    );
    if let Some(first) = bad.first() {
        bail!("{} instance(s) do not reproduce the lockfile; the first: {first}", bad.len());
    }
    Ok(())
}

/// `mmots verify --keys`: every key recomputed from the lockfile alone, against the locked one.
fn verify_keys(a: &VerifyArgs, mode: Mode) -> Result<()> {
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, None)?;
    let lock_path = Lockfile::path_for(&a.spec, a.profile.as_deref());
    let lock = Lockfile::read(&lock_path)
        .with_context(|| format!("no lockfile to verify against: run `mmots run {}` first", a.spec.display()))?;
    let store = Store::at(Store::resolve_root(a.places.store.as_deref()));
    let progress = reporter(true);
    let runner = Runner {
        plan: &plan,
        kinds: &kinds,
        store: &store,
        registry: None,
        progress: progress.as_ref(),
        cancel: &CANCEL,
        remote: None,
    };
    let lines = runner.verify_keys(&lock);
    let mut bad = Vec::new();
    for (id, v) in &lines {
        let what = match v {
            mmots_pipeline::KeyVerdict::Same => "same key".to_string(),
            mmots_pipeline::KeyVerdict::Changed(why) if why.is_empty() => {
                "KEY CHANGED: the same material, encoded otherwise".to_string()
            }
            mmots_pipeline::KeyVerdict::Changed(why) => format!("KEY CHANGED: {}", why.join("; ")),
            mmots_pipeline::KeyVerdict::NotLocked(u) if u == id => "NOT LOCKED: not in the lockfile".to_string(),
            mmots_pipeline::KeyVerdict::NotLocked(u) => format!("NOT LOCKED: its input {u} is not in the lockfile"),
        };
        if *v != mmots_pipeline::KeyVerdict::Same {
            bad.push(id.as_str());
        }
        say!("{id:<40} {what}");
    }
    say!(
        "{} key(s) recomputed from the lockfile (numeric mode {mode}): {} the same, {} not; lockfile {}",
        lines.len(),
        lines.len() - bad.len(),
        bad.len(),
        lock_path.display()
    );
    if let Some(first) = bad.first() {
        bail!("{} key(s) are not the locked ones; the first: {first}", bad.len());
    }
    Ok(())
}

/// `mmots outputs`: every locked instance's files and where they are in the store. A file the
/// spec would not give now is marked at the end of its line: its instance's key moved (an edit,
/// or a run that failed after the lockfile was written), its instance left the spec, or its
/// blob is not in the store; the columns before the mark stay as they are.
pub fn outputs(a: &StatusArgs) -> Result<()> {
    let lock_path = Lockfile::path_for(&a.spec, a.profile.as_deref());
    let lock = Lockfile::read(&lock_path)
        .with_context(|| format!("no lockfile yet: run `mmots run {}` first", a.spec.display()))?;
    let mode = a.numeric.mode()?;
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, None)?;
    let root = Store::resolve_root(a.places.store.as_deref());
    let now = status_lines(&plan, &kinds, &Store::at(root.clone()), Some(&lock), &BTreeSet::new());
    let now: std::collections::HashMap<&str, &mmots_pipeline::StatusLine> =
        now.iter().map(|l| (l.id.as_str(), l)).collect();
    let mut marked = BTreeSet::new();
    for i in &lock.instances {
        let current = match now.get(i.id.as_str()) {
            None => Some("  [not in the spec now]"),
            Some(l) if l.key.as_deref() != Some(i.key.as_str()) => Some("  [stale: the spec gives another key now]"),
            Some(_) => None,
        };
        for (name, f) in &i.outputs {
            let p = root.join("blobs").join(&f.sha256[..2]).join(&f.sha256);
            let mark = current.or_else(|| (!p.is_file()).then_some("  [not in the store]")).unwrap_or_default();
            if !mark.is_empty() {
                marked.insert(i.id.as_str());
            }
            say!("{:<40} {:<16} {:>10}  {}{mark}", i.id, name, f.size, p.display());
        }
    }
    if !marked.is_empty() {
        eprintln!(
            "mmots: {} of {} locked instance(s) are not what {} gives now (marked); `mmots status {}` says why",
            marked.len(),
            lock.instances.len(),
            a.spec.display(),
            a.spec.display()
        );
    }
    Ok(())
}
