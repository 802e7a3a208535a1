//! The iceoryx2 transport (shared memory between the fluid and the structure process).
//!
//! Per run: one iceoryx2 domain (its own `global.prefix`, optionally its own root folder) set
//! on a per-node [`Config`], and four services under a base name (see
//! [`crate::wire::ServiceNames`]): two request-response services (handshake `[u8]`, step
//! `[f64]`, lean 1:1 QoS, `PowerOfTwo` growth) and two event services for the wake-ups.
//!
//! Waits are sliced ([`IpcConfig::slice`]): after every slice the waiter re-checks
//! `has_response()` / `has_requests()` (a wake-up can be missed) and the peer's node state, so
//! a killed peer is reported within about one slice, naming it; nothing of that (no node
//! listing, no file system access) happens per message. A peer that is alive but does not
//! answer hits [`IpcConfig::step_timeout`], and the session then stays failed: later
//! exchanges (the shutdown too) fail at once with the same error. Dropping a transport removes what it created;
//! after a peer crash the survivor removes the dead node's resources; the last node of the
//! domain also removes the domain's global management segment (see `docs/PROTOCOL.md`,
//! "Clean-up").

use std::cell::Cell;
use std::path::{Path as StdPath, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::node::NodeView;
use iceoryx2::port::client::Client as IoxClient;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server as IoxServer;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};

use crate::error::ProtocolError;
use crate::transport::{ClientTransport, ReplyHandler, RequestHandler, Responder, ServerTransport};
use crate::wire::{
    self, HandshakeHeader, ServiceNames, StepFlags, StepReplyHeader, StepRequestHeader,
};

type StepService =
    request_response::PortFactory<ipc::Service, [f64], StepRequestHeader, [f64], StepReplyHeader>;
type HandshakeService =
    request_response::PortFactory<ipc::Service, [u8], HandshakeHeader, [u8], HandshakeHeader>;
type StepClient = IoxClient<ipc::Service, [f64], StepRequestHeader, [f64], StepReplyHeader>;
type StepServer = IoxServer<ipc::Service, [f64], StepRequestHeader, [f64], StepReplyHeader>;
type HandshakeClient = IoxClient<ipc::Service, [u8], HandshakeHeader, [u8], HandshakeHeader>;
type HandshakeServer = IoxServer<ipc::Service, [u8], HandshakeHeader, [u8], HandshakeHeader>;

/// Default [`IpcConfig::spin`], in microseconds (off).
pub const DEFAULT_SPIN_US: u64 = 0;

/// The settings of one run's iceoryx2 transport; both processes must use the same `prefix`,
/// `root_path` and `service_base`.
#[derive(Clone, Debug)]
pub struct IpcConfig {
    /// iceoryx2 domain: `global.prefix` of every file the run creates (letters, digits, `_`,
    /// `-`, `.`; unique per run).
    pub prefix: String,
    /// iceoryx2 root folder; `None` keeps iceoryx2's default (`/tmp/iceoryx2/`).
    pub root_path: Option<PathBuf>,
    /// Base of the four service names (`<base>/step`, ...).
    pub service_base: String,
    /// Name of this process's node (how the peer's errors name us); `None`: "bubblefsi-fluid"
    /// for a client, "bubblefsi-structure" for a server.
    pub node_name: Option<String>,
    /// Length of one wait slice (20-100 ms): wake-ups, replies and the peer's liveness are
    /// re-checked after every slice.
    pub slice: Duration,
    /// How long a wait polls for the message before it blocks on the wake-up event (zero,
    /// the default: block at once). Adaptive (a spin that found nothing makes the next waits
    /// skip it, with exponential back-off) and bounded (at most 1 ms), so it never starves the
    /// peer or the solver for long. Off by default because it did not measurably help on the
    /// project's 2-core VM under load: at 10^4 values the round trip was the same with a 50 us
    /// spin on both sides, with a worse p99. On the same VM idle, where waking a halted vCPU
    /// costs tens of microseconds, a 50 us spin on both sides cut it from 151 us to 42 us at
    /// 10^4 values and from 70 us to 3 us at 100 (`BENCHMARKS.md`, "Coupling protocol").
    pub spin: Duration,
    /// Fluid side: how long a step may take before an alive structure counts as hung.
    pub step_timeout: Duration,
    /// Both sides: how long to wait for the peer to appear and the handshake to complete.
    pub connect_timeout: Duration,
    /// Structure side: how long the fluid may stay silent between requests (`None`: forever,
    /// as long as the fluid's process is alive).
    pub idle_timeout: Option<Duration>,
    /// Initial slice capacity in f64 values (requests and replies grow beyond it by powers of
    /// two); set it to the expected size to avoid reallocation at the first step.
    pub initial_max_values: usize,
    /// Install iceoryx2's SIGINT/SIGTERM handlers (`false`: `SignalHandlingMode::Disabled`,
    /// for programs that own their signals).
    pub iceoryx_signal_handlers: bool,
    /// When this transport's node is the last one of the domain on drop, remove the domain's
    /// global management segment (safe only with one domain per run, the design here).
    pub remove_domain_on_exit: bool,
    /// Fluid side: the flag a SIGINT / SIGTERM handler sets. Once it is set, every wait
    /// (the structure's appearance, the handshake, a step's reply, the shutdown's) goes on for
    /// at most [`INTERRUPT_GRACE`] and then fails with [`ProtocolError::Interrupted`], checked
    /// after every slice: a structure that answers is still heard (the step in progress ends,
    /// the shutdown reaches it), a hung or stopped one is not waited for. `None` (the
    /// default): waits end only by their timeouts.
    pub interrupt: Option<&'static AtomicBool>,
}

