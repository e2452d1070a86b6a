//! The experiment pipeline: a YAML spec becomes a plan (a DAG of stage instances, sweeps
//! expanded), each instance gets a content key, the executor runs what is not in the store,
//! artifacts are published atomically, a lockfile records the keys, and data sets are
//! registered. It knows nothing about AUVs: stages plug in through [`StageKind`].

pub mod error;
pub mod executor;
pub mod gc;
pub mod key;
pub mod kinds;
pub mod lockfile;
pub mod plan;
pub mod progress;
pub mod registry;
pub mod resources;
pub mod run;
pub mod serve;
pub mod slurm;
pub mod spec;
pub mod stage;
pub mod store;
pub mod worker;

pub use error::{Error, Result, SpecError};
pub use executor::{ranks, tie_broken, Executor, LocalExecutor, TaskState};
pub use key::{key_params, KeyMaterial, KEY_FORMAT};
pub use kinds::Kinds;
pub use lockfile::Lockfile;
pub use plan::{plan, Instance, Plan};
pub use progress::{reporter, Progress, StageProgress};
pub use registry::{DatasetManifest, Registry};
pub use run::{
    InstanceReport, KeyVerdict, Outcome, RunOptions, RunReport, Runner, SecondStore, StatusLine, Verdict, VerifyLine,
};
pub use spec::{Spec, SpecFile};
pub use stage::{
    check_outputs, DatasetOut, InputArtifact, InputSpec, OutputSpec, ParamError, Publish, StageContext, StageError,
    StageKind, StageOutput,
};
pub use store::{Manifest, Store};
pub use worker::Worker;
