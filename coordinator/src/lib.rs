//! The `bubblefsi` coordinator: case files, runs, studies and plots. The command
//! implementations live in `io` (they read case files and write run directories); the
//! numerical work is in `fluid_bem`.
//!
//! # Embedding
//!
//! The root re-exports what a program needs to run cases itself: a case file resolved
//! ([`resolve_str`], [`load_case`]), run in this process into a run directory ([`run_to_dir`];
//! with structures, [`open_links`] and [`run_coupled_to_dir`]) or as `bubblefsi run` does
//! ([`run`]), and its figures drawn ([`write_run_figures`]). The free-field bubble of
//! `cases/rayleigh-free-field.toml` at the coarsest bubble mesh (8 segments), through one
//! cycle:
//!
//! ```
//! use fluid_bem::summary::{RunStatus, Summary};
//!
//! let resolved = coordinator::resolve_str(
//!     r#"
//!     name = "free-field"
//!     geometry = "axisymmetric"
//!     [liquid]
//!     density_kg_m3 = 1000.0
//!     ambient_pressure_pa = 1.0e5
//!     vapour_pressure_pa = 0.0
//!     gravity_m_s2 = 0.0
//!     surface_tension_n_m = 0.0
//!     [bubble]
//!     center_m = [0.0, 0.0, 0.0]
//!     initial_radius_m = 0.1485
//!     initial_gas_pressure_pa = 1.0e7
//!     polytropic_index = 1.25
//!     [time]
//!     end_s = 0.21
//!     [numerics]
//!     bubble_segments = 8
//!     [output]
//!     vtk_interval = 0
//!     "#,
//! )?;
//! // R_max from the energy balance, m, and T = R_max sqrt(rho / P_o), s
//! assert!((resolved.scales.length_m - 1.0).abs() < 1e-3);
//! assert!((resolved.scales.time_s - 0.1).abs() < 1e-4);
//!
//! let dir = std::env::temp_dir().join(format!("bubblefsi-embedding-{}", std::process::id()));
//! coordinator::run_to_dir(resolved, &dir, &mut fluid_bem::driver::NoObserver)?;
//! let summary: Summary =
//!     serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
//! std::fs::remove_dir_all(&dir)?;
//!
//! assert_eq!(summary.status, RunStatus::Completed);
//! let r_max_m = summary.bubble.max_equivalent_radius_m.unwrap();
//! assert!((r_max_m - 1.0).abs() < 0.01, "{r_max_m}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod case;
pub mod io;
pub mod plot;

pub use case::{resolve, resolve_str, CaseError, CaseFile, Resolved, StructureSpec};
pub use io::figures::{plot, write_run_figures, FigureError, PlotOptions};
pub use io::in_process::{run_coupled_to_dir, run_to_dir, write_resolved_case, InProcessError};
pub use io::load_case;
pub use io::run::{run, FluidMode};
pub use io::structure::{open_links, OpenLinksError, StructureMode};

/// A failed command: bad input (exit status 2) or a run that did not complete (1).
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// The case file, an option or an input directory cannot be used.
    #[error("{0}")]
    Input(String),
    /// The command ran but did not complete.
    #[error("{0}")]
    Failed(String),
}

impl CommandError {
    /// The process's exit status for this error: 2 for bad input, 1 for a failed run.
    pub fn exit_code(&self) -> u8 {
        match self {
            CommandError::Input(_) => 2,
            CommandError::Failed(_) => 1,
        }
    }
}
