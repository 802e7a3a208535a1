//! The protocol's integration tests, one binary: messages and handshake, the iceoryx2 and in-process
//! transports, the Python peer, faults.
//!
//! Grouped in one binary so that the workspace links a handful of test executables, not forty;
//! each module is one former test file.

#[path = "../common/mod.rs"]
mod common;

mod added_mass;
mod conformance;
mod doc_recipes;
mod equivalence;
mod faults;
mod handshake;
mod python_peer;
mod round_trip;
