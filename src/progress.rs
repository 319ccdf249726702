//! Progress of a run on stderr: one bar over all grasps with rate and ETA on a terminal, a plain
//! log line every 30 s otherwise (cluster logs), a line per finished object in both; nothing but
//! errors with `--quiet`. Several objects are in flight at once, so the bar counts grasps of the
//! run, not of one object. Until every object is prepared the run's total is not known: the bar
//! then reads "≈" before a total estimated from the objects prepared, and exact once all are.
//! No ETA is shown before a grasp has given a rate. The cold stages' notices (crate::notice)
//! print above the bar while it is drawn.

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
    prepared: usize,
    written: usize,
    /// Grasps to simulate in the objects prepared so far, and how many are done.
    grasps: usize,
    done: usize,
    started: Instant,
    last_log: Instant,
    bar: Option<ProgressBar>,
}

impl Progress {
    pub fn new(quiet: bool, objects: usize) -> Self {
        // The cold stages' notices (crate::notice) follow the run's --quiet.
        crate::notice::set_quiet(quiet);
        let mode = match (quiet, std::io::stderr().is_terminal()) {
            (true, _) => Mode::Quiet,
            (false, true) => Mode::Bar,
            (false, false) => Mode::Log,
        };
        let bar = (mode == Mode::Bar).then(|| {
            let style = ProgressStyle::with_template("{prefix} [{bar:30}] {msg}").expect("valid template").progress_chars("=> ");
            ProgressBar::new(0).with_style(style)
        });
        if let Some(bar) = &bar {
            let bar = bar.clone();
            crate::notice::set_printer(Some(Box::new(move |text| bar.println(text))));
        }
        let now = Instant::now();
        let mut progress = Progress { mode, objects, prepared: 0, written: 0, grasps: 0, done: 0, started: now, last_log: now, bar };
        progress.set_prefix();
        progress
    }

    fn set_prefix(&mut self) {
        if let Some(bar) = &self.bar {
            bar.set_prefix(format!("[{}/{} objects]", self.written, self.objects));
        }
    }

    /// An object is prepared with `grasps` to simulate.
    pub fn add_grasps(&mut self, grasps: usize) {
        self.prepared += 1;
        self.grasps += grasps;
        self.draw();
    }

    /// The run's grasps: exact once every object is prepared, until then the prepared objects'
    /// mean size times the objects (`false`: an estimate).
    fn expected(&self) -> (usize, bool) {
        match self.prepared >= self.objects {
            true => (self.grasps, true),
            false => ((self.grasps as f64 * self.objects as f64 / self.prepared.max(1) as f64).round() as usize, false),
        }
    }

    /// Grasps per second so far, and the seconds left at that rate; none before a grasp is done.
    fn rate_and_eta(&self) -> Option<(f64, f64)> {
        (self.done > 0).then(|| {
            let rate = self.done as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            (rate, (self.expected().0 as f64 - self.done as f64).max(0.0) / rate)
        })
    }

    fn draw(&self) {
        let Some(bar) = &self.bar else { return };
        let (total, exact) = self.expected();
        bar.set_length(total as u64);
        bar.set_position(self.done as u64);
        let about = if exact { "" } else { "≈" };
        let speed =
            self.rate_and_eta().map_or(String::new(), |(rate, eta)| format!(" · {} grasps/s · ETA {}", crate::notice::rate(rate), crate::notice::eta(eta)));
        bar.set_message(format!("{}/{about}{} grasps{speed}", crate::notice::count(self.done), crate::notice::count(total)));
    }

    /// Grasps simulated so far.
    pub fn done(&self) -> usize {
        self.done
    }

    /// Grasps to simulate in the objects prepared so far.
    pub fn known(&self) -> usize {
        self.grasps
    }

    /// A grasp's trial finished.
    pub fn grasp_done(&mut self) {
        self.done += 1;
        self.draw();
        if self.mode == Mode::Log && self.last_log.elapsed() >= LOG_EVERY {
            self.last_log = Instant::now();
            let (rate, eta) = self.rate_and_eta().expect("a grasp is done");
            eprintln!(
                "{}/{} objects written, {} simulated, {} grasps/s, ETA {}",
                self.written,
                self.objects,
                crate::notice::plural(self.done, "grasp"),
                crate::notice::rate(rate),
                crate::notice::eta(eta)
            );
        }
    }

    /// Object number `n` (0-based) is written.
    pub fn object_done(&mut self, n: usize, name: &str, summary: &str) {
        self.written += 1;
        self.set_prefix();
        self.line(&format!("[{}/{}] {name} {summary}", n + 1, self.objects));
    }

    /// Object number `n` could not be evaluated: said even with `--quiet`.
    pub fn object_failed(&mut self, n: usize, error: &str) {
        self.written += 1;
        self.set_prefix();
        let text = format!("[{}/{}] error: {error}", n + 1, self.objects);
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    fn line(&self, text: &str) {
        match (&self.bar, self.mode) {
            (Some(bar), _) => bar.println(text),
            (None, Mode::Log) => eprintln!("{text}"),
            _ => {}
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if self.bar.is_some() {
            crate::notice::set_printer(None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_total_is_an_estimate_until_every_object_is_prepared_and_no_eta_comes_before_a_rate() {
        let mut progress = Progress::new(false, 4);
        progress.add_grasps(10);
        assert_eq!(progress.expected(), (40, false), "three objects not prepared count at the mean of one");
        assert!(progress.rate_and_eta().is_none());
        for grasps in [10, 10, 30] {
            progress.add_grasps(grasps);
        }
        assert_eq!(progress.expected(), (60, true));
        progress.grasp_done();
        let (rate, eta) = progress.rate_and_eta().expect("a rate after a grasp");
        assert!(rate > 0.0 && (eta - 59.0 / rate).abs() < 1e-6 * eta.max(1.0), "{rate} {eta}");
    }
}