/// How long a wait goes on after [`IpcConfig::interrupt`] is set (and a shutdown's wait after
/// it starts): long enough for a structure that is alive to answer, short enough for a stop
/// within a second.
pub const INTERRUPT_GRACE: Duration = Duration::from_millis(250);

impl IpcConfig {
    /// Settings for one run: domain prefix `prefix`, service base `service_base`, default
    /// timeouts (slice 50 ms, step 600 s, connect 60 s, no idle timeout).
    pub fn new(prefix: impl Into<String>, service_base: impl Into<String>) -> Self {
        Self {
            prefix: prefix.into(),
            root_path: None,
            service_base: service_base.into(),
            node_name: None,
            slice: Duration::from_millis(50),
            spin: Duration::from_micros(DEFAULT_SPIN_US),
            step_timeout: Duration::from_secs(600),
            connect_timeout: Duration::from_secs(60),
            idle_timeout: None,
            initial_max_values: 4096,
            iceoryx_signal_handlers: false,
            remove_domain_on_exit: true,
            interrupt: None,
        }
    }

    /// The service names of this run.
    pub fn service_names(&self) -> ServiceNames {
        ServiceNames::new(&self.service_base)
    }

    /// The iceoryx2 root folder in use.
    pub fn root(&self) -> PathBuf {
        self.root_path
            .clone()
            .unwrap_or_else(|| PathBuf::from("/tmp/iceoryx2/"))
    }

    /// The per-node iceoryx2 config (defaults, no config file, this run's prefix and root).
    pub fn iceoryx_config(&self) -> Result<Config, ProtocolError> {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes()).map_err(|e| {
            ProtocolError::ipc(format!("use '{}' as a domain prefix", self.prefix), e)
        })?;
        if let Some(root) = &self.root_path {
            let mut s = root.to_string_lossy().into_owned();
            if !s.ends_with('/') {
                s.push('/');
            }
            let p = Path::new(s.as_bytes())
                .map_err(|e| ProtocolError::ipc(format!("use '{s}' as the root folder"), e))?;
            cfg.global.set_root_path(&p);
        }
        Ok(cfg)
    }

    fn check(&self) -> Result<(), ProtocolError> {
        if !(Duration::from_millis(1)..=Duration::from_secs(1)).contains(&self.slice) {
            return Err(ProtocolError::Malformed(format!(
                "wait slice {:?} outside 1 ms .. 1 s",
                self.slice
            )));
        }
        if self.spin > Duration::from_millis(1) {
            return Err(ProtocolError::Malformed(format!(
                "spin {:?} before blocking beyond 1 ms",
                self.spin
            )));
        }
        Ok(())
    }
}

