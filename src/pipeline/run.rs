//! `mmots run` (here, as one Slurm job, or through Slurm), `mmots cancel`, and publishing what the kinds ask for.

use super::*;

pub(crate) static CANCEL: AtomicBool = AtomicBool::new(false);

pub(crate) fn load(
    spec: &Path,
    profile: Option<&str>,
    mode: Mode,
    environment: Option<&numeric::Environment>,
) -> Result<(Plan, mmots_pipeline::Kinds)> {
    let kinds = all_kinds(mode, environment)?;
    let file = SpecFile::read(spec)?;
    let plan = plan(&file, profile, &kinds)?;
    Ok((plan, kinds))
}

/// Instances at once: `--jobs`, else the number of cores.
pub(crate) fn jobs(flag: Option<u16>) -> usize {
    flag.map(usize::from).unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1))
}

pub(crate) fn short(key: &Option<String>) -> String {
    key.as_deref().map(|k| k[..12].to_string()).unwrap_or_else(|| "-".repeat(12))
}

/// One spec of a run, loaded and planned.
pub(crate) struct Loaded {
    path: PathBuf,
    file: SpecFile,
    plan: Plan,
    kinds: mmots_pipeline::Kinds,
}

/// `mmots run`.
pub fn run(a: &RunArgs) -> Result<()> {
    let mode = a.numeric.mode()?;
    // The worker reads the mode back from the libraries, and refuses it if it is not in force.
    let env = worker_numeric(mode)?.0;
    if a.specs.len() > 1 && a.only.is_some() {
        bail!("--only names an instance of one spec; {} specs were given", a.specs.len());
    }
    // Every spec is checked in full before the store is touched.
    let mut loaded = Vec::new();
    for spec in &a.specs {
        let kinds = all_kinds(mode, Some(&env))?;
        let file = SpecFile::read(spec)?;
        let plan = plan(&file, a.profile.as_deref(), &kinds)?;
        loaded.push(Loaded { path: spec.clone(), file, plan, kinds });
    }
    let force: BTreeSet<String> = a.force.iter().cloned().collect();
    for f in &force {
        if !loaded.iter().any(|l| l.plan.instances.iter().any(|i| &i.stage == f)) {
            bail!("--force {f}: no stage named '{f}' in {}", a.specs[0].display());
        }
    }
    if let Some(planned) = &a.job {
        return job(a, &loaded[0], planned, &force);
    }
    let executor = match a.executor {
        Some(e) => e,
        None => {
            let chosen: BTreeSet<Executor> = loaded
                .iter()
                .map(|l| match l.file.with_profile(a.profile.as_deref()).ok().and_then(|s| s.executor) {
                    Some(mmots_pipeline::spec::ExecutorChoice::Slurm) => Executor::Slurm,
                    _ => Executor::Local,
                })
                .collect();
            if chosen.len() > 1 {
                bail!("the specs name different executors; choose one with --executor");
            }
            chosen.into_iter().next().unwrap_or(Executor::Local)
        }
    };
    if a.detach && executor != Executor::Slurm {
        bail!("--detach needs the Slurm executor (--executor slurm)");
    }
    if executor == Executor::Slurm && a.only.is_some() {
        bail!("--only runs one instance here; the Slurm executor submits whole plans");
    }
    if a.dry_run {
        for l in &loaded {
            status(
                &StatusArgs {
                    spec: l.path.clone(),
                    profile: a.profile.clone(),
                    json: false,
                    numeric: a.numeric,
                    places: Places { store: a.places.store.clone(), registry: None },
                },
                &force,
            )?;
        }
        return Ok(());
    }
    let store = a.places.store()?;
    // Absolute, so that cluster jobs find it wherever they start.
    let store =
        Store::open(std::fs::canonicalize(store.root()).with_context(|| format!("{}", store.root().display()))?)?;
    let registry = a.places.registry()?;
    let progress = reporter(a.quiet);
    // Ctrl-C or SIGTERM: no new stage starts, running ones stop at their next check (cluster
    // jobs are cancelled), nothing partial is published.
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::SeqCst));
    if executor == Executor::Slurm {
        if a.remote.is_some() {
            bail!(
                "--remote works with the local executor; for a cluster, fetch first (`mmots store pull SPEC \
                 REMOTE`), then run with --executor slurm"
            );
        }
        return run_slurm(a, mode, &loaded, &store, &registry, progress.as_ref(), &force);
    }
    let remote = a.remote.as_deref().map(crate::share::open_remote).transpose()?;
    let cache = remote.as_ref().map(|r| mmots_remote::cache::RemoteCache { remote: r });
    let jobs = jobs(a.jobs);
    // A detached Slurm run of the same spec still queued: computing here too would do its work
    // twice (a cluster job, `--only`, is exempt).
    if a.only.is_none() {
        for l in &loaded {
            let queued: Vec<String> = slurm_states(&store, &l.plan)
                .into_iter()
                .filter(|(_, (_, active))| *active)
                .map(|(id, (job, _))| format!("{id} (slurm job {job})"))
                .collect();
            if !queued.is_empty() {
                bail!(
                    "{} instance(s) of {} are queued or running on Slurm ({}{}): wait for them with `mmots run {} \
                     --executor slurm`, or cancel them with `mmots cancel {}`",
                    queued.len(),
                    l.path.display(),
                    queued.iter().take(3).cloned().collect::<Vec<_>>().join(", "),
                    if queued.len() > 3 { ", ..." } else { "" },
                    l.path.display(),
                    l.path.display()
                );
            }
        }
    }
    for l in &loaded {
        let lock = Lockfile::path_for(&l.path, a.profile.as_deref());
        let runner = Runner {
            plan: &l.plan,
            kinds: &l.kinds,
            store: &store,
            registry: Some(&registry),
            progress: progress.as_ref(),
            cancel: &CANCEL,
            remote: cache.as_ref().map(|c| c as &dyn mmots_pipeline::SecondStore),
        };
        let opts = RunOptions { force: force.clone(), only: a.only.clone(), no_compute: false };
        let started = std::time::Instant::now();
        // `--only` (a job, or a user running one instance) never writes the lockfile: jobs at
        // once would lose each other's entries. The next whole run writes it.
        let lock_arg = if a.only.is_some() { None } else { Some(lock.as_path()) };
        let report = runner.run(&LocalExecutor { jobs }, &opts, lock_arg)?;
        finish(a, l, &store, &lock, &report, started, a.only.is_none())?;
        if let (Some(r), true) = (&remote, a.push) {
            crate::share::push_plan(&l.plan, &l.kinds, &store, r, false)?;
        }
    }
    Ok(())
}

