//! MITC4, MITC3 and MITC3+ degenerated-continuum shell elements.
//!
//! Geometry from the nodal mid-surface points `x_i` and unit directors `V_i`:
//! `x(r, s, t) = sum h_i (x_i + t a/2 V_i)`, `a` the thickness, `t` in [-1, 1]. Displacements
//! with the nodal translations `u_i` and the nodal rotation vectors `theta_i` (global frame):
//! `u(r, s, t) = sum h_i (u_i + t a/2 theta_i x V_i)`. The covariant strains
//! `e_ij = (g_i . u_,j + g_j . u_,i) / 2` are taken to an orthonormal frame at each point
//! (`e3` along `g_t`) with the contravariant base vectors; `e_tt` is dropped (plane stress
//! along the director). Transverse shear strains are the assumed (tied) covariant fields:
//! MITC4 (Dvorkin & Bathe 1984) ties `e_rt` at (0, +-1) and `e_st` at (+-1, 0); MITC3 (Lee &
//! Bathe 2004) ties `e_rt` at (1/2, 0), `e_st` at (0, 1/2) and both at (1/2, 1/2):
//! `e_rt = e_rt(1) + c s`, `e_st = e_st(2) - c r`, `c = e_st(2) - e_rt(1) - e_st(3) + e_rt(3)`.
//!
//! MITC3+ (Lee, Lee & Bathe 2014, [`TriangleKind::Mitc3Plus`], experimental) adds a cubic
//! bubble on the rotations, condensed statically, and its own shear tying: MITC3 locks in
//! thin bending (`docs/SHELLS.md`).
//!
//! The rotation about the director has no stiffness of its own; a Hughes-Brezzi-type drilling
//! penalty `gamma * integral (theta . n - omega)^2 dA` ties it to the in-plane rotation
//! `omega = (e2 . du/dx1 - e1 . du/dx2) / 2` of the mid-surface displacement (rigid rotations
//! cost nothing), with `gamma = alpha G h` (Hughes & Brezzi 1989 take `gamma = G`), `G` the
//! in-plane shear modulus (`G12` for an orthotropic material). A penalty scaled on the bending
//! stiffness instead (`alpha D / A_e`) puts spurious drilling modes among the lowest bending
//! modes of thin plates (measured: `docs/SHELLS.md`); scaled on `G h` the drilling modes lie
//! far above them.
//!
//! DOF order per node: `ux, uy, uz, theta_x, theta_y, theta_z`.

use super::material::{MaterialMatrices, ShellSection};
use super::{ShellError, ShellResult};
use nalgebra::{DMatrix, DVector};

type V3 = [f64; 3];

/// Default drilling penalty factor `alpha` (see the module documentation).
pub const DEFAULT_DRILLING_FACTOR: f64 = 1e-3;

/// The geometry of one shell element: 3 (MITC3) or 4 (MITC4) mid-surface nodes,
/// counter-clockwise about the directors, and their directors (any length, normalised here).
#[derive(Clone, Copy, Debug)]
pub struct ElementGeometry<'a> {
    /// Element index used in error messages.
    pub element: usize,
    /// Mid-surface node positions, m.
    pub coords: &'a [V3],
    /// Nodal directors (normal to the mid-surface for a smooth shell).
    pub directors: &'a [V3],
}

/// Mass matrix kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MassKind {
    /// `rho * integral N' N dV` with the shell kinematics (rotary inertia rho h^3/12 from the
    /// director term) plus a consistent drilling inertia rho h^3/12 along the directors.
    #[default]
    Consistent,
    /// Row-sum nodal areas `A_i = integral h_i dA`: `rho h A_i` on each translation and
    /// `rho h^3/12 A_i` on each rotation.
    Lumped,
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
fn scale(a: V3, c: f64) -> V3 {
    [a[0] * c, a[1] * c, a[2] * c]
}
fn axpy(y: &mut V3, c: f64, x: V3) {
    y[0] += c * x[0];
    y[1] += c * x[1];
    y[2] += c * x[2];
}

/// Shape functions and their natural derivatives at (r, s).
struct Shape {
    h: [f64; 4],
    hr: [f64; 4],
    hs: [f64; 4],
}