/// Files of the run still present: `/dev/shm` entries and entries anywhere under the root
/// folder whose name starts with the run's prefix. Empty after a clean run (see
/// `docs/PROTOCOL.md`, "Clean-up").
pub fn leftovers(config: &IpcConfig) -> Vec<PathBuf> {
    let mut found = Vec::new();
    scan(StdPath::new("/dev/shm"), &config.prefix, false, &mut found);
    scan(&config.root(), &config.prefix, true, &mut found);
    found.sort();
    found
}

/// Removes what crashed processes left of a run: the resources of every dead node of the
/// run's domain, and, when no live node remains, the domain's global management segment
/// (and a per-run root folder's empty layout). For a driver after both processes of a run
/// died (a single crash is cleaned up by the survivor). Returns the number of dead nodes
/// cleaned.
pub fn clean_domain(config: &IpcConfig) -> Result<usize, ProtocolError> {
    let base = Base {
        cfg: config.clone(),
        iox: config.iceoryx_config()?,
        peer: None,
        role_of_peer: "none",
        spin_state: Cell::default(),
        interrupted_at: Cell::new(None),
    };
    let mut dead = 0usize;
    Node::<ipc::Service>::list(&base.iox, |state| {
        if let NodeState::Dead(view) = state {
            if view
                .blocking_remove_stale_resources(Duration::from_millis(500))
                .is_ok()
            {
                dead += 1;
            }
        }
        CallbackProgression::Continue
    })
    .map_err(|e| ProtocolError::ipc("list the nodes of the domain", e))?;
    let mut forced = base.cfg.clone();
    forced.remove_domain_on_exit = true;
    Base {
        cfg: forced,
        ..base
    }
    .remove_domain(Duration::ZERO);
    Ok(dead)
}

fn scan(dir: &StdPath, prefix: &str, recurse: bool, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name();
        if name.to_string_lossy().starts_with(prefix) {
            found.push(path.clone());
        }
        if recurse && e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            scan(&path, prefix, true, found);
        }
    }
}

fn service_name(name: &str) -> Result<ServiceName, ProtocolError> {
    ServiceName::new(name)
        .map_err(|e| ProtocolError::ipc(format!("use '{name}' as a service name"), e))
}

fn create_node(
    cfg: &IpcConfig,
    iox: &Config,
    default_name: &str,
) -> Result<Node<ipc::Service>, ProtocolError> {
    let name = cfg.node_name.as_deref().unwrap_or(default_name);
    let node_name = NodeName::new(name)
        .map_err(|e| ProtocolError::ipc(format!("use '{name}' as a node name"), e))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(iox)
        .signal_handling_mode(if cfg.iceoryx_signal_handlers {
            SignalHandlingMode::HandleTerminationRequests
        } else {
            SignalHandlingMode::Disabled
        })
        .create::<ipc::Service>()
        .map_err(|e| {
            ProtocolError::ipc(
                format!("create node '{name}' in domain '{}'", cfg.prefix),
                e,
            )
        })
}

/// The quality of service of both request-response services: one client (the fluid), one
/// server (the structure), one request in flight, one reply buffered; then opened or created.
macro_rules! one_client_one_server {
    ($builder:expr) => {
        $builder
            .max_servers(1)
            .max_clients(1)
            .max_nodes(2)
            .max_active_requests_per_client(1)
            .max_response_buffer_size(1)
            .max_loaned_requests(1)
            .max_borrowed_responses_per_pending_response(1)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true)
            .enable_fire_and_forget_requests(false)
            .open_or_create()
    };
}

fn open_step_service(node: &Node<ipc::Service>, name: &str) -> Result<StepService, ProtocolError> {
    one_client_one_server!(node
        .service_builder(&service_name(name)?)
        .request_response::<[f64], [f64]>()
        .request_user_header::<StepRequestHeader>()
        .response_user_header::<StepReplyHeader>())
    .map_err(|e| ProtocolError::ipc(format!("open or create service '{name}'"), e))
}