/// Print what a run did, publish its reports, fail if an instance failed.
pub(crate) fn finish(
    a: &RunArgs,
    l: &Loaded,
    store: &Store,
    lock: &Path,
    report: &mmots_pipeline::RunReport,
    started: std::time::Instant,
    publish: bool,
) -> Result<()> {
    let (plan, kinds) = (&l.plan, &l.kinds);
    let mut failed = 0;
    if !a.quiet {
        for i in &report.instances {
            let what = match &i.outcome {
                Outcome::Ran => "ran".to_string(),
                Outcome::Cached => "cached".to_string(),
                Outcome::Failed(e) => {
                    failed += 1;
                    format!("FAILED: {e}")
                }
                Outcome::Skipped => "skipped (an input failed)".to_string(),
                Outcome::Cancelled => "cancelled".to_string(),
                Outcome::Remote => "on the remote (not downloaded: nothing here needs it)".to_string(),
                Outcome::Fetched => "fetched from the remote".to_string(),
                Outcome::NotSelected => continue,
            };
            say!("{}  {:<40} {what}", short(&i.key), i.id);
        }
        for (id, new) in &report.datasets {
            say!("dataset {id}{}", if *new { " (new version)" } else { "" });
        }
        let lock_note =
            if publish { format!("lockfile {}", lock.display()) } else { "no lockfile written (--only)".to_string() };
        let from_remote = if a.remote.is_some() {
            format!("{} on the remote ({} fetched), ", report.remote(), report.fetched())
        } else {
            String::new()
        };
        say!(
            "{} ran, {} cached, {from_remote}{} failed in {:.2} s; {lock_note}",
            report.ran(),
            report.cached(),
            failed,
            started.elapsed().as_secs_f64(),
        );
        // Tables the run produced, as their kinds ask.
        for i in &report.instances {
            let Some(m) = i.key.as_deref().and_then(|k| store.cached(k)) else { continue };
            let Some(kind) = plan.instances.iter().find(|p| p.id == i.id).and_then(|p| kinds.get(&p.kind)) else {
                continue;
            };
            if let Publish::Print(file) = kind.publish() {
                if let Some(f) = m.outputs.get(file) {
                    say!("\n{}:\n{}", i.id, std::fs::read_to_string(store.blob_path(&f.sha256)).unwrap_or_default());
                }
            }
        }
    } else {
        failed = report.instances.iter().filter(|i| matches!(i.outcome, Outcome::Failed(_))).count();
    }
    if publish {
        publish_reports(plan, kinds, report, store, &a.reports, a.quiet)?;
    }
    if failed > 0 {
        let first = report.instances.iter().find_map(|i| {
            if let Outcome::Failed(e) = &i.outcome {
                Some(format!("{}: {e}", i.id))
            } else {
                None
            }
        });
        bail!("{failed} stage instance(s) failed; first: {}", first.unwrap_or_default());
    }
    Ok(())
}

