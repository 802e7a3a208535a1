//! `fluid-bem`: the fluid process. Runs a case file on its own (bodies fixed or prescribed in
//! this process) and writes the run directory. The coordinator (`bubblefsi run`) is the usual
//! entry point; this binary is what it will spawn once the structure process is coupled.

use clap::Parser;
use fluid_bem::driver::NoObserver;
use fluid_bem::io::{output::read_case, run::run_to_dir};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fluid-bem",
    version,
    about = "Axisymmetric BEM bubble solver (the fluid process of bubblefsi)"
)]
struct Args {
    /// Case file (TOML).
    case: PathBuf,
    /// Run directory (default results/<name>).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let text = match read_case(&args.case) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let resolved = match fluid_bem::case::resolve_str(&text) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", args.case.display());
            return ExitCode::from(2);
        }
    };
    let dir = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&resolved.case.name));
    match run_to_dir(resolved, &dir, &mut NoObserver) {
        Ok(report) if report.summary.status == "completed" => ExitCode::SUCCESS,
        Ok(report) => {
            eprintln!(
                "error: run failed: {}",
                report.summary.error.unwrap_or_default()
            );
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
