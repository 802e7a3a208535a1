//! Partitioned coupling of the fluid with structures, owned by the fluid (the master) and
//! independent of which structure solver answers: explicit staggered exchange, and implicit
//! iterations per step (the structure restarts each iteration from its last accepted state) with
//! constant or Aitken relaxation or IQN-ILS (interface quasi-Newton with inverse least squares,
//! Degroote et al. 2009) on the structure's end-of-step state.
//!
//! Units: everything here is nondimensional (R_max, P_o, T); a [`StructureLink`] converts at
//! the process boundary.

mod window;

pub use window::coupled_step;

use crate::dynamics::SimError;
use crate::scene::{BodyMotion, BodyShape, SurfaceKinematics};

/// End-of-window state of a structure's wetted nodes: (r, z) pairs per node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InterfaceState {
    /// Displacements from the reference meridian, R_max.
    pub displacement: Vec<f64>,
    /// Velocities, sqrt(P_o / rho).
    pub velocity: Vec<f64>,
    /// Accelerations, P_o / (rho R_max), if the structure provides them.
    pub acceleration: Option<Vec<f64>>,
}

impl InterfaceState {
    fn flat(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .displacement
            .iter()
            .chain(&self.velocity)
            .copied()
            .collect();
        if let Some(a) = &self.acceleration {
            v.extend_from_slice(a);
        }
        v
    }
    fn from_flat(v: &[f64], with_acceleration: bool) -> Self {
        let parts = if with_acceleration { 3 } else { 2 };
        let n = v.len() / parts;
        InterfaceState {
            displacement: v[..n].to_vec(),
            velocity: v[n..2 * n].to_vec(),
            acceleration: with_acceleration.then(|| v[2 * n..].to_vec()),
        }
    }
}

/// Why a structure link failed: the errors of [`StructureLink`]'s methods (the caller names
/// the structure: [`CouplingError::Structure`]). A link written elsewhere builds one from its
/// message (`LinkError::from("...")`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinkError {
    /// The exchange with the structure failed: transport, peer gone or timed out, or the
    /// structure's error reply.
    #[error(transparent)]
    Protocol(#[from] protocol::ProtocolError),
    /// The session with the structure has already ended.
    #[error("the structure session has ended")]
    SessionEnded,
    /// A [`SubsetLink`]'s wetted-node list names a body node the body lacks, or one twice.
    #[error("wetted node list of {link}: body node {node} is out of range (0..{body_node_count}) or listed twice")]
    WettedNodeList {
        /// The structure's name.
        link: String,
        /// The offending body node index.
        node: usize,
        /// Nodes of the body.
        body_node_count: usize,
    },
    /// A reply whose fields do not hold two values (r, z) per wetted node.
    #[error("{link} replied {values} values per field for {nodes} wetted nodes")]
    ReplyLength {
        /// The structure's name.
        link: String,
        /// Values in the reply's displacements.
        values: usize,
        /// Wetted nodes of the structure.
        nodes: usize,
    },
    /// Any other failure, in the words of the link that had it.
    #[error("{0}")]
    Other(String),
}

impl From<String> for LinkError {
    fn from(message: String) -> Self {
        LinkError::Other(message)
    }
}

impl From<&str> for LinkError {
    fn from(message: &str) -> Self {
        LinkError::Other(message.to_string())
    }
}

