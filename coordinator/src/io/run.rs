//! `bubblefsi run`: runs a case into its run directory with progress and a log file.

use super::load_case;
use super::structure::{open_links, StructureMode};
use crate::CommandError;
use fluid_bem::case::Resolved;
use fluid_bem::driver::Observer;
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::io::run::{run_coupled_to_dir, RunReport};
use fluid_bem::summary::Summary;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Set by the SIGINT / SIGTERM handler of the binary: the run stops after the current step.
pub static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Progress on a terminal, plain log lines every few seconds otherwise.
struct Progress {
    bar: Option<ProgressBar>,
    time_s: f64,
    end: f64,
    last_line: Instant,
}

impl Observer for Progress {
    fn stop_requested(&self) -> Option<String> {
        INTERRUPTED
            .load(std::sync::atomic::Ordering::Relaxed)
            .then(|| "interrupted (SIGINT or SIGTERM)".to_string())
    }

    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), String> {
        let frac = (d.t / self.end).clamp(0.0, 1.0);
        let msg = format!(
            "t = {:.4e} s, R_eq = {:.4} R_max, step {}",
            d.t * self.time_s,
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

/// Where a case's results go by default.
pub fn default_dir(name: &str) -> PathBuf {
    PathBuf::from("results").join(name)
}

/// Validates a case file and chooses its run directory (nothing is created yet).
pub fn prepare(case: &Path, out: Option<&Path>) -> Result<(Resolved, PathBuf), CommandError> {
    let resolved = load_case(case)?;
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_dir(&resolved.case.name));
    if dir.exists() && !dir.is_dir() {
        return Err(CommandError::Input(format!(
            "--out {}: exists and is not a directory",
            dir.display()
        )));
    }
    Ok((resolved, dir))
}

/// Runs a case file. Ok only for a completed run.
pub fn run(
    case: &Path,
    out: Option<&Path>,
    quiet: bool,
    mode: &StructureMode,
) -> Result<(PathBuf, Summary), CommandError> {
    let (resolved, dir) = prepare(case, out)?;
    let summary = run_resolved(resolved, &dir, quiet, mode)?;
    Ok((dir, summary))
}

/// Runs a validated case into `dir`. Ok only for a completed run.
pub fn run_resolved(
    resolved: Resolved,
    dir: &Path,
    quiet: bool,
    mode: &StructureMode,
) -> Result<Summary, CommandError> {
    let dir = dir.to_path_buf();
    let bar = if !quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed} {msg}")
                .expect("template"),
        );
        Some(b)
    } else {
        None
    };
    let mut progress = Progress {
        bar,
        time_s: resolved.scales.time_s,
        end: resolved.scene.end_time,
        last_line: Instant::now(),
    };
    tracing::info!("running {} into {}", resolved.case.name, dir.display());
    let links = if resolved.structures.is_empty() {
        Vec::new()
    } else {
        tracing::info!("{} structure(s), {:?}", resolved.structures.len(), mode);
        open_links(
            &resolved.structures,
            resolved.scales,
            mode,
            &dir,
            resolved.case.coupling.step_timeout_s,
        )
        .map_err(CommandError::Failed)?
    };
    let report: RunReport =
        run_coupled_to_dir(resolved, &dir, &mut progress, links).map_err(CommandError::Failed)?;
    if let Some(b) = &progress.bar {
        b.finish_and_clear();
    }
    match super::figures::write_run_figures(&dir) {
        Ok(files) => tracing::info!("wrote {} figures", files.len()),
        Err(e) => tracing::warn!("figures not written: {e}"),
    }
    let s = report.summary;
    if s.status == "completed" {
        tracing::info!(
            "completed ({}): {} steps in {:.3} s, R_max = {:?} m at {:?} s, jet impact {:?} s",
            s.stop_reason.as_deref().unwrap_or("?"),
            s.run.steps,
            s.run.wall_s,
            s.bubble.max_equivalent_radius_m,
            s.bubble.time_of_max_volume_s,
            s.bubble.jet_impact_time_s
        );
        Ok(s)
    } else {
        // A signal that lands while the fluid waits on its structure (or the structure
        // process, in the same process group, takes it first) fails that wait before the
        // observer sees the flag: the cause is still the interrupt.
        let interrupted = progress.stop_requested().filter(|_| {
            !s.error
                .as_deref()
                .is_some_and(|e| e.contains("interrupted"))
        });
        let error = s.error.as_deref().unwrap_or("unknown error");
        Err(CommandError::Failed(match interrupted {
            Some(why) => format!(
                "run {} stopped: {why} ({error}; outputs so far are in {})",
                s.case,
                dir.display()
            ),
            None => format!(
                "run {} failed: {error} (outputs so far are in {})",
                s.case,
                dir.display()
            ),
        }))
    }
}
