//! `bubblefsi run`: runs a case into its run directory. By default the coordinator writes the
//! fluid's input (`fluid.toml`) and the structure files, starts the structure processes and
//! the `fluid-bem` process (the master, which connects to the structures itself), supervises
//! them and draws the figures afterwards; `--fluid in-process` (or `--structure in-process`,
//! everything in one process) runs the fluid in this process instead, with the same results.

use super::in_process::{run_coupled_to_dir, write_resolved_case};
use super::load_case;
use super::processes::{
    describe_status, run_fluid_process, sibling_program, spawn_structures, split_command, FluidEnd,
    ProcessEnd, ProcessError, StructureProcess,
};
use super::structure::{open_links, unique_prefix, OpenLinksError, StructureMode};
use crate::case::Resolved;
use crate::CommandError;
use fluid_bem::input::FluidInput;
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

/// Where a run ended: "start" (its files written, its structure processes started), "connect"
/// (the fluid reaching its structures: the handshake, the check of their meshes) or "run" (the
/// time steps, completed or not): the `stage` key of summary.json.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Writing the run's inputs and starting its processes.
    Start,
    /// The fluid connecting to its structures.
    Connect,
    /// The time steps.
    Run,
}

impl Stage {
    /// Its name in summary.json and run.log.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Start => "start",
            Stage::Connect => "connect",
            Stage::Run => "run",
        }
    }
}

/// `summary.json` as `bubblefsi run` writes it: the fluid's summary with the coordinator's
/// keys added (`stage`, `processes`).
#[derive(serde::Serialize)]
struct RunSummary<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    stage: &'static str,
    processes: &'a [ProcessEnd],
    /// What the run's numbers warn of (a peak wall or jet speed above Mach 0.1).
    #[serde(skip_serializing_if = "<[String]>::is_empty")]
    warnings: &'a [String],
}

/// Writes `summary.json` with the coordinator's keys, atomically (temporary file, rename).
fn write_run_summary(
    dir: &Path,
    outcome: &Outcome,
    warnings: &[String],
) -> Result<(), std::io::Error> {
    let text = serde_json::to_string_pretty(&RunSummary {
        summary: &outcome.summary,
        stage: outcome.stage.name(),
        processes: &outcome.processes,
        warnings,
    })
    .map_err(std::io::Error::other)?;
    super::write_atomically(dir.join("summary.json"), text + "\n")
}

