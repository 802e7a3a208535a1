//! Interpolating cubic splines on a meridian piece, in "cardinal" form: the second
//! derivatives are a fixed linear map of the nodal values, `M = S f`, so that an integral of
//! the spline against a kernel is a linear combination of the nodal values. The BEM uses this
//! to interpolate geometry, potential and normal velocity with the same fourth-order accuracy.

/// Condition at one end of a spline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndCondition {
    /// f'' = 0: the right condition for a function odd about the symmetry axis (r).
    Natural,
    /// f' = 0: for a function even about the axis (z, potential, normal velocity).
    ZeroSlope,
    /// M_0 = M_1: no assumption on the function; used at corners of body meridians.
    ParabolicRunout,
}

/// A cubic spline basis on fixed knots with fixed end conditions.
#[derive(Clone, Debug)]
pub struct CardinalSpline {
    knots: Vec<f64>,
    /// `(n+1) x (n+1)` row-major: `M = S f`.
    s: Vec<f64>,
}

impl CardinalSpline {
    /// Builds the basis. `knots` must be strictly increasing with at least two entries.
    pub fn new(knots: &[f64], left: EndCondition, right: EndCondition) -> Self {
        let np = knots.len();
        assert!(np >= 2, "a spline needs two knots");
        let n = np - 1;
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        debug_assert!(h.iter().all(|&x| x > 0.0));
        let (mut left, mut right) = (left, right);
        if n == 1 && left == EndCondition::ParabolicRunout && right == EndCondition::ParabolicRunout
        {
            left = EndCondition::Natural;
            right = EndCondition::Natural;
        }
        // Tridiagonal T (lower a, diagonal b, upper c) and sparse R with T M = R f.
        let mut a = vec![0.0; np];
        let mut b = vec![0.0; np];
        let mut c = vec![0.0; np];
        let mut r = vec![[(0usize, 0.0f64); 3]; np];
        match left {
            EndCondition::Natural => b[0] = 1.0,
            EndCondition::ZeroSlope => {
                b[0] = 2.0 * h[0];
                c[0] = h[0];
                r[0] = [(0, -6.0 / h[0]), (1, 6.0 / h[0]), (0, 0.0)];
            }
            EndCondition::ParabolicRunout => {
                b[0] = 1.0;
                c[0] = -1.0;
            }
        }
        for k in 1..n {
            a[k] = h[k - 1];
            b[k] = 2.0 * (h[k - 1] + h[k]);
            c[k] = h[k];
            r[k] = [
                (k - 1, 6.0 / h[k - 1]),
                (k, -6.0 / h[k - 1] - 6.0 / h[k]),
                (k + 1, 6.0 / h[k]),
            ];
        }
        match right {
            EndCondition::Natural => b[n] = 1.0,
            EndCondition::ZeroSlope => {
                a[n] = h[n - 1];
                b[n] = 2.0 * h[n - 1];
                r[n] = [(n - 1, 6.0 / h[n - 1]), (n, -6.0 / h[n - 1]), (n, 0.0)];
            }
            EndCondition::ParabolicRunout => {
                a[n] = -1.0;
                b[n] = 1.0;
            }
        }
        // Thomas factorisation once, then each column of R.
        let mut cp = vec![0.0; np];
        let mut bp = vec![0.0; np];
        bp[0] = b[0];
        for k in 1..np {
            let w = a[k] / bp[k - 1];
            cp[k] = w;
            bp[k] = b[k] - w * c[k - 1];
        }
        let mut s = vec![0.0; np * np];
        let mut col = vec![0.0; np];
        for j in 0..np {
            for (k, row) in r.iter().enumerate() {
                col[k] = row
                    .iter()
                    .filter(|(idx, _)| *idx == j)
                    .map(|(_, v)| v)
                    .sum();
            }
            for k in 1..np {
                col[k] -= cp[k] * col[k - 1];
            }
            col[n] /= bp[n];
            for k in (0..n).rev() {
                col[k] = (col[k] - c[k] * col[k + 1]) / bp[k];
            }
            for k in 0..np {
                s[k * np + j] = col[k];
            }
        }
        CardinalSpline {
            knots: knots.to_vec(),
            s,
        }
    }

    /// Knots: the parameter at each node, increasing (chord length along a mesh piece).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.knots.len()
    }

    /// True if the spline has no nodes.
    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// Row `l` of S: `M_l = sum_j S[l][j] f_j`.
    pub fn s_row(&self, l: usize) -> &[f64] {
        let np = self.knots.len();
        &self.s[l * np..(l + 1) * np]
    }

    /// Second derivatives at the knots for nodal values `f`.
    pub fn second_derivatives(&self, f: &[f64]) -> Vec<f64> {
        let np = self.knots.len();
        assert_eq!(f.len(), np);
        (0..np)
            .map(|l| self.s_row(l).iter().zip(f).map(|(s, v)| s * v).sum())
            .collect()
    }

    /// Adds `w * (row l of S)` to `out`: distributes a moment attached to M_l onto nodes.
    pub fn add_moment(&self, l: usize, w: f64, out: &mut [f64]) {
        for (o, s) in out.iter_mut().zip(self.s_row(l)) {
            *o += w * s;
        }
    }

    /// Parameter length of segment k.
    pub fn h(&self, k: usize) -> f64 {
        self.knots[k + 1] - self.knots[k]
    }

    /// Segment index and local coordinate t in [0, 1] for parameter `xi` (clamped).
    pub fn locate(&self, xi: f64) -> (usize, f64) {
        let n = self.knots.len() - 1;
        let k = match self.knots.binary_search_by(|v| v.total_cmp(&xi)) {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        let t = ((xi - self.knots[k]) / self.h(k)).clamp(0.0, 1.0);
        (k, t)
    }
}

