//! A resolved case run in this process into a run directory: `case.resolved.toml`, then the
//! fluid's input of the case through `fluid_bem::io::run::run_fluid_to_dir`, exactly as the
//! `fluid-bem` process runs it (the same outputs, bit for bit).

use crate::case::{fluid_input, Resolved};
use fluid_bem::coupling::StructureLink;
use fluid_bem::driver::Observer;
use fluid_bem::io::run::{run_fluid_to_dir, RunReport};
use std::fs;
use std::path::{Path, PathBuf};

/// Why a resolved case could not be run in this process.
#[derive(Debug, thiserror::Error)]
pub enum InProcessError {
    /// The run directory or a file in it could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The directory or file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The case could not be written as TOML.
    #[error("case.resolved.toml: {0}")]
    ResolvedCase(#[from] toml::ser::Error),
    /// A body moves in a way the fluid's input cannot describe.
    #[error("a body's motion has no description in a fluid input (a motion written in code)")]
    UndescribedMotion,
    /// The fluid could not write its run directory.
    #[error(transparent)]
    Fluid(#[from] fluid_bem::io::run::RunDirError),
}

/// The error of writing `path`.
fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> InProcessError + '_ {
    move |source| InProcessError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `case.resolved.toml`: the case as run, with its defaults filled in and its scales.
pub fn write_resolved_case(dir: &Path, resolved: &Resolved) -> Result<(), InProcessError> {
    fs::create_dir_all(dir).map_err(write_error(dir))?;
    let s = resolved.scales;
    let mut toml_text = format!(
        "# Resolved by bubblefsi {}: the case as run, with defaults filled in.\n# Scales: R_max = {:.6e} m, P_o = {:.6e} Pa, T = R_max sqrt(rho/P_o) = {:.6e} s\n",
        env!("CARGO_PKG_VERSION"),
        s.length_m,
        s.pressure_pa,
        s.time_s
    );
    if let Some(c) = &resolved.charge {
        toml_text += &format!(
            "# Charge {}: similitude R_max = {:.6e} m, period = {:.6e} s; initial radius {:.6e} m, gas pressure {:.6e} Pa\n",
            c.explosive, c.similitude_max_radius_m, c.similitude_period_s, c.initial_radius_m, c.initial_gas_pressure_pa
        );
    }
    toml_text += &toml::to_string(&resolved.case)?;
    let p = dir.join("case.resolved.toml");
    crate::io::write_atomically(&p, toml_text).map_err(write_error(&p))
}

/// Runs `resolved`, writing every output into `dir`; `extra` sees every step too (progress).
/// Returns Err only when the run directory itself cannot be written.
pub fn run_to_dir(
    resolved: Resolved,
    dir: &Path,
    extra: &mut dyn Observer,
) -> Result<RunReport, InProcessError> {
    run_coupled_to_dir(resolved, dir, extra, Vec::new())
}

/// Like [`run_to_dir`], with one structure link per structure-driven body of the case (in
/// the order of `resolved.structures`). Writes `case.resolved.toml`, then runs the fluid's
/// input of the case ([`fluid_input`]), as the `fluid-bem` process would.
pub fn run_coupled_to_dir(
    resolved: Resolved,
    dir: &Path,
    extra: &mut dyn Observer,
    links: Vec<Box<dyn StructureLink>>,
) -> Result<RunReport, InProcessError> {
    let input = fluid_input(&resolved).ok_or(InProcessError::UndescribedMotion)?;
    write_resolved_case(dir, &resolved)?;
    Ok(run_fluid_to_dir(&input, dir, extra, links)?)
}
