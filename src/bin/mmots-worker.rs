//! `mmots-worker`: the process in which the stages that compute with libtorch run (trainings,
//! and rollouts and evaluations of trained policies). `mmots`, which never links libtorch,
//! starts one per such instance with the numeric mode's variables already set (MKL and ATen
//! read them when libtorch loads) and talks to it through `mmots_pipeline::serve`. Not meant
//! to be started by hand.
//!
//! - `mmots-worker stage`: read one request on stdin, run it, answer on stdout.
//! - `mmots-worker numeric [--numeric MODE]`: the environment read back, and the identity a
//!   key carries, as JSON.

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use mmots_train::numeric::{self, Mode};

static CANCEL: AtomicBool = AtomicBool::new(false);

fn mode(args: &[String]) -> Result<Mode, String> {
    let flag = match args {
        [] => None,
        [f, m] if f == "--numeric" => Some(m.parse::<Mode>()?),
        other => return Err(format!("unexpected arguments {other:?}")),
    };
    Mode::choose(flag)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = args.split_first().map(|(c, r)| (c.as_str(), r)).unwrap_or(("", &[]));
    let result = match cmd {
        "stage" => {
            // Ctrl-C reaches the whole process group; `mmots` sends SIGTERM when its run is
            // cancelled: either way the stage sees the flag and stops (a training checkpoints).
            let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::SeqCst));
            match mode(rest).and_then(numeric::check) {
                Ok(_) => {
                    let ok = mmots_pipeline::serve::serve(&mmots_train::kinds(), &CANCEL);
                    return if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE };
                }
                Err(e) => {
                    mmots_pipeline::serve::refuse(&e);
                    return ExitCode::FAILURE;
                }
            }
        }
        "numeric" => mode(rest).and_then(|m| {
            let env = numeric::check(m)?;
            let key = m.identity(env.mkl_auto_branch.as_deref());
            let out = serde_json::json!({"environment": env, "key": key});
            println!("{}", serde_json::to_string_pretty(&out).expect("serialisable"));
            Ok(())
        }),
        other => {
            Err(format!("unknown command '{other}': this is mmots's worker (`stage` or `numeric`), started by mmots"))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
