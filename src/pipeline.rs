//! `mmots run`, `mmots status`, `mmots outputs`, `mmots verify`, `mmots numeric`, `mmots
//! store ...` and `mmots datasets ...`: the pipeline's command line.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use mmots_learn::numeric::{self, Mode};
use mmots_pipeline::registry::parse_ref;
use mmots_pipeline::{
    plan, reporter, LocalExecutor, Lockfile, Outcome, Plan, Registry, RunOptions, Runner, SpecFile, Store, Verdict,
};

/// Environment variable naming the registry folder.
pub const REGISTRY_ENV: &str = "MMOTS_REGISTRY";

/// Where the store and the registry are.
#[derive(Debug, Args)]
pub struct Places {
    /// Artifact store (default: $MMOTS_STORE, else .mmots in the working directory).
    #[arg(long, global = true)]
    pub store: Option<PathBuf>,
    /// Data-set registry folder (default: $MMOTS_REGISTRY, else datasets in the working directory).
    #[arg(long, global = true)]
    pub registry: Option<PathBuf>,
}

impl Places {
    fn store(&self) -> Result<Store> {
        let root = Store::resolve_root(self.store.as_deref());
        Store::open(&root).with_context(|| format!("store {}", root.display()))
    }

    fn registry(&self) -> Result<Registry> {
        let dir = self
            .registry
            .clone()
            .or_else(|| std::env::var_os(REGISTRY_ENV).map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from("datasets"));
        Ok(Registry::open(dir)?)
    }
}

/// The numeric mode of libtorch.
#[derive(Debug, Clone, Copy, Args)]
pub struct NumericArg {
    /// Numeric mode: `reproducible` (the default: MKL's COMPATIBLE branch, ATen's baseline
    /// kernels, one thread; the same bytes on every x86-64 machine) or `fast` (the processor's
    /// own kernels; the same bytes only on the same processor). Default: $MMOTS_NUMERIC, else
    /// reproducible. It is part of the key of every stage that computes with libtorch.
    #[arg(long, value_name = "MODE")]
    pub numeric: Option<Mode>,
}

impl NumericArg {
    /// The mode chosen by the flag or the environment.
    pub fn mode(&self) -> Result<Mode> {
        Mode::choose(self.numeric).map_err(anyhow::Error::msg)
    }
}

/// Arguments of `mmots run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The experiment spec (YAML).
    pub spec: PathBuf,
    /// Profile to apply (a set of overrides in the spec).
    #[arg(long)]
    pub profile: Option<String>,
    /// Stage instances at once (default: the number of cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub jobs: Option<u16>,
    /// Recompute every instance of this stage even if cached (repeatable).
    #[arg(long)]
    pub force: Vec<String>,
    /// Say what would run, run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Run only this instance (its inputs must be in the store): what a cluster job runs.
    #[arg(long)]
    pub only: Option<String>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Where the files of `report` stages are copied after the run: DIR/<spec name>/
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[command(flatten)]
    pub numeric: NumericArg,
    #[command(flatten)]
    pub places: Places,
}

/// Arguments of `mmots verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The experiment spec (YAML); its lockfile is what is checked.
    pub spec: PathBuf,
    /// Profile to apply.
    #[arg(long)]
    pub profile: Option<String>,
    /// Recompute only this instance (its inputs from the store, or recomputed first).
    #[arg(long, conflicts_with = "sample")]
    pub only: Option<String>,
    /// Recompute N instances drawn from the lockfile (the same N for the same --sample-seed).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub sample: Option<u32>,
    /// Seed of the --sample draw.
    #[arg(long, default_value_t = 0)]
    pub sample_seed: u64,
    /// Stage instances at once (default: the number of cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub jobs: Option<u16>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub numeric: NumericArg,
    #[command(flatten)]
    pub places: Places,
}

/// Arguments of `mmots status` and `mmots outputs`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    /// The experiment spec (YAML).
    pub spec: PathBuf,
    /// Profile to apply.
    #[arg(long)]
    pub profile: Option<String>,
    #[command(flatten)]
    pub numeric: NumericArg,
    #[command(flatten)]
    pub places: Places,
}

