//! Rigid bodies coupled on the fluid side, with the rigid body of `struct_fe::rigid` linked
//! in this process: a sphere released from rest in still liquid, a neutrally buoyant body, and
//! the added-mass stability of explicit and implicit coupling for light spheres, and the
//! added-mass-aware coupling (the fluid's added-mass operator in the structure's solve).

use fluid_bem::bem::Wall;
use fluid_bem::coupling::{
    coupled_step, Acceleration, CoupledBody, CouplingError, CouplingOptions, CouplingStats,
    InterfaceState, LinkError, Scheme, StructureLink, WindowMotion,
};
use fluid_bem::dynamics::Simulation;
use fluid_bem::scene::{Body, BodyGeometry, BubbleSpec, Numerics, Scene};
use struct_fe::rigid::{Dof, RigidBody, RigidBodySpec, RigidSurface};

/// Gravity in nondimensional form, rho g R / P_o.
const GRAVITY: f64 = 0.01;

/// The rigid body as a structure, nondimensional units (rho = P_o = R = 1).
struct RigidLink {
    body: RigidBody,
}

impl RigidLink {
    fn state(&self) -> InterfaceState {
        let b = &self.body;
        let n = b.spec.surface.node_count();
        let az = b.state.force_n[2] / b.spec.mass_kg + b.spec.gravity_m_s2[2];
        let pairs = |v: f64| (0..n).flat_map(|_| [0.0, v]).collect::<Vec<f64>>();
        InterfaceState {
            displacement: pairs(b.state.displacement_m[2]),
            velocity: pairs(b.state.velocity_m_s[2]),
            acceleration: Some(pairs(az)),
        }
    }
}

impl StructureLink for RigidLink {
    fn initialize(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        self.body
            .set_initial_load_with_added_mass(pressures, added_mass)
            .map_err(|e| e.to_string())?;
        Ok(self.state())
    }
    fn advance(
        &mut self,
        _step: u64,
        _t: f64,
        dt: f64,
        iteration: u32,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        if iteration == 0 {
            self.body.checkpoint();
        } else {
            self.body.restore();
        }
        self.body
            .advance_with_added_mass(dt, pressures, added_mass)
            .map_err(|e| e.to_string())?;
        Ok(self.state())
    }
    fn accepts_added_mass(&self) -> bool {
        true
    }
    fn accept(&mut self, _step: u64) -> Result<(), LinkError> {
        Ok(())
    }
    fn name(&self) -> String {
        "in-process rigid sphere".into()
    }
}

/// A free sphere of radius 1 at the origin with density ratio `density` to the liquid; the
/// bubble is a small one in equilibrium 200 radii away.
fn setup(density: f64) -> (Simulation, Vec<CoupledBody>) {
    setup_with(density, false)
}

/// [`setup`]; with `added_mass` the initial acceleration comes from the initial loads with the
/// liquid's added-mass operator (no coupling iteration needed to make it consistent).
fn setup_with(density: f64, added_mass: bool) -> (Simulation, Vec<CoupledBody>) {
    setup_linked(density, added_mass, |link| link)
}

