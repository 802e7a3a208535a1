//! Bodies in the three-dimensional liquid: their meshes checked, contact with the bubble, and
//! what the liquid does to them, from the phi_t solve with the mixed system's LU (the bubble
//! at the given phi_t, the bodies at the normal derivative of phi_t their motion imposes).
//!
//! On a body moving with velocity `v` and acceleration `a` (node by node), the time
//! derivative of `dphi/dn = v . n` following a surface point gives
//!
//!   d phi_t / dn = a . n + (v - grad phi) . n' - n . (grad grad phi) v,
//!
//! with `n' . t_k = -n . d_k v` (the rate of the normal from the surface gradient of `v`). The
//! Hessian at a node comes from a local quadratic fit of the surface, of phi and of psi
//! ([`fit_jet`]): in the frame `(t1, t2, n)` of the node, with the height `zeta(xi, eta)` and
//! phi's surface derivatives `f_k`, `f_kl`,
//!
//!   H_kl = f_kl - psi zeta_kl,   H_nk = psi_k + zeta_kl f_l,   H_nn = -(H_11 + H_22),
//!
//! (Laplace's equation for the last). It is the axisymmetric method's `m`-term condition
//! (`crate::axisym`) written on a surface. The pressure is then
//! `p = 1 - gravity (z - z_c) - phi_t - |grad phi|^2 / 2`.

use super::fit::{fit_jet, SurfaceJet};
use super::mesh::{cross, dot, norm, sub, TriangleMesh, Vec3};
use super::symmetry::Mirror;
use super::{Triangulated, TriangulatedSolution};
use crate::dynamics::{physics, Pressures, Snapshot};
use crate::scene::Scene;
use std::collections::HashSet;

/// Checks that `m` is a closed surface, or the part of one that the `cutting` planes keep
/// (every open edge on one of the planes), with every edge used once in each direction (a
/// consistent orientation), oriented into the liquid (a positive enclosed volume).
pub(crate) fn check_part(m: &TriangleMesh, cutting: &[Mirror]) -> Result<(), String> {
    if m.triangles.is_empty() {
        return Err("the surface has no triangles".into());
    }
    if let Some(t) = m.triangles.iter().find(|t| t.iter().any(|&v| v >= m.len())) {
        return Err(format!(
            "triangle {t:?} names a node beyond the {} given",
            m.len()
        ));
    }
    let mut edges = HashSet::new();
    for t in &m.triangles {
        for k in 0..3 {
            if !edges.insert((t[k], t[(k + 1) % 3])) {
                return Err(format!(
                    "the edge from node {} to node {} is used twice in the same direction: \
                     the triangles are not consistently oriented",
                    t[k],
                    t[(k + 1) % 3]
                ));
            }
        }
    }
    let on_plane = |a: usize, b: usize| {
        cutting.iter().any(|p| {
            let c = p.axis.index();
            m.nodes[a][c] == p.offset && m.nodes[b][c] == p.offset
        })
    };
    if let Some(&(a, b)) = edges
        .iter()
        .find(|&&(a, b)| !edges.contains(&(b, a)) && !on_plane(a, b))
    {
        return Err(format!(
            "the edge from node {a} to node {b} bounds one triangle only: the surface is not \
             closed (nor cut by a symmetry plane there)"
        ));
    }
    let patches = super::operators::flat_patches(m, &m.nodes);
    let (volume, _) = super::operators::volume_and_area(&patches, cutting);
    if volume <= 0.0 {
        return Err(format!(
            "the triangles enclose a volume of {volume:.3e}: they must be counter-clockwise \
             seen from the liquid"
        ));
    }
    Ok(())
}

/// The linear interpolation of nodal values at barycentric coordinates `l`.
#[inline]
fn at(f: [f64; 3], l: [f64; 3]) -> f64 {
    f[0] * l[0] + f[1] * l[1] + f[2] * l[2]
}

impl Triangulated {
    /// Whether a bubble node lies within 1e-3 of body `b`'s surface, or inside it: its signed
    /// distance along the normal of the nearest body node (or image of one).
    pub(crate) fn touches_body(&self, s: &TriangulatedSolution, b: usize) -> bool {
        let range = self.surfaces[b + 1].clone();
        s.positions[..self.mesh.len()].iter().any(|&x| {
            let mut nearest = (f64::INFINITY, 0.0);
            for i in range.clone() {
                for image in &self.part_images {
                    let y = image.point(s.positions[i]);
                    let d = sub(x, y);
                    let r = norm(d);
                    if r < nearest.0 {
                        nearest = (r, dot(d, image.vector(s.fits[i].normal)));
                    }
                }
            }
            nearest.1 < 1e-3
        })
    }

