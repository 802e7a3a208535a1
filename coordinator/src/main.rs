//! `bubblefsi`: command line of the bubble-structure interaction code.

use clap::{Parser, Subcommand};
use coordinator::CommandError;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bubblefsi",
    version,
    about = "Bubble dynamics near structures: BEM fluid, FE structure, coupled"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file; results go to results/<name>/ unless --out is given. The run owns that
    /// directory while it runs (a second run into it is refused); summary.json and the last
    /// line of run.log say how it ended. Exit status 0 completed, 1 failed during the run, 2
    /// bad input or command line.
    Run {
        case: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Where structures run: "process" (struct-fe, the default) or "in-process" (in the
        /// fluid's process, which is then the coordinator's: everything in one process).
        #[arg(long, default_value = "process")]
        structure: String,
        /// Where the fluid runs: "process" (fluid-bem, the default: the coordinator only
        /// supervises) or "in-process" (in the coordinator; the same results).
        #[arg(long, default_value = "process")]
        fluid: String,
        /// Your own fluid program (with its arguments) instead of fluid-bem; `run FILE --out
        /// DIR` (and `--quiet`) are appended, FILE the fluid input the coordinator writes
        /// (`fluid.toml`, `fluid_bem::input`). Split into words as --structure-cmd is.
        #[arg(long)]
        fluid_cmd: Option<String>,
        /// Your own structure program (with its arguments) instead of struct-fe; `--prefix P
        /// --service S` are appended and `{structure_file}` is replaced by the structure file
        /// (docs/PROTOCOL.md, docs/STRUCTURE.md). Split into words as a shell does, without
        /// running one: quote a path with spaces ('my dir/solver' or "my dir/solver") or
        /// escape them (my\ dir/solver).
        #[arg(long)]
        structure_cmd: Option<String>,
    },
    /// Validate a case file and print the resolved scene with its derived scales.
    Check { case: PathBuf },
    /// Run a case on a ladder of resolutions and write study.csv and an error-vs-run-time plot.
    Study {
        case: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        /// Number of resolution levels (2 to 6).
        #[arg(long, default_value_t = 4)]
        levels: usize,
    },
    /// Stability table of the coupling schemes: the case and four hard variants (stiff, light,
    /// strong-bubble, small-standoff), each with every scheme, on a shortened run; writes
    /// stability.csv and stability.md into --out [default: results/stability/<name>].
    Stability {
        case: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fraction of the case's end time each run covers, in (0, 1].
        #[arg(long, default_value_t = 0.3)]
        end_fraction: f64,
        /// Where structures run: "in-process" (the default here) or "process" (struct-fe).
        #[arg(long, default_value = "in-process")]
        structure: String,
        /// Only these variants (comma-separated: base, stiff, light, strong-bubble,
        /// small-standoff).
        #[arg(long)]
        variants: Option<String>,
        /// Only these schemes (comma-separated: explicit, explicit-am, constant, aitken,
        /// iqn-ils, iqn-ils-am).
        #[arg(long)]
        schemes: Option<String>,
    },
    /// Natural modes of the case's finite-element structures, dry and in the liquid (the BEM's
    /// added mass at the initial state), against the bubble's period; writes modes.csv and
    /// modes.md into --out [default: results/<name>-modes].
    Modes {
        case: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        /// Number of modes per structure (the lowest).
        #[arg(long, default_value_t = 8)]
        count: usize,
    },
    /// Check a structure program against the coupling protocol (docs/PROTOCOL.md, "Checking
    /// your structure"): starts `PROGRAM ARGS --prefix P --service S` as `run --structure-cmd`
    /// does, drives it as the fluid through the handshake, the initial loads, coupling windows
    /// with checkpoints and a rejected window, the added-mass operator if declared, the
    /// shutdown, an abort and a handshake refusal, and prints one line per check. Exit status 0
    /// all passed, 1 a check failed, 2 bad command line.
    ProtocolCheck {
        /// How long the program may take to serve after its start, to answer one request and
        /// to exit after the shutdown, s.
        #[arg(long, default_value_t = 10.0)]
        timeout_s: f64,
        /// The structure program and its arguments, after `--`.
        #[arg(last = true, required = true, value_name = "PROGRAM ARGS")]
        command: Vec<String>,
    },
    /// Figures (SVG and PNG) of run directories: bubble contours with the bodies, pressures,
    /// poles, radius, displacements; with several runs, comparison figures and tables too.
    Plot {
        /// Run directories (written by `bubblefsi run`).
        #[arg(required = true)]
        run_dirs: Vec<PathBuf>,
        /// Where the comparison of several runs goes [default: results/compare].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Factor on the bodies' displacements in the contour figure.
        #[arg(long, default_value_t = 1.0)]
        exaggeration: f64,
    },
}

