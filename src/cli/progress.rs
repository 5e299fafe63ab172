//! Progress bars on standard error (indicatif), drawn only when it is a terminal: `sweep`'s
//! cases, and `simulate`'s simulated time for a run that takes over a second.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::solver::{Event, Sink};

/// `sweep`'s bar: cases done of the cases to run, failures, time left.
pub(super) fn cases_bar(total: u64, quiet: bool) -> ProgressBar {
    let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} cases, {msg} failed, {elapsed} elapsed, ~{eta} left",
        )
        .expect("the template is valid"),
    );
    bar.set_message("0");
    bar
}

/// How long a `simulate` run goes before its bar appears.
const SIMULATE_DELAY: Duration = Duration::from_secs(1);

/// A sink that moves `simulate`'s bar with the time of each row; the bar is drawn from the first
/// row after a second of running, and cleared when the run ends.
pub(super) struct TimeBar {
    bar: ProgressBar,
    start: f64,
    span: f64,
    since: Instant,
    shown: bool,
    quiet: bool,
}

/// The bar's resolution: a thousandth of the run.
const STEPS: u64 = 1000;

impl TimeBar {
    /// A bar for a run from `start` to `stop` [s]; never drawn when `quiet`.
    pub(super) fn new(start: f64, stop: f64, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(STEPS), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{bar:40} t = {msg} s, {elapsed} elapsed, ~{eta} left")
                .expect("the template is valid"),
        );
        TimeBar {
            bar,
            start,
            span: (stop - start).max(f64::MIN_POSITIVE),
            since: Instant::now(),
            shown: false,
            quiet,
        }
    }
}

impl Sink for TimeBar {
    fn header(&mut self, _names: &[String], _units: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, t: f64, _values: &[f64]) -> std::io::Result<()> {
        if !self.shown && !self.quiet && self.since.elapsed() >= SIMULATE_DELAY {
            self.shown = true;
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        if self.shown {
            let f = ((t - self.start) / self.span).clamp(0.0, 1.0);
            let pos = (f * STEPS as f64) as u64;
            // Only when the bar moves: a run may write many rows between two thousandths.
            if pos != self.bar.position() || self.bar.position() == 0 {
                self.bar.set_position(pos);
                self.bar.set_message(format!("{t:.6}"));
            }
        }
        Ok(())
    }
    fn event(&mut self, _e: &Event) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}
