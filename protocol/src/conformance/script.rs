//! The scripted sessions of the conformance kit and the checks of every reply.

use std::time::{Duration, Instant};

use super::{ms, CheckOptions, Peer, Report};
use crate::client::{Client, ClientExpectations};
use crate::error::ProtocolError;
use crate::ipc::IpcClientTransport;
use crate::transport::ClientTransport;
use crate::wire::{self, LoadKind, StepFlags, StepReplyHeader, StepRequestHeader};
use crate::{
    GeometryKind, Handshake, WettedSurface, CAP_ACCELERATIONS, CAP_ADDED_MASS, CAP_CHECKPOINT,
    PROTOCOL_VERSION,
};

/// Step length of the scripted windows, s (10 us: any structure's implicit or explicit step
/// can take it).
const DT: f64 = 1e-5;
/// The loads' mean: an absolute pressure of 0.1 MPa, as a liquid at atmospheric pressure.
const P0: f64 = 1.0e5;
/// The added-mass operator's scale, kg/m^2 (a liquid layer of 1 cm).
const ADDED_MASS_SCALE: f64 = 10.0;

/// A connected session: the program, the transport and what the handshake said.
struct Live {
    peer: Peer,
    transport: IpcClientTransport,
    hs: Handshake,
    session: &'static str,
    timeout: Duration,
    /// A check of this session failed: no shutdown, the program is killed.
    failed: bool,
}

/// A reply that passed its checks.
struct Reply {
    values: Vec<f64>,
    fields: u32,
}

/// A scripted request.
struct Req {
    step: u64,
    iteration: u32,
    time: f64,
    dt: f64,
    flags: StepFlags,
    /// Load multiplier (1 plus a small per-iteration change).
    scale: f64,
    what: &'static str,
}

/// Starts the program and does the handshake; failures are reported and end the session.
fn connect(opts: &CheckOptions, session: &'static str, report: &mut Report) -> Option<Live> {
    let peer = match Peer::start(opts, session) {
        Ok(p) => p,
        Err(e) => {
            report.push(session, false, "start", e);
            return None;
        }
    };
    let started = Instant::now();
    let transport = match IpcClientTransport::connect(&peer.cfg) {
        Ok(t) => t,
        Err(e) => {
            let detail = match peer.exited() {
                Some(s) => format!(
                    "the program exited ({}) before it served{}",
                    super::describe_status(s),
                    peer.last_words()
                ),
                None => peer.explain(&e, opts.timeout),
            };
            report.push(session, false, "start", detail);
            peer.finish(None, None, session, report);
            return None;
        }
    };
    let client = match Client::connect(transport, &ClientExpectations::default()) {
        Ok(c) => c,
        Err(e) => {
            report.push(session, false, "handshake", peer.explain(&e, opts.timeout));
            peer.finish(None, None, session, report);
            return None;
        }
    };
    let hs = client.handshake().clone();
    if session == "main" {
        let s = &hs.surface;
        let kind = match s.geometry {
            GeometryKind::Axisymmetric => "axisymmetric",
            GeometryKind::ThreeDimensional => "3D",
        };
        report.push(
            session,
            true,
            "handshake",
            format!(
                "protocol version {}, {} wetted nodes ({kind}), capabilities: {}; served and answered within {}",
                hs.protocol_version,
                s.node_count(),
                if hs.capabilities.is_empty() {
                    "none".to_string()
                } else {
                    hs.capabilities.join(", ")
                },
                ms(started.elapsed())
            ),
        );
    }
    Some(Live {
        peer,
        transport: client.into_transport(),
        hs,
        session,
        timeout: opts.timeout,
        failed: false,
    })
}

impl Live {
    fn nodes(&self) -> usize {
        self.hs.surface.node_count()
    }

    fn dimension(&self) -> usize {
        self.hs.surface.geometry.dimension()
    }

    fn has(&self, cap: &str) -> bool {
        self.hs.has_capability(cap)
    }

