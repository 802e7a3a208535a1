//! The `bubblefsi` coordinator: case files, runs, studies and plots.

pub mod plot;