/// The structure side of one coupled body.
pub trait StructureLink {
    /// Hands the structure the loads at t = 0 (P / P_o per wetted node) and returns its
    /// state then, with its initial accelerations if it provides them. With `added_mass`
    /// (only for a link that [accepts it](StructureLink::accepts_added_mass)) the loads are
    /// `pressures - S a` for the operator `S` (see [`Simulation::added_mass_operator`](crate::dynamics::Simulation::added_mass_operator)).
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError>;
    /// Advances over the window [t, t + dt] from the last accepted state under the nodal
    /// pressures at the end of the window (P / P_o, one per wetted node), in coupling iteration
    /// `iteration` of window `step`; returns the state at the end of the window. With
    /// `added_mass`, the loads are `pressures - S a`, `a` the structure's end-of-window nodal
    /// accelerations: the structure takes the liquid's added mass into its own solve.
    fn advance(
        &mut self,
        step: u64,
        t: f64,
        dt: f64,
        iteration: u32,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError>;
    /// Whether the structure takes the liquid's added-mass operator into its solve (and
    /// reports accelerations).
    fn accepts_added_mass(&self) -> bool {
        false
    }
    /// Window `step` is accepted: the structure commits its last result.
    fn accept(&mut self, step: u64) -> Result<(), LinkError>;
    /// A name for messages (the structure process).
    fn name(&self) -> String;
    /// Wall time spent waiting for the structure so far (its solve and the transport), s.
    fn round_trip_seconds(&self) -> f64 {
        0.0
    }
    /// Wall time of the structure's own solves so far, as it reports them, s (None if it
    /// does not report them).
    fn solve_seconds(&self) -> Option<f64> {
        None
    }
    /// Ends the session with the structure: it commits the last window if that window was
    /// accepted (a normal end) and stops; after a failure inside a window it stops without
    /// committing the rejected result. Err when the structure did not acknowledge it.
    fn finish(&mut self) -> Result<(), LinkError> {
        Ok(())
    }
}

/// A structure that moves part of a body: its wetted nodes are the body nodes `body_nodes`
/// (wetted node `k` is body node `body_nodes[k]`), the rest of the body stays where it is (a
/// plate's rigid, fixed rim, say). Speaks body-node arrays to the coupling and wetted-node
/// arrays to the structure: pressures and the rows of the added-mass operator are those of
/// the wetted nodes, its columns those of the wetted nodes' accelerations (the fixed nodes do
/// not accelerate, so nothing is lost); replies are zero on the fixed nodes.
pub struct SubsetLink {
    inner: Box<dyn StructureLink>,
    body_nodes: Vec<usize>,
    body_node_count: usize,
    pressures: Vec<f64>,
    operator: Vec<f64>,
}

impl SubsetLink {
    /// `body_nodes` must be distinct indices below `body_node_count`.
    pub fn new(
        inner: Box<dyn StructureLink>,
        body_nodes: Vec<usize>,
        body_node_count: usize,
    ) -> Result<Self, LinkError> {
        let mut seen = vec![false; body_node_count];
        for &j in &body_nodes {
            if j >= body_node_count || std::mem::replace(&mut seen[j], true) {
                return Err(LinkError::WettedNodeList {
                    link: inner.name(),
                    node: j,
                    body_node_count,
                });
            }
        }
        Ok(SubsetLink {
            inner,
            body_nodes,
            body_node_count,
            pressures: Vec::new(),
            operator: Vec::new(),
        })
    }

    /// The wetted nodes' pressures and operator, from the body's.
    fn restrict(&mut self, pressures: &[f64], added_mass: Option<&[f64]>) -> bool {
        self.pressures.clear();
        self.pressures
            .extend(self.body_nodes.iter().map(|&j| pressures[j]));
        let Some(op) = added_mass else {
            return false;
        };
        restrict_operator(
            op,
            self.body_node_count,
            &self.body_nodes,
            &mut self.operator,
        );
        true
    }

    /// The body's state from the wetted nodes' (zero on the fixed nodes).
    fn expand(&self, wetted: InterfaceState) -> InterfaceState {
        let n = self.body_node_count;
        let spread = |v: &[f64]| {
            let mut out = vec![0.0; 2 * n];
            for (k, &j) in self.body_nodes.iter().enumerate() {
                out[2 * j] = v[2 * k];
                out[2 * j + 1] = v[2 * k + 1];
            }
            out
        };
        InterfaceState {
            displacement: spread(&wetted.displacement),
            velocity: spread(&wetted.velocity),
            acceleration: wetted.acceleration.as_deref().map(spread),
        }
    }

    fn check(&self, s: &InterfaceState) -> Result<(), LinkError> {
        let m = 2 * self.body_nodes.len();
        let bad = s.displacement.len() != m
            || s.velocity.len() != m
            || s.acceleration.as_ref().is_some_and(|a| a.len() != m);
        if bad {
            return Err(LinkError::ReplyLength {
                link: self.inner.name(),
                values: s.displacement.len(),
                nodes: self.body_nodes.len(),
            });
        }
        Ok(())
    }
}

/// The added-mass operator of a body (`n` nodes: `n` rows by `2 n` columns, row-major, as
/// [`Simulation::added_mass_operator`](crate::dynamics::Simulation::added_mass_operator) forms it) restricted to the nodes `nodes`, in their
/// order (`m` rows by `2 m` columns), into `out`.
pub fn restrict_operator(op: &[f64], n: usize, nodes: &[usize], out: &mut Vec<f64>) {
    out.clear();
    out.reserve(2 * nodes.len() * nodes.len());
    for &i in nodes {
        let row = &op[i * 2 * n..(i + 1) * 2 * n];
        for &j in nodes {
            out.push(row[2 * j]);
            out.push(row[2 * j + 1]);
        }
    }
}

impl StructureLink for SubsetLink {
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        let with = self.restrict(pressures, added_mass);
        let s = self
            .inner
            .initialize(&self.pressures, with.then_some(&self.operator[..]))?;
        self.check(&s)?;
        Ok(self.expand(s))
    }

    fn advance(
        &mut self,
        step: u64,
        t: f64,
        dt: f64,
        iteration: u32,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        let with = self.restrict(pressures, added_mass);
        let s = self.inner.advance(
            step,
            t,
            dt,
            iteration,
            &self.pressures,
            with.then_some(&self.operator[..]),
        )?;
        self.check(&s)?;
        Ok(self.expand(s))
    }

