//! `bubblefsi run`: runs a case into its run directory. By default the coordinator writes the
//! fluid's input (`fluid.toml`) and the structure files, starts the structure processes and
//! the `fluid-bem` process (the master, which connects to the structures itself), supervises
//! them and draws the figures afterwards; `--fluid in-process` (or `--structure in-process`,
//! everything in one process) runs the fluid in this process instead, with the same results.

use super::in_process::{run_coupled_to_dir, write_resolved_case};
use super::load_case;
use super::processes::{
    describe_status, run_fluid_process, sibling_program, spawn_structures, split_command, FluidEnd,
    StructureProcess,
};
use super::structure::{open_links, unique_prefix, StructureMode};
use crate::case::Resolved;
use crate::CommandError;
use fluid_bem::input::FluidInput;
use fluid_bem::io::output::write_summary;
use fluid_bem::io::progress::{Progress, INTERRUPTED_REASON};
use fluid_bem::io::run::failed_summary;
use fluid_bem::summary::{RunStatus, Summary};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Set by the SIGINT / SIGTERM handler of the binary: the run stops after the current step.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// Where the fluid runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FluidMode {
    /// The `fluid-bem` process next to `bubblefsi` (the default).
    Process,
    /// In the coordinator's process (tests, debugging, profiling; the same results).
    InProcess,
    /// The user's program and arguments; `run FILE --out DIR` (and `--quiet`) are appended.
    Command(String),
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
    fluid: &FluidMode,
) -> Result<(PathBuf, Summary), CommandError> {
    let (resolved, dir) = prepare(case, out)?;
    let summary = run_resolved(resolved, &dir, quiet, mode, fluid)?;
    Ok((dir, summary))
}

/// Runs a validated case into `dir`, then draws its figures. Ok only for a completed run.
pub fn run_resolved(
    resolved: Resolved,
    dir: &Path,
    quiet: bool,
    mode: &StructureMode,
    fluid: &FluidMode,
) -> Result<Summary, CommandError> {
    tracing::info!("running {} into {}", resolved.case.name, dir.display());
    if !resolved.structures.is_empty() {
        tracing::info!(
            "{} structure(s): {}",
            resolved.structures.len(),
            match mode {
                StructureMode::InProcess => "in process".to_string(),
                StructureMode::Process => "struct-fe processes".to_string(),
                StructureMode::Command(c) => format!("processes of `{c}`"),
            }
        );
    }
    let name = resolved.case.name.clone();
    let outcome = if *fluid == FluidMode::InProcess || *mode == StructureMode::InProcess {
        run_in_process(resolved, dir, quiet, mode)?
    } else {
        run_processes(resolved, dir, quiet, mode, fluid)?
    };
    if outcome.process_lost || outcome.interrupted {
        // a process died or hung, or the user asked the run to stop: report it now (the
        // outputs so far are complete files); drawing takes a fraction of a second of CPU,
        // more on a loaded machine
        tracing::info!(
            "figures not drawn for a run {}: `bubblefsi plot {}` draws them",
            if outcome.interrupted {
                "that was interrupted"
            } else {
                "whose process was lost"
            },
            dir.display()
        );
    } else {
        match super::figures::write_run_figures(dir) {
            Ok(files) => tracing::info!("wrote {} figures", files.len()),
            Err(e) => tracing::warn!("figures not written: {e}"),
        }
    }
    let s = outcome.summary;
    if s.status == RunStatus::Completed {
        let ms = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{:.3} ms", t * 1e3));
        tracing::info!(
            "completed ({}): {} steps in {:.3} s; R_max {} at {}, jet impact {}",
            s.stop_reason.as_deref().unwrap_or("?"),
            s.run.steps,
            s.run.wall_s,
            s.bubble
                .max_equivalent_radius_m
                .map_or("-".to_string(), |r| format!("{r:.4} m")),
            ms(s.bubble.time_of_max_volume_s),
            ms(s.bubble.jet_impact_time_s),
        );
        Ok(s)
    } else {
        let error = s.error.as_deref().unwrap_or("unknown error");
        // A signal that lands while the fluid waits on its structure ends that wait (the
        // error says so) or fails it before the run sees the flag: the cause is the interrupt.
        Err(CommandError::Failed(
            if outcome.interrupted && error.contains("interrupted") {
                format!(
                    "run {name} stopped: {error} (outputs so far are in {})",
                    dir.display()
                )
            } else if outcome.interrupted {
                format!(
                    "run {name} stopped: {INTERRUPTED_REASON} ({error}; outputs so far are in {})",
                    dir.display()
                )
            } else {
                format!(
                    "run {name} failed: {error} (outputs so far are in {})",
                    dir.display()
                )
            },
        ))
    }
}

/// A run's summary, whether it was interrupted, and whether one of its processes died or hung
/// (the fluid killed by a signal, a structure process gone).
struct Outcome {
    summary: Summary,
    interrupted: bool,
    process_lost: bool,
}

