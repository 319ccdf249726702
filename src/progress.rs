//! Progress of a batch run on stderr: a bar with rate and ETA on a terminal, a plain log line
//! every 30 s otherwise (cluster logs), nothing with `--quiet`.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

const LOG_EVERY: Duration = Duration::from_secs(30);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Quiet,
    Bar,
    Log,
}

pub struct Progress {
    mode: Mode,
    objects: usize,
}

/// Progress through one object's grasps.
pub struct ObjectProgress {
    mode: Mode,
    label: String,
    todo: usize,
    started: Instant,
    last_log: Instant,
    bar: Option<ProgressBar>,
}

impl Progress {
    pub fn new(quiet: bool, objects: usize) -> Self {
        let mode = match (quiet, std::io::stderr().is_terminal()) {
            (true, _) => Mode::Quiet,
            (false, true) => Mode::Bar,
            (false, false) => Mode::Log,
        };
        Progress { mode, objects }
    }

    /// Starts object number `n` (0-based) with `todo` grasps to simulate.
    pub fn object(&self, n: usize, name: &str, todo: usize) -> ObjectProgress {
        let label = format!("[{}/{}] {name}", n + 1, self.objects);
        let bar = (self.mode == Mode::Bar && todo > 0).then(|| {
            let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {per_sec} ETA {eta}")
                .expect("valid template")
                .progress_chars("=> ");
            ProgressBar::new(todo as u64).with_style(style).with_prefix(label.clone())
        });
        let now = Instant::now();
        ObjectProgress { mode: self.mode, label, todo, started: now, last_log: now, bar }
    }

    /// A line that is always shown unless quiet (object finished, object failed).
    pub fn line(&self, text: &str) {
        if self.mode != Mode::Quiet {
            eprintln!("{text}");
        }
    }
}

impl ObjectProgress {
    /// The bar, for workers to tick as grasps finish (thread-safe).
    pub fn bar(&self) -> Option<&ProgressBar> {
        self.bar.as_ref()
    }

    /// After each written batch: `done` of the object's `todo` grasps are simulated.
    pub fn batch_done(&mut self, done: usize) {
        if self.mode != Mode::Log || self.last_log.elapsed() < LOG_EVERY {
            return;
        }
        self.last_log = Instant::now();
        let rate = done as f64 / self.started.elapsed().as_secs_f64();
        let eta = (self.todo - done) as f64 / rate.max(1e-9);
        eprintln!("{}: {done}/{} grasps, {rate:.1} grasps/s, ETA {eta:.0} s", self.label, self.todo);
    }

    /// The object's closing line, with its rate.
    pub fn finish(self, summary: &str, simulated: usize) -> String {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        let rate = simulated as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        format!("{} {summary} ({simulated} simulated, {rate:.1} grasps/s)", self.label)
    }
}
