//! The seed paper's rigid scenes run from their case files.

use bubblefsi_tests::case_text;
use coordinator::case::resolve_str;
use fluid_bem::driver::{drive, NoObserver, Stop};
use fluid_bem::dynamics::{Event, Simulation};
use fluid_bem::rayleigh_plesset::RayleighPlesset;

/// Seneca Lake shot 1: the charge by similitude (free-field R_max and period of the calibrated
/// Rayleigh-Plesset bubble within 1 % of the similitude values), the target as a rigid finite
/// plate (70 in diameter, 1 in thick) at 0.465 ft, and a jet towards the plate.
#[test]
fn seneca_shot_one_charge_plate_and_touchdown() {
    let r = resolve_str(&case_text("seneca-shot1.toml")).unwrap();
    let c = r.charge.clone().unwrap();
    let b = &r.scene.bubble;
    let rp = RayleighPlesset {
        strength: b.strength,
        polytropic_index: b.polytropic_index,
        initial_radius: b.initial_radius,
        vapour_pressure: b.vapour_pressure,
        surface_tension: b.surface_tension,
    }
    .solve(3.0, 1e-12);
    let rmax_m = rp.max.unwrap().1 * r.scales.length_m;
    let period_s = rp.min.unwrap().0 * r.scales.time_s;
    println!("similitude R_max {:.5} m, period {:.5} s; calibrated bubble {rmax_m:.5} m, {period_s:.5} s", c.similitude_max_radius_m, c.similitude_period_s);
    assert!((rmax_m / c.similitude_max_radius_m - 1.0).abs() < 0.01);
    assert!((period_s / c.similitude_period_s - 1.0).abs() < 0.01);
    // R_max = 0.62 ft (seed paper), so the 0.465 ft standoff is 0.75 R_max
    assert!((r.scales.length_m / 0.3048 - 0.62).abs() < 0.005);
    let plate = r.scene.bodies[0].geometry.meridian();
    let radius_m = plate.r.iter().cloned().fold(0.0, f64::max) * r.scales.length_m;
    let zmin = plate.z.iter().cloned().fold(f64::MAX, f64::min) * r.scales.length_m;
    let zmax = plate.z.iter().cloned().fold(f64::MIN, f64::max) * r.scales.length_m;
    assert!((radius_m - 35.0 * 0.0254).abs() < 1e-9 && (zmax - zmin - 0.0254).abs() < 1e-9);
    assert!((zmin / 0.3048 - 0.465).abs() < 1e-6);

    let mut sim = Simulation::new(r.scene).unwrap();
    let (outcome, tracker) = drive(&mut sim, &mut NoObserver);
    match outcome.unwrap() {
        Stop::Event(Event::JetImpact {
            time,
            jet_speed,
            from_bottom,
            ..
        }) => {
            let t_ms = time * r.scales.time_s * 1e3;
            println!("jet touchdown at {t_ms:.3} ms (measured 15.5 ms), jet {:.1} m/s, peak plate pressure {:?}", jet_speed * r.scales.velocity_m_s(), tracker.probe_peaks[0]);
            // the bubble sits below the plate: the jet comes from the bottom pole, upwards
            assert!(from_bottom);
            // touchdown after the bubble's maximum and before 1.2 similitude periods
            assert!(
                t_ms > 1e3 * c.similitude_period_s * 0.5
                    && t_ms < 1e3 * c.similitude_period_s * 1.2,
                "{t_ms}"
            );
        }
        other => panic!("expected jet touchdown, got {other:?}"),
    }
}

/// Touchdown within 5 % of the measured 15.5 ms. It does not hold yet: the model gives 16.7 ms
/// (`cases/seneca-sensitivity.sh` shows what moves it). Run with
/// `cargo test -- --ignored`.
#[test]
#[ignore = "open: touchdown at 16.7 ms against 15.5 ms measured (7.7 %)"]
fn seneca_touchdown_within_five_percent_of_the_measurement() {
    let r = resolve_str(&case_text("seneca-shot1.toml")).unwrap();
    let t_s = r.scales.time_s;
    let mut sim = Simulation::new(r.scene).unwrap();
    let (outcome, _) = drive(&mut sim, &mut NoObserver);
    let Ok(Stop::Event(Event::JetImpact { time, .. })) = outcome else {
        panic!("no touchdown")
    };
    assert!(
        (time * t_s / 15.5e-3 - 1.0).abs() < 0.05,
        "{} ms",
        time * t_s * 1e3
    );
}

/// sphere-1.5-fixed runs through the first collapse; the pressure at the sphere node nearest
/// the bubble is recorded (history and plot are checked in the CLI tests).
#[test]
fn sphere_fixed_runs_through_the_first_collapse() {
    let r = resolve_str(&case_text("sphere-1.5-fixed.toml")).unwrap();
    let scales = r.scales;
    assert!(
        (scales.time_s - 0.0146).abs() < 1e-5,
        "T = {}",
        scales.time_s
    );
    let mut sim = Simulation::new(r.scene).unwrap();
    let (outcome, tracker) = drive(&mut sim, &mut NoObserver);
    let stop = outcome.unwrap();
    let (t_min, _) = tracker.first_min_volume.expect("first collapse reached");
    let (p_peak, t_peak) = tracker.probe_peaks[0].expect("collapse-phase pressure peak");
    println!(
        "stop {stop:?}; first minimum at {:.4} s; peak pressure at the sphere top {:.3} MPa at {:.4} s",
        t_min * scales.time_s,
        p_peak * scales.pressure_pa * 1e-6,
        t_peak * scales.time_s
    );
    // the collapse loads the sphere: the peak comes near the minimum volume and exceeds P_o
    assert!(p_peak > 1.5);
    assert!((t_peak - t_min).abs() < 0.15);
}

/// Every case in `cases/` resolves (the checks `bubblefsi check` runs), is named after its
/// file, and has its row in the table of cases/README.md (`sphere-0.75-fixed`, say, as
/// `` `sphere-0.75-fixed` `` or within a `` `sphere-0.75-fixed`, `-moving` `` row).
#[test]
fn every_case_resolves_and_is_described_in_the_cases_readme() {
    let readme = case_text("README.md");
    let table: Vec<&str> = readme.lines().filter(|l| l.starts_with("| `")).collect();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(bubblefsi_tests::case_path("")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let file = path.file_name().unwrap().to_str().unwrap().to_string();
        let stem = file.trim_end_matches(".toml").to_string();
        let resolved =
            resolve_str(&case_text(&file)).unwrap_or_else(|e| panic!("cases/{file}: {e}"));
        assert_eq!(resolved.case.name, stem, "cases/{file}: name");
        // a row names the case, or its family (`sphere-0.75-fixed`, `-moving`) with this suffix
        let described = table.iter().any(|row| {
            let first = row.split('|').nth(1).unwrap_or("");
            first.contains(&format!("`{stem}`"))
                || stem.rfind('-').is_some_and(|k| {
                    first.contains(&format!("`{}-", &stem[..k]))
                        && first.contains(&format!("`{}`", &stem[k..]))
                })
        });
        assert!(described, "cases/{file} has no row in cases/README.md");
        names.push(stem);
    }
    assert!(names.len() >= 17, "{names:?}");
}