/// [`setup_with`], the rigid body's link handed to the coupling through `wrap`.
fn setup_linked(
    density: f64,
    added_mass: bool,
    wrap: impl FnOnce(Box<dyn StructureLink>) -> Box<dyn StructureLink>,
) -> (Simulation, Vec<CoupledBody>) {
    let geometry = BodyGeometry::sphere(0.0, 1.0, 32);
    let rest = InterfaceState {
        displacement: vec![0.0; 2 * geometry.len()],
        velocity: vec![0.0; 2 * geometry.len()],
        acceleration: None,
    };
    let scene = Scene {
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
        gravity: GRAVITY,
        wall: Wall::None,
        bodies: vec![Body {
            name: "sphere".into(),
            geometry: geometry.clone().into(),
            motion: Box::new(WindowMotion {
                t0: 0.0,
                t1: 1.0,
                start: rest.clone(),
                end: rest,
            }),
        }],
        probes: vec![],
        numerics: Numerics {
            dt_max: 0.05,
            ..Default::default()
        },
        end_time: 10.0,
    };
    let sim = Simulation::new(scene).unwrap();
    // the mass is that of the faceted volume the structure integrates its loads over
    let surface = RigidSurface::Axisymmetric {
        nodes: geometry
            .r
            .iter()
            .zip(&geometry.z)
            .map(|(r, z)| [*r, *z])
            .collect(),
    };
    let mass = density * surface.volume();
    let spec = RigidBodySpec {
        mass_kg: mass,
        centre_of_mass_m: [0.0; 3],
        inertia_kg_m2: [
            [0.4 * mass, 0.0, 0.0],
            [0.0, 0.4 * mass, 0.0],
            [0.0, 0.0, 0.4 * mass],
        ],
        gravity_m_s2: [0.0, 0.0, -GRAVITY],
        dofs: [
            Dof::Fixed,
            Dof::Fixed,
            Dof::Free,
            Dof::Fixed,
            Dof::Fixed,
            Dof::Fixed,
        ],
        surface,
    };
    let mut body = RigidBody::new(spec).unwrap();
    let operator = added_mass.then(|| sim.added_mass_operator(0).unwrap());
    body.set_initial_load_with_added_mass(&sim.pressures().unwrap().bodies[0], operator.as_deref())
        .unwrap();
    let link = RigidLink { body };
    let a0 = link.state().acceleration;
    let coupled = CoupledBody::new(0, geometry.len(), wrap(Box::new(link)), a0);
    (sim, vec![coupled])
}

fn implicit_iqn() -> CouplingOptions {
    CouplingOptions {
        scheme: Scheme::Implicit(Acceleration::IqnIls {
            initial_omega: 0.1,
            reuse: 8,
        }),
        ..Default::default()
    }
}

/// a0 = (rho_f V - m) g / (m + rho_f V / 2) (docs/REFERENCES.md s. 7: +4.905, -3.924 and
/// -8.048 m/s^2 at 500, 2000 and 7850 kg/m^3 in water).
#[test]
fn sphere_released_from_rest_starts_with_the_added_mass_acceleration() {
    for density in [0.5, 2.0, 7.85] {
        let (mut sim, mut bodies) = setup(density);
        let mut stats = CouplingStats::default();
        for _ in 0..6 {
            coupled_step(&mut sim, &mut bodies, &implicit_iqn(), &mut stats).unwrap();
        }
        let a = bodies[0].state.acceleration.as_ref().unwrap()[1];
        let expected = (1.0 - density) * GRAVITY / (density + 0.5);
        println!("density {density}: a = {a:.6e}, expected {expected:.6e} (t = {:.2e}), {:.2} iterations per window", sim.time(), stats.mean_iterations());
        assert!(
            (a / expected - 1.0).abs() < 0.01,
            "density {density}: {a} vs {expected}"
        );
    }
}

#[test]
fn neutrally_buoyant_body_stays_at_rest() {
    let (mut sim, mut bodies) = setup(1.0);
    let mut stats = CouplingStats::default();
    for _ in 0..10 {
        coupled_step(&mut sim, &mut bodies, &implicit_iqn(), &mut stats).unwrap();
    }
    let v = bodies[0].state.velocity[1];
    let x = bodies[0].state.displacement[1];
    println!("neutral: v = {v:.3e}, x = {x:.3e} at t = {:.3}", sim.time());
    // at rest the pressure is hydrostatic, whose integral over the facets is exact: any motion
    // comes from the far bubble's field and round-off
    assert!(v.abs() < 1e-9 && x.abs() < 1e-9);
}

