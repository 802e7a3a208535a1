//! Test helpers shared by the crate's tests, benchmark and test peer binary: meshes, a
//! deterministic echo solver, bit-pattern loads and unique per-run settings. Public so that
//! other crates' tests can use the same peers; not meant for production runs.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use crate::ipc::IpcConfig;
use crate::solver::{Kinematics, SolverError, StepInput, StructureSolver};
use crate::{GeometryKind, SymmetryPlane, WettedSurface, CAP_CHECKPOINT, CAP_TRACTIONS};

/// An axisymmetric meridian of `n` nodes (a quarter circle of radius 1 m), with segments.
pub fn axisymmetric_arc(n: usize) -> WettedSurface {
    let mut coords = Vec::with_capacity(2 * n);
    for i in 0..n {
        let t = if n > 1 {
            i as f64 / (n - 1) as f64
        } else {
            0.0
        } * std::f64::consts::FRAC_PI_2;
        coords.extend_from_slice(&[t.sin(), t.cos()]);
    }
    let segments = (0..n.saturating_sub(1) as u32)
        .flat_map(|i| [i, i + 1])
        .collect();
    WettedSurface {
        geometry: GeometryKind::Axisymmetric,
        symmetry_planes: vec![],
        node_coordinates_m: coords,
        segments,
        triangles: vec![],
        quads: vec![],
        structure_node: (0..n as u64).map(|i| 1000 + i).collect(),
    }
}

/// A triangulated sphere of radius `radius` m: an icosahedron refined `levels` times (each
/// level splits every triangle into four and projects the new nodes on the sphere), with
/// outward (counter-clockwise seen from outside) triangles.
pub fn icosphere(radius: f64, levels: u32) -> WettedSurface {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut tri: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let norm = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    for v in p.iter_mut() {
        *v = norm(*v);
    }
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(tri.len() * 4);
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<[f64; 3]>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let (x, y) = (p[a as usize], p[b as usize]);
                p.push(norm([x[0] + y[0], x[1] + y[1], x[2] + y[2]]));
                (p.len() - 1) as u32
            })
        };
        for [a, b, c] in tri {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tri = next;
    }
    WettedSurface {
        geometry: GeometryKind::ThreeDimensional,
        symmetry_planes: vec![SymmetryPlane::X, SymmetryPlane::Y],
        node_coordinates_m: p.iter().flat_map(|v| v.map(|x| x * radius)).collect(),
        segments: vec![],
        triangles: tri.into_iter().flatten().collect(),
        quads: vec![],
        structure_node: (0..p.len() as u64).collect(),
    }
}

/// `n` loads with arbitrary bit patterns (NaNs, subnormals, infinities included), so that a
/// transport that changes one bit is caught; `seed` varies them per step.
pub fn bit_pattern_loads(n: usize, seed: u64) -> Vec<f64> {
    (0..n as u64)
        .map(|i| {
            let mut z = i
                .wrapping_add(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15))
                .wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            f64::from_bits(z ^ (z >> 31))
        })
        .collect()
}

/// The reply the [`EchoSolver`] gives for pressure loads `p` on an axisymmetric surface:
/// displacements `(p, -p)` and velocities `(-p, p)` per node (sign flips only, so exact for
/// every bit pattern), accelerations `(p, p)` if enabled.
pub fn echo_expected(p: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let d = p.iter().flat_map(|&x| [x, -x]).collect();
    let v = p.iter().flat_map(|&x| [-x, x]).collect();
    let a = p.iter().flat_map(|&x| [x, x]).collect();
    (d, v, a)
}

/// How the [`EchoSolver`] behaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EchoMode {
    /// Answer every step.
    Echo,
    /// Sleep forever at step `at` (alive but hung).
    HangAt(u64),
    /// Fail (error reply) at step `at`.
    FailAt(u64),
    /// Reply a NaN velocity (the last wetted node's last component) at step `at`.
    NanAt(u64),
}

/// Puts the NaN of [`EchoMode::NanAt`] into a reply.
pub fn poison_reply(out: &mut Kinematics<'_>) {
    if let Some(v) = out.velocities.last_mut() {
        *v = f64::NAN;
    }
}

