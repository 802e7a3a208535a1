//! Local quadratic fits at a node of a triangulated surface: the surface as a height function
//! over its tangent plane and the potential over the same coordinates, by least squares over
//! the nodes within a ball about the node (their mirror images included). They give the node's
//! normal, the sum of its principal curvatures and the surface gradient of the potential,
//! which flat triangles alone give only to first order.

use super::mesh::{cross, dot, norm, scale, sub, Vec3};
use nalgebra::{DMatrix, SMatrix, SVector};

/// Terms of the quartic fit (without the constant).
const QUARTIC_TERMS: usize = 14;

/// What a local fit gives at a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFit {
    /// Unit normal (on the side of the approximate normal it was given).
    pub normal: Vec3,
    /// Sum of the principal curvatures, positive where the surface is convex towards the
    /// normal's side (2 / R on a sphere with the normal outwards).
    pub curvature: f64,
    /// Surface gradient of the potential.
    pub gradient: Vec3,
}

/// Why a node cannot be fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FitError {
    /// Fewer neighbours than the fit's five coefficients, or neighbours on a line.
    #[error("the nodes about it do not determine a quadratic surface")]
    Degenerate,
}

/// A tangent frame `(t1, t2, n)` of the unit normal `n`, a function of `n` alone.
pub fn frame(n: Vec3) -> (Vec3, Vec3) {
    let a = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() <= n[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let t1 = cross(a, n);
    let t1 = scale(t1, 1.0 / norm(t1));
    (t1, cross(n, t1))
}

/// Fits the surface through `center` (potential `phi0`) and the `points` (position,
/// potential) about it, in the tangent frame of `approx_normal`.
pub fn fit_node(
    center: Vec3,
    phi0: f64,
    approx_normal: Vec3,
    points: &[(Vec3, f64)],
) -> Result<LocalFit, FitError> {
    if points.len() < 5 {
        return Err(FitError::Degenerate);
    }
    let n0 = scale(approx_normal, 1.0 / norm(approx_normal));
    let (t1, t2) = frame(n0);
    let local: Vec<(f64, f64, f64, f64)> = points
        .iter()
        .map(|(p, phi)| {
            let d = sub(*p, center);
            (dot(d, t1), dot(d, t2), dot(d, n0), phi - phi0)
        })
        .collect();
    let h = local
        .iter()
        .map(|l| (l.0 * l.0 + l.1 * l.1).sqrt())
        .fold(0.0, f64::max);
    if h == 0.0 {
        return Err(FitError::Degenerate);
    }
    // scaled coordinates u = xi / h, v = eta / h: rows [u, v, u^2, u v, v^2]
    let mut normal_matrix = SMatrix::<f64, 5, 5>::zeros();
    let mut rhs_height = SVector::<f64, 5>::zeros();
    let mut rhs_phi = SVector::<f64, 5>::zeros();
    for &(xi, eta, zeta, dphi) in &local {
        let (u, v) = (xi / h, eta / h);
        let row = SVector::<f64, 5>::from([u, v, u * u, u * v, v * v]);
        normal_matrix += row * row.transpose();
        rhs_height += row * zeta;
        rhs_phi += row * dphi;
    }
    let chol = normal_matrix.cholesky().ok_or(FitError::Degenerate)?;
    let ch = chol.solve(&rhs_height);
    let cp = chol.solve(&rhs_phi);
    // back to xi, eta: f = d xi + e eta + a xi^2 + b xi eta + c eta^2
    let (d, e) = (ch[0] / h, ch[1] / h);
    let (a, b, c) = (ch[2] / (h * h), ch[3] / (h * h), ch[4] / (h * h));
    let (pu, pv) = (cp[0] / h, cp[1] / h);
    let w2 = 1.0 + d * d + e * e;
    let w = w2.sqrt();
    let curvature =
        -((1.0 + e * e) * 2.0 * a - 2.0 * d * e * b + (1.0 + d * d) * 2.0 * c) / (w2 * w);
    let local_normal = [-d / w, -e / w, 1.0 / w];
    // surface gradient: g^{ab} phi_a T_b with T1 = (1, 0, d), T2 = (0, 1, e)
    let (g11, g12, g22) = (1.0 + d * d, d * e, 1.0 + e * e);
    let det = g11 * g22 - g12 * g12;
    let c1 = (g22 * pu - g12 * pv) / det;
    let c2 = (-g12 * pu + g11 * pv) / det;
    let local_gradient = [c1, c2, c1 * d + c2 * e];
    let to_global = |l: Vec3| -> Vec3 {
        let mut o = [0.0; 3];
        for k in 0..3 {
            o[k] = l[0] * t1[k] + l[1] * t2[k] + l[2] * n0[k];
        }
        o
    };
    Ok(LocalFit {
        normal: to_global(local_normal),
        curvature,
        gradient: to_global(local_gradient),
    })
}

/// Second-order description of a surface and of fields on it about a node, in the tangent
/// frame `(t1, t2, normal)` of the node's fitted normal: the surface is the height
/// `zeta(xi, eta)` over the tangent plane, a field is `f(xi, eta)` over the same coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceJet {
    /// First tangent.
    pub t1: Vec3,
    /// Second tangent.
    pub t2: Vec3,
    /// Unit normal (on the side of the approximate normal given).
    pub normal: Vec3,
    /// The height's second derivatives `[zeta_xx, zeta_xy, zeta_yy]` (its first vanish in
    /// this frame, to the fit's accuracy): minus the curvature tensor in the normal's sense.
    pub height: [f64; 3],
    /// Per field: `[f_x, f_y, f_xx, f_xy, f_yy]`.
    pub fields: Vec<[f64; 5]>,
}

