//! `mmots run --executor slurm` against a real single-node Slurm, started by `scripts/slurm
//! start` (Debian's packages, installed when missing; no accounting). Without Slurm (the
//! script cannot start it: not root, no package mirror) every test says so and passes
//! without checking anything. The tests share the one node, so they run one at a time.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The cluster's `SLURM_CONF`, or why there is none.
fn cluster() -> &'static Result<String, String> {
    static C: OnceLock<Result<String, String>> = OnceLock::new();
    C.get_or_init(|| {
        let o = Command::new(root().join("scripts/slurm")).arg("start").output().map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr).trim().to_string());
        }
        let env = Command::new(root().join("scripts/slurm")).arg("env").output().map_err(|e| e.to_string())?;
        let line = String::from_utf8_lossy(&env.stdout);
        Ok(line.trim().trim_start_matches("export SLURM_CONF=").to_string())
    })
}

/// One test at a time on the one node; `None` (after saying why) when there is no Slurm.
fn serial() -> Option<std::sync::MutexGuard<'static, ()>> {
    static M: Mutex<()> = Mutex::new(());
    let g = M.lock().unwrap_or_else(|e| e.into_inner());
    match cluster() {
        Ok(_) => Some(g),
        Err(why) => {
            eprintln!("SKIPPED: scripts/slurm could not start a Slurm cluster here: {why}");
            None
        }
    }
}

struct Ws {
    dir: tempfile::TempDir,
}

impl Ws {
    fn new() -> Self {
        let ws = Self { dir: tempfile::tempdir().unwrap() };
        std::fs::copy(root().join("experiments/smoke.yaml"), ws.path("smoke.yaml")).unwrap();
        ws
    }
    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
    fn cmd(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mmots"));
        c.current_dir(self.dir.path())
            .args(args)
            .env_remove("MMOTS_STORE")
            .env_remove("MMOTS_REGISTRY")
            .env_remove("MMOTS_TEST_FAIL");
        if let Ok(conf) = cluster() {
            c.env("SLURM_CONF", conf);
        }
        c
    }
    fn run(&self, args: &[&str]) -> Output {
        self.cmd(args).output().unwrap()
    }
    fn ok(&self, args: &[&str]) -> (String, String) {
        let o = self.run(args);
        let (out, err) =
            (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned());
        assert!(o.status.success(), "mmots {args:?} failed:\n{out}\n{err}");
        (out, err)
    }
    fn spawn(&self, args: &[&str]) -> Child {
        self.cmd(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
    }
}

const SLURM: &[&str] = &["run", "smoke.yaml", "--profile", "tiny", "--executor", "slurm", "--poll-max", "2"];

fn slurm_env(c: &mut Command) -> &mut Command {
    if let Ok(conf) = cluster() {
        c.env("SLURM_CONF", conf);
    }
    c
}

/// Jobs of the run name `name` in `states` (squeue -t).
fn jobs_named(name: &str, states: &str) -> Vec<String> {
    let o = slurm_env(Command::new("squeue").args(["-h", "-t", states, "-o", "%i", "--name", name])).output().unwrap();
    String::from_utf8_lossy(&o.stdout).lines().map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).collect()
}

/// The run name of the smoke spec's tiny profile on `ws`'s store.
fn run_name(ws: &Ws) -> String {
    let store = std::fs::canonicalize(ws.path(".mmots")).unwrap();
    let rec = std::fs::read_dir(store.join("slurm/runs")).unwrap().next().unwrap().unwrap().path();
    rec.file_stem().unwrap().to_string_lossy().into_owned()
}

/// "N job(s) submitted" from a submitter's progress lines.
fn submitted(err: &str) -> usize {
    let line =
        err.lines().find(|l| l.contains("job(s) submitted")).unwrap_or_else(|| panic!("no submission line:\n{err}"));
    let after = line.split("slurm: ").nth(1).unwrap();
    after.split_whitespace().next().unwrap().parse().unwrap()
}

/// The partition set DOWN, so that the run's jobs are queued but not started (PENDING,
/// PartitionDown) until this is dropped.
struct Blocker;

impl Blocker {
    fn new() -> Self {
        let partition = |state: &str| {
            let ok =
                slurm_env(Command::new("scontrol").args(["update", "PartitionName=debug", &format!("State={state}")]))
                    .status()
                    .unwrap()
                    .success();
            assert!(ok, "scontrol update PartitionName=debug State={state}");
        };
        partition("DOWN");
        Self
    }
}

impl Drop for Blocker {
    fn drop(&mut self) {
        let _ = slurm_env(Command::new("scontrol").args(["update", "PartitionName=debug", "State=UP"])).status();
    }
}

fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
    let t = Instant::now();
    while !f() {
        assert!(t.elapsed() < Duration::from_secs(60), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn output_of(child: Child) -> (bool, String, String) {
    let o = child.wait_with_output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn smoke_through_slurm_gives_the_local_lockfile() {
    let Some(_g) = serial() else { return };
    let local = Ws::new();
    local.ok(&["run", "smoke.yaml", "--profile", "tiny", "--quiet"]);
    let ws = Ws::new();
    let (out, err) = ws.ok(SLURM);
    assert_eq!(submitted(&err), 10, "{err}");
    assert!(out.contains("10 ran, 0 cached, 0 failed"), "{out}");
    assert_eq!(
        std::fs::read(ws.path("smoke.tiny.lock")).unwrap(),
        std::fs::read(local.path("smoke.tiny.lock")).unwrap(),
        "the Slurm run's lockfile differs from the local one"
    );
    assert!(ws.ok(&["datasets", "list"]).0.contains("smoke-scripted"), "the submitter registered the data set");
    // Each job's log, under its key too.
    let by_key = ws.path(".mmots/slurm/logs/by-key");
    assert_eq!(std::fs::read_dir(by_key).unwrap().count(), 10);
    // Warm: nothing is submitted.
    let (out, err) = ws.ok(SLURM);
    assert_eq!(submitted(&err), 0, "{err}");
    assert!(out.contains("0 ran, 10 cached"), "{out}");
}

#[test]
fn a_failed_job_fails_its_instance_skips_its_dependents_and_shows_its_log() {
    let Some(_g) = serial() else { return };
    let ws = Ws::new();
    let o = ws.cmd(SLURM).env("MMOTS_TEST_FAIL", "scenario").output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(!o.status.success(), "{out}\n{err}");
    assert!(err.contains("1 stage instance(s) failed; first: scenario: slurm job"), "{err}");
    assert!(err.contains("FAILED, exit code 1"), "the job's state and exit code: {err}");
    assert!(err.contains("failing on purpose (MMOTS_TEST_FAIL=scenario)"), "the log's tail: {err}");
    assert_eq!(out.matches("skipped (an input failed)").count(), 9, "{out}");
    assert!(jobs_named(&run_name(&ws), "PENDING,RUNNING").is_empty(), "no job of the run is left queued");
    let st = ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]).0;
    assert!(st.contains("0 cached, 10 would run"), "nothing partial entered the store:\n{st}");
    // A retry succeeds when the fault happens once.
    let o = ws.cmd(&[SLURM, &["--retries", "1"]].concat()).env("MMOTS_TEST_FAIL", "scenario:once").output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{out}\n{err}");
    assert!(err.contains("resubmitting, attempt 2 of 2"), "{err}");
    assert!(out.contains("10 ran, 0 cached, 0 failed"), "{out}");
}

#[test]
fn detach_status_kill_resume_interrupt_and_cancel() {
    let Some(_g) = serial() else { return };
    let ws = Ws::new();
    let blocker = Blocker::new();
    // Detached: submits and exits; status shows the queued jobs.
    let (out, err) = ws.ok(&[SLURM, &["--detach"]].concat());
    assert_eq!(submitted(&err), 10, "{err}");
    assert!(out.contains("submitted; `mmots status"), "{out}");
    let name = run_name(&ws);
    assert_eq!(jobs_named(&name, "PENDING").len(), 10);
    let st = ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]).0;
    assert_eq!(st.matches("PENDING").count(), 10, "{st}");
    // A local run would do the queued work twice: it refuses.
    let o = ws.run(&["run", "smoke.yaml", "--profile", "tiny"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("10 instance(s) of smoke.yaml are queued or running on Slurm"),
        "{err}"
    );
    // A waiting submitter finds them queued and submits nothing; SIGKILL it.
    let mut waiting = ws.spawn(SLURM);
    std::thread::sleep(Duration::from_secs(3));
    waiting.kill().unwrap();
    let (_, _, err) = output_of(waiting);
    assert_eq!(submitted(&err), 0, "the second submitter found the detached jobs:\n{err}");
    assert_eq!(jobs_named(&name, "PENDING").len(), 10, "killing a submitter leaves its jobs");
    // Another one, interrupted with SIGINT: it cancels the run's jobs.
    let waiting = ws.spawn(SLURM);
    std::thread::sleep(Duration::from_secs(3));
    Command::new("kill").args(["-INT", &waiting.id().to_string()]).status().unwrap();
    let (ok, _, err) = output_of(waiting);
    assert!(!ok, "an interrupted run exits non-zero:\n{err}");
    assert_eq!(submitted(&err), 0, "{err}");
    assert!(err.contains("interrupted"), "{err}");
    wait_for("the cancelled jobs to leave the queue", || jobs_named(&name, "PENDING,RUNNING").is_empty());
    // Detach again, `mmots cancel` empties the queue.
    let (_, err) = ws.ok(&[SLURM, &["--detach"]].concat());
    assert_eq!(submitted(&err), 10, "{err}");
    let out = ws.ok(&["cancel", "smoke.yaml", "--profile", "tiny"]).0;
    assert!(out.contains("cancelled 10 job(s)"), "{out}");
    wait_for("`mmots cancel` to empty the queue", || jobs_named(&name, "PENDING,RUNNING").is_empty());
    // Detach, kill nothing, free the node: a waiting submitter completes the detached jobs.
    let (_, err) = ws.ok(&[SLURM, &["--detach"]].concat());
    assert_eq!(submitted(&err), 10, "{err}");
    drop(blocker);
    let (out, err) = ws.ok(SLURM);
    assert_eq!(submitted(&err), 0, "{err}");
    assert!(out.contains("0 failed"), "{out}");
    assert!(ws.ok(&["status", "smoke.yaml", "--profile", "tiny"]).0.contains("10 cached, 0 would run"));
}

