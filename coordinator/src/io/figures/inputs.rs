//! What the figures read of a run directory besides its histories, typed: the part of
//! `summary.json` ([`fluid_bem::summary::Summary`]) and of `case.resolved.toml` (the case
//! schema, [`crate::case::CaseFile`]) that they use. Every key is optional, so that the
//! summary of a failed run, or of a run by an older version, still gives what it holds; a file
//! that is missing or unreadable gives nothing (the figures then fall back on the histories).

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The keys of `summary.json` the figures use.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(super) struct RunSummary {
    pub case: Option<String>,
    pub bubble: BubbleSummary,
    pub probes: BTreeMap<String, ProbeSummary>,
}

/// `summary.json`'s `bubble` keys the figures use.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(super) struct BubbleSummary {
    pub max_equivalent_radius_m: Option<f64>,
    pub time_of_min_volume_s: Option<f64>,
}

/// `summary.json`'s per-probe keys the figures use.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(super) struct ProbeSummary {
    pub peak_pressure_pa: Option<f64>,
    pub time_of_peak_pressure_s: Option<f64>,
    pub peak_overpressure_pa: Option<f64>,
}

impl RunSummary {
    /// `dir/summary.json`, if it is there and reads as one.
    pub fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// A finite number of probe `name`'s summary, picked by `key`.
    pub fn probe(&self, name: &str, key: impl Fn(&ProbeSummary) -> Option<f64>) -> Option<f64> {
        self.probes
            .get(name)
            .and_then(key)
            .filter(|v| v.is_finite())
    }
}

/// The keys of `case.resolved.toml` the figures use.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(super) struct RunCase {
    pub name: Option<String>,
    pub bubble: Option<CaseBubble>,
    #[serde(rename = "probe")]
    pub probes: Vec<CaseProbe>,
}

/// `[bubble]` of the case: its centre.
#[derive(Debug, Deserialize)]
pub(super) struct CaseBubble {
    pub center_m: Vec<f64>,
}

/// `[[probe]]` of the case: its name and place.
#[derive(Debug, Deserialize)]
pub(super) struct CaseProbe {
    pub name: String,
    pub at_m: Vec<f64>,
}

/// (r, z) of a point written as `[x, y, z]` or `[r, z]`.
fn point_rz(p: &[f64]) -> Option<(f64, f64)> {
    match *p {
        [r, z] => Some((r, z)),
        [x, y, z] => Some((x.hypot(y), z)),
        _ => None,
    }
}

impl RunCase {
    /// `dir/case.resolved.toml`, if it is there and reads as one.
    pub fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join("case.resolved.toml")).ok()?;
        toml::from_str(&text).ok()
    }

    /// (r, z) of the bubble's initial centre, m.
    pub fn bubble_centre_rz(&self) -> Option<(f64, f64)> {
        point_rz(&self.bubble.as_ref()?.center_m)
    }

    /// (r, z) of probe `name`, m.
    pub fn probe_rz(&self, name: &str) -> Option<(f64, f64)> {
        point_rz(&self.probes.iter().find(|p| p.name == name)?.at_m)
    }

    /// Of the probes `names`, the one nearest the bubble's initial centre.
    pub fn nearest_probe(&self, names: &[String]) -> Option<String> {
        let (rc, zc) = self.bubble_centre_rz()?;
        names
            .iter()
            .filter_map(|n| {
                let (r, z) = self.probe_rz(n)?;
                Some((n.clone(), (r - rc).hypot(z - zc)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(n, _)| n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_summary_reads_with_what_it_has() {
        let s: RunSummary = serde_json::from_str(
            r#"{"case": "c", "status": "failed", "probes": {"a": {"peak_pressure_pa": 2.0e5}}}"#,
        )
        .unwrap();
        assert_eq!(s.case.as_deref(), Some("c"));
        assert_eq!(s.probe("a", |p| p.peak_pressure_pa), Some(2.0e5));
        assert_eq!(s.probe("a", |p| p.time_of_peak_pressure_s), None);
        assert_eq!(s.bubble.max_equivalent_radius_m, None);
    }

    #[test]
    fn the_nearest_probe_is_measured_from_the_bubble_centre_in_r_z() {
        let c: RunCase = toml::from_str(
            "name = \"x\"\n[bubble]\ncenter_m = [0.0, 0.0, 1.0]\n[[probe]]\nname = \"far\"\nat_m = [0.0, 5.0]\n[[probe]]\nname = \"near\"\nat_m = [0.3, 0.4, 1.0]\n",
        )
        .unwrap();
        assert_eq!(c.probe_rz("near"), Some((0.5, 1.0)));
        let names = ["far".to_string(), "near".to_string()];
        assert_eq!(c.nearest_probe(&names).as_deref(), Some("near"));
        assert_eq!(c.nearest_probe(&names[..1]).as_deref(), Some("far"));
    }
}
