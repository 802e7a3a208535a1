//! The conformance kit for structure authors (`bubblefsi protocol-check -- PROGRAM ARGS`):
//! [`run`] starts a structure program the way `bubblefsi run --structure-cmd` does (its
//! arguments, then `--prefix P --service S`, a domain and services of its own), acts as the
//! fluid over iceoryx2 and drives it through the whole protocol with scripted loads, checking
//! every reply and the clean-up; the result is a [`Report`], one line per check.
//!
//! It lives in the protocol crate, not in the coordinator, because it needs nothing but the
//! wire, the client transport and the child process it is given (no case file, no fluid): a
//! structure author's tool that the protocol's own tests can run against the test peer binary
//! of this crate. The coordinator only parses the command line (`bubblefsi protocol-check`).
//!
//! Sessions, each with a fresh start of the program (`docs/PROTOCOL.md`, "Checking your
//! structure"):
//!
//! 1. **main**: handshake; `INITIAL_LOADS`; coupling windows of several iterations with
//!    `WRITE_CHECKPOINT` / `RESTORE_CHECKPOINT` / `CONVERGED` (a repeated iteration with the
//!    same loads must give the same reply); a rejected window (retried under the same step with
//!    half the step, as the fluid does when a window fails); a stale iteration, which must be
//!    refused with status 1; a window with the added-mass operator if declared; then
//!    `SHUTDOWN | CONVERGED`, the program's exit status 0 and nothing of its domain left.
//! 2. **abort**: a window, then `SHUTDOWN` alone (the last window not accepted): acknowledged,
//!    exit status 0, nothing left.
//! 3. **refusal**: the driver refuses the announced mesh (it expects one node more) and sends
//!    the shutdown a refused structure gets: the program stops with exit status 0, nothing left.

mod script;

use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::ProtocolError;
use crate::ipc::{clean_domain, leftovers, IpcClientTransport, IpcConfig};

/// What to check and how long to wait.
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// The structure program.
    pub program: String,
    /// Its arguments (`--prefix P --service S` are appended).
    pub args: Vec<String>,
    /// How long the program may take to serve after its start, to answer one request, and to
    /// exit after its shutdown.
    pub timeout: Duration,
    /// The driver's wait slice (liveness checks of the structure).
    pub slice: Duration,
    /// The iceoryx2 root folder (`None`: iceoryx2's default, `/tmp/iceoryx2/`, which is what
    /// `bubblefsi run` uses and does not pass to the program).
    pub root_path: Option<PathBuf>,
}

impl CheckOptions {
    /// `program args`, a 10 s timeout, 20 ms slices, the default root folder.
    pub fn new(program: impl Into<String>, args: Vec<String>) -> Self {
        Self {
            program: program.into(),
            args,
            timeout: Duration::from_secs(10),
            slice: Duration::from_millis(20),
            root_path: None,
        }
    }
}

/// One line of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Passed (or skipped because a capability is not declared, which is not a failure).
    pub passed: bool,
    /// The session ("main", "abort", "refusal").
    pub session: &'static str,
    /// What was checked ("handshake", "step 2 iteration 1", "exit status").
    pub what: String,
    /// What was seen, or what is wrong, in words.
    pub detail: String,
}

/// The result of a conformance run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Every check, in order.
    pub checks: Vec<Check>,
}

impl Report {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.passed)
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.passed)
    }

    /// The report: one line per check (`PASS main: handshake: ...` / `FAIL ...`), then a
    /// summary line.
    pub fn render(&self) -> String {
        let mut s = String::new();
        for c in &self.checks {
            s += &format!(
                "{} {}: {}: {}\n",
                if c.passed { "PASS" } else { "FAIL" },
                c.session,
                c.what,
                c.detail
            );
        }
        let failed = self.failures().count();
        if failed == 0 {
            s += &format!("all {} checks passed\n", self.checks.len());
        } else {
            s += &format!("{failed} of {} checks failed\n", self.checks.len());
        }
        s
    }

    fn push(&mut self, session: &'static str, passed: bool, what: &str, detail: String) {
        self.checks.push(Check {
            passed,
            session,
            what: what.to_string(),
            detail,
        });
    }
}

/// Runs the three sessions against `opts.program` and reports every check.
pub fn run(opts: &CheckOptions) -> Report {
    let mut report = Report::default();
    let nodes = script::main_session(opts, &mut report);
    script::abort_session(opts, &mut report);
    match nodes {
        Some(n) => script::refusal_session(opts, n, &mut report),
        None => report.push(
            "refusal",
            false,
            "handshake refusal",
            "not run: the main session got no handshake".into(),
        ),
    }
    report
}

