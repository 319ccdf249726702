//! One-line notices on stderr for the stages that take seconds before a run's first grasp (an
//! object's mass by winding number, its decomposition): what is being done to which object, then
//! how long it took, so a large mesh is never half a minute of silence. `--quiet` silences them,
//! like ripgrep's messages, through one process-wide switch: the geometry that prints them is
//! called from every command and from Python, which need not pass it down. Beside them, the words
//! the terminal writes numbers in: plurals that agree, three significant digits, names cut to fit.

use std::sync::RwLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

static QUIET: AtomicBool = AtomicBool::new(false);

/// Where notices go instead of stderr while a progress bar is drawn there (above the bar).
type Printer = Box<dyn Fn(&str) + Send + Sync>;
static PRINTER: RwLock<Option<Printer>> = RwLock::new(None);

/// Silences (or restores) the notices of this process.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Sends the notices to `printer` (a progress bar's line above it), or back to stderr with `None`.
pub fn set_printer(printer: Option<Printer>) {
    *PRINTER.write().unwrap_or_else(|poisoned| poisoned.into_inner()) = printer;
}

fn say(text: &str) {
    if QUIET.load(Ordering::Relaxed) {
        return;
    }
    match PRINTER.read().unwrap_or_else(|poisoned| poisoned.into_inner()).as_ref() {
        Some(printer) => printer(text),
        None => eprintln!("{text}"),
    }
}

/// A cold stage of one object, announced when it starts and timed until [`Stage::done`].
pub struct Stage {
    object: String,
    started: Instant,
}

impl Stage {
    /// Announces `what` (e.g. "decomposing with cuts, 20 000 triangles") for `object`.
    pub fn start(object: &str, what: &str) -> Stage {
        say(&format!("mjgrasp: {object}: {what}…"));
        Stage { object: object.to_string(), started: Instant::now() }
    }

    /// Says what the stage gave (e.g. "decomposed into 64 parts") and its time.
    pub fn done(self, what: &str) {
        say(&format!("mjgrasp: {}: {what} in {}", self.object, seconds(self.started.elapsed().as_secs_f64())));
    }
}

/// A duration with three significant digits: 0.734 s, 5.64 s, 31.2 s, 312 s.
pub fn seconds(s: f64) -> String {
    format!("{} s", rate(s))
}

/// `n` and the noun, plural unless `n` is 1: "1 grasp", "40 grasps", "2 threads".
pub fn plural<N: std::fmt::Display + PartialEq + From<u8>>(n: N, noun: &str) -> String {
    if n == N::from(1) { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// A number (a rate, a duration) with three significant digits: 0.0123, 1.23, 12.3, 123.
pub fn rate(r: f64) -> String {
    let digits = if r > 0.0 { (2 - r.abs().log10().floor() as i32).max(0) as usize } else { 1 };
    format!("{r:.digits$}")
}

/// `text` cut in the middle to at most `width` characters, an ellipsis where it was cut: both
/// ends of ACRONYM's names tell objects apart (the class and id, the scale).
pub fn fit(text: &str, width: usize) -> String {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= width || width < 3 {
        return text.to_string();
    }
    let head = (width - 1) / 2;
    let tail = width - 1 - head;
    format!("{}…{}", chars[..head].iter().collect::<String>(), chars[chars.len() - tail..].iter().collect::<String>())
}

/// A duration to come, rounded as a reader wants it: "45 s", "12 min 5 s", "1 h 15 min".
pub fn eta(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, s / 60 % 60),
    }
}

/// A count with thin groups of thousands as the notices print it: 20 000.
pub fn count(n: usize) -> String {
    let digits = n.to_string();
    let mut grouped = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push(' ');
        }
        grouped.push(c);
    }
    grouped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_rates_keep_three_significant_digits_counts_group_thousands_and_plurals_agree() {
        assert_eq!(seconds(0.7342), "0.734 s");
        assert_eq!(seconds(5.638), "5.64 s");
        assert_eq!(seconds(31.24), "31.2 s");
        assert_eq!(seconds(312.4), "312 s");
        assert_eq!(count(20000), "20 000");
        assert_eq!(count(999), "999");
        assert_eq!(count(1234567), "1 234 567");
        assert_eq!(plural(1, "grasp"), "1 grasp");
        assert_eq!(plural(0, "grasp"), "0 grasps");
        assert_eq!(plural(2, "thread"), "2 threads");
        assert_eq!(rate(0.01234), "0.0123");
        assert_eq!(rate(1.234), "1.23");
        assert_eq!(rate(12.34), "12.3");
        assert_eq!(rate(1234.4), "1234");
        assert_eq!(rate(0.0), "0.0");
        let name = "Scissors_f4897c9b20e811f1309c3ff4f31971fa_5.077494894864986e-10";
        assert_eq!(fit(name, 58).chars().count(), 58);
        assert_eq!(fit(name, 58), "Scissors_f4897c9b20e811f1309…31971fa_5.077494894864986e-10");
        assert_eq!(fit("Mug_10f6", 58), "Mug_10f6");
    }

    #[test]
    fn an_eta_reads_in_the_largest_units_that_matter() {
        assert_eq!(eta(44.6), "45 s");
        assert_eq!(eta(725.0), "12 min 5 s");
        assert_eq!(eta(4512.0), "1 h 15 min");
        assert_eq!(eta(-3.0), "0 s");
    }
}