/// The log: stderr, and with `log_file` a new run.log (the fluid process appends to it too).
fn init_logging(log_file: Option<PathBuf>) {
    let log = log_file.filter(|p| {
        p.parent()
            .is_none_or(|d| std::fs::create_dir_all(d).is_ok())
            && std::fs::File::create(p).is_ok()
    });
    fluid_bem::io::progress::init_logging(log.as_deref());
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), CommandError> = match cli.command {
        Command::Run {
            case,
            out,
            quiet,
            structure,
            structure_cmd,
            fluid,
            fluid_cmd,
        } => {
            use coordinator::io::run::FluidMode;
            use coordinator::io::structure::StructureMode;
            let mode = match (structure.as_str(), structure_cmd) {
                (_, Some(cmd)) => Ok(StructureMode::Command(cmd)),
                ("process", None) => Ok(StructureMode::Process),
                ("in-process", None) => Ok(StructureMode::InProcess),
                (other, None) => Err(CommandError::Input(format!(
                    "--structure {other}: use \"process\" or \"in-process\""
                ))),
            };
            let fluid_mode = match (fluid.as_str(), fluid_cmd) {
                (_, Some(cmd)) => Ok(FluidMode::Command(cmd)),
                ("process", None) => Ok(FluidMode::Process),
                ("in-process", None) => Ok(FluidMode::InProcess),
                (other, None) => Err(CommandError::Input(format!(
                    "--fluid {other}: use \"process\" or \"in-process\""
                ))),
            };
            let mode = mode.and_then(|m| fluid_mode.map(|f| (m, f)));
            // Ctrl-C stops the run after the current step; the structure is shut down and the
            // outputs are finished
            let _ = ctrlc::set_handler(|| {
                coordinator::io::run::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
            });
            // validate first: bad input leaves no directory and no log behind
            mode.and_then(|mode| {
                coordinator::io::run::prepare(&case, out.as_deref()).map(|r| (r, mode))
            })
            .and_then(|((resolved, dir), (mode, fluid_mode))| {
                // the run owns its directory before it writes anything there (run.log too)
                let lock = coordinator::io::run::RunDirLock::acquire(&dir)?;
                init_logging(Some(dir.join("run.log")));
                if let Some(pid) = &lock.taken_over_from {
                    tracing::info!(
                        "took over the lock of {} from pid {pid}, which no longer holds it",
                        dir.display()
                    );
                }
                let result =
                    coordinator::io::run::run_resolved(resolved, &dir, quiet, &mode, &fluid_mode)
                        .map(|_| println!("{}", dir.join("summary.json").display()));
                drop(lock);
                result
            })
        }
        Command::Check { case } => {
            init_logging(None);
            coordinator::io::check::check(&case).map(|text| print!("{text}"))
        }
        Command::Study { case, out, levels } => {
            init_logging(None);
            coordinator::io::study::study(&case, out.as_deref(), levels)
                .map(|dir| println!("{}", dir.join("study.csv").display()))
        }
        Command::Stability {
            case,
            out,
            end_fraction,
            structure,
            variants,
            schemes,
        } => {
            use coordinator::io::stability::{parse_keys, StabilityOptions, SCHEMES, VARIANTS};
            use coordinator::io::structure::StructureMode;
            init_logging(None);
            let _ = ctrlc::set_handler(|| {
                coordinator::io::run::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
            });
            let opts = (|| {
                let mode = match structure.as_str() {
                    "process" => StructureMode::Process,
                    "in-process" => StructureMode::InProcess,
                    other => {
                        return Err(CommandError::Input(format!(
                            "--structure {other}: use \"process\" or \"in-process\""
                        )))
                    }
                };
                let mut o = StabilityOptions {
                    end_fraction,
                    mode,
                    ..Default::default()
                };
                if let Some(v) = &variants {
                    o.variants = parse_keys(v, &VARIANTS, "variants")?;
                }
                if let Some(s) = &schemes {
                    o.schemes = parse_keys(s, &SCHEMES, "schemes")?;
                }
                Ok(o)
            })();
            opts.and_then(|o| coordinator::io::stability::stability(&case, out.as_deref(), &o))
                .map(|(dir, md)| {
                    print!("{md}");
                    println!("\n{}", dir.join("stability.csv").display());
                })
        }
        Command::Modes { case, out, count } => {
            init_logging(None);
            coordinator::io::modes::modes(&case, out.as_deref(), count).map(|(dir, md)| {
                print!("{md}");
                println!("{}", dir.join("modes.csv").display());
            })
        }
        Command::ProtocolCheck { timeout_s, command } => {
            coordinator::io::protocol_check::protocol_check(&command, timeout_s)
        }
        Command::Plot {
            run_dirs,
            out,
            exaggeration,
        } => {
            let opts = coordinator::io::figures::PlotOptions { exaggeration };
            coordinator::io::figures::plot(&run_dirs, out.as_deref(), &opts).map(|files| {
                for f in files {
                    println!("{}", f.display());
                }
            })
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
