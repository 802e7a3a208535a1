//! `summary.json`: the user-facing numbers of a run, in SI. The key names are a contract
//! (scripts and papers depend on them): extend, never rename.

use crate::driver::{RunError, Stop, Tracker};
use crate::dynamics::Event;
use crate::scales::{ChargeResolution, Scales};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a run ended, the `status` key of summary.json: "completed" (its end time or an event
/// ended it) or "failed" (`error` says why).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// The end time or an event ended the run.
    Completed,
    /// The run stopped on an error.
    Failed,
}

/// The contents of `summary.json`, SI.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// How the run ended.
    pub status: RunStatus,
    /// Why the run failed (with the time in s when the error names one); null when completed.
    pub error: Option<String>,
    /// The case's name.
    pub case: String,
    /// "end-time", "jet-impact", "contact", "pinch-off" or null when failed.
    pub stop_reason: Option<String>,
    /// The run's reference scales.
    pub scales: ScalesOut,
    /// The bubble's extrema and jet.
    pub bubble: BubbleOut,
    /// Pressure peaks per probe, by name.
    pub probes: BTreeMap<String, ProbeOut>,
    /// Energy conservation.
    pub energy: EnergyOut,
    /// Cost and coupling counts.
    pub run: RunOut,
    /// The charge the bubble was resolved from, if any.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub charge: Option<ChargeOut>,
}

/// The `scales` table: the units of the nondimensional scene.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScalesOut {
    /// R_max, m.
    pub length_m: f64,
    /// P_o, Pa.
    pub pressure_pa: f64,
    /// R_max sqrt(rho / P_o), s.
    pub time_s: f64,
}

/// The `bubble` table (null entries: the run ended before the event).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BubbleOut {
    /// Equivalent radius (3 V / 4 pi)^(1/3) at the first maximum of the volume, m.
    pub max_equivalent_radius_m: Option<f64>,
    /// Time of the first maximum of the volume, s.
    pub time_of_max_volume_s: Option<f64>,
    /// Equivalent radius at the first minimum of the volume after the maximum, m.
    pub min_equivalent_radius_m: Option<f64>,
    /// Time of that minimum, s.
    pub time_of_min_volume_s: Option<f64>,
    /// Time the jet reached the far side of the bubble, s.
    pub jet_impact_time_s: Option<f64>,
    /// Axial speed of the jet tip at impact, m/s.
    pub jet_velocity_m_s: Option<f64>,
    /// Potential at the jet tip minus that at the impact point (m^2/s).
    pub circulation_at_impact_m2_s: Option<f64>,
    /// Equivalent radius at jet impact, m.
    pub equivalent_radius_at_impact_m: Option<f64>,
    /// Axial Kelvin impulse at the last step (N s).
    pub kelvin_impulse_z_n_s: f64,
    /// Largest distance of a node from the centroid sphere, relative to R_eq.
    pub max_sphericity_error: f64,
    /// Largest speed of the bubble's wall at any step, m/s: the poles' axial speeds (the jet)
    /// and the mean radial speed dR_eq/dt (`driver::wall_speed`); against the liquid's sound
    /// speed it says how far the incompressible model is stretched.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wall_speed_m_s: Option<f64>,
}

/// One probe's entry of the `probes` table.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProbeOut {
    /// Peak after the first maximum of the bubble volume (collapse, jet impact); null if the
    /// run ended before it.
    pub peak_pressure_pa: Option<f64>,
    /// Time of that peak, s.
    pub time_of_peak_pressure_s: Option<f64>,
    /// `peak_pressure_pa` less the hydrostatic pressure of the liquid at rest at the probe's
    /// initial position (`P_o - rho g (z - z_bubble)`): the peak overpressure, the pressure
    /// change the bubble causes, as an underwater-explosion gauge records it.
    #[serde(default)]
    pub peak_overpressure_pa: Option<f64>,
    /// Peak during the growth phase (includes the impulsive start of an incompressible model).
    pub peak_pressure_growth_pa: Option<f64>,
    /// Time of the growth-phase peak, s.
    pub time_of_peak_pressure_growth_s: Option<f64>,
}

/// The `energy` table.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EnergyOut {
    /// max |E(t) - E(0)| over the free-field bubble energy (4 pi / 3)(P_o - P_v) R_max^3.
    pub max_relative_drift: f64,
}

/// The `run` table: cost and counts.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunOut {
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Accepted steps of the fluid.
    pub steps: usize,
    /// Steps tried and rejected.
    pub rejected_steps: usize,
    /// Redistributions of the bubble's nodes.
    pub redistributions: usize,
    /// Nodes of the liquid's boundary at the last step (bubble and bodies).
    pub fluid_nodes: usize,
    /// Simulated time reached (s).
    pub end_time_s: f64,
    /// Coupled runs: accepted windows, mean coupling iterations per window, the most in one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling_windows: Option<u64>,
    /// Coupled runs: mean coupling iterations per window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling_iterations: Option<f64>,
    /// Coupled runs: the most coupling iterations in one window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_coupling_iterations: Option<u32>,
    /// Coupled runs: windows tried again with half the step because their coupling did not
    /// converge (`[coupling] non_convergence_retries`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling_retries: Option<u64>,
    /// Wall time the fluid waited for its structures (their solves and the exchange), s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure_round_trip_s: Option<f64>,
    /// Wall time in the fluid (the BEM, the time stepping, the outputs): the run's wall time
    /// less the round trips, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_s: Option<f64>,
    /// Wall time of the structures' own solves, as they report it, s (absent when a structure
    /// does not report its solve time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure_s: Option<f64>,
    /// Wall time of the exchange itself: the round trips less the structures' solves, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exchange_s: Option<f64>,
}

