//! Signals to the coordinator itself during a coupled run (`bubblefsi run` with a `struct-fe`
//! process): SIGTERM (a clean stop: exit status 1, summary.json failed at stage run, the
//! children gone, nothing of the run in /dev/shm), SIGKILL (the coordinator cannot act: its
//! children must not outlive it, nor the run's shared memory) and Ctrl-Z (SIGTSTP, then
//! SIGCONT: the run resumes and ends as an uninterrupted one, history bit for bit).
//!
//! What stops the children when the coordinator is SIGKILLed: the fluid process is started
//! with PR_SET_PDEATHSIG = SIGTERM (coordinator/src/io/processes.rs), so the kernel sends it
//! SIGTERM when the coordinator dies; it stops after its step, writes its summary and shuts
//! its structures down through the protocol (they exit 0 and drop their iceoryx2 resources).
//! The structures are deliberately not given a death signal of their own: killed at the same
//! instant as the fluid's SIGTERM, they would fail the fluid's last step ("structure exited")
//! instead of letting it end as interrupted; a structure whose fluid dies without a shutdown
//! ends by itself (the protocol server sees its client gone).

use crate::common::{self, root, shm_entries_of, TempDir};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The moving sphere (a rigid structure in struct-fe), small: 24 body segments, 12 bubble
/// segments, no surfaces, 0.012 s (about 0.8 T, some 50 steps).
fn small_coupled_case(tmp: &TempDir) -> PathBuf {
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml")).unwrap();
    let text = text.replacen("segments = 64", "segments = 24", 1).replacen(
        "end_s = 0.0365",
        "end_s = 0.012",
        1,
    ) + "\n[numerics]\nbubble_segments = 12\n[output]\nvtk_interval = 0\n";
    assert!(text.contains("segments = 24") && text.contains("end_s = 0.012"));
    tmp.write("small.toml", &text)
}

/// `bubblefsi run CASE --quiet --out OUT` with struct-fe, in a process group of its own (as a
/// shell's job: what a terminal's Ctrl-Z reaches).
fn start(case: &Path, out: &Path) -> Child {
    common::built("struct-fe", "struct-fe");
    common::bubblefsi_command()
        .arg("run")
        .arg(case)
        .arg("--quiet")
        .arg("--out")
        .arg(out)
        .env_remove("BUBBLEFSI_LOG")
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits until `history.csv` under `out` has `rows` rows (the run is under way), at most 60 s.
fn wait_for_rows(out: &Path, rows: usize) {
    let started = Instant::now();
    while std::fs::read_to_string(out.join("history.csv"))
        .map(|h| h.lines().count() <= rows)
        .unwrap_or(true)
    {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no {rows} rows of history within 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The child processes of `pid` (the fluid and the structure).
fn children(pid: u32) -> Vec<u32> {
    let out = Command::new("pgrep")
        .args(["-P", &pid.to_string()])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.trim().parse().ok())
        .collect()
}

/// Whether process `pid` still runs (a zombie does not: it has ended, unreaped).
fn running(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit_once(')').map(|(_, r)| r.trim().to_string()))
        .is_some_and(|rest| !rest.starts_with('Z') && !rest.starts_with('X'))
}

/// The process state letter of `pid` (R, S, T, ...).
fn state(pid: u32) -> String {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, r)| r.trim().chars().take(1).collect())
        })
        .unwrap_or_default()
}

/// kill(2) of a process (`pid` > 0) or a process group (`-pgid`) this test started.
fn kill(pid: i64, signal: libc::c_int) {
    // SAFETY: kill(2) on processes and groups this test started
    let r = unsafe { libc::kill(pid as libc::pid_t, signal) };
    assert_eq!(r, 0, "kill({pid}, {signal})");
}

