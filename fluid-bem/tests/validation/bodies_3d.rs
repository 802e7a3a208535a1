//! Bodies in the 3D boundary-element method (issue 17, acceptance 4): the pressure on a body
//! from the phi_t solve against the classical potential-flow results of docs/REFERENCES.md
//! s. 4, as `body_pressure` checks them for the axisymmetric method:
//! - a rigid sphere translating with a prescribed acceleration in still liquid feels the
//!   added-mass force -(rho V / 2) a, its added mass is rho V / 2 (Lamb, Hydrodynamics,
//!   s. 92), and its 6 x 6 rigid-body added-mass matrix is rho V / 2 on the translations and
//!   zero elsewhere (a sphere turning about its centre moves no liquid);
//! - a sphere pulsating radially feels p(R) = P_o + rho (R R'' + 3/2 R'^2), which exercises
//!   the Hessian and normal-rate terms of the moving-surface condition on phi_t.
//!
//! The bubble (radius 0.1) is held in equilibrium (P_g0 = P_o, no surface tension) 200 sphere
//! radii away, so that its response to the body's field is below 1e-6 P_o at the body.

use fluid_bem::scene::*;
use fluid_bem::triangulated::mesh::TriangleMesh;
use fluid_bem::triangulated::symmetry::{Axis, Mirror};
use fluid_bem::triangulated::{Triangulated, TriangulatedOptions};
use fluid_bem::Simulation;
use std::f64::consts::PI;

use super::body_pressure::{scene, Pulsating};

/// The unit sphere about the origin, as the part the symmetry planes `symmetry` keep.
fn unit_sphere(level: usize, symmetry: &[Axis]) -> BodyShape {
    let mirrors: Vec<Mirror> = symmetry
        .iter()
        .map(|&axis| Mirror { axis, offset: 0.0 })
        .collect();
    BodyShape::Surface(TriangleMesh::octahedral_sphere(
        level, 1.0, [0.0; 3], &mirrors,
    ))
}

fn simulation(body: Body, end_time: f64, symmetry: &[Axis]) -> Simulation<Triangulated> {
    let scene = scene(body, end_time);
    let options = TriangulatedOptions {
        level: 2,
        symmetry: symmetry.to_vec(),
        quadrature: Default::default(),
        fit_radius: 2.0,
        curved: true,
    };
    let surface = Triangulated::new(&scene, options).unwrap();
    Simulation::with_discretisation(scene, surface).unwrap()
}

#[test]
fn an_accelerating_sphere_feels_half_its_displaced_mass_in_3d() {
    let a = 0.8; // acceleration, R_max / T^2
    let expected_mass = 2.0 * PI / 3.0; // rho V / 2, V = 4 pi / 3
                                        // the added mass at levels 4, 8, 12 and 16 (quarter model): 0.952, 0.9872, 0.9942,
                                        // 0.9967 of rho V / 2: second order in the edge; level 12 is the coarsest within 1 %
    for symmetry in [vec![], vec![Axis::X, Axis::Y]] {
        let body = Body {
            name: "sphere".into(),
            geometry: unit_sphere(12, &symmetry),
            motion: Box::new(PrescribedTranslation {
                times: vec![0.0, 1.0],
                velocities: vec![0.0, a],
            }),
        };
        // the full model (578 body nodes) for a few steps, the quarter model to a velocity of
        // 0.24
        let end = if symmetry.is_empty() { 0.05 } else { 0.3 };
        let mut sim = simulation(body, end, &symmetry);
        let mut checked = 0;
        while sim.time() < end - 1e-12 {
            sim.step().unwrap();
            let f = sim.pressures().unwrap().forces_z[0];
            // the velocity grows to 0.24: the Hessian term of the moving-surface condition
            // and the |grad phi|^2 pressure must cancel in the force (d'Alembert)
            assert!(
                (f / (-expected_mass * a) - 1.0).abs() < 1e-2,
                "symmetry {symmetry:?}, t = {}: force {f}, expected {}",
                sim.time(),
                -expected_mass * a
            );
            checked += 1;
        }
        assert!(checked > 3);
        let m = sim.added_mass_z().unwrap()[0];
        assert!(
            (m / expected_mass - 1.0).abs() < 1e-2,
            "symmetry {symmetry:?}: added mass {m}, expected {expected_mass}"
        );
    }
}