/// `mmots run --job`: one cluster job. It refuses to run when this binary plans the instance
/// under another key than the submitter did (a rebuild while the job waited), registers
/// nothing and writes no lockfile.
pub(crate) fn job(a: &RunArgs, l: &Loaded, planned: &str, force: &BTreeSet<String>) -> Result<()> {
    let id = a.only.as_deref().expect("clap: --job requires --only");
    let Some(idx) = l.plan.instances.iter().position(|i| i.id == id) else {
        bail!("--only {id}: no such instance in {}", l.path.display());
    };
    let mine = &mmots_pipeline::run::planned_keys(&l.plan, &l.kinds)[idx];
    if mine != planned {
        bail!(
            "{id}: this binary ({}) plans another key than the submitter did: submitted {planned}, here {mine}; \
             the binary or the numeric mode changed while the job waited; nothing was run (submit the spec again)",
            std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_default()
        );
    }
    let store = a.places.store()?;
    fault(&store, &l.plan.instances[idx].stage)?;
    let progress = reporter(a.quiet);
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::SeqCst));
    let runner = Runner {
        plan: &l.plan,
        kinds: &l.kinds,
        store: &store,
        registry: None,
        progress: progress.as_ref(),
        cancel: &CANCEL,
        remote: None,
    };
    if let Some(want) = &a.expect_key {
        let Some(key) = mmots_pipeline::run::key_if_stored(&l.plan, &l.kinds, idx, &runner.cached_manifests()) else {
            bail!("{id}: an input is not in the store");
        };
        if &key != want {
            bail!("{id}: this binary computes key {key}, the submitter expected {want}; nothing was run");
        }
    }
    let opts = RunOptions { force: force.clone(), only: Some(id.to_string()), no_compute: false };
    let started = std::time::Instant::now();
    let report = runner.run(&LocalExecutor { jobs: 1 }, &opts, None)?;
    let lock = Lockfile::path_for(&l.path, a.profile.as_deref());
    finish(a, l, &store, &lock, &report, started, false)
}

