//! A hung structure, at the coordinator level: a structure process that is alive but hangs mid-run
//! stops `bubblefsi run` at the case's `[coupling] step_timeout_s` with a clear error, the outputs
//! written so far stay readable, and nothing of the run's iceoryx2 domain stays behind.
//!
//! The structure is the protocol's test peer `protocol-test-structure --fixed` (zero
//! kinematics: the sphere held in place, a run the fluid can make) with `--mode hang:STEP`
//! (it sleeps for ever inside that step).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::common;

use crate::common::root;

/// A fresh directory of this test alone.
fn temp(name: &str) -> PathBuf {
    common::temp("faults", name)
}

/// The protocol's test peer, next to `bubblefsi` (built here, so that it is never older than
/// this test).
fn test_structure() -> PathBuf {
    common::built("protocol", "protocol-test-structure")
}

/// Entries anywhere under `dir` whose name starts with `prefix`.
fn entries_with_prefix(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        if e.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path.clone());
        }
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            entries_with_prefix(&path, prefix, found);
        }
    }
}

/// What a run of the `bubblefsi` process `pid` left in shared memory and in the iceoryx2 root
/// folder: its per-run domains are named `bfsi<pid>x...` (`coordinator::io::structure::
/// unique_prefix`).
fn leftovers_of_run(pid: u32) -> Vec<PathBuf> {
    let prefix = format!("bfsi{pid}x");
    let mut found = Vec::new();
    entries_with_prefix(Path::new("/dev/shm"), &prefix, &mut found);
    entries_with_prefix(Path::new("/tmp/iceoryx2"), &prefix, &mut found);
    found
}

/// `bubblefsi run CASE --quiet --structure-cmd CMD --out RUN` in `dir`, its stderr piped.
fn start_run(case: &Path, structure_cmd: &str, run: &Path, dir: &Path) -> Child {
    common::bubblefsi_command()
        .arg("run")
        .arg(case)
        .args(["--quiet", "--structure-cmd", structure_cmd, "--out"])
        .arg(run)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The exit status of `child`, killed (and the test failed) if it runs past `limit` from
/// `started`.
fn wait_within(child: &mut Child, started: Instant, limit: Duration) -> ExitStatus {
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("bubblefsi did not stop within {limit:?} of its start");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What one run with a hung structure did.
struct HungRun {
    /// The `bubblefsi` process (its domains are `bfsi<pid>x...`).
    pid: u32,
    success: bool,
    /// From the structure's "hanging" line to the coordinator's exit.
    after_hang: Duration,
    stderr: String,
    run: PathBuf,
    dir: PathBuf,
}

const TIMEOUT_S: f64 = 1.0;
const HANG_AT: u64 = 5;

/// `bubblefsi run` on the moving sphere with `[coupling] step_timeout_s = TIMEOUT_S` and a
/// structure (held in place) that hangs in step `HANG_AT`; output under a directory `name`.
fn run_with_hung_structure(name: &str) -> HungRun {
    let peer = test_structure();
    let dir = temp(name);
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml")).unwrap();
    assert!(
        !text.contains("[coupling]"),
        "the case has its own [coupling] table"
    );
    std::fs::write(
        &case,
        format!("{text}\n[coupling]\nstep_timeout_s = {TIMEOUT_S}\n"),
    )
    .unwrap();
    let cmd = format!(
        "{} --fixed --accelerations --mode hang:{HANG_AT} --slice-ms 20 {{structure_file}}",
        peer.display()
    );
    let run = dir.join("run");
    let started = Instant::now();
    let mut child = start_run(&case, &cmd, &run, &dir);
    let pid = child.id();
    // stderr (the coordinator's and the structure's), each line with the time it came
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        BufReader::new(err)
            .lines()
            .map_while(Result::ok)
            .map(|l| (Instant::now(), l))
            .collect::<Vec<_>>()
    });
    // The run reaches the hung step within seconds (a few fluid steps), then waits for the
    // step timeout; allow for a loaded machine on top.
    let limit = Duration::from_secs_f64(TIMEOUT_S) + Duration::from_secs(60);
    let status = wait_within(&mut child, started, limit);
    let stopped = Instant::now();
    let lines = reader.join().unwrap();
    let stderr: String = lines.iter().map(|(_, l)| format!("{l}\n")).collect();
    let hung = lines
        .iter()
        .find(|(_, l)| l.contains("hanging in step"))
        .map(|(t, _)| *t)
        .unwrap_or_else(|| panic!("the structure never hung: {stderr}"));
    println!(
        "stopped {:?} after the structure hung ({:?} after the start): {}",
        stopped - hung,
        stopped - started,
        stderr.lines().last().unwrap_or("")
    );
    HungRun {
        pid,
        success: status.success(),
        after_hang: stopped - hung,
        stderr,
        run,
        dir,
    }
}