/// An exit status in words: "exit status 1", "killed by signal 9 (SIGKILL)".
pub fn describe_status(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(sig)) => {
            let name = match sig {
                1 => " (SIGHUP)",
                2 => " (SIGINT)",
                6 => " (SIGABRT)",
                9 => " (SIGKILL)",
                11 => " (SIGSEGV)",
                15 => " (SIGTERM)",
                _ => "",
            };
            format!("killed by signal {sig}{name}")
        }
        _ => format!("{status}"),
    }
}

/// Milliseconds of a duration, for the report.
fn ms(d: Duration) -> String {
    let v = d.as_secs_f64() * 1e3;
    if v >= 100.0 {
        format!("{v:.0} ms")
    } else {
        format!("{v:.2} ms")
    }
}

const STDERR_TAIL: usize = 4;

/// The structure program of one session, watched: a thread records its exit (and sets the
/// transport's interrupt flag, so that no wait of the driver outlives the program by more
/// than a slice and the grace), another keeps the last lines of its stderr.
struct Peer {
    child: Arc<Mutex<Child>>,
    exit: Arc<Mutex<Option<ExitStatus>>>,
    stderr: Arc<Mutex<VecDeque<String>>>,
    stop_watch: Arc<AtomicBool>,
    watcher: Option<JoinHandle<()>>,
    reader: Option<JoinHandle<()>>,
    cfg: IpcConfig,
}

