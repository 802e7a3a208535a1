//! Progress of a run: a bar on a terminal, plain log lines every few seconds otherwise; the
//! stop a signal asks for (SIGINT or SIGTERM sets a flag, the run stops after its step); and
//! the log both binaries write (stderr, and a run's `run.log`).

use crate::driver::{Observer, ObserverError};
use crate::dynamics::{Diagnostics, Simulation};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What a stop by signal is called in errors and summaries.
pub const INTERRUPTED_REASON: &str = "interrupted (SIGINT or SIGTERM)";

/// Progress of one run; asks the run to stop once `interrupted` is set.
pub struct Progress {
    bar: Option<ProgressBar>,
    time_s: f64,
    end: f64,
    last_line: Instant,
    interrupted: &'static AtomicBool,
}

impl Progress {
    /// Progress over a run that ends at nondimensional time `end` (time scale `time_s`); a bar
    /// unless `quiet` or stderr is not a terminal.
    pub fn new(end: f64, time_s: f64, quiet: bool, interrupted: &'static AtomicBool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(1000);
            if let Ok(style) =
                ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed} {msg}")
            {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            time_s,
            end,
            last_line: Instant::now(),
            interrupted,
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn stop_requested(&self) -> Option<String> {
        self.interrupted
            .load(Ordering::Relaxed)
            .then(|| INTERRUPTED_REASON.to_string())
    }

    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let frac = (d.t / self.end).clamp(0.0, 1.0);
        let msg = format!(
            "t = {:.4} ms, R_eq = {:.4} R_max, step {}",
            d.t * self.time_s * 1e3,
            d.equivalent_radius,
            sim.steps
        );
        match &self.bar {
            Some(b) => {
                b.set_position((frac * 1000.0) as u64);
                b.set_message(msg);
            }
            None => {
                if self.last_line.elapsed() > Duration::from_secs(2) {
                    tracing::info!("{:5.1} % {msg}", 100.0 * frac);
                    self.last_line = Instant::now();
                }
            }
        }
        Ok(())
    }
}

/// Log lines (`BUBBLEFSI_LOG` filter, default `info`) to stderr and, with `log`, appended to
/// that file: the coordinator and the fluid process write one run's `run.log` together.
pub fn init_logging(log: Option<&std::path::Path>) {
    use tracing_subscriber::prelude::*;
    let filter = tracing_subscriber::EnvFilter::try_from_env("BUBBLEFSI_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let stderr = tracing_subscriber::fmt::layer()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .without_time();
    let file = log.and_then(|p| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(p)
            .ok()
    });
    let file_layer = file.map(|f| {
        tracing_subscriber::fmt::layer()
            .with_writer(std::sync::Mutex::new(f))
            .with_ansi(false)
            .with_target(false)
    });
    let _ = tracing_subscriber::registry()
        .with(filter)
        .with(stderr)
        .with(file_layer)
        .try_init();
}
