//! Time stepping of the bubble: Lagrangian nodes, Dirichlet potential updated by the unsteady
//! Bernoulli equation, adaptive Dormand-Prince 5(4) steps, node redistribution, the auxiliary
//! solve for the time derivative of the potential (body pressures, added mass), diagnostics and
//! the detection of jet impact.

use crate::bem::{assemble, potential_at, MixedSystem, Operators, SolveError, StaticBlocks, Wall};
use crate::mesh::{point_segment_distance, BoundaryKind, Geometry, GeometryError, Piece, Topology};
use crate::ode::{A, B4, B5, C};
use crate::scene::{BodyMotion, Kinematics, ProbeLocation, Scene};
use crate::spline;
use std::f64::consts::PI;

/// Why a run cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("at t = {t:.6} T: {source}")]
    Geometry { t: f64, source: GeometryError },
    #[error("at t = {t:.6} T: {source}")]
    Solve { t: f64, source: SolveError },
    #[error("non-finite value (NaN or infinity) in the solution at t = {t:.6} T, node {node}")]
    NotFinite { t: f64, node: usize },
    #[error(
        "time step underflow at t = {t:.6} T (dt = {dt:.3e} T): {surface}; last problem: {reason}"
    )]
    StepUnderflow {
        t: f64,
        dt: f64,
        /// What the bubble's meridian shows (`Simulation::surface_diagnosis`).
        surface: String,
        reason: String,
    },
    #[error("maximum number of steps ({steps}) reached at t = {t:.6} T")]
    MaxSteps { steps: usize, t: f64 },
    #[error("the bubble volume became non-positive at t = {t:.6} T")]
    Volume { t: f64 },
}

impl SimError {
    /// The (nondimensional) time the error names.
    pub fn time(&self) -> f64 {
        match self {
            SimError::Geometry { t, .. }
            | SimError::Solve { t, .. }
            | SimError::NotFinite { t, .. }
            | SimError::StepUnderflow { t, .. }
            | SimError::MaxSteps { t, .. }
            | SimError::Volume { t } => *t,
        }
    }
}

/// A discrete event that ends the first-cycle simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The re-entrant jet meets the far side of the bubble (axial gap closed).
    JetImpact {
        time: f64,
        /// Speed of the jet tip at impact.
        jet_speed: f64,
        /// Potential at the jet tip minus potential at the impact point.
        circulation: f64,
        /// 0: the jet comes from the top pole (downwards), 1: from the bottom pole.
        from_bottom: bool,
    },
    /// The bubble surface touched the wall or a body.
    Contact { time: f64, what: String },
    /// An interior node reached the axis (pinch-off of a neck).
    PinchOff { time: f64, node: usize },
}

/// The state the integrator carries, with everything solved at it.
pub struct Snapshot {
    pub t: f64,
    pub geom: Geometry,
    pub ops: Operators,
    pub system: MixedSystem,
    /// Potential at every node.
    pub phi: Vec<f64>,
    /// Normal velocity per piece (piece-local nodes).
    pub psi: Vec<Vec<f64>>,
    /// Velocity of the bubble nodes.
    pub ur: Vec<f64>,
    pub uz: Vec<f64>,
    /// D phi / D t on the bubble nodes.
    pub dphidt: Vec<f64>,
    pub volume: f64,
    pub area: f64,
    pub gas_pressure: f64,
    /// Kinematics of each body at t.
    pub bodies: Vec<Kinematics>,
}

/// A Dormand-Prince attempt that has not been committed.
pub struct Attempt {
    pub dt: f64,
    y: Vec<f64>,
    k_end: Vec<f64>,
    pub snap: Snapshot,
    /// Local error over the tolerance (accepted when <= 1).
    pub error: f64,
}

/// Per-step diagnostics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    pub t: f64,
    pub dt: f64,
    pub volume: f64,
    /// dV/dt, the flux of the normal velocity through the bubble surface.
    pub volume_rate: f64,
    pub equivalent_radius: f64,
    pub z_top: f64,
    pub z_bottom: f64,
    pub uz_top: f64,
    pub uz_bottom: f64,
    pub phi_top: f64,
    pub phi_bottom: f64,
    /// Axial Kelvin impulse, integral of phi n_z over the bubble with n into the bubble.
    pub kelvin_impulse_z: f64,
    pub kinetic_energy: f64,
    /// (1 - p_v) V: work against the ambient pressure less the vapour's.
    pub ambient_work: f64,
    pub gas_energy: f64,
    pub surface_energy: f64,
    pub gravity_energy: f64,
    /// Work done on the liquid by moving bodies since t = 0.
    pub body_work: f64,
    pub total_energy: f64,
    /// Largest deviation of the node distances from the centroid, relative to R_eq (0 for a
    /// sphere).
    pub sphericity_error: f64,
    pub gas_pressure: f64,
    pub probe_pressures: Vec<f64>,
}

/// Pressures (nondimensional) on the bodies' nodes and at the liquid probes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pressures {
    /// Per body, per node.
    pub bodies: Vec<Vec<f64>>,
    pub probes: Vec<f64>,
    /// Axial force on each body (from the liquid).
    pub forces_z: Vec<f64>,
    /// Power delivered to the liquid by each body.
    pub powers: Vec<f64>,
}

/// The fixed part of a simulation: the scene and everything derived from it once.
struct Model {
    scene: Scene,
    topology: Topology,
    n_bubble: usize,
    body_offsets: Vec<usize>,
    initial_volume: f64,
    /// Operator blocks between fixed bodies, computed once.
    static_blocks: Option<StaticBlocks>,
}