/// A fault for the tests of the Slurm executor: `MMOTS_TEST_FAIL=STAGE` makes every job of
/// that stage fail, `MMOTS_TEST_FAIL=STAGE:once` only its first attempt (a marker in the
/// store's tmp folder remembers it).
pub(crate) fn fault(store: &Store, stage: &str) -> Result<()> {
    let Ok(v) = std::env::var("MMOTS_TEST_FAIL") else { return Ok(()) };
    let (name, once) = match v.split_once(':') {
        Some((n, "once")) => (n, true),
        _ => (v.as_str(), false),
    };
    if name != stage {
        return Ok(());
    }
    if once {
        let marker = store.root().join("tmp").join(format!("test-fail-once.{stage}"));
        if marker.exists() {
            return Ok(());
        }
        std::fs::write(&marker, b"failed once\n").with_context(|| format!("{}", marker.display()))?;
    }
    eprintln!("{stage}: failing on purpose (MMOTS_TEST_FAIL={v})");
    bail!("{stage}: failing on purpose (MMOTS_TEST_FAIL={v})")
}

/// `mmots run --executor slurm`: submit every spec's uncomputed instances, wait for them
/// (unless `--detach`), then a pass that computes nothing registers the data sets, writes
/// each lockfile and publishes the reports from the store.
pub(crate) fn run_slurm(
    a: &RunArgs,
    mode: Mode,
    loaded: &[Loaded],
    store: &Store,
    registry: &Registry,
    progress: &dyn mmots_pipeline::Progress,
    force: &BTreeSet<String>,
) -> Result<()> {
    use mmots_pipeline::slurm::{self, Sbatch, SlurmConfig, SlurmOutcome, SlurmRun};
    if !force.is_empty() {
        bail!("--force is not supported with the Slurm executor: remove the artifacts (or run --force locally)");
    }
    let binary =
        std::env::current_exe().and_then(std::fs::canonicalize).context("the path of this binary, for the jobs")?;
    let reg_dir = std::fs::canonicalize(registry.dir()).with_context(|| format!("{}", registry.dir().display()))?;
    let configs: Vec<SlurmConfig> = loaded
        .iter()
        .map(|l| {
            Ok(SlurmConfig {
                binary: binary.clone(),
                snapshot: slurm::snapshot_spec(store, &l.file.text)?,
                profile: a.profile.clone(),
                registry: reg_dir.clone(),
                job_args: vec!["--numeric".into(), mode.to_string()],
                run_name: slurm::run_name(&l.plan.name, a.profile.as_deref(), store.root()),
                retries: a.retries,
                grow: a.retry_grow,
                poll_max: std::time::Duration::from_secs(a.poll_max),
            })
        })
        .collect::<Result<_>>()?;
    let runs: Vec<SlurmRun> = loaded
        .iter()
        .zip(&configs)
        .map(|(l, cfg)| SlurmRun {
            plan: &l.plan,
            kinds: &l.kinds,
            store,
            sched: &Sbatch,
            cfg,
            progress,
            cancel: &CANCEL,
            spec: Some(&l.file),
        })
        .collect();
    // Several specs: submit them all first (shared instances are queued once: the later specs
    // find them by planned key), then wait for each.
    if runs.len() > 1 || a.detach {
        for (l, r) in loaded.iter().zip(&runs) {
            let outcomes = r.run(true)?;
            if a.detach {
                for (inst, o) in l.plan.instances.iter().zip(&outcomes) {
                    if let SlurmOutcome::Submitted(job) = o {
                        say!("{:<40} slurm job {job}", inst.id);
                    }
                }
                say!(
                    "{}: submitted; `mmots status {}` shows the jobs, `mmots run {} --executor slurm` waits for them and \
                     writes the lockfile, `mmots cancel {}` cancels them",
                    l.plan.name,
                    l.path.display(),
                    l.path.display(),
                    l.path.display()
                );
            }
        }
        if a.detach {
            return Ok(());
        }
    }
    for (l, r) in loaded.iter().zip(&runs) {
        let started = std::time::Instant::now();
        let outcomes = r.run(false)?;
        let lock = Lockfile::path_for(&l.path, a.profile.as_deref());
        let runner = Runner {
            plan: &l.plan,
            kinds: &l.kinds,
            store,
            registry: Some(registry),
            progress,
            cancel: &CANCEL,
            remote: None,
        };
        let opts = RunOptions { no_compute: true, ..Default::default() };
        let mut report = runner.run(&LocalExecutor { jobs: 1 }, &opts, Some(&lock))?;
        for (line, o) in report.instances.iter_mut().zip(&outcomes) {
            match o {
                SlurmOutcome::Ran => line.outcome = Outcome::Ran,
                SlurmOutcome::Failed(m) => line.outcome = Outcome::Failed(m.clone().into()),
                SlurmOutcome::Skipped => line.outcome = Outcome::Skipped,
                _ => {}
            }
        }
        finish(a, l, store, &lock, &report, started, true)?;
    }
    Ok(())
}

