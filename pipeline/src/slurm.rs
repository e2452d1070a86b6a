//! The Slurm executor: every instance that is not in the store becomes one batch job that runs
//! the same binary on that one instance (`run SNAPSHOT --only ID --job PLANNED_KEY`), with
//! `--dependency=afterok:` on the jobs of its inputs and `--kill-on-invalid-dep=yes`, all
//! named after the run so that they can be found and cancelled together. The submitter then
//! watches the queue (`squeue -t all`, which works without accounting), at a rate that starts
//! at one poll a second and slows to one every `poll_max`; an instance is done when its job
//! left the queue and its artifact is in the store. The scheduler is a trait so that the
//! logic is tested without one; [`Sbatch`] drives the real commands.
//!
//! A job's identity is the instance's planned key ([`crate::run::planned_keys`]): it is in the
//! job's comment, so a second submitter (or a rerun after a killed or detached one) finds a job
//! already queued or running for it and depends on that job instead of submitting another.
//! The job recomputes the planned key from its binary and refuses to run when it differs (the
//! binary was rebuilt while the job waited). Jobs never write the lockfile nor register data
//! sets: the submitter's last pass, or the next `mmots run`, does that from the store.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kinds::Kinds;
use crate::plan::Plan;
use crate::progress::{Progress, StageProgress};
use crate::resources::Request;
use crate::store::{write_atomic, Manifest, Store};

/// A job as the queue shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobInfo {
    /// Job id.
    pub id: String,
    /// State (`PENDING`, `RUNNING`, `COMPLETED`, `FAILED`, `TIMEOUT`, ...).
    pub state: String,
    /// Reason (`DependencyNeverSatisfied`, `NonZeroExitCode`, ...).
    pub reason: String,
}

/// A job that is queued or running, as listed for finding duplicates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QueuedJob {
    /// Job id.
    pub id: String,
    /// Job name.
    pub name: String,
    /// Comment (where mmots keeps the planned key).
    pub comment: String,
}

/// The largest node of a partition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    /// Name.
    pub name: String,
    /// Whether it is the default partition.
    pub default: bool,
    /// Cpus of its largest node.
    pub cpus: u32,
    /// Memory of its largest node, MiB.
    pub mem_mb: u64,
    /// Time limit in minutes (`None`: infinite).
    pub max_time_min: Option<u64>,
}

/// What the executor needs from a scheduler.
pub trait Scheduler {
    /// Submit `script` with `args`; the job id.
    fn submit(&self, script: &str, args: &[String]) -> std::result::Result<String, String>;
    /// The jobs among `ids` that the queue still knows, finished ones included.
    fn states(&self, ids: &[String]) -> std::result::Result<Vec<JobInfo>, String>;
    /// Every job that is pending or running.
    fn queued(&self) -> std::result::Result<Vec<QueuedJob>, String>;
    /// Exit code and state of a finished job, as one line (e.g. `FAILED, exit code 3`).
    fn detail(&self, id: &str) -> Option<String>;
    /// Cancel these jobs and every job named `name` (if given).
    fn cancel(&self, ids: &[String], name: Option<&str>) -> std::result::Result<(), String>;
    /// The partitions.
    fn partitions(&self) -> std::result::Result<Vec<Partition>, String>;
}

/// The real `sbatch`, `squeue`, `scontrol`, `scancel` and `sinfo` (found on `PATH`; the
/// cluster from `SLURM_CONF` or the machine's configuration).
#[derive(Debug, Clone, Copy, Default)]
pub struct Sbatch;

