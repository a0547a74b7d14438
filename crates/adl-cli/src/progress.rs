//! Progress reporting for long jobs: an indicatif bar with ETA when stderr is a terminal, plain
//! log lines (at most one every few seconds, plus the last) otherwise, e.g. in CI or batch jobs.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// A thread-safe progress counter over `len` units of work.
pub struct Progress {
    label: String,
    len: u64,
    bar: Option<ProgressBar>,
    plain: Mutex<PlainState>,
}

struct PlainState {
    done: u64,
    started: Instant,
    last_print: Option<Instant>,
}

/// Minimum time between two plain log lines.
const PLAIN_INTERVAL: Duration = Duration::from_secs(5);

impl Progress {
    /// Start reporting `label` over `len` units.
    pub fn new(label: &str, len: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(len);
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:40}] {pos}/{len} ({elapsed} elapsed, ETA {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_message(label.to_string());
            bar
        });
        Self {
            label: label.to_string(),
            len,
            bar,
            plain: Mutex::new(PlainState {
                done: 0,
                started: Instant::now(),
                last_print: None,
            }),
        }
    }

    /// Set the number of finished units to `position` and show `message` beside the count
    /// (e.g. the current losses of a training run).
    pub fn set_position(&self, position: u64, message: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(position);
                bar.set_message(format!("{} {message}", self.label));
            }
            None => self.plain(|done| *done = position, Some(message)),
        }
    }

    /// Plain mode: update the count, and print a line if one is due or the work is done.
    fn plain(&self, update: impl FnOnce(&mut u64), message: Option<&str>) {
        let mut s = self.plain.lock().unwrap_or_else(|p| p.into_inner());
        update(&mut s.done);
        let due = s.last_print.is_none_or(|t| t.elapsed() >= PLAIN_INTERVAL);
        if due || s.done == self.len {
            let elapsed = s.started.elapsed().as_secs_f64();
            // No estimate before the first unit of work is done.
            let eta = if s.done > 0 {
                let left = elapsed / s.done as f64 * (self.len - s.done.min(self.len)) as f64;
                format!("{left:.0} s")
            } else {
                "unknown".to_string()
            };
            let message = message
                .filter(|m| !m.is_empty())
                .map(|m| format!(": {m}"))
                .unwrap_or_default();
            eprintln!(
                "{}: {}/{}{message} ({elapsed:.0} s elapsed, ETA {eta})",
                self.label, s.done, self.len
            );
            s.last_print = Some(Instant::now());
        }
    }

    /// Print a message without disturbing the bar.
    pub fn println(&self, message: &str) {
        match &self.bar {
            Some(bar) => bar.println(message),
            None => eprintln!("{message}"),
        }
    }

    /// Stop the bar, leaving its last state on screen (work that ended early, such as an
    /// early-stopped training run, is not shown as complete).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.abandon();
        }
    }
}

/// Progress bars for a callback of phases (`on_progress(phase, done, total)`, as the libraries
/// report): a bar per phase, labelled `prefix` and the phase, started when the phase first
/// reports and left on screen when it ends.
pub struct Phases {
    prefix: String,
    bars: Mutex<Vec<(String, Progress)>>,
}

impl Phases {
    /// Bars labelled `<prefix><phase>`.
    pub fn new(prefix: &str) -> Self {
        Self {
            prefix: prefix.to_string(),
            bars: Mutex::new(Vec::new()),
        }
    }

    /// Report `done` of `total` units of `phase`.
    pub fn report(&self, phase: &str, done: u64, total: u64) {
        let mut bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
        if bars.last().is_none_or(|(p, _)| p != phase) {
            if let Some((_, bar)) = bars.last() {
                bar.finish();
            }
            bars.push((
                phase.to_string(),
                Progress::new(&format!("{}{phase}", self.prefix), total),
            ));
        }
        if let Some((_, bar)) = bars.last() {
            bar.set_position(done, "");
        }
    }

    /// Leave the last bar on screen.
    pub fn finish(&self) {
        let bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, bar)) = bars.last() {
            bar.finish();
        }
    }
}
