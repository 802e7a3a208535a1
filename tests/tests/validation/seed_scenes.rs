//! The seed paper's other sphere scenes: every case runs with zero Rayleigh damping to the end of
//! the first cycle (its first volume minimum) or to jet touchdown, whichever comes first, with the
//! structure in process as `bubblefsi run --structure in-process` runs it:
//! `sphere-0.75-{fixed,moving,flexible}` (Figure 8) and `tnt-sphere-{fixed,moving,flexible}`
//! (Figure 9). (`sphere-1.5-*` are run by tests/tests/validation/sphere_trends.rs and
//! coupled_energy.rs, `plate-flexible` by plate_flexible.rs.) Each run's energy drift is printed
//! and bounded (see `ENERGY_BOUND`), and the order of the three structures' periods is the paper's
//! (Figures 8 and 9).

use bubblefsi_tests::{case_text, run_in_process};
use coordinator::case::resolve_str;
use fluid_bem::driver::{NoObserver, Stop};
use fluid_bem::dynamics::Event;

/// Largest energy drift allowed up to the end of the first cycle or touchdown.
const ENERGY_BOUND: f64 = 5e-3;

/// How a run's first cycle ended.
#[derive(Clone, Copy, Debug)]
struct FirstCycle {
    /// Touchdown, or the first volume minimum, s.
    end_s: f64,
    /// The re-entrant jet's speed at touchdown, m/s (None without touchdown).
    jet_m_s: Option<f64>,
}

/// Runs `case` and checks it.
fn runs_undamped_through_the_first_cycle(case: &str) -> FirstCycle {
    runs_undamped_from_text(case, &case_text(&format!("{case}.toml")))
}

/// [`runs_undamped_through_the_first_cycle`] for the case text `text`, named `case`.
fn runs_undamped_from_text(case: &str, text: &str) -> FirstCycle {
    let resolved = resolve_str(text).unwrap();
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
    match stop {
        "jet touchdown" => FirstCycle {
            end_s: t_end,
            jet_m_s: Some(s.bubble.jet_velocity_m_s.expect("jet speed")),
        },
        _ => FirstCycle {
            end_s: first_minimum.expect("a first minimum"),
            jet_m_s: None,
        },
    }
}

/// The case `case` with its `bubble_segments = 30` line replaced by `lines`.
fn with_numerics(case: &str, lines: &str) -> String {
    let text = case_text(&format!("{case}.toml"));
    let line = text
        .lines()
        .find(|l| l.starts_with("bubble_segments = 30"))
        .unwrap_or_else(|| panic!("{case}: no bubble_segments = 30 line"));
    text.replace(line, lines)
}

/// The three structures of one scene: (fixed, moving, flexible).
fn three_structures(scene: &str) -> [FirstCycle; 3] {
    let runs = ["fixed", "moving", "flexible"]
        .map(|structure| runs_undamped_through_the_first_cycle(&format!("{scene}-{structure}")));
    let [fixed, moving, flexible] = runs.map(|r| r.end_s);
    println!(
        "{scene}: end of the first cycle: fixed {:.3} ms, moving {:+.3} %, flexible {:+.3} %",
        fixed * 1e3,
        100.0 * (moving / fixed - 1.0),
        100.0 * (flexible / fixed - 1.0)
    );
    runs
}

/// Figure 8 (0.75 R_max): "Little difference was observed between the fixed and the rigidly
/// moving cases. However, the deformable case again showed a small shortening of the period."
/// The runs end at jet touchdown, before the volume minimum, so the touchdown time stands for
/// the period: moving within 0.5 % of fixed, flexible shorter than both (35.51, 35.41 and
/// 35.32 ms here).
///
/// The sphere-0.75 cases use the paper's 30 bubble panels: the re-entrant jet crosses the
/// bubble at about 930 m/s before touchdown, and with 24 segments the flexible sphere's energy
/// drift grows to 1.3 % in that last 0.4 ms (0.44 % with 30). With 34 the flexible sphere's
/// jet tip goes unstable in that phase (its velocity saw-toothing between -500 and -3000 m/s
/// from step to step; the fixed sphere's 540 m/s jet stays smooth at 34).
///
/// And the fixed sphere's re-entrant jet is resolved by those 30 segments: at 40 its speed at
/// touchdown and the touchdown time agree within 1 % and 0.1 % (536 and 536 m/s, 35.511 and
/// 35.510 ms here; the 30-segment run is the fixed one above). The flexible sphere's does not
/// converge (cases/README.md, "The spheres against the seed paper").
#[test]
fn sphere_at_0_75_r_max_fixed_moving_flexible() {
    let runs = three_structures("sphere-0.75");
    let [fixed, moving, flexible] = runs.map(|r| r.end_s);
    assert!((moving / fixed - 1.0).abs() < 5e-3);
    assert!(flexible < fixed && flexible < moving);

    let text40 = with_numerics("sphere-0.75-fixed", "bubble_segments = 40");
    let report = run_in_process(
        resolve_str(&text40).unwrap(),
        "sphere-0.75-fixed-40",
        &mut NoObserver,
    );
    assert!(
        matches!(report.outcome, Ok(Stop::Event(Event::JetImpact { .. }))),
        "sphere-0.75-fixed-40: {:?}",
        report.outcome
    );
    let b = &report.summary.bubble;
    let (t40, v40) = (
        b.jet_impact_time_s.expect("touchdown"),
        b.jet_velocity_m_s.expect("jet speed"),
    );
    let (t30, v30) = (runs[0].end_s, runs[0].jet_m_s.expect("fixed: touchdown"));
    println!(
        "fixed sphere, 30 / 40 segments: touchdown {:.3} / {:.3} ms, jet {v30:.1} / {v40:.1} m/s",
        t30 * 1e3,
        t40 * 1e3
    );
    approx::assert_relative_eq!(v40, v30, max_relative = 0.01);
    approx::assert_relative_eq!(t40, t30, max_relative = 1e-3);
}

/// Figure 9 (0.5 lb TNT): "rigid body motion is seen to shorten the bubble period while
/// structural flexibility shortens the period even more relative to the rigid immovable case"
/// (touchdown here too: 30.89, 30.74 and 30.41 ms).
#[test]
fn tnt_sphere_fixed_moving_flexible() {
    let [fixed, moving, flexible] = three_structures("tnt-sphere").map(|r| r.end_s);
    assert!(moving < fixed && flexible < moving);
}

/// `numerics.max_node_density`: at 34 bubble segments the flexible sphere's jet tip goes
/// unstable 0.15 ms before touchdown (at 35.20 ms) (the fluid stops with a non-positive volume after the
/// coupling halves its windows to nothing); with the node density capped at 6 the run reaches
/// touchdown with its energy kept (drift 2.8e-3 on this machine). (Its jet is faster than at
/// 30 segments, 1295 against 933 m/s, and faster still when refined further: cases/README.md,
/// "The spheres against the seed paper".)
#[test]
fn sphere_at_0_75_r_max_flexible_with_34_segments_and_a_node_density_cap() {
    let text = with_numerics(
        "sphere-0.75-flexible",
        "bubble_segments = 34\nmax_node_density = 6.0",
    );
    let resolved = resolve_str(&text).unwrap();
    assert_eq!(resolved.scene.bubble.segments, 34);
    assert_eq!(resolved.scene.numerics.max_node_density, 6.0);
    runs_undamped_from_text("sphere-0.75-flexible-34-capped", &text);
}
