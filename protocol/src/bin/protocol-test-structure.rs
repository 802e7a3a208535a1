//! A structure peer for the protocol's tests and benchmark: serves the deterministic
//! `protocol::testing::EchoSolver` over iceoryx2 until the fluid shuts it down.
//!
//! ```text
//! protocol-test-structure --prefix P --service BASE [--nodes N | --sphere LEVELS]
//!     [--mode echo|hang:STEP|fail:STEP|nan:STEP] [--fixed] [--accelerations] [--slice-ms MS]
//!     [--spin-us US] [--idle-timeout-s S] [--initial-values N] [--root PATH]
//!     [--sigterm default|ignore|handle] [--fault size:STEP|step:STEP|exit:STEP]
//!     [--log-requests FILE] [--committed FILE] [STRUCTURE_FILE]
//! ```
//! `--log-requests FILE` appends `step iteration flags` for every request it is sent (the
//! Python example's format), `--committed FILE` the steps a `--fixed` body commits, a line
//! each: what the abort tests read.
//! `--fault` breaks the protocol at step STEP (its first request there), for the conformance
//! kit's tests (`bubblefsi protocol-check`): `size` replies one value short (header and payload
//! agree, the fields do not), `step` echoes step STEP + 1, `exit` leaves without a shutdown
//! (drops its ports and exits with status 0 instead of answering).
//! `--sigterm ignore` ignores SIGTERM (a structure its driver must SIGKILL); `--sigterm
//! handle` answers it by saying so on stderr ("SIGTERM: saving state and exiting") and
//! exiting with status 0 (a structure that saves its state when told to stop).
//! `--fixed` answers every step with zero displacements, velocities and accelerations (a
//! body held in place, which a coupled fluid run can use) instead of the echo of the loads;
//! `--mode` applies to it as well (`nan:STEP` replies a NaN velocity at that step); the
//! fixed body says on stderr which steps it commits ("committed step S"). A trailing file argument (the `{structure_file}` of
//! `bubblefsi run --structure-cmd`) gives the axisymmetric wetted nodes (its `nodes_m`
//! list) unless `--nodes` or `--sphere` is given.
//!
//! Exit status 0 after a shutdown, 1 with the error on stderr otherwise, 2 for bad arguments.

use std::process::ExitCode;
use std::time::Duration;

use protocol::testing::{axisymmetric_arc, icosphere, poison_reply, EchoMode, EchoSolver};
use protocol::wire::{HandshakeHeader, StepFlags, StepReplyHeader, STATUS_OK};
use protocol::{
    IpcConfig, IpcServerTransport, Kinematics, ProtocolError, RequestHandler, Responder,
    ServerTransport, SolverError, StepInput, StructureSolver, WettedSurface,
};

/// How `--fault` breaks the protocol at its step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fault {
    /// An OK reply one value short.
    Size(u64),
    /// An OK reply for step STEP + 1.
    StepEcho(u64),
    /// No reply: the transport is dropped and the process exits with status 0.
    Exit(u64),
}

/// The error `serve_step` returns for `--fault exit:STEP` (main then exits with status 0).
const LEFT: &str = "leaving without a shutdown (--fault exit)";

/// A server transport that breaks the protocol as `fault` says, and logs the requests.
struct Faulty<T> {
    inner: T,
    fault: Option<Fault>,
    requests: Option<std::fs::File>,
}

/// Appends a line to a log file (written through at once: a killed peer's log is complete).
fn log_line(file: &mut Option<std::fs::File>, line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    if let Some(f) = file {
        // a test log: a failed write must not change what the peer answers
        let _ = writeln!(f, "{line}");
    }
}

/// A responder that breaks the OK reply of `fault`'s step.
struct FaultyResponder<'a> {
    inner: &'a mut dyn Responder,
    fault: Option<Fault>,
    step: u64,
}

impl Responder for FaultyResponder<'_> {
    fn reply(
        &mut self,
        header: &StepReplyHeader,
        len: usize,
        fill: &mut dyn FnMut(&mut [f64]) -> bool,
    ) -> Result<bool, ProtocolError> {
        let mut h = *header;
        match self.fault {
            Some(Fault::Size(s)) if s == self.step && h.status == STATUS_OK && len > 0 => {
                h.len -= 1;
                let mut full = vec![0.0; len];
                let ok = fill(&mut full);
                return self.inner.reply(&h, len - 1, &mut |buf| {
                    buf.copy_from_slice(&full[..len - 1]);
                    ok
                });
            }
            Some(Fault::StepEcho(s)) if s == self.step && h.status == STATUS_OK => h.step += 1,
            _ => {}
        }
        self.inner.reply(&h, len, fill)
    }
}

impl<T: ServerTransport> ServerTransport for Faulty<T> {
    fn handshake(
        &mut self,
        respond: &mut dyn FnMut(&HandshakeHeader) -> (HandshakeHeader, Vec<u8>),
    ) -> Result<(), ProtocolError> {
        self.inner.handshake(respond)
    }

