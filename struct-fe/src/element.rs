//! 4-node axisymmetric continuum element in (r, z): plain bilinear (2 x 2 Gauss), incompatible
//! modes (QM6, equivalent to EAS-4) and mean dilatation (B-bar). All integrals include the full
//! circumference, `dV = 2 pi r det J d xi d eta`, so forces are in N and masses in kg.
//!
//! Element DOFs are ordered `[u_r0, u_z0, u_r1, u_z1, ...]`; strains `[e_rr, e_zz, e_tt,
//! gamma_rz]`. Gauss points are interior to the element, so never on the axis r = 0.

use nalgebra::{Matrix4, SMatrix, SVector};
use std::f64::consts::PI;

/// Element stiffness / mass matrix.
pub type Matrix8 = SMatrix<f64, 8, 8>;
/// Element DOF vector.
pub type Vector8 = SVector<f64, 8>;
type Matrix4x8 = SMatrix<f64, 4, 8>;

/// Element technology.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// Incompatible modes (Wilson-Taylor QM6, equivalent to EAS-4): no shear locking in thin
    /// plates, no volumetric locking. The default. Triangles fall back to the plain element.
    #[default]
    IncompatibleModes,
    /// Mean dilatation (B-bar): for nearly incompressible materials; still shear-locks in
    /// bending-dominated thin parts.
    MeanDilatation,
    /// Plain bilinear element with full 2 x 2 integration (for comparison).
    Plain,
}

const G: f64 = 0.577_350_269_189_625_8; // 1 / sqrt(3)
const GAUSS2: [(f64, f64); 2] = [(-G, 1.0), (G, 1.0)];
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// Shape functions and their reference derivatives at (xi, eta).
fn shape(xi: f64, eta: f64) -> ([f64; 4], [[f64; 2]; 4]) {
    let c = crate::mesh::CORNERS;
    let mut n = [0.0; 4];
    let mut dn = [[0.0; 2]; 4];
    for a in 0..4 {
        n[a] = 0.25 * (1.0 + c[a][0] * xi) * (1.0 + c[a][1] * eta);
        dn[a][0] = 0.25 * c[a][0] * (1.0 + c[a][1] * eta);
        dn[a][1] = 0.25 * c[a][1] * (1.0 + c[a][0] * xi);
    }
    (n, dn)
}

/// Geometry at a point: r, det J, inverse Jacobian (rows: d/dr, d/dz of xi and eta).
struct Point {
    n: [f64; 4],
    /// Physical derivatives dN/dr, dN/dz.
    dn: [[f64; 2]; 4],
    r: f64,
    det: f64,
    /// J^{-1}: [dxi/dr, deta/dr; dxi/dz, deta/dz] arranged so that
    /// d/dr = jinv[0][0] d/dxi + jinv[0][1] d/deta, d/dz = jinv[1][0] d/dxi + jinv[1][1] d/deta.
    jinv: [[f64; 2]; 2],
}

fn point(x: &[[f64; 2]; 4], xi: f64, eta: f64) -> Point {
    let (n, dnr) = shape(xi, eta);
    let mut j = [[0.0; 2]; 2]; // j[k][l] = d x_l / d xi_k
    let mut r = 0.0;
    for a in 0..4 {
        r += n[a] * x[a][0];
        for k in 0..2 {
            for l in 0..2 {
                j[k][l] += dnr[a][k] * x[a][l];
            }
        }
    }
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    // inverse of J (maps physical derivative from reference derivative): d/dx_l = sum_k
    // (J^{-1})_{lk} d/dxi_k with (J^{-1}) = [j11, -j01; -j10, j00] / det.
    let jinv = [
        [j[1][1] / det, -j[0][1] / det],
        [-j[1][0] / det, j[0][0] / det],
    ];
    let mut dn = [[0.0; 2]; 4];
    for a in 0..4 {
        for l in 0..2 {
            dn[a][l] = jinv[l][0] * dnr[a][0] + jinv[l][1] * dnr[a][1];
        }
    }
    Point {
        n,
        dn,
        r,
        det,
        jinv,
    }
}

