//! `bubblefsi protocol-check [--timeout-s T] -- PROGRAM ARGS...`: the command line of the
//! conformance kit. The driver itself is `protocol::conformance` (it needs only the wire, the
//! transport and the child process, so the protocol's own tests run it too); this module turns
//! the command line into its options and its report into the exit status.

use crate::CommandError;
use std::time::Duration;

/// The program and its arguments: the words after `--` as they are or, when a single word
/// is given that names no file (`protocol-check -- "python3 my_structure.py --nodes 65"`, the
/// string a `--structure-cmd` takes), that word split as `--structure-cmd` is.
pub fn program_and_args(words: &[String]) -> Result<(String, Vec<String>), CommandError> {
    match words {
        [] => Err(CommandError::Input(
            "protocol-check needs the structure program: bubblefsi protocol-check -- PROGRAM ARGS..."
                .into(),
        )),
        [one] if !std::path::Path::new(one).exists() => {
            super::processes::split_command(one, "protocol-check")
                .map_err(|e| CommandError::Input(e.to_string()))
        }
        [program, args @ ..] if !program.is_empty() => Ok((program.clone(), args.to_vec())),
        _ => Err(CommandError::Input(
            "protocol-check: the program name is empty".into(),
        )),
    }
}

/// Runs the conformance sessions against `words` (program and arguments) with replies
/// awaited at most `timeout_s` seconds, prints the report on stdout; a failed check is a
/// failed command (exit status 1), a bad command line an input error (2).
pub fn protocol_check(words: &[String], timeout_s: f64) -> Result<(), CommandError> {
    if !(timeout_s.is_finite() && timeout_s > 0.0 && timeout_s <= 3600.0) {
        return Err(CommandError::Input(format!(
            "--timeout-s {timeout_s}: expected a number of seconds in (0, 3600]"
        )));
    }
    let (program, args) = program_and_args(words)?;
    let mut opts = protocol::conformance::CheckOptions::new(program, args);
    opts.timeout = Duration::from_secs_f64(timeout_s);
    let report = protocol::conformance::run(&opts);
    print!("{}", report.render());
    if report.passed() {
        Ok(())
    } else {
        let first = report
            .failures()
            .next()
            .map(|c| format!("{}: {}: {}", c.session, c.what, c.detail))
            .unwrap_or_default();
        Err(CommandError::Failed(format!(
            "protocol-check: {} of {} checks failed; the first: {first}",
            report.failures().count(),
            report.checks.len()
        )))
    }
}