    /// The local fit at body node `i` of phi, psi and the velocity's three components.
    fn body_jet(&self, s: &TriangulatedSolution, velocity: &[Vec3], i: usize) -> SurfaceJet {
        // a ball wide enough for the quartic fit at every node (the octahedron's vertices
        // have four neighbours, not six)
        let stencil = self.stencil(&s.positions, i, self.options.fit_radius.max(3.0));
        let off = self.surfaces[self.node_surface[i]].start;
        let points: Vec<Vec3> = stencil.iter().map(|(q, _, _)| *q).collect();
        let mut values: Vec<Vec<f64>> = (0..5).map(|_| Vec::with_capacity(points.len())).collect();
        let vi = velocity[i - off];
        for (_, j, image) in &stencil {
            values[0].push(s.phi[*j] - s.phi[i]);
            values[1].push(s.psi[*j] - s.psi[i]);
            let vj = image.vector(velocity[j - off]);
            for c in 0..3 {
                values[2 + c].push(vj[c] - vi[c]);
            }
        }
        // the node fitted at t = 0 and at every solve since: its stencil determines a
        // quadratic surface
        fit_jet(s.positions[i], s.fits[i].normal, &points, &values)
            .expect("a body node that was fitted in the solve is fitted again")
    }

    /// Body pressures, forces and powers at a solved state (the core's `pressures`).
    pub(crate) fn body_pressures(
        &self,
        scene: &Scene,
        snap: &Snapshot<Self>,
        bubble_phi_t: Vec<f64>,
    ) -> Pressures {
        let s = &snap.solution;
        let nn = self.all.len();
        let n = self.mesh.len();
        let mut phit = vec![0.0; nn];
        phit[..n].copy_from_slice(&bubble_phi_t);
        let mut psit = vec![0.0; nn];
        let mut base = vec![0.0; nn];
        for (b, kin) in snap.bodies.iter().enumerate() {
            let range = self.surfaces[b + 1].clone();
            let velocity: Vec<Vec3> = (0..kin.len())
                .map(|j| {
                    let v = kin.velocity_of(j);
                    [v[0], v[1], v[2]]
                })
                .collect();
            for i in range.clone() {
                let j = i - range.start;
                let jet = self.body_jet(s, &velocity, i);
                let nrm = jet.normal;
                let [zxx, zxy, zyy] = jet.height;
                let [g1, g2, fxx, _, fyy] = jet.fields[0];
                let [psi1, psi2, ..] = jet.fields[1];
                let psi = s.psi[i];
                let h11 = fxx - psi * zxx;
                let h22 = fyy - psi * zyy;
                let hn1 = psi1 + zxx * g1 + zxy * g2;
                let hn2 = psi2 + zxy * g1 + zyy * g2;
                let hnn = -(h11 + h22);
                let v = velocity[j];
                let (v1, v2, vn) = (dot(v, jet.t1), dot(v, jet.t2), dot(v, nrm));
                let a = kin.acceleration_of(j);
                let an = dot([a[0], a[1], a[2]], nrm);
                // n . d_k v from the fitted velocity components
                let n_dv = |k: usize| (0..3).map(|c| nrm[c] * jet.fields[2 + c][k]).sum::<f64>();
                psit[i] = an
                    - (v1 - g1) * n_dv(0)
                    - (v2 - g2) * n_dv(1)
                    - (hn1 * v1 + hn2 * v2 + hnn * vn);
                base[i] = physics::pressure_less_phi_t(
                    scene,
                    s.positions[i][2],
                    psi * psi + g1 * g1 + g2 * g2,
                );
            }
        }
        self.solve_mixed(&s.operators, &s.lu, &mut phit, &mut psit);
        let parts = self.parts() as f64;
        let mut bodies = Vec::with_capacity(snap.bodies.len());
        let mut forces_z = Vec::with_capacity(snap.bodies.len());
        let mut powers = Vec::with_capacity(snap.bodies.len());
        for (b, kin) in snap.bodies.iter().enumerate() {
            let range = self.surfaces[b + 1].clone();
            let p: Vec<f64> = range.clone().map(|i| base[i] - phit[i]).collect();
            let (mut force, mut power) = (0.0, 0.0);
            for t in self.surface_triangles[b + 1].clone() {
                let tri = self.all.triangles[t].map(|v| v - range.start);
                let pt = tri.map(|v| p[v]);
                let vel: [[f64; 3]; 3] = tri.map(|v| {
                    let u = kin.velocity_of(v);
                    [u[0], u[1], u[2]]
                });
                for (q, l, w) in s.patches[t].rule() {
                    let pv = at(pt, l);
                    let v = [0, 1, 2].map(|c| at([vel[0][c], vel[1][c], vel[2][c]], l));
                    force -= w * pv * q.area_vector[2];
                    power += w * pv * dot(v, q.area_vector);
                }
            }
            bodies.push(p);
            forces_z.push(parts * force);
            powers.push(parts * power);
        }
        Pressures {
            bodies,
            probes: Vec::new(),
            forces_z,
            powers,
        }
    }

