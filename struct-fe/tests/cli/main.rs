//! The `struct-fe` executable: its commands and `serve` over the protocol, one binary (needs the
//! `cli` feature).
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

mod commands;
mod serve;
mod shell_serve;