/// A running simulation.
pub struct Simulation {
    model: Model,
    /// Bubble state: r (n), z (n), phi (n).
    y: Vec<f64>,
    k0: Vec<f64>,
    snap: Snapshot,
    dt: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub redistributions: usize,
    body_work: f64,
    last_power: f64,
    last_dt: f64,
    initial_energy: f64,
    pressures: Option<Pressures>,
}

impl Model {
    /// Node positions of all surfaces and the bodies' kinematics at (t, y).
    fn positions(&self, t: f64, y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<Kinematics>) {
        let nb = self.n_bubble;
        let nn = self.topology.n_nodes;
        let mut r = vec![0.0; nn];
        let mut z = vec![0.0; nn];
        r[..nb].copy_from_slice(&y[..nb]);
        z[..nb].copy_from_slice(&y[nb..2 * nb]);
        let mut kin = Vec::with_capacity(self.scene.bodies.len());
        for (bi, body) in self.scene.bodies.iter().enumerate() {
            let k = body.motion.kinematics(t, &body.geometry);
            let off = self.body_offsets[bi];
            r[off..off + k.r.len()].copy_from_slice(&k.r);
            z[off..off + k.z.len()].copy_from_slice(&k.z);
            kin.push(k);
        }
        (r, z, kin)
    }

    /// Solves the boundary-value problem at (t, y) and returns dy/dt.
    fn evaluate(&self, t: f64, y: &[f64]) -> Result<(Vec<f64>, Snapshot), SimError> {
        let nb = self.n_bubble;
        let sc = &self.scene;
        let nn = self.topology.n_nodes;
        let (r, z, kin) = self.positions(t, y);
        for (i, v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(SimError::NotFinite { t, node: i % nb });
            }
        }
        let geom = Geometry::new(
            &self.topology,
            &r,
            &z,
            sc.numerics.quadrature.regular_points,
        )
        .map_err(|source| SimError::Geometry { t, source })?;
        let ops = assemble(
            &geom,
            sc.wall,
            &sc.numerics.quadrature,
            self.static_blocks.as_ref(),
        );
        let system = MixedSystem::new(&ops, &geom, &self.topology);
        let mut phi = vec![0.0; nn];
        phi[..nb].copy_from_slice(&y[2 * nb..]);
        let mut psi: Vec<Vec<f64>> = geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
        for (p, piece) in geom.pieces.iter().enumerate() {
            if piece.surface == 0 {
                continue;
            }
            let bi = piece.surface - 1;
            let off = self.body_offsets[bi];
            for j in 0..piece.len() {
                let f = piece.node_frame(j);
                let g = piece.node(j) - off;
                psi[p][j] = kin[bi].vr[g] * f.nr + kin[bi].vz[g] * f.nz;
            }
        }
        system
            .solve(&ops, &geom, &mut phi, &mut psi)
            .map_err(|source| SimError::Solve { t, source })?;

