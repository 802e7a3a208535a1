//! The seed paper's Figure 5 trends for the sphere at 1.5 R_max, from
//! `cases/sphere-1.5-{fixed,moving,flexible}.toml` run as `bubblefsi run --structure in-process`
//! runs them (`bubblefsi plot` of the three run directories writes the same numbers into
//! `comparison.md`):
//!
//! - the peak pressure at the sphere's top (the structure node nearest the bubble, after the
//!   first volume maximum) is lower for the flexible sphere than for the fixed one "by about
//!   25 %". As an overpressure (the peak less the hydrostatic pressure at the node, 0.9295 MPa:
//!   what an underwater-explosion gauge records, and on this shell, whose interior is at the
//!   ambient pressure, the load across its wall) this model gives 25.4 %, asserted between
//!   22 % and 28 %; as an absolute pressure 19.1 % (the ambient 0.93 MPa is a quarter of the
//!   fixed sphere's 3.76 MPa peak), asserted between 15 % and 30 %. Our copy of the paper does
//!   not have Figure 5 itself, so which of the two it plots is not known here; 20 % (26 % as
//!   overpressure) with the paper's Rayleigh damping, `sphere-1.5-flexible-damped`;
//! - the rigidly moving sphere's is slightly lower than the fixed one's (below, by less than
//!   5 %, absolute and as overpressure);
//! - the bubble period (first volume minimum) is shorter for the moving sphere and for the flexible
//!   one than for the fixed sphere, as the paper says ("shortened by both rigid body motion and by
//!   structural flexibility"); its conclusions make the flexible one's shorter still (a rigid but
//!   movable structure gives "a smaller amount of shortening"). Undamped (`sphere-1.5-flexible`),
//!   the flexible sphere's period lies between the two (-0.10 % against -0.24 % for the moving
//!   one), which the test states so that a change is seen: the shell's n = 2-4 wet modes straddle
//!   the bubble's period (tests/tests/validation/sphere_modes.rs) and it answers resonantly. The
//!   paper ran its flexible sphere damped; with a structure's usual few per cent of critical
//!   damping in those modes (`sphere-1.5-flexible-damped-5pct`: 5 % at n = 3) the period is the
//!   shortest of the three (-0.36 %), the paper's order, and its peak overpressure about a quarter
//!   below the fixed sphere's (27.6 %; `cases/sphere-damping-sweep.sh`: the order turns at 2-3 %);
//! - the paper's Figure 7: the flexible sphere's top is pushed away from the bubble during the
//!   early growth (7.8 mm, turning at 8.3 ms), drawn toward it between (to +7.6 mm at 24.3 ms)
//!   and pushed away again at the collapse (-12.7 mm at the end), as `displacements.md` of the
//!   run tabulates.

use approx::assert_relative_eq;
use bubblefsi_tests::{shared_case_run, SharedRun};
use coordinator::io::figures::displacement_events;
use fluid_bem::summary::Summary;

/// The shared run of `case` (`bubblefsi_tests::shared_case_run`: coupled_energy.rs reads the
/// same runs), checked to have finished.
fn run(case: &str) -> &'static SharedRun {
    let shared = shared_case_run(case);
    assert!(
        shared.report.outcome.is_ok(),
        "{case}: {:?}",
        shared.report.outcome
    );
    shared
}

/// Peak pressure at the sphere top after the first volume maximum (Pa), the period (s), and
/// the peak overpressure (Pa).
fn peak_and_period(s: &Summary) -> (f64, f64, f64) {
    let probe = &s.probes["sphere-top"];
    let peak = probe.peak_pressure_pa.expect("a collapse-phase peak");
    let overpressure = probe.peak_overpressure_pa.expect("a collapse-phase peak");
    let period = s.bubble.time_of_min_volume_s.expect("a volume minimum");
    (peak, period, overpressure)
}

