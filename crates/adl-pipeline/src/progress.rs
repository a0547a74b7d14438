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

    /// Count `k` more finished units.
    pub fn inc(&self, k: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(k);
            return;
        }
        let mut s = self.plain.lock().unwrap_or_else(|p| p.into_inner());
        s.done += k;
        let due = s.last_print.is_none_or(|t| t.elapsed() >= PLAIN_INTERVAL);
        if k > 0 && (due || s.done == self.len) {
            let elapsed = s.started.elapsed().as_secs_f64();
            let eta = if s.done > 0 {
                elapsed / s.done as f64 * (self.len - s.done.min(self.len)) as f64
            } else {
                f64::NAN
            };
            eprintln!(
                "{}: {}/{} ({elapsed:.0} s elapsed, ETA {eta:.0} s)",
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

    /// Finish the bar (leaves the final state on screen).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