    /// The scripted pressures at the end of a window (absolute, around 0.1 MPa, varying in
    /// time and along the nodes), then with ADDED_MASS the operator.
    fn payload(&self, r: &Req) -> Vec<f64> {
        let n = self.nodes();
        let t = r.time + r.dt;
        let mut v: Vec<f64> = (0..n)
            .map(|i| {
                P0 * r.scale
                    * (1.0
                        + 0.01 * (2.0 * std::f64::consts::PI * t / (20.0 * DT)).sin()
                        + 0.002 * i as f64 / n as f64)
            })
            .collect();
        if r.flags.contains(StepFlags::ADDED_MASS) {
            v.extend(added_mass_operator(&self.hs.surface));
        }
        v
    }

    /// One request: sends it, checks the reply (header, size, finiteness, echo, time). A
    /// failure is reported, the session is marked failed and `None` returned.
    fn exchange(&mut self, r: &Req, report: &mut Report) -> Option<Reply> {
        let what = format!("step {} iteration {}", r.step, r.iteration);
        let loads = self.payload(r);
        let header = StepRequestHeader {
            magic: wire::MAGIC,
            protocol_version: PROTOCOL_VERSION,
            step: r.step,
            time: r.time,
            dt: r.dt,
            iteration: r.iteration,
            flags: r.flags.0,
            load_kind: LoadKind::Pressure.code(),
            components: 1,
            len: loads.len() as u64,
        };
        let started = Instant::now();
        let mut got: Option<(StepReplyHeader, Vec<f64>)> = None;
        let sent = self.transport.exchange(&header, &loads, &mut |rh, p| {
            got = Some((*rh, p.to_vec()));
            Ok(())
        });
        let took = started.elapsed();
        let result = match (sent, got) {
            (Err(e), _) => Err(self.peer.explain(&e, self.timeout)),
            (Ok(()), None) => Err("the transport returned no reply".into()),
            (Ok(()), Some((rh, p))) => self.check_reply(&header, &rh, p),
        };
        match result {
            Ok(reply) => {
                let n = self.nodes();
                report.push(
                    self.session,
                    true,
                    &what,
                    format!(
                        "{} (dt {} ms, loads {:.4}-{:.4} MPa{}): {}, all finite, answered in {}",
                        r.what,
                        r.dt * 1e3,
                        loads[0] * 1e-6,
                        loads[n - 1] * 1e-6,
                        if r.flags.contains(StepFlags::ADDED_MASS) {
                            " and the added-mass operator"
                        } else {
                            ""
                        },
                        fields_text(reply.fields, n, self.dimension()),
                        ms(took)
                    ),
                );
                Some(reply)
            }
            Err(e) => {
                report.push(self.session, false, &what, format!("{}: {e}", r.what));
                self.failed = true;
                None
            }
        }
    }