/// The fluid in this process; structures in it too, or processes reached over iceoryx2.
fn run_in_process(
    resolved: Resolved,
    dir: &Path,
    quiet: bool,
    mode: &StructureMode,
) -> Result<Outcome, CommandError> {
    let mut progress = Progress::new(
        resolved.scene.end_time,
        resolved.scales.time_s,
        quiet,
        &INTERRUPTED,
    );
    let links = if resolved.structures.is_empty() {
        Vec::new()
    } else {
        open_links(
            &resolved.structures,
            resolved.scales,
            mode,
            dir,
            resolved.step_timeout_s,
        )
        .map_err(|e| CommandError::Failed(e.to_string()))?
    };
    let report = run_coupled_to_dir(resolved, dir, &mut progress, links)
        .map_err(|e| CommandError::Failed(e.to_string()))?;
    progress.finish();
    Ok(Outcome {
        summary: report.summary,
        interrupted: interrupted(),
        process_lost: false,
    })
}

/// A run that failed outside the fluid's steps: its summary (written) says why.
fn failed_outcome(input: &FluidInput, dir: &Path, error: String) -> Result<Outcome, CommandError> {
    let summary = failed_summary(input, error);
    write_summary(dir, &summary).map_err(|e| CommandError::Failed(e.to_string()))?;
    Ok(Outcome {
        summary,
        interrupted: interrupted(),
        process_lost: false,
    })
}

/// The fluid as its own process (`fluid-bem`, or the user's program), the structures as
/// theirs; the coordinator watches them all.
fn run_processes(
    resolved: Resolved,
    dir: &Path,
    quiet: bool,
    mode: &StructureMode,
    fluid: &FluidMode,
) -> Result<Outcome, CommandError> {
    let failed = |e: String| CommandError::Failed(e);
    let (program, args) = match fluid {
        FluidMode::Command(cmd) => {
            split_command(cmd, "--fluid-cmd").map_err(|e| CommandError::Input(e.to_string()))?
        }
        _ => (
            sibling_program("fluid-bem").display().to_string(),
            Vec::new(),
        ),
    };
    let mut input = crate::case::fluid_input(&resolved)
        .ok_or_else(|| failed("a body's motion cannot be written to the fluid's input".into()))?;
    write_resolved_case(dir, &resolved).map_err(|e| failed(e.to_string()))?;
    // a stale summary must not pass for this run's
    let summary_path = dir.join("summary.json");
    let _ = std::fs::remove_file(&summary_path);
    let start = (|| {
        let structures: Vec<StructureProcess> = if resolved.structures.is_empty() {
            Vec::new()
        } else {
            spawn_structures(
                &resolved.structures,
                mode,
                dir,
                resolved.step_timeout_s,
                &unique_prefix(),
            )
            .map_err(|e| e.to_string())?
        };
        for (ep, p) in input.structures.iter_mut().zip(&structures) {
            *ep = p.endpoint.clone();
        }
        let input_file = dir.join("fluid.toml");
        let text = input
            .to_toml()
            .map_err(|e| format!("the fluid's input: {e}"));
        match text.and_then(|t| {
            std::fs::write(&input_file, t).map_err(|e| format!("{}: {e}", input_file.display()))
        }) {
            Ok(()) => Ok((structures, input_file)),
            Err(e) => {
                for p in structures {
                    p.stop(Duration::ZERO);
                }
                Err(e)
            }
        }
    })();
    let (mut structures, input_file) = match start {
        Ok(s) => s,
        // nothing ran: the summary says why
        Err(e) => return failed_outcome(&input, dir, e),
    };
    let end = run_fluid_process(
        &program,
        &args,
        &input_file,
        dir,
        quiet,
        &mut structures,
        &interrupted,
    );
    // the fluid has ended (or never started): its structures follow it; a fluid that ended by
    // itself has shut them down through the protocol
    let by_itself = end.as_ref().is_ok_and(|e| e.status.code().is_some());
    let grace = if end.as_ref().is_ok_and(|e| e.status.success()) {
        Duration::from_secs(2)
    } else if by_itself {
        Duration::from_millis(250)
    } else {
        Duration::ZERO
    };
    for p in structures {
        p.stop(grace);
    }
    let end: FluidEnd = match end {
        Ok(end) => end,
        Err(e) => return failed_outcome(&input, dir, e.to_string()),
    };
    let process_lost = !by_itself || end.structure_exit.is_some();
    let written_summary = std::fs::read_to_string(&summary_path)
        .ok()
        .and_then(|t| serde_json::from_str::<Summary>(&t).ok());
    let summary = match (written_summary, &end.structure_exit) {
        (Some(mut s), Some(why)) if s.status != RunStatus::Completed => {
            // the structure's end is the cause the fluid could not see
            s.error = Some(format!(
                "{why}; the fluid then: {}",
                s.error.unwrap_or_default()
            ));
            write_summary(dir, &s).map_err(|e| failed(e.to_string()))?;
            s
        }
        (Some(s), _) if end.status.success() || s.status != RunStatus::Completed => s,
        (_, why) => {
            let mut error = format!("the {} ended ({})", end.label, describe_status(end.status));
            if end.status.success() {
                error += " without writing summary.json";
            }
            if let Some(why) = why {
                error = format!("{why}; {error}");
            }
            let s = failed_summary(&input, error);
            write_summary(dir, &s).map_err(|e| failed(e.to_string()))?;
            s
        }
    };
    Ok(Outcome {
        summary,
        interrupted: end.interrupted,
        process_lost,
    })
}
