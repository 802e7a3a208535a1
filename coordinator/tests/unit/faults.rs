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

/// `cases/sphere-1.5-moving.toml` with a `[coupling]` table of `coupling` (TOML lines),
/// written into `dir`; its path.
fn moving_sphere_with_coupling(dir: &Path, coupling: &str) -> PathBuf {
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml")).unwrap();
    assert!(
        !text.contains("[coupling]"),
        "the case has its own [coupling] table"
    );
    std::fs::write(&case, format!("{text}\n[coupling]\n{coupling}\n")).unwrap();
    case
}

/// `bubblefsi run` on the moving sphere with `[coupling] step_timeout_s = TIMEOUT_S` and a
/// structure (held in place) that hangs in step `HANG_AT`; output under a directory `name`.
fn run_with_hung_structure(name: &str) -> HungRun {
    let peer = test_structure();
    let dir = temp(name);
    let case = moving_sphere_with_coupling(&dir, &format!("step_timeout_s = {TIMEOUT_S}"));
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
    crate::common::remove_outputs(&r.dir);
}

/// After a hung structure, nothing of the run's iceoryx2 domain stays in /dev/shm or under
/// the iceoryx2 root folder.
#[test]
fn a_hung_structure_leaves_nothing_of_its_run_behind() {
    let r = run_with_hung_structure("hung-clean");
    assert!(!r.success);
    let left = leftovers_of_run(r.pid);
    assert!(left.is_empty(), "left behind: {left:?}");
    crate::common::remove_outputs(&r.dir);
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
    crate::common::remove_outputs(&dir);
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
    let case = moving_sphere_with_coupling(&dir, &format!("step_timeout_s = {STOPPED_TIMEOUT_S}"));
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
        r.stderr.contains(" stopped at stage run: ")
            && r.stderr.contains("interrupted (SIGINT or SIGTERM)"),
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
    crate::common::remove_outputs(&r.dir);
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

/// summary.json of a run directory, parsed.
fn summary_of(run: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(run.join("summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", run.join("summary.json").display()));
    serde_json::from_str(&text).unwrap()
}

/// The last line of a run directory's run.log.
fn last_log_line(run: &Path) -> String {
    let log = std::fs::read_to_string(run.join("run.log")).unwrap();
    log.lines().last().unwrap_or("").to_string()
}

/// `bubblefsi run CASE --quiet --structure-cmd CMD --out RUN` to its end: exit status, stderr.
fn run_to_end(case: &Path, structure_cmd: &str, run: &Path, dir: &Path) -> (ExitStatus, String) {
    let mut child = start_run(case, structure_cmd, run, dir);
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || std::io::read_to_string(err).unwrap_or_default());
    let status = wait_within(&mut child, Instant::now(), Duration::from_secs(120));
    (status, reader.join().unwrap())
}

