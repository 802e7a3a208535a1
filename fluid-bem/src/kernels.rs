//! Axisymmetric ring-source kernels of the 3D Laplace equation.
//!
//! For a source ring through (r, z) with unit normal (n_r, n_z) and a field point (r0, z0),
//! with A = (r + r0)^2 + (z - z0)^2, B = (r - r0)^2 + (z - z0)^2, m = 4 r r0 / A and
//! m1 = 1 - m = B / A, the azimuthal integrals are
//!   G    = int_0^{2 pi} dtheta / |x - y|            = 4 K(m) / sqrt(A),
//!   dG/dn = int_0^{2 pi} n . grad_y (1/|x - y|) dtheta = -(n_r t_r + n_z t_z),
//!   t_r = 2 / (r sqrt(A)) [K + (r^2 - r0^2 - (z - z0)^2) E / B],  t_z = 4 (z - z0) E / (B sqrt(A)).
//! The functions here return both multiplied by the source radius r (the surface measure is
//! r ds dtheta), which removes the 1/r of t_r on the axis.

use crate::elliptic::{complete_k_e_from_m1, log_split_from_m1};

/// Number of kernel evaluations so far (only with the `kernel-count` feature, for the
/// benchmark's cost model).
#[cfg(feature = "kernel-count")]
pub static EVALUATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

#[inline]
fn count() {
    #[cfg(feature = "kernel-count")]
    EVALUATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// A point of a source meridian: position and unit normal (into the liquid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourcePoint {
    /// Radial coordinate, R_max.
    pub r: f64,
    /// Axial coordinate, R_max.
    pub z: f64,
    /// Radial component of the unit normal.
    pub nr: f64,
    /// Axial component of the unit normal.
    pub nz: f64,
}

impl SourcePoint {
    /// The mirror image in the wall z = 0.
    #[inline]
    pub fn mirrored(self) -> Self {
        SourcePoint {
            r: self.r,
            z: -self.z,
            nr: self.nr,
            nz: -self.nz,
        }
    }
}

/// r G and r dG/dn for given values of the two elliptic integrals (linear in them).
#[inline(always)]
fn ring_from_k_e(k: f64, e: f64, s: SourcePoint, r0: f64, z0: f64, a: f64, b: f64) -> (f64, f64) {
    let sa = a.sqrt();
    let dz = s.z - z0;
    let rg = 4.0 * s.r * k / sa;
    let rtr = 2.0 / sa * (k + (s.r * s.r - r0 * r0 - dz * dz) / b * e);
    let rtz = s.r * dz * 4.0 * e / (b * sa);
    (rg, -(s.nr * rtr + s.nz * rtz))
}

#[inline(always)]
fn a_b(s: SourcePoint, r0: f64, z0: f64) -> (f64, f64) {
    let dz = s.z - z0;
    let a = (s.r + r0) * (s.r + r0) + dz * dz;
    let b = (s.r - r0) * (s.r - r0) + dz * dz;
    (a, b)
}

/// `(r G, r dG/dn)` at a regular (non-coincident) point.
#[inline]
pub fn ring(s: SourcePoint, r0: f64, z0: f64) -> (f64, f64) {
    count();
    let (a, b) = a_b(s, r0, z0);
    let (k, e) = complete_k_e_from_m1((b / a).min(1.0));
    ring_from_k_e(k, e, s, r0, z0, a, b)
}

/// Lanes of [`ring_batch`]: independent evaluations advanced together (as SIMD lanes where
/// the CPU has them), so that their AGM iterations, chains of square roots that are slow one
/// at a time, overlap.
pub const RING_LANES: usize = 8;

/// `(r G, r dG/dn)` at up to [`RING_LANES`] source points for one field point, bitwise equal
/// to [`ring`] at each: every lane does the scalar operations in the scalar order (IEEE
/// arithmetic without contraction, whatever the vector width), and a lane whose AGM has
/// converged is frozen while the others iterate (its values are selected, not recomputed).
/// `srcs` must hold 1 to `RING_LANES` points; `out[..srcs.len()]` is written.
#[inline]
pub fn ring_batch(srcs: &[SourcePoint], r0: f64, z0: f64, out: &mut [(f64, f64); RING_LANES]) {
    assert!(
        (1..=RING_LANES).contains(&srcs.len()),
        "ring_batch takes 1 to {RING_LANES} points, not {}",
        srcs.len()
    );
    // Padding lanes repeat the first point (finite, and as quick to converge).
    let mut lanes = [srcs[0]; RING_LANES];
    lanes[..srcs.len()].copy_from_slice(srcs);
    for _ in srcs {
        count();
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { ring_lanes_avx2(&lanes, r0, z0, out) };
        return;
    }
    ring_lanes(&lanes, r0, z0, out);
}

