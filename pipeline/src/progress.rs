//! Progress of a run: indicatif bars on a terminal (one per running stage, with its units,
//! rate and ETA, and one for the whole run), plain log lines otherwise, nothing with `--quiet`.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Progress of one running stage.
pub trait StageProgress: Send + Sync {
    /// Add `n` units done; `msg` says what (e.g. the last episode's reward).
    fn inc(&self, n: u64, msg: &str);
}

/// Progress of a run.
pub trait Progress: Send + Sync {
    /// A run of `total` instances begins.
    fn begin(&self, total: usize);
    /// An instance starts running, with `units` of work.
    fn start(&self, id: &str, units: u64) -> Box<dyn StageProgress>;
    /// An instance is done: `outcome` is "ran", "cached", "failed"...
    fn done(&self, id: &str, outcome: &str, elapsed: Duration);
    /// A line of information.
    fn note(&self, msg: &str);
}

/// Choose the reporter: nothing when quiet, bars on a terminal, plain lines otherwise.
pub fn reporter(quiet: bool) -> Box<dyn Progress> {
    if quiet {
        Box::new(Quiet)
    } else if std::io::stderr().is_terminal() {
        Box::new(Bars::new())
    } else {
        Box::new(Lines::default())
    }
}

/// Reports nothing.
pub struct Quiet;

struct NoStage;

impl StageProgress for NoStage {
    fn inc(&self, _: u64, _: &str) {}
}

impl Progress for Quiet {
    fn begin(&self, _: usize) {}
    fn start(&self, _: &str, _: u64) -> Box<dyn StageProgress> {
        Box::new(NoStage)
    }
    fn done(&self, _: &str, _: &str, _: Duration) {}
    fn note(&self, _: &str) {}
}

/// Plain lines on stderr, for logs and CI.
#[derive(Default)]
pub struct Lines {
    /// (done, total) instances.
    count: Mutex<(usize, usize)>,
}

struct LineStage {
    id: String,
    units: u64,
    done: Mutex<(u64, u64, Instant)>,
}

impl StageProgress for LineStage {
    fn inc(&self, n: u64, msg: &str) {
        let mut d = self.done.lock().unwrap_or_else(|e| e.into_inner());
        d.0 += n;
        // At most one line every 10 % or every 10 s.
        let pct = (d.0 * 10).checked_div(self.units).unwrap_or(0);
        if pct > d.1 || d.2.elapsed() > Duration::from_secs(10) {
            d.1 = pct;
            d.2 = Instant::now();
            eprintln!("[mmots] {} {}/{} {msg}", self.id, d.0, self.units);
        }
    }
}

impl Progress for Lines {
    fn begin(&self, total: usize) {
        *self.count.lock().unwrap_or_else(|e| e.into_inner()) = (0, total);
        eprintln!("[mmots] {total} stage instance(s)");
    }
    fn start(&self, id: &str, units: u64) -> Box<dyn StageProgress> {
        eprintln!("[mmots] {id} started");
        Box::new(LineStage { id: id.into(), units, done: Mutex::new((0, 0, Instant::now())) })
    }
    fn done(&self, id: &str, outcome: &str, elapsed: Duration) {
        let mut c = self.count.lock().unwrap_or_else(|e| e.into_inner());
        c.0 += 1;
        eprintln!("[mmots] {id} {outcome} ({:.2} s) [{}/{} done]", elapsed.as_secs_f64(), c.0, c.1);
    }
    fn note(&self, msg: &str) {
        eprintln!("[mmots] {msg}");
    }
}

/// indicatif bars.
pub struct Bars {
    multi: MultiProgress,
    total: Mutex<Option<ProgressBar>>,
}

impl Bars {
    fn new() -> Self {
        Self { multi: MultiProgress::new(), total: Mutex::new(None) }
    }
}

struct BarStage(ProgressBar);

impl StageProgress for BarStage {
    fn inc(&self, n: u64, msg: &str) {
        self.0.inc(n);
        self.0.set_message(msg.to_string());
    }
}

impl Drop for BarStage {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

impl Progress for Bars {
    fn begin(&self, total: usize) {
        let b = self.multi.add(ProgressBar::new(total as u64));
        b.set_style(
            ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} stages {elapsed}")
                .expect("template")
                .progress_chars("=> "),
        );
        b.set_prefix("run");
        *self.total.lock().unwrap_or_else(|e| e.into_inner()) = Some(b);
    }
    fn start(&self, id: &str, units: u64) -> Box<dyn StageProgress> {
        let b = self.multi.add(ProgressBar::new(units));
        b.set_style(
            ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} {per_sec} eta {eta} {msg}")
                .expect("template")
                .progress_chars("=> "),
        );
        b.set_prefix(id.to_string());
        Box::new(BarStage(b))
    }
    fn done(&self, id: &str, outcome: &str, elapsed: Duration) {
        if let Some(t) = self.total.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
            t.inc(1);
        }
        if outcome != "cached" {
            let _ = self.multi.println(format!("{id} {outcome} ({:.2} s)", elapsed.as_secs_f64()));
        }
    }
    fn note(&self, msg: &str) {
        let _ = self.multi.println(msg);
    }
}