fn shape(n: usize, r: f64, s: f64) -> Shape {
    if n == 4 {
        let rn = [-1.0, 1.0, 1.0, -1.0];
        let sn = [-1.0, -1.0, 1.0, 1.0];
        let mut sh = Shape {
            h: [0.0; 4],
            hr: [0.0; 4],
            hs: [0.0; 4],
        };
        for i in 0..4 {
            sh.h[i] = 0.25 * (1.0 + rn[i] * r) * (1.0 + sn[i] * s);
            sh.hr[i] = 0.25 * rn[i] * (1.0 + sn[i] * s);
            sh.hs[i] = 0.25 * sn[i] * (1.0 + rn[i] * r);
        }
        sh
    } else {
        Shape {
            h: [1.0 - r - s, r, s, 0.0],
            hr: [-1.0, 1.0, 0.0, 0.0],
            hs: [-1.0, 0.0, 1.0, 0.0],
        }
    }
}

/// In-plane quadrature: 2x2 Gauss (quadrilateral) or the 3-point rule of degree 2 (triangle).
fn plane_rule(n: usize) -> Vec<(f64, f64, f64)> {
    if n == 4 {
        let g = 1.0 / 3f64.sqrt();
        vec![(-g, -g, 1.0), (g, -g, 1.0), (g, g, 1.0), (-g, g, 1.0)]
    } else {
        let w = 1.0 / 6.0;
        vec![
            (1.0 / 6.0, 1.0 / 6.0, w),
            (2.0 / 3.0, 1.0 / 6.0, w),
            (1.0 / 6.0, 2.0 / 3.0, w),
        ]
    }
}

/// The 7-point rule of degree 5 on the triangle (MITC3+: cubic bubble).
fn seven_point_rule() -> Vec<(f64, f64, f64)> {
    let q = 15f64.sqrt();
    let (a1, b1, w1) = (
        (6.0 - q) / 21.0,
        (9.0 + 2.0 * q) / 21.0,
        (155.0 - q) / 2400.0,
    );
    let (a2, b2, w2) = (
        (6.0 + q) / 21.0,
        (9.0 - 2.0 * q) / 21.0,
        (155.0 + q) / 2400.0,
    );
    vec![
        (1.0 / 3.0, 1.0 / 3.0, 9.0 / 80.0),
        (a1, a1, w1),
        (b1, a1, w1),
        (a1, b1, w1),
        (a2, a2, w2),
        (b2, a2, w2),
        (a2, b2, w2),
    ]
}

/// Two-point Gauss rule through the thickness.
const THICKNESS_RULE: [(f64, f64); 2] = [
    (-0.577_350_269_189_625_8, 1.0),
    (0.577_350_269_189_625_8, 1.0),
];

/// Validated element data: unit directors, thickness; for MITC3+ the bubble director
/// `v4 = (V1 + V2 + V3)/3` and two unit axes normal to it carrying the bubble rotations.
struct Prepared {
    n: usize,
    x: Vec<V3>,
    v: Vec<V3>,
    a: f64,
    element: usize,
    plus: bool,
    v4: V3,
    bubble_axes: [V3; 2],
}

fn prepare(geom: &ElementGeometry, thickness_m: f64) -> ShellResult<Prepared> {
    let n = geom.coords.len();
    if n != 3 && n != 4 {
        return Err(ShellError::BadElement {
            element: geom.element,
            detail: format!("{n} nodes; MITC3 has 3 and MITC4 has 4"),
        });
    }
    if geom.directors.len() != n {
        return Err(ShellError::BadElement {
            element: geom.element,
            detail: format!("{} directors for {n} nodes", geom.directors.len()),
        });
    }
    if !(thickness_m.is_finite() && thickness_m > 0.0) {
        return Err(ShellError::InvalidProperty {
            property: "thickness_m",
            value: thickness_m,
            requirement: "a positive finite number",
        });
    }
    let mut v = Vec::with_capacity(n);
    for (i, d) in geom.directors.iter().enumerate() {
        let l = norm(*d);
        if !(l.is_finite() && l > 0.0) {
            return Err(ShellError::BadDirector {
                node: i,
                director: *d,
            });
        }
        v.push(scale(*d, 1.0 / l));
    }
    for c in geom.coords {
        if !c.iter().all(|x| x.is_finite()) {
            return Err(ShellError::NonFinite {
                what: format!("a node coordinate of element {}", geom.element),
            });
        }
    }
    let p = Prepared {
        n,
        x: geom.coords.to_vec(),
        v,
        a: thickness_m,
        element: geom.element,
        plus: false,
        v4: [0.0; 3],
        bubble_axes: [[0.0; 3]; 2],
    };
    // Corners and centre at the mid-surface: catches bow-ties that the Gauss points miss.
    let corners: &[(f64, f64)] = if n == 4 {
        &[
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (0.0, 0.0),
        ]
    } else {
        &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
    };
    for &(r, s) in corners {
        p.jacobian(r, s, 0.0)?;
    }
    Ok(p)
}

