//! The `bubblefsi` executable's behaviour, one binary: the CLI and its errors, plots, the three
//! processes and their failures.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

#[path = "../common/mod.rs"]
mod common;

mod abort;
mod bad_values;
mod cli;
mod coupled;
mod faults;
mod limits;
mod nan_guard;
mod plot;
mod protocol_check;
mod signals;
mod sound_speed;