fn open_handshake_service(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<HandshakeService, ProtocolError> {
    one_client_one_server!(node
        .service_builder(&service_name(name)?)
        .request_response::<[u8], [u8]>()
        .request_user_header::<HandshakeHeader>()
        .response_user_header::<HandshakeHeader>())
    .map_err(|e| ProtocolError::ipc(format!("open or create service '{name}'"), e))
}

fn open_event_service(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<event::PortFactory<ipc::Service>, ProtocolError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(1)
        .max_listeners(1)
        .max_nodes(2)
        .event_id_max_value(wire::EVENT_ID_MAX)
        .notifier_dead_event(EventId::new(wire::EVENT_NOTIFIER_DEAD))
        .open_or_create()
        .map_err(|e| ProtocolError::ipc(format!("open or create event service '{name}'"), e))
}

/// A peer node: its id and how errors name it.
#[derive(Clone, Debug)]
struct Peer {
    id: iceoryx2::identifiers::UniqueNodeId,
    description: String,
}

fn describe(role: &str, id: iceoryx2::identifiers::UniqueNodeId, iox: &Config) -> String {
    let details = match Node::<ipc::Service>::state_of(iox, id) {
        Ok(Some(NodeState::Alive(v))) => v.details().clone(),
        Ok(Some(NodeState::Dead(v))) => v.details().clone(),
        _ => None,
    };
    match details {
        Some(d) => format!(
            "{role} node '{}' (pid {}, executable {})",
            d.name().as_str(),
            d.process_id().value(),
            d.executable()
        ),
        None => format!("{role} node {id:?}"),
    }
}

/// What a sliced wait ended with.
enum Waited<R> {
    Got(R),
    TimedOut,
    /// [`IpcConfig::interrupt`] was set and its grace passed.
    Interrupted,
}

/// The state both transport ends share: node, config, peer, wait loop, clean-up on drop.
struct Base {
    cfg: IpcConfig,
    iox: Config,
    peer: Option<Peer>,
    role_of_peer: &'static str,
    spin_state: Cell<SpinState>,
    /// When this end first saw [`IpcConfig::interrupt`] set.
    interrupted_at: Cell<Option<Instant>>,
}

/// Most waits skipped without a spin after spins that found nothing.
const SPIN_BACKOFF_MAX: u32 = 64;

/// The adaptive spin's memory (see [`Base::spin`]).
#[derive(Clone, Copy, Debug, Default)]
struct SpinState {
    /// Spins in a row that found nothing (capped).
    failures: u32,
    /// Waits left to block at once.
    skip: u32,
}

/// The shortest wait handed to iceoryx2. Its unix-datagram waiter sets the wait as the socket's
/// `SO_RCVTIMEO` in whole microseconds, and a zero timeout there means "never time out"
/// (socket(7)): a slice of under a microsecond, which the remainder of a deadline can be, would
/// block for ever. A millisecond is well above that and well below any timeout of ours.
const MIN_SLICE: Duration = Duration::from_millis(1);

/// The next blocking wait: a slice of at most `slice`, ending at `deadline` if that comes first,
/// and never shorter than [`MIN_SLICE`] (so a deadline already reached overshoots by at most
/// that, instead of a wait that never ends).
fn wait_slice(deadline: Option<Instant>, now: Instant, slice: Duration) -> Duration {
    match deadline {
        Some(d) => d.saturating_duration_since(now).min(slice),
        None => slice,
    }
    .max(MIN_SLICE)
}

impl Base {
    fn peer_name(&self) -> String {
        match &self.peer {
            Some(p) => p.description.clone(),
            None => format!("{} (not connected)", self.role_of_peer),
        }
    }

    /// Checks that the peer's node is alive and still has its port on the step service.
    fn check_peer(
        &self,
        node: &Node<ipc::Service>,
        peer_ports: usize,
        during: &str,
    ) -> Result<(), ProtocolError> {
        let Some(peer) = &self.peer else {
            return Ok(());
        };
        match Node::<ipc::Service>::state_of(&self.iox, peer.id) {
            Ok(Some(NodeState::Dead(_))) => {
                // Blocking: another thread of this process may be cleaning up at the same time.
                let state = node.blocking_cleanup_dead_nodes(Duration::from_millis(500));
                tracing::warn!(
                    "{} died; cleaned up {} dead node(s) ({} failed)",
                    peer.description,
                    state.cleanups,
                    state.failed_cleanups
                );
                Err(ProtocolError::PeerDied {
                    peer: peer.description.clone(),
                    during: during.to_string(),
                })
            }
            Ok(None) => Err(ProtocolError::PeerGone {
                peer: peer.description.clone(),
                during: during.to_string(),
            }),
            Ok(Some(_)) if peer_ports == 0 => Err(ProtocolError::PeerGone {
                peer: peer.description.clone(),
                during: format!("{during} (its port closed)"),
            }),
            Ok(Some(_)) => Ok(()),
            Err(e) => Err(ProtocolError::ipc("list the nodes of the domain", e)),
        }
    }

    /// Waits in slices on `listener` until `poll` yields, checking the peer after every
    /// slice and giving up at `deadline`, or at the interrupt's cut ([`Base::interrupt_cut`]
    /// with `not_before`).
    #[allow(clippy::too_many_arguments)]
    fn wait<R>(
        &self,
        node: &Node<ipc::Service>,
        listener: &Listener<ipc::Service>,
        deadline: Option<Instant>,
        not_before: Option<Instant>,
        during: &str,
        peer_ports: &dyn Fn() -> usize,
        poll: &mut dyn FnMut() -> Result<Option<R>, ProtocolError>,
    ) -> Result<Waited<R>, ProtocolError> {
        if let Some(r) = poll()? {
            return Ok(Waited::Got(r));
        }
        if let Some(r) = self.spin(poll)? {
            return Ok(Waited::Got(r));
        }
        // Drop wake-ups of messages already taken while polling, so that the first blocking
        // wait does not return at once for nothing; then poll again (the drained wake-up may
        // have been this message's).
        listener
            .try_wait(|_| {})
            .map_err(|e| ProtocolError::ipc("drain the wake-up events", e))?;
        let mut last_check = Instant::now();
        loop {
            if let Some(r) = poll()? {
                return Ok(Waited::Got(r));
            }
            let cut = self.interrupt_cut(not_before);
            let end = match (deadline, cut) {
                (Some(d), Some(c)) => Some(d.min(c)),
                (d, c) => d.or(c),
            };
            let slice = wait_slice(end, Instant::now(), self.cfg.slice);
            match listener.timed_wait(|_| {}, slice) {
                // a signal (the one that sets the interrupt flag, say) ended the wait early:
                // the flag is looked at below, the wait goes on otherwise
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => return Err(ProtocolError::ipc("wait for a wake-up event", e)),
            }
            let now = Instant::now();
            if now.duration_since(last_check) >= self.cfg.slice {
                // A reply may have arrived with its wake-up lost: poll before judging.
                if let Some(r) = poll()? {
                    return Ok(Waited::Got(r));
                }
                self.check_peer(node, peer_ports(), during)?;
                last_check = now;
            }
            if deadline.is_some_and(|d| now >= d) {
                if let Some(r) = poll()? {
                    return Ok(Waited::Got(r));
                }
                return Ok(Waited::TimedOut);
            }
            if cut.is_some_and(|c| now >= c) {
                if let Some(r) = poll()? {
                    return Ok(Waited::Got(r));
                }
                return Ok(Waited::Interrupted);
            }
        }
    }

    /// Polls for up to [`IpcConfig::spin`] before a wait blocks (see there). Adaptive: after
    /// a spin that found nothing the next ones are skipped (1, 2, 4, ... up to
    /// [`SPIN_BACKOFF_MAX`] waits), so a peer that answers slowly (a real structure solve, a
    /// fluid step between requests) or that shares this core costs one spin now and then,
    /// not one per message.
    fn spin<R>(
        &self,
        poll: &mut dyn FnMut() -> Result<Option<R>, ProtocolError>,
    ) -> Result<Option<R>, ProtocolError> {
        if self.cfg.spin.is_zero() {
            return Ok(None);
        }
        let mut st = self.spin_state.get();
        if st.skip > 0 {
            st.skip -= 1;
            self.spin_state.set(st);
            return Ok(None);
        }
        let start = Instant::now();
        let found = loop {
            // A pause between polls: the queue's cache lines stay with the writer meanwhile.
            // (Yielding instead was measured worse: tails of milliseconds under load.)
            for _ in 0..32 {
                std::hint::spin_loop();
            }
            if let Some(r) = poll()? {
                break Some(r);
            }
            if start.elapsed() >= self.cfg.spin {
                break None;
            }
        };
        if found.is_some() {
            st.failures = 0;
        } else {
            st.failures = (st.failures + 1).min(16);
            st.skip = (1u32 << (st.failures - 1)).min(SPIN_BACKOFF_MAX);
        }
        self.spin_state.set(st);
        Ok(found)
    }

    /// Polls `ready` every few milliseconds until it holds or `timeout` passes (or, with
    /// `interrupt` set, at once).
    fn wait_for(
        timeout: Duration,
        interrupt: Option<&AtomicBool>,
        what: &str,
        ready: &mut dyn FnMut() -> bool,
    ) -> Result<(), ProtocolError> {
        let start = Instant::now();
        while !ready() {
            if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                return Err(ProtocolError::Interrupted {
                    during: format!(" while waiting: {what}"),
                });
            }
            if start.elapsed() > timeout {
                return Err(ProtocolError::ConnectTimeout {
                    what: what.to_string(),
                    timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    }

    /// When a wait must end because of [`IpcConfig::interrupt`]: [`INTERRUPT_GRACE`] after
    /// the flag was first seen set, or after `not_before` (a shutdown's start) if later.
    fn interrupt_cut(&self, not_before: Option<Instant>) -> Option<Instant> {
        let at = match self.interrupted_at.get() {
            Some(t) => t,
            None => {
                if !self.cfg.interrupt?.load(Ordering::Relaxed) {
                    return None;
                }
                let now = Instant::now();
                self.interrupted_at.set(Some(now));
                now
            }
        };
        Some(not_before.map_or(at, |t| t.max(at)) + INTERRUPT_GRACE)
    }

    /// After this end's node is gone: if no node of the domain is left (waiting up to
    /// `grace` for the peer to finish), remove the domain's global management segment.
    fn remove_domain(&self, grace: Duration) {
        if !self.cfg.remove_domain_on_exit {
            return;
        }
        let start = Instant::now();
        loop {
            let mut others = 0usize;
            let listed = Node::<ipc::Service>::list(&self.iox, |state| {
                match state {
                    NodeState::Dead(view) => {
                        let _ = view.blocking_remove_stale_resources(Duration::from_millis(500));
                    }
                    _ => others += 1,
                }
                CallbackProgression::Continue
            });
            if listed.is_err() {
                return;
            }
            if others == 0 {
                // SAFETY: no node of this run's domain exists any more; the domain is private
                // to the run (unique prefix), so no process uses its management segment.
                let _ = unsafe {
                    iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&self.iox)
                };
                // A root folder of the run's own: remove its (now empty) layout too.
                // `remove_dir` removes empty directories only.
                if let Some(root) = &self.cfg.root_path {
                    for sub in ["nodes", "services"] {
                        let _ = std::fs::remove_dir(root.join(sub));
                    }
                    let _ = std::fs::remove_dir(root);
                }
                return;
            }
            if start.elapsed() >= grace {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

mod client;
mod server;
pub use client::IpcClientTransport;
pub use server::IpcServerTransport;

#[cfg(test)]
mod tests {
    use super::*;

    /// A deadline reached, or less than a microsecond away, must not become a zero wait
    /// (iceoryx2 would block for ever): the slice is at least `MIN_SLICE`, and otherwise the
    /// time left or the configured slice, whichever is shorter.
    #[test]
    fn a_wait_slice_is_never_shorter_than_a_millisecond() {
        let now = Instant::now();
        let slice = Duration::from_millis(20);
        for left in [
            Duration::ZERO,
            Duration::from_nanos(1),
            Duration::from_nanos(999),
        ] {
            assert_eq!(wait_slice(Some(now + left), now, slice), MIN_SLICE);
        }
        // a deadline in the past
        assert_eq!(wait_slice(Some(now), now + slice, slice), MIN_SLICE);
        assert_eq!(
            wait_slice(Some(now + Duration::from_millis(5)), now, slice),
            Duration::from_millis(5)
        );
        assert_eq!(
            wait_slice(Some(now + Duration::from_secs(5)), now, slice),
            slice
        );
        assert_eq!(wait_slice(None, now, slice), slice);
    }
}