/// The `charge` table: what the charge resolved to.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ChargeOut {
    /// The explosive's name.
    pub explosive: String,
    /// Free-field maximum radius by the similitude, m.
    pub similitude_max_radius_m: f64,
    /// Free-field bubble period by the similitude, s.
    pub similitude_period_s: f64,
    /// Initial bubble radius, m.
    pub initial_radius_m: f64,
    /// Initial gas pressure, Pa.
    pub initial_gas_pressure_pa: f64,
    /// Where the explosive's constants come from.
    pub source: String,
}

/// Everything `build` needs besides the tracker.
pub struct RunFacts<'a> {
    /// The case's name.
    pub case_name: &'a str,
    /// The run's reference scales.
    pub scales: Scales,
    /// The charge the bubble was resolved from, if any.
    pub charge: Option<&'a ChargeResolution>,
    /// Probe names, in scene order.
    pub probe_names: Vec<String>,
    /// Hydrostatic pressure at each probe's initial position, Pa (`Scene::probe_hydrostatic_pressure`).
    pub probe_hydrostatic_pa: Vec<f64>,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Redistributions of the bubble's nodes.
    pub redistributions: usize,
    /// Nodes of the liquid's boundary at the last step.
    pub fluid_nodes: usize,
}

/// The summary of a run: its outcome, the tracker's numbers and the facts, scaled to SI.
pub fn build(outcome: &Result<Stop, RunError>, tr: &Tracker, f: &RunFacts) -> Summary {
    let s = f.scales;
    let (status, error) = match outcome {
        Ok(_) => (RunStatus::Completed, None),
        Err(e) => (RunStatus::Failed, Some(e.describe(f.scales.time_s))),
    };
    let stop_reason = match outcome {
        Ok(Stop::EndTime) => Some("end-time"),
        Ok(Stop::Event(Event::JetImpact { .. })) => Some("jet-impact"),
        Ok(Stop::Event(Event::Contact { .. })) => Some("contact"),
        Ok(Stop::Event(Event::PinchOff { .. })) => Some("pinch-off"),
        Err(_) => None,
    }
    .map(String::from);
    let (jt, jv, jc) = match outcome {
        Ok(Stop::Event(Event::JetImpact {
            time,
            jet_speed,
            circulation,
            ..
        })) => (
            Some(time * s.time_s),
            Some(jet_speed * s.velocity_m_s()),
            Some(circulation * s.length_m * s.velocity_m_s()),
        ),
        _ => (None, None, None),
    };
    let probes = f
        .probe_names
        .iter()
        .zip(tr.probe_peaks.iter().zip(&tr.probe_peaks_growth))
        .zip(&f.probe_hydrostatic_pa)
        .map(|((n, (p, g)), hydrostatic_pa)| {
            (
                n.clone(),
                ProbeOut {
                    peak_pressure_pa: p.map(|(v, _)| v * s.pressure_pa),
                    time_of_peak_pressure_s: p.map(|(_, t)| t * s.time_s),
                    peak_overpressure_pa: p.map(|(v, _)| v * s.pressure_pa - hydrostatic_pa),
                    peak_pressure_growth_pa: g.map(|(v, _)| v * s.pressure_pa),
                    time_of_peak_pressure_growth_s: g.map(|(_, t)| t * s.time_s),
                },
            )
        })
        .collect();
    Summary {
        status,
        error,
        case: f.case_name.to_string(),
        stop_reason,
        scales: ScalesOut {
            length_m: s.length_m,
            pressure_pa: s.pressure_pa,
            time_s: s.time_s,
        },
        bubble: BubbleOut {
            max_equivalent_radius_m: tr
                .max_volume
                .map(|(_, v)| Tracker::radius_of(v) * s.length_m),
            time_of_max_volume_s: tr.max_volume.map(|(t, _)| t * s.time_s),
            min_equivalent_radius_m: tr
                .first_min_volume
                .map(|(_, v)| Tracker::radius_of(v) * s.length_m),
            time_of_min_volume_s: tr.first_min_volume.map(|(t, _)| t * s.time_s),
            jet_impact_time_s: jt,
            jet_velocity_m_s: jv,
            circulation_at_impact_m2_s: jc,
            equivalent_radius_at_impact_m: jt.map(|_| tr.last.equivalent_radius * s.length_m),
            kelvin_impulse_z_n_s: tr.last.kelvin_impulse_z * s.impulse_n_s(),
            max_sphericity_error: tr.max_sphericity_error,
            max_wall_speed_m_s: Some(tr.max_wall_speed * s.velocity_m_s())
                .filter(|v| v.is_finite() && *v > 0.0),
        },
        probes,
        energy: EnergyOut {
            max_relative_drift: tr.max_energy_drift,
        },
        run: RunOut {
            wall_s: f.wall_s,
            steps: f.steps,
            rejected_steps: f.rejected_steps,
            redistributions: f.redistributions,
            fluid_nodes: f.fluid_nodes,
            end_time_s: tr.last.t * s.time_s,
            coupling_windows: None,
            coupling_iterations: None,
            max_coupling_iterations: None,
            coupling_retries: None,
            structure_round_trip_s: None,
            fluid_s: None,
            structure_s: None,
            exchange_s: None,
        },
        charge: f.charge.map(|c| ChargeOut {
            explosive: c.explosive.clone(),
            similitude_max_radius_m: c.similitude_max_radius_m,
            similitude_period_s: c.similitude_period_s,
            initial_radius_m: c.initial_radius_m,
            initial_gas_pressure_pa: c.initial_gas_pressure_pa,
            source: c.source.clone(),
        }),
    }
}