/// Fits the surface through `center` and the `points` about it, and the fields given at the
/// points as differences from their values at the centre (`values[k][p]`: field `k` at point
/// `p`), by quadratic least squares in the frame of the normal a first fit (in the frame of
/// `approx_normal`) gives.
pub fn fit_jet(
    center: Vec3,
    approx_normal: Vec3,
    points: &[Vec3],
    values: &[Vec<f64>],
) -> Result<SurfaceJet, FitError> {
    let with_phi: Vec<(Vec3, f64)> = points.iter().map(|p| (*p, 0.0)).collect();
    let first = fit_node(center, 0.0, approx_normal, &with_phi)?;
    let n0 = first.normal;
    let (t1, t2) = frame(n0);
    let local: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|p| {
            let d = sub(*p, center);
            (dot(d, t1), dot(d, t2), dot(d, n0))
        })
        .collect();
    let h = local
        .iter()
        .map(|l| (l.0 * l.0 + l.1 * l.1).sqrt())
        .fold(0.0, f64::max);
    if h == 0.0 {
        return Err(FitError::Degenerate);
    }
    // a quartic where the stencil has the points for it (the even quartic terms of a curved
    // surface otherwise bias the second derivatives by O(h^2) with a large constant: 3 % on a
    // sphere at 26 edges round), else the quadratic
    let terms = if local.len() >= QUARTIC_TERMS + 4 {
        QUARTIC_TERMS
    } else {
        5
    };
    let basis = |u: f64, v: f64| -> [f64; QUARTIC_TERMS] {
        [
            u,
            v,
            u * u,
            u * v,
            v * v,
            u * u * u,
            u * u * v,
            u * v * v,
            v * v * v,
            u * u * u * u,
            u * u * u * v,
            u * u * v * v,
            u * v * v * v,
            v * v * v * v,
        ]
    };
    let mut normal_matrix = DMatrix::<f64>::zeros(terms, terms);
    let mut rhs = DMatrix::<f64>::zeros(terms, values.len() + 1);
    for (p, &(xi, eta, zeta)) in local.iter().enumerate() {
        let row = basis(xi / h, eta / h);
        for a in 0..terms {
            for b in 0..terms {
                normal_matrix[(a, b)] += row[a] * row[b];
            }
            rhs[(a, 0)] += row[a] * zeta;
            for (k, field) in values.iter().enumerate() {
                rhs[(a, k + 1)] += row[a] * field[p];
            }
        }
    }
    // the quadratic's normal equations are the quartic's leading 5 x 5 block: where the
    // quartic's are singular (points on a few lines), the quadratic fit of the same points
    let c = match normal_matrix.clone().cholesky() {
        Some(chol) => chol.solve(&rhs),
        None if terms > 5 => {
            let quadratic = normal_matrix.view((0, 0), (5, 5)).into_owned();
            let chol = quadratic.cholesky().ok_or(FitError::Degenerate)?;
            chol.solve(&rhs.rows(0, 5).into_owned())
        }
        None => return Err(FitError::Degenerate),
    };
    let derivatives = |k: usize| -> [f64; 5] {
        [
            c[(0, k)] / h,
            c[(1, k)] / h,
            2.0 * c[(2, k)] / (h * h),
            c[(3, k)] / (h * h),
            2.0 * c[(4, k)] / (h * h),
        ]
    };
    let height = derivatives(0);
    let fields = (0..values.len()).map(|k| derivatives(k + 1)).collect();
    Ok(SurfaceJet {
        t1,
        t2,
        normal: n0,
        height: [height[2], height[3], height[4]],
        fields,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Nodes of a sphere of radius R about a point on it, in rings, with a linear potential.
    fn sphere_patch(r: f64, h: f64, tilt: Vec3) -> (Vec3, Vec<(Vec3, f64)>) {
        let at = |theta: f64, az: f64| -> Vec3 {
            // about the pole (0, 0, r), then rotated so the pole is along `tilt`
            let p = [
                r * theta.sin() * az.cos(),
                r * theta.sin() * az.sin(),
                r * theta.cos(),
            ];
            let n = scale(tilt, 1.0 / norm(tilt));
            let (t1, t2) = frame(n);
            let mut o = [0.0; 3];
            for k in 0..3 {
                o[k] = p[0] * t1[k] + p[1] * t2[k] + p[2] * n[k];
            }
            o
        };
        let phi = |p: Vec3| 0.3 * p[0] - 0.7 * p[1] + 0.2 * p[2];
        let mut pts = Vec::new();
        for ring in 1..=2 {
            for k in 0..(6 * ring) {
                let az = 2.0 * std::f64::consts::PI * (k as f64 + 0.37 * ring as f64)
                    / (6 * ring) as f64;
                let p = at(ring as f64 * h / r, az);
                pts.push((p, phi(p)));
            }
        }
        let c = at(0.0, 0.0);
        (c, pts)
    }

    #[test]
    fn a_fit_on_a_sphere_gives_its_normal_curvature_and_the_tangential_gradient() {
        let r = 0.8;
        let tilt = [0.3, -0.5, 0.8];
        let mut errors = Vec::new();
        for h in [0.1, 0.05, 0.025] {
            let (c, pts) = sphere_patch(r, h, tilt);
            let phi0 = 0.3 * c[0] - 0.7 * c[1] + 0.2 * c[2];
            // approximate normal off by a few degrees
            let approx = [tilt[0] + 0.05, tilt[1], tilt[2]];
            let fit = fit_node(c, phi0, approx, &pts).unwrap();
            let n_true = scale(tilt, 1.0 / norm(tilt));
            let grad = [0.3, -0.7, 0.2];
            let g_tan = sub(grad, scale(n_true, dot(grad, n_true)));
            let normal_error = norm(sub(fit.normal, n_true));
            let curvature_error = (fit.curvature - 2.0 / r).abs() * r / 2.0;
            let gradient_error = norm(sub(fit.gradient, g_tan)) / norm(g_tan);
            errors.push([normal_error, curvature_error, gradient_error]);
        }
        println!("errors (normal, curvature, gradient) at h = 0.1, 0.05, 0.025: {errors:?}");
        for k in 0..3 {
            assert!(errors[2][k] < 2e-3, "{errors:?}");
            // second order or better for each
            assert!(
                errors[1][k] < 0.3 * errors[0][k] || errors[1][k] < 1e-12,
                "{errors:?}"
            );
        }
    }

    #[test]
    fn too_few_neighbours_are_refused() {
        let pts = vec![([1.0, 0.0, 0.0], 0.0); 4];
        assert_eq!(
            fit_node([0.0; 3], 0.0, [0.0, 0.0, 1.0], &pts),
            Err(FitError::Degenerate)
        );
    }

    #[test]
    fn the_tangent_frame_is_orthonormal() {
        for n in [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [0.6, 0.0, -0.8],
            [0.48, 0.6, 0.64],
        ] {
            let (t1, t2) = frame(n);
            assert_relative_eq!(dot(t1, t1), 1.0, epsilon = 1e-14);
            assert_relative_eq!(dot(t2, t2), 1.0, epsilon = 1e-14);
            assert_relative_eq!(dot(t1, n), 0.0, epsilon = 1e-14);
            assert_relative_eq!(dot(t2, n), 0.0, epsilon = 1e-14);
            assert_relative_eq!(dot(cross(t1, t2), n), 1.0, epsilon = 1e-14);
        }
    }
}