/// A second `bubblefsi run` into a directory a run is writing is refused at once (exit
/// status 2) naming the first run's pid, and writes nothing there: the first run's
/// summary.json, case.resolved.toml, run.log and history.csv stay its own and consistent (the
/// second run used another case, whose name appears nowhere).
#[test]
fn a_second_run_into_a_directory_in_use_is_refused_naming_the_first() {
    let peer = test_structure();
    let dir = temp("second-run");
    let run = dir.join("run");
    let cmd = format!(
        "{} --fixed --accelerations --slice-ms 20 {{structure_file}}",
        peer.display()
    );
    let mut first = start_run(
        &root().join("cases/sphere-1.5-moving.toml"),
        &cmd,
        &run,
        &dir,
    );
    let pid = first.id();
    let err = first.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            if l.contains("committed step 5") {
                let _ = tx.send(());
            }
            all += &l;
            all.push('\n');
        }
        all
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("the first run reached step 5");
    let second = common::bubblefsi_command()
        .arg("run")
        .arg(root().join("cases/rayleigh-free-field.toml"))
        .args(["--quiet", "--out"])
        .arg(&run)
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&second.stderr);
    println!("{}", stderr.trim());
    assert_eq!(second.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("in use by another bubblefsi run")
            && stderr.contains(&format!("pid {pid}")),
        "{stderr}"
    );
    // the first run goes on, and ends its own way
    send(pid, "INT");
    let status = wait_within(&mut first, Instant::now(), Duration::from_secs(30));
    let first_stderr = reader.join().unwrap();
    assert_eq!(status.code(), Some(1), "{first_stderr}");
    let summary = summary_of(&run);
    assert_eq!(summary["case"], "sphere-1.5-moving", "{summary}");
    let resolved = std::fs::read_to_string(run.join("case.resolved.toml")).unwrap();
    assert!(
        resolved.contains("name = \"sphere-1.5-moving\""),
        "{resolved}"
    );
    let log = std::fs::read_to_string(run.join("run.log")).unwrap();
    assert!(!log.contains("rayleigh"), "{log}");
    assert!(log.contains("running sphere-1.5-moving"), "{log}");
    let history = std::fs::read_to_string(run.join("history.csv")).unwrap();
    let widths: Vec<usize> = history.lines().map(|l| l.split(',').count()).collect();
    assert!(
        widths.len() > 5 && widths.iter().all(|&w| w == widths[0]),
        "{widths:?}"
    );
    assert!(
        !run.join(".bubblefsi.lock").exists(),
        "the lock outlived its run"
    );
    crate::common::remove_outputs(&dir);
}

/// A lock file left by a run that no longer exists (killed: its pid is dead and the kernel
/// released its lock) does not block the next run: it is taken over, and run.log says from
/// whom.
#[test]
fn a_stale_lock_of_a_dead_run_is_taken_over() {
    let dir = temp("stale-lock");
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    let mut gone = Command::new("true").spawn().unwrap();
    let dead = gone.id();
    gone.wait().unwrap();
    std::fs::write(run.join(".bubblefsi.lock"), format!("{dead}\n")).unwrap();
    // a run that ends quickly, after taking the directory: an empty --structure-cmd
    let (status, stderr) = run_to_end(&root().join("cases/sphere-1.5-moving.toml"), "", &run, &dir);
    assert_eq!(status.code(), Some(2), "{stderr}");
    let log = std::fs::read_to_string(run.join("run.log")).unwrap();
    assert!(
        log.contains(&format!(
            "took over the lock of {} from pid {dead}",
            run.display()
        )),
        "{log}"
    );
    assert_eq!(summary_of(&run)["stage"], "start");
    crate::common::remove_outputs(&dir);
}

