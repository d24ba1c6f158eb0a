//! A progress bar on standard error, for a person watching: only when
//! stderr is a terminal, and only once the work has taken a second, so
//! quick commands, pipes, `--json` and `--csv` output never see one.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long work runs before its bar appears.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// The bar of one command, hidden until [`SHOW_AFTER`].
pub struct Bar {
    bar: ProgressBar,
    start: Instant,
    total: u64,
}

impl Bar {
    /// A bar over `total` units of `what` (e.g. "steps"), or none when
    /// stderr is not a terminal.
    pub fn new(total: u64, what: &str) -> Option<Self> {
        if !std::io::stderr().is_terminal() || total == 0 {
            return None;
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        let template = format!("{{bar:40}} {{pos}}/{{len}} {what} ({{percent}} %), {{eta}} left");
        bar.set_style(
            ProgressStyle::with_template(&template)
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(Self {
            bar,
            start: Instant::now(),
            total,
        })
    }

    /// `done` units are done (called from worker threads).
    pub fn set(&self, done: u64) {
        if self.bar.is_hidden() && self.start.elapsed() >= SHOW_AFTER {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        if done % 64 == 0 || done == self.total {
            self.bar.set_position(done);
        }
    }

    /// Removes the bar before the command prints its output.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