/// Base vectors and the Jacobian determinant at a point.
struct Frame {
    g: [V3; 3],
    det: f64,
}

impl Prepared {
    fn base(&self, sh: &Shape, t: f64) -> [V3; 3] {
        let mut gr = [0.0; 3];
        let mut gs = [0.0; 3];
        let mut gt = [0.0; 3];
        let ha = 0.5 * self.a;
        for i in 0..self.n {
            let p = [
                self.x[i][0] + t * ha * self.v[i][0],
                self.x[i][1] + t * ha * self.v[i][1],
                self.x[i][2] + t * ha * self.v[i][2],
            ];
            axpy(&mut gr, sh.hr[i], p);
            axpy(&mut gs, sh.hs[i], p);
            axpy(&mut gt, sh.h[i] * ha, self.v[i]);
        }
        [gr, gs, gt]
    }

    fn jacobian(&self, r: f64, s: f64, t: f64) -> ShellResult<Frame> {
        let sh = shape(self.n, r, s);
        let g = self.base(&sh, t);
        let det = dot(g[0], cross(g[1], g[2]));
        let rel = det / (norm(g[0]) * norm(g[1]) * norm(g[2]));
        if !(rel.is_finite() && rel > 1e-8) {
            return Err(ShellError::DegenerateElement {
                element: self.element,
                relative_det: if rel.is_finite() { rel } else { 0.0 },
                r,
                s,
                t,
            });
        }
        Ok(Frame { g, det })
    }

