//! `fluid-bem`: the fluid process of bubblefsi, the master of a coupled run. `fluid-bem run
//! FILE` reads a fluid input (written by the coordinator, `fluid_bem::input`), connects to the
//! structures it names over iceoryx2, advances the bubble and drives them, and writes the run
//! directory (history.csv, ParaView files, contours, summary.json; its log is appended to
//! run.log there). Exit status: 0 for a completed run, 1 for a run that failed, 2 for an input
//! file that cannot be read.

use anyhow::Context;
use clap::{Parser, Subcommand};
use fluid_bem::input::FluidInput;
use fluid_bem::io::output::write_summary;
use fluid_bem::io::progress::{init_logging, Progress, INTERRUPTED_REASON};
use fluid_bem::io::run::{failed_summary, run_fluid_to_dir};
use fluid_bem::summary::RunStatus;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set on SIGINT / SIGTERM: the run stops after its current step.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[derive(Parser)]
#[command(
    name = "fluid-bem",
    version,
    about = "Axisymmetric BEM bubble solver: the fluid process (the master) of bubblefsi"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a fluid input file (`fluid.toml`, written by `bubblefsi run`).
    Run {
        input: PathBuf,
        /// The run directory [default: the input file's directory].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn read_input(path: &Path) -> anyhow::Result<FluidInput> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    FluidInput::parse(&text).with_context(|| format!("{}", path.display()))
}

/// Runs `input` into `dir`: Ok(true) when the run completed.
fn run(input: &FluidInput, dir: &Path, quiet: bool) -> anyhow::Result<bool> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    init_logging(Some(&dir.join("run.log")));
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed));
    tracing::info!(
        "fluid: {} ({} bodies, {} structures) into {}",
        input.name,
        input.scene.bodies.len(),
        input.structures.len(),
        dir.display()
    );
    let mut links = Vec::new();
    for structure in &input.structures {
        let mut abort = || {
            INTERRUPTED
                .load(Ordering::Relaxed)
                .then(|| INTERRUPTED_REASON.to_string())
        };
        match fluid_bem::link::connect_ipc(structure, input.scales, &mut abort, Some(&INTERRUPTED))
        {
            Ok(link) => links.push(link),
            Err(e) => {
                let summary = failed_summary(input, e.to_string());
                write_summary(dir, &summary).map_err(anyhow::Error::msg)?;
                tracing::error!("{e}");
                return Ok(false);
            }
        }
    }
    let mut progress = Progress::new(
        input.scene.end_time,
        input.scales.time_s,
        quiet,
        &INTERRUPTED,
    );
    let report = run_fluid_to_dir(input, dir, &mut progress, links).map_err(anyhow::Error::msg)?;
    progress.finish();
    let s = &report.summary;
    if s.status == RunStatus::Completed {
        tracing::info!(
            "fluid: completed ({}) in {} steps, {:.2} s",
            s.stop_reason.as_deref().unwrap_or("?"),
            s.run.steps,
            s.run.wall_s
        );
        Ok(true)
    } else {
        tracing::error!(
            "fluid: failed: {}",
            s.error.as_deref().unwrap_or("unknown error")
        );
        Ok(false)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { input, out, quiet } => {
            let fluid = match read_input(&input) {
                Ok(f) => f,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    return ExitCode::from(2);
                }
            };
            let dir = out.unwrap_or_else(|| {
                input
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| PathBuf::from("."))
            });
            match run(&fluid, &dir, quiet) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::from(1),
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
    }
}
