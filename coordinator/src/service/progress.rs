//! What the user sees while a sweep runs: an indicatif bar (jobs done,
//! failed, ETA) when stderr is a terminal, plain log lines every 10 s
//! otherwise, and nothing when progress is off.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How often the plain log prints a line.
const LOG_EVERY: Duration = Duration::from_secs(10);

pub enum Progress {
    Bar(ProgressBar),
    Log { total: usize, start: Instant, last: Instant },
    Quiet,
}

impl Progress {
    /// A display for `total` jobs of which `already` are done.
    pub fn new(total: usize, already: usize, enabled: bool) -> Progress {
        if !enabled {
            return Progress::Quiet;
        }
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template("{bar:30} {pos}/{len} jobs  {msg}  {elapsed} elapsed, ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_position(already as u64);
            bar.reset_eta();
            Progress::Bar(bar)
        } else {
            let now = Instant::now();
            Progress::Log { total, start: now, last: now }
        }
    }

    /// Shows `done` jobs finished, `failed` rows not ok so far.
    pub fn update(&mut self, done: usize, failed: usize, deaths: u64) {
        match self {
            Progress::Bar(b) => {
                b.set_position(done as u64);
                b.set_message(format!("{failed} rows not ok, {deaths} worker deaths"));
            }
            Progress::Log { total, start, last } => {
                if last.elapsed() >= LOG_EVERY {
                    *last = Instant::now();
                    let t = start.elapsed().as_secs_f64();
                    eprintln!("hapf run: {done}/{total} jobs done, {failed} rows not ok, {deaths} worker deaths, {t:.0} s");
                }
            }
            Progress::Quiet => {}
        }
    }

    /// Prints a message above the bar (or as a line).
    pub fn note(&self, msg: &str) {
        match self {
            Progress::Bar(b) => b.println(msg),
            _ => eprintln!("{msg}"),
        }
    }

    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
