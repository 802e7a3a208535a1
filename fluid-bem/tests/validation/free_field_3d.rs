//! The 3D boundary-element bubble in the free field against Rayleigh-Plesset (issue 17,
//! acceptance 2): the reference bubble of docs/REFERENCES.md s. 1 (P_g0 = 100 P_o, k = 1.25,
//! R0 = 0.148509 R_max: R_max = 1 at t = 0.994327, the minimum at twice that) on the
//! triangulated sphere through the shared core, and the same run as a half, quarter and eighth
//! model against the full one.

use fluid_bem::driver::{drive, Observer, ObserverError, Stop, Tracker};
use fluid_bem::triangulated::symmetry::Axis;
use fluid_bem::triangulated::{Triangulated, TriangulatedOptions};
use fluid_bem::{BubbleSpec, Diagnostics, RayleighPlesset, Scene, Simulation};

fn scene(end_time: f64, tolerance: f64) -> Scene {
    let bubble = BubbleSpec {
        initial_radius: 0.148509,
        center_z: 0.0,
        strength: 100.0,
        polytropic_index: 1.25,
        vapour_pressure: 0.0,
        surface_tension: 0.0,
        segments: 0,
        initial_potential: 0.0,
    };
    Scene::free_field(bubble, tolerance, end_time)
}

fn options(level: usize, symmetry: &[Axis]) -> TriangulatedOptions {
    TriangulatedOptions {
        level,
        symmetry: symmetry.to_vec(),
        quadrature: Default::default(),
        fit_radius: 2.0,
        curved: true,
    }
}

/// The spread of the nodes' distances from the bubble's centre over the equivalent radius,
/// `(max |x - c| - min |x - c|) / R_eq`, over the accepted steps up to `until` and after it,
/// and every step's diagnostics.
struct Sphericity {
    until: f64,
    worst: f64,
    worst_after: f64,
    history: Vec<Diagnostics>,
}

impl Sphericity {
    fn new(until: f64) -> Self {
        Sphericity {
            until,
            worst: 0.0,
            worst_after: 0.0,
            history: Vec::new(),
        }
    }
}

impl Observer<Triangulated> for Sphericity {
    fn on_step(
        &mut self,
        sim: &Simulation<Triangulated>,
        d: &Diagnostics,
    ) -> Result<(), ObserverError> {
        let y = sim.state();
        let n = sim.n_bubble();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..n {
            let r = (y[i].powi(2) + y[n + i].powi(2) + y[2 * n + i].powi(2)).sqrt();
            lo = lo.min(r);
            hi = hi.max(r);
        }
        let spread = (hi - lo) / d.equivalent_radius;
        if d.t <= self.until {
            self.worst = self.worst.max(spread);
        } else {
            self.worst_after = self.worst_after.max(spread);
        }
        self.history.push(d.clone());
        Ok(())
    }
}

#[test]
fn a_triangulated_free_bubble_follows_rayleigh_plesset_through_its_first_cycle() {
    let sc = scene(2.1, 1e-6);
    let rp = RayleighPlesset::from(&sc.bubble).solve(2.1, 1e-13);
    let (t_max, r_max) = rp.max.unwrap();
    let (t_min, r_min) = rp.min.unwrap();
    let level = 12;
    let surface = Triangulated::new(&sc, options(level, &[Axis::X, Axis::Y, Axis::Z])).unwrap();
    let nodes = surface.mesh().len();
    let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
    // the spread through the first cycle, to its minimum, and in the rebound after it (where
    // the bubble's acceleration, out of the gas into the liquid, makes its surface
    // Rayleigh-Taylor unstable: measured at level 12, 2.5e-4 at the minimum, 1.4e-3 at 0.4 %
    // past it, 3.5e-3 by t = 2.1)
    let mut obs = Sphericity::new(t_min);
    let start = std::time::Instant::now();
    let (outcome, tracker) = drive(&mut sim, &mut obs);
    let wall = start.elapsed().as_secs_f64();
    assert_eq!(outcome.unwrap(), Stop::EndTime);
    let (bt_max, bv_max) = tracker.max_volume.unwrap();
    let (bt_min, bv_min) = tracker.first_min_volume.unwrap();
    let rel = |a: f64, b: f64| (a - b) / b;
    let e_rmax = rel(Tracker::radius_of(bv_max), r_max);
    let e_tmax = rel(bt_max, t_max);
    let e_rmin = rel(Tracker::radius_of(bv_min), r_min);
    let e_tmin = rel(bt_min, t_min);
    println!(
        "level {level}: {nodes} nodes (an eighth), {} steps in {wall:.1} s: R_max {e_rmax:.2e}, t_max {e_tmax:.2e}, R_min {e_rmin:.2e}, t_min {e_tmin:.2e}; radius spread / R_eq {:.2e} through the cycle, {:.2e} in the rebound to t = 2.1; energy drift {:.2e}",
        obs.history.len(), obs.worst, obs.worst_after, tracker.max_energy_drift
    );
    assert!(e_rmax.abs() < 1e-3, "R_max off by {e_rmax:.2e}");
    assert!(e_tmax.abs() < 1e-3, "t_max off by {e_tmax:.2e}");
    assert!(e_tmin.abs() < 1e-3, "t_min off by {e_tmin:.2e}");
    assert!(obs.worst < 1e-3, "radius spread {:.2e}", obs.worst);
    assert!(tracker.max_energy_drift < 1e-3);
}

/// The run of `symmetry` at `level` to `end_time`: the volume's maximum and first minimum
/// (time, volume) and the last state's diagnostics.
fn run(level: usize, symmetry: &[Axis], end_time: f64) -> ([f64; 4], Diagnostics) {
    let sc = scene(end_time, 1e-6);
    let surface = Triangulated::new(&sc, options(level, symmetry)).unwrap();
    let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
    let (outcome, tracker) = drive(&mut sim, &mut fluid_bem::NoObserver);
    assert_eq!(outcome.unwrap(), Stop::EndTime);
    let (t_max, v_max) = tracker.max_volume.unwrap();
    let (t_min, v_min) = tracker.first_min_volume.unwrap();
    ([t_max, v_max, t_min, v_min], sim.diagnostics())
}

/// The octahedral sphere's parts are made of the whole sphere's own triangles, and the
/// images stand for the rest: the half, quarter and eighth models solve the full model's
/// discrete problem. Through the first cycle, to t = 2.0 just past the minimum at 1.9887,
/// the time and volume of the maximum and the minimum and the last state's volume, top and
/// energies agree with the full model's to 1e-6 (the step sizes differ at round-off: the
/// error estimates, differences of two solutions, carry it).
#[test]
fn half_quarter_and_eighth_models_follow_the_full_model() {
    let end = 2.0;
    let (full_extrema, full) = run(4, &[], end);
    for symmetry in [
        vec![Axis::Y],
        vec![Axis::X, Axis::Y],
        vec![Axis::X, Axis::Y, Axis::Z],
    ] {
        let (extrema, last) = run(4, &symmetry, end);
        let mut worst = 0.0f64;
        let pairs = extrema
            .iter()
            .zip(&full_extrema)
            .map(|(a, b)| (*a, *b))
            .chain([
                (last.volume, full.volume),
                (last.z_top, full.z_top),
                (last.kinetic_energy, full.kinetic_energy),
                (last.total_energy, full.total_energy),
            ]);
        for (x, y) in pairs {
            worst = worst.max((x - y).abs() / y.abs());
        }
        println!("{symmetry:?}: largest relative difference {worst:.2e}");
        assert!(worst < 1e-6, "{symmetry:?}: {worst:.2e}");
    }
}