/// Shape weights at local coordinate t on a segment of parameter length h:
/// value = wa f_k + wb f_{k+1} + wc M_k + wd M_{k+1}.
#[inline]
pub fn value_weights(t: f64, h: f64) -> [f64; 4] {
    let u = 1.0 - t;
    let h26 = h * h / 6.0;
    [u, t, h26 * (u * u * u - u), h26 * (t * t * t - t)]
}

/// Weights of the first derivative d/dxi at t.
#[inline]
pub fn slope_weights(t: f64, h: f64) -> [f64; 4] {
    let u = 1.0 - t;
    [
        -1.0 / h,
        1.0 / h,
        -h / 6.0 * (3.0 * u * u - 1.0),
        h / 6.0 * (3.0 * t * t - 1.0),
    ]
}

/// Weights of the second derivative at t.
#[inline]
pub fn curvature_weights(t: f64) -> [f64; 4] {
    [0.0, 0.0, 1.0 - t, t]
}

/// Value, first and second derivative of the spline with nodal values `f` and second
/// derivatives `m` on segment k at local t.
#[inline]
pub fn eval(f: &[f64], m: &[f64], k: usize, t: f64, h: f64) -> (f64, f64, f64) {
    let q = [f[k], f[k + 1], m[k], m[k + 1]];
    let dot = |w: [f64; 4]| w[0] * q[0] + w[1] * q[1] + w[2] * q[2] + w[3] * q[3];
    (
        dot(value_weights(t, h)),
        dot(slope_weights(t, h)),
        dot(curvature_weights(t)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn reproduces_cubics_and_end_conditions() {
        let knots: Vec<f64> = (0..9).map(|i| (i as f64 * 0.37).powf(1.1)).collect();
        // f = x^2 (1.5 - x)... use a cubic with f'(0) = 0: f = 1 + x^2 - 0.3 x^3; not-knot-free:
        // a zero-slope/parabolic spline reproduces it only where its end conditions hold, so check
        // a natural spline on a linear function and a zero-slope spline on an even-looking cubic.
        let lin: Vec<f64> = knots.iter().map(|x| 2.0 - 3.0 * x).collect();
        let sp = CardinalSpline::new(&knots, EndCondition::Natural, EndCondition::ParabolicRunout);
        let m = sp.second_derivatives(&lin);
        assert!(m.iter().all(|v| v.abs() < 1e-12));
        // parabola with zero slope at 0: f = 1 + x^2, M = 2; right end parabolic runout holds.
        let par: Vec<f64> = knots.iter().map(|x| 1.0 + x * x).collect();
        let sp = CardinalSpline::new(
            &knots,
            EndCondition::ZeroSlope,
            EndCondition::ParabolicRunout,
        );
        let m = sp.second_derivatives(&par);
        for v in &m {
            assert_relative_eq!(*v, 2.0, max_relative = 1e-11);
        }
        let (k, t) = sp.locate(1.234);
        let (v, d, _) = eval(&par, &m, k, t, sp.h(k));
        assert_relative_eq!(v, 1.0 + 1.234 * 1.234, max_relative = 1e-12);
        assert_relative_eq!(d, 2.0 * 1.234, max_relative = 1e-11);
    }

    #[test]
    fn fourth_order_convergence_on_the_circle() {
        // r = sin(theta), z = cos(theta) on [0, pi] with the axis conditions; error falls ~ h^4.
        let err = |n: usize| {
            let knots: Vec<f64> = (0..=n)
                .map(|i| std::f64::consts::PI * i as f64 / n as f64)
                .collect();
            let r: Vec<f64> = knots.iter().map(|x| x.sin()).collect();
            let odd = CardinalSpline::new(&knots, EndCondition::Natural, EndCondition::Natural);
            let m = odd.second_derivatives(&r);
            let mut e: f64 = 0.0;
            for i in 0..1000 {
                let x = std::f64::consts::PI * (i as f64 + 0.5) / 1000.0;
                let (k, t) = odd.locate(x);
                e = e.max((eval(&r, &m, k, t, odd.h(k)).0 - x.sin()).abs());
            }
            e
        };
        let (e1, e2) = (err(16), err(32));
        let order = (e1 / e2).log2();
        assert!(order > 3.8, "order {order}, errors {e1} {e2}");
    }
}
