//! The `bubblefsi` coordinator: case files, runs, studies and plots. The command
//! implementations live in `io` (they read case files and write run directories); the
//! numerical work is in `fluid_bem`.

#![warn(missing_docs)]

pub mod case;
pub mod io;
pub mod plot;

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
