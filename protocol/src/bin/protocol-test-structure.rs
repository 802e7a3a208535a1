//! A structure peer for the protocol's tests and benchmark: serves the deterministic
//! `protocol::testing::EchoSolver` over iceoryx2 until the fluid shuts it down.
//!
//! ```text
//! protocol-test-structure --prefix P --service BASE [--nodes N | --sphere LEVELS]
//!     [--mode echo|hang:STEP|fail:STEP] [--accelerations] [--slice-ms MS]
//!     [--idle-timeout-s S] [--initial-values N] [--root PATH]
//! ```
//! Exit status 0 after a shutdown, 1 with the error on stderr otherwise, 2 for bad arguments.

use std::process::ExitCode;
use std::time::Duration;

use protocol::testing::{axisymmetric_arc, icosphere, EchoMode, EchoSolver};
use protocol::IpcConfig;

fn parse() -> Result<(IpcConfig, EchoSolver), String> {
    let mut prefix = None;
    let mut service = None;
    let mut nodes = 100usize;
    let mut sphere = None;
    let mut mode = EchoMode::Echo;
    let mut acc = false;
    let mut slice_ms = 50u64;
    let mut idle = None;
    let mut initial = None;
    let mut root = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--prefix" => prefix = Some(val()?),
            "--service" => service = Some(val()?),
            "--nodes" => nodes = val()?.parse().map_err(|e| format!("--nodes: {e}"))?,
            "--sphere" => sphere = Some(val()?.parse().map_err(|e| format!("--sphere: {e}"))?),
            "--mode" => {
                let v = val()?;
                mode = match v.split_once(':') {
                    None if v == "echo" => EchoMode::Echo,
                    Some(("hang", s)) => {
                        EchoMode::HangAt(s.parse().map_err(|e| format!("--mode: {e}"))?)
                    }
                    Some(("fail", s)) => {
                        EchoMode::FailAt(s.parse().map_err(|e| format!("--mode: {e}"))?)
                    }
                    _ => return Err(format!("--mode: unknown mode '{v}'")),
                }
            }
            "--accelerations" => acc = true,
            "--slice-ms" => slice_ms = val()?.parse().map_err(|e| format!("--slice-ms: {e}"))?,
            "--idle-timeout-s" => {
                idle = Some(Duration::from_secs_f64(
                    val()?
                        .parse()
                        .map_err(|e| format!("--idle-timeout-s: {e}"))?,
                ))
            }
            "--initial-values" => {
                initial = Some(
                    val()?
                        .parse()
                        .map_err(|e| format!("--initial-values: {e}"))?,
                )
            }
            "--root" => root = Some(val()?.into()),
            _ => return Err(format!("unknown argument '{a}'")),
        }
    }
    let mut cfg = IpcConfig::new(
        prefix.ok_or("--prefix is required")?,
        service.ok_or("--service is required")?,
    );
    cfg.slice = Duration::from_millis(slice_ms);
    cfg.idle_timeout = idle;
    cfg.root_path = root;
    let surface = match sphere {
        Some(levels) => icosphere(1.0, levels),
        None => axisymmetric_arc(nodes),
    };
    cfg.initial_max_values =
        initial.unwrap_or(3 * surface.node_count() * surface.geometry.dimension());
    let mut solver = EchoSolver::new(surface);
    solver.accelerations = acc;
    solver.mode = mode;
    Ok((cfg, solver))
}

fn main() -> ExitCode {
    let (cfg, solver) = match parse() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match protocol::serve(&cfg, solver) {
        Ok(summary) => {
            eprintln!("served {} steps", summary.steps);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