/// `mmots store`.
#[derive(Debug, Subcommand)]
pub enum StoreCmd {
    /// Re-hash every blob and manifest; move what is corrupt to quarantine (it is recomputed
    /// on the next run).
    Verify(Places),
    /// Remove every artifact that no recorded lockfile or registry reaches.
    Gc(Places),
}

/// `mmots datasets`.
#[derive(Debug, Subcommand)]
pub enum DatasetsCmd {
    /// Every registered data set and its versions.
    List(Places),
    /// The manifest of NAME[@VERSION] (latest by default), as JSON.
    Show {
        /// NAME or NAME@VERSION.
        name: String,
        #[command(flatten)]
        places: Places,
    },
    /// Re-hash NAME[@VERSION]'s files in the store.
    Verify {
        /// NAME or NAME@VERSION.
        name: String,
        #[command(flatten)]
        places: Places,
    },
    /// Write NAME[@VERSION]'s files and manifest.json into DIR/NAME-vVERSION/.
    Export {
        /// NAME or NAME@VERSION.
        name: String,
        /// Destination folder.
        dir: PathBuf,
        #[command(flatten)]
        places: Places,
    },
    /// Import a folder written by export; every hash is checked first.
    Import {
        /// Folder with manifest.json and the files.
        dir: PathBuf,
        #[command(flatten)]
        places: Places,
    },
}

static CANCEL: AtomicBool = AtomicBool::new(false);

fn load(
    spec: &Path,
    profile: Option<&str>,
    mode: Mode,
    environment: Option<&numeric::Environment>,
) -> Result<(Plan, mmots_pipeline::Kinds)> {
    let kinds = all_kinds(mode, environment);
    let file = SpecFile::read(spec)?;
    let plan = plan(&file, profile, &kinds)?;
    Ok((plan, kinds))
}

/// Instances at once: `--jobs`, else the number of cores.
fn jobs(flag: Option<u16>) -> usize {
    flag.map(usize::from).unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1))
}

fn short(key: &Option<String>) -> String {
    key.as_deref().map(|k| k[..12].to_string()).unwrap_or_else(|| "-".repeat(12))
}