/// `mmots cancel`: cancel the Slurm jobs of a spec's (detached) run.
pub fn cancel(a: &StatusArgs) -> Result<()> {
    use mmots_pipeline::slurm::{self, Scheduler};
    let file = SpecFile::read(&a.spec)?;
    let name = file.with_profile(a.profile.as_deref())?.name;
    let store = Store::at(Store::resolve_root(a.places.store.as_deref()));
    let run = slurm::run_name(&name, a.profile.as_deref(), store.root());
    let record = slurm::read_record(&store, &run)?;
    let ids: Vec<String> = record.map(|r| r.jobs.into_values().map(|j| j.job).collect()).unwrap_or_default();
    let live: Vec<String> = slurm::Sbatch
        .states(&ids)
        .map_err(anyhow::Error::msg)?
        .into_iter()
        .filter(|j| slurm::is_active(&j.state))
        .map(|j| j.id)
        .collect();
    slurm::Sbatch.cancel(&live, Some(&run)).map_err(anyhow::Error::msg)?;
    say!("cancelled {} job(s) of {run}", live.len());
    Ok(())
}

/// Copy the files of every instance whose kind publishes a folder (`report`) that ran or was cached to `dir/<spec name>/`
/// (`dir/<spec name>/<instance>/` when the spec has several). The copy is written beside the
/// destination and renamed over it, so a reader never sees half a report.
pub(crate) fn publish_reports(
    plan: &mmots_pipeline::Plan,
    kinds: &mmots_pipeline::Kinds,
    report: &mmots_pipeline::RunReport,
    store: &mmots_pipeline::Store,
    dir: &std::path::Path,
    quiet: bool,
) -> Result<()> {
    let reports: Vec<(&mmots_pipeline::InstanceReport, &str, &str)> = report
        .instances
        .iter()
        .filter_map(|r| {
            let inst = plan.instances.iter().find(|i| i.id == r.id)?;
            let Publish::Folder { entry } = kinds.get(&inst.kind)?.publish() else { return None };
            matches!(r.outcome, Outcome::Ran | Outcome::Cached | Outcome::Fetched).then_some((
                r,
                inst.id.as_str(),
                entry,
            ))
        })
        .collect();
    for (r, id, entry) in &reports {
        let Some(m) = r.key.as_deref().and_then(|k| store.cached(k)) else { continue };
        let safe: String = id.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
        let dest = if reports.len() == 1 { dir.join(&plan.name) } else { dir.join(&plan.name).join(safe) };
        let parent = dest.parent().unwrap_or(dir);
        std::fs::create_dir_all(parent).with_context(|| format!("{}", parent.display()))?;
        let tmp = parent.join(format!(".{}.{}.partial", plan.name, std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).with_context(|| format!("{}", tmp.display()))?;
        for (name, f) in &m.outputs {
            std::fs::copy(store.blob_path(&f.sha256), tmp.join(name))
                .with_context(|| format!("{}", tmp.join(name).display()))?;
        }
        let old = parent.join(format!(".{}.{}.old", plan.name, std::process::id()));
        if dest.exists() {
            std::fs::rename(&dest, &old).with_context(|| format!("{}", dest.display()))?;
        }
        std::fs::rename(&tmp, &dest).with_context(|| format!("{}", dest.display()))?;
        let _ = std::fs::remove_dir_all(&old);
        if !quiet {
            say!("report {id}: {}", dest.join(entry).display());
        }
    }
    Ok(())
}