fn output(cmd: &mut Command) -> std::result::Result<String, String> {
    let shown = format!("{cmd:?}");
    let o = cmd.stdin(Stdio::null()).output().map_err(|e| format!("{shown}: {e} (is Slurm installed and on PATH?)"))?;
    if !o.status.success() {
        return Err(format!("{shown}: {}", String::from_utf8_lossy(&o.stderr).trim()));
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

impl Scheduler for Sbatch {
    fn submit(&self, script: &str, args: &[String]) -> std::result::Result<String, String> {
        use std::io::Write;
        let mut child = Command::new("sbatch")
            .arg("--parsable")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("sbatch: {e} (is Slurm installed and on PATH?)"))?;
        child.stdin.take().expect("piped").write_all(script.as_bytes()).map_err(|e| format!("sbatch: {e}"))?;
        let o = child.wait_with_output().map_err(|e| format!("sbatch: {e}"))?;
        if !o.status.success() {
            return Err(format!("sbatch: {}", String::from_utf8_lossy(&o.stderr).trim()));
        }
        let out = String::from_utf8_lossy(&o.stdout);
        let id = out.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            return Err(format!("sbatch printed no job id: '{}'", out.trim()));
        }
        Ok(id)
    }

    fn states(&self, ids: &[String]) -> std::result::Result<Vec<JobInfo>, String> {
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let mut jobs = Vec::new();
        // squeue refuses the whole call when one id is unknown to it (purged): ask in chunks,
        // and one by one when a chunk is refused.
        for chunk in ids.chunks(200) {
            let ask = |ids: &[String]| {
                output(Command::new("squeue").args(["-h", "-t", "all", "-o", "%i|%T|%r", "-j", &ids.join(",")]))
            };
            let text = match ask(chunk) {
                Ok(t) => t,
                Err(_) => chunk.iter().filter_map(|id| ask(std::slice::from_ref(id)).ok()).collect(),
            };
            for line in text.lines() {
                let f: Vec<&str> = line.split('|').collect();
                if f.len() >= 3 {
                    jobs.push(JobInfo {
                        id: f[0].trim().into(),
                        state: f[1].trim().into(),
                        reason: f[2].trim().into(),
                    });
                }
            }
        }
        Ok(jobs)
    }

    fn queued(&self) -> std::result::Result<Vec<QueuedJob>, String> {
        let text = output(Command::new("squeue").args([
            "-h",
            "-t",
            "PENDING,RUNNING,CONFIGURING,COMPLETING,SUSPENDED,REQUEUED",
            "-o",
            "%i|%j|%k",
        ]))?;
        Ok(text
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.splitn(3, '|').collect();
                (f.len() == 3).then(|| QueuedJob {
                    id: f[0].trim().into(),
                    name: f[1].trim().into(),
                    comment: f[2].trim().into(),
                })
            })
            .collect())
    }

    fn detail(&self, id: &str) -> Option<String> {
        let text = output(Command::new("scontrol").args(["show", "job", "-o", id])).ok()?;
        let field =
            |k: &str| text.split_whitespace().find_map(|w| w.strip_prefix(&format!("{k}=")).map(str::to_string));
        let state = field("JobState")?;
        let exit = field("ExitCode").unwrap_or_default();
        let (code, signal) = exit.split_once(':').unwrap_or((&exit, "0"));
        let mut s = format!("{state}, exit code {code}");
        if signal != "0" {
            s.push_str(&format!(", signal {signal}"));
        }
        if let Some(r) = field("Reason").filter(|r| r != "None") {
            s.push_str(&format!(" ({r})"));
        }
        Some(s)
    }

    fn cancel(&self, ids: &[String], name: Option<&str>) -> std::result::Result<(), String> {
        if !ids.is_empty() {
            // Unknown (finished and purged) ids make scancel complain; the rest are cancelled.
            let _ = Command::new("scancel").args(ids).stderr(Stdio::null()).status();
        }
        if let Some(n) = name {
            output(Command::new("scancel").arg(format!("--name={n}")))?;
        }
        Ok(())
    }

    fn partitions(&self) -> std::result::Result<Vec<Partition>, String> {
        let text = output(Command::new("sinfo").args(["-h", "-N", "-o", "%P|%c|%m|%l"]))?;
        let mut parts: BTreeMap<String, Partition> = BTreeMap::new();
        for line in text.lines() {
            let f: Vec<&str> = line.split('|').map(str::trim).collect();
            if f.len() < 4 {
                continue;
            }
            let default = f[0].ends_with('*');
            let name = f[0].trim_end_matches('*').to_string();
            let num = |s: &str| s.trim_end_matches('+').parse::<u64>().unwrap_or(0);
            let max_time_min = if f[3] == "infinite" {
                None
            } else {
                crate::resources::parse_time_min(&crate::resources::Scalar::Text(f[3].into())).ok()
            };
            let p = parts.entry(name.clone()).or_insert(Partition { name, default, cpus: 0, mem_mb: 0, max_time_min });
            p.cpus = p.cpus.max(num(f[1]) as u32);
            p.mem_mb = p.mem_mb.max(num(f[2]));
        }
        Ok(parts.into_values().collect())
    }
}

