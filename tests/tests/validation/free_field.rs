//! The free-field bubble at the default resolution against the Rayleigh-Plesset solution
//! (integrated independently in `fluid_bem::rayleigh_plesset`, and checked there against the
//! table of docs/REFERENCES.md s. 1).

use bubblefsi_tests::case_text;
use fluid_bem::driver::{drive, Observer, ObserverError, Stop};
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::rayleigh_plesset::{RayleighPlesset, RpSolution};

struct Compare<'a> {
    rp: &'a RpSolution,
    max_radius_error: f64,
    max_shape_error: f64,
}

impl Observer for Compare<'_> {
    fn on_step(&mut self, _: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        self.max_radius_error = self
            .max_radius_error
            .max((d.equivalent_radius - self.rp.radius_at(d.t)).abs());
        self.max_shape_error = self
            .max_shape_error
            .max(d.sphericity_error * d.equivalent_radius);
        Ok(())
    }
}

#[test]
fn free_field_bubble_follows_rayleigh_plesset_through_the_first_cycle() {
    let resolved = coordinator::case::resolve_str(&case_text("rayleigh-free-field.toml")).unwrap();
    let b = &resolved.scene.bubble;
    let rp = RayleighPlesset {
        strength: b.strength,
        polytropic_index: b.polytropic_index,
        initial_radius: b.initial_radius,
        vapour_pressure: b.vapour_pressure,
        surface_tension: b.surface_tension,
    };
    let reference = rp.solve(resolved.scene.end_time, 1e-13);
    let (t_max, r_max) = reference.max.unwrap();
    let (t_min, _) = reference.min.unwrap();
    let mut sim = Simulation::new(resolved.scene).unwrap();
    let mut cmp = Compare {
        rp: &reference,
        max_radius_error: 0.0,
        max_shape_error: 0.0,
    };
    let (outcome, tracker) = drive(&mut sim, &mut cmp);
    assert_eq!(outcome.unwrap(), Stop::EndTime);
    let (bt_max, bv_max) = tracker.max_volume.unwrap();
    let (bt_min, _) = tracker.first_min_volume.unwrap();
    let br_max = fluid_bem::driver::Tracker::radius_of(bv_max);
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    println!(
        "R_max {br_max} ({r_max}), t_max {bt_max} ({t_max}), t_min {bt_min} ({t_min}); max |R - R_RP| {:.2e}, shape {:.2e}, energy drift {:.2e}, steps {}",
        cmp.max_radius_error, cmp.max_shape_error, tracker.max_energy_drift, sim.steps
    );
    // within 0.05 % of Rayleigh-Plesset
    assert!(rel(br_max, r_max) < 5e-4);
    assert!(rel(bt_max, t_max) < 5e-4);
    assert!(rel(bt_min, t_min) < 5e-4);
    // radius within 2e-4 R_max at all times, spherical to 1e-4 R_max, energy drift below 1e-4
    assert!(cmp.max_radius_error < 2e-4, "{}", cmp.max_radius_error);
    assert!(cmp.max_shape_error < 1e-4, "{}", cmp.max_shape_error);
    assert!(
        tracker.max_energy_drift < 1e-4,
        "{}",
        tracker.max_energy_drift
    );
}
