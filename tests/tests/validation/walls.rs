//! A bubble near a rigid wall (docs/REFERENCES.md s. 3).
//! - Plesset & Chapman (1971, JFM 47): a cavity collapsing from rest at R_max with the wall at
//!   1.0 and 1.5 R_max reaches jet speeds of about 13 and 17 sqrt(dp / rho);
//! - Rattray (1951): far from the wall the collapse time is lengthened by 1 + 0.205 / gamma;
//! - bubbles grown from a small high-pressure start at 0.75, 1.0 and 1.5 R_max converge under
//!   refinement in jet impact time and speed;
//! - the image-wall solution and a large discretised disk agree in the impact time.

use bubblefsi_tests::case_text;
use coordinator::case::resolve_str;
use fluid_bem::driver::{drive, Observer, ObserverError, Stop};
use fluid_bem::dynamics::{Diagnostics, Event, Simulation};

/// Keeps the last two (t, V) samples.
#[derive(Default)]
struct LastTwo {
    samples: Vec<(f64, f64)>,
}

impl Observer for LastTwo {
    fn on_step(&mut self, _: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        self.samples.push((d.t, d.volume));
        if self.samples.len() > 2 {
            self.samples.remove(0);
        }
        Ok(())
    }
}

fn run(text: &str) -> (Stop, LastTwo) {
    let resolved = resolve_str(text).unwrap();
    let mut sim = Simulation::new(resolved.scene).unwrap();
    let mut obs = LastTwo::default();
    let (outcome, _) = drive(&mut sim, &mut obs);
    (outcome.unwrap(), obs)
}

fn jet(stop: &Stop) -> (f64, f64, f64) {
    match stop {
        Stop::Event(Event::JetImpact {
            time,
            jet_speed,
            circulation,
            ..
        }) => (*time, *jet_speed, *circulation),
        other => panic!("expected a jet impact, got {other:?}"),
    }
}

/// A bubble at `standoff` R_max = 1 m above a wall (`wall`) or above the top face z = 0 of a
/// disk of radius `disk_radius` (when > 0), with the given strength and initial radius.
#[allow(clippy::too_many_arguments)]
fn scene_text(
    standoff: f64,
    r0: f64,
    pg_pa: f64,
    k: f64,
    wall: bool,
    disk_radius: f64,
    segments: usize,
    tol: f64,
) -> String {
    let mut t = format!(
        r#"name = "wall-test"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 1.0e5
vapour_pressure_pa = 0.0
gravity_m_s2 = 0.0
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, {standoff}]
initial_radius_m = {r0}
initial_gas_pressure_pa = {pg_pa}
polytropic_index = {k}
[time]
end_s = 0.4
[numerics]
bubble_segments = {segments}
tolerance = {tol:e}
"#
    );
    if wall {
        t += "[wall]\nkind = \"rigid-plane\"\n";
    }
    if disk_radius > 0.0 {
        t += &format!("[[body]]\nname = \"disk\"\nshape = \"disk\"\ncenter_m = [0.0, 0.0, -0.5]\nradius_m = {disk_radius}\nthickness_m = 1.0\nsegments = 64\nedge_segments = 2\naxis_spacing_m = 0.05\n");
    }
    t
}

#[test]
fn plesset_chapman_jet_speeds() {
    // jet speed in units of sqrt(dp / rho) (nondimensional here since P_v = 0)
    for (file, expected) in [("wall-gamma-1.0.toml", 13.0), ("wall-gamma-1.5.toml", 17.0)] {
        let (stop, _) = run(&case_text(file));
        let (_, speed, _) = jet(&stop);
        println!("{file}: jet speed {speed:.3} sqrt(dp/rho) (Plesset & Chapman about {expected})");
        assert!((speed / expected - 1.0).abs() < 0.10, "{file}: {speed}");
    }
}