/// The exit status of `child`, killed (and the test failed) past `limit`.
fn wait_within(child: &mut Child, limit: Duration) -> ExitStatus {
    let started = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("bubblefsi did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// SIGTERM of the coordinator mid-run: exit status 1, summary.json failed at stage run with
/// the interrupt as the error and each process's end, the fluid and the structure gone, and
/// nothing of the run's prefix (`bfsi<pid>x`) in /dev/shm.
#[test]
fn sigterm_of_the_coordinator_stops_the_run_cleanly() {
    let tmp = TempDir::new("signals", "sigterm");
    let case = small_coupled_case(&tmp);
    let out = tmp.path().join("run");
    let mut child = start(&case, &out);
    let pid = child.id();
    wait_for_rows(&out, 5);
    let kids = children(pid);
    assert_eq!(kids.len(), 2, "the fluid and the structure: {kids:?}");
    let signalled = Instant::now();
    kill(pid as i64, libc::SIGTERM);
    let status = wait_within(&mut child, Duration::from_secs(20));
    println!("SIGTERM: {status} after {:?}", signalled.elapsed());
    assert_eq!(status.code(), Some(1));
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert_eq!(s["stage"], "run", "{s}");
    assert!(
        s["error"]
            .as_str()
            .is_some_and(|e| e.contains("interrupted")),
        "{s}"
    );
    let processes = s["processes"].as_array().unwrap();
    assert_eq!(processes.len(), 2, "{s}");
    assert!(
        kids.iter().all(|&k| !running(k)),
        "a child outlived the run"
    );
    let left = shm_entries_of(&format!("bfsi{pid}x"));
    assert!(left.is_empty(), "left in /dev/shm: {left:?}");
}

/// SIGKILL of the coordinator mid-run: its fluid and structure end within 2 s (3 s allowed
/// on a loaded machine; measured under 1 s), and the run leaves nothing in /dev/shm; the
/// run directory holds the fluid's own summary.json (failed: interrupted), without the
/// coordinator's keys, which died with it.
#[test]
fn sigkill_of_the_coordinator_leaves_no_child_and_no_shared_memory() {
    let tmp = TempDir::new("signals", "sigkill");
    let case = small_coupled_case(&tmp);
    let out = tmp.path().join("run");
    let mut child = start(&case, &out);
    let pid = child.id();
    wait_for_rows(&out, 5);
    let kids = children(pid);
    assert_eq!(kids.len(), 2, "the fluid and the structure: {kids:?}");
    kill(pid as i64, libc::SIGKILL);
    let killed = Instant::now();
    let status = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9)
    );
    while kids.iter().any(|&k| running(k)) {
        assert!(
            killed.elapsed() < Duration::from_secs(3),
            "children still running {:?} after the coordinator's SIGKILL: {:?}",
            killed.elapsed(),
            kids.iter().filter(|&&k| running(k)).collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let gone = killed.elapsed();
    // the structure's and the fluid's iceoryx2 resources, dropped as they exit
    let prefix = format!("bfsi{pid}x");
    while !shm_entries_of(&prefix).is_empty() && killed.elapsed() < Duration::from_secs(3) {
        std::thread::sleep(Duration::from_millis(20));
    }
    println!("SIGKILL: children gone {gone:?} after it");
    let left = shm_entries_of(&prefix);
    assert!(left.is_empty(), "left in /dev/shm: {left:?}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert!(
        s["error"]
            .as_str()
            .is_some_and(|e| e.contains("interrupted")),
        "{s}"
    );
}

/// history.csv's lines (it has no wall-clock column).
fn history(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("history.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Ctrl-Z and `fg`: SIGTSTP to the coordinator's process group (the job a terminal stops)
/// and to its children's (each in a group of its own), everything seen stopped, SIGCONT a
/// second later: the run resumes and completes, and its history equals, bit for bit, that of
/// the same case run without interruption (alongside, each with its own prefix).
#[test]
fn ctrl_z_then_continue_resumes_the_run_to_the_same_history() {
    let tmp = TempDir::new("signals", "tstp");
    let case = small_coupled_case(&tmp);
    let reference = tmp.path().join("reference");
    let out = tmp.path().join("stopped");
    let mut plain = start(&case, &reference);
    let mut child = start(&case, &out);
    let pid = child.id();
    wait_for_rows(&out, 10);
    let kids = children(pid);
    assert_eq!(kids.len(), 2, "the fluid and the structure: {kids:?}");
    kill(-(pid as i64), libc::SIGTSTP);
    for &k in &kids {
        kill(-(k as i64), libc::SIGTSTP);
    }
    let started = Instant::now();
    while [pid].iter().chain(&kids).any(|&p| state(p) != "T") {
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "not all stopped: {:?}",
            [pid]
                .iter()
                .chain(&kids)
                .map(|&p| state(p))
                .collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let rows_stopped = history(&out).len();
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        history(&out).len(),
        rows_stopped,
        "the run went on while stopped"
    );
    for &k in &kids {
        kill(-(k as i64), libc::SIGCONT);
    }
    kill(-(pid as i64), libc::SIGCONT);
    let status = wait_within(&mut child, Duration::from_secs(90));
    let plain_status = wait_within(&mut plain, Duration::from_secs(90));
    assert!(
        status.success() && plain_status.success(),
        "{status} {plain_status}"
    );
    assert_eq!(summary(&out)["status"], "completed");
    let (a, b) = (history(&reference), history(&out));
    assert!(a.len() > rows_stopped, "{} rows", a.len());
    assert_eq!(a, b, "the stopped run's history differs");
}