/// Added-mass ratios 1 (500 kg/m^3) and 5 (100 kg/m^3): explicit coupling diverges and says
/// so; implicit IQN-ILS converges (target under 6 iterations per window at ratio 5).
#[test]
fn explicit_coupling_diverges_and_iqn_ils_converges_for_light_spheres() {
    for density in [0.5, 0.1] {
        let (mut sim, mut bodies) = setup(density);
        let explicit = CouplingOptions {
            scheme: Scheme::Explicit,
            ..Default::default()
        };
        let mut stats = CouplingStats::default();
        let mut outcome = Ok(None);
        for _ in 0..400 {
            outcome = coupled_step(&mut sim, &mut bodies, &explicit, &mut stats);
            if outcome.is_err() {
                break;
            }
        }
        match &outcome {
            Err(e @ CouplingError::Diverged { .. }) => println!("density {density}: explicit: {e}"),
            other => panic!(
                "density {density}: explicit coupling should diverge, got {other:?} at t = {}",
                sim.time()
            ),
        }
        let (mut sim, mut bodies) = setup(density);
        let mut stats = CouplingStats::default();
        for _ in 0..40 {
            coupled_step(&mut sim, &mut bodies, &implicit_iqn(), &mut stats).unwrap();
        }
        let a = bodies[0].state.acceleration.as_ref().unwrap()[1];
        let expected = (1.0 - density) * GRAVITY / (density + 0.5);
        println!("density {density}: IQN-ILS {:.2} iterations per window (max {}), a = {a:.4e} ({expected:.4e})", stats.mean_iterations(), stats.max_iterations);
        assert!(stats.mean_iterations() < 6.0);
        assert!((a / expected - 1.0).abs() < 0.01);
    }
}

/// The fluid's added-mass operator, integrated by the rigid body's own load rule, is the
/// classical added mass of a sphere in unbounded liquid, rho V / 2 = (2 pi / 3) a^3 (the far
/// bubble, 200 radii away, changes it by about (a / d)^3).
#[test]
fn added_mass_operator_of_a_sphere_is_half_the_displaced_mass() {
    let (sim, _) = setup(1.0);
    let op = sim.added_mass_operator(0).unwrap();
    let geometry = BodyGeometry::sphere(0.0, 1.0, 32);
    let surface = RigidSurface::Axisymmetric {
        nodes: geometry
            .r
            .iter()
            .zip(&geometry.z)
            .map(|(r, z)| [*r, *z])
            .collect(),
    };
    let volume = surface.volume();
    let body = RigidBody::new(RigidBodySpec {
        mass_kg: 1.0,
        centre_of_mass_m: [0.0; 3],
        inertia_kg_m2: [[0.4, 0.0, 0.0], [0.0, 0.4, 0.0], [0.0, 0.0, 0.4]],
        gravity_m_s2: [0.0; 3],
        dofs: std::array::from_fn(|d| if d == 2 { Dof::Free } else { Dof::Fixed }),
        surface,
    })
    .unwrap();
    let m_add = body.added_mass_matrix(&op).unwrap();
    let exact = 2.0 * std::f64::consts::PI / 3.0;
    println!(
        "added mass {:.6} (rho V / 2 = {exact:.6}, faceted volume / 2 = {:.6}); the fluid's own added_mass_z {:.6}",
        m_add[2][2],
        0.5 * volume,
        sim.added_mass_z().unwrap()[0]
    );
    assert!((m_add[2][2] / exact - 1.0).abs() < 0.01);
    // agrees with the fluid's own force integration of the same solve
    let own = sim.added_mass_z().unwrap()[0];
    assert!((m_add[2][2] / own - 1.0).abs() < 0.01);
    // only the axial translation exists in axisymmetry
    assert_eq!(m_add[0][0], 0.0);
    assert_eq!(m_add[1][2], 0.0);
}