    fn check_reply(
        &self,
        h: &StepRequestHeader,
        rh: &StepReplyHeader,
        p: Vec<f64>,
    ) -> Result<Reply, String> {
        let (n, d) = (self.nodes(), self.dimension());
        if rh.magic != wire::MAGIC {
            return Err(format!(
                "the reply's magic is {:#010x}, not {:#010x} ('BFSI')",
                rh.magic,
                wire::MAGIC
            ));
        }
        if rh.len as usize != p.len() {
            return Err(format!(
                "the reply header announces {} values, the payload holds {}",
                rh.len,
                p.len()
            ));
        }
        if rh.step != h.step || rh.iteration != h.iteration {
            return Err(format!(
                "the reply is for step {} iteration {}, the request was step {} iteration {} (a reply must copy both from its request)",
                rh.step, rh.iteration, h.step, h.iteration
            ));
        }
        match rh.status {
            wire::STATUS_OK => {}
            wire::STATUS_ERROR => {
                let len = rh.message_len as usize;
                let text = if wire::message_words(len) <= p.len() {
                    wire::unpack_message(&p, len)
                } else {
                    format!("(a message of {len} bytes in {} words)", p.len())
                };
                return Err(format!("the structure answered with an error: {text}"));
            }
            s => {
                return Err(format!(
                    "the reply has status {s}; a step is answered with 0 (OK) or 1 (error)"
                ))
            }
        }
        if rh.protocol_version != PROTOCOL_VERSION {
            return Err(format!(
                "the reply header says protocol version {}, the handshake said {PROTOCOL_VERSION}",
                rh.protocol_version
            ));
        }
        if rh.components as usize != d {
            return Err(format!(
                "the reply header says {} components per node, the surface has {d}",
                rh.components
            ));
        }
        if rh.message_len != 0 {
            return Err(format!(
                "an OK reply with message_len = {} (must be 0)",
                rh.message_len
            ));
        }
        let need = wire::FIELD_DISPLACEMENTS | wire::FIELD_VELOCITIES;
        let known = need | wire::FIELD_ACCELERATIONS | wire::FIELD_SOLVE_TIME;
        if rh.fields & need != need || rh.fields & !known != 0 {
            return Err(format!(
                "fields = {} (bits {:#06b}): an OK reply holds displacements and velocities (bits 0 and 1), optionally accelerations and the solve time (bits 2 and 3), nothing else",
                rh.fields, rh.fields
            ));
        }
        let acc = rh.fields & wire::FIELD_ACCELERATIONS != 0;
        if self.has(CAP_ACCELERATIONS) && !acc {
            return Err(
                "no accelerations in the reply, though the handshake declares 'accelerations'"
                    .into(),
            );
        }
        let nfields = if acc { 3 } else { 2 };
        let timing = usize::from(rh.fields & wire::FIELD_SOLVE_TIME != 0);
        let want = nfields * n * d + timing;
        if p.len() != want {
            return Err(format!(
                "the reply holds {} values; {} need {want} ({nfields} x {n} nodes x {d} components{})",
                p.len(),
                fields_text(rh.fields, n, d),
                if timing == 1 { " + 1" } else { "" }
            ));
        }
        let names = ["displacement", "velocity", "acceleration"];
        let units = ["m", "m/s", "m/s^2"];
        if let Some(i) = p[..nfields * n * d].iter().position(|v| !v.is_finite()) {
            let (f, j) = (i / (n * d), i % (n * d));
            return Err(format!(
                "the {} of wetted node {}, component {} is {} {} (every value must be finite)",
                names[f],
                j / d,
                component(self.hs.surface.geometry, j % d),
                p[i],
                units[f]
            ));
        }
        if timing == 1 {
            let t = p[want - 1];
            if !(t.is_finite() && t >= 0.0) {
                return Err(format!(
                    "the solve time (fields bit 3) is {t} s; it must be finite and not negative"
                ));
            }
        }
        Ok(Reply {
            values: p,
            fields: rh.fields,
        })
    }

    /// A request the structure must refuse with status 1 (the session goes on).
    fn expect_refusal(&mut self, r: &Req, why: &str, report: &mut Report) {
        let what = format!("step {} iteration {}", r.step, r.iteration);
        let loads = self.payload(r);
        let header = StepRequestHeader {
            magic: wire::MAGIC,
            protocol_version: PROTOCOL_VERSION,
            step: r.step,
            time: r.time,
            dt: r.dt,
            iteration: r.iteration,
            flags: r.flags.0,
            load_kind: LoadKind::Pressure.code(),
            components: 1,
            len: loads.len() as u64,
        };
        let mut got = None;
        let sent = self.transport.exchange(&header, &loads, &mut |rh, p| {
            got = Some((*rh, p.to_vec()));
            Ok(())
        });
        let result = match (sent, got) {
            (Err(e), _) => Err(self.peer.explain(&e, self.timeout)),
            (Ok(()), None) => Err("the transport returned no reply".into()),
            (Ok(()), Some((rh, p))) => {
                if rh.magic != wire::MAGIC || rh.step != r.step || rh.iteration != r.iteration {
                    Err(format!(
                        "the refusal does not echo the request (magic {:#x}, step {}, iteration {})",
                        rh.magic, rh.step, rh.iteration
                    ))
                } else if rh.status != wire::STATUS_ERROR {
                    Err(format!(
                        "answered with status {}; {why} must be refused with status 1 (docs/PROTOCOL.md s. 4, 'Checks, in order')",
                        rh.status
                    ))
                } else if wire::message_words(rh.message_len as usize) > p.len() {
                    Err(format!(
                        "an error message of {} bytes in {} words",
                        rh.message_len,
                        p.len()
                    ))
                } else {
                    Ok(wire::unpack_message(&p, rh.message_len as usize))
                }
            }
        };
        match result {
            Ok(m) => report.push(
                self.session,
                true,
                &what,
                format!("{why}: refused with status 1 (\"{m}\")"),
            ),
            Err(e) => {
                report.push(self.session, false, &what, format!("{why}: {e}"));
                self.failed = true;
            }
        }
    }

