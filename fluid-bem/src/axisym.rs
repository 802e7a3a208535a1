//! The axisymmetric boundary-element discretisation of the liquid's boundary: the bubble's
//! meridian and the bodies' as spline pieces (`mesh`), one mixed Dirichlet (bubble) / Neumann
//! (bodies) boundary integral equation per state (`bem`), the auxiliary solve for phi_t (body
//! pressures, added mass), the energies' integrals, node redistribution by arc length and
//! curvature, and the detection of jet impact, contact and pinch-off. It implements
//! [`Discretisation`] for the shared bubble dynamics of [`crate::dynamics`].
//!
//! The state vector is r (n), z (n), phi (n) of the bubble's nodes, from the top axis point to
//! the bottom one.

use crate::bem::{assemble, potential_at, MixedSystem, Operators, StaticBlocks, Wall};
use crate::dynamics::{
    physics, Discretisation, Event, Pole, Pressures, SimError, Simulation, Snapshot,
    SurfaceIntegrals, SurfaceMotion,
};
use crate::mesh::{point_segment_distance, BoundaryKind, Geometry, Piece, Topology};
use crate::scene::{BodyShape, Numerics, ProbeLocation, Scene, SurfaceKinematics};
use crate::spline;
use std::f64::consts::PI;

/// The axisymmetric boundary-element discretisation of a scene: the surfaces' topology and
/// what is computed once (the operator blocks between fixed bodies).
pub struct Axisymmetric {
    topology: Topology,
    n_bubble: usize,
    body_offsets: Vec<usize>,
    /// Operator blocks between fixed bodies, computed once.
    static_blocks: Option<StaticBlocks>,
}

/// The boundary-value problem solved at one state.
pub struct AxisymmetricSolution {
    /// The meridian at this state (splines, quadrature points).
    pub geom: Geometry,
    /// The discrete boundary operators on it.
    pub ops: Operators,
    /// The factorised mixed system.
    pub system: MixedSystem,
    /// Potential at every node.
    pub phi: Vec<f64>,
    /// Normal velocity per piece (piece-local nodes).
    pub psi: Vec<Vec<f64>>,
}

impl Axisymmetric {
    /// The discretisation of `scene`: the bubble's meridian of `segments` segments and the
    /// bodies' meridians, with the blocks between fixed bodies computed at t = 0.
    pub fn new(scene: &Scene) -> Result<Self, SimError> {
        let nb = scene.bubble.segments + 1;
        let mut topology = Topology::default();
        topology.push_surface("bubble", BoundaryKind::Dirichlet, nb, &[]);
        let mut body_offsets = Vec::new();
        for body in &scene.bodies {
            let BodyShape::Meridian(meridian) = &body.geometry else {
                return Err(SimError::Unsupported(format!(
                    "body '{}' is a triangulated surface: the axisymmetric method takes meridians",
                    body.name
                )));
            };
            body_offsets.push(topology.n_nodes);
            topology.push_surface(
                &body.name,
                BoundaryKind::Neumann,
                meridian.len(),
                &meridian.corners,
            );
        }
        let mut surface = Axisymmetric {
            topology,
            n_bubble: nb,
            body_offsets,
            static_blocks: None,
        };
        if scene.bodies.iter().any(|b| b.motion.is_fixed()) {
            let y = surface.initial_state(scene);
            let kin: Vec<SurfaceKinematics> = scene
                .bodies
                .iter()
                .map(|body| body.motion.kinematics(0.0, &body.geometry))
                .collect();
            let (r, z) = surface.positions(&y, &kin);
            let geom = Geometry::new(
                &surface.topology,
                &r,
                &z,
                scene.numerics.quadrature.regular_points,
            )
            .map_err(|source| SimError::Geometry { t: 0.0, source })?;
            let static_pieces: Vec<bool> = geom
                .pieces
                .iter()
                .map(|p| p.surface > 0 && scene.bodies[p.surface - 1].motion.is_fixed())
                .collect();
            surface.static_blocks = Some(StaticBlocks::compute(
                &geom,
                scene.wall,
                &scene.numerics.quadrature,
                &static_pieces,
            ));
        }
        Ok(surface)
    }

