//! Pressure on body surfaces from the auxiliary BEM solve for the time derivative of the
//! potential.
//! - a rigid sphere translating with a prescribed acceleration in still liquid feels the
//!   added-mass force -(rho V / 2) a (classical potential-flow result, docs/REFERENCES.md s. 4);
//! - a sphere pulsating radially feels p(R) = P_o + rho (R R'' + 3/2 R'^2) on its surface
//!   (docs/REFERENCES.md s. 4).
//!
//! The bubble (radius 0.1) is held in equilibrium (P_g0 = P_o, no surface tension) 200 sphere
//! radii away, so that its response to the body's field is below 1e-6 P_o at the body.

use fluid_bem::bem::Wall;
use fluid_bem::dynamics::Simulation;
use fluid_bem::scene::*;
use std::f64::consts::PI;

/// The body alone in still liquid (the bubble in equilibrium far away), without gravity;
/// `bodies_3d` uses it too (the 3D method ignores the meridian's `segments`).
pub(crate) fn scene(body: Body, end_time: f64) -> Scene {
    Scene {
        bubble: BubbleSpec {
            initial_radius: 0.1,
            center_z: 200.0,
            strength: 1.0,
            polytropic_index: 1.4,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
            segments: 16,
            initial_potential: 0.0,
        },
        gravity: 0.0,
        wall: Wall::None,
        bodies: vec![body],
        probes: vec![],
        numerics: Numerics {
            dt_max: 0.02,
            ..Default::default()
        },
        end_time,
    }
}

#[test]
fn accelerating_sphere_feels_half_its_displaced_mass() {
    let a = 0.8; // acceleration, R_max / T^2
    let motion = PrescribedTranslation {
        times: vec![0.0, 1.0],
        velocities: vec![0.0, a],
    };
    let body = Body {
        name: "sphere".into(),
        geometry: BodyGeometry::sphere(0.0, 1.0, 32).into(),
        motion: Box::new(motion),
    };
    let mut sim = Simulation::new(scene(body, 0.3)).unwrap();
    let expected = -(2.0 * PI / 3.0) * a; // -(rho V / 2) a with V = 4 pi / 3
    let mut checked = 0;
    while sim.time() < 0.3 - 1e-12 {
        sim.step().unwrap();
        let f = sim.pressures().unwrap().forces_z[0];
        // velocity grows to 0.24 by the end: the Hessian term of the moving-surface condition
        // and the |grad phi|^2 pressure must cancel in the force (d'Alembert)
        assert!(
            ((f - expected) / expected).abs() < 5e-3,
            "t = {}: force {f}, expected {expected}",
            sim.time()
        );
        checked += 1;
    }
    assert!(checked > 3);
    let m = sim.added_mass_z().unwrap()[0];
    assert!((m / (2.0 * PI / 3.0) - 1.0).abs() < 5e-3, "added mass {m}");
}

/// Sphere of reference radius 1 at the origin with radius R(t) = 1 + A sin(w t), on a meridian
/// or a triangulated surface (`bodies_3d` uses it too).
#[derive(Debug)]
pub(crate) struct Pulsating {
    pub(crate) amplitude: f64,
    pub(crate) omega: f64,
}

impl Pulsating {
    pub(crate) fn radius(&self, t: f64) -> (f64, f64, f64) {
        let (a, w) = (self.amplitude, self.omega);
        (
            1.0 + a * (w * t).sin(),
            a * w * (w * t).cos(),
            -a * w * w * (w * t).sin(),
        )
    }
}

impl BodyMotion for Pulsating {
    fn kinematics(&self, t: f64, g: &BodyShape) -> SurfaceKinematics {
        let (r, rd, rdd) = self.radius(t);
        // the reference sphere is centred at the origin: every node moves along its position
        let x = g.coordinates();
        SurfaceKinematics {
            dimension: g.dimension(),
            position: x.iter().map(|x| x * r).collect(),
            velocity: x.iter().map(|x| x * rd).collect(),
            acceleration: x.iter().map(|x| x * rdd).collect(),
        }
    }
}

#[test]
fn pulsating_sphere_feels_the_rayleigh_pressure() {
    let motion = Pulsating {
        amplitude: 0.1,
        omega: 3.0,
    };
    let body = Body {
        name: "sphere".into(),
        geometry: BodyGeometry::sphere(0.0, 1.0, 32).into(),
        motion: Box::new(Pulsating {
            amplitude: 0.1,
            omega: 3.0,
        }),
    };
    let mut sim = Simulation::new(scene(body, 1.0)).unwrap();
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
    assert!(worst < 5e-3, "worst relative pressure error {worst}");
}