    /// Two replies of the same request from the same checkpoint must agree.
    fn same(&mut self, a: &Reply, b: &Reply, what: &str, report: &mut Report) {
        let (n, d) = (self.nodes(), self.dimension());
        let kin = |r: &Reply| {
            let nf = if r.fields & wire::FIELD_ACCELERATIONS != 0 {
                3
            } else {
                2
            };
            r.values[..nf * n * d].to_vec()
        };
        let (x, y) = (kin(a), kin(b));
        let scale = x.iter().chain(&y).fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = 1e-9 * scale + 1e-300;
        let bad = (x.len() != y.len())
            .then_some(0)
            .or_else(|| (0..x.len()).find(|&i| (x[i] - y[i]).abs() > tol));
        match bad {
            None => report.push(
                self.session,
                true,
                what,
                "the same loads from the same checkpoint gave the same reply".into(),
            ),
            Some(i) => {
                let names = ["displacement", "velocity", "acceleration"];
                let f = (i / (n * d)).min(2);
                let j = i % (n * d);
                report.push(
                    self.session,
                    false,
                    what,
                    format!(
                        "the same loads from the same checkpoint gave another reply: {} of wetted node {}, component {} is {:e}, was {:e} (RESTORE_CHECKPOINT must return to the state WRITE_CHECKPOINT saved, and an advance must depend on the state and the loads only)",
                        names[f],
                        j / d,
                        component(self.hs.surface.geometry, j % d),
                        y.get(i).copied().unwrap_or(f64::NAN),
                        x.get(i).copied().unwrap_or(f64::NAN)
                    ),
                );
                self.failed = true;
            }
        }
    }

    /// Sends a shutdown (`converged`: `SHUTDOWN | CONVERGED`, else `SHUTDOWN` alone) and
    /// checks its acknowledgement; then the exit and the clean-up.
    fn shutdown(mut self, converged: bool, report: &mut Report) {
        let flags = if converged {
            StepFlags::SHUTDOWN | StepFlags::CONVERGED
        } else {
            StepFlags::SHUTDOWN
        };
        let what = if converged {
            "shutdown (SHUTDOWN | CONVERGED, the last window accepted)"
        } else {
            "abort (SHUTDOWN without CONVERGED, the last window not accepted)"
        };
        let header = StepRequestHeader {
            magic: wire::MAGIC,
            protocol_version: PROTOCOL_VERSION,
            step: u64::MAX,
            time: 0.0,
            dt: 0.0,
            iteration: 0,
            flags: flags.0,
            load_kind: LoadKind::Pressure.code(),
            components: 0,
            len: 0,
        };
        let started = Instant::now();
        let mut got = None;
        let sent = self.transport.exchange(&header, &[], &mut |rh, p| {
            got = Some((*rh, p.to_vec()));
            Ok(())
        });
        let took = started.elapsed();
        let result = match (sent, got) {
            (Err(e), _) => Err(self.peer.explain(&e, self.timeout)),
            (Ok(()), None) => Err("the transport returned no reply".into()),
            (Ok(()), Some((rh, p))) => match rh.status {
                _ if rh.magic != wire::MAGIC => {
                    Err(format!("the acknowledgement's magic is {:#010x}", rh.magic))
                }
                wire::STATUS_SHUTDOWN_ACK if rh.len == 0 => Ok(()),
                wire::STATUS_SHUTDOWN_ACK => Err(format!(
                    "the acknowledgement (status 2) carries {} values; it must be empty",
                    rh.len
                )),
                wire::STATUS_ERROR => Err(format!(
                    "the structure answered with an error: {}",
                    wire::unpack_message(&p, (rh.message_len as usize).min(8 * p.len()))
                )),
                s => Err(format!(
                    "answered with status {s}; a shutdown is acknowledged with status 2"
                )),
            },
        };
        let ok = result.is_ok();
        match result {
            Ok(()) => report.push(
                self.session,
                true,
                what,
                format!("acknowledged with status 2 in {}", ms(took)),
            ),
            Err(e) => report.push(self.session, false, what, e),
        }
        let wait = ok.then_some(self.timeout);
        self.peer
            .finish(Some(self.transport), wait, self.session, report);
    }

