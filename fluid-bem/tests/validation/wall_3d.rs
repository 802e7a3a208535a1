//! The 3D boundary-element bubble beside the rigid wall against the axisymmetric code, on the
//! same physics (issue 17, toward acceptance 3): the empty cavity of `cases/wall-gamma-1.5`
//! (R0 = R_max, at rest, its centre 1.5 R_max from the wall) collapsing toward the wall, up to
//! the jet's growth. The wall is the image of the liquid's boundary in z = 0, the model a
//! quarter (symmetry planes x = 0 and y = 0); the collapse is where the tangential velocity
//! (the fits' surface gradient) and the wall's image matter.

use fluid_bem::driver::{drive, Observer, ObserverError, Stop};
use fluid_bem::triangulated::symmetry::Axis;
use fluid_bem::triangulated::{Triangulated, TriangulatedOptions};
use fluid_bem::{BubbleSpec, Diagnostics, Discretisation, Numerics, Scene, Simulation, Wall};

fn scene(segments: usize, end_time: f64) -> Scene {
    Scene {
        bubble: BubbleSpec {
            initial_radius: 1.0,
            center_z: 1.5,
            strength: 0.0,
            polytropic_index: 1.4,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
            segments,
            initial_potential: 0.0,
        },
        gravity: 0.0,
        wall: Wall::PlaneZ0,
        bodies: Vec::new(),
        probes: Vec::new(),
        numerics: Numerics {
            tolerance: 1e-6,
            ..Numerics::default()
        },
        end_time,
    }
}

/// (t, volume, top, bottom) at every accepted step.
#[derive(Default)]
struct Poles(Vec<[f64; 4]>);

impl<S: Discretisation> Observer<S> for Poles {
    fn on_step(&mut self, _: &Simulation<S>, d: &Diagnostics) -> Result<(), ObserverError> {
        self.0.push([d.t, d.volume, d.z_top, d.z_bottom]);
        Ok(())
    }
}

/// Linear interpolation of column `c` of `h` at time `t`.
fn at(h: &[[f64; 4]], t: f64, c: usize) -> f64 {
    let k = h.partition_point(|r| r[0] < t).clamp(1, h.len() - 1);
    let (a, b) = (h[k - 1], h[k]);
    a[c] + (b[c] - a[c]) * (t - a[0]) / (b[0] - a[0])
}

/// Differences over the collapse to t = 0.9 T (the jet forming; it hits near 1.03-1.09 T), at
/// every 3D step against the axisymmetric history (128 segments) interpolated there.
#[test]
fn a_triangulated_cavity_collapsing_beside_the_wall_follows_the_axisymmetric_one() {
    let end = 0.9;
    let mut axisym = Simulation::new(scene(128, end)).unwrap();
    let mut reference = Poles::default();
    let (outcome, _) = drive(&mut axisym, &mut reference);
    assert_eq!(outcome.unwrap(), Stop::EndTime);
    let mut differences = Vec::new();
    for level in [8, 12] {
        let sc = scene(0, end);
        let options = TriangulatedOptions {
            level,
            symmetry: vec![Axis::X, Axis::Y],
            quadrature: Default::default(),
            fit_radius: 2.0,
            curved: true,
        };
        let surface = Triangulated::new(&sc, options).unwrap();
        let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
        let mut poles = Poles::default();
        let start = std::time::Instant::now();
        let (outcome, tracker) = drive(&mut sim, &mut poles);
        assert_eq!(outcome.unwrap(), Stop::EndTime);
        let mut worst = [0.0f64; 3];
        for r in &poles.0 {
            for c in 1..4 {
                worst[c - 1] = worst[c - 1].max((r[c] - at(&reference.0, r[0], c)).abs());
            }
        }
        let last = poles.0.last().unwrap();
        println!(
            "level {level}: {} steps in {:.1} s; at t = {end}: V {:.5} ({:.5}), top {:.5} ({:.5}), bottom {:.5} ({:.5}); largest differences V {:.2e}, top {:.2e}, bottom {:.2e}; energy drift {:.2e}",
            poles.0.len(),
            start.elapsed().as_secs_f64(),
            last[1],
            at(&reference.0, end, 1),
            last[2],
            at(&reference.0, end, 2),
            last[3],
            at(&reference.0, end, 3),
            worst[0],
            worst[1],
            worst[2],
            tracker.max_energy_drift
        );
        assert!(tracker.max_energy_drift < 1e-3);
        differences.push(worst);
    }
    // volume, top and bottom converge on the axisymmetric values at second order in the edge
    // (edge ratio 1.5: 0.44; measured 0.44, 0.42, 0.46), and at level 12 lie within 1e-3 R_max^3
    // and 2e-3 R_max of them (measured 3.9e-4, 3.0e-4, 1.55e-3)
    for c in 0..3 {
        let ratio = differences[1][c] / differences[0][c];
        assert!(ratio < 0.6, "quantity {c}: {differences:?}");
    }
    assert!(differences[1][0] < 1e-3 && differences[1][1] < 1e-3 && differences[1][2] < 2e-3);
}
