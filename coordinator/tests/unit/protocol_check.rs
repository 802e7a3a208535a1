//! `bubblefsi protocol-check`: struct-fe passes it with the structure files the coordinator
//! writes for a rigid body (`cases/sphere-1.5-moving.toml`) and for an axisymmetric FE sphere
//! (`cases/sphere-1.5-flexible.toml`), the added-mass window included; the command line's
//! errors are exit status 2, a program that cannot be started a failed check (1), a broken
//! peer too, with its precise line; a single quoted word after `--` is split as
//! `--structure-cmd` is.
//! The broken peers and the Python example are checked in the protocol crate's tests
//! (`protocol/tests/unit/conformance.rs`), where the test peer binary is built.

use std::io::Read;
use std::path::Path;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::common::{self, root};

/// `bubblefsi protocol-check ARGS`: exit status, stdout, stderr; killed (and the test failed)
/// if it runs past `limit`.
fn protocol_check(args: &[&str], limit: Duration) -> (ExitStatus, String, String) {
    let mut child = common::bubblefsi_command()
        .arg("protocol-check")
        .args(args)
        .current_dir(root())
        .env_remove("BUBBLEFSI_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("protocol-check did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (
        status,
        out_reader.join().unwrap(),
        err_reader.join().unwrap(),
    )
}

/// The structure file `bubblefsi run` writes for the first body of `case`, in `dir`.
fn structure_file_of(case: &str, dir: &Path) -> std::path::PathBuf {
    let resolved = coordinator::load_case(&root().join(case)).unwrap();
    let spec = &resolved.structures[0];
    let text = coordinator::io::structure::structure_file(spec).unwrap();
    let file = dir.join(format!("structure-{}.toml", spec.name));
    std::fs::write(&file, text).unwrap();
    file
}

fn assert_struct_fe_passes(case: &str, name: &str) {
    let struct_fe = common::built("struct-fe", "struct-fe");
    let dir = common::TempDir::new("protocol-check", name);
    let file = structure_file_of(case, dir.path());
    let (status, out, err) = protocol_check(
        &[
            "--timeout-s",
            "60",
            "--",
            struct_fe.to_str().unwrap(),
            "serve",
            file.to_str().unwrap(),
        ],
        Duration::from_secs(300),
    );
    println!("{out}");
    assert!(status.success(), "{out}\n{err}");
    let passed = out
        .lines()
        .last()
        .and_then(|l| l.strip_prefix("all "))
        .and_then(|l| l.strip_suffix(" checks passed"))
        .and_then(|n| n.parse::<usize>().ok())
        .unwrap_or_else(|| panic!("no summary line: {out}"));
    assert_eq!(
        passed,
        out.lines().filter(|l| l.starts_with("PASS ")).count()
    );
    // struct-fe declares the added-mass operator and checkpoints: both were driven, and the
    // three sessions ended with a clean exit and nothing left behind
    for needle in [
        "PASS main: restore with added mass (step 4, iterations 0 and 1): the same loads",
        "PASS main: rejected window (step 2, iterations 2 and 3)",
        "PASS main: step 2 iteration 1: a stale iteration",
        "PASS abort: abort (SHUTDOWN without CONVERGED",
        "PASS refusal: handshake refusal",
    ] {
        assert!(out.contains(needle), "{needle}: {out}");
    }
    assert_eq!(out.matches(": exit: exit status 0").count(), 3, "{out}");
    assert_eq!(
        out.matches(": clean-up: nothing of the prefix").count(),
        3,
        "{out}"
    );
    assert!(!out.contains("FAIL"), "{out}");
}

#[test]
fn struct_fe_rigid_body_passes_protocol_check() {
    assert_struct_fe_passes("cases/sphere-1.5-moving.toml", "rigid");
}

#[test]
fn struct_fe_axisymmetric_fe_sphere_passes_protocol_check() {
    assert_struct_fe_passes("cases/sphere-1.5-flexible.toml", "fe");
}

#[test]
fn protocol_check_command_line_errors_are_exit_status_2() {
    for args in [
        &[][..],
        &["--timeout-s", "-1", "--", "true"][..],
        &["--timeout-s", "x", "--", "true"][..],
        &["--", "'unterminated"][..],
    ] {
        let (status, out, err) = protocol_check(args, Duration::from_secs(30));
        assert_eq!(status.code(), Some(2), "{args:?}: {out}\n{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_program_that_cannot_start_fails_the_check_naming_it() {
    let (status, out, err) = protocol_check(
        &["--timeout-s", "5", "--", "/nonexistent/structure", "--x"],
        Duration::from_secs(60),
    );
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(
        out.contains("FAIL main: start: cannot start /nonexistent/structure: "),
        "{out}"
    );
    assert!(err.contains("checks failed"), "{err}");
}

#[test]
fn a_single_quoted_command_is_split_and_a_broken_peer_fails_with_exit_status_1() {
    let peer = common::built("protocol", "protocol-test-structure");
    let cmd = format!("{} --nodes 9 --accelerations", peer.display());
    let (status, out, err) =
        protocol_check(&["--timeout-s", "5", "--", &cmd], Duration::from_secs(60));
    assert!(status.success(), "{out}\n{err}");
    assert!(out.contains("9 wetted nodes (axisymmetric)"), "{out}");
    let broken = format!("{cmd} --fault step:1");
    let (status, out, err) = protocol_check(
        &["--timeout-s", "5", "--", &broken],
        Duration::from_secs(60),
    );
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(
        out.contains("FAIL main: step 1 iteration 0: next window (CONVERGED | WRITE_CHECKPOINT): the reply is for step 2 iteration 0, the request was step 1 iteration 0"),
        "{out}"
    );
    assert_eq!(out.matches("FAIL ").count(), 1, "{out}");
    assert!(err.contains("protocol-check: 1 of "), "{err}");
}
