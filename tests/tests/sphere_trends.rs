//! Issue 5, acceptance 2 (the spheres): the seed paper's Figure 5 trends for the sphere at
//! 1.5 R_max, from `cases/sphere-1.5-{fixed,moving,flexible}.toml` run as `bubblefsi run
//! --structure in-process` runs them (`bubblefsi plot` of the three run directories writes the
//! same numbers into `comparison.md`):
//!
//! - the peak pressure at the sphere's top (the structure node nearest the bubble, after the
//!   first volume maximum) is lower for the flexible sphere than for the fixed one: the paper
//!   finds about 25 %, this model 19 % (undamped; 20 % with the paper's Rayleigh damping,
//!   `sphere-1.5-flexible-damped`), asserted between 15 % and 30 %;
//! - the rigidly moving sphere's is slightly lower than the fixed one's (below, by less than
//!   5 %);
//! - the bubble period (first volume minimum) is shorter for the moving sphere and for the
//!   flexible one than for the fixed sphere, as the paper says ("shortened by both rigid body
//!   motion and by structural flexibility"). The issue reads the paper as "shorter still for
//!   flexible"; here the flexible sphere's period lies between the two (-0.10 % against -0.24 %
//!   for the moving one), which the test states so that a change is seen.

use bubblefsi_tests::{case_text, run_in_process};
use fluid_bem::case::resolve_str;
use fluid_bem::driver::NoObserver;
use fluid_bem::summary::Summary;

fn run(case: &str) -> Summary {
    let resolved = resolve_str(&case_text(&format!("{case}.toml"))).unwrap();
    let report = run_in_process(resolved, case, &mut NoObserver);
    assert!(report.outcome.is_ok(), "{case}: {:?}", report.outcome);
    report.summary
}

/// Peak pressure at the sphere top after the first volume maximum (Pa), and the period (s).
fn peak_and_period(s: &Summary) -> (f64, f64) {
    let peak = s.probes["sphere-top"]
        .peak_pressure_pa
        .expect("a collapse-phase peak");
    let period = s.bubble.time_of_min_volume_s.expect("a volume minimum");
    (peak, period)
}

#[test]
fn flexible_sphere_lowers_the_peak_and_structure_motion_shortens_the_period() {
    let [fixed, moving, flexible] = [
        "sphere-1.5-fixed",
        "sphere-1.5-moving",
        "sphere-1.5-flexible",
    ]
    .map(|c| peak_and_period(&run(c)));
    let rel = |a: (f64, f64), i: usize| {
        let (x, y) = if i == 0 {
            (a.0, fixed.0)
        } else {
            (a.1, fixed.1)
        };
        x / y - 1.0
    };
    for (name, v) in [("fixed", fixed), ("moving", moving), ("flexible", flexible)] {
        println!(
            "{name}: peak {:.4} MPa ({:+.2} %), period {:.4} ms ({:+.3} %)",
            v.0 * 1e-6,
            100.0 * rel(v, 0),
            v.1 * 1e3,
            100.0 * rel(v, 1)
        );
    }
    // peak pressure: flexible well below fixed, moving slightly below
    assert!(
        (-0.30..-0.15).contains(&rel(flexible, 0)),
        "flexible peak {:+.3}",
        rel(flexible, 0)
    );
    assert!(
        (-0.05..0.0).contains(&rel(moving, 0)),
        "moving peak {:+.3}",
        rel(moving, 0)
    );
    // period: both shorter than fixed; the flexible one between moving and fixed here
    assert!(rel(moving, 1) < 0.0 && rel(flexible, 1) < 0.0);
    assert!(rel(moving, 1) < rel(flexible, 1));
}
