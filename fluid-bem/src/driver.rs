//! Runs a simulation to its end and condenses the history into the numbers a user compares
//! across runs (extrema located by cubic Hermite interpolation between steps, probe peaks by
//! parabolic refinement). Pure: output goes through the [`Observer`] the caller supplies.

use crate::coupling::{coupled_step, CoupledBody, CouplingError, CouplingOptions, CouplingStats};
use crate::dynamics::{Diagnostics, Discretisation, Event, SimError, Simulation};
use std::f64::consts::PI;

/// Receives every accepted step (and the initial state as step 0) of a simulation on the
/// discretisation `S`.
pub trait Observer<S: Discretisation = crate::axisym::Axisymmetric> {
    /// Sees an accepted step; an error stops the run ([`RunError::Output`]).
    fn on_step(
        &mut self,
        sim: &Simulation<S>,
        diagnostics: &Diagnostics,
    ) -> Result<(), ObserverError>;
    /// Asked after every step: a reason to stop the run now (the user interrupted it).
    fn stop_requested(&self) -> Option<String> {
        None
    }
}

/// Why an observer stopped a run (an output it could not write, ...), in its words; built
/// from a message (`ObserverError::from("...")`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ObserverError {
    /// What went wrong.
    pub message: String,
}

impl From<String> for ObserverError {
    fn from(message: String) -> Self {
        ObserverError { message }
    }
}

impl From<&str> for ObserverError {
    fn from(message: &str) -> Self {
        ObserverError {
            message: message.to_string(),
        }
    }
}

/// An observer that does nothing.
pub struct NoObserver;

