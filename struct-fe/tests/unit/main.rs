//! struct-fe's behaviour tests (bad input, output files), one binary.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

mod bad_input;
#[cfg(feature = "server")]
mod config_keys;
mod output;