    /// Rows (length 6n) of the covariant strain components
    /// `[e_rr, e_ss, e_rs, e_rt, e_st]` (tensor components) at (r, s, t).
    fn covariant_rows(&self, r: f64, s: f64, t: f64) -> [Vec<f64>; 5] {
        let sh = shape(self.n, r, s);
        let [gr, gs, gt] = self.base(&sh, t);
        let nd = self.dofs();
        let mut rows: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0; nd]);
        let ha = 0.5 * self.a;
        // Rotation interpolation: h_i, or for MITC3+ f_i = h_i - f4/3 and the cubic bubble
        // f4 = 27 r s (1 - r - s).
        let (f4, f4r, f4s) = if self.plus {
            (
                27.0 * r * s * (1.0 - r - s),
                27.0 * s * (1.0 - 2.0 * r - s),
                27.0 * r * (1.0 - r - 2.0 * s),
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        // g . u_,k for k = r, s, t added with a factor into a row.
        let add = |row: &mut Vec<f64>, g: V3, k: usize, c: f64| {
            for i in 0..self.n {
                let vg = cross(self.v[i], g);
                let (du, dth) = match k {
                    0 => (sh.hr[i], (sh.hr[i] - f4r / 3.0) * t * ha),
                    1 => (sh.hs[i], (sh.hs[i] - f4s / 3.0) * t * ha),
                    _ => (0.0, (sh.h[i] - f4 / 3.0) * ha),
                };
                for d in 0..3 {
                    row[6 * i + d] += c * du * g[d];
                    row[6 * i + 3 + d] += c * dth * vg[d];
                }
            }
            if self.plus {
                let dth = match k {
                    0 => f4r * t * ha,
                    1 => f4s * t * ha,
                    _ => f4 * ha,
                };
                // g . (theta4 x V4), theta4 = sum_b alpha_b axis_b.
                for (b, axis) in self.bubble_axes.iter().enumerate() {
                    row[18 + b] += c * dth * dot(g, cross(*axis, self.v4));
                }
            }
        };
        add(&mut rows[0], gr, 0, 1.0);
        add(&mut rows[1], gs, 1, 1.0);
        add(&mut rows[2], gr, 1, 0.5);
        add(&mut rows[2], gs, 0, 0.5);
        add(&mut rows[3], gr, 2, 0.5);
        add(&mut rows[3], gt, 0, 0.5);
        add(&mut rows[4], gs, 2, 0.5);
        add(&mut rows[4], gt, 1, 0.5);
        rows
    }

    /// Number of element DOFs (6 per node, plus the two MITC3+ bubble rotations).
    fn dofs(&self) -> usize {
        6 * self.n + if self.plus { 2 } else { 0 }
    }

    /// Covariant rows with the assumed transverse shear (MITC4, MITC3 or MITC3+ tying).
    fn mitc_rows(&self, r: f64, s: f64, t: f64) -> [Vec<f64>; 5] {
        let mut rows = self.covariant_rows(r, s, t);
        let nd = self.dofs();
        let mut ert = vec![0.0; nd];
        let mut est = vec![0.0; nd];
        if self.plus {
            let d = 1.0e-4;
            let pa = self.covariant_rows(1.0 / 6.0, 2.0 / 3.0, t);
            let pb = self.covariant_rows(2.0 / 3.0, 1.0 / 6.0, t);
            let pc = self.covariant_rows(1.0 / 6.0, 1.0 / 6.0, t);
            let pd = self.covariant_rows(1.0 / 3.0 + d, 1.0 / 3.0 - 2.0 * d, t);
            let pe = self.covariant_rows(1.0 / 3.0 - 2.0 * d, 1.0 / 3.0 + d, t);
            let pf = self.covariant_rows(1.0 / 3.0 + d, 1.0 / 3.0 + d, t);
            for k in 0..nd {
                let c = (pf[3][k] - pd[3][k]) - (pf[4][k] - pe[4][k]);
                let m = (pc[3][k] + pc[4][k]) / 3.0;
                ert[k] = 2.0 / 3.0 * (pb[3][k] - 0.5 * pb[4][k]) + m + c / 3.0 * (3.0 * s - 1.0);
                est[k] = 2.0 / 3.0 * (pa[4][k] - 0.5 * pa[3][k]) + m + c / 3.0 * (1.0 - 3.0 * r);
            }
        } else if self.n == 4 {
            let a = self.covariant_rows(0.0, 1.0, t);
            let c = self.covariant_rows(0.0, -1.0, t);
            let b = self.covariant_rows(1.0, 0.0, t);
            let d = self.covariant_rows(-1.0, 0.0, t);
            for k in 0..nd {
                ert[k] = 0.5 * (1.0 + s) * a[3][k] + 0.5 * (1.0 - s) * c[3][k];
                est[k] = 0.5 * (1.0 + r) * b[4][k] + 0.5 * (1.0 - r) * d[4][k];
            }
        } else {
            let p1 = self.covariant_rows(0.5, 0.0, t);
            let p2 = self.covariant_rows(0.0, 0.5, t);
            let p3 = self.covariant_rows(0.5, 0.5, t);
            for k in 0..nd {
                let c = p2[4][k] - p1[3][k] - p3[4][k] + p3[3][k];
                ert[k] = p1[3][k] + c * s;
                est[k] = p2[4][k] - c * r;
            }
        }
        rows[3] = ert;
        rows[4] = est;
        rows
    }
}

/// Orthonormal frame at a point: `e3` along `g_t`, `e1` along `g_s x e3`.
fn local_frame(g: &[V3; 3]) -> [V3; 3] {
    let e3 = scale(g[2], 1.0 / norm(g[2]));
    let mut e1 = cross(g[1], e3);
    let l = norm(e1);
    e1 = scale(e1, 1.0 / l);
    let e2 = cross(e3, e1);
    [e1, e2, e3]
}

/// Transformation `T` (5 x 5) from the covariant tensor components
/// `[e_rr, e_ss, e_rs, e_rt, e_st]` to the local engineering strains
/// `[eps11, eps22, gamma12, gamma13, gamma23]`.
fn strain_transformation(g: &[V3; 3], det: f64, e: &[V3; 3]) -> [[f64; 5]; 5] {
    let gc = [
        scale(cross(g[1], g[2]), 1.0 / det),
        scale(cross(g[2], g[0]), 1.0 / det),
        scale(cross(g[0], g[1]), 1.0 / det),
    ];
    // c[i][a] = g^i . e_a
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for a in 0..3 {
            c[i][a] = dot(gc[i], e[a]);
        }
    }
    let pairs = [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)];
    let mut tm = [[0.0; 5]; 5];
    for (row, &(a, b)) in pairs.iter().enumerate() {
        let f = if a == b { 1.0 } else { 2.0 };
        for (col, &(i, j)) in pairs.iter().enumerate() {
            let v = if i == j {
                c[i][a] * c[i][b]
            } else {
                c[i][a] * c[j][b] + c[j][a] * c[i][b]
            };
            tm[row][col] = f * v;
        }
    }
    tm
}

