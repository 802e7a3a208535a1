//! Issue 5, acceptance 3 for the seed paper's other sphere scenes: every case runs with zero
//! Rayleigh damping to the end of the first cycle (its first volume minimum) or to jet
//! touchdown, whichever comes first, with the structure in process as `bubblefsi run
//! --structure in-process` runs it: `sphere-0.75-{fixed,moving,flexible}` (Figure 8) and
//! `tnt-sphere-{fixed,moving,flexible}` (Figure 9). (`sphere-1.5-*` are run by
//! tests/tests/sphere_trends.rs and coupled_energy.rs, `plate-flexible` by plate_flexible.rs.)
//! Each run's energy drift is printed and bounded (see `ENERGY_BOUND`).

use bubblefsi_tests::{case_text, run_in_process};
use fluid_bem::case::resolve_str;
use fluid_bem::driver::{NoObserver, Stop};
use fluid_bem::dynamics::Event;

/// Largest energy drift allowed up to the end of the first cycle or touchdown.
const ENERGY_BOUND: f64 = 5e-3;

fn runs_undamped_through_the_first_cycle(case: &str) {
    let resolved = resolve_str(&case_text(&format!("{case}.toml"))).unwrap();
    for b in &resolved.case.bodies {
        if let Some(st) = &b.structure {
            assert_eq!(st.rayleigh_alpha_per_s.unwrap_or(0.0), 0.0, "{case}");
            assert_eq!(st.rayleigh_beta_s.unwrap_or(0.0), 0.0, "{case}");
        }
    }
    let report = run_in_process(resolved, case, &mut NoObserver);
    let s = &report.summary;
    let (stop, t_end) = match &report.outcome {
        Ok(Stop::EndTime) => ("end time", s.run.end_time_s),
        Ok(Stop::Event(Event::JetImpact { .. })) => (
            "jet touchdown",
            s.bubble.jet_impact_time_s.expect("touchdown time"),
        ),
        other => panic!("{case}: {other:?}"),
    };
    let first_minimum = s.bubble.time_of_min_volume_s;
    println!(
        "{case}: {stop} at {:.3} ms, first volume minimum {:?} ms, {} windows, {:.2} iterations per window, energy drift {:.2e}, {:.1} s",
        t_end * 1e3,
        first_minimum.map(|t| t * 1e3),
        s.run.steps,
        s.run.coupling_iterations.unwrap_or(0.0),
        s.energy.max_relative_drift,
        s.run.wall_s
    );
    // through the first cycle: past the first minimum, or stopped by touchdown
    assert!(
        first_minimum.is_some_and(|t| t < t_end) || stop == "jet touchdown",
        "{case}: stopped at {t_end} s before the end of the first cycle"
    );
    assert!(
        s.energy.max_relative_drift.abs() < ENERGY_BOUND,
        "{case}: energy drift {}",
        s.energy.max_relative_drift
    );
}

#[test]
fn sphere_at_0_75_r_max_fixed() {
    runs_undamped_through_the_first_cycle("sphere-0.75-fixed");
}

#[test]
fn sphere_at_0_75_r_max_moving() {
    runs_undamped_through_the_first_cycle("sphere-0.75-moving");
}

/// The sphere-0.75 cases use the paper's 30 bubble panels: the re-entrant jet crosses the
/// bubble at about 930 m/s before touchdown, and with 24 segments the flexible sphere's energy
/// drift grows to 1.3 % in that last 0.4 ms (0.44 % with 30; with 34 the coupling stops
/// converging in that phase).
#[test]
fn sphere_at_0_75_r_max_flexible() {
    runs_undamped_through_the_first_cycle("sphere-0.75-flexible");
}

#[test]
fn tnt_sphere_fixed() {
    runs_undamped_through_the_first_cycle("tnt-sphere-fixed");
}

#[test]
fn tnt_sphere_moving() {
    runs_undamped_through_the_first_cycle("tnt-sphere-moving");
}

#[test]
fn tnt_sphere_flexible() {
    runs_undamped_through_the_first_cycle("tnt-sphere-flexible");
}