    fn serve_step(&mut self, handle: &mut RequestHandler<'_>) -> Result<(), ProtocolError> {
        let fault = self.fault;
        let requests = &mut self.requests;
        self.inner.serve_step(&mut |h, loads, out| {
            log_line(
                requests,
                format_args!("{} {} {}", h.step, h.iteration, h.flags),
            );
            let advancing = h.flags & (StepFlags::SHUTDOWN.0 | StepFlags::INITIAL_LOADS.0) == 0;
            if fault == Some(Fault::Exit(h.step)) && advancing {
                return Err(ProtocolError::Malformed(LEFT.into()));
            }
            let mut r = FaultyResponder {
                inner: out,
                fault: if advancing { fault } else { None },
                step: h.step,
            };
            handle(h, loads, &mut r)
        })
    }

    fn linger(&mut self, max: Duration) -> Result<(), ProtocolError> {
        self.inner.linger(max)
    }

    fn peer(&self) -> String {
        self.inner.peer()
    }
}

/// A body held in place: zero kinematics at every step (`--fixed`), hanging or failing as
/// `--mode` says.
struct FixedSolver {
    surface: WettedSurface,
    accelerations: bool,
    mode: EchoMode,
    committed: Option<std::fs::File>,
}

impl FixedSolver {
    fn write(out: &mut Kinematics<'_>) {
        out.displacements.fill(0.0);
        out.velocities.fill(0.0);
        if let Some(a) = out.accelerations.as_deref_mut() {
            a.fill(0.0);
        }
    }
}

impl StructureSolver for FixedSolver {
    fn wetted_surface(&self) -> WettedSurface {
        self.surface.clone()
    }

    fn provides_accelerations(&self) -> bool {
        self.accelerations
    }

    fn capabilities(&self) -> Vec<String> {
        vec![protocol::CAP_CHECKPOINT.into()]
    }

    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        match self.mode {
            EchoMode::HangAt(s) if s == input.step => {
                eprintln!("protocol-test-structure: hanging in step {s}");
                loop {
                    std::thread::sleep(Duration::from_secs(3600));
                }
            }
            EchoMode::FailAt(s) if s == input.step => {
                return Err(format!("scripted failure at step {s}").into());
            }
            _ => {}
        }
        Self::write(out);
        if self.mode == EchoMode::NanAt(input.step) {
            poison_reply(out);
        }
        Ok(())
    }

    fn initial_loads(
        &mut self,
        _input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        Self::write(out);
        Ok(())
    }

    fn checkpoint(&mut self) -> Result<(), SolverError> {
        Ok(())
    }

    fn restore(&mut self) -> Result<(), SolverError> {
        Ok(())
    }

    fn converged(&mut self, step: u64) -> Result<(), SolverError> {
        eprintln!("protocol-test-structure: committed step {step}");
        log_line(&mut self.committed, format_args!("{step}"));
        Ok(())
    }
}