/// [`ring_lanes`] compiled for AVX2 (four lanes per instruction).
///
/// # Safety
/// Only on a CPU with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn ring_lanes_avx2(
    lanes: &[SourcePoint; RING_LANES],
    r0: f64,
    z0: f64,
    out: &mut [(f64, f64); RING_LANES],
) {
    ring_lanes(lanes, r0, z0, out)
}

/// `old` where `keep` is all ones, else `new` (a branch-free select the vectoriser keeps).
#[inline(always)]
fn select(keep: u64, old: f64, new: f64) -> f64 {
    f64::from_bits((old.to_bits() & keep) | (new.to_bits() & !keep))
}

/// The kernels of all lanes: `a_b`, the AGM of `elliptic::complete_k_e_diff_from_m1` and
/// `ring_from_k_e`, lane by lane.
#[inline(always)]
fn ring_lanes(
    lanes: &[SourcePoint; RING_LANES],
    r0: f64,
    z0: f64,
    out: &mut [(f64, f64); RING_LANES],
) {
    const L: usize = RING_LANES;
    let (mut big_a, mut big_b, mut m1) = ([0.0_f64; L], [0.0_f64; L], [0.0_f64; L]);
    for l in 0..L {
        let (a, b) = a_b(lanes[l], r0, z0);
        big_a[l] = a;
        big_b[l] = b;
        m1[l] = (b / a).min(1.0);
    }
    let mut a = [1.0_f64; L];
    let mut b = [0.0_f64; L];
    let mut sum = [0.0_f64; L];
    // All ones once a lane has converged.
    let mut frozen = [0_u64; L];
    for l in 0..L {
        b[l] = m1[l].sqrt();
        sum[l] = 0.5 * (1.0 - m1[l]);
    }
    let mut pow2 = 0.5_f64;
    for _ in 0..40 {
        pow2 *= 2.0;
        for l in 0..L {
            let c = 0.5 * (a[l] - b[l]);
            let sum_next = sum[l] + pow2 * c * c;
            let a_next = 0.5 * (a[l] + b[l]);
            let b_next = (a[l] * b[l]).sqrt();
            let keep = frozen[l];
            sum[l] = select(keep, sum[l], sum_next);
            a[l] = select(keep, a[l], a_next);
            b[l] = select(keep, b[l], b_next);
            frozen[l] = keep | u64::from(c.abs() <= 1e-16 * a_next).wrapping_neg();
        }
        if frozen.iter().all(|&f| f != 0) {
            break;
        }
    }
    for l in 0..L {
        let k = std::f64::consts::PI / (2.0 * a[l]);
        let e = k * (1.0 - sum[l]);
        out[l] = ring_from_k_e(k, e, lanes[l], r0, z0, big_a[l], big_b[l]);
    }
}