#[test]
fn flexible_sphere_lowers_the_peak_and_structure_motion_shortens_the_period() {
    let fixed = peak_and_period(&run("sphere-1.5-fixed").report.summary);
    let moving = peak_and_period(&run("sphere-1.5-moving").report.summary);
    let flexible_run = run("sphere-1.5-flexible");
    let (flexible_summary, top) = (&flexible_run.report.summary, &flexible_run.top);
    let flexible = peak_and_period(flexible_summary);
    // the hydrostatic pressure at the sphere's top, 0.665358 m below the bubble centre
    let hydrostatic_pa = 923016.0 + 1000.0 * 9.81 * 0.665358;
    assert_relative_eq!(fixed.0 - fixed.2, hydrostatic_pa, max_relative = 1e-9);
    let rel = |a: (f64, f64, f64), i: usize| {
        let (x, y) = match i {
            0 => (a.0, fixed.0),
            1 => (a.1, fixed.1),
            _ => (a.2, fixed.2),
        };
        x / y - 1.0
    };
    for (name, v) in [("fixed", fixed), ("moving", moving), ("flexible", flexible)] {
        println!(
            "{name}: peak {:.4} MPa ({:+.2} %), overpressure {:.4} MPa ({:+.2} %), period {:.4} ms ({:+.3} %)",
            v.0 * 1e-6,
            100.0 * rel(v, 0),
            v.2 * 1e-6,
            100.0 * rel(v, 2),
            v.1 * 1e3,
            100.0 * rel(v, 1)
        );
    }
    // overpressure: flexible about a quarter below fixed, moving slightly below
    assert!(
        (-0.28..-0.22).contains(&rel(flexible, 2)),
        "flexible peak overpressure {:+.3}",
        rel(flexible, 2)
    );
    assert!(
        (-0.05..0.0).contains(&rel(moving, 2)),
        "moving peak overpressure {:+.3}",
        rel(moving, 2)
    );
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
    // period: both shorter than fixed; the undamped flexible one between moving and fixed
    assert!(rel(moving, 1) < 0.0 && rel(flexible, 1) < 0.0);
    assert!(rel(moving, 1) < rel(flexible, 1));
    // with 5 % structural damping at the shell's n = 3 wet mode, the paper's order of the
    // periods (fixed > moving > flexible) and its peak overpressure about a quarter lower
    let damped = peak_and_period(&run("sphere-1.5-flexible-damped-5pct").report.summary);
    println!(
        "flexible, 5 % damping: peak overpressure {:+.2} %, period {:+.3} %",
        100.0 * rel(damped, 2),
        100.0 * rel(damped, 1)
    );
    assert!(
        rel(damped, 1) < rel(moving, 1),
        "damped flexible period {:+.4} %, moving {:+.4} %",
        100.0 * rel(damped, 1),
        100.0 * rel(moving, 1)
    );
    assert!(
        (-0.28..-0.22).contains(&rel(damped, 2)),
        "damped flexible peak overpressure {:+.3}",
        rel(damped, 2)
    );
    // the paper's Figure 7: the flexible sphere's top (the structure nearest the bubble, which
    // is above it: down, -1, is away) is pushed away during the early growth and at the
    // collapse, and drawn toward the bubble between
    let s = &flexible_summary.scales;
    let events = displacement_events(&top.t, &top.uz[0], &top.volume);
    for e in &events {
        println!(
            "sphere top: {} at {:.2} ms, uz = {:+.2} mm, then {:+}, V / V_max = {:.2} ({})",
            e.event,
            e.t_s * s.time_s * 1e3,
            e.uz_m * s.length_m * 1e3,
            e.then,
            e.volume_fraction,
            if e.growing { "growing" } else { "collapsing" }
        );
    }
    let turns: Vec<_> = events.iter().filter(|e| e.event == "turn").collect();
    assert_eq!(events[0].then, -1, "first pushed away");
    assert_eq!(turns.len(), 2, "two turns");
    assert!(
        turns[0].growing && turns[0].then == 1,
        "drawn toward in the growth"
    );
    assert!(
        !turns[1].growing && turns[1].then == -1,
        "pushed away in the collapse"
    );
    let last = events.last().unwrap();
    assert!(
        last.uz_m < turns[0].uz_m,
        "at the collapse beyond its first excursion"
    );
}