        // bubble kinematics
        let bp = &geom.pieces[0];
        let phib = &phi[..nb];
        let mphi = bp.even.second_derivatives(phib);
        let volume = bp.integrate(6, |p, jac, _, _| PI * p.r * p.r * p.nr * jac);
        if volume.is_nan() || volume <= 0.0 {
            return Err(SimError::Volume { t });
        }
        let area = bp.integrate(6, |p, jac, _, _| 2.0 * PI * p.r * jac);
        let b = &sc.bubble;
        let gas_pressure = b.strength * (self.initial_volume / volume).powf(b.polytropic_index);
        let mut dy = vec![0.0; 3 * nb];
        let mut ur = vec![0.0; nb];
        let mut uz = vec![0.0; nb];
        let mut dphidt = vec![0.0; nb];
        let zref = b.center_z;
        for j in 0..nb {
            let f = bp.node_frame(j);
            let (phis, _) = bp.arc_derivatives(phib, &mphi, j);
            let ps = psi[0][j];
            let (mut vr, mut vz) = (ps * f.nr + phis * f.tr, ps * f.nz + phis * f.tz);
            let pole = j == 0 || j == nb - 1;
            if pole {
                vr = 0.0;
                // a pole touching the wall is a contact point: the wall allows no normal motion
                if sc.wall == Wall::PlaneZ0 && f.z.abs() <= 1e-12 {
                    vz = 0.0;
                }
            }
            let curvature = if pole {
                2.0 * f.meridional_curvature
            } else {
                f.meridional_curvature + f.nr / f.r
            };
            let p_liquid = b.vapour_pressure + gas_pressure - b.surface_tension * curvature;
            let u2 = vr * vr + vz * vz;
            let d = 1.0 + 0.5 * u2 - p_liquid - sc.gravity * (f.z - zref);
            ur[j] = vr;
            uz[j] = vz;
            dphidt[j] = d;
            dy[j] = vr;
            dy[nb + j] = vz;
            dy[2 * nb + j] = d;
        }
        for (j, v) in dy.iter().enumerate() {
            if !v.is_finite() {
                return Err(SimError::NotFinite { t, node: j % nb });
            }
        }
        let snap = Snapshot {
            t,
            geom,
            ops,
            system,
            phi,
            psi,
            ur,
            uz,
            dphidt,
            volume,
            area,
            gas_pressure,
            bodies: kin,
        };
        Ok((dy, snap))
    }
    /// Solves for phi_t (the Eulerian time derivative of the potential) with the factorised
    /// operator, then forms p = 1 - delta^2 (z - z_c) - phi_t - |grad phi|^2 / 2.
    fn pressures(&self, s: &Snapshot) -> Result<Pressures, SimError> {
        let sc = &self.scene;
        let nb = self.n_bubble;
        let nn = self.topology.n_nodes;
        let mut phit = vec![0.0; nn];
        for j in 0..nb {
            let u2 = s.ur[j] * s.ur[j] + s.uz[j] * s.uz[j];
            phit[j] = s.dphidt[j] - u2;
        }
        let mut psit: Vec<Vec<f64>> = s.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
        // per piece, per local node: (p without phi_t, i.e. 1 - gz - |grad phi|^2/2)
        let mut base: Vec<Vec<f64>> = s.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
        for (p, piece) in s.geom.pieces.iter().enumerate() {
            if piece.surface == 0 {
                continue;
            }
            let bi = piece.surface - 1;
            let off = self.body_offsets[bi];
            let kin = &s.bodies[bi];
            let phil: Vec<f64> = (0..piece.len()).map(|j| s.phi[piece.node(j)]).collect();
            let mphi = piece.even.second_derivatives(&phil);
            let mpsi = piece.even.second_derivatives(&s.psi[p]);
            let vrl: Vec<f64> = (0..piece.len())
                .map(|j| kin.vr[piece.node(j) - off])
                .collect();
            let vzl: Vec<f64> = (0..piece.len())
                .map(|j| kin.vz[piece.node(j) - off])
                .collect();
            let mvr = piece.odd.second_derivatives(&vrl);
            let mvz = piece.even.second_derivatives(&vzl);
            for j in 0..piece.len() {
                let f = piece.node_frame(j);
                let g = piece.node(j) - off;
                let (phis, phiss) = piece.arc_derivatives(&phil, &mphi, j);
                let (psis, _) = piece.arc_derivatives(&s.psi[p], &mpsi, j);
                let ps = s.psi[p][j];
                let kappa = f.meridional_curvature;
                let htt = phiss + kappa * ps;
                let hnt = psis - kappa * phis;
                let hqq = if f.r > 1e-12 {
                    (f.tr * phis + f.nr * ps) / f.r
                } else {
                    htt
                };
                let hnn = -htt - hqq;
                let (vr, vz) = (kin.vr[g], kin.vz[g]);
                let vt = vr * f.tr + vz * f.tz;
                let vn = vr * f.nr + vz * f.nz;
                let an = kin.ar[g] * f.nr + kin.az[g] * f.nz;
                let (dvr, _) = piece.arc_derivatives(&vrl, &mvr, j);
                let (dvz, _) = piece.arc_derivatives(&vzl, &mvz, j);
                let n_dot_vs = dvr * f.nr + dvz * f.nz;
                // d/dt (v . n) following the surface = a . n + v . ndot, ndot = -(n . v_s) t
                psit[p][j] = an - n_dot_vs * (vt - phis) - (vt * hnt + vn * hnn);
                base[p][j] = sc.hydrostatic_pressure(f.z) - 0.5 * (phis * phis + ps * ps);
            }
        }
        s.system
            .solve(&s.ops, &s.geom, &mut phit, &mut psit)
            .map_err(|source| SimError::Solve { t: s.t, source })?;
        let mut bodies: Vec<Vec<f64>> = sc
            .bodies
            .iter()
            .map(|b| vec![0.0; b.geometry.len()])
            .collect();
        let mut counts: Vec<Vec<f64>> = bodies.clone();
        let mut forces_z = vec![0.0; sc.bodies.len()];
        let mut powers = vec![0.0; sc.bodies.len()];
        for (p, piece) in s.geom.pieces.iter().enumerate() {
            if piece.surface == 0 {
                continue;
            }
            let bi = piece.surface - 1;
            let off = self.body_offsets[bi];
            let pl: Vec<f64> = (0..piece.len())
                .map(|j| base[p][j] - phit[piece.node(j)])
                .collect();
            for j in 0..piece.len() {
                bodies[bi][piece.node(j) - off] += pl[j];
                counts[bi][piece.node(j) - off] += 1.0;
            }
            // force and power by spline quadrature of the pressure over the piece
            let mp = piece.even.second_derivatives(&pl);
            let kin = &s.bodies[bi];
            let vzl: Vec<f64> = (0..piece.len())
                .map(|j| kin.vz[piece.node(j) - off])
                .collect();
            let vrl: Vec<f64> = (0..piece.len())
                .map(|j| kin.vr[piece.node(j) - off])
                .collect();
            let mvz = piece.even.second_derivatives(&vzl);
            let mvr = piece.odd.second_derivatives(&vrl);
            forces_z[bi] -= piece.integrate(6, |src, jac, k, t| {
                let (pv, _, _) = spline::eval(&pl, &mp, k, t, piece.even.h(k));
                2.0 * PI * pv * src.nz * src.r * jac
            });
            powers[bi] += piece.integrate(6, |src, jac, k, t| {
                let h = piece.even.h(k);
                let (pv, _, _) = spline::eval(&pl, &mp, k, t, h);
                let (vz, _, _) = spline::eval(&vzl, &mvz, k, t, h);
                let (vr, _, _) = spline::eval(&vrl, &mvr, k, t, h);
                2.0 * PI * pv * (vr * src.nr + vz * src.nz) * src.r * jac
            });
        }
        for (b, c) in bodies.iter_mut().zip(&counts) {
            for (v, n) in b.iter_mut().zip(c) {
                *v /= n.max(1.0);
            }
        }
        let mut probes = Vec::with_capacity(sc.probes.len());
        for probe in &sc.probes {
            let v = match probe.location {
                ProbeLocation::BodyNode { body, node } => bodies[body][node],
                ProbeLocation::Liquid { r, z } => {
                    let q = &sc.numerics.quadrature;
                    let wall = self.scene.wall;
                    let pt = potential_at(&s.geom, wall, q, (r, z), &phit, &psit);
                    let d = 1e-4;
                    let f = |x: (f64, f64)| potential_at(&s.geom, wall, q, x, &s.phi, &s.psi);
                    let dz = (f((r, z + d)) - f((r, z - d))) / (2.0 * d);
                    let dr = if r > d {
                        (f((r + d, z)) - f((r - d, z))) / (2.0 * d)
                    } else {
                        0.0
                    };
                    sc.hydrostatic_pressure(z) - pt - 0.5 * (dr * dr + dz * dz)
                }
            };
            probes.push(v);
        }
        Ok(Pressures {
            bodies,
            probes,
            forces_z,
            powers,
        })
    }
}