    /// Ends a failed session: the program killed, the domain removed.
    fn abandon(self, report: &mut Report) {
        self.peer
            .finish(Some(self.transport), None, self.session, report);
    }
}

fn component(g: GeometryKind, k: usize) -> String {
    let names: &[&str] = match g {
        GeometryKind::Axisymmetric => &["r", "z"],
        GeometryKind::ThreeDimensional => &["x", "y", "z"],
    };
    format!("{} ({k})", names.get(k).copied().unwrap_or("?"))
}

fn fields_text(fields: u32, n: usize, d: usize) -> String {
    let mut s = String::from("displacements, velocities");
    if fields & wire::FIELD_ACCELERATIONS != 0 {
        s += ", accelerations";
    }
    s += &format!(" of {n} nodes x {d} components");
    if fields & wire::FIELD_SOLVE_TIME != 0 {
        s += " and the solve time";
    }
    s
}

/// An added-mass operator of the surface's shape: each node's pressure grows with its own
/// normal acceleration, `S[i, i d + k] = -m n_k(i)` (`m` = [`ADDED_MASS_SCALE`], `n` the
/// node's normal into the liquid), so that every structure's added mass is positive.
fn added_mass_operator(s: &WettedSurface) -> Vec<f64> {
    let n = s.node_count();
    let d = s.geometry.dimension();
    let x = &s.node_coordinates_m;
    let mut normal = vec![0.0; n * d];
    match s.geometry {
        GeometryKind::Axisymmetric => {
            for seg in s.segments.chunks(2) {
                let (a, b) = (seg[0] as usize, seg[1] as usize);
                let (dr, dz) = (x[2 * b] - x[2 * a], x[2 * b + 1] - x[2 * a + 1]);
                for j in [a, b] {
                    normal[2 * j] += -dz;
                    normal[2 * j + 1] += dr;
                }
            }
        }
        GeometryKind::ThreeDimensional => {
            let tris = s.triangles.chunks(3).map(|t| [t[0], t[1], t[2]]);
            let quads = s
                .quads
                .chunks(4)
                .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
            for t in tris.chain(quads) {
                let p = |i: u32| {
                    [
                        x[3 * i as usize],
                        x[3 * i as usize + 1],
                        x[3 * i as usize + 2],
                    ]
                };
                let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let w = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                for j in t {
                    for k in 0..3 {
                        normal[3 * j as usize + k] += w[k];
                    }
                }
            }
        }
    }
    let mut op = vec![0.0; n * n * d];
    for i in 0..n {
        let v = &normal[i * d..i * d + d];
        let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        if len > 0.0 {
            for k in 0..d {
                op[i * n * d + i * d + k] = -ADDED_MASS_SCALE * v[k] / len;
            }
        }
    }
    op
}