impl Peer {
    /// Starts the program with `--prefix P --service S` appended, on a domain of its own.
    fn start(opts: &CheckOptions, session: &str) -> Result<Self, String> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let id = format!("{}x{nanos:x}x{k}", std::process::id());
        let mut cfg = IpcConfig::new(format!("bfsick{id}_"), format!("bubblefsi-check/{session}"));
        cfg.root_path = opts.root_path.clone();
        cfg.slice = opts.slice;
        cfg.step_timeout = opts.timeout;
        cfg.connect_timeout = opts.timeout;
        // One flag per session, set when the program exits: the transport's waits end at once
        // instead of waiting out a timeout. Leaked (one byte per session): the transport wants
        // a `'static` flag, as for a signal handler's.
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        cfg.interrupt = Some(flag);
        let mut child = Command::new(&opts.program)
            .args(&opts.args)
            .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", opts.program))?;
        let stderr: Arc<Mutex<VecDeque<String>>> = Arc::default();
        let reader = child.stderr.take().map(|pipe| {
            let tail = Arc::clone(&stderr);
            std::thread::spawn(move || {
                let mut pipe = BufReader::new(pipe);
                let mut line = Vec::new();
                while pipe.read_until(b'\n', &mut line).is_ok_and(|n| n > 0) {
                    let text = String::from_utf8_lossy(&line).trim_end().to_string();
                    line.clear();
                    if let Ok(mut t) = tail.lock() {
                        if t.len() == STDERR_TAIL {
                            t.pop_front();
                        }
                        t.push_back(text);
                    }
                }
            })
        });
        let child = Arc::new(Mutex::new(child));
        let exit: Arc<Mutex<Option<ExitStatus>>> = Arc::default();
        let stop_watch = Arc::new(AtomicBool::new(false));
        let watcher = {
            let (child, exit, stop) = (Arc::clone(&child), Arc::clone(&exit), stop_watch.clone());
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let status = child
                        .lock()
                        .ok()
                        .and_then(|mut c| c.try_wait().ok())
                        .flatten();
                    if let Some(s) = status {
                        if let Ok(mut e) = exit.lock() {
                            *e = Some(s);
                        }
                        flag.store(true, Ordering::Relaxed);
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
            })
        };
        Ok(Self {
            child,
            exit,
            stderr,
            stop_watch,
            watcher: Some(watcher),
            reader: Some(reader).flatten(),
            cfg,
        })
    }

    fn exited(&self) -> Option<ExitStatus> {
        self.exit.lock().ok().and_then(|e| *e)
    }

    /// Waits up to `max` for the program to exit.
    fn wait_exit(&self, max: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            if let Some(s) = self.exited() {
                return Some(s);
            }
            if self.watcher.as_ref().is_none_or(|w| w.is_finished()) {
                // the watcher stopped: ask the child directly
                let s = self
                    .child
                    .lock()
                    .ok()
                    .and_then(|mut c| c.try_wait().ok())
                    .flatten();
                if s.is_some() {
                    return s;
                }
            }
            if start.elapsed() >= max {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// SIGKILL, then the exit status.
    fn kill(&self) -> Option<ExitStatus> {
        if let Some(s) = self.exited() {
            return Some(s);
        }
        if let Ok(mut c) = self.child.lock() {
            let _ = c.kill();
        }
        self.wait_exit(Duration::from_secs(5))
    }

    /// The last lines of the program's stderr, for a failure's detail.
    fn last_words(&self) -> String {
        let tail = self
            .stderr
            .lock()
            .map(|t| t.iter().cloned().collect::<Vec<_>>())
            .unwrap_or_default();
        if tail.is_empty() {
            String::new()
        } else {
            format!("; its stderr ended with: {}", tail.join(" | "))
        }
    }

    /// The error of a wait, in words: what the structure did (and its exit, if it exited).
    fn explain(&self, e: &ProtocolError, timeout: Duration) -> String {
        if matches!(
            e,
            ProtocolError::PeerGone { .. }
                | ProtocolError::PeerDied { .. }
                | ProtocolError::Interrupted { .. }
        ) {
            // a program that left is about to exit: say with what status
            self.wait_exit(Duration::from_secs(1));
        }
        let exit = self
            .exited()
            .map(|s| format!(" (it exited: {})", describe_status(s)))
            .unwrap_or_default();
        let t = ms(timeout);
        let text = match e {
            ProtocolError::StepTimeout {
                step, iteration, ..
            } => format!(
                "no reply to step {step} iteration {iteration} within {t}: the structure is alive but does not answer (the driver kills it)"
            ),
            ProtocolError::ConnectTimeout { what, .. } => format!("{what} within {t}"),
            ProtocolError::PeerGone { during, .. } => {
                format!("the structure left without a shutdown{during}{exit}")
            }
            ProtocolError::PeerDied { during, .. } => {
                format!("the structure's process died{during}{exit}")
            }
            ProtocolError::Interrupted { during } => {
                let during = during.split(" of ").next().unwrap_or("");
                format!("the structure exited without a shutdown{during}{exit}")
            }
            e => format!("{e}{exit}"),
        };
        text + &self.last_words()
    }

    /// Ends the session's process and domain: waits for the exit (up to `wait`, after a
    /// shutdown; otherwise it is killed at once), drops `transport`, then reports (when
    /// `checked`) the exit status and what is left of the domain, and removes the rest.
    fn finish(
        mut self,
        transport: Option<IpcClientTransport>,
        wait: Option<Duration>,
        session: &'static str,
        report: &mut Report,
    ) {
        let status = match wait {
            Some(w) => match self.wait_exit(w) {
                Some(s) => Ok(s),
                None => Err(self.kill()),
            },
            None => Err(self.kill()),
        };
        drop(transport);
        if wait.is_some() {
            match status {
                Ok(s) if s.success() => {
                    report.push(session, true, "exit", "exit status 0 after the shutdown".into())
                }
                Ok(s) => report.push(
                    session,
                    false,
                    "exit",
                    format!(
                        "{} after the shutdown; expected 0{}",
                        describe_status(s),
                        self.last_words()
                    ),
                ),
                Err(_) => report.push(
                    session,
                    false,
                    "exit",
                    format!(
                        "still running {} after the shutdown was acknowledged; the driver killed it{}",
                        ms(wait.unwrap_or_default()),
                        self.last_words()
                    ),
                ),
            }
            // the last node of the domain removes its global segment: wait a little for it
            let start = Instant::now();
            let mut left = leftovers(&self.cfg);
            while !left.is_empty() && start.elapsed() < Duration::from_secs(2) {
                std::thread::sleep(Duration::from_millis(20));
                left = leftovers(&self.cfg);
            }
            if left.is_empty() {
                report.push(
                    session,
                    true,
                    "clean-up",
                    format!("nothing of the prefix '{}' left", self.cfg.prefix),
                );
            } else {
                let names: Vec<String> = left
                    .iter()
                    .take(3)
                    .map(|p| p.display().to_string())
                    .collect();
                report.push(
                    session,
                    false,
                    "clean-up",
                    format!(
                        "{} files of the prefix '{}' left after the exit, e.g. {} (drop every port, service and node before exiting; docs/PROTOCOL.md s. 6)",
                        left.len(),
                        self.cfg.prefix,
                        names.join(", ")
                    ),
                );
            }
        }
        let _ = clean_domain(&self.cfg);
        for p in leftovers(&self.cfg) {
            let _ = std::fs::remove_file(&p);
        }
        self.stop_watch.store(true, Ordering::Relaxed);
        if let Some(w) = self.watcher.take() {
            let _ = w.join();
        }
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}