    /// The surfaces' topology (bubble first, then the bodies).
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Global node id of node `j` of body `b`.
    pub fn body_node(&self, b: usize, j: usize) -> usize {
        self.body_offsets[b] + j
    }

    /// Node positions of all surfaces: the bubble's from `y`, the bodies' from `kin`.
    fn positions(&self, y: &[f64], kin: &[SurfaceKinematics]) -> (Vec<f64>, Vec<f64>) {
        let nb = self.n_bubble;
        let nn = self.topology.n_nodes;
        let mut r = vec![0.0; nn];
        let mut z = vec![0.0; nn];
        r[..nb].copy_from_slice(&y[..nb]);
        z[..nb].copy_from_slice(&y[nb..2 * nb]);
        for (bi, k) in kin.iter().enumerate() {
            let off = self.body_offsets[bi];
            for j in 0..k.len() {
                r[off + j] = k.position[2 * j];
                z[off + j] = k.position[2 * j + 1];
            }
        }
        (r, z)
    }
}

impl Discretisation for Axisymmetric {
    type Solution = AxisymmetricSolution;

    fn bubble_nodes(&self) -> usize {
        self.n_bubble
    }

    fn initial_state(&self, scene: &Scene) -> Vec<f64> {
        let b = &scene.bubble;
        let nb = self.n_bubble;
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
        y
    }

    /// The poles stay on the axis.
    fn constrain(&self, y: &mut [f64]) {
        y[0] = 0.0;
        y[self.n_bubble - 1] = 0.0;
    }

