#!/usr/bin/env python3
"""A bubblefsi structure process in Python: a rigid axisymmetric body on a spring and damper.

Written from ``docs/PROTOCOL.md`` (protocol version 1) to show that a structure can be served
from another language: iceoryx2 0.10.0 Python bindings (PyPI ``iceoryx2==0.10.0``) and numpy,
no Rust code. ``protocol/tests/unit/python_peer.rs`` drives it with the Rust fluid client and checks
every reply against the same model integrated in Rust.

Usage::

    mass_spring_structure.py --prefix P --service S [--root PATH] [--node-name NAME]
        [--nodes N] [--radius R] [--mesh FILE] [--mass M] [--stiffness K] [--damping C]
        [--u0 U] [--v0 V] [--initial-force F] [--no-accelerations] [--output FILE]
        [--fail-at-step K] [--bad-reply nan:K|short:K] [--log-requests FILE]
        [--slice-ms MS] [--idle-timeout-s S] [--connect-timeout-s S]

``--output FILE`` gets one line per committed (CONVERGED) step; ``--log-requests FILE`` one
line per step request, ``step iteration flags`` (the flags as a number, section 4), so that
a test can see what the fluid sent, e.g. ``SHUTDOWN`` (8) without ``CONVERGED`` (4) after a
failure. ``--fail-at-step`` and ``--bad-reply`` are for tests of the fluid: an error reply, or a
broken OK reply at iteration 0 of step K (``nan``: a NaN velocity, ``short``: one value
short).

Exit status: 0 after a shutdown request, 1 with the error on stderr otherwise, 2 for bad
arguments.

The model
---------
The wetted surface is axisymmetric: a meridian of nodes ``(r_i, z_i)``, i = 0 .. N-1, from the
top axis point down, joined by the segments (i, i+1). By default it is the half circle of
radius R, ``r_i = R sin(pi i / (N-1))``, ``z_i = R cos(pi i / (N-1))`` (with r_0 = r_{N-1} = 0
exactly), a closed body immersed in the liquid (the liquid is on the left of the meridian's
direction in the (r, z) plane, so the normal into the liquid is ``n = (-dz, dr) / L`` on a
segment of extent (dr, dz) and length L). ``--mesh FILE`` reads the meridian instead, one
"r z" pair per line, in that order.

The body is rigid and moves along the axis only: every wetted node has the displacement
(0, u), the velocity (0, v) and the acceleration (0, a) (radial components exactly 0). One
degree of freedom::

    m a + c v + k u = F(t)

F is the axial force of the loads of the request, interpolated linearly between the nodes on
each segment and integrated exactly over the surface of revolution (dA = 2 pi r ds). On a
segment from node a to node b (dr = r_b - r_a, dz = z_b - z_a, L = sqrt(dr^2 + dz^2)),
with S(f) = 2 f_a r_a + f_a r_b + f_b r_a + 2 f_b r_b:

    pressure p (positive in compression, force -p n per unit area):
        F = -(2 pi) * sum_segments( dr * S(p) ) / 6
    traction (t_r, t_z) per node, force per unit area:
        F =  (2 pi) * sum_segments( L * S(t_z) ) / 6

The sums run over the segments in order (a sequential sum, no reordering), so that another
implementation that sums in the same order gets the same bits.

Time integration: Newmark, average acceleration (beta = 1/4, gamma = 1/2, unconditionally
stable, no numerical damping). The loads of a request are taken as F_{n+1}, the force at the
end of the step (time + dt). From the state (u_n, v_n, a_n)::

    k_eff   = k + (4 / dt^2) m + (2 / dt) c
    f_eff   = F_{n+1} + m ((4 / dt^2) u_n + (4 / dt) v_n + a_n) + c ((2 / dt) u_n + v_n)
    u_{n+1} = f_eff / k_eff
    a_{n+1} = (4 / dt^2) (u_{n+1} - u_n) - (4 / dt) v_n - a_n
    v_{n+1} = v_n + (dt / 2) (a_n + a_{n+1})

The initial state is u_0 = ``--u0``, v_0 = ``--v0``, a_0 = (F_0 - c v_0 - k u_0) / m with
F_0 = ``--initial-force`` (default 0: the body starts in equilibrium under no load).

The protocol side
-----------------
Handshake (bincode ``standard`` encoding written by hand below), capabilities
``accelerations`` (unless ``--no-accelerations``), ``checkpoint`` and ``tractions``; step
requests validated as ``docs/PROTOCOL.md`` section 4 lists, with CONVERGED, SHUTDOWN,
RESTORE_CHECKPOINT, WRITE_CHECKPOINT applied in that order (the checkpoint saves (u, v, a)),
and INITIAL_LOADS (flag 16: a_0 = (F(t_0) - c v_0 - k u_0) / m from the loads of the request,
no advance, the reply holds (u_0, v_0, a_0));
an error reply (status 1) for an invalid request or a failed solve, and the session goes on;
a shutdown acknowledgement (status 2) ends it. Waits are sliced (``--slice-ms``, default 20)
with a liveness check of the fluid's node after every slice. After the last reply of a session
(the shutdown acknowledgement, or the one after refusing the fluid's version) the server port
is kept until the fluid has taken the reply (PROTOCOL.md section 5, "The last reply"): a
response the fluid has not mapped yet is lost when the server port goes first.
"""