/// A deterministic solver for transport tests: replies are sign flips of the loads (see
/// [`echo_expected`]); with checkpoints it adds a per-window counter that restore rolls back,
/// so the checkpoint semantics are visible in the replies.
#[derive(Clone, Debug)]
pub struct EchoSolver {
    /// The surface announced.
    pub surface: WettedSurface,
    /// Whether replies carry accelerations.
    pub accelerations: bool,
    /// Behaviour.
    pub mode: EchoMode,
    /// Advances performed (not rolled back by restore).
    pub advances: u64,
    /// State that restore rolls back: advances counted from the start, minus those undone.
    pub counter: u64,
    saved: u64,
    /// Steps reported converged.
    pub converged: Vec<u64>,
    /// Add `counter` to the displacements (makes checkpoints visible; breaks the
    /// pure echo).
    pub count_in_reply: bool,
    /// Initial-loads requests answered (they reply with the echo of the loads and the current
    /// counter, without counting an advance).
    pub initial_loads: u64,
}

impl EchoSolver {
    /// An echo solver on `surface`.
    pub fn new(surface: WettedSurface) -> Self {
        Self {
            surface,
            accelerations: false,
            mode: EchoMode::Echo,
            advances: 0,
            counter: 0,
            saved: 0,
            converged: vec![],
            count_in_reply: false,
            initial_loads: 0,
        }
    }

    fn write(&self, input: &StepInput<'_>, out: &mut Kinematics<'_>) {
        let d = self.surface.geometry.dimension();
        let c = input.components;
        let n = self.surface.node_count();
        let extra = if self.count_in_reply {
            self.counter as f64
        } else {
            0.0
        };
        for i in 0..n {
            for k in 0..d {
                // Component k of node i follows load component min(k, c-1), sign (-1)^k.
                let x = input.loads[i * c + k.min(c - 1)];
                let s = if k & 1 == 0 { x } else { -x };
                out.displacements[i * d + k] = if extra != 0.0 { s + extra } else { s };
                out.velocities[i * d + k] = -s;
                if let Some(a) = out.accelerations.as_deref_mut() {
                    a[i * d + k] = x;
                }
            }
        }
    }
}

impl StructureSolver for EchoSolver {
    fn wetted_surface(&self) -> WettedSurface {
        self.surface.clone()
    }

    fn provides_accelerations(&self) -> bool {
        self.accelerations
    }

    fn capabilities(&self) -> Vec<String> {
        vec![CAP_CHECKPOINT.into(), CAP_TRACTIONS.into()]
    }

    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        match self.mode {
            EchoMode::HangAt(s) if s == input.step => loop {
                std::thread::sleep(Duration::from_secs(3600));
            },
            EchoMode::FailAt(s) if s == input.step => {
                return Err(format!("scripted failure at step {s}").into());
            }
            _ => {}
        }
        self.advances += 1;
        self.counter += 1;
        self.write(input, out);
        if self.mode == EchoMode::NanAt(input.step) {
            poison_reply(out);
        }
        Ok(())
    }

    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        self.initial_loads += 1;
        self.write(input, out);
        Ok(())
    }

    fn checkpoint(&mut self) -> Result<(), SolverError> {
        self.saved = self.counter;
        Ok(())
    }

    fn restore(&mut self) -> Result<(), SolverError> {
        self.counter = self.saved;
        Ok(())
    }

    fn converged(&mut self, step: u64) -> Result<(), SolverError> {
        self.converged.push(step);
        Ok(())
    }
}

/// A per-test run: a domain prefix and service base unique to this process and call
/// (`<tag>_<pid>_<counter>`), short slices and timeouts suited to tests.
pub fn unique_ipc_config(tag: &str) -> IpcConfig {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let id = format!("{tag}_{}_{k}", std::process::id());
    let mut cfg = IpcConfig::new(format!("bfsit_{id}_"), format!("bubblefsi-test/{id}"));
    cfg.slice = Duration::from_millis(20);
    cfg.step_timeout = Duration::from_secs(30);
    cfg.connect_timeout = Duration::from_secs(20);
    cfg.idle_timeout = Some(Duration::from_secs(60));
    cfg
}