/// Every way a run can fail to get going writes summary.json (status failed, the stage, the
/// error, each process's end) and ends run.log with a line that says the same, with exit
/// status 2 for what the user can fix on the command line and 1 otherwise: an empty
/// `--structure-cmd`, a structure program that does not exist, one that exits at once
/// (`/bin/true`), and one whose mesh the fluid refuses at the handshake (7 wetted nodes for
/// the sphere's 65).
#[test]
fn every_start_up_failure_writes_summary_json_and_a_final_run_log_line() {
    let peer = test_structure();
    let dir = temp("start-up");
    let case = root().join("cases/sphere-1.5-moving.toml");
    let refused = format!("{} --fixed --nodes 7", peer.display());
    // (command, exit status, stage, in the error, processes that ran)
    let cases: [(&str, i32, &str, &str, usize); 4] = [
        ("", 2, "start", "--structure-cmd is empty", 0),
        (
            "/nonexistent/structure-program",
            2,
            "start",
            "cannot start the structure process /nonexistent/structure-program",
            0,
        ),
        ("/bin/true", 1, "connect", "structure process /bin/true", 2),
        (
            &refused,
            1,
            "connect",
            "sent a wetted surface of 7 nodes, the fluid expects 65",
            2,
        ),
    ];
    for (k, (cmd, code, stage, error, processes)) in cases.iter().enumerate() {
        let run = dir.join(format!("run-{k}"));
        let (status, stderr) = run_to_end(&case, cmd, &run, &dir);
        println!("{cmd:?}: {}", stderr.lines().last().unwrap_or(""));
        assert_eq!(status.code(), Some(*code), "{cmd:?}: {stderr}");
        let s = summary_of(&run);
        assert_eq!(s["status"], "failed", "{cmd:?}: {s}");
        assert_eq!(s["stage"], *stage, "{cmd:?}: {s}");
        assert!(
            s["error"].as_str().is_some_and(|e| e.contains(error)),
            "{cmd:?}: {s}"
        );
        let ran = s["processes"].as_array().unwrap();
        assert_eq!(ran.len(), *processes, "{cmd:?}: {s}");
        assert!(
            ran.iter()
                .all(|p| p["status"].is_string() && p["pid"].is_u64()),
            "{cmd:?}: {s}"
        );
        let last = last_log_line(&run);
        assert!(
            last.contains(&format!("failed at stage {stage}: ")) && last.contains(error),
            "{cmd:?}: {last}"
        );
        if *processes > 0 {
            assert!(last.contains("structure 'sphere' (pid "), "{cmd:?}: {last}");
        }
        // no Rust debug values in our log lines (iceoryx2's own warnings, "... origin=<its
        // debug dump>", are its own: a refused mesh can make one)
        let log = std::fs::read_to_string(run.join("run.log")).unwrap();
        let ours = log.lines().filter(|l| !l.contains(" origin="));
        assert!(
            ours.clone()
                .all(|l| !l.contains("Some(") && !l.contains("None")),
            "{log}"
        );
    }
    crate::common::remove_outputs(&dir);
}

/// `--structure-cmd` is split as a shell splits words: a quoted program path with spaces
/// runs (here the test peer through a link in "a dir with spaces", refused at the handshake
/// for its 7 nodes: it started and connected).
#[test]
fn a_quoted_structure_program_path_with_spaces_runs() {
    let peer = test_structure();
    let dir = temp("quoted-cmd");
    let spaced = dir.join("a dir with spaces");
    std::fs::create_dir_all(&spaced).unwrap();
    let link = spaced.join("my peer");
    std::os::unix::fs::symlink(&peer, &link).unwrap();
    let run = dir.join("run");
    let cmd = format!("'{}' --fixed --nodes 7", link.display());
    let (status, stderr) = run_to_end(
        &root().join("cases/sphere-1.5-moving.toml"),
        &cmd,
        &run,
        &dir,
    );
    assert_eq!(status.code(), Some(1), "{stderr}");
    let s = summary_of(&run);
    assert!(
        s["error"]
            .as_str()
            .is_some_and(|e| e.contains("sent a wetted surface of 7 nodes")),
        "{s}"
    );
    crate::common::remove_outputs(&dir);
}

/// A structure that hangs in step 5 (step timeout 1 s) and handles SIGTERM as `how` says, with
/// `[coupling] stop_grace_s = GRACE_S`: the run's summary.json, run.log and the time from the
/// hang to the coordinator's exit.
fn run_with_hung_structure_on_sigterm(
    name: &str,
    how: &str,
) -> (serde_json::Value, String, Duration) {
    let peer = test_structure();
    let dir = temp(name);
    let case = moving_sphere_with_coupling(
        &dir,
        &format!("step_timeout_s = 1.0\nstop_grace_s = {GRACE_S}"),
    );
    let cmd = format!(
        "{} --fixed --accelerations --mode hang:5 --slice-ms 20 --sigterm {how} {{structure_file}}",
        peer.display()
    );
    let run = dir.join("run");
    let started = Instant::now();
    let (status, stderr) = run_to_end(&case, &cmd, &run, &dir);
    let took = started.elapsed();
    assert_eq!(status.code(), Some(1), "{stderr}");
    let summary = summary_of(&run);
    let log = std::fs::read_to_string(run.join("run.log")).unwrap();
    crate::common::remove_outputs(&dir);
    (summary, log, took)
}