/// The axisymmetric surface through the `nodes_m = [[r, z], ...]` list of a structure file
/// (`docs/STRUCTURE.md`), consecutive nodes joined by segments.
fn surface_of_structure_file(path: &str) -> Result<WettedSurface, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let list = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("nodes_m"))
        .and_then(|l| l.trim_start().strip_prefix('='))
        .ok_or(format!("{path}: no nodes_m list"))?;
    let coords = list
        .split(['[', ']', ','])
        .map(str::trim)
        .filter(|v| !v.is_empty())
        .map(|v| {
            v.parse::<f64>()
                .map_err(|e| format!("{path}: nodes_m: {e}"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    if coords.is_empty() || coords.len() % 2 != 0 {
        return Err(format!("{path}: nodes_m is not a list of [r, z] pairs"));
    }
    let mut surface = axisymmetric_arc(coords.len() / 2);
    surface.node_coordinates_m = coords;
    Ok(surface)
}

/// Sets SIGTERM's disposition.
fn on_sigterm(action: libc::sighandler_t) {
    // SAFETY: signal(2) with SIG_IGN or a handler that calls only async-signal-safe functions
    unsafe {
        libc::signal(libc::SIGTERM, action);
    }
}

/// SIGTERM handler of `--sigterm handle`: a line on stderr, then exit status 0.
extern "C" fn exit_on_sigterm(_: libc::c_int) {
    let msg = b"protocol-test-structure: SIGTERM: saving state and exiting\n";
    // SAFETY: write(2) and _exit(2) are async-signal-safe
    unsafe {
        libc::write(2, msg.as_ptr().cast(), msg.len());
        libc::_exit(0);
    }
}

enum Peer {
    Echo(EchoSolver),
    Fixed(FixedSolver),
}

/// What `parse` gives: the transport settings, the peer, its fault and its request log.
type Parsed = (IpcConfig, Peer, Option<Fault>, Option<std::fs::File>);

/// A log file, created empty.
fn log_file(path: &str) -> Result<std::fs::File, String> {
    std::fs::File::create(path).map_err(|e| format!("{path}: {e}"))
}

fn parse() -> Result<Parsed, String> {
    let mut prefix = None;
    let mut service = None;
    let mut nodes = None;
    let mut file = None;
    let mut sphere = None;
    let mut mode = EchoMode::Echo;
    let mut acc = false;
    let mut fixed = false;
    let mut slice_ms = 50u64;
    let mut spin_us = protocol::ipc::DEFAULT_SPIN_US;
    let mut idle = None;
    let mut initial = None;
    let mut root = None;
    let mut fault = None;
    let mut requests = None;
    let mut committed = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--prefix" => prefix = Some(val()?),
            "--service" => service = Some(val()?),
            "--nodes" => nodes = Some(val()?.parse().map_err(|e| format!("--nodes: {e}"))?),
            "--sphere" => sphere = Some(val()?.parse().map_err(|e| format!("--sphere: {e}"))?),
            "--mode" => {
                let v = val()?;
                mode = match v.split_once(':') {
                    None if v == "echo" => EchoMode::Echo,
                    Some(("hang", s)) => {
                        EchoMode::HangAt(s.parse().map_err(|e| format!("--mode: {e}"))?)
                    }
                    Some(("fail", s)) => {
                        EchoMode::FailAt(s.parse().map_err(|e| format!("--mode: {e}"))?)
                    }
                    Some(("nan", s)) => {
                        EchoMode::NanAt(s.parse().map_err(|e| format!("--mode: {e}"))?)
                    }
                    _ => return Err(format!("--mode: unknown mode '{v}'")),
                }
            }
            "--accelerations" => acc = true,
            "--fixed" => fixed = true,
            "--slice-ms" => slice_ms = val()?.parse().map_err(|e| format!("--slice-ms: {e}"))?,
            "--spin-us" => spin_us = val()?.parse().map_err(|e| format!("--spin-us: {e}"))?,
            "--idle-timeout-s" => {
                idle = Some(Duration::from_secs_f64(
                    val()?
                        .parse()
                        .map_err(|e| format!("--idle-timeout-s: {e}"))?,
                ))
            }
            "--initial-values" => {
                initial = Some(
                    val()?
                        .parse()
                        .map_err(|e| format!("--initial-values: {e}"))?,
                )
            }
            "--root" => root = Some(val()?.into()),
            "--log-requests" => requests = Some(log_file(&val()?)?),
            "--committed" => committed = Some(log_file(&val()?)?),
            "--fault" => {
                let v = val()?;
                let (kind, step) = v
                    .split_once(':')
                    .ok_or(format!("--fault {v}: expected KIND:STEP"))?;
                let step = step.parse().map_err(|e| format!("--fault: {e}"))?;
                fault = Some(match kind {
                    "size" => Fault::Size(step),
                    "step" => Fault::StepEcho(step),
                    "exit" => Fault::Exit(step),
                    _ => return Err(format!("--fault: unknown fault '{kind}'")),
                });
            }
            "--sigterm" => match val()?.as_str() {
                "default" => {}
                "ignore" => on_sigterm(libc::SIG_IGN),
                "handle" => on_sigterm(exit_on_sigterm as *const () as libc::sighandler_t),
                v => return Err(format!("--sigterm: unknown action '{v}'")),
            },
            _ if !a.starts_with('-') => file = Some(a.clone()),
            _ => return Err(format!("unknown argument '{a}'")),
        }
    }
    let mut cfg = IpcConfig::new(
        prefix.ok_or("--prefix is required")?,
        service.ok_or("--service is required")?,
    );
    cfg.slice = Duration::from_millis(slice_ms);
    cfg.spin = Duration::from_micros(spin_us);
    cfg.idle_timeout = idle;
    cfg.root_path = root;
    let surface = match (sphere, nodes, file) {
        (Some(levels), _, _) => icosphere(1.0, levels),
        (None, Some(n), _) => axisymmetric_arc(n),
        (None, None, Some(f)) => surface_of_structure_file(&f)?,
        (None, None, None) => axisymmetric_arc(100),
    };
    cfg.initial_max_values =
        initial.unwrap_or(3 * surface.node_count() * surface.geometry.dimension());
    if fixed {
        return Ok((
            cfg,
            Peer::Fixed(FixedSolver {
                surface,
                accelerations: acc,
                mode,
                committed,
            }),
            fault,
            requests,
        ));
    }
    let mut solver = EchoSolver::new(surface);
    solver.accelerations = acc;
    solver.mode = mode;
    Ok((cfg, Peer::Echo(solver), fault, requests))
}

fn main() -> ExitCode {
    let (cfg, peer, fault, requests) = match parse() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let served = IpcServerTransport::create(&cfg).and_then(|inner| {
        let mut transport = Faulty {
            inner,
            fault,
            requests,
        };
        match peer {
            Peer::Echo(solver) => protocol::serve_with(&mut transport, solver),
            Peer::Fixed(solver) => protocol::serve_with(&mut transport, solver),
        }
    });
    match served {
        Err(ProtocolError::Malformed(m)) if m == LEFT => {
            eprintln!("protocol-test-structure: {LEFT}");
            ExitCode::SUCCESS
        }
        Ok(summary) => {
            eprintln!("served {} steps", summary.steps);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