impl Model {
    /// The liquid's added-mass operator on body `b`'s nodes at snapshot `s`: the sensitivity
    /// of minus the nodal pressures to the nodal accelerations, `S[i][2 j + c] = d phi_t_i /
    /// d a_{j,c}` (c = 0 radial, 1 axial), row-major, `n` rows by `2 n` columns for the body's
    /// `n` nodes (nondimensional, rho R_max). The pressures are `p = p_rest - S a`, with
    /// `p_rest` the pressure at zero body acceleration; the bubble surface is held at
    /// phi_t = 0 (its phi_t does not depend on the body's acceleration). One solve with the
    /// factorised operator per column.
    fn added_mass_operator(&self, s: &Snapshot, b: usize) -> Result<Vec<f64>, SimError> {
        let nn = self.topology.n_nodes;
        let off = self.body_offsets[b];
        let n = self.scene.bodies[b].geometry.len();
        let mut out = vec![0.0; n * 2 * n];
        for g in 0..n {
            for c in 0..2 {
                let mut phit = vec![0.0; nn];
                let mut psit: Vec<Vec<f64>> =
                    s.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
                for (p, piece) in s.geom.pieces.iter().enumerate() {
                    if piece.surface != b + 1 {
                        continue;
                    }
                    for j in 0..piece.len() {
                        if piece.node(j) - off == g {
                            let f = piece.node_frame(j);
                            psit[p][j] = if c == 0 { f.nr } else { f.nz };
                        }
                    }
                }
                s.system
                    .solve(&s.ops, &s.geom, &mut phit, &mut psit)
                    .map_err(|source| SimError::Solve { t: s.t, source })?;
                for i in 0..n {
                    out[i * 2 * n + 2 * g + c] = phit[off + i];
                }
            }
        }
        Ok(out)
    }
}

impl Simulation {
    pub fn new(scene: Scene) -> Result<Self, SimError> {
        let b = &scene.bubble;
        let nb = b.segments + 1;
        let mut topology = Topology::default();
        topology.push_surface("bubble", BoundaryKind::Dirichlet, nb, &[]);
        let mut body_offsets = Vec::new();
        for body in &scene.bodies {
            body_offsets.push(topology.n_nodes);
            topology.push_surface(
                &body.name,
                BoundaryKind::Neumann,
                body.geometry.len(),
                &body.geometry.corners,
            );
        }
        let mut y = vec![0.0; 3 * nb];
        for i in 0..nb {
            let th = PI * i as f64 / b.segments as f64;
            y[i] = if i == 0 || i == nb - 1 {
                0.0
            } else {
                b.initial_radius * th.sin()
            };
            y[nb + i] = b.center_z + b.initial_radius * th.cos();
            y[2 * nb + i] = b.initial_potential;
        }
        let initial_volume = 4.0 / 3.0 * PI * b.initial_radius.powi(3);
        let dt = scene.numerics.dt_initial;
        let mut model = Model {
            scene,
            topology,
            n_bubble: nb,
            body_offsets,
            initial_volume,
            static_blocks: None,
        };
        if model.scene.bodies.iter().any(|b| b.motion.is_fixed()) {
            let (r, z, _) = model.positions(0.0, &y);
            let geom = Geometry::new(
                &model.topology,
                &r,
                &z,
                model.scene.numerics.quadrature.regular_points,
            )
            .map_err(|source| SimError::Geometry { t: 0.0, source })?;
            let static_pieces: Vec<bool> = geom
                .pieces
                .iter()
                .map(|p| p.surface > 0 && model.scene.bodies[p.surface - 1].motion.is_fixed())
                .collect();
            model.static_blocks = Some(StaticBlocks::compute(
                &geom,
                model.scene.wall,
                &model.scene.numerics.quadrature,
                &static_pieces,
            ));
        }
        let (k0, snap) = model.evaluate(0.0, &y)?;
        let mut sim = Simulation {
            model,
            y,
            k0,
            snap,
            dt,
            steps: 0,
            rejected_steps: 0,
            redistributions: 0,
            body_work: 0.0,
            last_power: 0.0,
            last_dt: 0.0,
            initial_energy: 0.0,
            pressures: None,
        };
        sim.refresh_pressures()?;
        sim.last_power = sim
            .pressures
            .as_ref()
            .map(|p| p.powers.iter().sum())
            .unwrap_or(0.0);
        sim.initial_energy = sim.diagnostics().total_energy;
        Ok(sim)
    }