/// The main session; returns the number of wetted nodes the handshake announced.
pub(super) fn main_session(opts: &CheckOptions, report: &mut Report) -> Option<usize> {
    let mut s = connect(opts, "main", report)?;
    let nodes = s.nodes();
    let ckpt = s.has(CAP_CHECKPOINT);
    let am = s.has(CAP_ADDED_MASS) && s.has(CAP_ACCELERATIONS);
    if !ckpt {
        report.push(
            "main",
            true,
            "checkpoints",
            "skipped: no 'checkpoint' capability, so one iteration per window and no rejected window".into(),
        );
    }
    if !am {
        report.push(
            "main",
            true,
            "added mass",
            "skipped: no 'added-mass' (with 'accelerations') capability".into(),
        );
    }
    let ran = main_script(&mut s, ckpt, am, report);
    if ran.is_some() && !s.failed {
        s.shutdown(true, report);
    } else {
        s.abandon(report);
    }
    Some(nodes)
}

fn main_script(s: &mut Live, ckpt: bool, am: bool, report: &mut Report) -> Option<()> {
    let req = |step, iteration, time, dt, flags, scale, what| Req {
        step,
        iteration,
        time,
        dt,
        flags,
        scale,
        what,
    };
    let (w, r, c) = (
        StepFlags::WRITE_CHECKPOINT,
        StepFlags::RESTORE_CHECKPOINT,
        StepFlags::CONVERGED,
    );
    let init = StepFlags::INITIAL_LOADS;
    s.exchange(
        &req(0, 0, 0.0, DT, init, 1.0, "initial loads (INITIAL_LOADS)"),
        report,
    )?;
    let mut t = 0.0;
    if !ckpt {
        for k in 0..4u64 {
            let f = if k == 0 { StepFlags::NONE } else { c };
            s.exchange(&req(k, 0, t, DT, f, 1.0, "explicit window"), report)?;
            t += DT;
        }
        return Some(());
    }
    // window 0: three iterations; the third repeats the first's loads
    let a = s.exchange(
        &req(0, 0, t, DT, w, 1.0, "first iteration (WRITE_CHECKPOINT)"),
        report,
    )?;
    s.exchange(
        &req(
            0,
            1,
            t,
            DT,
            r,
            1.001,
            "coupling iteration (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    let b = s.exchange(
        &req(
            0,
            2,
            t,
            DT,
            r,
            1.0,
            "coupling iteration, the first one's loads again (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    s.same(&a, &b, "restore (step 0, iterations 0 and 2)", report);
    t += DT;
    // window 1: accepted window 0
    s.exchange(
        &req(
            1,
            0,
            t,
            DT,
            c | w,
            1.0,
            "next window (CONVERGED | WRITE_CHECKPOINT)",
        ),
        report,
    )?;
    s.exchange(
        &req(
            1,
            1,
            t,
            DT,
            r,
            1.002,
            "coupling iteration (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    t += DT;
    // window 2: rejected after two iterations, retried with half the step under the same step
    // number, continuing the iteration count (what the fluid does when a window fails)
    s.exchange(
        &req(
            2,
            0,
            t,
            DT,
            c | w,
            1.0,
            "next window (CONVERGED | WRITE_CHECKPOINT)",
        ),
        report,
    )?;
    s.exchange(
        &req(
            2,
            1,
            t,
            DT,
            r,
            1.003,
            "coupling iteration (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    let half = DT / 2.0;
    let a = s.exchange(
        &req(
            2,
            2,
            t,
            half,
            r,
            1.0,
            "window rejected: retried with half the step (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    let b = s.exchange(
        &req(
            2,
            3,
            t,
            half,
            r,
            1.0,
            "the retry's loads again (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    s.same(
        &a,
        &b,
        "rejected window (step 2, iterations 2 and 3)",
        report,
    );
    s.expect_refusal(
        &req(2, 1, t, half, r, 1.0, ""),
        "a stale iteration (step 2 iteration 1 after iteration 3)",
        report,
    );
    if s.failed {
        return None;
    }
    t += half;
    // window 3 (and 4 with the added-mass operator)
    s.exchange(
        &req(
            3,
            0,
            t,
            DT,
            c | w,
            1.0,
            "next window (CONVERGED | WRITE_CHECKPOINT)",
        ),
        report,
    )?;
    s.exchange(
        &req(
            3,
            1,
            t,
            DT,
            r,
            1.001,
            "coupling iteration (RESTORE_CHECKPOINT)",
        ),
        report,
    )?;
    t += DT;
    if am {
        let m = StepFlags::ADDED_MASS;
        let a = s.exchange(
            &req(
                4,
                0,
                t,
                DT,
                c | w | m,
                1.0,
                "window with the added-mass operator (CONVERGED | WRITE_CHECKPOINT | ADDED_MASS)",
            ),
            report,
        )?;
        let b = s.exchange(
            &req(
                4,
                1,
                t,
                DT,
                r | m,
                1.0,
                "the same loads and operator again (RESTORE_CHECKPOINT | ADDED_MASS)",
            ),
            report,
        )?;
        s.same(
            &a,
            &b,
            "restore with added mass (step 4, iterations 0 and 1)",
            report,
        );
    }
    Some(())
}

/// The abort session: one window, then `SHUTDOWN` without `CONVERGED`.
pub(super) fn abort_session(opts: &CheckOptions, report: &mut Report) {
    let Some(mut s) = connect(opts, "abort", report) else {
        return;
    };
    let req = |iteration, flags, what| Req {
        step: 0,
        iteration,
        time: 0.0,
        dt: DT,
        flags,
        scale: 1.0,
        what,
    };
    let ok = s
        .exchange(
            &req(0, StepFlags::INITIAL_LOADS, "initial loads (INITIAL_LOADS)"),
            report,
        )
        .is_some()
        && {
            let f = if s.has(CAP_CHECKPOINT) {
                StepFlags::WRITE_CHECKPOINT
            } else {
                StepFlags::NONE
            };
            s.exchange(&req(0, f, "a window that will not be accepted"), report)
                .is_some()
        };
    if ok {
        s.shutdown(false, report);
    } else {
        s.abandon(report);
    }
}

/// The refusal session: the driver refuses the mesh (it expects `nodes + 1` wetted nodes)
/// and sends the shutdown a refused structure gets.
pub(super) fn refusal_session(opts: &CheckOptions, nodes: usize, report: &mut Report) {
    let session = "refusal";
    let peer = match Peer::start(opts, session) {
        Ok(p) => p,
        Err(e) => {
            report.push(session, false, "start", e);
            return;
        }
    };
    let transport = match IpcClientTransport::connect(&peer.cfg) {
        Ok(t) => t,
        Err(e) => {
            report.push(session, false, "start", peer.explain(&e, opts.timeout));
            peer.finish(None, None, session, report);
            return;
        }
    };
    let expect = ClientExpectations {
        nodes: Some(nodes + 1),
        geometry: None,
    };
    // Client::connect refuses, sends `SHUTDOWN` (step 0) and drops the transport; a structure
    // may lose the acknowledgement's race with its exit (docs/PROTOCOL.md s. 5, "The last
    // reply"), so what counts is that it stops by itself, cleanly.
    match Client::connect(transport, &expect) {
        Err(ProtocolError::MeshSize { .. }) => report.push(
            session,
            true,
            "handshake refusal",
            format!(
                "the driver refused the mesh (it expected {} wetted nodes, the structure announced {nodes}) and sent SHUTDOWN",
                nodes + 1
            ),
        ),
        Err(e) => {
            report.push(
                session,
                false,
                "handshake refusal",
                peer.explain(&e, opts.timeout),
            );
            peer.finish(None, None, session, report);
            return;
        }
        Ok(_) => {
            report.push(
                session,
                false,
                "handshake refusal",
                format!("the structure announced {} nodes this time, {nodes} before", nodes + 1),
            );
            peer.finish(None, None, session, report);
            return;
        }
    }
    peer.finish(None, Some(opts.timeout), session, report);
}