import argparse
import ctypes
import glob
import math
import os
import struct
import sys
import time

import numpy as np

import iceoryx2 as iox2

PROTOCOL_VERSION = 1
MAGIC = 0x49534642  # b"BFSI" read as a little-endian u32

STATUS_OK = 0
STATUS_ERROR = 1
STATUS_SHUTDOWN_ACK = 2

FIELD_DISPLACEMENTS = 1
FIELD_VELOCITIES = 2
FIELD_ACCELERATIONS = 4

WRITE_CHECKPOINT = 1
RESTORE_CHECKPOINT = 2
CONVERGED = 4
SHUTDOWN = 8
# INITIAL_LOADS (PROTOCOL.md section 4, "Message order: the initial loads"): alone, as step 0
# iteration 0, before the first advance, at most once (again only after a failure); the loads
# act at `time` on the initial state, nothing advances, and the reply holds the current
# kinematics. ADDED_MASS (32) is not implemented here: this structure does not declare
# "added-mass", and a request with that bit is refused as an unknown flag.
INITIAL_LOADS = 16
ALL_FLAGS = 31

LOAD_PRESSURE = 0
LOAD_TRACTION = 1

EVENT_REQUEST_SENT = 1
EVENT_RESPONSE_SENT = 2
EVENT_NOTIFIER_DEAD = 3
EVENT_ID_MAX = 15

GEOMETRY_AXISYMMETRIC = 0
DIMENSION = 2


# --- section 2: the headers ------------------------------------------------------------------