/// The 5 x 5 constitutive matrix in the local frame `e`.
fn local_constitutive(
    m: &MaterialMatrices,
    axis_1: Option<V3>,
    e: &[V3; 3],
    element: usize,
) -> ShellResult<[[f64; 5]; 5]> {
    let mut c = [[0.0; 5]; 5];
    match axis_1 {
        None => {
            for i in 0..3 {
                for j in 0..3 {
                    c[i][j] = m.plane[i][j];
                }
            }
            c[3][3] = m.shear[0];
            c[4][4] = m.shear[1];
        }
        Some(d) => {
            let dn = dot(d, e[2]);
            let a = [
                d[0] - dn * e[2][0],
                d[1] - dn * e[2][1],
                d[2] - dn * e[2][2],
            ];
            let l = norm(a);
            if l.is_nan() || l <= 1e-6 * norm(d) {
                return Err(ShellError::MaterialAxisNormal { element, axis: d });
            }
            let (co, si) = (dot(a, e[0]) / l, dot(a, e[1]) / l);
            let te = [
                [co * co, si * si, co * si],
                [si * si, co * co, -co * si],
                [-2.0 * co * si, 2.0 * co * si, co * co - si * si],
            ];
            for i in 0..3 {
                for j in 0..3 {
                    let mut v = 0.0;
                    for k in 0..3 {
                        for l in 0..3 {
                            v += te[k][i] * m.plane[k][l] * te[l][j];
                        }
                    }
                    c[i][j] = v;
                }
            }
            let rm = [[co, si], [-si, co]];
            for i in 0..2 {
                for j in 0..2 {
                    c[3 + i][3 + j] =
                        rm[0][i] * m.shear[0] * rm[0][j] + rm[1][i] * m.shear[1] * rm[1][j];
                }
            }
        }
    }
    Ok(c)
}

/// Mid-surface frame for the drilling term: unit normal `n = g_r x g_s / |.|`, `e1` along
/// `g_r`, the area element `|g_r x g_s|` and the shape-function gradients in (e1, e2).
struct MidSurface {
    e1: V3,
    e2: V3,
    n: V3,
    da: f64,
    dh: Vec<[f64; 2]>,
    h: [f64; 4],
}

fn mid_surface(p: &Prepared, r: f64, s: f64) -> MidSurface {
    let sh = shape(p.n, r, s);
    let [gr, gs, _] = p.base(&sh, 0.0);
    let nn = cross(gr, gs);
    let da = norm(nn);
    let n = scale(nn, 1.0 / da);
    let e1 = scale(gr, 1.0 / norm(gr));
    let e2 = cross(n, e1);
    // [d/dr; d/ds] = J2 [d/dx1; d/dx2], J2 = [[gr.e1, gr.e2], [gs.e1, gs.e2]]
    let (j11, j12, j21, j22) = (dot(gr, e1), dot(gr, e2), dot(gs, e1), dot(gs, e2));
    let dj = j11 * j22 - j12 * j21;
    let dh = (0..p.n)
        .map(|i| {
            [
                (j22 * sh.hr[i] - j12 * sh.hs[i]) / dj,
                (-j21 * sh.hr[i] + j11 * sh.hs[i]) / dj,
            ]
        })
        .collect();
    MidSurface {
        e1,
        e2,
        n,
        da,
        dh,
        h: sh.h,
    }
}

/// Triangle formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TriangleKind {
    /// MITC3 (Lee & Bathe 2004). Locks in thin bending-dominated problems (`docs/SHELLS.md`).
    #[default]
    Mitc3,
    /// MITC3+ (Lee, Lee & Bathe 2014): a cubic bubble `f4 = 27 r s (1 - r - s)` on the
    /// rotations (`f_i = h_i - f4/3` for the corner rotations, two bubble rotations normal to
    /// the mean director, condensed statically), 7-point in-plane rule, and the MITC3+ shear
    /// tying at A (1/6, 2/3), B (2/3, 1/6), C (1/6, 1/6), D, E, F around the centroid
    /// (d = 1e-4). The mass matrix is that of MITC3 (no bubble inertia). Experimental: the
    /// tying is written from memory of the paper, and a triangle whose directors are tilted
    /// from its facet normal has a near-zero-energy mode (`docs/SHELLS.md`).
    Mitc3Plus,
}

