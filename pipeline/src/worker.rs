//! A worker process for the kinds that must not run in the process that plans: a kind whose
//! code links a heavy native library (libtorch) declares [`StageKind::isolated`], and the
//! runner hands its instances to the program set with [`crate::Kinds::with_worker`], one process per
//! instance. The planning process then never loads that library, and the worker starts with the
//! environment the library reads at load time (its numeric settings) instead of re-executing.
//!
//! The protocol is private to the two ends, built from this module and [`crate::serve`] (the
//! worker's side): the runner writes a
//! [`Request`] as one JSON document on the worker's stdin and closes it; the worker answers on
//! the stdout it was started with, one JSON object a line (`{"progress": [units, message]}`, then
//! one `{"output": ...}` or `{"error": ...}`), and sends whatever the stage prints to stderr.
//! A cancelled run sends the worker SIGTERM (the stage sees its cancel flag and stops); a
//! runner that dies takes its worker with it (SIGKILL on the parent's death), as an in-process
//! stage would die, so a rerun never finds a worker still writing its scratch folder.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::progress::StageProgress;
use crate::stage::{InputArtifact, StageError, StageOutput};

/// The program that runs isolated instances, and the environment it starts with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Worker {
    /// The executable.
    pub program: PathBuf,
    /// Arguments before the request (e.g. a subcommand).
    pub args: Vec<String>,
    /// Variables set (`Some`) or removed (`None`) in its environment.
    pub env: Vec<(String, Option<String>)>,
}

/// One instance to run, as the worker receives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// The kind's name.
    pub kind: String,
    /// The instance id.
    pub instance: String,
    /// Resolved parameters.
    pub params: Value,
    /// The instance's seed.
    pub seed: u64,
    /// Inputs by name.
    pub inputs: BTreeMap<String, Vec<InputArtifact>>,
    /// Where the outputs go.
    pub out_dir: PathBuf,
    /// The instance's checkpoint folder.
    pub checkpoint: PathBuf,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Reply {
    Progress(u64, String),
    Output(StageOutput),
    Error(StageError),
}

impl Worker {
    /// The program with its environment (no arguments yet), for any command of the worker.
    pub fn command(&self) -> Command {
        let mut cmd = Command::new(&self.program);
        for (k, v) in &self.env {
            match v {
                Some(v) => cmd.env(k, v),
                None => cmd.env_remove(k),
            };
        }
        cmd
    }

    /// Run `req` in a fresh worker process, reporting its progress to `progress` and sending it
    /// SIGTERM once `cancel` is set.
    pub fn run(
        &self,
        req: &Request,
        progress: &dyn StageProgress,
        cancel: &AtomicBool,
    ) -> Result<StageOutput, StageError> {
        let mut cmd = self.command();
        cmd.args(&self.args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::inherit());
        #[cfg(target_os = "linux")]
        {
            use std::os::unix::process::CommandExt;
            // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
            unsafe {
                cmd.pre_exec(|| {
                    if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        let what = self.program.display().to_string();
        let mut child = cmd.spawn().map_err(|e| format!("cannot start the worker {what}: {e}"))?;
        let mut stdin = child.stdin.take().expect("piped");
        let body = serde_json::to_vec(req).expect("serialisable");
        let wrote = stdin.write_all(&body).and_then(|()| stdin.flush());
        drop(stdin);
        let stdout = child.stdout.take().expect("piped");
        let (tx, rx) = std::sync::mpsc::channel::<std::io::Result<String>>();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let end = line.is_err();
                if tx.send(line).is_err() || end {
                    return;
                }
            }
        });
        let mut result: Option<Result<StageOutput, StageError>> = None;
        let mut signalled = false;
        loop {
            if cancel.load(Ordering::Relaxed) && !signalled {
                signalled = true;
                // SAFETY: kill on our own child's pid.
                unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            }
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok(Ok(line)) => match serde_json::from_str::<Reply>(&line) {
                    Ok(Reply::Progress(n, msg)) => progress.inc(n, &msg),
                    Ok(Reply::Output(o)) => result = Some(Ok(o)),
                    Ok(Reply::Error(e)) => result = Some(Err(e)),
                    Err(e) => result = Some(Err(format!("the worker {what} answered '{line}': {e}").into())),
                },
                Ok(Err(e)) => {
                    result.get_or_insert(Err(format!("reading the worker {what}: {e}").into()));
                    break;
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        let status = child.wait().map_err(|e| format!("waiting for the worker {what}: {e}"))?;
        if let Err(e) = wrote {
            result.get_or_insert(Err(format!("sending the request to the worker {what}: {e}").into()));
        }
        match result {
            Some(r) => r,
            None if signalled => Err(StageError::cancelled()),
            None => Err(format!("the worker {what} ended ({status}) without an answer").into()),
        }
    }
}
