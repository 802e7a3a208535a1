//! The processes of a run: the structure processes (`struct-fe serve` or the user's program)
//! and the fluid process (`fluid-bem run` or the user's program). The coordinator starts them,
//! watches them, forwards a Ctrl-C / SIGTERM to the fluid, and after the fluid has ended
//! stops the structures and removes what the run left of its iceoryx2 domain. It is not in
//! the per-step exchange: the fluid connects to its structures itself.

use super::structure::{structure_file, StructureError, StructureMode};
use crate::case::StructureSpec;
use fluid_bem::input::{IpcEndpoint, StructureEndpoint};
use protocol::IpcConfig;
use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Why a process of the run could not be started or watched.
#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    /// The run directory or a structure file in it could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The directory or file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A structure file could not be written.
    #[error(transparent)]
    StructureFile(#[from] StructureError),
    /// `--structure-cmd` or `--fluid-cmd` (`flag`) names no program.
    #[error("{flag} is empty: give the program (and its arguments)")]
    EmptyCommand {
        /// The option.
        flag: String,
    },
    /// `--structure-cmd` or `--fluid-cmd` cannot be split into words (an unterminated quote).
    #[error("{flag} {command:?}: {reason}")]
    BadCommand {
        /// The option.
        flag: String,
        /// Its value.
        command: String,
        /// What is wrong.
        reason: String,
    },
    /// The structure process could not be started.
    #[error("cannot start the structure process {program}: {source}")]
    StartStructure {
        /// The structure's program.
        program: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// The fluid process could not be started.
    #[error("cannot start the fluid process {program}: {source}")]
    StartFluid {
        /// The fluid's program.
        program: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// The fluid process could not be waited for.
    #[error("fluid process {program} (pid {pid}): cannot wait for it: {source}")]
    WaitFluid {
        /// The fluid's program.
        program: String,
        /// Its process id.
        pid: u32,
        /// The system's error.
        source: std::io::Error,
    },
}

/// How long a structure may take to start serving, s (the fluid's connect timeout).
pub const CONNECT_TIMEOUT_S: f64 = 60.0;

/// An exit status in words (the protocol's conformance kit says it the same way).
pub use protocol::conformance::describe_status;

/// Splits a `--structure-cmd` / `--fluid-cmd` value into the program and its arguments, as a
/// POSIX shell splits words (`'...'`, `"..."`, `\ `), without running a shell.
pub fn split_command(cmd: &str, flag: &str) -> Result<(String, Vec<String>), ProcessError> {
    let words = shell_words::split(cmd).map_err(|e| ProcessError::BadCommand {
        flag: flag.to_string(),
        command: cmd.to_string(),
        reason: e.to_string(),
    })?;
    let mut parts = words.into_iter();
    let program =
        parts
            .next()
            .filter(|p| !p.is_empty())
            .ok_or_else(|| ProcessError::EmptyCommand {
                flag: flag.to_string(),
            })?;
    Ok((program, parts.collect()))
}

/// How the coordinator supervises the structure processes of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervision {
    /// `[coupling] step_timeout_s`: how long one step may take before an alive structure
    /// counts as hung, s.
    pub step_timeout_s: f64,
    /// `[coupling] stop_grace_s`: how long a structure that has not stopped by itself is given
    /// after SIGTERM before SIGKILL, s.
    pub stop_grace_s: f64,
}

impl Default for Supervision {
    fn default() -> Self {
        Supervision {
            step_timeout_s: 600.0,
            stop_grace_s: DEFAULT_STOP_GRACE_S,
        }
    }
}

/// The default of `[coupling] stop_grace_s`, s.
pub const DEFAULT_STOP_GRACE_S: f64 = 3.0;

/// How a process of the run ended, for `summary.json` (`processes`) and `run.log`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProcessEnd {
    /// "fluid" or "structure".
    pub role: String,
    /// The body a structure moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
    /// The program.
    pub program: String,
    /// Its process id (none when it could not be started).
    pub pid: Option<u32>,
    /// In words: "exit status 0", "killed by signal 9 (SIGKILL)", "not started: ...".
    pub status: String,
    /// Its exit code, when it exited.
    pub exit_code: Option<i32>,
    /// The signal that ended it, when one did.
    pub signal: Option<i32>,
    /// Who ended it: "itself", "SIGTERM", "SIGKILL after the grace period",
    /// "SIGKILL (it was stopped)".
    pub ended_by: String,
}

impl ProcessEnd {
    /// `role` process `program` (pid) that ended with `status`, ended by `ended_by`.
    pub fn new(
        role: &str,
        body: Option<&str>,
        program: &str,
        pid: u32,
        status: ExitStatus,
        ended_by: &str,
    ) -> Self {
        ProcessEnd {
            role: role.to_string(),
            body: body.map(str::to_string),
            program: program.to_string(),
            pid: Some(pid),
            status: describe_status(status),
            exit_code: status.code(),
            signal: status.signal(),
            ended_by: ended_by.to_string(),
        }
    }

