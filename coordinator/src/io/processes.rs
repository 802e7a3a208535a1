//! The processes of a run: the structure processes (`struct-fe serve` or the user's program)
//! and the fluid process (`fluid-bem run` or the user's program). The coordinator starts them,
//! watches them, forwards a Ctrl-C / SIGTERM to the fluid, and after the fluid has ended
//! stops the structures and removes what the run left of its iceoryx2 domain. It is not in
//! the per-step exchange: the fluid connects to its structures itself.

use super::structure::{structure_file, StructureError, StructureMode};
use crate::case::StructureSpec;
use fluid_bem::input::{IpcEndpoint, StructureEndpoint};
use protocol::IpcConfig;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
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
    #[error("{flag} is empty")]
    EmptyCommand {
        /// The option.
        flag: String,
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

/// Splits a `--structure-cmd` / `--fluid-cmd` value into the program and its arguments.
pub fn split_command(cmd: &str, flag: &str) -> Result<(String, Vec<String>), ProcessError> {
    let mut parts = cmd.split_whitespace().map(String::from);
    let program = parts.next().ok_or_else(|| ProcessError::EmptyCommand {
        flag: flag.to_string(),
    })?;
    Ok((program, parts.collect()))
}

/// A structure process of the run.
pub struct StructureProcess {
    child: Child,
    cfg: IpcConfig,
    program: String,
    pid: u32,
    body: String,
    /// Where the fluid finds it.
    pub endpoint: StructureEndpoint,
}

impl StructureProcess {
    /// Why the fluid should stop waiting for it: it exited before serving.
    pub fn exited_before_serving(&mut self) -> Option<String> {
        self.exited()
            .map(|m| format!("{m} before serving; see its message above"))
    }

    /// Its exit, if it has exited (after the fluid's shutdown, or on its own).
    pub fn exited(&mut self) -> Option<String> {
        match self.child.try_wait() {
            Ok(Some(status)) => Some(format!(
                "structure process {} (pid {}) for body '{}' exited ({})",
                self.program,
                self.pid,
                self.body,
                describe_status(status)
            )),
            _ => None,
        }
    }

    /// Waits up to `grace` for the process to exit, kills it after that, and removes what it
    /// left of the run's iceoryx2 domain (a killed process cannot clean up after itself).
    pub fn stop(mut self, grace: Duration) {
        let started = Instant::now();
        let exited = loop {
            if let Ok(Some(_)) = self.child.try_wait() {
                break true;
            }
            if started.elapsed() >= grace {
                break false;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        if !exited {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        if let Err(e) = protocol::ipc::clean_domain(&self.cfg) {
            tracing::warn!("could not clean the structure's iceoryx2 domain: {e}");
        }
    }
}

/// Writes each structure's file into `run_dir` and starts its process (struct-fe, or the
/// user's program with `--prefix P --service S` appended and `{structure_file}` replaced),
/// each in its own process group (a Ctrl-C at the terminal reaches the coordinator only,
/// which stops the run cleanly). All of the run's structures share the iceoryx2 `prefix`.
pub fn spawn_structures(
    specs: &[StructureSpec],
    mode: &StructureMode,
    run_dir: &Path,
    step_timeout_s: f64,
    prefix: &str,
) -> Result<Vec<StructureProcess>, ProcessError> {
    let mut processes: Vec<StructureProcess> = Vec::new();
    for spec in specs {
        let started = spawn_structure(spec, mode, run_dir, step_timeout_s, prefix);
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
    step_timeout_s: f64,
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
    let child = Command::new(&program)
        .args(&args)
        .args(["--prefix", prefix, "--service", &service])
        .stdin(Stdio::null())
        .process_group(0)
        .spawn()
        .map_err(|source| ProcessError::StartStructure {
            program: program.clone(),
            source,
        })?;
    let pid = child.id();
    let ipc = IpcEndpoint {
        prefix: prefix.to_string(),
        service: service.clone(),
        root: None,
        step_timeout_s,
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
            structure_exit = structures.iter_mut().find_map(StructureProcess::exited);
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
        if terminated_at.is_some_and(|t| t.elapsed() > grace) {
            tracing::warn!("the {label} did not stop within {grace:?} of SIGTERM: killing it");
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Ok(FluidEnd {
        status,
        label,
        structure_exit,
        interrupted: forwarded || interrupted(),
    })
}