/// `mmots run`.
pub fn run(a: &RunArgs) -> Result<()> {
    let mode = a.numeric.mode()?;
    // `main` settled the mode; this reads it back from the libraries and refuses to compute
    // if it is not in force.
    let env = mode.check().map_err(anyhow::Error::msg)?;
    // The spec is checked in full before the store is touched.
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, Some(&env))?;
    let force: BTreeSet<String> = a.force.iter().cloned().collect();
    for f in &force {
        if !plan.instances.iter().any(|i| &i.stage == f) {
            bail!("--force {f}: no stage named '{f}' in {}", a.spec.display());
        }
    }
    let lock = Lockfile::path_for(&a.spec, a.profile.as_deref());
    if a.dry_run {
        return status(
            &StatusArgs {
                spec: a.spec.clone(),
                profile: a.profile.clone(),
                numeric: a.numeric,
                places: Places { store: a.places.store.clone(), registry: None },
            },
            &force,
        );
    }
    let store = a.places.store()?;
    let registry = a.places.registry()?;
    let progress = reporter(a.quiet);
    // Ctrl-C: no new stage starts, running ones stop at their next check, nothing partial is
    // published.
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::SeqCst));
    let jobs = jobs(a.jobs);
    let runner = Runner {
        plan: &plan,
        kinds: &kinds,
        store: &store,
        registry: Some(&registry),
        progress: progress.as_ref(),
        cancel: &CANCEL,
    };
    let opts = RunOptions { force, only: a.only.clone() };
    let started = std::time::Instant::now();
    let report = runner.run(&LocalExecutor { jobs }, &opts, Some(&lock))?;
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
                Outcome::NotSelected => continue,
            };
            println!("{}  {:<40} {what}", short(&i.key), i.id);
        }
        for (id, new) in &report.datasets {
            println!("dataset {id}{}", if *new { " (new version)" } else { "" });
        }
        println!(
            "{} ran, {} cached, {} failed in {:.2} s; lockfile {}",
            report.ran(),
            report.cached(),
            failed,
            started.elapsed().as_secs_f64(),
            lock.display()
        );
        // Tables the run produced.
        for i in &report.instances {
            if let Some(e) = Lockfile::read(&lock).ok().and_then(|l| l.get(&i.id).cloned()) {
                if let Some(f) = e.outputs.get("summary.md") {
                    println!(
                        "\n{}:\n{}",
                        i.id,
                        std::fs::read_to_string(store.blob_path(&f.sha256)).unwrap_or_default()
                    );
                }
            }
        }
    } else {
        failed = report.instances.iter().filter(|i| matches!(i.outcome, Outcome::Failed(_))).count();
    }
    if a.only.is_none() {
        publish_reports(&plan, &report, &store, &a.reports, a.quiet)?;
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

/// `mmots status` (and `run --dry-run`).
pub fn status(a: &StatusArgs, force: &BTreeSet<String>) -> Result<()> {
    let mode = a.numeric.mode()?;
    let (plan, kinds) = load(&a.spec, a.profile.as_deref(), mode, None)?;
    // Reading the status must not create a store.
    let store = Store::at(Store::resolve_root(a.places.store.as_deref()));
    let lock = Lockfile::read_optional(&Lockfile::path_for(&a.spec, a.profile.as_deref()))?;
    if let Some(note) = lock.as_ref().and_then(|l| other_machine(l, mode)) {
        println!("{note}");
    }
    let progress = reporter(true);
    let runner = Runner {
        plan: &plan,
        kinds: &kinds,
        store: &store,
        registry: None,
        progress: progress.as_ref(),
        cancel: &CANCEL,
    };
    let lines = runner.status(lock.as_ref(), force);
    let mut would = 0;
    for l in &lines {
        let state = if l.cached {
            "cached".to_string()
        } else {
            would += 1;
            format!("would run: {}", l.why.join("; "))
        };
        println!("{}  {:<40} {state}", short(&l.key), l.id);
    }
    println!("{} instance(s): {} cached, {would} would run", lines.len(), lines.len() - would);
    Ok(())
}

/// A note when the lockfile's artifacts were computed on another processor than this one.
fn other_machine(lock: &Lockfile, mode: Mode) -> Option<String> {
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
    let env = mode.check().map_err(anyhow::Error::msg)?;
    let out = serde_json::json!({"environment": env, "key": mode.identity()});
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// `mmots verify`: recompute instances into a scratch store and compare with the lockfile.
pub fn verify(a: &VerifyArgs) -> Result<()> {
    let mode = a.numeric.mode()?;
    let env = mode.check().map_err(anyhow::Error::msg)?;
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
            Verdict::KeyChanged(why) => format!("KEY CHANGED: {}", why.join("; ")),
            Verdict::InputDiverged(u) => format!("not compared: its input {u} diverged"),
            Verdict::Failed(e) => format!("FAILED: {e}"),
        };
        if l.verdict != Verdict::Same {
            bad.push(l.id.as_str());
        }
        let why = if l.selected { "" } else { " (an input, recomputed)" };
        println!("{:<40} {what}{why}", l.id);
    }
    println!(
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

/// `mmots outputs`: every locked instance's files and where they are in the store.
pub fn outputs(a: &StatusArgs) -> Result<()> {
    let lock_path = Lockfile::path_for(&a.spec, a.profile.as_deref());
    let lock = Lockfile::read(&lock_path)
        .with_context(|| format!("no lockfile yet: run `mmots run {}` first", a.spec.display()))?;
    let root = Store::resolve_root(a.places.store.as_deref());
    for i in &lock.instances {
        for (name, f) in &i.outputs {
            let p = root.join("blobs").join(&f.sha256[..2]).join(&f.sha256);
            println!("{:<40} {:<16} {:>10}  {}", i.id, name, f.size, p.display());
        }
    }
    Ok(())
}

/// `mmots store ...`.
pub fn store_cmd(c: &StoreCmd) -> Result<()> {
    match c {
        StoreCmd::Verify(p) => {
            let s = p.store()?;
            let r = s.verify()?;
            for (path, why) in &r.quarantined {
                println!("quarantined {}: {why}", path.display());
            }
            println!(
                "{} blob(s) and {} manifest(s) checked, {} quarantined",
                r.blobs,
                r.manifests,
                r.quarantined.len()
            );
            Ok(())
        }
        StoreCmd::Gc(p) => {
            let s = p.store()?;
            let r = s.gc(&BTreeSet::new(), &BTreeSet::new())?;
            println!(
                "kept {} manifest(s) and {} blob(s); removed {} manifest(s) and {} blob(s), {} bytes",
                r.manifests_kept, r.blobs_kept, r.manifests_removed, r.blobs_removed, r.bytes_freed
            );
            Ok(())
        }
    }
}

/// `mmots datasets ...`.
pub fn datasets_cmd(c: &DatasetsCmd) -> Result<()> {
    match c {
        DatasetsCmd::List(p) => {
            let reg = p.registry()?;
            for (name, versions) in reg.list()? {
                let m = reg.show(&name, None)?;
                println!(
                    "{name:<24} versions {:?}  latest {}: {} rows, {} episodes",
                    versions, m.id, m.rows, m.episodes
                );
            }
        }
        DatasetsCmd::Show { name, places } => {
            let (n, v) = parse_ref(name);
            println!("{}", serde_json::to_string_pretty(&places.registry()?.show(&n, v)?)?);
        }
        DatasetsCmd::Verify { name, places } => {
            let (n, v) = parse_ref(name);
            let reg = places.registry()?;
            let m = reg.show(&n, v)?;
            let problems = reg.verify(&places.store()?, &n, Some(m.version))?;
            if !problems.is_empty() {
                bail!("{}: {}", m.id, problems.join("; "));
            }
            println!("{}: {} file(s) verified", m.id, m.files.len());
        }
        DatasetsCmd::Export { name, dir, places } => {
            let (n, v) = parse_ref(name);
            let out = places.registry()?.export(&places.store()?, &n, v, dir)?;
            println!("exported to {}", out.display());
        }
        DatasetsCmd::Import { dir, places } => {
            let (m, new) = places.registry()?.import(&places.store()?, dir)?;
            println!("imported {}{}", m.id, if new { "" } else { " (already registered)" });
        }
    }
    Ok(())
}

/// Copy the files of every `report` instance that ran or was cached to `dir/<spec name>/`
/// (`dir/<spec name>/<instance>/` when the spec has several). The copy is written beside the
/// destination and renamed over it, so a reader never sees half a report.
fn publish_reports(
    plan: &mmots_pipeline::Plan,
    report: &mmots_pipeline::RunReport,
    store: &mmots_pipeline::Store,
    dir: &std::path::Path,
    quiet: bool,
) -> Result<()> {
    let reports: Vec<(&mmots_pipeline::InstanceReport, &str)> = report
        .instances
        .iter()
        .filter_map(|r| {
            let inst = plan.instances.iter().find(|i| i.id == r.id)?;
            (inst.kind == "report" && matches!(r.outcome, Outcome::Ran | Outcome::Cached))
                .then_some((r, inst.id.as_str()))
        })
        .collect();
    for (r, id) in &reports {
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
            println!("report {id}: {}", dest.join("report.md").display());
        }
    }
    Ok(())
}

/// Every stage kind of the binary: the game's and the report, with the numeric mode's
/// identity for the keys of those that compute with libtorch and, where it was read back, the
/// environment to record.
pub fn all_kinds(mode: Mode, environment: Option<&numeric::Environment>) -> mmots_pipeline::Kinds {
    let identity = serde_json::to_value(mode.identity()).expect("serialisable");
    let env = environment.map(|e| serde_json::to_value(e).expect("serialisable"));
    mmots_flow::kinds().with(mmots_report::ReportKind).with_numeric(identity, env)
}
