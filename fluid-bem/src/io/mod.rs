//! File input and output. Only this module (and the binaries) touch the file system.

pub mod fault;
pub mod output;
pub mod progress;
pub mod run;
pub mod vtk;