/// How jobs are made.
#[derive(Debug, Clone)]
pub struct SlurmConfig {
    /// The binary the jobs run (absolute).
    pub binary: PathBuf,
    /// The spec snapshot the jobs plan from (absolute, in the store).
    pub snapshot: PathBuf,
    /// Profile applied.
    pub profile: Option<String>,
    /// Registry folder (absolute).
    pub registry: PathBuf,
    /// Further arguments of every job's `mmots run` (the numeric mode).
    pub job_args: Vec<String>,
    /// Name of the run's jobs.
    pub run_name: String,
    /// Resubmissions of a failed instance.
    pub retries: u32,
    /// Factor on time and memory for a resubmission after TIMEOUT or OUT_OF_MEMORY.
    pub grow: f64,
    /// Longest pause between two polls of the queue.
    pub poll_max: Duration,
}

/// The run's record in the store: which job computes which instance.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run (job) name.
    pub run: String,
    /// Spec name.
    pub spec: String,
    /// Profile.
    pub profile: Option<String>,
    /// The spec snapshot.
    pub snapshot: String,
    /// Instance id -> job id and planned key, latest submission.
    pub jobs: BTreeMap<String, RecordedJob>,
}

/// One job of a run record.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedJob {
    /// Job id.
    pub job: String,
    /// Planned key of the instance.
    pub planned: String,
}

/// The job name of spec `spec` (with `profile`) on store `store`: the same for every run of it,
/// so that `mmots cancel SPEC` finds the jobs of a detached run.
pub fn run_name(spec: &str, profile: Option<&str>, store: &Path) -> String {
    let root = std::fs::canonicalize(store).unwrap_or_else(|_| store.to_path_buf());
    let h = crate::key::sha256_hex(root.to_string_lossy().as_bytes());
    match profile {
        Some(p) => format!("mmots.{spec}.{p}.{}", &h[..8]),
        None => format!("mmots.{spec}.{}", &h[..8]),
    }
}

/// The comment a job carries: its planned key and the store it publishes to.
pub fn comment(planned: &str, store: &Path) -> String {
    let root = std::fs::canonicalize(store).unwrap_or_else(|_| store.to_path_buf());
    let h = crate::key::sha256_hex(root.to_string_lossy().as_bytes());
    format!("mmots:{planned}:{}", &h[..8])
}

/// Where run records live.
pub fn record_path(store: &Store, run: &str) -> PathBuf {
    store.root().join("slurm").join("runs").join(format!("{run}.json"))
}

/// Read a run record (none when missing).
pub fn read_record(store: &Store, run: &str) -> Result<Option<RunRecord>> {
    let p = record_path(store, run);
    match std::fs::read(&p) {
        Ok(b) => serde_json::from_slice(&b)
            .map(Some)
            .map_err(|e| Error::Corrupt { path: p, message: format!("not a run record: {e}") }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::Io { path: p, cause: e }),
    }
}

/// Store the spec text under its digest (`slurm/specs/<sha>.yaml`); the path.
pub fn snapshot_spec(store: &Store, text: &str) -> Result<PathBuf> {
    let sha = crate::key::sha256_hex(text.as_bytes());
    let p = store.root().join("slurm").join("specs").join(format!("{sha}.yaml"));
    if !p.exists() {
        write_atomic(&store.root().join("tmp"), &p, text.as_bytes())?;
    }
    Ok(p)
}