    /// One line: "structure 'sphere' (pid 7): exit status 0 (ended by SIGTERM)".
    pub fn line(&self) -> String {
        let who = match &self.body {
            Some(b) => format!("{} '{b}'", self.role),
            None => self.role.clone(),
        };
        let pid = self.pid.map_or(String::new(), |p| format!(" (pid {p})"));
        let by = if self.ended_by == "itself" || self.pid.is_none() {
            String::new()
        } else {
            format!(" (ended by {})", self.ended_by)
        };
        format!("{who}{pid}: {}{by}", self.status)
    }
}

/// The last lines a structure wrote on stderr (each also logged, into run.log too).
type StderrTail = Arc<Mutex<VecDeque<String>>>;

/// Lines of a structure's stderr kept for its error messages.
const STDERR_TAIL: usize = 5;

/// A structure process of the run.
pub struct StructureProcess {
    child: Child,
    cfg: IpcConfig,
    program: String,
    pid: u32,
    body: String,
    /// Its exit status once reaped.
    status: Option<ExitStatus>,
    stderr: StderrTail,
    stderr_reader: Option<std::thread::JoinHandle<()>>,
    stop_grace: Duration,
    /// Where the fluid finds it.
    pub endpoint: StructureEndpoint,
}

impl StructureProcess {
    /// Why the fluid should stop waiting for it: it exited before serving.
    pub fn exited_before_serving(&mut self) -> Option<String> {
        self.exit_with_last_words(" before serving")
    }

    /// Its exit, if it has exited, `when` ("before serving") and the last lines it wrote on
    /// stderr.
    pub fn exit_with_last_words(&mut self, when: &str) -> Option<String> {
        let m = self.exited()?;
        // its last words arrive through the pipe a moment after its exit
        self.join_stderr(Duration::from_millis(200));
        let tail: Vec<String> = self.stderr_tail();
        Some(if tail.is_empty() {
            format!("{m}{when}; it wrote nothing on stderr")
        } else {
            format!("{m}{when}; its last words on stderr: {}", tail.join(" | "))
        })
    }

    /// The last lines of its stderr.
    fn stderr_tail(&self) -> Vec<String> {
        self.stderr
            .lock()
            .map(|t| t.iter().cloned().collect())
            .unwrap_or_default()
    }

    fn describe(&self) -> String {
        format!(
            "structure process {} (pid {}) for body '{}'",
            self.program, self.pid, self.body
        )
    }