    fn accepts_added_mass(&self) -> bool {
        self.inner.accepts_added_mass()
    }

    fn accept(&mut self, step: u64) -> Result<(), LinkError> {
        self.inner.accept(step)
    }

    fn name(&self) -> String {
        self.inner.name()
    }

    fn round_trip_seconds(&self) -> f64 {
        self.inner.round_trip_seconds()
    }

    fn solve_seconds(&self) -> Option<f64> {
        self.inner.solve_seconds()
    }
    fn finish(&mut self) -> Result<(), LinkError> {
        self.inner.finish()
    }
}

/// Interface acceleration of the implicit iterations.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Acceleration {
    /// Constant under-relaxation: the next input is `x + omega (x_out - x)`.
    Constant {
        /// Relaxation factor.
        omega: f64,
    },
    /// Aitken's dynamic relaxation.
    Aitken {
        /// Relaxation factor of each window's first iteration.
        initial_omega: f64,
    },
    /// IQN-ILS with columns kept from the last `reuse` windows.
    IqnIls {
        /// Relaxation factor of the first iteration without columns.
        initial_omega: f64,
        /// Past windows whose columns are kept (0: this window's only).
        reuse: usize,
    },
}

/// The coupling scheme.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// One exchange per step, the fluid running on the structure's predicted motion.
    Explicit,
    /// Iterations per step until the structure's end state is a fixed point.
    Implicit(Acceleration),
}

/// How the fluid couples with its structures (the fluid input's `[coupling]`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingOptions {
    /// Explicit, or implicit with its interface acceleration.
    pub scheme: Scheme,
    /// Convergence: |residual| <= relative_tolerance * |state| + absolute_tolerance.
    pub relative_tolerance: f64,
    /// See `relative_tolerance` (nondimensional, as the interface state).
    pub absolute_tolerance: f64,
    /// Coupling iterations per window before the window counts as not converged.
    pub max_iterations: u32,
    /// A window that has not converged after `max_iterations` is tried again from its start
    /// with half the step, up to this many times, before the run stops with
    /// [`CouplingError::NotConverged`]: a fast event (a re-entrant jet crossing the bubble)
    /// can make one window's fixed point too hard to find at the step the fluid proposed. An
    /// unstable scheme is not rescued by a shorter window (the added-mass instability does not
    /// depend on the step), so the count is small.
    pub non_convergence_retries: u32,
    /// Added-mass-aware coupling: the fluid hands each structure its added-mass operator on
    /// the wetted surface with the pressures that exclude it, and the structure solves with
    /// it implicitly (stable with a light structure even with one exchange per window).
    pub added_mass: bool,
    /// Local error allowed in the structure's motion per window (nondimensional length,
    /// R_max): the gap between the structure's end-of-window displacements and their
    /// second-order extrapolation from the window's start (a third-order local error
    /// estimate) bounds the next window, so that a ringing structure is resolved in time
    /// (the fluid's own step control sees only the bubble).
    pub structure_tolerance: f64,
}

impl Default for CouplingOptions {
    fn default() -> Self {
        CouplingOptions {
            // no reuse by default: the fluid's windows change length from step to step, and
            // columns of other windows then mislead the first iterations
            scheme: Scheme::Implicit(Acceleration::IqnIls {
                initial_omega: 0.1,
                reuse: 0,
            }),
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-10,
            max_iterations: 50,
            non_convergence_retries: 2,
            added_mass: false,
            structure_tolerance: 1e-5,
        }
    }
}