class HandshakeHeader(ctypes.Structure):
    """16 bytes: magic, protocol_version, len (payload bytes)."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("protocol_version", ctypes.c_uint32),
        ("len", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "bubblefsi::HandshakeHeader"


class StepRequestHeader(ctypes.Structure):
    """56 bytes, fluid to structure."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("protocol_version", ctypes.c_uint32),
        ("step", ctypes.c_uint64),
        ("time", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("iteration", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("load_kind", ctypes.c_uint32),
        ("components", ctypes.c_uint32),
        ("len", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "bubblefsi::StepRequestHeader"


class StepReplyHeader(ctypes.Structure):
    """48 bytes, structure to fluid."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("status", ctypes.c_uint32),
        ("step", ctypes.c_uint64),
        ("iteration", ctypes.c_uint32),
        ("fields", ctypes.c_uint32),
        ("components", ctypes.c_uint32),
        ("protocol_version", ctypes.c_uint32),
        ("len", ctypes.c_uint64),
        ("message_len", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "bubblefsi::StepReplyHeader"


assert ctypes.sizeof(HandshakeHeader) == 16 and ctypes.alignment(HandshakeHeader) == 8
assert ctypes.sizeof(StepRequestHeader) == 56 and ctypes.alignment(StepRequestHeader) == 8
assert ctypes.sizeof(StepReplyHeader) == 48 and ctypes.alignment(StepReplyHeader) == 8


def copy_header(cls, address: int):
    """Copies a header out of shared memory (the chunk is reused after the release)."""
    h = cls()
    ctypes.memmove(ctypes.addressof(h), address, ctypes.sizeof(cls))
    return h


# --- section 3: the bincode 2 `standard` encoding of the handshake ---------------------------


def varint(v: int) -> bytes:
    """bincode 2 varint of an unsigned integer."""
    if v < 0:
        raise ValueError("varints here are unsigned")
    if v < 251:
        return bytes([v])
    if v < 1 << 16:
        return b"\xfb" + struct.pack("<H", v)
    if v < 1 << 32:
        return b"\xfc" + struct.pack("<I", v)
    if v < 1 << 64:
        return b"\xfd" + struct.pack("<Q", v)
    raise ValueError("u128 varints are not used by the protocol")


def encode_handshake(
    capabilities, geometry, symmetry_planes, coordinates, segments, triangles, quads, structure_node
) -> bytes:
    """The `Handshake` of PROTOCOL.md section 3, field by field."""
    out = bytearray(varint(PROTOCOL_VERSION))
    out += varint(len(capabilities))
    for c in capabilities:
        b = c.encode("utf-8")
        out += varint(len(b)) + b
    out += varint(geometry)
    out += varint(len(symmetry_planes))
    for p in symmetry_planes:
        out += varint(p)
    out += varint(len(coordinates))
    for x in coordinates:
        out += struct.pack("<d", x)
    for elements in (segments, triangles, quads):
        out += varint(len(elements))
        for j in elements:
            out += varint(j)
    out += varint(len(structure_node))
    for j in structure_node:
        out += varint(j)
    return bytes(out)


def _golden_check():
    """The example of PROTOCOL.md (`codec::tests::golden_bytes`), checked at start-up."""
    want = bytes([1, 1, 10]) + b"added-mass" + bytes([0, 1, 2, 4])
    want += struct.pack("<4d", 0.0, 1.0, 0.5, -0.25) + bytes([2, 0, 1, 0, 0, 2, 3, 0xFB, 0x2C, 0x01])
    got = encode_handshake(["added-mass"], 0, [2], [0.0, 1.0, 0.5, -0.25], [0, 1], [], [], [3, 300])
    assert got == want, "the handshake encoder does not reproduce the golden bytes"


# --- the model ---------------------------------------------------------------------------------


class SolveError(Exception):
    """A failed advance; its text goes to the fluid in an error reply."""


class RigidAxialBody:
    """Rigid body on a spring and damper along the axis, Newmark average acceleration."""

    def __init__(self, r, z, mass, stiffness, damping, u0, v0, initial_force, gravity=0.0):
        self.r = np.asarray(r, dtype=np.float64)
        self.z = np.asarray(z, dtype=np.float64)
        self.n = len(self.r)
        self.m, self.k, self.c = float(mass), float(stiffness), float(damping)
        # weight along -z: the body's own, in addition to the liquid's pressure
        self.weight = self.m * float(gravity)
        if not (self.m > 0 and self.k >= 0 and self.c >= 0):
            raise ValueError("mass > 0, stiffness >= 0 and damping >= 0 are required")
        self.u, self.v = float(u0), float(v0)
        self.a = (float(initial_force) - self.c * self.v - self.k * self.u) / self.m
        self.saved = None
        # Per-segment geometry (segments (i, i+1)).
        self.ra, self.rb = self.r[:-1], self.r[1:]
        self.dr = self.rb - self.ra
        dz = self.z[1:] - self.z[:-1]
        self.length = np.sqrt(self.dr * self.dr + dz * dz)

    @staticmethod
    def _sum(values) -> float:
        s = 0.0
        for x in values.tolist():  # sequential, in segment order
            s += x
        return s

    def _s(self, f):
        fa, fb = f[:-1], f[1:]
        return 2.0 * fa * self.ra + fa * self.rb + fb * self.ra + 2.0 * fb * self.rb

    def force(self, load_kind: int, loads) -> float:
        if self.n < 2:
            return 0.0
        if load_kind == LOAD_PRESSURE:
            return -(2.0 * math.pi) * self._sum(self.dr * self._s(loads)) / 6.0
        tz = loads[1::2]
        return (2.0 * math.pi) * self._sum(self.length * self._s(tz)) / 6.0

    def advance(self, dt: float, f: float):
        f = f - self.weight
        m, k, c = self.m, self.k, self.c
        a0 = 4.0 / (dt * dt)
        a1 = 2.0 / dt
        a2 = 4.0 / dt
        k_eff = k + a0 * m + a1 * c
        f_eff = f + m * (a0 * self.u + a2 * self.v + self.a) + c * (a1 * self.u + self.v)
        u = f_eff / k_eff
        a = a0 * (u - self.u) - a2 * self.v - self.a
        v = self.v + (dt / 2.0) * (self.a + a)
        if not (math.isfinite(u) and math.isfinite(v) and math.isfinite(a)):
            raise SolveError(f"non-finite state (u = {u}, v = {v}, a = {a}) under F = {f} N")
        self.u, self.v, self.a = u, v, a

    def initial_loads(self, f: float):
        """Loads at the initial time: the consistent initial acceleration."""
        f = f - self.weight
        a = (f - self.c * self.v - self.k * self.u) / self.m
        if not math.isfinite(a):
            raise SolveError(f"non-finite initial acceleration under F = {f} N")
        self.a = a

    def checkpoint(self):
        self.saved = (self.u, self.v, self.a)

    def restore(self):
        self.u, self.v, self.a = self.saved


def half_circle(n: int, radius: float):
    r, z = [], []
    for i in range(n):
        t = math.pi * i / (n - 1) if n > 1 else 0.0
        r.append(0.0 if i in (0, n - 1) else radius * math.sin(t))
        z.append(radius * math.cos(t))
    return r, z


def read_mesh(path: str):
    r, z = [], []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.split("#")[0].strip()
            if line:
                a, b = line.split()
                r.append(float(a))
                z.append(float(b))
    return r, z


# --- section 1: iceoryx2 node, services and ports ----------------------------------------------


class PeerLost(Exception):
    """The fluid died or left."""


class Timeout(Exception):
    """A wait ran out of time."""


class Transport:
    """The structure's end: node, four services, two servers, listener and notifier."""

    def __init__(self, args, max_values: int):
        self.slice = iox2.Duration.from_millis(args.slice_ms)
        self.slice_s = args.slice_ms / 1000.0
        self.prefix = args.prefix
        self.root = args.root
        cfg = iox2.config.default()
        cfg.global_cfg.prefix = iox2.FileName.new(args.prefix)
        if args.root:
            root = args.root if args.root.endswith("/") else args.root + "/"
            cfg.global_cfg.root_path = iox2.Path.new(root)
        self.cfg = cfg
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(args.node_name))
            .config(cfg)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        base = args.service
        self.handshake_service = self._request_response(
            f"{base}/handshake", iox2.Slice[ctypes.c_uint8], HandshakeHeader, HandshakeHeader
        )
        self.step_service = self._request_response(
            f"{base}/step", iox2.Slice[ctypes.c_double], StepRequestHeader, StepReplyHeader
        )
        self.wake_structure = self._event(f"{base}/wake-structure")
        self.wake_fluid = self._event(f"{base}/wake-fluid")
        self.handshake_server = (
            self.handshake_service.server_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
            .create()
        )
        self.step_server = (
            self.step_service.server_builder()
            .initial_max_slice_len(max(1, max_values))
            .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
            .create()
        )
        self.listener = self.wake_structure.listener_builder().create()
        self.notifier = (
            self.wake_fluid.notifier_builder()
            .default_event_id(iox2.EventId.new(EVENT_RESPONSE_SENT))
            .create()
        )
        self.peer_id = None
        self.peer_name = "fluid (not connected)"

    def _request_response(self, name, payload, request_header, response_header):
        return (
            self.node.service_builder(iox2.ServiceName.new(name))
            .request_response(payload, payload)
            .request_header(request_header)
            .response_header(response_header)
            .max_servers(1)
            .max_clients(1)
            .max_nodes(2)
            .max_active_requests_per_client(1)
            .max_response_buffer_size(1)
            .max_loaned_requests(1)
            .max_borrowed_responses_per_pending_response(1)
            .enable_safe_overflow_for_requests(True)
            .enable_safe_overflow_for_responses(True)
            .enable_fire_and_forget_requests(False)
            .open_or_create()
        )

    def _event(self, name):
        return (
            self.node.service_builder(iox2.ServiceName.new(name))
            .event()
            .max_notifiers(1)
            .max_listeners(1)
            .max_nodes(2)
            .event_id_max_value(EVENT_ID_MAX)
            .notifier_dead_event(iox2.EventId.new(EVENT_NOTIFIER_DEAD))
            .disable_notifier_created_event()
            .disable_notifier_dropped_event()
            .open_or_create()
        )

    # --- section 5: sliced waits and liveness ---

    def _node_states(self):
        return iox2.Node.list(iox2.ServiceType.Ipc, self.cfg)

    def identify_peer(self, timeout_s: float):
        """Finds the fluid's node: the other node that opened the step service (the Python
        bindings have no `list_clients`, and the service admits two nodes)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.step_service.dynamic_config.number_of_clients >= 1:
                own = self.node.id.value
                for state in self.step_service.nodes:
                    view = state[0]
                    if view.id.value != own:
                        self.peer_id = view.id.value
                        details = view.details
                        if details is not None:
                            self.peer_name = (
                                f"fluid node '{details.name.as_str()}' (pid {details.process_id}, "
                                f"executable {details.executable.to_string()})"
                            )
                        else:
                            self.peer_name = f"fluid node {self.peer_id}"
                        return
            time.sleep(0.002)
        raise Timeout(f"the fluid opened no client on '{self.step_service.name.to_string()}'")

    def check_peer(self, during: str):
        if self.peer_id is None:
            return
        found = None
        for state in self._node_states():
            if state[0].id.value == self.peer_id:
                found = state
                break
        if found is None:
            raise PeerLost(f"{self.peer_name} left without a shutdown {during}")
        if isinstance(found, iox2.NodeState.Dead):
            self.node.try_cleanup_dead_nodes()
            raise PeerLost(f"{self.peer_name} died {during}")
        if self.step_service.dynamic_config.number_of_clients == 0:
            raise PeerLost(f"{self.peer_name} left without a shutdown {during} (its port closed)")

    def wait(self, poll, during: str, timeout_s=None):
        """Waits in slices on the listener until `poll()` returns something, re-polling and
        checking the fluid after every slice whatever the listener said."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            got = poll()
            if got is not None:
                return got
            self.listener.timed_wait(self.slice)
            got = poll()
            if got is not None:
                return got
            self.check_peer(during)
            if deadline is not None and time.monotonic() >= deadline:
                raise Timeout(f"nothing from {self.peer_name} {during} in {timeout_s} s")

    def wait_taken(self, active, max_s: float):
        """After the last reply of a session (a shutdown acknowledgement): keeps the server
        port until the fluid has taken the reply, i.e. dropped its pending response
        (``active.is_connected`` turns False), or left, or died, at most ``max_s``.

        Needed because a client maps a PowerOfTwo server's data segments lazily, on its first
        receive from one: a response from a segment the fluid has not mapped yet (the first
        reply on the step service, as after a version refusal) is lost when the server port
        goes first ("Lost chunk ..." in iceoryx2's log), and the fluid sees the structure leave
        without an answer. On a loaded machine the fluid may run only after we exit."""
        deadline = time.monotonic() + max_s
        next_check = time.monotonic() + self.slice_s
        while active.is_connected:
            now = time.monotonic()
            if now >= deadline:
                return
            if now >= next_check:
                try:
                    self.check_peer("after the last reply")
                except PeerLost:
                    return
                next_check = now + self.slice_s
            time.sleep(0.001)

    def wait_until(self, ready, what: str, timeout_s: float):
        deadline = time.monotonic() + timeout_s
        while not ready():
            if time.monotonic() > deadline:
                raise Timeout(what)
            time.sleep(0.002)

    # --- replies ---

    def reply(self, active, header, values):
        """Loans the reply with its final length, writes it, sends it and wakes the fluid."""
        n = len(values)
        header.len = n
        resp = active.loan_slice_uninit(n)
        ctypes.memmove(resp.user_header_ptr, ctypes.addressof(header), ctypes.sizeof(header))
        if n:
            dst = np.ctypeslib.as_array((ctypes.c_double * n).from_address(resp.payload_ptr))
            dst[:] = values
        resp.assume_init().send()
        self.notifier.notify()

    def close(self):
        """Drops the ports, the services and the node; the last node of the run's domain also
        removes the domain's global management segment (PROTOCOL.md section 6)."""
        for port in ("handshake_server", "step_server", "listener", "notifier"):
            p = getattr(self, port, None)
            if p is not None:
                p.delete()
                setattr(self, port, None)
        for name in ("handshake_service", "step_service", "wake_structure", "wake_fluid", "node"):
            setattr(self, name, None)
        import gc

        gc.collect()
        deadline = time.monotonic() + 0.1
        while True:
            states = self._node_states()
            if any(isinstance(s, iox2.NodeState.Dead) for s in states):
                for s in states:
                    if isinstance(s, iox2.NodeState.Dead):
                        s[0].try_remove_stale_resources()
                continue
            if not states:
                for path in glob.glob(f"/dev/shm/{glob.escape(self.prefix)}*.global_mgmt"):
                    try:
                        os.unlink(path)
                    except FileNotFoundError:
                        pass
                if self.root is not None:
                    # A root folder of the run's own: its layout, when empty.
                    for d in ("nodes", "services", ""):
                        try:
                            os.rmdir(os.path.join(self.root, d))
                        except OSError:
                            pass
                return
            if time.monotonic() > deadline:
                return
            time.sleep(0.005)


# --- section 4: the server -------------------------------------------------------------------


def pack_message(text: str):
    b = text.encode("utf-8")
    words = (len(b) + 7) // 8
    padded = b + bytes(8 * words - len(b))
    return len(b), np.frombuffer(padded, dtype="<f8").copy()


class StructureServer:
    def __init__(self, args, body: RigidAxialBody):
        self.args = args
        self.body = body
        self.n = body.n
        self.accelerations = not args.no_accelerations
        self.have_checkpoint = False
        self.last = None  # (step, iteration) of the last accepted request
        self.last_converged = None
        self.initial_loads_done = False
        self.last_result = None  # (step, time + dt, u, v, a) of the last advance
        self.steps_served = 0
        self.output = open(args.output, "w", encoding="utf-8") if args.output else None
        self.requests = open(args.log_requests, "w", encoding="utf-8") if args.log_requests else None
        self.bad_reply = None
        if args.bad_reply:
            kind, _, step = args.bad_reply.partition(":")
            self.bad_reply = (kind, int(step))
        if self.output:
            self.output.write("# step time_s u_m v_m_per_s a_m_per_s2\n")
        nfields = 3 if self.accelerations else 2
        self.t = Transport(args, max(self.n * nfields * DIMENSION, self.n * DIMENSION))

    def capabilities(self):
        caps = ["checkpoint", "tractions"]
        if self.accelerations:
            caps.insert(0, "accelerations")
        return caps

    def handshake_bytes(self) -> bytes:
        coords = []
        for ri, zi in zip(self.body.r.tolist(), self.body.z.tolist()):
            coords += [ri, zi]
        segments = []
        for i in range(self.n - 1):
            segments += [i, i + 1]
        return encode_handshake(
            self.capabilities(),
            GEOMETRY_AXISYMMETRIC,
            [],
            coords,
            segments,
            [],
            [],
            list(range(1, self.n + 1)),
        )

    # --- handshake ---

    def handshake(self):
        t = self.t
        timeout = self.args.connect_timeout_s

        def poll():
            return t.handshake_server.receive()

        active = t.wait(poll, "while waiting for the hello", timeout)
        hello = copy_header(HandshakeHeader, active.user_header_ptr)
        t.identify_peer(timeout)
        t.wait_until(
            lambda: t.wake_fluid.dynamic_config.number_of_listeners >= 1,
            "the fluid opened no listener on wake-fluid",
            timeout,
        )
        payload = self.handshake_bytes()
        resp = active.loan_slice_uninit(len(payload))
        header = HandshakeHeader(MAGIC, PROTOCOL_VERSION, len(payload))
        ctypes.memmove(resp.user_header_ptr, ctypes.addressof(header), ctypes.sizeof(header))
        ctypes.memmove(resp.payload_ptr, payload, len(payload))
        resp.assume_init().send()
        t.notifier.notify()
        active.delete()
        refusal = None
        if hello.magic != MAGIC:
            refusal = f"hello from {t.peer_name} has magic {hello.magic:#x}, not {MAGIC:#x}"
        elif hello.protocol_version != PROTOCOL_VERSION:
            refusal = (
                f"{t.peer_name} speaks protocol version {hello.protocol_version}, "
                f"this structure speaks version {PROTOCOL_VERSION}"
            )
        if refusal is not None:
            self.linger(2.0)
            raise RuntimeError(refusal)

    def linger(self, max_s: float):
        """After a refusal: answer the fluid's next request with status 2, or give up when it
        leaves or after `max_s`, so that the handshake is not taken away unread."""
        t = self.t
        try:
            active = t.wait(t.step_server.receive, "while lingering after a refusal", max_s)
        except (PeerLost, Timeout):
            return
        h = copy_header(StepRequestHeader, active.user_header_ptr)
        t.reply(active, self.reply_header(h, STATUS_SHUTDOWN_ACK), [])
        t.wait_taken(active, max_s)
        active.delete()

    # --- steps ---

    def reply_header(self, h, status):
        return StepReplyHeader(
            magic=MAGIC,
            status=status,
            step=h.step,
            iteration=h.iteration,
            fields=0,
            components=DIMENSION,
            protocol_version=PROTOCOL_VERSION,
            len=0,
            message_len=0,
        )

    def send_error(self, active, h, text):
        message_len, words = pack_message(text)
        rh = self.reply_header(h, STATUS_ERROR)
        rh.message_len = message_len
        self.t.reply(active, rh, words)

    def check_request(self, h, payload_len):
        """Returns None or the error text, in the order of the Rust `ServerCore`."""
        if h.magic != MAGIC:
            return f"bad magic {h.magic:#x}"
        if h.protocol_version != PROTOCOL_VERSION:
            return (
                f"request of protocol version {h.protocol_version}, "
                f"the structure speaks {PROTOCOL_VERSION}"
            )
        if h.flags & ~ALL_FLAGS:
            return f"unknown flag bits {h.flags & ~ALL_FLAGS:#x}"
        if h.len != payload_len:
            return f"header announces {h.len} values but the payload holds {payload_len}"
        if h.load_kind not in (LOAD_PRESSURE, LOAD_TRACTION):
            return f"unknown load kind {h.load_kind}"
        if h.flags & SHUTDOWN:
            return None
        kind = "Pressure" if h.load_kind == LOAD_PRESSURE else "Traction"
        c = 1 if h.load_kind == LOAD_PRESSURE else DIMENSION
        if h.components != c:
            return f"{kind} loads have {c} components per node here, the request says {h.components}"
        if payload_len != self.n * c:
            return (
                f"{payload_len} load values for {self.n} wetted nodes x {c} components "
                f"(expected {self.n * c})"
            )
        if not (h.dt > 0.0 and math.isfinite(h.dt)):
            return f"dt = {h.dt} is not a positive finite time"
        if h.flags & INITIAL_LOADS:
            if h.flags != INITIAL_LOADS:
                return f"initial-loads cannot be combined with other flags (flags {h.flags:#x})"
            if h.step != 0 or h.iteration != 0:
                return (
                    "initial-loads must be sent as step 0 iteration 0, "
                    f"not step {h.step} iteration {h.iteration}"
                )
            if self.last is not None:
                s, it = self.last
                return f"initial-loads after the first advance (step {s} iteration {it})"
            if self.initial_loads_done:
                return "initial-loads sent twice"
            return None
        if h.flags & RESTORE_CHECKPOINT and not self.have_checkpoint:
            return "restore-checkpoint requested but no checkpoint was written"
        if self.last is not None:
            s, it = self.last
            if not (h.step > s or (h.step == s and h.iteration > it)):
                return f"step {h.step} iteration {h.iteration} does not follow step {s} iteration {it}"
        return None

    def converged(self, step):
        """Commit the accepted result of `step`: one line of output."""
        if self.output and self.last_result is not None and self.last_result[0] == step:
            _, t1, u, v, a = self.last_result
            self.output.write(f"{step} {t1!r} {u!r} {v!r} {a!r}\n")
            self.output.flush()

    def handle(self, active):
        """One request, exactly one reply; returns True after a shutdown."""
        h = copy_header(StepRequestHeader, active.user_header_ptr)
        if self.requests:
            self.requests.write(f"{h.step} {h.iteration} {h.flags}\n")
            self.requests.flush()
        # The element count of the payload comes from iceoryx2's own request header
        # (`Slice.len()` counts bytes for f64 in the 0.10.0 bindings, iceoryx2 issue #1533).
        payload_len = active.header.number_of_elements
        loads = None
        if payload_len:
            src = (ctypes.c_double * payload_len).from_address(active.payload_ptr)
            loads = np.ctypeslib.as_array(src).copy()
        text = self.check_request(h, payload_len)
        if text is not None:
            self.send_error(active, h, text)
            return False
        flags = h.flags
        if flags & CONVERGED and self.last is not None and self.last_converged != self.last[0]:
            self.converged(self.last[0])
            self.last_converged = self.last[0]
        if flags & SHUTDOWN:
            self.t.reply(active, self.reply_header(h, STATUS_SHUTDOWN_ACK), [])
            self.t.wait_taken(active, 2.0)
            return True
        initial = bool(flags & INITIAL_LOADS)
        if not initial:
            self.last = (h.step, h.iteration)
        if flags & RESTORE_CHECKPOINT:
            self.body.restore()
        if flags & WRITE_CHECKPOINT:
            self.body.checkpoint()
            self.have_checkpoint = True
        try:
            if h.step == self.args.fail_at_step and h.iteration == 0:
                raise SolveError(f"scripted failure at step {h.step}")
            f = self.body.force(h.load_kind, loads)
            if initial:
                self.body.initial_loads(f)
            else:
                self.body.advance(h.dt, f)
        except SolveError as e:
            what = "initial-loads" if initial else "advance"
            self.send_error(active, h, f"{what} failed: {e}")
            return False
        b = self.body
        if not initial:
            self.last_result = (h.step, h.time + h.dt, b.u, b.v, b.a)
        nfields = 3 if self.accelerations else 2
        block = self.n * DIMENSION
        values = np.zeros(nfields * block)
        values[1:block:2] = b.u
        values[block + 1 : 2 * block : 2] = b.v
        if self.accelerations:
            values[2 * block + 1 :: 2] = b.a
        rh = self.reply_header(h, STATUS_OK)
        rh.fields = FIELD_DISPLACEMENTS | FIELD_VELOCITIES
        if self.accelerations:
            rh.fields |= FIELD_ACCELERATIONS
        if self.bad_reply is not None and self.bad_reply[1] == h.step and h.iteration == 0 and not initial:
            if self.bad_reply[0] == "nan":
                values[block + 1] = math.nan
            else:
                values = values[:-1]
        self.t.reply(active, rh, values)
        if initial:
            self.initial_loads_done = True
        else:
            self.steps_served += 1
        return False

    def serve(self):
        self.handshake()
        t = self.t
        while True:
            active = t.wait(t.step_server.receive, "while waiting for the next request", self.args.idle_timeout_s)
            try:
                done = self.handle(active)
            finally:
                active.delete()
            if done:
                return

    def close(self):
        for f in (self.output, self.requests):
            if f:
                f.close()
        self.t.close()


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--prefix", required=True, help="iceoryx2 domain prefix (global.prefix)")
    p.add_argument("--service", required=True, help="service base name")
    p.add_argument("--root", default=None, help="iceoryx2 root folder (default /tmp/iceoryx2/)")
    p.add_argument("--node-name", default="bubblefsi-structure")
    p.add_argument("--nodes", type=int, default=33, help="wetted nodes of the half circle")
    p.add_argument("--radius", type=float, default=1.0, help="half-circle radius, m")
    p.add_argument("--mesh", default=None, help="meridian file: one 'r z' pair (m) per line")
    p.add_argument("--mass", type=float, default=1.0, help="kg")
    p.add_argument("--stiffness", type=float, default=1.0e4, help="N/m")
    p.add_argument("--damping", type=float, default=0.0, help="N s/m")
    p.add_argument("--gravity", type=float, default=0.0, help="m/s^2, the body's weight acts along -z")
    p.add_argument("--u0", type=float, default=0.0, help="initial displacement, m")
    p.add_argument("--v0", type=float, default=0.0, help="initial velocity, m/s")
    p.add_argument("--initial-force", type=float, default=0.0, help="F_0 for a_0, N")
    p.add_argument("--no-accelerations", action="store_true")
    p.add_argument("--output", default=None, help="file of the converged states")
    p.add_argument("--fail-at-step", type=int, default=None, help="testing: fail iteration 0 of this step")
    p.add_argument("--bad-reply", default=None, help="testing: nan:K or short:K, a broken reply at step K")
    p.add_argument("--log-requests", default=None, help="file of the step requests: step iteration flags")
    p.add_argument("--slice-ms", type=int, default=20)
    p.add_argument("--idle-timeout-s", type=float, default=None)
    p.add_argument("--connect-timeout-s", type=float, default=60.0)
    a = p.parse_args(argv)
    if not 1 <= a.slice_ms <= 1000:
        p.error("--slice-ms must be within 1 .. 1000")
    if a.bad_reply is not None:
        kind, _, step = a.bad_reply.partition(":")
        if kind not in ("nan", "short") or not step.isdigit():
            p.error("--bad-reply: expected nan:K or short:K")
    return a


def main(argv) -> int:
    args = parse(argv)
    _golden_check()
    if args.mesh:
        r, z = read_mesh(args.mesh)
    else:
        if args.nodes < 1:
            print("--nodes must be >= 1", file=sys.stderr)
            return 2
        r, z = half_circle(args.nodes, args.radius)
    if not all(math.isfinite(x) for x in r + z):
        print("the mesh has non-finite coordinates", file=sys.stderr)
        return 2
    try:
        body = RigidAxialBody(
            r, z, args.mass, args.stiffness, args.damping, args.u0, args.v0, args.initial_force,
            args.gravity,
        )
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
    server = None
    try:
        server = StructureServer(args, body)
        server.serve()
        print(f"served {server.steps_served} steps", file=sys.stderr)
        return 0
    except Exception as e:  # noqa: BLE001 - report any failure and exit 1
        print(f"mass_spring_structure: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    finally:
        if server is not None:
            server.close()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
