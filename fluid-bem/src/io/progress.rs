//! Progress of a run: a bar on a terminal, plain log lines every few seconds otherwise; and
//! the stop a signal asks for (SIGINT or SIGTERM sets a flag, the run stops after its step).

use crate::driver::Observer;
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

    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), String> {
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
