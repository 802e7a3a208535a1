//! When each displacement history turns, and which way (`displacements.csv` / `.md`).

use super::inputs::RunCase;
use super::History;
use std::path::Path;

/// One event of a displacement history.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplacementEvent {
    /// "start", "turn", "largest" or "end".
    pub event: &'static str,
    /// When, s.
    pub t_s: f64,
    /// The axial displacement then, m.
    pub uz_m: f64,
    /// Direction of the motion from here on (+1 up, -1 down; 0 at the end).
    pub then: i8,
    /// The bubble's volume over its largest volume of the run.
    pub volume_fraction: f64,
    /// Before (true) or after the bubble's largest volume.
    pub growing: bool,
}

/// The turning points of a displacement history `u(t)`, with the bubble's volume `v`: the
/// start, every reversal of the motion that moves back by more than 5 % of the history's range
/// (smaller wiggles are ringing, not a reversal), the largest displacement and the end.
pub fn displacement_events(t: &[f64], u: &[f64], v: &[f64]) -> Vec<DisplacementEvent> {
    let n = t.len().min(u.len()).min(v.len());
    if n < 2 {
        return Vec::new();
    }
    let (lo, hi) = u[..n]
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    let threshold = 0.05 * (hi - lo);
    let v_max = v[..n].iter().cloned().fold(f64::MIN, f64::max);
    let i_vmax = v[..n].iter().position(|&x| x == v_max).unwrap_or(0);
    let at = |i: usize, event: &'static str, then: i8| DisplacementEvent {
        event,
        t_s: t[i],
        uz_m: u[i],
        then,
        volume_fraction: if v_max > 0.0 { v[i] / v_max } else { 0.0 },
        growing: i < i_vmax,
    };
    // turning points by a zigzag filter: the running extreme becomes a turn once the
    // history has come back from it by more than the threshold
    let mut turns: Vec<(usize, i8)> = Vec::new();
    let mut direction: i8 = 0;
    let mut extreme = 0;
    for i in 1..n {
        match direction {
            0 => {
                if (u[i] - u[0]).abs() > threshold {
                    direction = if u[i] > u[0] { 1 } else { -1 };
                    extreme = i;
                }
            }
            d => {
                let d = f64::from(d);
                if (u[i] - u[extreme]) * d > 0.0 {
                    extreme = i;
                } else if (u[extreme] - u[i]) * d > threshold {
                    direction = -direction;
                    turns.push((extreme, direction));
                    extreme = i;
                }
            }
        }
    }
    let first = turns.first().map_or(direction, |&(_, d)| -d);
    let mut events = vec![at(0, "start", first)];
    events.extend(turns.iter().map(|&(i, d)| at(i, "turn", d)));
    let largest = (0..n)
        .max_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs()))
        .unwrap_or(0);
    let then = turns
        .iter()
        .rev()
        .find(|(i, _)| *i <= largest)
        .map_or(first, |&(_, d)| d);
    events.push(at(largest, "largest", then));
    events.push(at(n - 1, "end", 0));
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    events
}

/// `displacements.csv` and `displacements.md`: the [`displacement_events`] of every `uz_`
/// column. For a probe's column (`case.resolved.toml` gives its place) the motion is also
/// named away from or toward the bubble (from the bubble's initial centre).
pub(super) fn displacement_phases(dir: &Path, h: &History) -> Option<(String, String)> {
    let t = h.named("t_s")?;
    let v = h.named("volume_m3")?;
    let case = RunCase::read(dir);
    // +1 when up is away from the bubble, -1 when toward it
    let away_sign = |probe: &str| -> Option<f64> {
        let c = case.as_ref()?;
        let zb = c.bubble_centre_rz()?.1;
        let zp = c.probe_rz(probe)?.1;
        Some(if zp > zb { 1.0 } else { -1.0 })
    };
    let mut csv =
        String::from("column,event,t_s,uz_m,then_moves,bubble_volume_fraction,bubble_phase\n");
    let mut md = String::from(
        "| displacement | event | t (ms) | u_z (mm) | then moves | bubble V / V_max | bubble |\n|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    for (c, name) in h.names.iter().enumerate() {
        let Some(label) = name.strip_prefix("uz_").and_then(|n| n.strip_suffix("_m")) else {
            continue;
        };
        any = true;
        let sign = away_sign(label);
        for e in displacement_events(&t, &h.values(c), &v) {
            let moves = match (e.then, sign) {
                (0, _) => "-".to_string(),
                (d, Some(s)) => {
                    let up = if d > 0 { "up" } else { "down" };
                    let away = if f64::from(d) * s > 0.0 {
                        "away from the bubble"
                    } else {
                        "toward the bubble"
                    };
                    format!("{up} ({away})")
                }
                (d, None) => (if d > 0 { "up" } else { "down" }).to_string(),
            };
            let phase = if e.growing { "growing" } else { "collapsing" };
            csv += &format!(
                "{label},{},{},{},{moves},{},{phase}\n",
                e.event, e.t_s, e.uz_m, e.volume_fraction
            );
            md += &format!(
                "| {label} | {} | {:.3} | {:+.4} | {moves} | {:.3} | {phase} |\n",
                e.event,
                e.t_s * 1e3,
                e.uz_m * 1e3,
                e.volume_fraction
            );
        }
    }
    any.then_some((csv, md))
}