/// Strain-displacement matrix of the compatible field.
fn b_matrix(p: &Point) -> Matrix4x8 {
    let mut b = Matrix4x8::zeros();
    for a in 0..4 {
        b[(0, 2 * a)] = p.dn[a][0];
        b[(2, 2 * a)] = p.n[a] / p.r;
        b[(3, 2 * a)] = p.dn[a][1];
        b[(1, 2 * a + 1)] = p.dn[a][1];
        b[(3, 2 * a + 1)] = p.dn[a][0];
    }
    b
}

/// Enhanced strain of the incompatible modes u_r, u_z += a (1 - xi^2) + b (1 - eta^2), with
/// derivatives taken through the centre Jacobian and scaled by (r0 det J0) / (r det J) so that
/// the modes have zero mean over the element volume (patch test in axisymmetry). The modes
/// have no hoop strain and no mass.
fn enhanced_matrix(p: &Point, centre: &Point, xi: f64, eta: f64) -> Matrix4<f64> {
    // (The scaling det J0 / det J of planar QM6 without the r ratio fails this patch test by
    // about 3 % next to the axis: see the test `constant_strain_patch_is_exact`.)
    let scale = centre.r * centre.det / (p.r * p.det);
    // reference derivatives of P1 = 1 - xi^2 and P2 = 1 - eta^2
    let dp = [[-2.0 * xi, 0.0], [0.0, -2.0 * eta]];
    let mut g = Matrix4::zeros();
    for (m, d) in dp.iter().enumerate() {
        let dr = scale * (centre.jinv[0][0] * d[0] + centre.jinv[0][1] * d[1]);
        let dz = scale * (centre.jinv[1][0] * d[0] + centre.jinv[1][1] * d[1]);
        // radial mode m
        g[(0, m)] = dr;
        g[(3, m)] = dz;
        // axial mode m
        g[(1, 2 + m)] = dz;
        g[(3, 2 + m)] = dr;
    }
    g
}

/// Precomputed data to recover element stresses from nodal displacements.
#[derive(Clone, Debug)]
pub struct StressRecovery {
    /// Strain at the element centre = `strain_at_centre * u_e`.
    pub strain_at_centre: Matrix4x8,
}

/// Stiffness of one element and its stress recovery operator.
pub fn stiffness(
    x: &[[f64; 2]; 4],
    d: &Matrix4<f64>,
    formulation: Formulation,
    triangle: bool,
) -> (Matrix8, StressRecovery) {
    let formulation = if triangle && formulation == Formulation::IncompatibleModes {
        Formulation::Plain
    } else {
        formulation
    };
    let centre = point(x, 0.0, 0.0);
    let b_centre = b_matrix(&centre);
    let mut k = Matrix8::zeros();
    match formulation {
        Formulation::Plain => {
            for &(xi, wx) in &GAUSS2 {
                for &(eta, we) in &GAUSS2 {
                    let p = point(x, xi, eta);
                    let b = b_matrix(&p);
                    let dv = 2.0 * PI * p.r * p.det * wx * we;
                    k += b.transpose() * d * b * dv;
                }
            }
            (
                k,
                StressRecovery {
                    strain_at_centre: b_centre,
                },
            )
        }
        Formulation::MeanDilatation => {
            // b_bar = (1/V) int m^T B dV
            let mut vol = 0.0;
            let mut bvol = SMatrix::<f64, 1, 8>::zeros();
            let mut pts = Vec::with_capacity(4);
            for &(xi, wx) in &GAUSS2 {
                for &(eta, we) in &GAUSS2 {
                    let p = point(x, xi, eta);
                    let b = b_matrix(&p);
                    let dv = 2.0 * PI * p.r * p.det * wx * we;
                    vol += dv;
                    bvol += (b.row(0) + b.row(1) + b.row(2)) * dv;
                    pts.push((b, dv));
                }
            }
            bvol /= vol;
            let bar = |b: &Matrix4x8| {
                let dil = (bvol - (b.row(0) + b.row(1) + b.row(2))) / 3.0;
                let mut out = *b;
                for i in 0..3 {
                    let row = out.row(i) + dil;
                    out.set_row(i, &row);
                }
                out
            };
            for (b, dv) in &pts {
                let bb = bar(b);
                k += bb.transpose() * d * bb * *dv;
            }
            (
                k,
                StressRecovery {
                    strain_at_centre: bar(&b_centre),
                },
            )
        }
        Formulation::IncompatibleModes => {
            let mut kaa = Matrix4::zeros();
            let mut kau = SMatrix::<f64, 4, 8>::zeros();
            for &(xi, wx) in &GAUSS2 {
                for &(eta, we) in &GAUSS2 {
                    let p = point(x, xi, eta);
                    let b = b_matrix(&p);
                    let g = enhanced_matrix(&p, &centre, xi, eta);
                    let dv = 2.0 * PI * p.r * p.det * wx * we;
                    k += b.transpose() * d * b * dv;
                    kau += g.transpose() * d * b * dv;
                    kaa += g.transpose() * d * g * dv;
                }
            }
            let kaa_inv = kaa.try_inverse().unwrap_or_else(Matrix4::zeros);
            k -= kau.transpose() * kaa_inv * kau;
            // The enhanced strain vanishes at the centre (its reference derivatives are -2 xi,
            // -2 eta), so the centre strain is the compatible one.
            let k = (k + k.transpose()) * 0.5;
            (
                k,
                StressRecovery {
                    strain_at_centre: b_centre,
                },
            )
        }
    }
}

