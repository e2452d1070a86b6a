//! `mmots run`, `mmots status`, `mmots outputs`, `mmots verify`, `mmots numeric`, `mmots
//! store ...` and `mmots datasets ...`: the pipeline's command line.
//!
//! One file a concern: the arguments here, `run` (run, jobs, Slurm, cancel, publishing),
//! `status` (status, outputs, numeric, verify), `store` (store and datasets commands),
//! `kinds` (the kinds of the binary and its worker).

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
    /// Recompute no instance: only every key, from the lockfile's output digests of its
    /// inputs, against the locked one (whether a change of the code moved a key; no store is
    /// read, no worker started in the reproducible mode).
    #[arg(long, conflicts_with_all = ["only", "sample"])]
    pub keys: bool,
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
        /// The folder export was given (every data set in it), or one data set's folder
        /// (its manifest.json and files); with --format minari likewise.
        dir: PathBuf,
        /// folder or minari.
        #[arg(long, value_enum, default_value = "folder")]
        format: crate::share::Format,
        #[command(flatten)]
        places: Places,
    },
}

mod kinds;
mod run;
mod status;
mod store;

pub use kinds::{all_kinds, worker_numeric};
pub use run::{cancel, run};
pub(crate) use run::{jobs, load, short, CANCEL};
pub(crate) use status::slurm_states;
pub use status::{numeric, outputs, status, verify};
pub use store::{datasets_cmd, store_cmd};