    /// The scene being simulated.
    pub fn scene(&self) -> &Scene {
        &self.model.scene
    }

    pub fn time(&self) -> f64 {
        self.snap.t
    }

    pub fn snapshot(&self) -> &Snapshot {
        &self.snap
    }

    pub fn topology(&self) -> &Topology {
        &self.model.topology
    }

    pub fn n_bubble(&self) -> usize {
        self.model.n_bubble
    }

    /// Global node id of node `j` of body `b`.
    pub fn body_node(&self, b: usize, j: usize) -> usize {
        self.model.body_offsets[b] + j
    }

    /// Total number of boundary nodes.
    pub fn n_nodes(&self) -> usize {
        self.model.topology.n_nodes
    }

    /// Total energy at t = 0 (for the drift).
    pub fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    pub fn initial_volume(&self) -> f64 {
        self.model.initial_volume
    }

    /// Bubble node positions and potential.
    pub fn bubble_state(&self) -> (&[f64], &[f64], &[f64]) {
        let n = self.model.n_bubble;
        (&self.y[..n], &self.y[n..2 * n], &self.y[2 * n..])
    }

    /// A fold or a pinch of the bubble's meridian at the last committed state
    /// (`mesh::meridian_defect`), for the error of a run whose steps have collapsed.
    pub fn surface_diagnosis(&self) -> Option<String> {
        let (r, z, _) = self.bubble_state();
        crate::mesh::meridian_defect(r, z)
    }

    /// The error of a step that fell below its floor at `t` with the last attempt's `reason`,
    /// naming what the bubble's meridian shows.
    fn step_underflow(&self, t: f64, dt: f64, reason: String) -> SimError {
        let surface = self
            .surface_diagnosis()
            .unwrap_or_else(|| "the bubble surface is unstable".into());
        SimError::StepUnderflow {
            t,
            dt,
            surface,
            reason,
        }
    }

    /// The step the integrator proposes next: its error-controlled estimate, bounded by the
    /// largest step, the change of potential per step and the end time.
    pub fn proposed_dt(&self) -> f64 {
        let num = &self.model.scene.numerics;
        let nb = self.model.n_bubble;
        let dphi_rate = self.k0[2 * nb..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dt_phi = if dphi_rate > 0.0 {
            num.dphi_max / dphi_rate
        } else {
            num.dt_max
        };
        self.dt
            .min(num.dt_max)
            .min(dt_phi)
            .min((self.model.scene.end_time - self.snap.t).max(1e-14))
    }

    /// One Dormand-Prince 5(4) attempt of length `dt` from the current state, with the bodies'
    /// current motions. Nothing is committed.
    pub fn attempt(&self, dt: f64) -> Result<Attempt, SimError> {
        let t = self.snap.t;
        let n = self.y.len();
        let nb = self.model.n_bubble;
        let mut k: Vec<Vec<f64>> = vec![self.k0.clone()];
        let mut end = None;
        for s in 1..7 {
            let mut ys = self.y.clone();
            for (j, kj) in k.iter().enumerate() {
                let a = A[s][j];
                if a != 0.0 {
                    for c in 0..n {
                        ys[c] += dt * a * kj[c];
                    }
                }
            }
            ys[0] = 0.0;
            ys[nb - 1] = 0.0;
            let (ks, snap) = self.model.evaluate(t + C[s] * dt, &ys)?;
            k.push(ks);
            if s == 6 {
                end = Some((ys, snap));
            }
        }
        let mut error: f64 = 0.0;
        for c in 0..n {
            let mut e = 0.0;
            for (s, ks) in k.iter().enumerate() {
                e += (B5[s] - B4[s]) * ks[c];
            }
            let scale = self.model.scene.numerics.tolerance * (1.0 + self.y[c].abs());
            error = error.max((dt * e).abs() / scale);
        }
        let (y, snap) = end.expect("seven stages");
        Ok(Attempt {
            dt,
            y,
            k_end: k.pop().expect("stages"),
            snap,
            error,
        })
    }

    /// Step-size factor the error controller proposes after an attempt with this error.
    pub fn step_factor(error: f64) -> f64 {
        (0.9 * error.max(1e-10).powf(-0.2)).clamp(0.2, 5.0)
    }

    /// Makes an attempt the new state and finishes the step (pressures, body work, events,
    /// redistribution). Returns the event that ends the run, if one happened.
    pub fn commit(&mut self, attempt: Attempt) -> Result<Option<Event>, SimError> {
        self.commit_with_pressures(attempt, None)
    }

    /// [`Simulation::commit`] with the pressures at the attempt's end already solved for
    /// (the coupling has them from its last exchange), so they are not solved again.
    pub fn commit_with_pressures(
        &mut self,
        attempt: Attempt,
        pressures: Option<Pressures>,
    ) -> Result<Option<Event>, SimError> {
        let Attempt {
            dt,
            y,
            k_end,
            snap,
            error,
        } = attempt;
        self.y = y;
        self.k0 = k_end;
        self.snap = snap;
        self.steps += 1;
        self.dt = dt * Self::step_factor(error);
        self.last_dt = dt;
        let power_before = self.last_power;
        match pressures {
            Some(p) => self.pressures = Some(p),
            None => self.refresh_pressures()?,
        }
        let power = self
            .pressures
            .as_ref()
            .map(|p| p.powers.iter().sum())
            .unwrap_or(0.0);
        self.body_work += 0.5 * (power_before + power) * self.last_dt;
        self.last_power = power;
        if let Some(ev) = self.detect_event() {
            return Ok(Some(ev));
        }
        self.maybe_redistribute()?;
        Ok(None)
    }

    /// Fails if the step budget is spent.
    pub fn check_step_budget(&self) -> Result<(), SimError> {
        if self.steps >= self.model.scene.numerics.max_steps {
            return Err(SimError::MaxSteps {
                steps: self.steps,
                t: self.snap.t,
            });
        }
        Ok(())
    }

    /// Advances one accepted step. Returns the event that ends the run, if one happened.
    pub fn step(&mut self) -> Result<Option<Event>, SimError> {
        self.check_step_budget()?;
        let t = self.snap.t;
        let mut dt = self.proposed_dt();
        loop {
            match self.attempt(dt) {
                Ok(a) if a.error <= 1.0 => return self.commit(a),
                Ok(a) => {
                    self.rejected_steps += 1;
                    dt *= Self::step_factor(a.error);
                    if dt < 1e-12 {
                        let reason = format!("local error {:.3e} times the tolerance", a.error);
                        return Err(self.step_underflow(t, dt, reason));
                    }
                }
                Err(e) => {
                    self.rejected_steps += 1;
                    dt *= 0.25;
                    if dt < 1e-12 {
                        return Err(self.step_underflow(t, dt, e.to_string()));
                    }
                }
            }
        }
    }

    /// Replaces the motion of body `b` (the coupling sets the structure's state over each
    /// window this way).
    pub fn set_motion(&mut self, b: usize, motion: Box<dyn BodyMotion>) {
        self.model.scene.bodies[b].motion = motion;
    }

    /// Body and probe pressures at the end of an attempt (solved with the attempt's factorised
    /// operator).
    pub fn attempt_pressures(&self, attempt: &Attempt) -> Result<Pressures, SimError> {
        self.model.pressures(&attempt.snap)
    }

    /// The liquid's added-mass operator on body `b` at the end of an attempt (see
    /// [`Simulation::added_mass_operator`]).
    pub fn attempt_added_mass_operator(
        &self,
        attempt: &Attempt,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        self.model.added_mass_operator(&attempt.snap, b)
    }

    /// The liquid's added-mass operator on body `b`'s nodes at the current state: minus the
    /// sensitivity of the nodal pressures to the nodal accelerations (`n` rows by `2 n`
    /// columns, row-major, (r, z) per node; nondimensional, rho R_max), so that the
    /// pressures are `p_rest - S a`.
    pub fn added_mass_operator(&self, b: usize) -> Result<Vec<f64>, SimError> {
        self.model.added_mass_operator(&self.snap, b)
    }

    /// Bounds the next step (the coupling's structure error control).
    pub fn limit_next_dt(&mut self, dt: f64) {
        self.dt = self.dt.min(dt);
    }

    /// The dt of the last accepted step.
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }

    fn detect_event(&self) -> Option<Event> {
        let nb = self.model.n_bubble;
        let (r, z, phi) = self.bubble_state();
        let s = &self.snap;
        let t = s.t;
        let gap = z[0] - z[nb - 1];
        let closing = s.uz[nb - 1] - s.uz[0];
        if gap < self.model.scene.numerics.jet_gap && closing > 0.0 {
            let from_bottom = s.uz[nb - 1] > -s.uz[0];
            let (tip, other) = if from_bottom {
                (nb - 1, 0)
            } else {
                (0, nb - 1)
            };
            return Some(Event::JetImpact {
                time: t + gap.max(0.0) / closing,
                jet_speed: s.uz[tip].abs(),
                circulation: phi[tip] - phi[other],
                from_bottom,
            });
        }
        if let Some(j) = (1..nb - 1).find(|&j| r[j] <= 0.0) {
            return Some(Event::PinchOff { time: t, node: j });
        }
        if self.model.scene.wall == Wall::PlaneZ0 && z.iter().any(|&v| v < -1e-9) {
            return Some(Event::Contact {
                time: t,
                what: "the wall".into(),
            });
        }
        for (bi, body) in self.model.scene.bodies.iter().enumerate() {
            let k = &s.bodies[bi];
            let tol = 1e-3;
            for j in 0..nb {
                for m in 0..k.r.len() - 1 {
                    let d = point_segment_distance(
                        (r[j], z[j]),
                        (k.r[m], k.z[m]),
                        (k.r[m + 1], k.z[m + 1]),
                    );
                    if d < tol {
                        return Some(Event::Contact {
                            time: t,
                            what: format!("body '{}'", body.name),
                        });
                    }
                }
            }
        }
        None
    }

    /// Node density wanted along the bubble meridian at (segment k, t): uniform in arc
    /// length, raised where the meridional curvature exceeds that of the equivalent sphere
    /// (jet tips, necks): w = sqrt(1 + (c kappa L / pi)^2) with L the meridian length, at most
    /// `numerics.max_node_density`.
    fn node_density(&self, piece: &Piece, k: usize, t: f64, length: f64) -> f64 {
        let num = &self.model.scene.numerics;
        let q = num.curvature_refinement * piece.curvature_at(k, t) * length / PI;
        (1.0 + q * q).sqrt().min(num.max_node_density)
    }