    fn solve(
        &self,
        scene: &Scene,
        t: f64,
        y: &[f64],
        kin: &[SurfaceKinematics],
    ) -> Result<AxisymmetricSolution, SimError> {
        let nb = self.n_bubble;
        let sc = scene;
        let nn = self.topology.n_nodes;
        let (r, z) = self.positions(y, kin);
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
                // (r, z) per node
                let v = &kin[bi].velocity;
                psi[p][j] = v[2 * g] * f.nr + v[2 * g + 1] * f.nz;
            }
        }
        system
            .solve(&ops, &geom, &mut phi, &mut psi)
            .map_err(|source| SimError::Solve { t, source })?;
        Ok(AxisymmetricSolution {
            geom,
            ops,
            system,
            phi,
            psi,
        })
    }

    fn volume(&self, sol: &AxisymmetricSolution) -> f64 {
        let bp = &sol.geom.pieces[0];
        bp.integrate(6, |p, jac, _, _| PI * p.r * p.r * p.nr * jac)
    }

    fn area(&self, sol: &AxisymmetricSolution) -> f64 {
        let bp = &sol.geom.pieces[0];
        bp.integrate(6, |p, jac, _, _| 2.0 * PI * p.r * jac)
    }

    /// Velocity from the normal velocity and the arc derivative of the potential; the poles
    /// move along the axis only (and not at all through a wall they touch); the curvature is
    /// the meridional one plus the azimuthal `n_r / r` (twice the meridional at a pole).
    fn surface_motion(&self, scene: &Scene, sol: &AxisymmetricSolution) -> SurfaceMotion {
        let nb = self.n_bubble;
        let bp = &sol.geom.pieces[0];
        let phib = &sol.phi[..nb];
        let mphi = bp.even.second_derivatives(phib);
        let mut velocity = vec![0.0; 2 * nb];
        let mut curvatures = vec![0.0; nb];
        let mut heights = vec![0.0; nb];
        for j in 0..nb {
            let f = bp.node_frame(j);
            let (phis, _) = bp.arc_derivatives(phib, &mphi, j);
            let ps = sol.psi[0][j];
            let (mut vr, mut vz) = (ps * f.nr + phis * f.tr, ps * f.nz + phis * f.tz);
            let pole = j == 0 || j == nb - 1;
            if pole {
                vr = 0.0;
                // a pole touching the wall is a contact point: the wall allows no normal motion
                if scene.wall == Wall::PlaneZ0 && f.z.abs() <= 1e-12 {
                    vz = 0.0;
                }
            }
            let curvature = if pole {
                2.0 * f.meridional_curvature
            } else {
                f.meridional_curvature + f.nr / f.r
            };
            velocity[j] = vr;
            velocity[nb + j] = vz;
            curvatures[j] = curvature;
            heights[j] = f.z;
        }
        SurfaceMotion {
            velocity,
            curvature: curvatures,
            z: heights,
        }
    }

    /// Solves for phi_t (the Eulerian time derivative of the potential) with the factorised
    /// operator, then forms p = 1 - delta^2 (z - z_c) - phi_t - |grad phi|^2 / 2.
    fn pressures(
        &self,
        scene: &Scene,
        s: &Snapshot<Self>,
        bubble_phi_t: Vec<f64>,
    ) -> Result<Pressures, SimError> {
        let sc = scene;
        let sol = &s.solution;
        let nb = self.n_bubble;
        let nn = self.topology.n_nodes;
        let mut phit = vec![0.0; nn];
        phit[..nb].copy_from_slice(&bubble_phi_t);
        let mut psit: Vec<Vec<f64>> = sol.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
        // per piece, per local node: (p without phi_t, i.e. 1 - gz - |grad phi|^2/2)
        let mut base: Vec<Vec<f64>> = sol.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
        for (p, piece) in sol.geom.pieces.iter().enumerate() {
            if piece.surface == 0 {
                continue;
            }
            let bi = piece.surface - 1;
            let off = self.body_offsets[bi];
            let kin = &s.bodies[bi];
            let phil: Vec<f64> = (0..piece.len()).map(|j| sol.phi[piece.node(j)]).collect();
            let mphi = piece.even.second_derivatives(&phil);
            let mpsi = piece.even.second_derivatives(&sol.psi[p]);
            let vrl: Vec<f64> = (0..piece.len())
                .map(|j| kin.velocity[2 * (piece.node(j) - off)])
                .collect();
            let vzl: Vec<f64> = (0..piece.len())
                .map(|j| kin.velocity[2 * (piece.node(j) - off) + 1])
                .collect();
            let mvr = piece.odd.second_derivatives(&vrl);
            let mvz = piece.even.second_derivatives(&vzl);
            for j in 0..piece.len() {
                let f = piece.node_frame(j);
                let g = piece.node(j) - off;
                let (phis, phiss) = piece.arc_derivatives(&phil, &mphi, j);
                let (psis, _) = piece.arc_derivatives(&sol.psi[p], &mpsi, j);
                let ps = sol.psi[p][j];
                let kappa = f.meridional_curvature;
                let htt = phiss + kappa * ps;
                let hnt = psis - kappa * phis;
                let hqq = if f.r > 1e-12 {
                    (f.tr * phis + f.nr * ps) / f.r
                } else {
                    htt
                };
                let hnn = -htt - hqq;
                let (vr, vz) = (kin.velocity[2 * g], kin.velocity[2 * g + 1]);
                let vt = vr * f.tr + vz * f.tz;
                let vn = vr * f.nr + vz * f.nz;
                let an = kin.acceleration[2 * g] * f.nr + kin.acceleration[2 * g + 1] * f.nz;
                let (dvr, _) = piece.arc_derivatives(&vrl, &mvr, j);
                let (dvz, _) = piece.arc_derivatives(&vzl, &mvz, j);
                let n_dot_vs = dvr * f.nr + dvz * f.nz;
                // d/dt (v . n) following the surface = a . n + v . ndot, ndot = -(n . v_s) t
                psit[p][j] = an - n_dot_vs * (vt - phis) - (vt * hnt + vn * hnn);
                base[p][j] = physics::pressure_less_phi_t(sc, f.z, phis * phis + ps * ps);
            }
        }
        sol.system
            .solve(&sol.ops, &sol.geom, &mut phit, &mut psit)
            .map_err(|source| SimError::Solve { t: s.t, source })?;
        let mut bodies: Vec<Vec<f64>> = sc
            .bodies
            .iter()
            .map(|b| vec![0.0; b.geometry.len()])
            .collect();
        let mut counts: Vec<Vec<f64>> = bodies.clone();
        let mut forces_z = vec![0.0; sc.bodies.len()];
        let mut powers = vec![0.0; sc.bodies.len()];
        for (p, piece) in sol.geom.pieces.iter().enumerate() {
            if piece.surface == 0 {
                continue;
            }
            let bi = piece.surface - 1;
            let off = self.body_offsets[bi];
            // p = (the pressure less phi_t) - phi_t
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
                .map(|j| kin.velocity[2 * (piece.node(j) - off) + 1])
                .collect();
            let vrl: Vec<f64> = (0..piece.len())
                .map(|j| kin.velocity[2 * (piece.node(j) - off)])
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
                    let wall = sc.wall;
                    let pt = potential_at(&sol.geom, wall, q, (r, z), &phit, &psit);
                    let d = 1e-4;
                    let f = |x: (f64, f64)| potential_at(&sol.geom, wall, q, x, &sol.phi, &sol.psi);
                    let dz = (f((r, z + d)) - f((r, z - d))) / (2.0 * d);
                    let dr = if r > d {
                        (f((r + d, z)) - f((r - d, z))) / (2.0 * d)
                    } else {
                        0.0
                    };
                    physics::liquid_pressure(sc, z, pt, dr * dr + dz * dz)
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

    /// The liquid's added-mass operator on body `b`'s nodes at snapshot `s`: the sensitivity
    /// of minus the nodal pressures to the nodal accelerations, `S[i][2 j + c] = d phi_t_i /
    /// d a_{j,c}` (c = 0 radial, 1 axial), row-major, `n` rows by `2 n` columns for the body's
    /// `n` nodes (nondimensional, rho R_max). The pressures are `p = p_rest - S a`, with
    /// `p_rest` the pressure at zero body acceleration; the bubble surface is held at
    /// phi_t = 0 (its phi_t does not depend on the body's acceleration). One solve with the
    /// factorised operator per column.
    fn added_mass_operator(
        &self,
        scene: &Scene,
        s: &Snapshot<Self>,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        let sol = &s.solution;
        let nn = self.topology.n_nodes;
        let off = self.body_offsets[b];
        let n = scene.bodies[b].geometry.len();
        let mut out = vec![0.0; n * 2 * n];
        for g in 0..n {
            for c in 0..2 {
                let mut phit = vec![0.0; nn];
                let mut psit: Vec<Vec<f64>> =
                    sol.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
                for (p, piece) in sol.geom.pieces.iter().enumerate() {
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
                sol.system
                    .solve(&sol.ops, &sol.geom, &mut phit, &mut psit)
                    .map_err(|source| SimError::Solve { t: s.t, source })?;
                for i in 0..n {
                    out[i * 2 * n + 2 * g + c] = phit[off + i];
                }
            }
        }
        Ok(out)
    }

    /// Added mass of each body for rigid axial translation (the axial force per unit axial
    /// acceleration, with the bubble surface held at zero phi_t). Nondimensional (rho R_max^3).
    fn added_mass_z(&self, scene: &Scene, s: &Snapshot<Self>) -> Result<Vec<f64>, SimError> {
        let sol = &s.solution;
        let nn = self.topology.n_nodes;
        let mut out = Vec::new();
        for bi in 0..scene.bodies.len() {
            let mut phit = vec![0.0; nn];
            let mut psit: Vec<Vec<f64>> =
                sol.geom.pieces.iter().map(|p| vec![0.0; p.len()]).collect();
            for (p, piece) in sol.geom.pieces.iter().enumerate() {
                if piece.surface == bi + 1 {
                    for j in 0..piece.len() {
                        psit[p][j] = piece.node_frame(j).nz;
                    }
                }
            }
            sol.system
                .solve(&sol.ops, &sol.geom, &mut phit, &mut psit)
                .map_err(|source| SimError::Solve { t: s.t, source })?;
            let mut m = 0.0;
            for piece in sol.geom.pieces.iter().filter(|p| p.surface == bi + 1) {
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

    fn integrals(&self, scene: &Scene, s: &Snapshot<Self>, y: &[f64]) -> SurfaceIntegrals {
        let sol = &s.solution;
        let nb = self.n_bubble;
        let (z, phi) = (&y[nb..2 * nb], &y[2 * nb..]);
        let uz = &s.velocity[nb..];
        let bp = &sol.geom.pieces[0];
        let mut ke = 0.0;
        for (p, piece) in sol.geom.pieces.iter().enumerate() {
            let phl: Vec<f64> = (0..piece.len()).map(|j| sol.phi[piece.node(j)]).collect();
            let mph = piece.even.second_derivatives(&phl);
            let mps = piece.even.second_derivatives(&sol.psi[p]);
            ke -= 0.5
                * piece.integrate(6, |src, jac, k, t| {
                    let h = piece.even.h(k);
                    let (a, _, _) = spline::eval(&phl, &mph, k, t, h);
                    let (c, _, _) = spline::eval(&sol.psi[p], &mps, k, t, h);
                    2.0 * PI * a * c * src.r * jac
                });
        }
        let mpsi = bp.even.second_derivatives(&sol.psi[0]);
        let volume_rate = bp.integrate(6, |src, jac, k, t| {
            let (a, _, _) = spline::eval(&sol.psi[0], &mpsi, k, t, bp.even.h(k));
            2.0 * PI * a * src.r * jac
        });
        let mphi = bp.even.second_derivatives(phi);
        let kelvin = -bp.integrate(6, |src, jac, k, t| {
            let (a, _, _) = spline::eval(phi, &mphi, k, t, bp.even.h(k));
            2.0 * PI * a * src.nz * src.r * jac
        });
        let zc = scene.bubble.center_z;
        let moment = first_moment(bp, zc);
        let (mut body_volume, mut body_moment) = (0.0, 0.0);
        for piece in sol.geom.pieces.iter().filter(|p| p.surface > 0) {
            body_volume += piece.integrate(6, |src, jac, _, _| PI * src.r * src.r * src.nr * jac);
            body_moment += first_moment(piece, zc);
        }
        SurfaceIntegrals {
            kinetic_energy: ke,
            volume_rate,
            kelvin_impulse_z: kelvin,
            first_moment: moment,
            body_volume,
            body_first_moment: body_moment,
            top: Pole {
                z: z[0],
                uz: uz[0],
                phi: phi[0],
            },
            bottom: Pole {
                z: z[nb - 1],
                uz: uz[nb - 1],
                phi: phi[nb - 1],
            },
        }
    }

    fn sphericity_error(&self, y: &[f64], z_centroid: f64, radius: f64) -> f64 {
        let nb = self.n_bubble;
        let (r, z) = (&y[..nb], &y[nb..2 * nb]);
        (0..nb)
            .map(|j| (r[j].hypot(z[j] - z_centroid) - radius).abs())
            .fold(0.0, f64::max)
            / radius
    }

    fn detect_event(&self, scene: &Scene, s: &Snapshot<Self>, y: &[f64]) -> Option<Event> {
        let nb = self.n_bubble;
        let (r, z, phi) = (&y[..nb], &y[nb..2 * nb], &y[2 * nb..]);
        let (uz, t) = (&s.velocity[nb..], s.t);
        let gap = z[0] - z[nb - 1];
        let closing = uz[nb - 1] - uz[0];
        if gap < scene.numerics.jet_gap && closing > 0.0 {
            let from_bottom = uz[nb - 1] > -uz[0];
            let (tip, other) = if from_bottom {
                (nb - 1, 0)
            } else {
                (0, nb - 1)
            };
            return Some(Event::JetImpact {
                time: t + gap.max(0.0) / closing,
                jet_speed: uz[tip].abs(),
                circulation: phi[tip] - phi[other],
                from_bottom,
            });
        }
        if let Some(j) = (1..nb - 1).find(|&j| r[j] <= 0.0) {
            return Some(Event::PinchOff { time: t, node: j });
        }
        if scene.wall == Wall::PlaneZ0 && z.iter().any(|&v| v < -1e-9) {
            return Some(Event::Contact {
                time: t,
                what: "the wall".into(),
            });
        }
        for (bi, body) in scene.bodies.iter().enumerate() {
            let k = &s.bodies[bi];
            let tol = 1e-3;
            for j in 0..nb {
                for m in 0..k.len() - 1 {
                    let (a, b) = (k.point(m), k.point(m + 1));
                    let d = point_segment_distance((r[j], z[j]), (a[0], a[1]), (b[0], b[1]));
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

    fn redistribute(
        &self,
        scene: &Scene,
        steps: usize,
        s: &Snapshot<Self>,
        y: &[f64],
    ) -> Option<Vec<f64>> {
        let nb = self.n_bubble;
        let num = &scene.numerics;
        let bp = &s.solution.geom.pieces[0];
        let nseg = bp.segments();
        let lens: Vec<f64> = (0..nseg).map(|k| segment_arc_length(bp, k)).collect();
        let total: f64 = lens.iter().sum();
        // weighted length of each segment (density at its midpoint and quarter points)
        let weights: Vec<f64> = (0..nseg)
            .map(|k| {
                [0.25, 0.5, 0.75]
                    .iter()
                    .map(|&t| node_density(num, bp, k, t, total))
                    .sum::<f64>()
                    / 3.0
            })
            .collect();
        let spacing: Vec<f64> = lens.iter().zip(&weights).map(|(l, w)| l * w).collect();
        let (mn, mx) = spacing
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
        let smooth_now = num.smoothing_interval > 0 && steps.is_multiple_of(num.smoothing_interval);
        if mx <= num.redistribute_ratio * mn && !smooth_now {
            return None;
        }
        let phi = &s.solution.phi[..nb];
        let mphi = bp.even.second_derivatives(phi);
        let wtotal: f64 = spacing.iter().sum();
        let mut cum = vec![0.0; nseg + 1];
        for k in 0..nseg {
            cum[k + 1] = cum[k] + spacing[k];
        }
        let mut y = y.to_vec();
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
        Some(y)
    }

    /// A fold or a pinch of the bubble's meridian (`mesh::meridian_defect`).
    fn surface_diagnosis(&self, y: &[f64]) -> Option<String> {
        let nb = self.n_bubble;
        crate::mesh::meridian_defect(&y[..nb], &y[nb..2 * nb])
    }
}

/// Node density wanted along the bubble meridian at (segment k, t): uniform in arc
/// length, raised where the meridional curvature exceeds that of the equivalent sphere
/// (jet tips, necks): w = sqrt(1 + (c kappa L / pi)^2) with L the meridian length, at most
/// `numerics.max_node_density`.
fn node_density(num: &Numerics, piece: &Piece, k: usize, t: f64, length: f64) -> f64 {
    let q = num.curvature_refinement * piece.curvature_at(k, t) * length / PI;
    (1.0 + q * q).sqrt().min(num.max_node_density)
}

/// The axisymmetric simulation.
impl Simulation<Axisymmetric> {
    /// A simulation of `scene` on the axisymmetric boundary-element discretisation.
    pub fn new(scene: Scene) -> Result<Self, SimError> {
        let surface = Axisymmetric::new(&scene)?;
        Simulation::with_discretisation(scene, surface)
    }

    /// The node numbering and pieces of the meridian.
    pub fn topology(&self) -> &Topology {
        self.discretisation().topology()
    }

    /// Global node id of node `j` of body `b`.
    pub fn body_node(&self, b: usize, j: usize) -> usize {
        self.discretisation().body_node(b, j)
    }

    /// Total number of boundary nodes.
    pub fn n_nodes(&self) -> usize {
        self.discretisation().topology().n_nodes
    }

    /// Bubble node positions and potential.
    pub fn bubble_state(&self) -> (&[f64], &[f64], &[f64]) {
        let n = self.n_bubble();
        let y = self.state();
        (&y[..n], &y[n..2 * n], &y[2 * n..])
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