/// Runs a validated case into `dir`, then draws its figures. Ok only for a completed run.
/// Every end, at any stage, writes summary.json (`status`, `stage`, `error`, `processes`: how
/// each process ended) and ends run.log with a line that says the same.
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
    let sound_speed = resolved.case.liquid.sound_speed_or_default();
    if let (_, Some(w)) = crate::case::mach::check_lines(&resolved) {
        tracing::warn!("{w}");
    }
    // a previous run's results must not pass for this run's
    for stale in ["summary.json", "history.csv", "contours.csv"] {
        let _ = std::fs::remove_file(dir.join(stale));
    }
    let outcome = if *fluid == FluidMode::InProcess || *mode == StructureMode::InProcess {
        run_in_process(resolved, dir, quiet, mode)?
    } else {
        run_processes(resolved, dir, quiet, mode, fluid)?
    };
    let b = &outcome.summary.bubble;
    let warnings: Vec<String> =
        crate::case::mach::run_warning(b.max_wall_speed_m_s, b.jet_velocity_m_s, sound_speed)
            .into_iter()
            .collect();
    for w in &warnings {
        tracing::warn!("{w}");
    }
    let summary_written = write_run_summary(dir, &outcome, &warnings);
    if outcome.summary.run.steps == 0 && outcome.summary.status != RunStatus::Completed {
        // nothing to draw
    } else if outcome.process_lost || outcome.interrupted {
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
    let s = &outcome.summary;
    let processes = if outcome.processes.is_empty() {
        String::new()
    } else {
        let p: Vec<String> = outcome.processes.iter().map(ProcessEnd::line).collect();
        format!("; {}", p.join("; "))
    };
    if let Err(e) = &summary_written {
        tracing::error!("summary.json not written: {e}");
    }
    let stage = outcome.stage.name();
    if s.status == RunStatus::Completed {
        let ms = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{:.3} ms", t * 1e3));
        tracing::info!(
            "run {name} completed ({}): {} steps in {:.3} s; R_max {} at {}, jet impact {}{processes}",
            s.stop_reason.as_deref().unwrap_or("?"),
            s.run.steps,
            s.run.wall_s,
            s.bubble
                .max_equivalent_radius_m
                .map_or("-".to_string(), |r| format!("{r:.4} m")),
            ms(s.bubble.time_of_max_volume_s),
            ms(s.bubble.jet_impact_time_s),
        );
        return match summary_written {
            Ok(()) => Ok(outcome.summary),
            Err(e) => Err(CommandError::Failed(format!(
                "run {name} completed, but {}: {e}",
                dir.join("summary.json").display()
            ))),
        };
    }
    let error = s.error.as_deref().unwrap_or("unknown error");
    // A signal that lands while the fluid waits on its structure ends that wait (the error
    // says so) or fails it before the run sees the flag: the cause is the interrupt.
    let message = if outcome.interrupted && error.contains("interrupted") {
        format!("run {name} stopped at stage {stage}: {error}")
    } else if outcome.interrupted {
        format!("run {name} stopped at stage {stage}: {INTERRUPTED_REASON} ({error})")
    } else {
        format!("run {name} failed at stage {stage}: {error}")
    };
    tracing::error!("{message}{processes}");
    let message = format!("{message} (outputs so far are in {})", dir.display());
    Err(if outcome.input_error {
        CommandError::Input(message)
    } else {
        CommandError::Failed(message)
    })
}

/// How a run ended: its summary, the stage, how each process ended, whether it was
/// interrupted, whether one of its processes died or hung (the fluid killed by a signal, a
/// structure process gone), and whether the cause is the user's to fix (exit status 2).
struct Outcome {
    summary: Summary,
    stage: Stage,
    processes: Vec<ProcessEnd>,
    interrupted: bool,
    process_lost: bool,
    input_error: bool,
}

impl Outcome {
    /// A run that ended at `stage` before the fluid's steps: the fluid's failed summary with
    /// `error`.
    fn failed(input: &FluidInput, stage: Stage, error: String, processes: Vec<ProcessEnd>) -> Self {
        Outcome {
            summary: failed_summary(input, error),
            stage,
            processes,
            interrupted: interrupted(),
            process_lost: false,
            input_error: false,
        }
    }
}

/// The stage a fluid's failed run ended in: "connect" when it made no history (it never got to
/// its steps), "run" otherwise.
fn fluid_stage(dir: &Path, summary: &Summary) -> Stage {
    if summary.status != RunStatus::Completed && !dir.join("history.csv").exists() {
        Stage::Connect
    } else {
        Stage::Run
    }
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
        match open_links(
            &resolved.structures,
            resolved.scales,
            mode,
            dir,
            resolved.supervision(),
        ) {
            Ok(links) => links,
            Err(e) => {
                let input = crate::case::fluid_input(&resolved).ok_or_else(|| {
                    CommandError::Failed(
                        "a body's motion cannot be written to the fluid's input".into(),
                    )
                })?;
                let stage = match e {
                    OpenLinksError::Connect(_) => Stage::Connect,
                    _ => Stage::Start,
                };
                let mut o = Outcome::failed(&input, stage, e.to_string(), Vec::new());
                o.input_error = is_input_error(&e);
                return Ok(o);
            }
        }
    };
    let report = run_coupled_to_dir(resolved, dir, &mut progress, links)
        .map_err(|e| CommandError::Failed(e.to_string()))?;
    progress.finish();
    let stage = fluid_stage(dir, &report.summary);
    Ok(Outcome {
        summary: report.summary,
        stage,
        processes: Vec::new(),
        interrupted: interrupted(),
        process_lost: false,
        input_error: false,
    })
}

