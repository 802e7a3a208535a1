//! The conformance kit (`protocol::conformance`, `bubblefsi protocol-check`): the test peer and
//! the Python example pass it; five broken peers fail it, each with one precise failure (a
//! reply of the wrong size, a NaN, a wrong step echo, no reply at all, a departure without a
//! shutdown), the hung one given up on within the timeout and killed; nothing of any session
//! is left behind. (struct-fe is checked in the coordinator's tests, which build it.)

use std::time::{Duration, Instant};

use protocol::conformance::{run, CheckOptions, Report};

fn test_peer(extra: &[&str]) -> CheckOptions {
    let mut args: Vec<String> = ["--nodes", "21", "--accelerations", "--slice-ms", "20"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    let mut o = CheckOptions::new(env!("CARGO_BIN_EXE_protocol-test-structure"), args);
    o.timeout = Duration::from_secs(3);
    o
}

/// The one failed check's line; panics unless exactly one check failed.
fn only_failure(r: &Report) -> String {
    let failed: Vec<_> = r.failures().collect();
    assert_eq!(failed.len(), 1, "{}", r.render());
    let c = failed[0];
    format!("{}: {}: {}", c.session, c.what, c.detail)
}

/// No check line carries Rust debug output (a struct, `Some(`, a Duration's `1.5s`).
fn assert_plain(r: &Report) {
    let text = r.render();
    for bad in ["{ ", "Some(", "None", "\\n"] {
        assert!(!text.contains(bad), "{bad}: {text}");
    }
}

#[test]
fn the_test_peer_passes_every_check() {
    let r = run(&test_peer(&[]));
    println!("{}", r.render());
    assert!(r.passed(), "{}", r.render());
    assert!(r.checks.len() >= 25, "{}", r.render());
    let text = r.render();
    assert_eq!(text.matches("clean-up: nothing of the prefix").count(), 3);
    assert_eq!(
        text.matches("exit: exit status 0 after the shutdown")
            .count(),
        3
    );
    assert!(text.contains("refused with status 1"), "{text}");
    assert!(text.contains("loads 0.1003-0.1005 MPa"), "{text}");
    assert_plain(&r);
}

#[test]
fn a_reply_of_the_wrong_size_fails_naming_the_sizes() {
    let r = run(&test_peer(&["--fault", "size:2"]));
    let f = only_failure(&r);
    println!("{f}");
    assert!(
        f.starts_with("main: step 2 iteration 0: ")
            && f.contains("the reply holds 126 values; displacements, velocities, accelerations of 21 nodes x 2 components and the solve time need 127"),
        "{f}"
    );
    assert_plain(&r);
}

#[test]
fn a_nan_in_a_reply_fails_naming_the_field_node_and_component() {
    let r = run(&test_peer(&["--mode", "nan:1"]));
    let f = only_failure(&r);
    println!("{f}");
    assert!(
        f.starts_with("main: step 1 iteration 0: ")
            && f.contains("the velocity of wetted node 20, component z (1) is NaN m/s"),
        "{f}"
    );
}

#[test]
fn a_wrong_step_echo_fails_naming_both_steps() {
    let r = run(&test_peer(&["--fault", "step:3"]));
    let f = only_failure(&r);
    println!("{f}");
    assert!(
        f.contains("step 3 iteration 0: ")
            && f.contains(
                "the reply is for step 4 iteration 0, the request was step 3 iteration 0"
            ),
        "{f}"
    );
}

#[test]
fn a_peer_that_never_replies_is_given_up_within_the_timeout_and_killed() {
    // `--initial-values 777` (a slice capacity, harmless) marks this test's processes
    let mut o = test_peer(&["--mode", "hang:1", "--initial-values", "777"]);
    o.timeout = Duration::from_millis(1500);
    let started = Instant::now();
    let r = run(&o);
    let took = started.elapsed();
    let f = only_failure(&r);
    println!("{f} ({took:?} for the three sessions)");
    assert!(
        f.contains("step 1 iteration 0: ")
            && f.contains("no reply to step 1 iteration 0 within 1500 ms: the structure is alive but does not answer"),
        "{f}"
    );
    // the hung session took the timeout, then the kill; the other two are quick
    assert!(took < Duration::from_secs(10), "{took:?}");
    // killed: none of this test's peers is left
    let alive = std::process::Command::new("pgrep")
        .args(["-f", "hang:1 --initial-values 777"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    assert!(alive.is_empty(), "still running: {alive}");
}

#[test]
fn a_peer_that_leaves_without_a_shutdown_fails_saying_so() {
    let r = run(&test_peer(&["--fault", "exit:2"]));
    let f = only_failure(&r);
    println!("{f}");
    assert!(
        f.contains("step 2 iteration 0: ")
            && f.contains("the structure left without a shutdown")
            && f.contains("exit status 0")
            && f.contains("leaving without a shutdown (--fault exit)"),
        "{f}"
    );
}

#[test]
fn the_python_example_passes_every_check() {
    if !crate::python_peer::python_available() {
        return;
    }
    let mut o = CheckOptions::new(
        "python3",
        vec![
            crate::python_peer::script().display().to_string(),
            "--nodes".into(),
            "21".into(),
        ],
    );
    o.timeout = Duration::from_secs(20);
    let r = run(&o);
    println!("{}", r.render());
    assert!(r.passed(), "{}", r.render());
    let text = r.render();
    assert!(
        text.contains("capabilities: accelerations, checkpoint, tractions"),
        "{text}"
    );
    assert!(
        text.contains("PASS main: rejected window (step 2, iterations 2 and 3)"),
        "{text}"
    );
    assert_eq!(text.matches("clean-up: nothing of the prefix").count(), 3);
}
