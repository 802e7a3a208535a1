//! Gauss rules on [0, 1]: Gauss-Legendre and the Gauss rule for the weight -ln(x), both by
//! Golub-Welsch from their three-term recurrences. The log-weighted recurrence is obtained by
//! the Stieltjes procedure on a graded discretisation of the measure, accurate to round-off.

use nalgebra::{DMatrix, SymmetricEigen};
use std::sync::OnceLock;

/// Nodes and weights of a quadrature rule on [0, 1].
#[derive(Clone, Debug)]
pub struct Rule {
    /// Nodes in [0, 1], increasing.
    pub nodes: Vec<f64>,
    /// Weights (they sum to 1 in both rules: the mass of dx and of -ln x dx on [0, 1]).
    pub weights: Vec<f64>,
}

impl Rule {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    /// True if the rule has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Golub-Welsch: nodes are the eigenvalues of the Jacobi matrix, weights mu0 times the squared
/// first components of the normalised eigenvectors.
fn golub_welsch(alpha: &[f64], beta_sqrt: &[f64], mu0: f64) -> Rule {
    let n = alpha.len();
    let mut j = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        j[(i, i)] = alpha[i];
        if i + 1 < n {
            j[(i, i + 1)] = beta_sqrt[i];
            j[(i + 1, i)] = beta_sqrt[i];
        }
    }
    let eig = SymmetricEigen::new(j);
    let mut pairs: Vec<(f64, f64)> = (0..n)
        .map(|k| (eig.eigenvalues[k], mu0 * eig.eigenvectors[(0, k)].powi(2)))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    Rule {
        nodes: pairs.iter().map(|p| p.0).collect(),
        weights: pairs.iter().map(|p| p.1).collect(),
    }
}

/// n-point Gauss-Legendre rule on [0, 1].
pub fn gauss_legendre(n: usize) -> Rule {
    assert!(n >= 1);
    let alpha = vec![0.0; n];
    let beta_sqrt: Vec<f64> = (1..n)
        .map(|k| {
            let k = k as f64;
            k / (4.0 * k * k - 1.0).sqrt()
        })
        .collect();
    let r = golub_welsch(&alpha, &beta_sqrt, 2.0);
    // refine the nodes by Newton on P_n to full precision, then map [-1, 1] -> [0, 1]
    let mut nodes = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    for &x0 in &r.nodes {
        let mut x = x0;
        let mut dp = 1.0;
        for _ in 0..3 {
            let (p, d) = legendre_and_derivative(n, x);
            dp = d;
            x -= p / d;
        }
        let (_, d) = legendre_and_derivative(n, x);
        dp = if d.is_finite() { d } else { dp };
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes.push(0.5 * (x + 1.0));
        weights.push(0.5 * w);
    }
    Rule { nodes, weights }
}

fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let p = if n == 0 { 1.0 } else { p1 };
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p, d)
}

/// n-point Gauss rule for `integral_0^1 f(x) (-ln x) dx`.
pub fn gauss_log(n: usize) -> Rule {
    assert!((1..=40).contains(&n));
    // Discretise the measure -ln(x) dx on dyadic intervals [2^-(j+1), 2^-j], j = 0..70, with a
    // 30-point Gauss-Legendre rule each: -ln x is analytic on each interval and the neglected
    // piece [0, 2^-71] carries 3e-20 of the mass.
    let gl = gauss_legendre(30);
    let mut xs = Vec::with_capacity(71 * 30);
    let mut ws = Vec::with_capacity(71 * 30);
    for j in 0..71 {
        let hi = 0.5_f64.powi(j);
        let lo = 0.5 * hi;
        for (x, w) in gl.nodes.iter().zip(&gl.weights) {
            let t = lo + (hi - lo) * x;
            xs.push(t);
            ws.push((hi - lo) * w * (-t.ln()));
        }
    }
    // Stieltjes procedure on the discrete measure.
    let m = xs.len();
    let mut p_prev = vec![0.0; m];
    let mut p = vec![1.0; m];
    let mut alpha = Vec::with_capacity(n);
    let mut beta = Vec::with_capacity(n);
    let mut norm_prev = 1.0;
    for k in 0..n {
        let norm: f64 = (0..m).map(|i| ws[i] * p[i] * p[i]).sum();
        let a = (0..m).map(|i| ws[i] * xs[i] * p[i] * p[i]).sum::<f64>() / norm;
        let b = if k == 0 { 0.0 } else { norm / norm_prev };
        alpha.push(a);
        beta.push(b);
        let next: Vec<f64> = (0..m).map(|i| (xs[i] - a) * p[i] - b * p_prev[i]).collect();
        p_prev = std::mem::replace(&mut p, next);
        norm_prev = norm;
    }
    let beta_sqrt: Vec<f64> = beta[1..].iter().map(|b| b.sqrt()).collect();
    golub_welsch(&alpha, &beta_sqrt, 1.0)
}

/// Cached rules (the BEM asks for the same few sizes millions of times).
pub fn cached_legendre(n: usize) -> &'static Rule {
    static CACHE: OnceLock<Vec<Rule>> = OnceLock::new();
    let c = CACHE.get_or_init(|| (0..=32).map(|k| gauss_legendre(k.max(1))).collect());
    &c[n]
}

/// Cached log-weighted rules.
pub fn cached_log(n: usize) -> &'static Rule {
    static CACHE: OnceLock<Vec<Rule>> = OnceLock::new();
    let c = CACHE.get_or_init(|| (0..=24).map(|k| gauss_log(k.max(1))).collect());
    &c[n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn legendre_integrates_polynomials_exactly() {
        for n in [1, 2, 5, 8, 16] {
            let r = gauss_legendre(n);
            for p in 0..(2 * n) {
                let q: f64 = r
                    .nodes
                    .iter()
                    .zip(&r.weights)
                    .map(|(x, w)| w * x.powi(p as i32))
                    .sum();
                assert_relative_eq!(q, 1.0 / (p as f64 + 1.0), max_relative = 1e-13);
            }
        }
    }

    #[test]
    fn log_rule_integrates_log_weighted_polynomials_exactly() {
        // integral_0^1 x^p (-ln x) dx = 1 / (p + 1)^2
        for n in [1, 3, 6, 10, 16] {
            let r = gauss_log(n);
            assert!(r.nodes.iter().all(|&x| x > 0.0 && x < 1.0));
            for p in 0..(2 * n) {
                let q: f64 = r
                    .nodes
                    .iter()
                    .zip(&r.weights)
                    .map(|(x, w)| w * x.powi(p as i32))
                    .sum();
                let exact = 1.0 / (p as f64 + 1.0).powi(2);
                assert_relative_eq!(q, exact, max_relative = 1e-12);
            }
        }
    }
}