/// Why a coupled run cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CouplingError {
    /// The fluid's step failed.
    #[error("{0}")]
    Fluid(#[from] SimError),
    /// A structure link failed.
    #[error("structure {name}: {source}")]
    Structure {
        /// The structure's name ([`StructureLink::name`]).
        name: String,
        /// What failed.
        source: LinkError,
    },
    /// Added-mass coupling was asked for, and a structure does not take the operator.
    #[error("structure {name}: added-mass coupling was asked for, but this structure does not take the added-mass operator (it must declare the 'added-mass' and 'accelerations' capabilities); set [coupling] added_mass = false")]
    AddedMassRefused {
        /// The structure's name.
        name: String,
    },
    /// Added-mass coupling without the structure's accelerations in the window's input.
    #[error("structure {name}: added-mass coupling needs the structure's accelerations")]
    NoAccelerations {
        /// The structure's name.
        name: String,
    },
    /// The window shrank below 1e-12 T without an acceptable one.
    #[error("coupled window {step} at t = {t:.6} T: the step fell to {dt:.3e} T without an acceptable window; last problem: {reason} ({cause})")]
    WindowUnderflow {
        /// Window index.
        step: u64,
        /// Start of the window, R_max sqrt(rho / P_o).
        t: f64,
        /// The last window length tried, R_max sqrt(rho / P_o).
        dt: f64,
        /// Why the last try was rejected.
        reason: String,
        /// A fold or a pinch of the bubble's meridian if it shows one
        /// (`Simulation::surface_diagnosis`), else the usual suspects.
        cause: String,
    },
    /// The coupling iterations did not converge, also in the halved windows.
    #[error("coupling did not converge in window {step} at t = {t:.6} T: residual {residual:.3e} after {iterations} iterations, also with the window halved {retries} times ([coupling] max_iterations, non_convergence_retries)")]
    NotConverged {
        /// Window index.
        step: u64,
        /// Start of the window, R_max sqrt(rho / P_o).
        t: f64,
        /// Iterations of the last try.
        iterations: u32,
        /// The largest residual over its convergence bound in the last iteration.
        residual: f64,
        /// Times the window was halved.
        retries: u32,
    },
    /// Explicit coupling shows the added-mass instability.
    #[error("explicit coupling diverges at t = {t:.6} T (window {step}): the interface mismatch flipped sign without decaying for {steps} windows (growth {growth:.2e}) and is {share:.2} of the interface state; this is the added-mass instability of a light structure: use implicit coupling ([coupling] scheme = \"implicit\"), or hand the structure the added-mass operator ([coupling] added_mass = true)")]
    Diverged {
        /// Window index.
        step: u64,
        /// End of the window, R_max sqrt(rho / P_o).
        t: f64,
        /// Growth of the mismatch over those windows (last over first).
        growth: f64,
        /// The last mismatch relative to the interface state.
        share: f64,
        /// Windows over which the mismatch flipped sign without decaying.
        steps: usize,
    },
}

impl CouplingError {
    /// The (nondimensional) time the error names, if it names one.
    pub fn time(&self) -> Option<f64> {
        match self {
            CouplingError::Fluid(e) => Some(e.time()),
            CouplingError::Structure { .. }
            | CouplingError::AddedMassRefused { .. }
            | CouplingError::NoAccelerations { .. } => None,
            CouplingError::WindowUnderflow { t, .. }
            | CouplingError::NotConverged { t, .. }
            | CouplingError::Diverged { t, .. } => Some(*t),
        }
    }
}

/// Motion of a coupled body over one window: cubic Hermite interpolation of the nodal
/// displacements between the start and the end state (velocities its derivative,
/// accelerations its second derivative).
#[derive(Clone, Debug)]
pub struct WindowMotion {
    /// Start of the window, R_max sqrt(rho / P_o).
    pub t0: f64,
    /// End of the window, R_max sqrt(rho / P_o).
    pub t1: f64,
    /// The state at `t0`.
    pub start: InterfaceState,
    /// The state at `t1`.
    pub end: InterfaceState,
}