    /// The liquid's added-mass operator on body `b`'s nodes: `S[i][3 j + c] = d phi_t_i /
    /// d a_{j,c}`, `n` rows by `3 n` columns (the bubble held at phi_t = 0). One solve per
    /// column.
    pub(crate) fn nodal_added_mass(&self, snap: &Snapshot<Self>, b: usize) -> Vec<f64> {
        let s = &snap.solution;
        let nn = self.all.len();
        let range = self.surfaces[b + 1].clone();
        let n = range.len();
        let mut out = vec![0.0; n * 3 * n];
        for (j, g) in range.clone().enumerate() {
            for c in 0..3 {
                let mut phit = vec![0.0; nn];
                let mut psit = vec![0.0; nn];
                psit[g] = s.fits[g].normal[c];
                self.solve_mixed(&s.operators, &s.lu, &mut phit, &mut psit);
                for (i, k) in range.clone().enumerate() {
                    out[i * 3 * n + 3 * j + c] = phit[k];
                }
            }
        }
        out
    }

    /// Column `mode` of body `b`'s rigid-body added-mass matrix about `origin`: the
    /// generalised forces `-int phi_t N_k dS` (`N = (n, (x - origin) x n)`, k = 0..6) of the
    /// phi_t that a unit acceleration in mode `mode` (translations x, y, z, then rotations
    /// about x, y, z) makes, the bubble held at phi_t = 0. With symmetry planes the whole body
    /// is summed as the part times the number of parts, which holds for the modes the planes
    /// keep (z translation; rotation about z with the x and y planes): see
    /// [`Triangulated::rigid_added_mass`].
    pub(crate) fn rigid_added_mass_column(
        &self,
        snap: &Snapshot<Self>,
        b: usize,
        mode: usize,
        origin: Vec3,
    ) -> [f64; 6] {
        let s = &snap.solution;
        let nn = self.all.len();
        let range = self.surfaces[b + 1].clone();
        let generalised = |x: Vec3, n: Vec3| -> [f64; 6] {
            let m = cross(sub(x, origin), n);
            [n[0], n[1], n[2], m[0], m[1], m[2]]
        };
        let mut phit = vec![0.0; nn];
        let mut psit = vec![0.0; nn];
        for i in range.clone() {
            psit[i] = generalised(s.positions[i], s.fits[i].normal)[mode];
        }
        self.solve_mixed(&s.operators, &s.lu, &mut phit, &mut psit);
        let mut column = [0.0; 6];
        for t in self.surface_triangles[b + 1].clone() {
            let f = self.all.triangles[t].map(|v| phit[v]);
            for (q, l, w) in s.patches[t].rule() {
                let da = norm(q.area_vector);
                let big_n = generalised(q.y, [0, 1, 2].map(|c| q.area_vector[c] / da));
                for k in 0..6 {
                    column[k] -= self.parts() as f64 * w * da * at(f, l) * big_n[k];
                }
            }
        }
        column
    }

    /// Body `b`'s 6 x 6 rigid-body added-mass matrix about `origin` (rho R_max^3 for the
    /// translations, rho R_max^4 coupling, rho R_max^5 rotations), the bubble held at
    /// phi_t = 0. `None` for a model cut by symmetry planes (the modes the planes do not keep
    /// are not in the model).
    pub fn rigid_added_mass(
        &self,
        snap: &Snapshot<Self>,
        b: usize,
        origin: Vec3,
    ) -> Option<[[f64; 6]; 6]> {
        if self.parts() > 1 {
            return None;
        }
        let mut m = [[0.0; 6]; 6];
        for mode in 0..6 {
            let column = self.rigid_added_mass_column(snap, b, mode, origin);
            for k in 0..6 {
                m[k][mode] = column[k];
            }
        }
        Some(m)
    }
}
