//! The worker's side of the protocol of [`crate::worker`]: read one request, run it with the
//! kinds that hold the real implementations, answer on stdout.

use std::io::Write;
use std::sync::atomic::AtomicBool;

use crate::kinds::Kinds;
use crate::progress::StageProgress;
use crate::stage::{StageContext, StageError};
use crate::worker::{Reply, Request};

struct Reporter<'a>(&'a std::sync::Mutex<std::fs::File>);

impl StageProgress for Reporter<'_> {
    fn inc(&self, n: u64, msg: &str) {
        send(self.0, &Reply::Progress(n, msg.to_string()));
    }
}

fn send(out: &std::sync::Mutex<std::fs::File>, r: &Reply) {
    let mut line = serde_json::to_vec(r).expect("serialisable");
    line.push(b'\n');
    let mut f = out.lock().unwrap_or_else(|e| e.into_inner());
    let _ = f.write_all(&line).and_then(|()| f.flush());
}

/// The worker's side, when it cannot run anything: answer the runner with `why`.
pub fn refuse(why: &str) {
    let mut line = serde_json::to_vec(&Reply::Error(StageError::new(why))).expect("serialisable");
    line.push(b'\n');
    let mut out = std::io::stdout();
    let _ = out.write_all(&line).and_then(|()| out.flush());
}

/// The worker's side: read one [`Request`] from stdin, run it with `kinds` (which must hold the
/// real implementation of its kind), answer on stdout. Whatever the stage writes to stdout goes
/// to stderr instead, so it cannot break the protocol. `cancel` is the flag the worker's signal
/// handler sets. Returns whether the stage succeeded.
pub fn serve(kinds: &Kinds, cancel: &AtomicBool) -> bool {
    use std::os::fd::FromRawFd;
    // SAFETY: duplicate stdout for the protocol, then point fd 1 at stderr; both fds are ours.
    let proto = unsafe {
        let fd = libc::dup(1);
        if fd < 0 || libc::dup2(2, 1) < 0 {
            eprintln!("worker: cannot set up its output: {}", std::io::Error::last_os_error());
            return false;
        }
        std::fs::File::from_raw_fd(fd)
    };
    let out = std::sync::Mutex::new(proto);
    let mut body = String::new();
    let result = std::io::Read::read_to_string(&mut std::io::stdin(), &mut body)
        .map_err(|e| StageError::new(format!("worker: reading the request: {e}")))
        .and_then(|_| {
            serde_json::from_str::<Request>(&body).map_err(|e| StageError::new(format!("worker: the request: {e}")))
        })
        .and_then(|req| {
            let kind =
                kinds.get(&req.kind).ok_or_else(|| StageError::new(format!("worker: no kind named '{}'", req.kind)))?;
            let reporter = Reporter(&out);
            let ctx = StageContext {
                instance: &req.instance,
                params: &req.params,
                seed: req.seed,
                inputs: req.inputs.clone(),
                out_dir: &req.out_dir,
                progress: &reporter,
                cancel,
                checkpoint: &req.checkpoint,
            };
            kind.run(&ctx)
        });
    let ok = result.is_ok();
    send(
        &out,
        &match result {
            Ok(o) => Reply::Output(o),
            Err(e) => Reply::Error(e),
        },
    );
    ok
}