/// Value, first and second derivative (in s) of the Hermite basis on [0, 1]: cubic for
/// (p0, p0', p1, p1'), quintic when the second derivatives (p0'', p1'') are given too.
fn hermite(s: f64, quintic: bool) -> [[f64; 6]; 3] {
    // coefficients of the basis polynomials in powers of s (order: p0, p0', p0'', p1'', p1', p1)
    const CUBIC: [[f64; 6]; 6] = [
        [1.0, 0.0, -3.0, 2.0, 0.0, 0.0],
        [0.0, 1.0, -2.0, 1.0, 0.0, 0.0],
        [0.0; 6],
        [0.0; 6],
        [0.0, 0.0, -1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 3.0, -2.0, 0.0, 0.0],
    ];
    const QUINTIC: [[f64; 6]; 6] = [
        [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
        [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
        [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
        [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
        [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
    ];
    let c = if quintic { &QUINTIC } else { &CUBIC };
    let mut out = [[0.0; 6]; 3];
    for (b, coef) in c.iter().enumerate() {
        let (mut v, mut d, mut dd) = (0.0, 0.0, 0.0);
        for (p, &a) in coef.iter().enumerate() {
            let pf = p as f64;
            v += a * s.powi(p as i32);
            if p >= 1 {
                d += a * pf * s.powi(p as i32 - 1);
            }
            if p >= 2 {
                dd += a * pf * (pf - 1.0) * s.powi(p as i32 - 2);
            }
        }
        out[0][b] = v;
        out[1][b] = d;
        out[2][b] = dd;
    }
    out
}

impl BodyMotion for WindowMotion {
    fn describe(&self) -> Option<crate::input::MotionInput> {
        Some(crate::input::MotionInput::Structure)
    }
    fn kinematics(&self, t: f64, g: &BodyShape) -> SurfaceKinematics {
        let h = (self.t1 - self.t0).max(1e-300);
        let s = ((t - self.t0) / h).clamp(0.0, 1.0);
        let quintic = self.start.acceleration.is_some() && self.end.acceleration.is_some();
        let basis = hermite(s, quintic);
        let mut k = SurfaceKinematics::at_rest(g);
        // the interface state is laid out as the kinematics: `dimension` components per node
        for i in 0..k.position.len() {
            let a0 = self.start.acceleration.as_ref().map_or(0.0, |a| a[i]);
            let a1 = self.end.acceleration.as_ref().map_or(0.0, |a| a[i]);
            let data = [
                self.start.displacement[i],
                h * self.start.velocity[i],
                h * h * a0,
                h * h * a1,
                h * self.end.velocity[i],
                self.end.displacement[i],
            ];
            let comb = |row: &[f64; 6]| row.iter().zip(&data).map(|(b, d)| b * d).sum::<f64>();
            let (x, v, a) = (
                comb(&basis[0]),
                comb(&basis[1]) / h,
                comb(&basis[2]) / (h * h),
            );
            k.position[i] += x;
            k.velocity[i] = v;
            k.acceleration[i] = a;
        }
        k
    }
}

/// A body of the scene whose wetted surface is moved by a structure.
pub struct CoupledBody {
    /// Index of the body in the scene (its nodes are the structure's wetted nodes).
    pub body: usize,
    /// The structure that moves it.
    pub link: Box<dyn StructureLink>,
    /// Accepted state at the start of the current window.
    pub state: InterfaceState,
    /// Estimate of the nodal accelerations at the start of the window (for the predictor).
    acceleration: Vec<f64>,
    /// IQN-ILS columns from past windows: (residual differences, output differences).
    past_columns: Vec<Vec<(Vec<f64>, Vec<f64>)>>,
    /// Explicit scheme: recent interface mismatches (output minus input) and the sizes of
    /// the interface state.
    mismatches: Vec<(Vec<f64>, f64)>,
}

impl CoupledBody {
    /// A body at rest in its reference configuration.
    /// `initial_acceleration`: the structure's nodal accelerations at t = 0 if it provides
    /// accelerations (every window is then a quintic in time), else None.
    pub fn new(
        body: usize,
        nodes: usize,
        link: Box<dyn StructureLink>,
        initial_acceleration: Option<Vec<f64>>,
    ) -> Self {
        CoupledBody {
            body,
            link,
            state: InterfaceState {
                displacement: vec![0.0; 2 * nodes],
                velocity: vec![0.0; 2 * nodes],
                acceleration: initial_acceleration.clone(),
            },
            acceleration: initial_acceleration.unwrap_or_else(|| vec![0.0; 2 * nodes]),
            past_columns: Vec::new(),
            mismatches: Vec::new(),
        }
    }

    fn predict(&self, dt: f64) -> InterfaceState {
        let s = &self.state;
        InterfaceState {
            displacement: s
                .displacement
                .iter()
                .zip(&s.velocity)
                .zip(&self.acceleration)
                .map(|((x, v), a)| x + dt * v + 0.5 * dt * dt * a)
                .collect(),
            velocity: s
                .velocity
                .iter()
                .zip(&self.acceleration)
                .map(|(v, a)| v + dt * a)
                .collect(),
            acceleration: s.acceleration.clone(),
        }
    }
}

/// Iteration counts of a coupled run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CouplingStats {
    /// Accepted windows.
    pub windows: u64,
    /// Coupling iterations of the accepted windows.
    pub iterations: u64,
    /// The most iterations in one accepted window.
    pub max_iterations: u32,
    /// Windows tried again with half the step because the coupling did not converge.
    pub non_convergence_retries: u64,
}

impl CouplingStats {
    /// Mean iterations per accepted window (0 without windows).
    pub fn mean_iterations(&self) -> f64 {
        if self.windows == 0 {
            0.0
        } else {
            self.iterations as f64 / self.windows as f64
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Least-squares solution of min |V c + r| for the columns `v` (modified Gram-Schmidt QR,
/// dropping columns that are nearly dependent on the previous ones).
fn least_squares(v: &[Vec<f64>], r: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut rr: Vec<Vec<f64>> = Vec::new();
    let mut kept = Vec::new();
    for (i, col) in v.iter().enumerate() {
        let mut w = col.clone();
        let n0 = norm(&w);
        let mut coef = Vec::with_capacity(q.len() + 1);
        for qj in &q {
            let c: f64 = qj.iter().zip(&w).map(|(a, b)| a * b).sum();
            for (x, y) in w.iter_mut().zip(qj) {
                *x -= c * y;
            }
            coef.push(c);
        }
        let nw = norm(&w);
        if nw <= 1e-10 * n0.max(1e-300) {
            continue;
        }
        for x in &mut w {
            *x /= nw;
        }
        coef.push(nw);
        q.push(w);
        rr.push(coef);
        kept.push(i);
    }
    // R c = -Q^T r
    let m = q.len();
    let rhs: Vec<f64> = q
        .iter()
        .map(|qj| -qj.iter().zip(r).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    let mut c = vec![0.0; m];
    for i in (0..m).rev() {
        let mut s = rhs[i];
        for j in i + 1..m {
            s -= rr[j][i] * c[j];
        }
        c[i] = s / rr[i][i];
    }
    (c, kept)
}

/// `x_out - x_in`, element by element: the interface residual of one iteration (or the
/// difference of two states).
fn difference(x_out: &[f64], x_in: &[f64]) -> Vec<f64> {
    x_out.iter().zip(x_in).map(|(o, i)| o - i).collect()
}

/// IQN-ILS's columns of a window's history of (input, output), oldest first: per pair of
/// successive iterations, the difference of their residuals and of their outputs.
fn iqn_columns(history: &[(Vec<f64>, Vec<f64>)]) -> Vec<(Vec<f64>, Vec<f64>)> {
    history
        .windows(2)
        .map(|w| {
            let r0 = difference(&w[0].1, &w[0].0);
            let r1 = difference(&w[1].1, &w[1].0);
            (difference(&r1, &r0), difference(&w[1].1, &w[0].1))
        })
        .collect()
}

/// The pressures at zero end-of-window acceleration, `p + S a`, that added-mass coupling
/// sends with the operator `S` (row-major, `p.len()` rows of `a.len()`), `a` the accelerations
/// the iteration's input assumed.
fn pressures_without_added_mass(p: &[f64], operator: &[f64], a: &[f64]) -> Vec<f64> {
    p.iter()
        .enumerate()
        .map(|(i, pi)| {
            let row = &operator[i * a.len()..(i + 1) * a.len()];
            pi + row.iter().zip(a).map(|(s, a)| s * a).sum::<f64>()
        })
        .collect()
}

/// Factor on the next window from the structure's local error: per body, the largest gap
/// between the end displacements and the window's first input (the predictor's second-order
/// extrapolation; the displacements lead the flat state vector), against the tolerance.
fn structure_step_factor(
    history: &[Vec<(Vec<f64>, Vec<f64>)>],
    outputs: &[InterfaceState],
    structure_tolerance: f64,
) -> f64 {
    let mut factor: f64 = 5.0;
    for (h, out) in history.iter().zip(outputs) {
        let predicted = &h[0].0[..out.displacement.len()];
        let gap = out
            .displacement
            .iter()
            .zip(predicted)
            .map(|(o, p)| (o - p).abs())
            .fold(0.0, f64::max);
        let ratio = gap / structure_tolerance;
        factor = factor.min((0.9 * ratio.max(1e-10).powf(-1.0 / 3.0)).clamp(0.2, 5.0));
    }
    factor
}

impl CoupledBody {
    /// Explicit coupling: records the window's interface mismatch (the structure's answer
    /// minus the motion the fluid ran on) and reports the added-mass instability when the
    /// mismatch has flipped sign from window to window (amplification -m_added / m) without
    /// decaying (growing, or neutral at ratio 1) for 8 windows and is a sizeable part of the
    /// interface state. A predictor error while a heavy body is set in motion keeps its sign
    /// and is not flagged.
    fn record_explicit_mismatch(
        &mut self,
        (x_in, x_out): &(Vec<f64>, Vec<f64>),
        step: u64,
        t_end: f64,
    ) -> Result<(), CouplingError> {
        self.mismatches.push((difference(x_out, x_in), norm(x_out)));
        if self.mismatches.len() > 8 {
            self.mismatches.remove(0);
        }
        let m = &self.mismatches;
        let size = |k: usize| norm(&m[k].0);
        let dot = |k: usize| -> f64 { m[k].0.iter().zip(&m[k + 1].0).map(|(a, b)| a * b).sum() };
        let stuck = m.len() == 8
            && (0..7).all(|k| size(k + 1) > 0.9 * size(k) && dot(k) < 0.0)
            && size(7) > 0.1 * m[7].1
            && size(7) > 1e-12;
        if stuck {
            return Err(CouplingError::Diverged {
                step,
                t: t_end,
                growth: size(7) / size(0).max(1e-300),
                steps: 7,
                share: size(7) / m[7].1.max(1e-300),
            });
        }
        Ok(())
    }

    /// IQN-ILS: keeps the converged window's columns for the next `reuse` windows.
    fn keep_columns(&mut self, history: &[(Vec<f64>, Vec<f64>)], reuse: usize) {
        self.past_columns.insert(0, iqn_columns(history));
        self.past_columns.truncate(reuse);
    }

    /// The next iteration's input from this window's history of (input, output), by the
    /// implicit scheme's acceleration; `omega` carries Aitken's factor between iterations.
    fn next_input(
        &self,
        acceleration: Acceleration,
        history: &[(Vec<f64>, Vec<f64>)],
        omega: &mut f64,
    ) -> Vec<f64> {
        let (x_in, x_out) = history.last().expect("history");
        let r = difference(x_out, x_in);
        let relaxed =
            |omega: f64| -> Vec<f64> { x_in.iter().zip(&r).map(|(x, r)| x + omega * r).collect() };
        match acceleration {
            Acceleration::Constant { omega } => relaxed(omega),
            Acceleration::Aitken { initial_omega } => {
                let next_omega = if history.len() < 2 {
                    initial_omega
                } else {
                    let (p_in, p_out) = &history[history.len() - 2];
                    let r0 = difference(p_out, p_in);
                    let dr = difference(&r, &r0);
                    let den: f64 = dr.iter().map(|x| x * x).sum();
                    if den > 0.0 {
                        -*omega * r0.iter().zip(&dr).map(|(a, b)| a * b).sum::<f64>() / den
                    } else {
                        *omega
                    }
                };
                *omega = next_omega;
                relaxed(next_omega)
            }
            Acceleration::IqnIls { initial_omega, .. } => {
                // columns of this window (newest first), then those of past windows
                let (mut v_cols, mut w_cols): (Vec<_>, Vec<_>) =
                    iqn_columns(history).into_iter().rev().unzip();
                for past in &self.past_columns {
                    for (v, w) in past.iter().rev() {
                        v_cols.push(v.clone());
                        w_cols.push(w.clone());
                    }
                }
                if v_cols.is_empty() {
                    relaxed(initial_omega)
                } else {
                    let (c, kept) = least_squares(&v_cols, &r);
                    let mut next = x_out.clone();
                    for (ci, &k) in c.iter().zip(&kept) {
                        for (n, w) in next.iter_mut().zip(&w_cols[k]) {
                            *n += ci * w;
                        }
                    }
                    next
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::BodyGeometry;
    use approx::assert_relative_eq;

    /// A structure of `m` wetted nodes that records what it is given and answers with
    /// displacements `0.1 * (k + 1)` and velocities `pressure_k` on node `k` (both components),
    /// accelerations the row sums of the operator.
    struct Recorder {
        m: usize,
        pressures: Vec<f64>,
        operator: Vec<f64>,
    }

    impl Recorder {
        fn reply(&mut self, p: &[f64], s: Option<&[f64]>) -> Result<InterfaceState, LinkError> {
            assert_eq!(p.len(), self.m);
            self.pressures = p.to_vec();
            self.operator = s.map(<[f64]>::to_vec).unwrap_or_default();
            let two = |f: &dyn Fn(usize) -> f64| (0..2 * self.m).map(|i| f(i / 2)).collect();
            Ok(InterfaceState {
                displacement: two(&|k| 0.1 * (k + 1) as f64),
                velocity: two(&|k| p[k]),
                acceleration: s
                    .map(|s| two(&|k| s[k * 2 * self.m..(k + 1) * 2 * self.m].iter().sum())),
            })
        }
    }

    impl StructureLink for std::rc::Rc<std::cell::RefCell<Recorder>> {
        fn initialize(
            &mut self,
            p: &[f64],
            s: Option<&[f64]>,
        ) -> Result<InterfaceState, LinkError> {
            self.borrow_mut().reply(p, s)
        }
        fn advance(
            &mut self,
            _: u64,
            _: f64,
            _: f64,
            _: u32,
            p: &[f64],
            s: Option<&[f64]>,
        ) -> Result<InterfaceState, LinkError> {
            self.borrow_mut().reply(p, s)
        }
        fn accepts_added_mass(&self) -> bool {
            true
        }
        fn accept(&mut self, _: u64) -> Result<(), LinkError> {
            Ok(())
        }
        fn name(&self) -> String {
            "recorder".into()
        }
    }

    #[test]
    fn subset_link_restricts_loads_and_operator_and_spreads_the_reply() {
        let inner = std::rc::Rc::new(std::cell::RefCell::new(Recorder {
            m: 2,
            pressures: Vec::new(),
            operator: Vec::new(),
        }));
        // body of 4 nodes; the structure moves nodes 3 and 1, in that order
        let mut link = SubsetLink::new(Box::new(inner.clone()), vec![3, 1], 4).unwrap();
        let p = [10.0, 11.0, 12.0, 13.0];
        // operator entry (i, j, c) = 100 i + 10 j + c
        let op: Vec<f64> = (0..4)
            .flat_map(|i| {
                (0..4).flat_map(move |j| (0..2).map(move |c| (100 * i + 10 * j + c) as f64))
            })
            .collect();
        let out = link.advance(1, 0.0, 0.1, 0, &p, Some(&op)).unwrap();
        let rec = inner.borrow();
        assert_eq!(rec.pressures, [13.0, 11.0]);
        // rows 3, 1; columns (3, r), (3, z), (1, r), (1, z)
        assert_eq!(
            rec.operator,
            [330.0, 331.0, 310.0, 311.0, 130.0, 131.0, 110.0, 111.0]
        );
        assert_eq!(out.displacement, [0.0, 0.0, 0.2, 0.2, 0.0, 0.0, 0.1, 0.1]);
        assert_eq!(out.velocity, [0.0, 0.0, 11.0, 11.0, 0.0, 0.0, 13.0, 13.0]);
        let a = out.acceleration.unwrap();
        assert_eq!(a, [0.0, 0.0, 482.0, 482.0, 0.0, 0.0, 1282.0, 1282.0]);
        drop(rec);
        // without an operator, none goes along
        let out = link.initialize(&p, None).unwrap();
        assert!(inner.borrow().operator.is_empty() && out.acceleration.is_none());
        // a node twice, or out of range, is refused
        assert!(SubsetLink::new(Box::new(inner.clone()), vec![1, 1], 4).is_err());
        assert!(SubsetLink::new(Box::new(inner), vec![4], 4).is_err());
    }

    #[test]
    fn least_squares_solves_a_consistent_system_and_drops_dependent_columns() {
        let v = vec![
            vec![1.0, 0.0, 0.0],
            vec![1.0, 1.0, 0.0],
            vec![2.0, 1.0, 0.0],
        ];
        let r = vec![-3.0, -2.0, 0.0];
        let (c, kept) = least_squares(&v, &r);
        assert_eq!(kept, vec![0, 1]);
        // 1 * c0 + 1 * c1 = 3, c1 = 2
        assert_relative_eq!(c[0], 1.0, epsilon = 1e-12);
        assert_relative_eq!(c[1], 2.0, epsilon = 1e-12);
    }

    #[test]
    fn window_motion_interpolates_end_states_and_is_consistent() {
        let g = BodyShape::Meridian(BodyGeometry {
            r: vec![0.0, 1.0, 0.0],
            z: vec![1.0, 0.0, -1.0],
            corners: vec![],
        });
        let m = WindowMotion {
            t0: 1.0,
            t1: 1.5,
            start: InterfaceState {
                displacement: vec![0.0, 0.1, 0.0, 0.1, 0.0, 0.1],
                velocity: vec![0.0, 2.0, 0.0, 2.0, 0.0, 2.0],
                acceleration: None,
            },
            end: InterfaceState {
                displacement: vec![0.0, 1.2, 0.0, 1.2, 0.0, 1.2],
                velocity: vec![0.0, 2.4, 0.0, 2.4, 0.0, 2.4],
                acceleration: None,
            },
        };
        let k0 = m.kinematics(1.0, &g);
        let k1 = m.kinematics(1.5, &g);
        assert_relative_eq!(k0.position[1], 1.1, epsilon = 1e-14);
        assert_relative_eq!(k1.position[5], 0.2, epsilon = 1e-14);
        assert_relative_eq!(k0.velocity[3], 2.0, epsilon = 1e-12);
        assert_relative_eq!(k1.velocity[3], 2.4, epsilon = 1e-12);
        // velocity is the derivative of position
        let (a, b) = (m.kinematics(1.2, &g), m.kinematics(1.2 + 1e-6, &g));
        assert_relative_eq!(
            (b.position[1] - a.position[1]) / 1e-6,
            a.velocity[1],
            max_relative = 1e-5
        );
        assert_relative_eq!(
            (b.velocity[1] - a.velocity[1]) / 1e-6,
            a.acceleration[1],
            max_relative = 1e-4
        );
        // quintic: reproduces the end accelerations and constant acceleration exactly
        let (x0, v0, acc) = (0.3, -1.0, 2.5);
        let at = |t: f64| InterfaceState {
            displacement: vec![0.0, x0 + v0 * t + 0.5 * acc * t * t],
            velocity: vec![0.0, v0 + acc * t],
            acceleration: Some(vec![0.0, acc]),
        };
        let g1 = BodyShape::Meridian(BodyGeometry {
            r: vec![0.0],
            z: vec![0.0],
            corners: vec![],
        });
        let q = WindowMotion {
            t0: 0.0,
            t1: 0.4,
            start: at(0.0),
            end: at(0.4),
        };
        for t in [0.0, 0.13, 0.4] {
            let k = q.kinematics(t, &g1);
            assert_relative_eq!(
                k.position[1],
                x0 + v0 * t + 0.5 * acc * t * t,
                epsilon = 1e-13
            );
            assert_relative_eq!(k.velocity[1], v0 + acc * t, epsilon = 1e-12);
            assert_relative_eq!(k.acceleration[1], acc, epsilon = 1e-11);
        }
    }
}
