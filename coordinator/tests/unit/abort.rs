//! Abort means abort, seen from a structure written in Python
//! (`protocol/examples/python/mass_spring_structure.py`, `--log-requests` and `--output`) and
//! from the Rust test peer (`protocol-test-structure --fixed`, `--log-requests` and
//! `--committed`): after a non-finite reply, a malformed reply (one value short), a SIGINT to
//! `bubblefsi run` and a refusal of its mesh, the last request the structure gets is `SHUTDOWN`
//! without `CONVERGED`, and the step the fluid did not accept is never committed (the steps
//! before it are). The Python tests fail in CI (CI set) if Python's iceoryx2 is missing, and
//! skip otherwise.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::common::{self, root};

const SHUTDOWN: u32 = 8;
const CONVERGED: u32 = 4;

fn python_ready() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import iceoryx2, numpy"])
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs python3 with iceoryx2==0.10.0 and numpy"
        );
        println!("skipped: python3 with iceoryx2 and numpy not found");
    }
    ok
}

/// What the Python structure saw and did in one run.
struct Seen {
    status: ExitStatus,
    stderr: String,
    /// (step, iteration, flags) of every step request, in order.
    requests: Vec<(u64, u32, u32)>,
    /// The committed steps (`--output`).
    committed: Vec<u64>,
    pid: u32,
    dir: PathBuf,
}

impl Seen {
    /// The last request is `SHUTDOWN` without `CONVERGED`, and the only shutdown.
    fn assert_aborted(&self) {
        let last = self.requests.last().copied();
        let flags = last.map(|r| r.2).unwrap_or(0);
        assert!(
            flags & SHUTDOWN != 0 && flags & CONVERGED == 0,
            "last request {last:?} of {:?}",
            self.requests
        );
        let shutdowns = self.requests.iter().filter(|r| r.2 & SHUTDOWN != 0).count();
        assert_eq!(shutdowns, 1, "{:?}", self.requests);
        let left = common::shm_entries_of(&format!("bfsi{}x", self.pid));
        assert!(left.is_empty(), "left behind: {left:?}");
    }
}

/// The structure program of a test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Peer {
    /// The Python example, a mass-spring rigid body.
    Python,
    /// The protocol's Rust test peer, a body held in place.
    Rust,
}

impl Peer {
    /// Whether the peer can run here (the Python one needs its packages).
    fn ready(self) -> bool {
        self == Peer::Rust || python_ready()
    }

    /// The `--structure-cmd` of a run: `nodes` wetted nodes served, and the bad reply
    /// `fault` (`nan` or `short`) at step `BAD_AT`.
    fn command(self, dir: &Path, nodes: usize, fault: Option<&str>) -> String {
        let (committed, requests) = (dir.join("committed.txt"), dir.join("requests.txt"));
        match self {
            Peer::Python => format!(
                "python3 {} --nodes={nodes} --radius=1.774289 --mass=82251 --stiffness=0 --gravity=9.81 --output {} --log-requests {} {}",
                root().join("protocol/examples/python/mass_spring_structure.py").display(),
                committed.display(),
                requests.display(),
                fault.map_or(String::new(), |f| format!("--bad-reply {f}:{BAD_AT}"))
            ),
            // the body's own nodes from `{structure_file}` (65 of them); `--nodes` gives an
            // arc of that many (the mesh refusal's 64) instead
            Peer::Rust => format!(
                "{} --fixed --accelerations --slice-ms 20 {} --committed {} --log-requests {} {} {{structure_file}}",
                common::built("protocol", "protocol-test-structure").display(),
                if nodes == 65 { String::new() } else { format!("--nodes {nodes}") },
                committed.display(),
                requests.display(),
                match fault {
                    Some("nan") => format!("--mode nan:{BAD_AT}"),
                    // "short": one value short
                    Some(_) => format!("--fault size:{BAD_AT}"),
                    None => String::new(),
                }
            ),
        }
    }
}

/// `bubblefsi run` of the moving sphere up to `end_s` with the structure `peer`.
fn start(
    peer: Peer,
    name: &str,
    end_s: f64,
    nodes: usize,
    fault: Option<&str>,
) -> (Child, PathBuf) {
    let dir = common::temp("abort", &format!("{peer:?}-{name}"));
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml"))
        .unwrap()
        .replace("end_s = 0.0365", &format!("end_s = {end_s}"));
    std::fs::write(&case, text).unwrap();
    let child = common::bubblefsi_command()
        .arg("run")
        .arg(&case)
        .args([
            "--quiet",
            "--structure-cmd",
            &peer.command(&dir, nodes, fault),
            "--out",
        ])
        .arg(dir.join("run"))
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, dir)
}

