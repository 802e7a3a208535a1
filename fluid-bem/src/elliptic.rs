//! Complete elliptic integrals of the first and second kind, K(m) and E(m), with the
//! parameter convention m = k^2, and their split into a smooth part and a logarithmic part
//! near m = 1, which the ring-source kernels need for singular integration.
//!
//! Everything is computed from the complementary parameter `m1 = 1 - m` so that values close
//! to the logarithmic singularity (m -> 1) keep full relative precision.

use std::f64::consts::PI;

/// K(m) and E(m) from the complementary parameter `m1 = 1 - m`, by the arithmetic-geometric
/// mean (quadratic convergence; about 5 iterations at moderate m, 7-8 as m1 -> 1e-12).
#[inline]
pub fn complete_k_e_from_m1(m1: f64) -> (f64, f64) {
    let (k, e, _) = complete_k_e_diff_from_m1(m1);
    (k, e)
}

/// K(m), E(m) and K(m) - E(m) from `m1 = 1 - m`; the difference is formed from the AGM sum
/// itself, so it keeps full relative precision as m -> 0 (where K - E ~ pi m / 4).
#[inline]
pub fn complete_k_e_diff_from_m1(m1: f64) -> (f64, f64, f64) {
    debug_assert!((0.0..=1.0).contains(&m1), "m1 = {m1} outside [0, 1]");
    let mut a = 1.0_f64;
    let mut b = m1.sqrt();
    // E = K (1 - sum_{n>=0} 2^(n-1) c_n^2), c_0^2 = m.
    let mut sum = 0.5 * (1.0 - m1);
    let mut pow2 = 0.5_f64;
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        pow2 *= 2.0;
        sum += pow2 * c * c;
        let a_next = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = a_next;
        if c.abs() <= 1e-16 * a {
            break;
        }
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum), k * sum)
}

/// K(m) and E(m) for the parameter m in [0, 1).
#[inline]
pub fn complete_k_e(m: f64) -> (f64, f64) {
    complete_k_e_from_m1(1.0 - m)
}

/// Split of K and E about their logarithmic singularity at m = 1:
/// `K(m) = smooth_k + log_k * ln(m1)` and `E(m) = smooth_e + log_e * ln(m1)`, where all four
/// coefficients are analytic in m1 on [0, 1]. Exactly, `log_k = -K(m1) / pi` and
/// `log_e = -(K(m1) - E(m1)) / pi` (the classical series of K and E about m = 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogSplit {
    /// Analytic part of K.
    pub smooth_k: f64,
    /// Analytic part of E.
    pub smooth_e: f64,
    /// Coefficient of ln(m1) in K.
    pub log_k: f64,
    /// Coefficient of ln(m1) in E.
    pub log_e: f64,
}

/// The split at complementary parameter `m1 > 0`.
#[inline]
pub fn log_split_from_m1(m1: f64) -> LogSplit {
    let (k, e) = complete_k_e_from_m1(m1);
    // K(m1) and E(m1): the integrals at parameter m1, i.e. complementary parameter 1 - m1.
    let (kc, _ec, kc_minus_ec) = complete_k_e_diff_from_m1(1.0 - m1);
    let log_k = -kc / PI;
    let log_e = -kc_minus_ec / PI;
    let ln_m1 = m1.ln();
    LogSplit {
        smooth_k: k - log_k * ln_m1,
        smooth_e: e - log_e * ln_m1,
        log_k,
        log_e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Brute-force K and E by composite Gauss-Legendre on the trigonometric form.
    fn brute(m: f64) -> (f64, f64) {
        let n = 20000;
        let h = 0.5 * PI / n as f64;
        let (mut k, mut e) = (0.0, 0.0);
        for i in 0..n {
            // midpoint rule is spectrally accurate for periodic-smooth integrands
            let t = (i as f64 + 0.5) * h;
            let s = t.sin();
            let d = (1.0 - m * s * s).sqrt();
            k += h / d;
            e += h * d;
        }
        (k, e)
    }

    #[test]
    fn agm_matches_quadrature_and_special_values() {
        let (k0, e0) = complete_k_e(0.0);
        assert_relative_eq!(k0, PI / 2.0, max_relative = 1e-15);
        assert_relative_eq!(e0, PI / 2.0, max_relative = 1e-15);
        for &m in &[0.1, 0.3, 0.5, 0.7, 0.9] {
            let (k, e) = complete_k_e(m);
            let (kb, eb) = brute(m);
            assert_relative_eq!(k, kb, max_relative = 1e-12);
            assert_relative_eq!(e, eb, max_relative = 1e-12);
        }
        // K(1/2) = Gamma(1/4)^2 / (4 sqrt(pi)) (A&S 17.3.?), Gamma(1/4) = 3.6256099082219083119
        let g = 3.625_609_908_221_908_f64;
        assert_relative_eq!(
            complete_k_e(0.5).0,
            g * g / (4.0 * PI.sqrt()),
            max_relative = 1e-14
        );
    }

    #[test]
    fn legendre_relation_holds() {
        // E K' + E' K - K K' = pi / 2
        for &m in &[1e-10, 1e-4, 0.2, 0.5, 0.8, 1.0 - 1e-6] {
            let (k, e) = complete_k_e(m);
            let (kp, ep) = complete_k_e(1.0 - m);
            assert_relative_eq!(e * kp + ep * k - k * kp, PI / 2.0, max_relative = 1e-13);
        }
    }

    #[test]
    fn log_split_reconstructs_and_has_the_known_limits() {
        for &m1 in &[1e-14, 1e-8, 1e-3, 0.1, 0.5, 0.9, 1.0] {
            let s = log_split_from_m1(m1);
            let (k, e) = complete_k_e_from_m1(m1);
            assert_relative_eq!(s.smooth_k + s.log_k * m1.ln(), k, max_relative = 1e-13);
            assert_relative_eq!(s.smooth_e + s.log_e * m1.ln(), e, max_relative = 1e-13);
        }
        // m1 -> 0: K = ln 4 - ln(m1)/2 + ..., E = 1 + ...
        let s = log_split_from_m1(1e-14);
        assert_relative_eq!(s.smooth_k, 4.0_f64.ln(), max_relative = 1e-10);
        assert_relative_eq!(s.log_k, -0.5, max_relative = 1e-12);
        assert_relative_eq!(s.smooth_e, 1.0, max_relative = 1e-10);
    }
}