/// Where the scheduler writes job `id`'s log.
pub fn log_path(store: &Store, id: &str) -> PathBuf {
    store.root().join("slurm").join("logs").join(format!("{id}.log"))
}

/// The last `n` lines of job `id`'s log.
pub fn log_tail(store: &Store, id: &str, n: usize) -> String {
    let p = log_path(store, id);
    match std::fs::read_to_string(&p) {
        Ok(t) => {
            let lines: Vec<&str> = t.lines().collect();
            let from = lines.len().saturating_sub(n);
            lines[from..].join("\n")
        }
        Err(e) => format!("(no log at {}: {e})", p.display()),
    }
}

/// How an instance ended under Slurm.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SlurmOutcome {
    /// In the store before the run.
    Cached,
    /// Its job finished and the artifact is in the store.
    Ran,
    /// Its job failed: the state, exit code and the log's tail.
    Failed(String),
    /// An input failed.
    Skipped,
    /// The run was interrupted.
    Cancelled,
    /// Submitted and not waited for (`--detach`), with the job id.
    Submitted(String),
}

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

const ACTIVE: &[&str] = &[
    "PENDING",
    "RUNNING",
    "SUSPENDED",
    "COMPLETING",
    "CONFIGURING",
    "REQUEUED",
    "REQUEUE_HOLD",
    "REQUEUE_FED",
    "RESIZING",
    "STOPPED",
    "SIGNALING",
    "STAGE_OUT",
    "RESV_DEL_HOLD",
];

/// Whether a job in this state may still run.
pub fn is_active(state: &str) -> bool {
    ACTIVE.contains(&state)
}

/// One run of a plan on a scheduler.
pub struct SlurmRun<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Kinds by name.
    pub kinds: &'a Kinds,
    /// The store the jobs publish to.
    pub store: &'a Store,
    /// The scheduler.
    pub sched: &'a dyn Scheduler,
    /// How jobs are made.
    pub cfg: &'a SlurmConfig,
    /// Progress display.
    pub progress: &'a dyn Progress,
    /// Set on Ctrl-C or SIGTERM.
    pub cancel: &'a AtomicBool,
    /// The spec as written (with the profile's resources applied to `spec.spec` by the plan),
    /// for errors with file, line and key path.
    pub spec: Option<&'a crate::spec::SpecFile>,
}

#[derive(Debug, Clone)]
struct Active {
    job: String,
    ours: bool,
    attempt: u32,
    request: Request,
}