/// Kelvin impulse of an empty cavity collapsing from rest at R_max, its centre gamma R_max from
/// the wall, against the point-source estimate: the sink m = 4 pi R^2 R' and its image pull
/// with F = rho m^2 / (16 pi h^2); integrated over the Rayleigh collapse,
/// I = (pi / gamma^2) sqrt(2/3) (1/3) B(7/6, 3/2) R_max^3 sqrt(rho dp) = 0.467 / gamma^2, half of
/// Blake's (1988) 0.934 / gamma^2 for the whole growth-and-collapse cycle. First order in
/// 1/gamma, and the run stops just before complete collapse: 10 % tolerance.
#[test]
fn kelvin_impulse_of_a_collapse_near_a_wall() {
    for gamma in [2.0, 3.0] {
        let resolved = resolve_str(&scene_text(gamma, 1.0, 0.0, 1.4, true, 0.0, 24, 1e-7)).unwrap();
        let mut sim = Simulation::new(resolved.scene).unwrap();
        let (outcome, tracker) = drive(&mut sim, &mut fluid_bem::driver::NoObserver);
        outcome.unwrap();
        // towards the wall (-z) and of the point-source size
        let impulse = tracker.last.kelvin_impulse_z;
        let estimate = 0.467 / (gamma * gamma);
        println!(
            "gamma {gamma}: Kelvin impulse {impulse:.4} (point-source estimate -{estimate:.4})"
        );
        assert!(impulse < 0.0);
        assert!((-impulse / estimate - 1.0).abs() < 0.10);
    }
}

#[test]
fn collapse_lengthening_far_from_the_wall() {
    const RAYLEIGH_COLLAPSE: f64 = 0.9146813565; // docs/REFERENCES.md s. 1
    for gamma in [2.0, 3.0] {
        let (_, last) = run(&scene_text(gamma, 1.0, 0.0, 1.4, true, 0.0, 24, 1e-7));
        // empty cavity: V ~ (t_c - t)^(6/5) near the end, so V^(5/6) is linear in t
        let [(t1, v1), (t2, v2)] = [last.samples[0], last.samples[1]];
        let (a1, a2) = (v1.powf(5.0 / 6.0), v2.powf(5.0 / 6.0));
        let t_c = t2 + a2 * (t2 - t1) / (a1 - a2);
        let ratio = t_c / RAYLEIGH_COLLAPSE;
        let rattray = 1.0 + 0.205 / gamma;
        println!("gamma {gamma}: collapse time {t_c:.5} T, lengthening {ratio:.4} (Rattray {rattray:.4})");
        assert!((ratio / rattray - 1.0).abs() < 0.02);
    }
}

#[test]
fn grown_bubbles_converge_in_jet_impact_time_and_speed() {
    // eps = 100, k = 1.25, R0 = 0.1485 R_max (R_max = 1 m, docs/REFERENCES.md s. 1)
    for gamma in [0.75, 1.0, 1.5] {
        let results: Vec<(f64, f64, f64)> = [(24, 1e-7), (32, 1e-8)]
            .iter()
            .map(|&(n, tol)| {
                jet(&run(&scene_text(gamma, 0.1485, 1.0e7, 1.25, true, 0.0, n, tol)).0)
            })
            .collect();
        let (t0, v0, c0) = results[0];
        let (t1, v1, c1) = results[1];
        println!("gamma {gamma}: impact t = {t0:.5} / {t1:.5} T, jet {v0:.3} / {v1:.3}, circulation {c0:.3} / {c1:.3}");
        assert!(((t1 - t0) / t1).abs() < 5e-3);
        assert!(((v1 - v0) / v1).abs() < 3e-2);
        // circulation at impact of order 4-5 R_max sqrt(dp / rho) (docs/REFERENCES.md s. 3)
        assert!((3.0..6.0).contains(&c1), "circulation {c1}");
        if gamma == 0.75 {
            // the infinite-wall value for this case (docs/REFERENCES.md s. 3): impact near
            // 2.23-2.27 T
            assert!((2.20..2.30).contains(&t1), "{t1}");
        }
    }
}

#[test]
fn image_wall_and_a_large_disk_agree_in_impact_time() {
    let (wall, _) = run(&scene_text(1.0, 0.1485, 1.0e7, 1.25, true, 0.0, 24, 1e-7));
    let (disk, _) = run(&scene_text(1.0, 0.1485, 1.0e7, 1.25, false, 60.0, 24, 1e-7));
    let (tw, vw, _) = jet(&wall);
    let (td, vd, _) = jet(&disk);
    println!("impact: image wall t = {tw:.5} T (jet {vw:.3}), disk of radius 60 R_max t = {td:.5} T (jet {vd:.3})");
    assert!(((td - tw) / tw).abs() < 5e-3);
}