/// Added-mass-aware coupling at added-mass ratios 1 and 5: with one exchange per window
/// (explicit) it is stable where plain explicit coupling diverges, and implicit iterations
/// with the operator converge in two exchanges (the second confirms the first); the
/// acceleration is the analytic one, and with the operator it is right from t = 0.
#[test]
fn added_mass_coupling_is_stable_for_light_spheres() {
    for density in [0.5, 0.1] {
        let expected = (1.0 - density) * GRAVITY / (density + 0.5);
        let (_, bodies) = setup_with(density, true);
        let a0 = bodies[0].state.acceleration.as_ref().unwrap()[1];
        println!("density {density}: a(0) = {a0:.5e} with the operator ({expected:.5e})");
        assert!((a0 / expected - 1.0).abs() < 0.01);
        for (label, scheme) in [
            ("explicit", Scheme::Explicit),
            (
                "implicit",
                Scheme::Implicit(Acceleration::Constant { omega: 1.0 }),
            ),
        ] {
            let (mut s2, mut b2) = setup_with(density, true);
            let opts = CouplingOptions {
                scheme,
                added_mass: true,
                ..Default::default()
            };
            let mut stats = CouplingStats::default();
            for _ in 0..60 {
                coupled_step(&mut s2, &mut b2, &opts, &mut stats).unwrap();
            }
            let a = b2[0].state.acceleration.as_ref().unwrap()[1];
            let v = b2[0].state.velocity[1];
            println!(
                "density {density}: added-mass {label}: {:.2} exchanges per window (max {}), a = {a:.5e} ({expected:.5e}), v = {v:.5e} ({:.5e}) at t = {:.3}",
                stats.mean_iterations(),
                stats.max_iterations,
                expected * s2.time(),
                s2.time()
            );
            assert!(
                (a / expected - 1.0).abs() < 0.01,
                "{label}: {a} vs {expected}"
            );
            assert!((v / (expected * s2.time()) - 1.0).abs() < 0.01);
            if label == "implicit" {
                assert!(
                    stats.mean_iterations() <= 2.5,
                    "{label}: {:.2}",
                    stats.mean_iterations()
                );
            }
        }
    }
}

/// A structure that cannot be brought to a fixed point in a window longer than `dt_limit`:
/// there it adds to the inner structure's answer a displacement that grows with every
/// exchange (no fixed point), below it it is the inner structure.
struct StubbornAboveLimit {
    inner: Box<dyn StructureLink>,
    dt_limit: f64,
}

impl StructureLink for StubbornAboveLimit {
    fn initialize(&mut self, p: &[f64], s: Option<&[f64]>) -> Result<InterfaceState, LinkError> {
        self.inner.initialize(p, s)
    }
    fn advance(
        &mut self,
        step: u64,
        t: f64,
        dt: f64,
        exchange: u32,
        p: &[f64],
        s: Option<&[f64]>,
    ) -> Result<InterfaceState, LinkError> {
        let mut out = self.inner.advance(step, t, dt, exchange, p, s)?;
        if dt > self.dt_limit {
            for u in &mut out.displacement {
                *u += 1e-3 * f64::from(exchange + 1);
            }
        }
        Ok(out)
    }
    fn accepts_added_mass(&self) -> bool {
        true
    }
    fn accept(&mut self, step: u64) -> Result<(), LinkError> {
        self.inner.accept(step)
    }
    fn name(&self) -> String {
        "stubborn rigid sphere".into()
    }
}

/// A window whose coupling does not converge is tried again with half the step
/// (`non_convergence_retries` times) before the run stops with `NotConverged`.
#[test]
fn a_window_that_does_not_converge_is_retried_with_half_the_step() {
    let opts = |retries: u32| CouplingOptions {
        max_iterations: 5,
        non_convergence_retries: retries,
        ..implicit_iqn()
    };
    for retries in [1, 2] {
        let dt0 = setup(2.0).0.proposed_dt();
        // converges at a quarter of the proposed step: two halvings
        let (mut sim, mut bodies) = setup_linked(2.0, false, |inner| {
            Box::new(StubbornAboveLimit {
                inner,
                dt_limit: 0.3 * dt0,
            })
        });
        let mut stats = CouplingStats::default();
        let outcome = coupled_step(&mut sim, &mut bodies, &opts(retries), &mut stats);
        println!(
            "retries {retries}: {outcome:?}, t = {:.4e} (dt0 {dt0:.4e}), rejected {}",
            sim.time(),
            sim.rejected_steps
        );
        if retries == 1 {
            match outcome {
                Err(CouplingError::NotConverged {
                    iterations: 5,
                    retries: 1,
                    ..
                }) => {}
                other => panic!("one retry is not enough: {other:?}"),
            }
            assert_eq!(sim.time(), 0.0, "nothing was committed");
        } else {
            assert!(outcome.is_ok(), "{outcome:?}");
            approx::assert_relative_eq!(sim.time(), 0.25 * dt0, max_relative = 1e-12);
            assert_eq!(sim.rejected_steps, 2);
            assert_eq!(stats.non_convergence_retries, 2);
            // the next window starts no longer than the one that converged
            assert!(sim.proposed_dt() <= 0.25 * dt0 * (1.0 + 1e-12));
        }
    }
}