/// Consistent mass matrix (3 x 3 Gauss, exact for straight-sided quadrilaterals).
pub fn consistent_mass(x: &[[f64; 2]; 4], density_kg_m3: f64) -> Matrix8 {
    let mut m = Matrix8::zeros();
    for &(xi, wx) in &GAUSS3 {
        for &(eta, we) in &GAUSS3 {
            let p = point(x, xi, eta);
            let dm = density_kg_m3 * 2.0 * PI * p.r * p.det * wx * we;
            for a in 0..4 {
                for b in 0..4 {
                    let v = p.n[a] * p.n[b] * dm;
                    m[(2 * a, 2 * b)] += v;
                    m[(2 * a + 1, 2 * b + 1)] += v;
                }
            }
        }
    }
    m
}

/// How the mass matrix is formed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassMatrix {
    /// Consistent mass (the default).
    #[default]
    Consistent,
    /// Row-sum lumped mass (positive for bilinear shape functions). On faceted curved shells
    /// it puts the mass on the nodes, which lie on the true surface.
    Lumped,
}

/// Element mass matrix of the requested kind.
pub fn mass(x: &[[f64; 2]; 4], density_kg_m3: f64, kind: MassMatrix) -> Matrix8 {
    let m = consistent_mass(x, density_kg_m3);
    match kind {
        MassMatrix::Consistent => m,
        MassMatrix::Lumped => Matrix8::from_diagonal(&Vector8::from_fn(|i, _| m.row(i).sum())),
    }
}

