//! `mmots run`, `mmots status`, `mmots outputs`, `mmots verify`, `mmots numeric`, `mmots
//! store ...` and `mmots datasets ...`: the pipeline's command line.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use mmots_kinds::numeric::{self, Mode};
use mmots_pipeline::registry::parse_ref;
use mmots_pipeline::{
    plan, reporter, LocalExecutor, Lockfile, Outcome, Plan, Publish, Registry, RunOptions, Runner, SpecFile, Store,
    Verdict,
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
    /// The experiment spec (YAML); several make one run whose shared instances are computed
    /// once.
    #[arg(required = true, num_args = 1..)]
    pub specs: Vec<PathBuf>,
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
    /// Run only this instance (its inputs must be in the store): what a cluster job runs. It
    /// registers its data sets but writes no lockfile and publishes no report.
    #[arg(long)]
    pub only: Option<String>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Where the files of `report` stages are copied after the run: DIR/<spec name>/
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    /// Where the instances run: `local` or `slurm` (default: the spec's `executor`, else local).
    #[arg(long, value_name = "EXECUTOR")]
    pub executor: Option<Executor>,
    /// With Slurm: submit and exit; `mmots status SPEC` shows the jobs, `mmots run SPEC
    /// --executor slurm` waits for them and writes the lockfile, `mmots cancel SPEC` cancels.
    #[arg(long)]
    pub detach: bool,
    /// With Slurm: resubmit a failed instance up to N times.
    #[arg(long, default_value_t = 0)]
    pub retries: u32,
    /// With Slurm: multiply time and memory by F on a resubmission after TIMEOUT or
    /// OUT_OF_MEMORY.
    #[arg(long, default_value_t = 1.5, value_name = "F")]
    pub retry_grow: f64,
    /// With Slurm: the longest pause between two polls of the queue, in seconds.
    #[arg(long, default_value_t = 15, value_parser = clap::value_parser!(u64).range(1..=600))]
    pub poll_max: u64,
    /// A remote artifact cache (a name from `mmots remote list`, or s3://bucket/prefix or
    /// file:///path): an instance it holds is not computed, and its files are downloaded
    /// (verified) only when something needs them: a report to publish, a data set to register,
    /// the input of an instance that runs here.
    #[arg(long, value_name = "REMOTE")]
    pub remote: Option<String>,
    /// With --remote: upload what the store holds of the plan and the remote lacks, after the
    /// run.
    #[arg(long, requires = "remote")]
    pub push: bool,
    /// (Set by the Slurm executor.) This is a cluster job: run `--only` if this binary plans
    /// the instance under this key, register nothing, write no lockfile.
    #[arg(long, hide = true, requires = "only", value_name = "PLANNED_KEY")]
    pub job: Option<String>,
    /// (Set by the Slurm executor.) The key the job must compute.
    #[arg(long, hide = true, requires = "job")]
    pub expect_key: Option<String>,
    #[command(flatten)]
    pub numeric: NumericArg,
    #[command(flatten)]
    pub places: Places,
}

/// Where `mmots run` runs the instances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Executor {
    /// Threads on this machine.
    Local,
    /// One Slurm batch job per instance.
    Slurm,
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
    /// (`status`) One JSON object per line per instance: id, stage, kind, resolved params,
    /// seed, key, cached, why it would run, the resources it asks a scheduler for.
    #[arg(long)]
    pub json: bool,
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
    /// Upload a spec's artifacts that the store holds to a remote (blobs first, each manifest
    /// last; what the remote has is not sent again).
    Push(StoreMove),
    /// Download a spec's artifacts that a remote holds into the store (every file verified).
    Pull(StoreMove),
}

/// Arguments of `mmots store push|pull`.
#[derive(Debug, Args)]
pub struct StoreMove {
    /// The experiment spec (YAML).
    pub spec: PathBuf,
    /// A name from `mmots remote list`, or s3://bucket/prefix or file:///path.
    pub remote: String,
    /// Profile to apply.
    #[arg(long)]
    pub profile: Option<String>,
    /// Say what would move, move nothing.
    #[arg(long)]
    pub dry_run: bool,
    #[command(flatten)]
    pub numeric: NumericArg,
    #[command(flatten)]
    pub places: Places,
}