const GRACE_S: f64 = 2.0;

/// The structure's entry of summary.json's `processes`.
fn structure_entry(summary: &serde_json::Value) -> serde_json::Value {
    summary["processes"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["role"] == "structure"))
        .cloned()
        .unwrap_or_else(|| panic!("no structure in {summary}"))
}

/// A hung structure that ignores SIGTERM is killed (SIGKILL) once the grace period after the
/// SIGTERM has passed; run.log says so, and summary.json and the last line of run.log give its
/// end (killed by signal 9).
#[test]
fn a_structure_ignoring_sigterm_is_killed_after_the_grace_period() {
    let (summary, log, took) = run_with_hung_structure_on_sigterm("ignore-sigterm", "ignore");
    let s = structure_entry(&summary);
    assert_eq!(s["signal"], 9, "{summary}");
    assert_eq!(s["ended_by"], "SIGKILL after the grace period", "{summary}");
    assert!(
        log.contains(&format!("did not stop within {GRACE_S:.1} s of SIGTERM")),
        "{log}"
    );
    let last = log.lines().last().unwrap();
    assert!(
        last.contains("structure 'sphere' (pid ")
            && last
                .contains("killed by signal 9 (SIGKILL) (ended by SIGKILL after the grace period)"),
        "{last}"
    );
    // the grace was given, and not much more
    assert!(took > Duration::from_secs_f64(GRACE_S), "{took:?}");
}

/// A hung structure that handles SIGTERM (saves its state and exits 0) is given the chance:
/// its own message is in run.log (its stderr goes there), and summary.json and the last line
/// of run.log report exit status 0, ended by SIGTERM.
#[test]
fn a_structure_handling_sigterm_exits_cleanly_and_is_reported() {
    let (summary, log, _) = run_with_hung_structure_on_sigterm("handle-sigterm", "handle");
    let s = structure_entry(&summary);
    assert_eq!(s["exit_code"], 0, "{summary}");
    assert_eq!(s["ended_by"], "SIGTERM", "{summary}");
    assert!(
        log.contains(
            "structure 'sphere': protocol-test-structure: SIGTERM: saving state and exiting"
        ),
        "{log}"
    );
    assert!(
        log.contains("structure 'sphere': protocol-test-structure: hanging in step 5"),
        "{log}"
    );
    assert!(!log.contains("Some(") && !log.contains("None"), "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.contains("failed at stage run: ") && last.contains("exit status 0 (ended by SIGTERM)"),
        "{last}"
    );
}

/// A malformed reply (the test peer's `--fault size:STEP`: one value short) stops the run at
/// that step with a protocol violation; the fluid aborts (`SHUTDOWN` alone), so the step is
/// not committed, the steps before it are; nothing left behind. (The Python structure's
/// version, which also sees the flags, is `abort.rs`, for the Rust peer too.)
#[test]
fn a_malformed_reply_stops_the_run_without_committing_its_step() {
    const AT: u64 = 6;
    let peer = test_structure();
    let dir = temp("short-reply");
    let cmd = format!(
        "{} --fixed --accelerations --fault size:{AT} --slice-ms 20 {{structure_file}}",
        peer.display()
    );
    let run = dir.join("run");
    let case = root().join("cases/sphere-1.5-moving.toml");
    let (status, stderr) = run_to_end(&case, &cmd, &run, &dir);
    println!("{}", stderr.lines().last().unwrap_or(""));
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("protocol violation: reply from "),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("committed step {}\n", AT - 1))
            && !stderr.contains(&format!("committed step {AT}\n")),
        "{stderr}"
    );
    assert_eq!(summary_of(&run)["status"], "failed");
    let _ = std::fs::remove_dir_all(&dir);
}