/// Whether a failure to start the structures is the user's to fix: an empty or unsplittable
/// command, a program that does not exist or cannot be run.
fn is_input_error(e: &OpenLinksError) -> bool {
    matches!(e, OpenLinksError::Process(p) if is_user_process_error(p))
}

fn is_user_process_error(e: &ProcessError) -> bool {
    use std::io::ErrorKind;
    match e {
        ProcessError::EmptyCommand { .. } | ProcessError::BadCommand { .. } => true,
        ProcessError::StartStructure { source, .. } | ProcessError::StartFluid { source, .. } => {
            matches!(
                source.kind(),
                ErrorKind::NotFound | ErrorKind::PermissionDenied
            )
        }
        _ => false,
    }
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
    let input = crate::case::fluid_input(&resolved)
        .ok_or_else(|| failed("a body's motion cannot be written to the fluid's input".into()))?;
    // the commands first: a command line the user must fix starts nothing
    let fluid_program = match fluid {
        FluidMode::Command(cmd) => split_command(cmd, "--fluid-cmd"),
        _ => Ok((
            sibling_program("fluid-bem").display().to_string(),
            Vec::new(),
        )),
    };
    let structure_cmd = match mode {
        StructureMode::Command(cmd) if !resolved.structures.is_empty() => {
            split_command(cmd, "--structure-cmd").map(|_| ())
        }
        _ => Ok(()),
    };
    let (program, args) = match fluid_program.and_then(|p| structure_cmd.map(|()| p)) {
        Ok(p) => p,
        Err(e) => {
            let mut o = Outcome::failed(&input, Stage::Start, e.to_string(), Vec::new());
            o.input_error = true;
            return Ok(o);
        }
    };
    let mut input = input;
    if let Err(e) = write_resolved_case(dir, &resolved) {
        return Ok(Outcome::failed(
            &input,
            Stage::Start,
            e.to_string(),
            Vec::new(),
        ));
    }
    let summary_path = dir.join("summary.json");
    let structures: Vec<StructureProcess> = if resolved.structures.is_empty() {
        Vec::new()
    } else {
        match spawn_structures(
            &resolved.structures,
            mode,
            dir,
            resolved.supervision(),
            &unique_prefix(),
        ) {
            Ok(p) => p,
            Err(e) => {
                // nothing ran: the summary says why
                let mut o = Outcome::failed(&input, Stage::Start, e.to_string(), Vec::new());
                o.input_error = is_user_process_error(&e);
                return Ok(o);
            }
        }
    };
    for (ep, p) in input.structures.iter_mut().zip(&structures) {
        *ep = p.endpoint.clone();
    }
    let input_file = dir.join("fluid.toml");
    let written = input
        .to_toml()
        .map_err(|e| format!("the fluid's input: {e}"))
        .and_then(|t| {
            super::write_atomically(&input_file, t)
                .map_err(|e| format!("{}: {e}", input_file.display()))
        });
    if let Err(e) = written {
        let ends = structures.into_iter().map(|p| p.stop(Duration::ZERO));
        return Ok(Outcome::failed(&input, Stage::Start, e, ends.collect()));
    }
    let mut structures = structures;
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
    let wait = if end.as_ref().is_ok_and(|e| e.status.success()) {
        Duration::from_secs(2)
    } else if by_itself {
        Duration::from_millis(250)
    } else {
        Duration::ZERO
    };
    let structure_ends: Vec<ProcessEnd> = structures.into_iter().map(|p| p.stop(wait)).collect();
    let end: FluidEnd = match end {
        Ok(end) => end,
        Err(e) => {
            let input_error =
                matches!(&e, ProcessError::StartFluid { .. }) && is_user_process_error(&e);
            let mut o = Outcome::failed(&input, Stage::Start, e.to_string(), structure_ends);
            o.input_error = input_error;
            return Ok(o);
        }
    };
    let mut processes = vec![end.end.clone()];
    processes.extend(structure_ends);
    let process_lost = !by_itself || end.structure_exit.is_some();
    let written_summary = std::fs::read_to_string(&summary_path)
        .ok()
        .and_then(|t| serde_json::from_str::<Summary>(&t).ok());
    let summary = match (written_summary, &end.structure_exit) {
        (Some(mut s), Some(why)) if s.status != RunStatus::Completed => {
            let error = s.error.unwrap_or_default();
            // the structure's end is the cause the fluid could not see, unless the fluid
            // failed first and shut it down (a refused mesh): then the fluid's error is
            s.error = Some(if end.interrupted || error.contains("interrupted") {
                format!("{why}; the fluid then: {error}")
            } else {
                format!("{error}; then the {why}")
            });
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
            failed_summary(&input, error)
        }
    };
    let stage = fluid_stage(dir, &summary);
    Ok(Outcome {
        summary,
        stage,
        processes,
        interrupted: end.interrupted,
        process_lost,
        input_error: false,
    })
}

