//! Maxima, minima and peaks of sampled histories, refined by a parabola through three samples.

use fluid_bem::driver::parabola_vertex;

/// (time, value) at sample `i`, refined by the parabola through its neighbours when it is an
/// interior sample and the vertex is at least as extreme (`sign` +1 for a maximum, -1 for a
/// minimum).
fn refined(t: &[f64], v: &[f64], i: usize, sign: f64) -> (f64, f64) {
    if i > 0 && i + 1 < v.len() {
        if let Some((tv, vv, _)) =
            parabola_vertex([t[i - 1], t[i], t[i + 1]], [v[i - 1], v[i], v[i + 1]])
        {
            if sign * vv >= sign * v[i] {
                return (tv, vv);
            }
        }
    }
    (t[i], v[i])
}

/// Index of the first maximum of `r`: the first sample after which it decreases (0 for a
/// cavity that starts at its largest); None while it is still growing at the end.
pub fn first_max_index(r: &[f64]) -> Option<usize> {
    (0..r.len().saturating_sub(1)).find(|&i| r[i + 1] < r[i])
}

/// (time, value) of the first minimum of `r` after its first maximum (the bubble period for
/// the equivalent radius), refined by a parabola; None if the history ends before it.
pub fn first_min_after_max(t: &[f64], r: &[f64]) -> Option<(f64, f64)> {
    let i0 = first_max_index(r)?;
    let i = (i0 + 1..r.len().saturating_sub(1)).find(|&i| r[i + 1] > r[i])?;
    Some(refined(t, r, i, -1.0))
}

/// (time, value) of the largest maximum of `r` (R_max), refined by a parabola.
pub fn max_of(t: &[f64], r: &[f64]) -> Option<(f64, f64)> {
    let i = (0..r.len())
        .filter(|&i| r[i].is_finite())
        .max_by(|&a, &b| r[a].total_cmp(&r[b]))?;
    Some(refined(t, r, i, 1.0))
}

/// (time, value) of the peak of `p` after the first maximum of the equivalent radius `r`
/// (collapse and jet loading, as `summary.json` defines it), refined by a parabola; None if the
/// history ends before the first maximum.
pub fn collapse_peak(t: &[f64], r: &[f64], p: &[f64]) -> Option<(f64, f64)> {
    let i0 = first_max_index(r)?;
    let i = (i0..p.len())
        .filter(|&i| p[i].is_finite())
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))?;
    Some(refined(t, p, i, 1.0))
}

#[cfg(test)]
mod tests {
    use super::super::compare::relative;
    use super::super::contours::sig;
    use super::*;

    #[test]
    fn table_computations() {
        // R = |sin(pi t)| on [0, 1.4]: maximum at 0.5, first minimum at 1.0
        let t: Vec<f64> = (0..=140).map(|i| i as f64 / 100.0).collect();
        let r: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::PI * t).sin().abs())
            .collect();
        assert_eq!(first_max_index(&r), Some(50));
        let (tm, rm) = first_min_after_max(&t, &r).unwrap();
        assert!((tm - 1.0).abs() < 1e-9 && rm.abs() < 1e-9, "{tm} {rm}");
        let (tx, rx) = max_of(&t, &r).unwrap();
        assert!((tx - 0.5).abs() < 1e-9 && (rx - 1.0).abs() < 1e-9);
        // a pressure with a big growth-phase peak at t = 0 and a collapse peak at t = 0.905
        let p: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t == 0.0 {
                    1e9
                } else {
                    1e5 - 1e7 * (t - 0.905) * (t - 0.905)
                }
            })
            .collect();
        let (tp, pp) = collapse_peak(&t, &r, &p).unwrap();
        assert!(
            (tp - 0.905).abs() < 1e-9 && (pp - 1e5).abs() < 1e-3,
            "{tp} {pp}"
        );
        // histories that stop before the events
        assert_eq!(first_max_index(&r[..40]), None);
        assert_eq!(first_min_after_max(&t[..90], &r[..90]), None);
        assert_eq!(collapse_peak(&t[..40], &r[..40], &p[..40]), None);
        // a cavity at rest at its largest size
        let fall = [1.0, 0.9, 0.7, 0.5, 0.6];
        assert_eq!(first_max_index(&fall), Some(0));
        assert!(
            first_min_after_max(&[0.0, 1.0, 2.0, 3.0, 4.0], &fall)
                .unwrap()
                .0
                > 2.5
        );
        assert_eq!(relative(Some(75.0), Some(100.0)), Some(-0.25));
        assert_eq!(relative(Some(1.0), None), None);
        assert_eq!(sig(31.249, 4), "31.25");
        assert_eq!(sig(1.2345e6, 4), "1.234e6");
        assert_eq!(sig(0.0, 4), "0");
    }
}
