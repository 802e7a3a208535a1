//! Extreme cases finish, or stop with a clear diagnosis; never NaN, never a hang (every run is
//! bounded by `numerics.max_steps`).

use coordinator::case::resolve_str;
use fluid_bem::driver::{drive, NoObserver, Stop};
use fluid_bem::dynamics::{Event, Simulation};

struct Scene {
    name: &'static str,
    standoff: Option<f64>,
    r0: f64,
    pg_pa: f64,
    k: f64,
    sigma: f64,
    gravity: f64,
    end_s: f64,
}

fn text(s: &Scene) -> String {
    let center = s.standoff.unwrap_or(0.0);
    let mut t = format!(
        r#"name = "{}"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 1.0e5
vapour_pressure_pa = 0.0
gravity_m_s2 = {}
surface_tension_n_m = {}
[bubble]
center_m = [0.0, 0.0, {center}]
initial_radius_m = {}
initial_gas_pressure_pa = {}
polytropic_index = {}
[time]
end_s = {}
[numerics]
max_steps = 5000
"#,
        s.name, s.gravity, s.sigma, s.r0, s.pg_pa, s.k, s.end_s
    );
    if s.standoff.is_some() {
        t += "[wall]\nkind = \"rigid-plane\"\n";
    }
    t
}

#[test]
fn extreme_scenes_finish_or_stop_cleanly() {
    // R0 for R_max = 1 m from docs/REFERENCES.md s. 1 (eps = 10, 100, 1000 with k = 1.4)
    let scenes = [
        Scene {
            name: "eps10",
            standoff: None,
            r0: 0.380444,
            pg_pa: 1e6,
            k: 1.4,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.25,
        },
        Scene {
            name: "eps1000",
            standoff: None,
            r0: 0.074798,
            pg_pa: 1e8,
            k: 1.4,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.25,
        },
        Scene {
            name: "eps10-wall",
            standoff: Some(1.0),
            r0: 0.380444,
            pg_pa: 1e6,
            k: 1.4,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.4,
        },
        Scene {
            name: "eps1000-wall",
            standoff: Some(1.0),
            r0: 0.074798,
            pg_pa: 1e8,
            k: 1.4,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.4,
        },
        Scene {
            name: "eps1000-standoff-0.5",
            standoff: Some(0.5),
            r0: 0.074798,
            pg_pa: 1e8,
            k: 1.4,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.4,
        },
        Scene {
            name: "standoff-0.5",
            standoff: Some(0.5),
            r0: 0.1485,
            pg_pa: 1e7,
            k: 1.25,
            sigma: 0.0,
            gravity: 0.0,
            end_s: 0.4,
        },
        // a 7.4 um bubble with water's surface tension: sigma / (P_o R_max) is about 0.01
        Scene {
            name: "surface-tension",
            standoff: None,
            r0: 7.4e-6,
            pg_pa: 1e7,
            k: 1.25,
            sigma: 0.0728,
            gravity: 0.0,
            end_s: 1e-5,
        },
        Scene {
            name: "surface-tension-wall",
            standoff: Some(7.4e-5),
            r0: 7.4e-6,
            pg_pa: 1e7,
            k: 1.25,
            sigma: 0.0728,
            gravity: 0.0,
            end_s: 1e-5,
        },
        // R_max = 0.915 m at P_o = 1e5 Pa: buoyancy parameter sqrt(rho g R_max / P_o) = 0.30
        Scene {
            name: "buoyancy-0.3",
            standoff: None,
            r0: 0.1359,
            pg_pa: 1e7,
            k: 1.25,
            sigma: 0.0,
            gravity: 9.81,
            end_s: 0.4,
        },
    ];
    for s in &scenes {
        let resolved = resolve_str(&text(s)).unwrap();
        if s.name == "buoyancy-0.3" {
            assert!(
                (resolved.scene.gravity.sqrt() - 0.30).abs() < 0.005,
                "{}",
                resolved.scene.gravity.sqrt()
            );
        }
        let mut sim = Simulation::new(resolved.scene).unwrap();
        let (outcome, tracker) = drive(&mut sim, &mut NoObserver);
        let last = &tracker.last;
        for v in [
            last.t,
            last.volume,
            last.total_energy,
            last.kelvin_impulse_z,
            last.z_top,
            last.z_bottom,
        ] {
            assert!(v.is_finite(), "{}: non-finite diagnostics {last:?}", s.name);
        }
        match &outcome {
            Ok(Stop::EndTime) => {}
            Ok(Stop::Event(Event::JetImpact { jet_speed, .. })) => {
                assert!(jet_speed.is_finite() && *jet_speed > 0.0)
            }
            Ok(Stop::Event(Event::Contact { what, .. })) => {
                assert!(what.contains("wall"), "{what}")
            }
            Ok(Stop::Event(e)) => println!("{}: {e:?}", s.name),
            Err(e) => {
                // a failure must explain itself
                let msg = e.to_string();
                assert!(msg.len() > 20 && msg.contains("t ="), "{}: {msg}", s.name);
            }
        }
        println!(
            "{}: {:?} at t = {:.4} T after {} steps, energy drift {:.2e}",
            s.name,
            outcome.as_ref().map(|o| match o {
                Stop::EndTime => "end time".to_string(),
                Stop::Event(e) => format!("{e:?}")
                    .split_whitespace()
                    .next()
                    .unwrap_or("")
                    .to_string(),
            }),
            last.t,
            sim.steps,
            tracker.max_energy_drift
        );
        assert!(sim.steps < 5000, "{} hit the step limit", s.name);
    }
}