/// The lock a run holds on its output directory (`DIR/.bubblefsi.lock`, holding the owner's
/// pid): a second `bubblefsi run` into the directory is refused while the first runs. The
/// lock is the kernel's (flock(2)), released when its owner exits however it ends, so the file
/// a killed run leaves behind is a stale lock that the next run takes over. Removed on drop.
pub struct RunDirLock {
    file: std::fs::File,
    path: PathBuf,
    /// The pid a stale lock named (its run no longer holds it).
    pub taken_over_from: Option<String>,
}

/// The lock file's name in a run directory.
pub const LOCK_FILE: &str = ".bubblefsi.lock";

impl RunDirLock {
    /// Creates `dir` if needed and locks it for this process. A directory that cannot be
    /// created or locked, or that another live run holds (named by its pid), is an input error:
    /// nothing in it is touched.
    pub fn acquire(dir: &Path) -> Result<Self, CommandError> {
        use std::io::{Read, Seek, Write};
        use std::os::unix::fs::MetadataExt;
        let input = |what: &str, e: std::io::Error| {
            CommandError::Input(format!("--out {}: {what}: {e}", dir.display()))
        };
        std::fs::create_dir_all(dir).map_err(|e| input("cannot create the directory", e))?;
        let path = dir.join(LOCK_FILE);
        loop {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| input("cannot create the lock file", e))?;
            let mut owner = String::new();
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let _ = file.read_to_string(&mut owner);
                    let owner = owner.trim();
                    return Err(CommandError::Input(format!(
                        "--out {}: the directory is in use by another bubblefsi run (pid {}, \
                         its lock {}): give this run another --out, or wait for that one",
                        dir.display(),
                        if owner.is_empty() { "unknown" } else { owner },
                        path.display()
                    )));
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    return Err(input("cannot lock the directory", e))
                }
            }
            // the previous owner may have removed the file between our open and our lock
            let same = match (file.metadata(), std::fs::metadata(&path)) {
                (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                _ => false,
            };
            if !same {
                continue;
            }
            let _ = file.read_to_string(&mut owner);
            let owner = owner.trim().to_string();
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| writeln!(file, "{}", std::process::id()))
                .map_err(|e| input("cannot write the lock file", e))?;
            return Ok(RunDirLock {
                file,
                path,
                taken_over_from: (!owner.is_empty()).then_some(owner),
            });
        }
    }
}

impl Drop for RunDirLock {
    fn drop(&mut self) {
        // removed while still locked: a run that opened it meanwhile sees another file at the
        // path once it has the lock, and starts over
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}