/// Element stiffness matrix (6n x 6n, global frame) with the drilling penalty factor
/// `drilling_factor` (`alpha`, see the module documentation; [`DEFAULT_DRILLING_FACTOR`]);
/// triangles are MITC3 ([`TriangleKind::default`]).
pub fn element_stiffness(
    geom: &ElementGeometry,
    section: &ShellSection,
    drilling_factor: f64,
) -> ShellResult<DMatrix<f64>> {
    element_stiffness_with(geom, section, drilling_factor, TriangleKind::default())
}

/// [`element_stiffness`] with a choice of triangle formulation.
pub fn element_stiffness_with(
    geom: &ElementGeometry,
    section: &ShellSection,
    drilling_factor: f64,
    triangle: TriangleKind,
) -> ShellResult<DMatrix<f64>> {
    section.validate()?;
    if !(drilling_factor.is_finite() && drilling_factor > 0.0) {
        return Err(ShellError::InvalidProperty {
            property: "drilling_factor",
            value: drilling_factor,
            requirement: "a positive finite number",
        });
    }
    let mut p = prepare(geom, section.thickness_m)?;
    if p.n == 3 && triangle == TriangleKind::Mitc3Plus {
        let v4 = scale(
            [
                p.v[0][0] + p.v[1][0] + p.v[2][0],
                p.v[0][1] + p.v[1][1] + p.v[2][1],
                p.v[0][2] + p.v[1][2] + p.v[2][2],
            ],
            1.0 / 3.0,
        );
        let n4 = scale(v4, 1.0 / norm(v4));
        let e = [
            p.x[1][0] - p.x[0][0],
            p.x[1][1] - p.x[0][1],
            p.x[1][2] - p.x[0][2],
        ];
        let en = dot(e, n4);
        let e1 = [e[0] - en * n4[0], e[1] - en * n4[1], e[2] - en * n4[2]];
        let e1 = scale(e1, 1.0 / norm(e1));
        p.plus = true;
        p.v4 = v4;
        p.bubble_axes = [e1, cross(n4, e1)];
    }
    let nd = p.dofs();
    let mm = section.material.matrices();
    let axis = section.material.axis_1();
    let mut k = vec![0.0; nd * nd];
    let mut b = vec![[0.0; 5]; nd];
    let rule = if p.plus {
        seven_point_rule()
    } else {
        plane_rule(p.n)
    };
    for &(r, s, wp) in &rule {
        for &(t, wt) in &THICKNESS_RULE {
            let fr = p.jacobian(r, s, t)?;
            let e = local_frame(&fr.g);
            let tm = strain_transformation(&fr.g, fr.det, &e);
            let c = local_constitutive(&mm, axis, &e, p.element)?;
            let rows = p.mitc_rows(r, s, t);
            for (col, bc) in b.iter_mut().enumerate() {
                for a in 0..5 {
                    bc[a] = (0..5).map(|j| tm[a][j] * rows[j][col]).sum();
                }
            }
            let w = wp * wt * fr.det;
            for i in 0..nd {
                let mut cb = [0.0; 5];
                for a in 0..5 {
                    cb[a] = (0..5).map(|q| c[a][q] * b[i][q]).sum::<f64>() * w;
                }
                for j in i..nd {
                    let v: f64 = (0..5).map(|a| cb[a] * b[j][a]).sum();
                    k[i * nd + j] += v;
                }
            }
        }
    }
    for i in 0..nd {
        for j in 0..i {
            k[i * nd + j] = k[j * nd + i];
        }
    }
    // MITC3+: condense the two bubble rotations statically.
    let (k, nd) = if p.plus {
        let n = 18;
        let (b11, b12, b22) = (k[18 * nd + 18], k[18 * nd + 19], k[19 * nd + 19]);
        let det = b11 * b22 - b12 * b12;
        if !(det.is_finite() && det > 0.0) {
            return Err(ShellError::DegenerateElement {
                element: p.element,
                relative_det: 0.0,
                r: 1.0 / 3.0,
                s: 1.0 / 3.0,
                t: 0.0,
            });
        }
        let inv = [[b22 / det, -b12 / det], [-b12 / det, b11 / det]];
        let mut kc = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut v = k[i * nd + j];
                for a in 0..2 {
                    for c in 0..2 {
                        v -= k[i * nd + 18 + a] * inv[a][c] * k[(18 + c) * nd + j];
                    }
                }
                kc[i * n + j] = v;
            }
        }
        p.plus = false;
        (kc, n)
    } else {
        (k, nd)
    };
    let mut k = k;
    // Drilling penalty.
    let rule = plane_rule(p.n);
    let mids: Vec<MidSurface> = rule
        .iter()
        .map(|&(r, s, _)| mid_surface(&p, r, s))
        .collect();
    let gamma = drilling_factor * mm.plane[2][2] * p.a;
    for (q, m) in rule.iter().zip(&mids) {
        let mut row = vec![0.0; nd];
        for i in 0..p.n {
            for d in 0..3 {
                row[6 * i + d] = -0.5 * (m.dh[i][0] * m.e2[d] - m.dh[i][1] * m.e1[d]);
                row[6 * i + 3 + d] = m.h[i] * m.n[d];
            }
        }
        let w = gamma * q.2 * m.da;
        for i in 0..nd {
            for j in i..nd {
                k[i * nd + j] += w * row[i] * row[j];
            }
        }
    }
    for i in 0..nd {
        for j in 0..i {
            k[i * nd + j] = k[j * nd + i];
        }
    }
    Ok(DMatrix::from_row_slice(nd, nd, &k))
}

