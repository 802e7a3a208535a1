//! The seed paper's bubble above a fixed rigid sphere (`cases/sphere-1.5-fixed.toml`) in the
//! 3D boundary-element method against the axisymmetric one, on the same physics (issue 17,
//! acceptance 3): a quarter model, the sphere's nodes graded toward its top.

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

    let mut resolved = resolve_str(&text).unwrap();
    let scene = &mut resolved.scene;
    scene.probes.clear();
    let g = scene.bodies[0].geometry.meridian().clone();
    let radius = g.z[0];
    let mirrors = [Axis::X, Axis::Y].map(|axis| Mirror { axis, offset: 0.0 });
    for (bubble_level, body_level, c) in [(6, 12, 0.3), (4, 10, 0.3)] {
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
    }
}