    /// Its exit, if it has exited (after the fluid's shutdown, or on its own).
    pub fn exited(&mut self) -> Option<String> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
            .map(|status| format!("{} exited ({})", self.describe(), describe_status(status)))
    }

    /// Waits up to `max` for the process to exit.
    fn wait_exit(&mut self, max: Duration) -> bool {
        let started = Instant::now();
        loop {
            if self.exited().is_some() {
                return true;
            }
            if started.elapsed() >= max {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends `signal` to its process group (the program and anything it started).
    fn signal(&self, signal: libc::c_int) {
        // SAFETY: kill(2) on the process group of a child this process spawned (in a group of
        // its own, `process_group(0)`) and has not reaped, or whose group may outlive it
        unsafe {
            libc::kill(-(self.pid as libc::pid_t), signal);
        }
    }

    /// Whether it is stopped (SIGSTOP, SIGTSTP, a debugger): it cannot act on SIGTERM then.
    fn is_stopped(&self) -> bool {
        std::fs::read_to_string(format!("/proc/{}/stat", self.pid))
            .ok()
            .and_then(|s| {
                s.rsplit_once(')')
                    .and_then(|(_, rest)| rest.split_whitespace().next().map(str::to_string))
            })
            .is_some_and(|state| state == "T" || state == "t")
    }

    /// Waits for the stderr reader to see the pipe close, at most `max` (a program that
    /// left a child holding its stderr does not hold the run).
    fn join_stderr(&mut self, max: Duration) {
        let started = Instant::now();
        while self
            .stderr_reader
            .as_ref()
            .is_some_and(|r| !r.is_finished())
        {
            if started.elapsed() >= max {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if let Some(r) = self.stderr_reader.take() {
            let _ = r.join();
        }
    }

    /// Waits up to `wait` for the process to exit by itself (after the fluid's shutdown);
    /// then sends it SIGTERM and gives it the stop grace (`[coupling] stop_grace_s`) before
    /// SIGKILL (a stopped process, which cannot act on SIGTERM, is killed at once); removes
    /// what it left of the run's iceoryx2 domain (a killed process cannot clean up after
    /// itself) and says how it ended, in run.log too.
    pub fn stop(mut self, wait: Duration) -> ProcessEnd {
        let mut ended_by = "itself";
        if !self.wait_exit(wait) {
            if self.is_stopped() {
                tracing::warn!(
                    "the {} is stopped (SIGSTOP) and cannot act on SIGTERM: killing it (SIGKILL)",
                    self.describe()
                );
                self.signal(libc::SIGKILL);
                ended_by = "SIGKILL (it was stopped)";
            } else {
                tracing::info!(
                    "the {} has not stopped: SIGTERM, SIGKILL after {:.1} s",
                    self.describe(),
                    self.stop_grace.as_secs_f64()
                );
                self.signal(libc::SIGTERM);
                ended_by = "SIGTERM";
                if !self.wait_exit(self.stop_grace) {
                    tracing::warn!(
                        "the {} did not stop within {:.1} s of SIGTERM: killing it (SIGKILL)",
                        self.describe(),
                        self.stop_grace.as_secs_f64()
                    );
                    self.signal(libc::SIGKILL);
                    ended_by = "SIGKILL after the grace period";
                }
            }
            if self.status.is_none() {
                self.status = self.child.wait().ok();
            }
        }
        self.join_stderr(Duration::from_millis(200));
        if let Err(e) = protocol::ipc::clean_domain(&self.cfg) {
            tracing::warn!("could not clean the structure's iceoryx2 domain: {e}");
        }
        let end = match self.status {
            Some(status) => ProcessEnd::new(
                "structure",
                Some(&self.body),
                &self.program,
                self.pid,
                status,
                ended_by,
            ),
            None => ProcessEnd {
                role: "structure".into(),
                body: Some(self.body.clone()),
                program: self.program.clone(),
                pid: Some(self.pid),
                status: "unknown (could not be waited for)".into(),
                exit_code: None,
                signal: None,
                ended_by: ended_by.into(),
            },
        };
        tracing::info!("{}", end.line());
        end
    }
}

/// Writes each structure's file into `run_dir` and starts its process (struct-fe, or the
/// user's program with `--prefix P --service S` appended and `{structure_file}` replaced),
/// each in its own process group (a Ctrl-C at the terminal reaches the coordinator only,
/// which stops the run cleanly), its stderr logged (run.log). All of the run's structures
/// share the iceoryx2 `prefix`.
pub fn spawn_structures(
    specs: &[StructureSpec],
    mode: &StructureMode,
    run_dir: &Path,
    supervision: Supervision,
    prefix: &str,
) -> Result<Vec<StructureProcess>, ProcessError> {
    let mut processes: Vec<StructureProcess> = Vec::new();
    for spec in specs {
        let started = spawn_structure(spec, mode, run_dir, supervision, prefix);
        match started {
            Ok(p) => processes.push(p),
            Err(e) => {
                for p in processes {
                    p.stop(Duration::ZERO);
                }
                return Err(e);
            }
        }
    }
    Ok(processes)
}

fn spawn_structure(
    spec: &StructureSpec,
    mode: &StructureMode,
    run_dir: &Path,
    supervision: Supervision,
    prefix: &str,
) -> Result<StructureProcess, ProcessError> {
    let write_error = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ProcessError::Write { path, source }
    };
    std::fs::create_dir_all(run_dir).map_err(write_error(run_dir))?;
    let file = run_dir.join(format!("structure-{}.toml", spec.name));
    std::fs::write(&file, structure_file(spec)?).map_err(write_error(&file))?;
    let service = format!("bubblefsi/{}", spec.name);
    let file_arg = file.display().to_string();
    let (program, args): (String, Vec<String>) = match mode {
        StructureMode::Command(cmd) => {
            let (program, args) = split_command(cmd, "--structure-cmd")?;
            let args = args
                .iter()
                .map(|a| a.replace("{structure_file}", &file_arg))
                .collect();
            (program, args)
        }
        _ => (
            sibling_program("struct-fe").display().to_string(),
            vec!["serve".into(), file_arg.clone()],
        ),
    };
    let mut child = Command::new(&program)
        .args(&args)
        .args(["--prefix", prefix, "--service", &service])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .map_err(|source| ProcessError::StartStructure {
            program: program.clone(),
            source,
        })?;
    let pid = child.id();
    let stderr: StderrTail = Arc::default();
    let stderr_reader = child.stderr.take().map(|pipe| {
        let tail = Arc::clone(&stderr);
        let body = spec.name.clone();
        std::thread::spawn(move || {
            let mut pipe = BufReader::new(pipe);
            let mut line = Vec::new();
            // lines as bytes: a program's non-UTF-8 output is logged lossily, not dropped
            while pipe.read_until(b'\n', &mut line).is_ok_and(|n| n > 0) {
                let text = String::from_utf8_lossy(&line).trim_end().to_string();
                line.clear();
                tracing::info!("structure '{body}': {text}");
                if let Ok(mut t) = tail.lock() {
                    if t.len() == STDERR_TAIL {
                        t.pop_front();
                    }
                    t.push_back(text);
                }
            }
        })
    });
    let ipc = IpcEndpoint {
        prefix: prefix.to_string(),
        service: service.clone(),
        root: None,
        step_timeout_s: supervision.step_timeout_s,
        connect_timeout_s: CONNECT_TIMEOUT_S,
    };
    let cfg = fluid_bem::link::ipc_config(&ipc);
    let mut ep = crate::case::structure_endpoint(
        spec,
        format!("'{}' (process {program}, pid {pid})", spec.name),
    );
    ep.ipc = Some(ipc);
    Ok(StructureProcess {
        child,
        cfg,
        program,
        pid,
        body: spec.name.clone(),
        status: None,
        stderr,
        stderr_reader,
        stop_grace: Duration::from_secs_f64(supervision.stop_grace_s),
        endpoint: ep,
    })
}

/// The program `name` next to the running executable (the workspace's binaries are built
/// side by side), or `name` alone (found on the PATH).
pub fn sibling_program(name: &str) -> PathBuf {
    let here = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf));
    match here.map(|d| d.join(name)).filter(|p| p.exists()) {
        Some(p) => p,
        None => PathBuf::from(name),
    }
}

/// How the fluid process ended.
pub struct FluidEnd {
    /// Its exit status.
    pub status: ExitStatus,
    /// The fluid's program and pid, for messages.
    pub label: String,
    /// A structure process that exited while the fluid ran (the first one seen).
    pub structure_exit: Option<String>,
    /// The coordinator forwarded a SIGINT / SIGTERM to the fluid.
    pub interrupted: bool,
    /// How it ended, for summary.json and run.log.
    pub end: ProcessEnd,
}

/// Starts the fluid (`program args... run FILE --out DIR [--quiet]`) in its own process
/// group and waits for it, watching the structures: a structure that exits is recorded and
/// the fluid asked to stop (SIGTERM: harmless after the fluid's own shutdown of it, the end of
/// a wait that would never end otherwise), and so is the fluid when `interrupted` says the
/// coordinator was; a fluid that does not stop within 10 s of a SIGTERM is killed.
pub fn run_fluid_process(
    program: &str,
    args: &[String],
    input_file: &Path,
    dir: &Path,
    quiet: bool,
    structures: &mut [StructureProcess],
    interrupted: &dyn Fn() -> bool,
) -> Result<FluidEnd, ProcessError> {
    let mut command = Command::new(program);
    command
        .args(args)
        .arg("run")
        .arg(input_file)
        .arg("--out")
        .arg(dir);
    if quiet {
        command.arg("--quiet");
    }
    // SAFETY: prctl(2) is async-signal-safe; the closure allocates nothing. A coordinator
    // that dies (SIGKILL) leaves no orphan: the fluid gets SIGTERM, stops after its step and
    // shuts its structures down.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = command
        .stdin(Stdio::null())
        .process_group(0)
        .spawn()
        .map_err(|source| ProcessError::StartFluid {
            program: program.to_string(),
            source,
        })?;
    let pid = child.id();
    let label = format!("fluid process {program} (pid {pid})");
    tracing::info!("started the {label}");
    let grace = Duration::from_secs(10);
    let mut structure_exit = None;
    let mut terminated_at: Option<Instant> = None;
    let mut forwarded = false;
    let mut killed = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) => {}
            Err(source) => {
                return Err(ProcessError::WaitFluid {
                    program: program.to_string(),
                    pid,
                    source,
                })
            }
        }
        if structure_exit.is_none() {
            structure_exit = structures
                .iter_mut()
                .find_map(|p| p.exit_with_last_words(""));
        }
        let stop = structure_exit.is_some() || interrupted();
        if stop && terminated_at.is_none() {
            forwarded = interrupted();
            // SAFETY: kill(2) with a pid this process spawned and has not yet reaped
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGTERM);
            }
            terminated_at = Some(Instant::now());
        }
        if !killed && terminated_at.is_some_and(|t| t.elapsed() > grace) {
            tracing::warn!(
                "the {label} did not stop within {} s of SIGTERM: killing it (SIGKILL)",
                grace.as_secs()
            );
            let _ = child.kill();
            killed = true;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let ended_by = if killed {
        "SIGKILL after the grace period"
    } else if terminated_at.is_some() {
        "SIGTERM"
    } else {
        "itself"
    };
    let end = ProcessEnd::new("fluid", None, program, pid, status, ended_by);
    tracing::info!("{}", end.line());
    Ok(FluidEnd {
        status,
        label,
        structure_exit,
        interrupted: forwarded || interrupted(),
        end,
    })
}