fn committed(dir: &Path) -> Vec<u64> {
    std::fs::read_to_string(dir.join("committed.txt"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

/// Waits for the run (killed and the test failed past `limit`), then reads what was seen.
fn finish(mut child: Child, dir: PathBuf, limit: Duration) -> Seen {
    let pid = child.id();
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || std::io::read_to_string(err).unwrap_or_default());
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("bubblefsi run did not stop within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = reader.join().unwrap();
    let requests = std::fs::read_to_string(dir.join("requests.txt"))
        .unwrap_or_default()
        .lines()
        .map(|l| {
            let f: Vec<u64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
            (f[0], f[1] as u32, f[2] as u32)
        })
        .collect();
    Seen {
        status,
        stderr,
        requests,
        committed: committed(&dir),
        pid,
        dir,
    }
}

const BAD_AT: u64 = 5;

/// A broken reply at step `BAD_AT`: the run fails there naming `needle`; the structure is
/// aborted; steps 0 .. BAD_AT - 1 committed, BAD_AT not.
fn assert_bad_reply_aborts(peer: Peer, kind: &str, needle: &str) {
    if !peer.ready() {
        return;
    }
    let (child, dir) = start(peer, kind, 0.002, 65, Some(kind));
    let seen = finish(child, dir, Duration::from_secs(120));
    println!("{}", seen.stderr.lines().last().unwrap_or(""));
    assert_eq!(seen.status.code(), Some(1), "{}", seen.stderr);
    assert!(seen.stderr.contains(needle), "{}", seen.stderr);
    seen.assert_aborted();
    assert_eq!(
        seen.committed,
        (0..BAD_AT).collect::<Vec<_>>(),
        "{:?}",
        seen.requests
    );
    // the bad reply was the last advance: step BAD_AT, iteration 0
    let advances: Vec<_> = seen
        .requests
        .iter()
        .filter(|r| r.2 & SHUTDOWN == 0)
        .collect();
    assert_eq!(advances.last().map(|r| (r.0, r.1)), Some((BAD_AT, 0)));
    let _ = std::fs::remove_dir_all(&seen.dir);
}

#[test]
fn python_structure_is_aborted_after_its_non_finite_reply() {
    non_finite_reply_aborts(Peer::Python);
}

#[test]
fn rust_structure_is_aborted_after_its_non_finite_reply() {
    non_finite_reply_aborts(Peer::Rust);
}

fn non_finite_reply_aborts(peer: Peer) {
    assert_bad_reply_aborts(
        peer,
        "nan",
        &format!("replied to step {BAD_AT} iteration 0 with a non-finite velocity (NaN)"),
    );
}

#[test]
fn python_structure_is_aborted_after_its_malformed_reply() {
    assert_bad_reply_aborts(Peer::Python, "short", "protocol violation: reply from ");
}

#[test]
fn rust_structure_is_aborted_after_its_malformed_reply() {
    assert_bad_reply_aborts(Peer::Rust, "short", "protocol violation: reply from ");
}

#[test]
fn python_structure_is_aborted_after_a_sigint() {
    sigint_aborts(Peer::Python);
}

#[test]
fn rust_structure_is_aborted_after_a_sigint() {
    sigint_aborts(Peer::Rust);
}

fn sigint_aborts(peer: Peer) {
    if !peer.ready() {
        return;
    }
    let (child, dir) = start(peer, "sigint", 0.0365, 65, None);
    let started = Instant::now();
    while committed(&dir).len() < 3 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the run never committed 3 steps"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let seen = finish(child, dir, Duration::from_secs(60));
    assert_eq!(seen.status.code(), Some(1), "{}", seen.stderr);
    assert!(seen.stderr.contains("interrupted"), "{}", seen.stderr);
    let last_advanced = seen
        .requests
        .iter()
        .filter(|r| r.2 & SHUTDOWN == 0)
        .map(|r| r.0)
        .max()
        .unwrap();
    assert!(seen.committed.len() >= 3, "{:?}", seen.committed);
    // The signal lands at a random instant. Inside a window the structure is aborted
    // (SHUTDOWN alone) and the window in progress is not committed; between a window the
    // fluid accepted and the next one, the shutdown confirms that accepted window
    // (SHUTDOWN | CONVERGED, docs/PROTOCOL.md) and it is committed. Either way the structure
    // commits exactly the windows the fluid accepted.
    let last = seen.requests.last().copied().unwrap();
    let accepted_last = last.2 & CONVERGED != 0;
    if accepted_last {
        assert_eq!(last.2, SHUTDOWN | CONVERGED, "{:?}", seen.requests);
        let shutdowns = seen.requests.iter().filter(|r| r.2 & SHUTDOWN != 0).count();
        assert_eq!(shutdowns, 1, "{:?}", seen.requests);
        let left = common::shm_entries_of(&format!("bfsi{}x", seen.pid));
        assert!(left.is_empty(), "left behind: {left:?}");
    } else {
        seen.assert_aborted();
    }
    let end = if accepted_last {
        last_advanced + 1
    } else {
        last_advanced
    };
    assert_eq!(
        seen.committed,
        (0..end).collect::<Vec<_>>(),
        "{:?}",
        seen.requests
    );
    let _ = std::fs::remove_dir_all(&seen.dir);
}

#[test]
fn python_structure_is_aborted_after_its_mesh_is_refused() {
    mesh_refusal_aborts(Peer::Python);
}

#[test]
fn rust_structure_is_aborted_after_its_mesh_is_refused() {
    mesh_refusal_aborts(Peer::Rust);
}

fn mesh_refusal_aborts(peer: Peer) {
    if !peer.ready() {
        return;
    }
    let (child, dir) = start(peer, "mesh", 0.002, 64, None);
    let seen = finish(child, dir, Duration::from_secs(120));
    println!("{}", seen.stderr.lines().last().unwrap_or(""));
    assert_ne!(seen.status.code(), Some(0), "{}", seen.stderr);
    assert!(
        seen.stderr.contains("64 nodes, the fluid expects 65"),
        "{}",
        seen.stderr
    );
    // the only request: the refusal's shutdown, step 0 as docs/PROTOCOL.md says
    assert_eq!(seen.requests, vec![(0, 0, SHUTDOWN)]);
    seen.assert_aborted();
    assert!(seen.committed.is_empty(), "{:?}", seen.committed);
    let _ = std::fs::remove_dir_all(&seen.dir);
}