/// The kernels split about their logarithmic singularity:
/// `(r G, r dG/dn) = smooth + log_coefficient * ln(m1)`, with both parts smooth.
/// Returns `(smooth, log_coefficient, ln(m1))`.
#[inline]
pub fn ring_log_split(s: SourcePoint, r0: f64, z0: f64) -> ((f64, f64), (f64, f64), f64) {
    count();
    let (a, b) = a_b(s, r0, z0);
    let m1 = (b / a).min(1.0);
    let sp = log_split_from_m1(m1);
    let smooth = ring_from_k_e(sp.smooth_k, sp.smooth_e, s, r0, z0, a, b);
    let logc = ring_from_k_e(sp.log_k, sp.log_e, s, r0, z0, a, b);
    (smooth, logc, m1.ln())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// Brute-force azimuthal integration of 1/|x - y| and n . grad_y (1/|x - y|), times r.
    fn brute(s: SourcePoint, r0: f64, z0: f64) -> (f64, f64) {
        let n = 4000;
        let (mut g, mut h) = (0.0, 0.0);
        for i in 0..n {
            let th = 2.0 * PI * (i as f64 + 0.5) / n as f64;
            let (c, sn) = (th.cos(), th.sin());
            let y = [s.r * c, s.r * sn, s.z];
            let ny = [s.nr * c, s.nr * sn, s.nz];
            let d = [y[0] - r0, y[1], y[2] - z0];
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            g += 1.0 / dist;
            // grad_y (1/|x-y|) = -(y - x)/|y - x|^3
            h += -(ny[0] * d[0] + ny[1] * d[1] + ny[2] * d[2]) / dist.powi(3);
        }
        let w = 2.0 * PI / n as f64;
        (s.r * g * w, s.r * h * w)
    }

    #[test]
    fn kernels_match_brute_force_azimuthal_quadrature() {
        let cases = [
            (
                SourcePoint {
                    r: 0.7,
                    z: 0.2,
                    nr: 0.6,
                    nz: 0.8,
                },
                0.3,
                -0.4,
            ),
            (
                SourcePoint {
                    r: 1.2,
                    z: -0.5,
                    nr: -0.28,
                    nz: 0.96,
                },
                0.9,
                0.1,
            ),
            (
                SourcePoint {
                    r: 0.05,
                    z: 0.9,
                    nr: 0.05,
                    nz: (1.0f64 - 0.0025).sqrt(),
                },
                0.0,
                1.0,
            ),
            (
                SourcePoint {
                    r: 2.0,
                    z: 0.0,
                    nr: 1.0,
                    nz: 0.0,
                },
                1.5,
                0.3,
            ),
        ];
        for (s, r0, z0) in cases {
            let (g, h) = ring(s, r0, z0);
            let (gb, hb) = brute(s, r0, z0);
            assert_relative_eq!(g, gb, max_relative = 1e-11);
            assert_relative_eq!(h, hb, max_relative = 1e-10, epsilon = 1e-12);
            let ((gs, hs), (gl, hl), lnm1) = ring_log_split(s, r0, z0);
            assert_relative_eq!(gs + gl * lnm1, g, max_relative = 1e-12);
            assert_relative_eq!(hs + hl * lnm1, h, max_relative = 1e-11, epsilon = 1e-13);
        }
    }

    #[test]
    fn on_axis_limit() {
        // field point on the axis: G = 2 pi / distance
        let s = SourcePoint {
            r: 0.6,
            z: 0.8,
            nr: 0.6,
            nz: 0.8,
        };
        let (g, _) = ring(s, 0.0, 0.0);
        assert_relative_eq!(g, 0.6 * 2.0 * PI / 1.0, max_relative = 1e-14);
    }

    proptest::proptest! {
        /// The batched kernel is the scalar one, bit for bit, lane by lane, whatever the mix
        /// of near (slowly converging AGM) and far points in a batch and its length.
        #[test]
        fn batched_kernels_are_the_scalar_ones_bit_for_bit(
            points in proptest::collection::vec(
                (1e-6f64..3.0, -3.0f64..3.0, 0.0f64..std::f64::consts::TAU), 1..=RING_LANES),
            r0 in 0.0f64..3.0,
            z0 in -3.0f64..3.0,
            near in 0usize..RING_LANES,
        ) {
            let mut srcs: Vec<SourcePoint> = points
                .iter()
                .map(|&(r, z, angle)| SourcePoint { r, z, nr: angle.cos(), nz: angle.sin() })
                .collect();
            // One lane within a hair of the field point: m1 -> 0, the longest AGM.
            let lane = near % srcs.len();
            srcs[lane].r = r0 + 1e-9;
            srcs[lane].z = z0;
            let mut out = [(0.0, 0.0); RING_LANES];
            ring_batch(&srcs, r0, z0, &mut out);
            for (s, (g, h)) in srcs.iter().zip(out) {
                let (gs, hs) = ring(*s, r0, z0);
                proptest::prop_assert_eq!(g.to_bits(), gs.to_bits());
                proptest::prop_assert_eq!(h.to_bits(), hs.to_bits());
            }
        }
    }
}