/// Volume of the solid of revolution swept by the element (m^3).
pub fn volume(x: &[[f64; 2]; 4]) -> f64 {
    let mut v = 0.0;
    for &(xi, wx) in &GAUSS2 {
        for &(eta, we) in &GAUSS2 {
            let p = point(x, xi, eta);
            v += 2.0 * PI * p.r * p.det * wx * we;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Material;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn quad(r0: f64, z0: f64, w: f64, h: f64, jitter: [f64; 8]) -> [[f64; 2]; 4] {
        [
            [r0 + jitter[0] * w, z0 + jitter[1] * h],
            [r0 + w + jitter[2] * w, z0 + jitter[3] * h],
            [r0 + w + jitter[4] * w, z0 + h + jitter[5] * h],
            [r0 + jitter[6] * w, z0 + h + jitter[7] * h],
        ]
    }

    fn rigid_axial(u: f64) -> Vector8 {
        Vector8::from_fn(|i, _| if i % 2 == 1 { u } else { 0.0 })
    }

    proptest! {
        // Identities (no external reference): element stiffness is symmetric, positive
        // semi-definite, the rigid axial translation is in its null space (the only rigid mode
        // of an axisymmetric solid), a uniform radial expansion u_r = c r is not (it strains
        // the hoop direction), and the consistent mass is symmetric positive definite and
        // carries the element's mass rho V in each direction.
        #[test]
        fn element_identities(
            r0 in 0.0f64..3.0, z0 in -1.0f64..1.0, w in 0.05f64..1.0, h in 0.05f64..1.0,
            jit in proptest::array::uniform8(-0.15f64..0.15),
            nu in 0.0f64..0.49, which in 0usize..3,
        ) {
            let x = quad(r0 + 0.2 * w, z0, w, h, jit);
            let mat = Material::isotropic("m", 2.0e11, nu, 7800.0);
            let d = mat.elasticity_matrix();
            let form = [Formulation::Plain, Formulation::MeanDilatation, Formulation::IncompatibleModes][which];
            let (k, _) = stiffness(&x, &d, form, false);
            let scale = k.abs().max();
            for i in 0..8 { for j in 0..8 {
                prop_assert!((k[(i, j)] - k[(j, i)]).abs() <= 1e-10 * scale);
            }}
            let f = k * rigid_axial(1.0);
            prop_assert!(f.abs().max() <= 1e-9 * scale, "rigid translation force {}", f.abs().max());
            let ur = Vector8::from_fn(|i, _| if i % 2 == 0 { x[i / 2][0] } else { 0.0 });
            prop_assert!((ur.transpose() * k * ur)[0] > 1e-6 * scale * ur.norm_squared());
            let eig = nalgebra::SymmetricEigen::new(k).eigenvalues;
            prop_assert!(eig.min() >= -1e-9 * scale);
            // exactly one zero eigenvalue (the axial translation)
            let zeros = eig.iter().filter(|&&e| e.abs() < 1e-8 * scale).count();
            prop_assert_eq!(zeros, 1);
            let m = consistent_mass(&x, 7800.0);
            let me = nalgebra::SymmetricEigen::new(m).eigenvalues;
            prop_assert!(me.min() > 0.0);
            let total: f64 = (rigid_axial(1.0).transpose() * m * rigid_axial(1.0))[0];
            prop_assert!((total - 7800.0 * volume(&x)).abs() <= 1e-10 * total);
        }
    }

    #[test]
    fn constant_strain_patch_is_exact() {
        // Patch-test identity: the field u_r = a r, u_z = b z has the constant strains
        // (a, b, a, 0); every formulation must recover them at the centre and store exactly the
        // strain energy (1/2) e' D e V (the enhanced modes must not be excited by a constant
        // stress, which needs their r-weighted zero mean), on a distorted element near the axis.
        let x = quad(
            0.05,
            0.1,
            0.5,
            0.4,
            [0.05, -0.02, 0.1, 0.04, -0.08, 0.03, 0.02, -0.05],
        );
        let d = Material::isotropic("m", 1.0, 0.3, 1.0).elasticity_matrix();
        let (a, b) = (1e-3, -2e-3);
        let u = Vector8::from_fn(|i, _| {
            if i % 2 == 0 {
                a * x[i / 2][0]
            } else {
                b * x[i / 2][1]
            }
        });
        let eps = nalgebra::Vector4::new(a, b, a, 0.0);
        let energy = (eps.transpose() * d * eps)[0] * volume(&x);
        for form in [
            Formulation::Plain,
            Formulation::MeanDilatation,
            Formulation::IncompatibleModes,
        ] {
            let (k, rec) = stiffness(&x, &d, form, false);
            let e = rec.strain_at_centre * u;
            for i in 0..4 {
                assert_relative_eq!(e[i], eps[i], epsilon = 1e-12);
            }
            assert_relative_eq!((u.transpose() * k * u)[0], energy, max_relative = 1e-12);
        }
    }
}