/// `mmots datasets`.
#[derive(Debug, Subcommand)]
pub enum DatasetsCmd {
    /// Every registered data set and its versions (with --remote: the remote's).
    List {
        /// List the data sets of this remote instead.
        #[arg(long, value_name = "REMOTE")]
        remote: Option<String>,
        #[command(flatten)]
        places: Places,
    },
    /// Upload NAME[@VERSION] (latest by default) to a remote: its files (those the remote
    /// lacks), then its manifest. A version on a remote is immutable.
    Push {
        /// NAME or NAME@VERSION.
        name: String,
        /// A name from `mmots remote list`, or s3://bucket/prefix or file:///path.
        remote: String,
        /// Publish it on the remote as NAME@VERSION (default: its own name and version).
        #[arg(long = "as", value_name = "NAME@VERSION")]
        as_: Option<String>,
        /// Say what would move, move nothing.
        #[arg(long)]
        dry_run: bool,
        #[command(flatten)]
        places: Places,
    },
    /// Download NAME[@VERSION] (the remote's latest by default) into the store and register
    /// it; every file is verified first, and nothing is registered on a mismatch.
    Pull {
        /// NAME or NAME@VERSION.
        name: String,
        /// A name from `mmots remote list`, or s3://bucket/prefix or file:///path.
        remote: String,
        /// Say what would move, move nothing.
        #[arg(long)]
        dry_run: bool,
        #[command(flatten)]
        places: Places,
    },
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
    /// Write NAME[@VERSION]'s files and manifest.json into DIR/NAME-vVERSION/ (`--format
    /// minari`: one Minari data set per vehicle role, DIR/mmots/NAME-ROLE-vVERSION/, for
    /// `MINARI_DATASETS_PATH=DIR` and `minari.load_dataset("mmots/NAME-ROLE-vVERSION")`).
    Export {
        /// NAME or NAME@VERSION.
        name: String,
        /// Destination folder.
        dir: PathBuf,
        /// folder or minari.
        #[arg(long, value_enum, default_value = "folder")]
        format: crate::share::Format,
        #[command(flatten)]
        places: Places,
    },
    /// Import a folder written by export; every hash is checked first (`--format minari`: the
    /// Minari data sets of one export, rebuilt into the exported file byte for byte).
    Import {
        /// Folder with manifest.json and the files (with --format minari: the export's folder,
        /// or one of its data sets).
        dir: PathBuf,
        /// folder or minari.
        #[arg(long, value_enum, default_value = "folder")]
        format: crate::share::Format,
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
    let kinds = all_kinds(mode, environment)?;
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

/// One spec of a run, loaded and planned.
struct Loaded {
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
fn finish(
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
            println!("{}  {:<40} {what}", short(&i.key), i.id);
        }
        for (id, new) in &report.datasets {
            println!("dataset {id}{}", if *new { " (new version)" } else { "" });
        }
        let lock_note =
            if publish { format!("lockfile {}", lock.display()) } else { "no lockfile written (--only)".to_string() };
        let from_remote = if a.remote.is_some() {
            format!("{} on the remote ({} fetched), ", report.remote(), report.fetched())
        } else {
            String::new()
        };
        println!(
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
fn job(a: &RunArgs, l: &Loaded, planned: &str, force: &BTreeSet<String>) -> Result<()> {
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
fn fault(store: &Store, stage: &str) -> Result<()> {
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
fn run_slurm(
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
                        println!("{:<40} slurm job {job}", inst.id);
                    }
                }
                println!(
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
                SlurmOutcome::Failed(m) => line.outcome = Outcome::Failed(m.clone()),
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
    println!("cancelled {} job(s) of {run}", live.len());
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
        remote: None,
    };
    let lines = runner.status(lock.as_ref(), force);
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
            println!("{v}");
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
        println!("{}  {:<40} {state}{job}", short(&l.key), l.id);
    }
    println!("{} instance(s): {} cached, {would} would run", lines.len(), lines.len() - would);
    Ok(())
}

/// Instance id -> "ID STATE" for the spec's Slurm jobs that the queue still knows (nothing
/// when there is no run record or no Slurm here).
fn slurm_states(store: &Store, plan: &Plan) -> std::collections::BTreeMap<String, (String, bool)> {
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
    let (env, key) = worker_numeric(mode)?;
    let out = serde_json::json!({"environment": env, "key": key});
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// `mmots verify`: recompute instances into a scratch store and compare with the lockfile.
pub fn verify(a: &VerifyArgs) -> Result<()> {
    let mode = a.numeric.mode()?;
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
        StoreCmd::Push(m) | StoreCmd::Pull(m) => {
            let (plan, kinds) = load(&m.spec, m.profile.as_deref(), m.numeric.mode()?, None)?;
            let store = m.places.store()?;
            let r = crate::share::open_remote(&m.remote)?;
            if matches!(c, StoreCmd::Push(_)) {
                crate::share::push_plan(&plan, &kinds, &store, &r, m.dry_run)
            } else {
                crate::share::pull_plan(&plan, &kinds, &store, &r, m.dry_run)
            }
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
        DatasetsCmd::List { remote: Some(r), .. } => crate::share::list_remote(r)?,
        DatasetsCmd::List { remote: None, places: p } => {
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
        DatasetsCmd::Push { name, remote, as_, dry_run, places } => {
            crate::share::push(name, remote, as_.as_deref(), *dry_run, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Pull { name, remote, dry_run, places } => {
            crate::share::pull(name, remote, *dry_run, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Export { name, dir, format: crate::share::Format::Minari, places } => {
            crate::share::export_minari(name, dir, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Export { name, dir, format: crate::share::Format::Folder, places } => {
            let (n, v) = parse_ref(name);
            let out = places.registry()?.export(&places.store()?, &n, v, dir)?;
            println!("exported to {}", out.display());
        }
        DatasetsCmd::Import { dir, format: crate::share::Format::Minari, places } => {
            crate::share::import_minari(dir, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Import { dir, format: crate::share::Format::Folder, places } => {
            let (m, new) = places.registry()?.import(&places.store()?, dir)?;
            println!("imported {}{}", m.id, if new { "" } else { " (already registered)" });
        }
    }
    Ok(())
}

/// Copy the files of every instance whose kind publishes a folder (`report`) that ran or was cached to `dir/<spec name>/`
/// (`dir/<spec name>/<instance>/` when the spec has several). The copy is written beside the
/// destination and renamed over it, so a reader never sees half a report.
fn publish_reports(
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
            println!("report {id}: {}", dest.join(entry).display());
        }
    }
    Ok(())
}

/// Every stage kind of the binary: the game's, the trainings' contracts and the report, with
/// the numeric mode's identity for the keys of those that compute with libtorch, the
/// environment to record where it was read back, and the worker that runs the isolated ones
/// (every instance that computes with libtorch) with the mode's variables. In the fast mode
/// the identity names MKL's branch for this processor, which only the worker can read
/// (`environment`, or one start of the worker).
pub fn all_kinds(mode: Mode, environment: Option<&numeric::Environment>) -> Result<mmots_pipeline::Kinds> {
    let identity = match (mode, environment) {
        (Mode::Reproducible, _) => mode.identity(None),
        (Mode::Fast, Some(e)) => mode.identity(e.mkl_auto_branch.as_deref()),
        (Mode::Fast, None) => worker_numeric(mode)?.1,
    };
    let identity = serde_json::to_value(identity).expect("serialisable");
    let env = environment.map(|e| serde_json::to_value(e).expect("serialisable"));
    Ok(mmots_kinds::contracts().with(mmots_report::ReportKind).with_numeric(identity, env).with_worker(worker(mode)))
}

/// The worker program: `mmots-worker` beside this binary.
fn worker_program() -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("mmots"));
    exe.with_file_name("mmots-worker")
}

/// The worker that runs isolated instances in numeric mode `mode`.
fn worker(mode: Mode) -> mmots_pipeline::Worker {
    mmots_pipeline::Worker {
        program: worker_program(),
        args: vec!["stage".into()],
        env: mode
            .variables()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.map(str::to_string)))
            .chain([(numeric::MODE_ENV.to_string(), Some(mode.to_string()))])
            .collect(),
    }
}

/// The numeric environment the worker computes in under `mode`, read back there, and the
/// identity keys carry (one start of the worker, which loads libtorch: about a second).
pub fn worker_numeric(mode: Mode) -> Result<(numeric::Environment, numeric::Identity)> {
    let w = worker(mode);
    let mut cmd = std::process::Command::new(&w.program);
    cmd.args(["numeric", "--numeric", &mode.to_string()]);
    for (k, v) in &w.env {
        match v {
            Some(v) => cmd.env(k, v),
            None => cmd.env_remove(k),
        };
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("cannot start the worker {}", w.program.display()))?;
    if !out.status.success() {
        bail!("numeric mode {mode}: the worker {} failed ({})", w.program.display(), out.status);
    }
    #[derive(serde::Deserialize)]
    struct Answer {
        environment: numeric::Environment,
        key: numeric::Identity,
    }
    let a: Answer = serde_json::from_slice(&out.stdout).with_context(|| {
        format!("the worker {} answered {}", w.program.display(), String::from_utf8_lossy(&out.stdout))
    })?;
    Ok((a.environment, a.key))
}