#[test]
fn a_spheres_rigid_body_added_mass_matrix_is_half_its_displaced_mass_on_the_translations() {
    let body = Body {
        name: "sphere".into(),
        geometry: unit_sphere(8, &[]),
        motion: Box::new(Fixed),
    };
    let sim = simulation(body, 0.1, &[]);
    let m = sim
        .discretisation()
        .rigid_added_mass(sim.snapshot(), 0, [0.0; 3])
        .expect("a full model");
    let expected = 2.0 * PI / 3.0;
    for (i, row) in m.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let exact = if i == j && i < 3 { expected } else { 0.0 };
            // within 2 % of the translational added mass (the tolerance)
            assert!(
                (v - exact).abs() < 2e-2 * expected,
                "M[{i}][{j}] = {v}, expected {exact}: {m:?}"
            );
        }
    }
    let symmetric = (0..6).all(|i| (0..6).all(|j| (m[i][j] - m[j][i]).abs() < 1e-2 * expected));
    assert!(symmetric, "the added-mass matrix is symmetric: {m:?}");
}

#[test]
fn a_pulsating_sphere_feels_the_rayleigh_pressure_in_3d() {
    let motion = Pulsating {
        amplitude: 0.1,
        omega: 3.0,
    };
    // the worst nodal error of the first step at levels 8, 12 and 16 (quarter model): 3.8e-2,
    // 6.5e-3, 2.0e-3, from the curvature of the local fits (a quartic over 3 edges); level 12
    // is the coarsest within 1 %
    let symmetry = [Axis::X, Axis::Y];
    let body = Body {
        name: "sphere".into(),
        geometry: unit_sphere(12, &symmetry),
        motion: Box::new(Pulsating {
            amplitude: 0.1,
            omega: 3.0,
        }),
    };
    let mut sim = simulation(body, 1.0, &symmetry);
    let mut worst: f64 = 0.0;
    while sim.time() < 1.0 - 1e-12 {
        sim.step().unwrap();
        let (r, rd, rdd) = motion.radius(sim.time());
        let exact = 1.0 + r * rdd + 1.5 * rd * rd;
        for p in sim.pressures().unwrap().bodies[0].iter() {
            // relative to the dynamic part of the pressure, which reaches 0.9 P_o here
            worst = worst.max((p - exact).abs() / (exact - 1.0).abs().max(0.1));
        }
    }
    assert!(worst < 1e-2, "worst relative pressure error {worst}");
}

#[test]
fn a_body_mesh_that_is_open_inside_out_or_too_coarse_to_fit_is_refused_naming_the_body() {
    let mut open = TriangleMesh::octahedral_sphere(4, 1.0, [0.0; 3], &[]);
    open.triangles.pop();
    let mut inside_out = TriangleMesh::octahedral_sphere(4, 1.0, [0.0; 3], &[]);
    for t in &mut inside_out.triangles {
        t.swap(1, 2);
    }
    // closed and oriented, but each node has three neighbours: too few to fit
    let tetrahedron = TriangleMesh {
        nodes: vec![
            [0.0, 0.0, 1.0],
            [0.94, 0.0, -0.33],
            [-0.47, 0.82, -0.33],
            [-0.47, -0.82, -0.33],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
    };
    for (mesh, why) in [
        (open, "not closed"),
        (inside_out, "counter-clockwise"),
        (
            tetrahedron,
            "node 0: the nodes about it do not determine a quadratic surface",
        ),
    ] {
        let body = Body {
            name: "hull".into(),
            geometry: BodyShape::Surface(mesh),
            motion: Box::new(Fixed),
        };
        let scene = scene(body, 0.1);
        let options = TriangulatedOptions {
            level: 2,
            symmetry: vec![],
            quadrature: Default::default(),
            fit_radius: 2.0,
            curved: true,
        };
        let err = Triangulated::new(&scene, options).unwrap_err().to_string();
        assert!(err.contains("body 'hull'") && err.contains(why), "{err}");
    }
}