/// Element mass matrix (6n x 6n, global frame).
pub fn element_mass(
    geom: &ElementGeometry,
    section: &ShellSection,
    kind: MassKind,
) -> ShellResult<DMatrix<f64>> {
    section.validate()?;
    let p = prepare(geom, section.thickness_m)?;
    let nd = 6 * p.n;
    let rho = section.material.density_kg_m3();
    let a = p.a;
    let rot = rho * a.powi(3) / 12.0;
    let mut m = DMatrix::zeros(nd, nd);
    let rule = plane_rule(p.n);
    match kind {
        MassKind::Lumped => {
            for &(r, s, w) in &rule {
                let ms = mid_surface(&p, r, s);
                for i in 0..p.n {
                    let ai = w * ms.h[i] * ms.da;
                    for d in 0..3 {
                        m[(6 * i + d, 6 * i + d)] += rho * a * ai;
                        m[(6 * i + 3 + d, 6 * i + 3 + d)] += rot * ai;
                    }
                }
            }
        }
        MassKind::Consistent => {
            let ha = 0.5 * a;
            for &(r, s, wp) in &rule {
                for &(t, wt) in &THICKNESS_RULE {
                    let fr = p.jacobian(r, s, t)?;
                    let sh = shape(p.n, r, s);
                    // N: 3 x nd; u = sum h_i u_i + h_i t a/2 theta_i x V_i
                    let mut nmat = vec![[0.0; 3]; nd];
                    for i in 0..p.n {
                        let v = p.v[i];
                        let c = sh.h[i] * t * ha;
                        for d in 0..3 {
                            nmat[6 * i + d][d] = sh.h[i];
                        }
                        // theta x V: column for theta_x is e_x x V, etc.
                        for d in 0..3 {
                            let mut ed = [0.0; 3];
                            ed[d] = 1.0;
                            nmat[6 * i + 3 + d] = scale(cross(ed, v), c);
                        }
                    }
                    let w = rho * wp * wt * fr.det;
                    for i in 0..nd {
                        for j in 0..nd {
                            m[(i, j)] += w * dot(nmat[i], nmat[j]);
                        }
                    }
                }
                // Drilling inertia along the directors.
                let ms = mid_surface(&p, r, s);
                let w = rot * wp * ms.da;
                for i in 0..p.n {
                    for j in 0..p.n {
                        let c = w * ms.h[i] * ms.h[j];
                        for d in 0..3 {
                            for e in 0..3 {
                                m[(6 * i + 3 + d, 6 * j + 3 + e)] += c * p.v[i][d] * p.v[j][e];
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(m)
}

/// Consistent nodal loads (6n, moments zero) of a surface traction `traction_pa` (force per
/// mid-surface area, global components, Pa) and a pressure `pressure_pa` acting against the
/// element normal `g_r x g_s` (node order counter-clockwise about it): force density
/// `traction - pressure n`.
pub fn element_surface_load(
    geom: &ElementGeometry,
    traction_pa: V3,
    pressure_pa: f64,
) -> ShellResult<DVector<f64>> {
    let n = geom.coords.len();
    if n != 3 && n != 4 {
        return Err(ShellError::BadElement {
            element: geom.element,
            detail: format!("{n} nodes; MITC3 has 3 and MITC4 has 4"),
        });
    }
    // Mid-surface only: directors and thickness do not enter.
    let p = Prepared {
        n,
        x: geom.coords.to_vec(),
        v: vec![[0.0, 0.0, 1.0]; n],
        a: 0.0,
        element: geom.element,
        plus: false,
        v4: [0.0; 3],
        bubble_axes: [[0.0; 3]; 2],
    };
    let mut f = DVector::zeros(6 * n);
    for &(r, s, w) in &plane_rule(n) {
        let sh = shape(n, r, s);
        let [gr, gs, _] = p.base(&sh, 0.0);
        let nn = cross(gr, gs);
        let da = norm(nn);
        if !(da.is_finite() && da > 0.0) {
            return Err(ShellError::DegenerateElement {
                element: geom.element,
                relative_det: 0.0,
                r,
                s,
                t: 0.0,
            });
        }
        for i in 0..n {
            for d in 0..3 {
                f[6 * i + d] += w * sh.h[i] * (traction_pa[d] * da - pressure_pa * nn[d]);
            }
        }
    }
    Ok(f)
}

/// Consistent nodal forces of a pressure interpolated from its nodal values `p_j` with the
/// shape functions, acting against the element normal `g_r x g_s`: the force on node `i` is
/// `sum_j P[i][j] p_j` with `P[i][j] = -integral h_i h_j n dA` (N per Pa, global components;
/// moments zero, the load acts on the mid-surface). Exact for flat cells (2 x 2 Gauss on
/// quadrilaterals, the 3-point rule of degree 2 on triangles).
pub fn element_pressure_load_matrix(geom: &ElementGeometry) -> ShellResult<Vec<Vec<V3>>> {
    let n = geom.coords.len();
    if n != 3 && n != 4 {
        return Err(ShellError::BadElement {
            element: geom.element,
            detail: format!("{n} nodes; MITC3 has 3 and MITC4 has 4"),
        });
    }
    let p = Prepared {
        n,
        x: geom.coords.to_vec(),
        v: vec![[0.0, 0.0, 1.0]; n],
        a: 0.0,
        element: geom.element,
        plus: false,
        v4: [0.0; 3],
        bubble_axes: [[0.0; 3]; 2],
    };
    let mut out = vec![vec![[0.0; 3]; n]; n];
    for &(r, s, w) in &plane_rule(n) {
        let sh = shape(n, r, s);
        let [gr, gs, _] = p.base(&sh, 0.0);
        let nn = cross(gr, gs);
        let da = norm(nn);
        if !(da.is_finite() && da > 0.0) {
            return Err(ShellError::DegenerateElement {
                element: geom.element,
                relative_det: 0.0,
                r,
                s,
                t: 0.0,
            });
        }
        for i in 0..n {
            for j in 0..n {
                for d in 0..3 {
                    out[i][j][d] -= w * sh.h[i] * sh.h[j] * nn[d];
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shell::material::ShellMaterial;

    #[test]
    fn flat_square_has_six_rigid_modes() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let v = [[0.0, 0.0, 1.0]; 4];
        let sec = ShellSection::new(0.1, ShellMaterial::isotropic(1.0e6, 0.3, 1.0));
        let g = ElementGeometry {
            element: 0,
            coords: &x,
            directors: &v,
        };
        let k = element_stiffness(&g, &sec, DEFAULT_DRILLING_FACTOR).unwrap();
        let e = k.symmetric_eigenvalues();
        let mut e: Vec<f64> = e.iter().copied().collect();
        e.sort_by(f64::total_cmp);
        let max = e[23];
        assert!(e[5].abs() < 1e-12 * max, "{e:?}");
        assert!(e[6] > 1e-9 * max, "{e:?}");
    }

    #[test]
    fn bow_tie_is_rejected() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let v = [[0.0, 0.0, 1.0]; 4];
        let sec = ShellSection::new(0.1, ShellMaterial::isotropic(1.0e6, 0.3, 1.0));
        let g = ElementGeometry {
            element: 7,
            coords: &x,
            directors: &v,
        };
        assert!(matches!(
            element_stiffness(&g, &sec, DEFAULT_DRILLING_FACTOR),
            Err(ShellError::DegenerateElement { element: 7, .. })
        ));
    }
}