impl SlurmRun<'_> {
    /// Manifests of the instances in the store now (walking the plan).
    fn stored(&self) -> Vec<Option<Manifest>> {
        crate::run::stored_manifests(self.plan, self.kinds, self.store)
    }

    /// The key of instance `i` when every input is in `stored`.
    fn key_now(&self, i: usize, stored: &[Option<Manifest>]) -> Option<String> {
        crate::run::key_if_stored(self.plan, self.kinds, i, stored)
    }

    /// Refuse, before anything is submitted, requests that no node of their partition meets:
    /// the instance, the field (`cpus`, `memory`, `time`, `partition`) and what is wrong.
    pub fn check_resources(&self, need: &[bool]) -> std::result::Result<(), (usize, &'static str, String)> {
        let parts = self.sched.partitions().map_err(|e| (usize::MAX, "", e))?;
        let default = parts.iter().find(|p| p.default).or(parts.first());
        for (i, inst) in self.plan.instances.iter().enumerate() {
            if !need[i] {
                continue;
            }
            let r = &inst.resources;
            let part = match &r.partition {
                Some(name) => parts.iter().find(|p| &p.name == name).ok_or_else(|| {
                    let known: Vec<&str> = parts.iter().map(|p| p.name.as_str()).collect();
                    (i, "partition", format!("{}: no partition '{name}' (sinfo lists: {})", inst.id, known.join(", ")))
                })?,
                None => default.ok_or_else(|| (i, "partition", "sinfo lists no partition".to_string()))?,
            };
            let beyond = |field, asks: String, has: String| {
                Err((
                    i,
                    field,
                    format!(
                        "{}: asks for {asks}; the largest node of partition {} has {has} (sinfo)",
                        inst.id, part.name
                    ),
                ))
            };
            if r.cpus > part.cpus {
                return beyond("cpus", format!("{} cpus", r.cpus), part.cpus.to_string());
            }
            if r.mem_mb > part.mem_mb {
                return beyond("memory", format!("{} MiB of memory", r.mem_mb), format!("{} MiB", part.mem_mb));
            }
            if let Some(max) = part.max_time_min {
                if r.time_min > max {
                    return Err((
                        i,
                        "time",
                        format!(
                            "{}: asks for {} minutes; partition {} allows {max} (sinfo)",
                            inst.id, r.time_min, part.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn submit_one(
        &self,
        i: usize,
        planned: &[String],
        deps: &[String],
        request: &Request,
        expect_key: Option<&str>,
    ) -> std::result::Result<String, String> {
        let inst = &self.plan.instances[i];
        let c = self.cfg;
        let mut cmd = vec![
            quote(&c.binary.to_string_lossy()),
            "run".into(),
            quote(&c.snapshot.to_string_lossy()),
            "--only".into(),
            quote(&inst.id),
            "--job".into(),
            planned[i].clone(),
            "--store".into(),
            quote(&self.store.root().to_string_lossy()),
            "--registry".into(),
            quote(&c.registry.to_string_lossy()),
        ];
        if let Some(p) = &c.profile {
            cmd.push("--profile".into());
            cmd.push(quote(p));
        }
        if let Some(k) = expect_key {
            cmd.push("--expect-key".into());
            cmd.push(k.into());
        }
        cmd.extend(c.job_args.iter().map(|a| quote(a)));
        let script = format!(
            "#!/bin/sh\n# mmots job: instance {} of {} (planned key {})\nexec {}\n",
            inst.id,
            self.plan.name,
            planned[i],
            cmd.join(" ")
        );
        let logs = self.store.root().join("slurm").join("logs");
        std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
        let mut args = vec![
            format!("--job-name={}", c.run_name),
            format!("--comment={}", comment(&planned[i], self.store.root())),
            format!("--output={}/%j.log", logs.display()),
            "--kill-on-invalid-dep=yes".into(),
        ];
        if !deps.is_empty() {
            args.push(format!("--dependency=afterok:{}", deps.join(":")));
        }
        args.extend(request.sbatch_args());
        self.sched.submit(&script, &args).map_err(|e| format!("{}: {e}", inst.id))
    }

    /// Submit every instance that is not in the store and not already queued or running for
    /// the same planned key, then (unless `detach`) wait for them. Per instance, in plan order.
    pub fn run(&self, detach: bool) -> Result<Vec<SlurmOutcome>> {
        let n = self.plan.instances.len();
        let planned = crate::run::planned_keys(self.plan, self.kinds);
        let stored = self.stored();
        let need: Vec<bool> = stored.iter().map(Option::is_none).collect();
        if let Err((i, field, m)) = self.check_resources(&need) {
            let message = match (self.spec, self.plan.instances.get(i)) {
                (Some(spec), Some(inst)) => {
                    let profiled = spec.with_profile(self.plan.profile.as_deref())?;
                    let path = profiled.resources.origin(&inst.stage, &inst.kind, field);
                    let with = self.plan.profile.as_ref().map(|p| format!(" (with profile {p})")).unwrap_or_default();
                    return Err(Error::Spec(spec.error(&path, format!("{m}{with}; nothing was submitted"))));
                }
                _ => format!("{m}; nothing was submitted"),
            };
            return Err(Error::Stage { instance: self.plan.name.clone(), message });
        }
        let stage_err = |m: String| Error::Stage { instance: self.plan.name.clone(), message: m };
        // One submitter at a time per store: a second one sees the first one's jobs queued.
        let _submitting = self.store.lock("slurm-submit")?;
        // Jobs already queued or running for a planned key on this store.
        let mut queued: BTreeMap<String, String> = BTreeMap::new();
        for j in self.sched.queued().map_err(stage_err)? {
            if let Some(rest) = j.comment.strip_prefix("mmots:") {
                if let Some((pk, _)) = rest.split_once(':') {
                    if j.comment == comment(pk, self.store.root()) {
                        queued.insert(pk.to_string(), j.id);
                    }
                }
            }
        }
        let mut record = read_record(self.store, &self.cfg.run_name)?.unwrap_or_default();
        record.run = self.cfg.run_name.clone();
        record.spec = self.plan.name.clone();
        record.profile = self.plan.profile.clone();
        record.snapshot = self.cfg.snapshot.display().to_string();
        let mut active: BTreeMap<usize, Active> = BTreeMap::new();
        let mut outcome: Vec<Option<SlurmOutcome>> =
            stored.iter().map(|m| m.as_ref().map(|_| SlurmOutcome::Cached)).collect();
        let mut submitted = 0;
        let mut reused = 0;
        let save = |record: &RunRecord| -> Result<()> {
            let bytes = serde_json::to_vec_pretty(record).expect("serialisable");
            write_atomic(&self.store.root().join("tmp"), &record_path(self.store, &record.run), &bytes)
        };
        for i in 0..n {
            if !need[i] {
                continue;
            }
            if self.cancel.load(Ordering::SeqCst) {
                break;
            }
            let inst = &self.plan.instances[i];
            let job = if let Some(j) = queued.get(&planned[i]) {
                reused += 1;
                active.insert(i, Active { job: j.clone(), ours: false, attempt: 0, request: inst.resources.clone() });
                j.clone()
            } else {
                let deps: Vec<String> =
                    inst.inputs.values().flatten().filter_map(|u| active.get(u).map(|a| a.job.clone())).collect();
                // The key is known when every input is stored.
                let expect = self.key_now(i, &stored);
                let id = match self.submit_one(i, &planned, &deps, &inst.resources, expect.as_deref()) {
                    Ok(id) => id,
                    Err(e) => {
                        // Nothing half-submitted is left behind.
                        let ours: Vec<String> = active.values().filter(|a| a.ours).map(|a| a.job.clone()).collect();
                        let _ = self.sched.cancel(&ours, None);
                        let _ = save(&record);
                        return Err(stage_err(format!(
                            "submission failed, the {} job(s) submitted before were cancelled: {e}",
                            ours.len()
                        )));
                    }
                };
                submitted += 1;
                active.insert(i, Active { job: id.clone(), ours: true, attempt: 0, request: inst.resources.clone() });
                id
            };
            record.jobs.insert(inst.id.clone(), RecordedJob { job, planned: planned[i].clone() });
        }
        save(&record)?;
        drop(_submitting);
        self.progress.note(&format!(
            "slurm: {submitted} job(s) submitted, {reused} already queued or running, {} cached; jobs named {}",
            stored.iter().filter(|m| m.is_some()).count(),
            self.cfg.run_name
        ));
        if detach {
            for (i, a) in &active {
                outcome[*i] = Some(SlurmOutcome::Submitted(a.job.clone()));
            }
            return Ok(outcome.into_iter().map(|o| o.unwrap_or(SlurmOutcome::Cancelled)).collect());
        }
        self.progress.begin(active.len());
        self.watch(&planned, &mut active, &mut outcome, &mut record, &save)?;
        Ok(outcome.into_iter().map(|o| o.unwrap_or(SlurmOutcome::Cancelled)).collect())
    }

    fn dependents(&self, of: usize, within: &BTreeMap<usize, Active>) -> Vec<usize> {
        let mut set = BTreeSet::from([of]);
        for (i, inst) in self.plan.instances.iter().enumerate().skip(of + 1) {
            if inst.inputs.values().flatten().any(|u| set.contains(u)) {
                set.insert(i);
            }
        }
        set.remove(&of);
        set.into_iter().filter(|i| within.contains_key(i)).collect()
    }

    fn watch(
        &self,
        planned: &[String],
        active: &mut BTreeMap<usize, Active>,
        outcome: &mut [Option<SlurmOutcome>],
        record: &mut RunRecord,
        save: &dyn Fn(&RunRecord) -> Result<()>,
    ) -> Result<()> {
        let mut pause = Duration::from_secs(1);
        let mut bars: BTreeMap<usize, (Box<dyn StageProgress>, Instant)> = BTreeMap::new();
        while !active.is_empty() {
            if self.cancel.load(Ordering::SeqCst) {
                let ids: Vec<String> = active.values().map(|a| a.job.clone()).collect();
                let _ = self.sched.cancel(&ids, Some(&self.cfg.run_name));
                for i in active.keys() {
                    outcome[*i] = Some(SlurmOutcome::Cancelled);
                }
                self.progress.note(&format!("slurm: interrupted; {} job(s) cancelled", ids.len()));
                return Err(Error::Interrupted(ids.len()));
            }
            let ids: Vec<String> = active.values().map(|a| a.job.clone()).collect();
            let (seen, answered): (BTreeMap<String, JobInfo>, bool) = match self.sched.states(&ids) {
                Ok(v) => (v.into_iter().map(|j| (j.id.clone(), j)).collect(), true),
                Err(e) => {
                    self.progress.note(&format!("slurm: squeue failed, trying again: {e}"));
                    (BTreeMap::new(), false)
                }
            };
            let mut changed = false;
            let mut finished: Vec<(usize, String, Option<JobInfo>)> = Vec::new();
            for (&i, a) in active.iter() {
                match seen.get(&a.job) {
                    Some(j) if is_active(&j.state) => {
                        if j.state == "RUNNING" && !bars.contains_key(&i) {
                            let id = &self.plan.instances[i].id;
                            bars.insert(
                                i,
                                (self.progress.start(&format!("{id} (slurm job {})", a.job), 0), Instant::now()),
                            );
                            changed = true;
                        }
                    }
                    Some(j) => finished.push((i, a.job.clone(), Some(j.clone()))),
                    // Not listed: purged after it finished (MinJobAge); the store says how.
                    None if !answered => {}
                    None => finished.push((i, a.job.clone(), None)),
                }
            }
            if !finished.is_empty() {
                changed = true;
                let stored = self.stored();
                for (i, job, info) in finished {
                    // Resubmitted (after an input's retry) since it was seen: not finished.
                    if active.get(&i).is_none_or(|a| a.job != job) {
                        continue;
                    }
                    let Some(a) = active.remove(&i) else { continue };
                    let inst = &self.plan.instances[i];
                    let elapsed = bars.remove(&i).map(|(_, t)| t.elapsed()).unwrap_or_default();
                    if stored[i].is_some() {
                        self.keep_log(&a.job, stored[i].as_ref().map(|m| m.key.as_str()));
                        outcome[i] = Some(SlurmOutcome::Ran);
                        self.progress.done(&inst.id, &format!("ran (slurm job {})", a.job), elapsed);
                        continue;
                    }
                    let state = info.as_ref().map(|j| j.state.clone()).unwrap_or_else(|| "GONE".into());
                    let reason = info.as_ref().map(|j| j.reason.clone()).unwrap_or_default();
                    let input_failed = inst.inputs.values().flatten().any(|u| {
                        matches!(
                            outcome[*u],
                            Some(SlurmOutcome::Failed(_) | SlurmOutcome::Skipped | SlurmOutcome::Cancelled)
                        )
                    });
                    if input_failed || (state == "CANCELLED" && reason.contains("Dependency")) {
                        outcome[i] = Some(SlurmOutcome::Skipped);
                        self.progress.done(&inst.id, "skipped (an input failed)", elapsed);
                        continue;
                    }
                    let detail = self.sched.detail(&a.job).unwrap_or_else(|| match &info {
                        Some(j) => format!("{}, {}", j.state, j.reason),
                        None => "left the queue without its artifact in the store".into(),
                    });
                    let tail = log_tail(self.store, &a.job, 20);
                    self.keep_log(&a.job, self.key_now(i, &stored).as_deref());
                    if a.attempt < self.cfg.retries {
                        // Resubmit it, and what depends on it (the scheduler cancels those).
                        let grow = matches!(state.as_str(), "TIMEOUT" | "OUT_OF_MEMORY");
                        let request = if grow { a.request.grown(self.cfg.grow) } else { a.request.clone() };
                        let deps_of = self.dependents(i, active);
                        let cancel_ids: Vec<String> = deps_of.iter().map(|d| active[d].job.clone()).collect();
                        let _ = self.sched.cancel(&cancel_ids, None);
                        let mut chain = vec![(i, Active { request, attempt: a.attempt + 1, ..a.clone() })];
                        for d in deps_of {
                            let old = active.remove(&d).expect("listed");
                            chain.push((d, old));
                        }
                        self.progress.note(&format!(
                            "slurm: {} failed ({detail}); resubmitting, attempt {} of {}",
                            inst.id,
                            a.attempt + 2,
                            self.cfg.retries + 1
                        ));
                        for (k, old) in chain {
                            let deps: Vec<String> = self.plan.instances[k]
                                .inputs
                                .values()
                                .flatten()
                                .filter_map(|u| active.get(u).map(|x| x.job.clone()))
                                .collect();
                            let id = self.submit_one(k, planned, &deps, &old.request, None).map_err(|m| {
                                Error::Stage { instance: self.plan.instances[k].id.clone(), message: m }
                            })?;
                            record.jobs.insert(
                                self.plan.instances[k].id.clone(),
                                RecordedJob { job: id.clone(), planned: planned[k].clone() },
                            );
                            active.insert(k, Active { job: id, ours: true, ..old });
                        }
                        save(record)?;
                        continue;
                    }
                    let msg = format!(
                        "slurm job {}: {detail}; log {}:\n{tail}",
                        a.job,
                        log_path(self.store, &a.job).display()
                    );
                    self.progress.done(&inst.id, &format!("failed (slurm job {}: {detail})", a.job), elapsed);
                    outcome[i] = Some(SlurmOutcome::Failed(msg));
                    // Its dependents can never run: cancel them now rather than wait for the
                    // scheduler to notice.
                    let deps_of = self.dependents(i, active);
                    let ids: Vec<String> = deps_of.iter().map(|d| active[d].job.clone()).collect();
                    let _ = self.sched.cancel(&ids, None);
                    for d in deps_of {
                        active.remove(&d);
                        outcome[d] = Some(SlurmOutcome::Skipped);
                        self.progress.done(&self.plan.instances[d].id, "skipped (an input failed)", Duration::ZERO);
                    }
                }
            }
            if active.is_empty() {
                break;
            }
            if changed {
                pause = Duration::from_secs(1);
            } else {
                pause = (pause.mul_f64(1.5)).min(self.cfg.poll_max);
            }
            // Sleep in small steps so that Ctrl-C is answered at once.
            let until = Instant::now() + pause;
            while Instant::now() < until && !self.cancel.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        Ok(())
    }

    /// Link job `id`'s log under the instance's key (`slurm/logs/by-key/<key>/<id>.log`).
    fn keep_log(&self, id: &str, key: Option<&str>) {
        let Some(key) = key else { return };
        let src = log_path(self.store, id);
        let dir = self.store.root().join("slurm").join("logs").join("by-key").join(key);
        if std::fs::create_dir_all(&dir).is_ok() {
            let _ = std::fs::hard_link(&src, dir.join(format!("{id}.log")));
        }
    }
}