    fn maybe_redistribute(&mut self) -> Result<(), SimError> {
        let nb = self.model.n_bubble;
        let bp = &self.snap.geom.pieces[0];
        let nseg = bp.segments();
        let lens: Vec<f64> = (0..nseg).map(|k| segment_arc_length(bp, k)).collect();
        let total: f64 = lens.iter().sum();
        // weighted length of each segment (density at its midpoint and quarter points)
        let weights: Vec<f64> = (0..nseg)
            .map(|k| {
                [0.25, 0.5, 0.75]
                    .iter()
                    .map(|&t| self.node_density(bp, k, t, total))
                    .sum::<f64>()
                    / 3.0
            })
            .collect();
        let spacing: Vec<f64> = lens.iter().zip(&weights).map(|(l, w)| l * w).collect();
        let (mn, mx) = spacing
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
        let smooth_now = self.model.scene.numerics.smoothing_interval > 0
            && self
                .steps
                .is_multiple_of(self.model.scene.numerics.smoothing_interval);
        if mx <= self.model.scene.numerics.redistribute_ratio * mn && !smooth_now {
            return Ok(());
        }
        let phi = &self.snap.phi[..nb];
        let mphi = bp.even.second_derivatives(phi);
        let wtotal: f64 = spacing.iter().sum();
        let mut cum = vec![0.0; nseg + 1];
        for k in 0..nseg {
            cum[k + 1] = cum[k] + spacing[k];
        }
        let mut y = self.y.clone();
        for j in 1..nb - 1 {
            let target = wtotal * j as f64 / (nb - 1) as f64;
            let k = cum
                .partition_point(|&c| c <= target)
                .saturating_sub(1)
                .min(nseg - 1);
            // arc length wanted inside segment k, then Newton for its local t
            let want = (target - cum[k]) / weights[k];
            let h = bp.even.h(k);
            let mut tt = (want / lens[k]).clamp(0.0, 1.0);
            for _ in 0..8 {
                let s = partial_arc_length(bp, k, tt);
                let (_, jac) = bp.point(k, tt);
                tt = (tt - (s - want) / (jac * h)).clamp(0.0, 1.0);
            }
            let (p, _) = bp.point(k, tt);
            let (ph, _, _) = spline::eval(phi, &mphi, k, tt, h);
            y[j] = p.r;
            y[nb + j] = p.z;
            y[2 * nb + j] = ph;
        }
        if smooth_now {
            smooth_five_point(&mut y[nb..2 * nb]);
            smooth_five_point(&mut y[2 * nb..]);
            let mut rr = y[..nb].to_vec();
            smooth_five_point(&mut rr);
            rr[0] = 0.0;
            rr[nb - 1] = 0.0;
            y[..nb].copy_from_slice(&rr);
        }
        let (k0, snap) = self.model.evaluate(self.snap.t, &y)?;
        self.y = y;
        self.k0 = k0;
        self.snap = snap;
        self.redistributions += 1;
        self.refresh_pressures()?;
        Ok(())
    }

    /// Recomputes body and probe pressures at the current state if the scene has any.
    fn refresh_pressures(&mut self) -> Result<(), SimError> {
        if self.model.scene.bodies.is_empty() && self.model.scene.probes.is_empty() {
            self.pressures = None;
            return Ok(());
        }
        self.pressures = Some(self.model.pressures(&self.snap)?);
        Ok(())
    }

    pub fn pressures(&self) -> Option<&Pressures> {
        self.pressures.as_ref()
    }

    /// Added mass of each body for rigid axial translation (the axial force per unit axial
    /// acceleration, with the bubble surface held at zero phi_t). Nondimensional (rho R_max^3).
    pub fn added_mass_z(&self) -> Result<Vec<f64>, SimError> {
        let s = &self.snap;
        let nn = self.model.topology.n_nodes;
        let mut out = Vec::new();
        for bi in 0..self.model.scene.bodies.len() {
            let mut phit = vec![0.0; nn];
            let mut psit: Vec<Vec<f64>> =
                s.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
            for (p, piece) in s.geom.pieces.iter().enumerate() {
                if piece.surface == bi + 1 {
                    for j in 0..piece.len() {
                        psit[p][j] = piece.node_frame(j).nz;
                    }
                }
            }
            s.system
                .solve(&s.ops, &s.geom, &mut phit, &mut psit)
                .map_err(|source| SimError::Solve { t: s.t, source })?;
            let mut m = 0.0;
            for piece in s.geom.pieces.iter().filter(|p| p.surface == bi + 1) {
                let pl: Vec<f64> = (0..piece.len()).map(|j| phit[piece.node(j)]).collect();
                let mp = piece.even.second_derivatives(&pl);
                // force = -int p n_z dS with p = -phi_t: added mass = -int phi_t n_z dS
                m -= piece.integrate(6, |src, jac, k, t| {
                    let (pv, _, _) = spline::eval(&pl, &mp, k, t, piece.even.h(k));
                    2.0 * PI * pv * src.nz * src.r * jac
                });
            }
            out.push(m);
        }
        Ok(out)
    }