/// A structure that hangs mid-run (alive, silent) stops the run at the step timeout (plus the
/// coordinator's wait for the structure process to end, up to 2 s, before it kills it) with an
/// error naming the structure and the timeout; summary.json says failed and history.csv holds the
/// steps before.
#[test]
fn a_hung_structure_stops_the_run_at_the_step_timeout_with_a_clear_error() {
    let r = run_with_hung_structure("hung");
    assert!(!r.success);
    assert!(
        r.after_hang >= Duration::from_secs_f64(TIMEOUT_S)
            && r.after_hang < Duration::from_secs_f64(TIMEOUT_S) + Duration::from_secs(2),
        "{:?}",
        r.after_hang
    );
    // names the structure (body, program) and says it timed out
    assert!(
        r.stderr.contains("structure")
            && r.stderr.contains("'sphere'")
            && r.stderr.contains("protocol-test-structure")
            && r.stderr.contains("step timeout")
            && r.stderr.contains(&format!("step {HANG_AT} ")),
        "{}",
        r.stderr
    );
    // the outputs written so far stay readable
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(r.run.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    let history = std::fs::read_to_string(r.run.join("history.csv")).unwrap();
    let rows: Vec<Vec<f64>> = history
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= HANG_AT as usize - 1, "{} rows", rows.len());
    assert!(rows.iter().all(|row| row.len() == rows[0].len()));
    // the structure process is gone
    let out = Command::new("pgrep")
        .args(["-f", &format!("bfsi{}x", r.pid)])
        .output()
        .unwrap();
    assert!(
        out.stdout.is_empty(),
        "the structure process is still running: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let _ = std::fs::remove_dir_all(&r.dir);
}

/// After a hung structure, nothing of the run's iceoryx2 domain stays in /dev/shm or under
/// the iceoryx2 root folder.
#[test]
fn a_hung_structure_leaves_nothing_of_its_run_behind() {
    let r = run_with_hung_structure("hung-clean");
    assert!(!r.success);
    let left = leftovers_of_run(r.pid);
    assert!(left.is_empty(), "left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&r.dir);
}

const NAN_AT: u64 = 20;

/// A structure (held in place) that replies a NaN velocity in step `NAN_AT` stops the run at
/// that step, its first iteration, with an error naming the structure, the step, the
/// iteration, the field, the wetted node and the component: no shrinking of the window after
/// the bad reply, the step not committed (the fluid aborts with `SHUTDOWN` alone), the steps
/// before it committed, summary.json failed with the same error, nothing left behind.
#[test]
fn a_non_finite_reply_stops_the_run_at_its_step_naming_the_field_and_node() {
    let peer = test_structure();
    let dir = temp("nan-reply");
    let cmd = format!(
        "{} --fixed --accelerations --mode nan:{NAN_AT} --slice-ms 20 {{structure_file}}",
        peer.display()
    );
    let run = dir.join("run");
    let mut child = start_run(
        &root().join("cases/sphere-1.5-moving.toml"),
        &cmd,
        &run,
        &dir,
    );
    let pid = child.id();
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || std::io::read_to_string(err).unwrap_or_default());
    let status = wait_within(&mut child, Instant::now(), Duration::from_secs(120));
    let stderr = reader.join().unwrap();
    println!("{}", stderr.lines().last().unwrap_or(""));
    assert!(!status.success());
    let named = format!(
        "replied to step {NAN_AT} iteration 0 with a non-finite velocity (NaN) at wetted node "
    );
    assert!(
        stderr.contains(&named) && stderr.contains("'sphere'") && stderr.contains(", component 1"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("fell to"),
        "the window was shrunk: {stderr}"
    );
    assert!(
        stderr.contains(&format!("committed step {}\n", NAN_AT - 1))
            && !stderr.contains(&format!("committed step {NAN_AT}\n")),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    assert!(
        summary["error"]
            .as_str()
            .is_some_and(|e| e.contains(&named)),
        "{summary}"
    );
    let history = std::fs::read_to_string(run.join("history.csv")).unwrap();
    let rows = history.lines().skip(1).count();
    assert!(rows <= NAN_AT as usize + 1, "{rows} rows of history");
    let left = leftovers_of_run(pid);
    assert!(left.is_empty(), "left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The pid of the structure process of the `bubblefsi` run `pid` (the only process whose
/// arguments carry the run's iceoryx2 prefix `bfsi<pid>x...`).
fn structure_pid(pid: u32) -> Option<u32> {
    let out = Command::new("pgrep")
        .args(["-f", &format!("prefix bfsi{pid}x")])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.trim().parse().ok())
        .next()
}

fn send(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{signal} {pid}");
}

/// What a run interrupted by a signal while its structure was stopped did.
struct InterruptedRun {
    /// From the signal to the coordinator's exit.
    stop: Duration,
    status: ExitStatus,
    stderr: String,
    pid: u32,
    run: PathBuf,
    dir: PathBuf,
}

const STOPPED_TIMEOUT_S: f64 = 40.0;
const STOP_AT: u64 = 10;

/// `bubblefsi run` on the moving sphere with `[coupling] step_timeout_s = 40` and a structure
/// held in place; once the structure has committed step `STOP_AT` it is stopped (SIGSTOP:
/// alive, silent, deaf to SIGTERM), and then the coordinator is sent `signal`.
fn interrupt_with_stopped_structure(name: &str, signal: &str) -> InterruptedRun {
    let peer = test_structure();
    let dir = temp(name);
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml")).unwrap();
    std::fs::write(
        &case,
        format!("{text}\n[coupling]\nstep_timeout_s = {STOPPED_TIMEOUT_S}\n"),
    )
    .unwrap();
    let cmd = format!(
        "{} --fixed --accelerations --slice-ms 20 {{structure_file}}",
        peer.display()
    );
    let run = dir.join("run");
    let started = Instant::now();
    let mut child = start_run(&case, &cmd, &run, &dir);
    let pid = child.id();
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        let committed = format!("committed step {STOP_AT}");
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            if l.contains(&committed) {
                let _ = tx.send(());
            }
            all += &l;
            all.push('\n');
        }
        all
    });
    if rx.recv_timeout(Duration::from_secs(60)).is_err() {
        let _ = child.kill();
        panic!(
            "the run never reached step {STOP_AT}: {}",
            reader.join().unwrap()
        );
    }
    let structure = structure_pid(pid).expect("the structure process");
    send(structure, "STOP");
    // the fluid is now waiting for a reply that will not come
    std::thread::sleep(Duration::from_millis(300));
    let signalled = Instant::now();
    send(pid, signal);
    let status = wait_within(&mut child, started, Duration::from_secs(90));
    let stop = signalled.elapsed();
    let stderr = reader.join().unwrap();
    println!(
        "stopped {stop:?} after SIG{signal}: {}",
        stderr.lines().last().unwrap_or("")
    );
    InterruptedRun {
        stop,
        status,
        stderr,
        pid,
        run,
        dir,
    }
}

/// The stop a signal asks for does not wait out a hung structure: within 1 s of the signal
/// (1.5 s allowed on a loaded machine; it took the step timeout, 40 s here, or the
/// coordinator's 10 s before it killed the fluid, before the waits looked at the signal), with
/// exit status 1, the error saying it was interrupted, summary.json failed, the stopped
/// structure killed and nothing of the run left in /dev/shm.
fn assert_stopped_within_a_second(r: &InterruptedRun) {
    assert!(
        r.stop < Duration::from_millis(1500),
        "{:?}: {}",
        r.stop,
        r.stderr
    );
    assert_eq!(r.status.code(), Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains(" stopped: ") && r.stderr.contains("interrupted (SIGINT or SIGTERM)"),
        "{}",
        r.stderr
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(r.run.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    assert!(
        summary["error"]
            .as_str()
            .is_some_and(|e| e.contains("interrupted")),
        "{summary}"
    );
    assert_eq!(structure_pid(r.pid), None, "the structure is still running");
    let left = leftovers_of_run(r.pid);
    assert!(left.is_empty(), "left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn sigint_stops_a_run_whose_structure_is_stopped_within_a_second() {
    let r = interrupt_with_stopped_structure("sigint-stopped", "INT");
    assert_stopped_within_a_second(&r);
}

#[test]
fn sigterm_stops_a_run_whose_structure_is_stopped_within_a_second() {
    let r = interrupt_with_stopped_structure("sigterm-stopped", "TERM");
    assert_stopped_within_a_second(&r);
}
