//! Undamped coupled runs keep the total energy of liquid, gas and structure over the first bubble
//! cycle. The fluid's balance (kinetic energy, ambient work and hydrostatic potential of the bubble
//! and of the liquid the bodies displace, gas and surface energy, minus the work the liquid does on
//! the bodies) is conserved when the work received by the structure is what the fluid delivered,
//! which the converged coupling makes so. Runs `cases/sphere-1.5-moving.toml` (rigid) and
//! `cases/sphere-1.5-flexible.toml` (hollow elastic FE sphere, no damping) with the structure in
//! process, as `bubblefsi run --structure in-process` does, and asserts a drift under 0.5 % of the
//! initial energy.

use bubblefsi_tests::{case_text, shared_case_run};
use coordinator::case::resolve_str;
use fluid_bem::driver::Stop;

/// The runs are `bubblefsi_tests::shared_case_run`'s: sphere_trends.rs reads the same ones.
fn energy_drift(case: &str) -> (f64, f64, u64) {
    let end_s = resolve_str(&case_text(&format!("{case}.toml")))
        .unwrap()
        .case
        .time
        .end_s;
    let report = &shared_case_run(case).report;
    assert!(
        matches!(report.outcome, Ok(Stop::EndTime)),
        "{case}: {:?}",
        report.outcome
    );
    let s = &report.summary;
    let drift = s.energy.max_relative_drift;
    let steps = s.run.steps as u64;
    // the first cycle: the bubble's first minimum lies inside the run
    let t_min = s.bubble.time_of_min_volume_s.expect("a volume minimum");
    assert!(
        t_min < end_s,
        "{case}: first minimum at {t_min} s, run to {end_s} s"
    );
    (drift, t_min, steps)
}

#[test]
fn undamped_coupled_runs_keep_the_total_energy_over_the_first_cycle() {
    for case in ["sphere-1.5-moving", "sphere-1.5-flexible"] {
        let (drift, t_min, steps) = energy_drift(case);
        println!(
            "{case}: largest energy drift {drift:.3e} of the initial energy over {steps} steps (first minimum at {:.3} ms)",
            t_min * 1e3
        );
        assert!(drift < 5e-3, "{case}: drift {drift}");
    }
}