    /// Diagnostics at the current state.
    pub fn diagnostics(&self) -> Diagnostics {
        let s = &self.snap;
        let sc = &self.model.scene;
        let nb = self.model.n_bubble;
        let b = &sc.bubble;
        let bp = &s.geom.pieces[0];
        let (r, z, phi) = self.bubble_state();
        let mut ke = 0.0;
        for (p, piece) in s.geom.pieces.iter().enumerate() {
            let phl: Vec<f64> = (0..piece.len()).map(|j| s.phi[piece.node(j)]).collect();
            let mph = piece.even.second_derivatives(&phl);
            let mps = piece.even.second_derivatives(&s.psi[p]);
            ke -= 0.5
                * piece.integrate(6, |src, jac, k, t| {
                    let h = piece.even.h(k);
                    let (a, _, _) = spline::eval(&phl, &mph, k, t, h);
                    let (c, _, _) = spline::eval(&s.psi[p], &mps, k, t, h);
                    2.0 * PI * a * c * src.r * jac
                });
        }
        let mpsi = bp.even.second_derivatives(&s.psi[0]);
        let volume_rate = bp.integrate(6, |src, jac, k, t| {
            let (a, _, _) = spline::eval(&s.psi[0], &mpsi, k, t, bp.even.h(k));
            2.0 * PI * a * src.r * jac
        });
        let mphi = bp.even.second_derivatives(phi);
        let kelvin = -bp.integrate(6, |src, jac, k, t| {
            let (a, _, _) = spline::eval(phi, &mphi, k, t, bp.even.h(k));
            2.0 * PI * a * src.nz * src.r * jac
        });
        let zc = b.center_z;
        let moment = first_moment(bp, zc);
        let v = s.volume;
        let k = b.polytropic_index;
        let gas_energy = if (k - 1.0).abs() < 1e-12 {
            -b.strength * self.model.initial_volume * (v / self.model.initial_volume).ln()
        } else {
            s.gas_pressure * v / (k - 1.0)
        };
        // the bodies displace liquid as the bubble does: the work against the far-field
        // pressure of a change of their volume (a deforming body) and the potential of the
        // liquid they displace (a body that sinks or rises) belong to the balance, since the
        // body work below counts the whole pressure, its ambient and hydrostatic parts too
        let (mut body_volume, mut body_moment) = (0.0, 0.0);
        for piece in s.geom.pieces.iter().filter(|p| p.surface > 0) {
            body_volume += piece.integrate(6, |src, jac, _, _| PI * src.r * src.r * src.nr * jac);
            body_moment += first_moment(piece, zc);
        }
        let ambient = (1.0 - b.vapour_pressure) * v + body_volume;
        let surface = b.surface_tension * s.area;
        let gravity = -sc.gravity * (moment + body_moment);
        let total = ke + ambient + gas_energy + surface + gravity - self.body_work;
        let req = (3.0 * v / (4.0 * PI)).cbrt();
        // centroid on the axis
        let zcen = moment / v + zc;
        let sph = (0..nb)
            .map(|j| (r[j].hypot(z[j] - zcen) - req).abs())
            .fold(0.0, f64::max)
            / req;
        Diagnostics {
            t: s.t,
            dt: self.last_dt,
            volume: v,
            volume_rate,
            equivalent_radius: req,
            z_top: z[0],
            z_bottom: z[nb - 1],
            uz_top: s.uz[0],
            uz_bottom: s.uz[nb - 1],
            phi_top: phi[0],
            phi_bottom: phi[nb - 1],
            kelvin_impulse_z: kelvin,
            kinetic_energy: ke,
            ambient_work: ambient,
            gas_energy,
            surface_energy: surface,
            gravity_energy: gravity,
            body_work: self.body_work,
            total_energy: total,
            sphericity_error: sph,
            gas_pressure: s.gas_pressure,
            probe_pressures: self
                .pressures
                .as_ref()
                .map(|p| p.probes.clone())
                .unwrap_or_default(),
        }
    }
}

/// First moment `int (z - zc) dV` of the volume a meridian piece bounds towards the axis:
/// `-pi int r^2 (z - zc) z' dxi` with `z' = -n_r J`.
fn first_moment(piece: &Piece, zc: f64) -> f64 {
    piece.integrate(6, |src, jac, _, _| {
        PI * src.r * src.r * (src.z - zc) * src.nr * jac
    })
}

fn partial_arc_length(piece: &Piece, k: usize, t_end: f64) -> f64 {
    let rule = crate::quadrature::cached_legendre(8);
    let h = piece.even.h(k);
    rule.nodes
        .iter()
        .zip(&rule.weights)
        .map(|(x, w)| w * t_end * h * piece.point(k, x * t_end).1)
        .sum()
}

fn segment_arc_length(piece: &Piece, k: usize) -> f64 {
    partial_arc_length(piece, k, 1.0)
}

/// Five-point smoothing of Longuet-Higgins & Cokelet (1976) on interior values; the two values
/// next to each end are smoothed with the end treated by even reflection (axis symmetry).
fn smooth_five_point(v: &mut [f64]) {
    let n = v.len();
    if n < 5 {
        return;
    }
    let get = |w: &[f64], i: isize| -> f64 {
        let m = n as isize - 1;
        let j = if i < 0 {
            -i
        } else if i > m {
            2 * m - i
        } else {
            i
        };
        w[j as usize]
    };
    let old = v.to_vec();
    for i in 0..n as isize {
        v[i as usize] = (-get(&old, i - 2)
            + 4.0 * get(&old, i - 1)
            + 10.0 * get(&old, i)
            + 4.0 * get(&old, i + 1)
            - get(&old, i + 2))
            / 16.0;
    }
}
