//! The seed paper's bubble above a fixed rigid sphere (`cases/sphere-1.5-fixed.toml`: 1.5 R_max
//! above a sphere of radius 4 R_max, in gravity) in the 3D boundary-element method against the
//! axisymmetric one, on the same physics (issue 17, acceptance 3: the period within 0.5 %, the
//! peak pressure at the sphere's top within 3 %): a quarter model (symmetry planes x and y),
//! the sphere's octahedral mesh graded toward its top (spacing 0.3 of the uniform one there).
//!
//! The axisymmetric reference at the case's resolution (64 body segments): volume maximum
//! 4.18807 at t = 1.19766, minimum at 2.39699, peak pressure at the top 4.0781 P_o at 2.41119.
//! The 3D ladder (bubble level / body level, measured):
//!
//! | levels | t_min | peak at the top | energy drift |
//! |---|---|---|---|
//! | 4 / 10 | 2.39756 (+2.4e-4) | 4.0148 (-1.55 %) | 1.8e-2 |
//! | 6 / 12 | 2.39796 (+4.0e-4) | 4.0678 (-0.25 %) | 1.1e-2 |
//! | 8 / 16 | 2.39712 (+5.4e-5) | 4.0758 (-0.06 %) | 4.6e-3 |
//!
//! The test runs the coarsest (84 s here with other work on the machine, 292 s for 8 / 16).

use bubblefsi_tests::case_text;
use coordinator::case::resolve_str;
use fluid_bem::driver::{drive, Observer, ObserverError};
use fluid_bem::scene::{Body, BodyShape, Fixed};
use fluid_bem::triangulated::mesh::TriangleMesh;
use fluid_bem::triangulated::symmetry::{Axis, Mirror};
use fluid_bem::triangulated::{Triangulated, TriangulatedOptions};
use fluid_bem::{Diagnostics, Simulation};

/// The largest pressure at the body's top node after the volume's first maximum.
#[derive(Default)]
struct TopPressure {
    peak: Option<(f64, f64)>,
    after_max: bool,
    last_volume: f64,
}

impl Observer<Triangulated> for TopPressure {
    fn on_step(
        &mut self,
        sim: &Simulation<Triangulated>,
        d: &Diagnostics,
    ) -> Result<(), ObserverError> {
        if d.volume < self.last_volume {
            self.after_max = true;
        }
        self.last_volume = d.volume;
        if let Some(p) = sim.pressures() {
            let s = &sim.snapshot().solution;
            let nb = sim.n_bubble();
            let top = (nb..s.positions.len())
                .max_by(|&a, &b| s.positions[a][2].total_cmp(&s.positions[b][2]))
                .unwrap();
            let p_top = p.bodies[0][top - nb];
            if self.after_max && self.peak.is_none_or(|(v, _)| p_top > v) {
                self.peak = Some((p_top, d.t));
            }
        }
        Ok(())
    }
}

#[test]
fn sphere_fixed_in_3d_against_the_axisymmetric_code() {
    let text = case_text("sphere-1.5-fixed.toml");
    let axisym = resolve_str(&text).unwrap();
    let mut sim = Simulation::new(axisym.scene).unwrap();
    let (stop, tracker) = drive(&mut sim, &mut fluid_bem::driver::NoObserver);
    let (t_min_axi, v_min_axi) = tracker.first_min_volume.expect("axisymmetric minimum");
    let (t_max_axi, v_max_axi) = tracker.max_volume.unwrap();
    let (p_axi, tp_axi) = tracker.probe_peaks[0].unwrap();
    println!("axisymmetric: {stop:?}, max {v_max_axi:.5} at {t_max_axi:.5}, min {v_min_axi:.5} at {t_min_axi:.5}, top peak {p_axi:.4} at {tp_axi:.5}");

    let radius = resolve_str(&text).unwrap().scene.bodies[0]
        .geometry
        .meridian()
        .z[0];
    let mirrors = [Axis::X, Axis::Y].map(|axis| Mirror { axis, offset: 0.0 });
    {
        let (bubble_level, body_level, c) = (4, 10, 0.3);
        let mut scene = resolve_str(&text).unwrap().scene;
        scene.probes.clear();
        let mesh = TriangleMesh::octahedral_sphere(body_level, radius, [0.0; 3], &mirrors)
            .graded_toward_top([0.0; 3], c);
        scene.bodies = vec![Body {
            name: "sphere".into(),
            geometry: BodyShape::Surface(mesh),
            motion: Box::new(Fixed),
        }];
        let options = TriangulatedOptions {
            level: bubble_level,
            symmetry: vec![Axis::X, Axis::Y],
            quadrature: Default::default(),
            fit_radius: 2.0,
            curved: true,
        };
        let surface = Triangulated::new(&scene, options).unwrap();
        let mut sim = Simulation::with_discretisation(scene, surface).unwrap();
        let started = std::time::Instant::now();
        let mut top = TopPressure::default();
        let (stop, tracker) = drive(&mut sim, &mut top);
        let (t_max, v_max) = tracker.max_volume.unwrap_or_default();
        println!(
            "3D bubble {bubble_level} body {body_level} c {c}: {stop:?} after {:.1} s, max {v_max:.5} at {t_max:.5}, min {:?}, top peak {:?}, drift {:.2e}",
            started.elapsed().as_secs_f64(),
            tracker.first_min_volume,
            top.peak,
            tracker.max_energy_drift
        );
        assert!(stop.is_ok(), "{stop:?}");
        let (t_min, _) = tracker.first_min_volume.expect("3D minimum");
        let (p_top, _) = top.peak.expect("3D peak at the top");
        let close = |a: f64, b: f64, tol: f64| (a / b - 1.0).abs() < tol;
        assert!(
            close(t_max, t_max_axi, 5e-3),
            "t_max {t_max} against {t_max_axi}"
        );
        assert!(
            close(t_min, t_min_axi, 5e-3),
            "period {t_min} against {t_min_axi}"
        );
        assert!(close(p_top, p_axi, 3e-2), "peak {p_top} against {p_axi}");
    }
}