impl<S: Discretisation> Observer<S> for NoObserver {
    fn on_step(&mut self, _: &Simulation<S>, _: &Diagnostics) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// The scene's end time was reached.
    EndTime,
    /// An event ended the first cycle.
    Event(Event),
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The fluid's step failed.
    #[error("{0}")]
    Simulation(#[from] SimError),
    /// The coupling failed.
    #[error("{0}")]
    Coupling(#[from] CouplingError),
    /// An observer failed (an output could not be written).
    #[error("output: {0}")]
    Output(ObserverError),
    /// An observer asked the run to stop (an interrupt), for this reason.
    #[error("stopped: {0}")]
    Stopped(String),
    /// The run could not start, or ended outside the fluid's steps (a structure that could
    /// not be reached, a fluid process that died).
    #[error("{0}")]
    Start(String),
}

impl RunError {
    /// The (nondimensional) time the error names, if it names one.
    pub fn time(&self) -> Option<f64> {
        match self {
            RunError::Simulation(e) => Some(e.time()),
            RunError::Coupling(e) => e.time(),
            RunError::Output(_) | RunError::Stopped(_) | RunError::Start(_) => None,
        }
    }

    /// The message for a user: the kernel's times are in units of the case's time scale `T`
    /// (`time_scale_s`, R_max sqrt(rho / P_o)); this adds the time in seconds and the scale.
    pub fn describe(&self, time_scale_s: f64) -> String {
        match self.time() {
            Some(t) => format!(
                "{self} [t = {:.6e} s; times here are in units of T = {time_scale_s:.6e} s]",
                t * time_scale_s
            ),
            None => self.to_string(),
        }
    }
}

/// Nondimensional summary numbers of a run (scaled to SI by the caller).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tracker {
    /// First maximum of the volume: (time, volume), R_max sqrt(rho / P_o) and R_max^3.
    pub max_volume: Option<(f64, f64)>,
    /// First minimum of the volume after that maximum: (time, volume).
    pub first_min_volume: Option<(f64, f64)>,
    /// Smallest equivalent radius seen at any step.
    pub min_radius_seen: f64,
    /// Largest equivalent radius seen at any step.
    pub max_radius_seen: f64,
    /// (peak pressure, time) per probe in the collapse phase (after the first maximum of the
    /// volume): the jet and collapse loading.
    pub probe_peaks: Vec<Option<(f64, f64)>>,
    /// (peak pressure, time) per probe in the growth phase (up to the first maximum). In an
    /// incompressible model the impulsive start puts a spurious instantaneous peak here.
    pub probe_peaks_growth: Vec<Option<(f64, f64)>>,
    /// Total energy at t = 0, P_o R_max^3.
    pub initial_energy: f64,
    /// max |E(t) - E(0)| over the free-field bubble energy ([`energy_scale`]).
    pub max_energy_drift: f64,
    /// Largest sphericity error seen ([`Diagnostics::sphericity_error`]).
    pub max_sphericity_error: f64,
    /// Largest speed of the bubble's wall seen at any step ([`wall_speed`]), sqrt(P_o / rho).
    pub max_wall_speed: f64,
    /// Why the run stopped, once it has.
    pub stop: Option<Stop>,
    /// Diagnostics at the last step.
    pub last: Diagnostics,
    /// Probe history of the last three steps for peak refinement.
    recent: Vec<Diagnostics>,
}

/// Energy scale used for the relative drift: the free-field bubble energy (4 pi / 3) R_max^3
/// (P_o - P_v), nondimensionally 4 pi (1 - p_v) / 3.
pub fn energy_scale(vapour_pressure: f64) -> f64 {
    4.0 * PI / 3.0 * (1.0 - vapour_pressure)
}

/// (t, f) at the zero of the derivative of the cubic Hermite interpolant through
/// (t0, f0, d0) and (t1, f1, d1), assuming d0 and d1 differ in sign.
pub fn hermite_extremum(t0: f64, f0: f64, d0: f64, t1: f64, f1: f64, d1: f64) -> (f64, f64) {
    let h = t1 - t0;
    let val = |s: f64| {
        (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * f0
            + (s.powi(3) - 2.0 * s * s + s) * h * d0
            + (-2.0 * s.powi(3) + 3.0 * s * s) * f1
            + (s.powi(3) - s * s) * h * d1
    };
    let der = |s: f64| {
        ((6.0 * s * s - 6.0 * s) * f0
            + (3.0 * s * s - 4.0 * s + 1.0) * h * d0
            + (-6.0 * s * s + 6.0 * s) * f1
            + (3.0 * s * s - 2.0 * s) * h * d1)
            / h
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let s0 = der(0.0).signum();
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if der(mid).signum() == s0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    (t0 + s * h, val(s))
}

/// The speed of the bubble's wall a step shows: the larger of the poles' axial speeds (a jet
/// is a pole) and the mean radial speed dR_eq/dt = (dV/dt) / (4 pi R_eq^2).
pub fn wall_speed(d: &Diagnostics) -> f64 {
    let radial = if d.equivalent_radius > 0.0 {
        d.volume_rate.abs() / (4.0 * PI * d.equivalent_radius * d.equivalent_radius)
    } else {
        0.0
    };
    d.uz_top.abs().max(d.uz_bottom.abs()).max(radial)
}

impl Tracker {
    fn new<S: Discretisation>(sim: &Simulation<S>, d0: &Diagnostics) -> Self {
        Tracker {
            max_wall_speed: wall_speed(d0),
            min_radius_seen: d0.equivalent_radius,
            max_radius_seen: d0.equivalent_radius,
            probe_peaks: vec![None; sim.scene().probes.len()],
            probe_peaks_growth: vec![None; sim.scene().probes.len()],
            initial_energy: d0.total_energy,
            last: d0.clone(),
            recent: vec![d0.clone()],
            ..Default::default()
        }
    }

    fn update(&mut self, d: &Diagnostics, vapour: f64) {
        let prev = self.last.clone();
        // (a cavity that starts at rest at its largest size has its maximum at t = 0)
        if self.max_volume.is_none() && prev.volume_rate >= 0.0 && d.volume_rate < 0.0 {
            self.max_volume = Some(hermite_extremum(
                prev.t,
                prev.volume,
                prev.volume_rate,
                d.t,
                d.volume,
                d.volume_rate,
            ));
        } else if self.max_volume.is_some()
            && self.first_min_volume.is_none()
            && prev.volume_rate < 0.0
            && d.volume_rate >= 0.0
        {
            self.first_min_volume = Some(hermite_extremum(
                prev.t,
                prev.volume,
                prev.volume_rate,
                d.t,
                d.volume,
                d.volume_rate,
            ));
        }
        self.min_radius_seen = self.min_radius_seen.min(d.equivalent_radius);
        self.max_radius_seen = self.max_radius_seen.max(d.equivalent_radius);
        self.max_energy_drift = self
            .max_energy_drift
            .max(((d.total_energy - self.initial_energy) / energy_scale(vapour)).abs());
        self.max_sphericity_error = self.max_sphericity_error.max(d.sphericity_error);
        self.max_wall_speed = self.max_wall_speed.max(wall_speed(d));
        self.recent.push(d.clone());
        if self.recent.len() > 3 {
            self.recent.remove(0);
        }
        let collapsing = self.max_volume.is_some();
        let peaks = if collapsing {
            &mut self.probe_peaks
        } else {
            &mut self.probe_peaks_growth
        };
        for (i, peak) in peaks.iter_mut().enumerate() {
            let p = d.probe_pressures[i];
            if peak.is_none_or(|(v, _)| p > v) {
                *peak = Some((p, d.t));
            }
        }
        // refine a collapse peak that sits at the middle of the last three steps
        if self.recent.len() == 3 && collapsing {
            let (a, b, c) = (&self.recent[0], &self.recent[1], &self.recent[2]);
            for (i, peak) in self.probe_peaks.iter_mut().enumerate() {
                let (pa, pb, pc) = (
                    a.probe_pressures[i],
                    b.probe_pressures[i],
                    c.probe_pressures[i],
                );
                if let Some((v, t)) = *peak {
                    if t == b.t && pb >= pa && pb >= pc {
                        *peak = Some(
                            parabola_peak([a.t, b.t, c.t], [pa, pb, pc])
                                .filter(|x| x.0 >= v)
                                .unwrap_or((v, t)),
                        );
                    }
                }
            }
        }
        self.last = d.clone();
    }

    /// Closes the collapse peaks at a jet impact declared at `t_impact`, past the last step:
    /// the run stops while the jet is still `numerics.jet_gap` or less from the far side of the
    /// bubble, where the pressure under it is still rising, so the last step's pressure
    /// depends on how far short of the impact the step happened to end (up to a few per cent
    /// on `plate-flexible`). A probe whose pressure rises over the last two steps is therefore
    /// extrapolated, linearly in time, to the impact time the event itself extrapolates to;
    /// that value is the probe's peak when it exceeds the one recorded.
    fn close_at_jet_impact(&mut self, t_impact: f64) {
        let n = self.recent.len();
        if self.max_volume.is_none() || n < 2 {
            return;
        }
        let (a, b) = (&self.recent[n - 2], &self.recent[n - 1]);
        let (dt_steps, dt_ahead) = (b.t - a.t, t_impact - b.t);
        if !(dt_steps > 0.0 && dt_ahead > 0.0) {
            return;
        }
        for (i, peak) in self.probe_peaks.iter_mut().enumerate() {
            let (pa, pb) = (a.probe_pressures[i], b.probe_pressures[i]);
            let at_impact = pb + (pb - pa) / dt_steps * dt_ahead;
            if pb > pa && peak.is_none_or(|(v, _)| at_impact > v) {
                *peak = Some((at_impact, t_impact));
            }
        }
    }

    /// Equivalent radius at a volume.
    pub fn radius_of(volume: f64) -> f64 {
        (3.0 * volume / (4.0 * PI)).cbrt()
    }
}

/// The vertex of the parabola through three samples `(t[i], v[i])`, `t[0] < t[1] < t[2]`,
/// when it lies between the outer two: `(time, value, a)` with `a` the parabola's leading
/// coefficient (negative at a maximum, positive at a minimum). None for coincident times or a
/// straight line.
pub fn parabola_vertex(t: [f64; 3], v: [f64; 3]) -> Option<(f64, f64, f64)> {
    let d = (t[0] - t[1]) * (t[0] - t[2]) * (t[1] - t[2]);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let a = (t[2] * (v[1] - v[0]) + t[1] * (v[0] - v[2]) + t[0] * (v[2] - v[1])) / d;
    let b =
        (t[2] * t[2] * (v[0] - v[1]) + t[1] * t[1] * (v[2] - v[0]) + t[0] * t[0] * (v[1] - v[2]))
            / d;
    if a == 0.0 {
        return None;
    }
    let tv = -b / (2.0 * a);
    if !(tv >= t[0] && tv <= t[2]) {
        return None;
    }
    let c = v[0] - a * t[0] * t[0] - b * t[0];
    Some((tv, a * tv * tv + b * tv + c, a))
}

/// The peak (value, time) of the parabola through three samples, if it has one between them.
fn parabola_peak(t: [f64; 3], v: [f64; 3]) -> Option<(f64, f64)> {
    parabola_vertex(t, v)
        .filter(|&(_, _, a)| a < 0.0)
        .map(|(tv, value, _)| (value, tv))
}

/// Steps `sim` to its end time or first event, reporting every step to `observer`.
/// The tracker is returned in every case, so a failed run still reports what it reached.
pub fn drive<S: Discretisation>(
    sim: &mut Simulation<S>,
    observer: &mut dyn Observer<S>,
) -> (Result<Stop, RunError>, Tracker) {
    drive_with(sim, observer, |sim| sim.step().map_err(RunError::from))
}

/// Like [`drive`], with the bodies in `coupled` moved by their structures through the
/// partitioned coupling of [`crate::coupling`].
pub fn drive_coupled<S: Discretisation>(
    sim: &mut Simulation<S>,
    observer: &mut dyn Observer<S>,
    coupled: &mut [CoupledBody],
    options: &CouplingOptions,
    stats: &mut CouplingStats,
) -> (Result<Stop, RunError>, Tracker) {
    if coupled.is_empty() {
        return drive(sim, observer);
    }
    drive_with(sim, observer, |sim| {
        coupled_step(sim, coupled, options, stats).map_err(RunError::from)
    })
}

fn drive_with<S: Discretisation>(
    sim: &mut Simulation<S>,
    observer: &mut dyn Observer<S>,
    mut step: impl FnMut(&mut Simulation<S>) -> Result<Option<Event>, RunError>,
) -> (Result<Stop, RunError>, Tracker) {
    let d0 = sim.diagnostics();
    let mut tracker = Tracker::new(sim, &d0);
    if let Err(e) = observer.on_step(sim, &d0) {
        return (Err(RunError::Output(e)), tracker);
    }
    let vapour = sim.scene().bubble.vapour_pressure;
    let end = sim.scene().end_time;
    let mut steps = 0;
    loop {
        if sim.time() >= end * (1.0 - 1e-12) {
            tracker.stop = Some(Stop::EndTime);
            return (Ok(Stop::EndTime), tracker);
        }
        let ev = match step(sim) {
            Ok(ev) => ev,
            Err(e) => return (Err(e), tracker),
        };
        steps += 1;
        // the tests' fault injection (debug builds only: `crate::io::fault`)
        let d = crate::io::fault::inject(sim.diagnostics(), steps);
        tracker.update(&d, vapour);
        if let Err(e) = observer.on_step(sim, &d) {
            return (Err(RunError::Output(e)), tracker);
        }
        if let Some(reason) = observer.stop_requested() {
            return (Err(RunError::Stopped(reason)), tracker);
        }
        if let Some(ev) = ev {
            if let Event::JetImpact { time, .. } = &ev {
                tracker.close_at_jet_impact(*time);
            }
            tracker.stop = Some(Stop::Event(ev.clone()));
            return (Ok(Stop::Event(ev)), tracker);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample(t: f64, pressures: [f64; 2]) -> Diagnostics {
        Diagnostics {
            t,
            probe_pressures: pressures.to_vec(),
            ..Default::default()
        }
    }

    #[test]
    fn a_rising_probe_pressure_is_extrapolated_to_the_jet_impact() {
        // probe 0 rises 1 per unit time, probe 1 falls; the impact is declared half a step on
        let mut tr = Tracker {
            max_volume: Some((0.5, 1.0)),
            probe_peaks: vec![Some((2.0, 2.0)), Some((5.0, 0.5))],
            recent: vec![sample(1.0, [1.0, 4.0]), sample(2.0, [2.0, 3.0])],
            ..Default::default()
        };
        tr.close_at_jet_impact(2.5);
        let (p, t) = tr.probe_peaks[0].unwrap();
        assert_relative_eq!(p, 2.5, epsilon = 1e-12);
        assert_relative_eq!(t, 2.5);
        assert_eq!(
            tr.probe_peaks[1],
            Some((5.0, 0.5)),
            "a falling probe keeps its peak"
        );
        // before the first volume maximum there is no collapse peak to close
        let mut growing = Tracker {
            probe_peaks: vec![None, None],
            recent: vec![sample(1.0, [1.0, 4.0]), sample(2.0, [2.0, 3.0])],
            ..Default::default()
        };
        growing.close_at_jet_impact(2.5);
        assert_eq!(growing.probe_peaks, vec![None, None]);
    }

    #[test]
    fn hermite_extremum_of_a_cubic_is_exact() {
        // f = t^3 - 3 t has its maximum 2 at t = -1; Hermite reproduces cubics exactly
        let f = |t: f64| t.powi(3) - 3.0 * t;
        let d = |t: f64| 3.0 * t * t - 3.0;
        let (t, v) = hermite_extremum(-1.3, f(-1.3), d(-1.3), -0.8, f(-0.8), d(-0.8));
        assert_relative_eq!(t, -1.0, epsilon = 1e-12);
        assert_relative_eq!(v, 2.0, epsilon = 1e-12);
        let p = parabola_peak([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]).unwrap();
        assert_relative_eq!(p.1, 1.0);
        // v = 1.25 t^2 - 2.75 t + 1: a minimum, -0.5125 at t = 1.1, is a vertex, not a peak
        let (tv, value, a) = parabola_vertex([0.0, 1.0, 3.0], [1.0, -0.5, 4.0]).unwrap();
        assert_relative_eq!(a, 1.25, epsilon = 1e-12);
        assert_relative_eq!(tv, 1.1, epsilon = 1e-12);
        assert_relative_eq!(value, -0.5125, epsilon = 1e-12);
        assert!(parabola_peak([0.0, 1.0, 3.0], [1.0, -0.5, 4.0]).is_none());
        assert!(parabola_vertex([0.0, 1.0, 2.0], [0.0, 1.0, 2.0]).is_none());
    }
}
