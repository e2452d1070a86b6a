//! The kinds of the binary, and the worker that runs the isolated ones.

use super::*;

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
pub(crate) fn worker_program() -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("mmots"));
    exe.with_file_name("mmots-worker")
}

/// The worker that runs isolated instances in numeric mode `mode`.
pub(crate) fn worker(mode: Mode) -> mmots_pipeline::Worker {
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
    let out = w
        .command()
        .args(["numeric", "--numeric", &mode.to_string()])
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