#[test]
fn two_submitters_at_once_submit_each_instance_once() {
    let Some(_g) = serial() else { return };
    let ws = Ws::new();
    let a = ws.spawn(SLURM);
    let b = ws.spawn(SLURM);
    let (ok_a, out_a, err_a) = output_of(a);
    let (ok_b, out_b, err_b) = output_of(b);
    assert!(ok_a && ok_b, "{out_a}\n{err_a}\n{out_b}\n{err_b}");
    assert_eq!(submitted(&err_a) + submitted(&err_b), 10, "{err_a}\n{err_b}");
    let all = jobs_named(&run_name(&ws), "all");
    assert_eq!(all.len(), 10, "ten jobs in all: {all:?}");
}

#[test]
fn requests_beyond_the_nodes_are_refused_before_submitting() {
    let Some(_g) = serial() else { return };
    let ws = Ws::new();
    let spec = std::fs::read_to_string(ws.path("smoke.yaml")).unwrap();
    std::fs::write(ws.path("smoke.yaml"), format!("{spec}resources:\n  kinds:\n    evaluate: {{cpus: 4096}}\n"))
        .unwrap();
    let o = ws.run(SLURM);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("asks for 4096 cpus; the largest node of partition debug has"), "{err}");
    assert!(
        err.contains("smoke.yaml:") && err.contains("resources.kinds.evaluate.cpus"),
        "file, line, key path: {err}"
    );
    assert!(
        !ws.path(".mmots/slurm/runs").exists() || std::fs::read_dir(ws.path(".mmots/slurm/runs")).unwrap().count() == 0
    );
    std::fs::write(ws.path("smoke.yaml"), format!("{spec}resources:\n  all: {{time: forever}}\n")).unwrap();
    let err = String::from_utf8_lossy(&ws.run(SLURM).stderr).into_owned();
    assert!(err.contains("smoke.yaml:") && err.contains("resources.all.time") && err.contains("'forever'"), "{err}");
}

#[test]
fn a_job_refuses_to_run_under_another_planned_key() {
    // No cluster needed: this is what a job does when the binary changed while it waited.
    let ws = Ws::new();
    let o = ws.run(&["run", "smoke.yaml", "--profile", "tiny", "--only", "scenario", "--job", "00ff"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("plans another key than the submitter did: submitted 00ff"), "{err}");
    assert!(!ws.path(".mmots/actions").exists(), "nothing ran");
}

#[test]
fn a_training_cancelled_mid_way_is_resubmitted_and_resumes_with_the_same_bytes() {
    let Some(_g) = serial() else { return };
    let local = Ws::new();
    let training = common::RESUMABLE.replace("episodes: 48,", "episodes: 96,");
    assert_ne!(training, common::RESUMABLE);
    std::fs::write(local.path("ck.yaml"), &training).unwrap();
    local.ok(&["run", "ck.yaml", "--quiet"]);
    let ws = Ws::new();
    std::fs::write(ws.path("ck.yaml"), &training).unwrap();
    let args = ["run", "ck.yaml", "--executor", "slurm", "--poll-max", "1", "--retries", "1"];
    let child =
        ws.cmd(&args).env("MMOTS_CHECKPOINT_SECS", "0").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    // Once the training has checkpointed past its first selection, cancel its job (SIGTERM,
    // as at a time limit or a preemption).
    let episodes_done = || common::checkpointed_episodes(&ws.path(".mmots"));
    wait_for("a checkpoint", || episodes_done() >= 15);
    let running = jobs_named(&run_name(&ws), "RUNNING");
    assert_eq!(running.len(), 1, "{running:?}");
    slurm_env(Command::new("scancel").arg(&running[0])).status().unwrap();
    let (ok, out, err) = output_of(child);
    assert!(ok, "{out}\n{err}");
    assert!(err.contains("resubmitting, attempt 2 of 2"), "{err}");
    assert_eq!(
        std::fs::read_to_string(ws.path("ck.lock")).unwrap(),
        std::fs::read_to_string(local.path("ck.lock")).unwrap(),
        "the resumed training's artifact differs from the uninterrupted one"
    );
    let logs: String = std::fs::read_dir(ws.path(".mmots/slurm/logs"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect();
    assert!(logs.contains("cancelled; checkpoint after"), "the cancelled job checkpointed:\n{logs}");
    assert!(logs.contains("resuming from the checkpoint"), "the second job resumed:\n{logs}");
}
