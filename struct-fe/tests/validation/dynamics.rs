//! Time integration. Formulas and reference values: docs/REFERENCES.md s. 8 (Newmark energy
//! conservation, HHT and generalised-alpha parameters and spectral radius, Rayleigh damping
//! ratio).

use crate::common::*;
use nalgebra::Matrix3;
use struct_fe::dynamics::{step, EquationKinematics, SecondOrderSystem};
use struct_fe::*;

/// A single-DOF system m a + c v + k u = f, solved through the same stepping code.
struct Sdof {
    m: f64,
    c: f64,
    k: f64,
}

impl SecondOrderSystem for Sdof {
    fn size(&self) -> usize {
        1
    }
    fn mul_mass(&self, x: &[f64], y: &mut [f64]) {
        y[0] = self.m * x[0]
    }
    fn mul_damping(&self, x: &[f64], y: &mut [f64]) {
        y[0] = self.c * x[0]
    }
    fn mul_stiffness(&self, x: &[f64], y: &mut [f64]) {
        y[0] = self.k * x[0]
    }
    fn solve_effective(&mut self, _dt: f64, c: [f64; 3], rhs: &mut [f64]) -> Result<()> {
        rhs[0] /= c[0] * self.m + c[1] * self.c + c[2] * self.k;
        Ok(())
    }
}

/// Spectral radius of the one-step amplification matrix of (u, v, a) at Omega = omega dt.
fn spectral_radius(scheme: TimeScheme, omega_dt: f64) -> f64 {
    let p = scheme.parameters().unwrap();
    let mut sys = Sdof {
        m: 1.0,
        c: 0.0,
        k: omega_dt * omega_dt,
    };
    let mut a = Matrix3::zeros();
    for j in 0..3 {
        let mut e = [0.0; 3];
        e[j] = 1.0;
        let s0 = EquationKinematics {
            u: vec![e[0]],
            v: vec![e[1]],
            a: vec![e[2]],
        };
        let s1 = step(&mut sys, &p, 1.0, &s0, &[0.0], &[0.0]).unwrap();
        a[(0, j)] = s1.u[0];
        a[(1, j)] = s1.v[0];
        a[(2, j)] = s1.a[0];
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[test]
fn spectral_radius_at_high_frequency_is_the_requested_one() {
    // Chung & Hulbert 1993: rho(Omega -> infinity) = rho_inf; HHT: rho_inf = (1 + alpha)/(1 - alpha);
    // average acceleration: rho = 1 at every Omega.
    for rho_inf in [0.0, 0.3, 0.6, 0.8, 0.9, 1.0] {
        let r = spectral_radius(TimeScheme::GeneralizedAlpha { rho_inf }, 1e7);
        println!("generalised-alpha rho_inf = {rho_inf}: spectral radius at Omega = 1e7: {r:.6}");
        assert!((r - rho_inf).abs() < 1e-4, "{r} vs {rho_inf}");
        // well-resolved modes are nearly undamped (second-order accuracy)
        let low = spectral_radius(TimeScheme::GeneralizedAlpha { rho_inf }, 0.05);
        assert!(low > 1.0 - 1e-4, "low-frequency radius {low}");
    }
    for alpha in [-1.0 / 3.0, -0.1, 0.0] {
        let r = spectral_radius(TimeScheme::Hht { alpha }, 1e7);
        let expected = (1.0 + alpha) / (1.0 - alpha);
        println!("HHT alpha = {alpha:.4}: spectral radius {r:.6}, expected {expected:.6}");
        assert!((r - expected).abs() < 1e-4);
    }
    for omega_dt in [0.1, 1.0, 10.0, 1e4] {
        let r = spectral_radius(TimeScheme::AverageAcceleration, omega_dt);
        assert!(
            (r - 1.0).abs() < 1e-12,
            "average acceleration radius {r} at {omega_dt}"
        );
    }
    assert!(TimeScheme::GeneralizedAlpha { rho_inf: 1.5 }
        .parameters()
        .is_err());
    assert!(TimeScheme::Hht { alpha: -0.5 }.parameters().is_err());
}

fn plate_with_damping(alpha: f64, beta: f64) -> Model {
    let mesh = PlateMesh::simple(1.0, 1.0 / 80.0, 20, 1)
        .generate()
        .unwrap();
    let mat = Material::isotropic("steel", STEEL_E_PA, 0.3, STEEL_RHO).with_rayleigh(alpha, beta);
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.supports = vec![Support::clamp("edge")];
    spec.wetted_group = Some("top".into());
    Model::new(spec).unwrap()
}

/// Runs average acceleration undamped and unloaded from a mix of three modes (and a rigid
/// axial velocity on free parts), with the step size changed every 20 steps; returns the
/// largest |E - E0| / E0 and the number of refactorisations.
fn energy_drift(model: Model, first_mode: usize) -> (f64, usize) {
    let modes = natural_modes(&model, first_mode + 3).unwrap();
    let m = &modes[first_mode..];
    let u0: Vec<f64> = (0..model.equations())
        .map(|i| 1e-3 * m[0].shape[i] + 5e-4 * m[1].shape[i] - 2e-4 * m[2].shape[i])
        .collect();
    let v0: Vec<f64> = (0..model.equations())
        .map(|i| {
            if first_mode > 0 {
                0.1 * modes[0].shape[i]
            } else {
                0.0
            }
        })
        .collect();
    let (nodal_u, nodal_v) = (model.expand(&u0), model.expand(&v0));
    let n_wet = model.wetted.nodes_rz_m.len();
    let period = 2.0 * std::f64::consts::PI / m[0].omega_rad_s;
    let mut s = TransientSolver::new(
        model,
        TimeScheme::AverageAcceleration,
        &vec![0.0; n_wet],
        InitialState::Given {
            displacement_m: nodal_u,
            velocity_m_s: nodal_v,
        },
    )
    .unwrap();
    let e0 = s.energy().initial_j;
    let p = vec![0.0; n_wet];
    let mut worst: f64 = 0.0;
    for k in 0..300 {
        // the caller picks dt every step: 20 steps of each size
        let dt = period / 40.0 * (1.0 + 0.5 * ((k / 20) % 3) as f64);
        s.advance(dt, &p).unwrap();
        let e = s.energy();
        worst = worst.max(((e.kinetic_j + e.strain_j) - e0).abs() / e0);
    }
    (worst, s.refactorisations())
}

#[test]
fn average_acceleration_conserves_energy_with_variable_steps() {
    // Undamped, unloaded: (1/2) v'Mv + (1/2) u'Ku is conserved exactly (docs/REFERENCES.md
    // s. 8), i.e. to the round-off of evaluating u'Ku, about eps times the condition number of
    // K.
    // Thick free sphere (b/a = 2, 8 x 4 elements, condition number ~1e3): 1e-12.
    let mesh = SphereMesh {
        inner_radius_m: 1.0,
        outer_radius_m: 2.0,
        circumferential_elements: 8,
        thickness_elements: 4,
        centre_z_m: 0.0,
    }
    .generate()
    .unwrap();
    let mut spec = ModelSpec::new(
        mesh,
        vec![Material::isotropic("steel", STEEL_E_PA, 0.3, STEEL_RHO)],
    );
    spec.wetted_group = Some("outer".into());
    let (drift, refactorisations) = energy_drift(Model::new(spec).unwrap(), 1);
    println!("average acceleration, thick free sphere, 300 steps, 3 step sizes: max |E - E0| / E0 = {drift:.3e}; {refactorisations} refactorisations");
    assert!(drift < 1e-12);
    // refactorised only when dt changed: 300 / 20 = 15 step sizes in turn
    assert_eq!(refactorisations, 15);
    // Thin clamped plate (a/h = 80, 20 x 1, condition number ~1e7): the floor is ~1e-10.
    let (drift, _) = energy_drift(plate_with_damping(0.0, 0.0), 0);
    println!("average acceleration, clamped plate a/h = 80: max |E - E0| / E0 = {drift:.3e}");
    assert!(drift < 1e-8);
}

/// Modal coordinate q = phi' M u of the current displacement.
fn modal_coordinate(s: &TransientSolver, phi: &[f64]) -> f64 {
    let m = s.model();
    let mut mphi = vec![0.0; phi.len()];
    m.pattern.mul(&m.mass, phi, &mut mphi);
    s.kinematics().u.iter().zip(&mphi).map(|(a, b)| a * b).sum()
}

#[test]
fn rayleigh_damping_ratio_on_a_single_mode() {
    // zeta(omega) = alpha / (2 omega) + beta omega / 2 (docs/REFERENCES.md s. 8).
    let omega1 = natural_modes(&plate_with_damping(0.0, 0.0), 1).unwrap()[0].omega_rad_s;
    let (alpha, beta) = (0.02 * omega1, 0.01 / omega1);
    let zeta_expected = alpha / (2.0 * omega1) + beta * omega1 / 2.0; // 0.015
    let model = plate_with_damping(alpha, beta);
    let mode = natural_modes(&model, 1).unwrap().remove(0);
    let nodal = model.expand(&mode.shape.iter().map(|x| 1e-3 * x).collect::<Vec<_>>());
    let n_wet = model.wetted.nodes_rz_m.len();
    let mut s = TransientSolver::new(
        model,
        TimeScheme::AverageAcceleration,
        &vec![0.0; n_wet],
        InitialState::Given {
            displacement_m: nodal.clone(),
            velocity_m_s: vec![[0.0; 2]; nodal.len()],
        },
    )
    .unwrap();
    let steps_per_period = 200;
    let dt = 2.0 * std::f64::consts::PI / mode.omega_rad_s / steps_per_period as f64;
    let p = vec![0.0; n_wet];
    let mut q = vec![modal_coordinate(&s, &mode.shape)];
    for _ in 0..(8 * steps_per_period) {
        s.advance(dt, &p).unwrap();
        q.push(modal_coordinate(&s, &mode.shape));
    }
    // positive peaks by parabolic interpolation
    let mut peaks = Vec::new();
    for i in 1..q.len() - 1 {
        if q[i] > q[i - 1] && q[i] >= q[i + 1] && q[i] > 0.0 {
            let (a, b, c) = (q[i - 1], q[i], q[i + 1]);
            let denom = a - 2.0 * b + c;
            let x = 0.5 * (a - c) / denom;
            peaks.push(b - 0.25 * (a - c) * x);
        }
    }
    let n = peaks.len() - 1;
    let delta = (peaks[0] / peaks[n]).ln() / n as f64;
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    println!("Rayleigh damping: zeta measured {zeta:.6}, expected {zeta_expected:.6} over {n} periods, ratio {:.5}", zeta / zeta_expected);
    assert!((zeta / zeta_expected - 1.0).abs() < 0.01);
    let e = s.energy();
    // the bookkeeping closes: kinetic + strain + dissipation = initial (average acceleration)
    println!(
        "energy: initial {:.6e} J, kinetic {:.3e}, strain {:.3e}, dissipated {:.6e}, residual {:.2e}",
        e.initial_j, e.kinetic_j, e.strain_j, e.damping_dissipation_j, e.residual_j()
    );
    assert!(e.residual_j().abs() < 1e-10 * e.initial_j);
    assert!(e.damping_dissipation_j > 0.5 * e.initial_j);
}

fn free_sphere(alpha: f64, beta: f64) -> Model {
    let mesh = SphereMesh {
        inner_radius_m: 0.95,
        outer_radius_m: 1.0,
        circumferential_elements: 16,
        thickness_elements: 1,
        centre_z_m: 0.0,
    }
    .generate()
    .unwrap();
    let mat = Material::isotropic("steel", STEEL_E_PA, 0.3, STEEL_RHO).with_rayleigh(alpha, beta);
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.wetted_group = Some("outer".into());
    spec.constant_pressures = vec![EdgePressure {
        group: "inner".into(),
        pressure_pa: 1e5,
    }];
    Model::new(spec).unwrap()
}

#[test]
fn mass_damping_never_damps_free_rigid_translation() {
    // A free sphere with strong mass-proportional damping, moving rigidly along z at 1 m/s
    // while breathing: the translation keeps its momentum (C' phi = 0, see model docs), the
    // breathing decays.
    let model = free_sphere(500.0, 1e-6);
    assert_eq!(model.free_parts.len(), 1);
    let n_wet = model.wetted.nodes_rz_m.len();
    let nn = model.mesh.nodes_rz_m.len();
    let vel: Vec<[f64; 2]> = model
        .mesh
        .nodes_rz_m
        .iter()
        .map(|x| {
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            [0.1 * x[0] / r, 1.0 + 0.1 * x[1] / r]
        })
        .collect();
    let phi = model.rigid_mode(&model.free_parts[0]);
    let mass = model.free_parts[0].mass_kg;
    // ambient 1e5 Pa outside and inside: balanced
    let p = vec![1e5; n_wet];
    let mut s = TransientSolver::new(
        model,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
        &p,
        InitialState::Given {
            displacement_m: vec![[0.0; 2]; nn],
            velocity_m_s: vel,
        },
    )
    .unwrap();
    let momentum = |s: &TransientSolver| {
        let m = s.model();
        let mut mv = vec![0.0; phi.len()];
        m.pattern.mul(&m.mass, &s.kinematics().v, &mut mv);
        mv.iter().zip(&phi).map(|(a, b)| a * b).sum::<f64>() / mass
    };
    let v0 = momentum(&s);
    let ke0 = s.energy().kinetic_j;
    for _ in 0..400 {
        s.advance(2e-5, &p).unwrap();
    }
    let v1 = momentum(&s);
    let e = s.energy();
    println!("free sphere: rigid velocity {v0:.12} -> {v1:.12} m/s; kinetic {ke0:.4e} -> {:.4e} J; dissipated {:.4e} J", e.kinetic_j, e.damping_dissipation_j);
    assert!((v1 - v0).abs() < 1e-10);
    // translation kinetic energy (1/2) m v^2 remains; the breathing part is damped away
    let ke_rigid = 0.5 * mass * v0 * v0;
    assert!(e.kinetic_j + e.strain_j < ke_rigid * 1.001 && e.kinetic_j > 0.999 * ke_rigid);
    assert!(e.damping_dissipation_j > 0.5 * (ke0 - ke_rigid));
}

#[test]
fn static_preload_is_an_equilibrium_and_sudden_load_overshoots() {
    // Interior at 1e5 Pa (constant), exterior wetted pressure 0: starting from static
    // equilibrium under that load, the structure stays at rest; starting from rest the
    // consistent initial acceleration drives a breathing oscillation about the static state
    // (peak close to twice the static displacement).
    let model = free_sphere(0.0, 0.0);
    let n_wet = model.wetted.nodes_rz_m.len();
    let p = vec![0.0; n_wet];
    let outer = model.wetted.structure_nodes.clone();
    let radial_mean = |s: &TransientSolver| {
        let d = s.probe_displacements_m(&outer);
        let x = &s.model().mesh.nodes_rz_m;
        outer
            .iter()
            .zip(&d)
            .map(|(&n, u)| (u[0] * x[n][0] + u[1] * x[n][1]) / (x[n][0].hypot(x[n][1])))
            .sum::<f64>()
            / outer.len() as f64
    };
    let mut eq = TransientSolver::new(
        free_sphere(0.0, 0.0),
        TimeScheme::AverageAcceleration,
        &p,
        InitialState::StaticEquilibrium,
    )
    .unwrap();
    let u_static = radial_mean(&eq);
    // thin-shell membrane estimate u = p a^2 (1 - nu) / (2 E h) at a = 0.975 m, h = 0.05 m
    let estimate = 1e5 * 0.975f64.powi(2) * 0.7 / (2.0 * STEEL_E_PA * 0.05);
    println!("static preload: mean radial displacement {u_static:.6e} m (membrane estimate {estimate:.6e} m)");
    assert!((u_static / estimate - 1.0).abs() < 0.05);
    for _ in 0..50 {
        eq.advance(1e-5, &p).unwrap();
    }
    let drift = (radial_mean(&eq) - u_static).abs();
    println!("static equilibrium start: drift after 50 steps {drift:.2e} m");
    assert!(drift < 1e-9 * u_static);
    let mut rest = TransientSolver::new(
        model,
        TimeScheme::AverageAcceleration,
        &p,
        InitialState::Rest,
    )
    .unwrap();
    let mut peak: f64 = 0.0;
    // breathing period about 0.72 ms; 1e-6 s steps over one period
    for _ in 0..750 {
        rest.advance(1e-6, &p).unwrap();
        peak = peak.max(radial_mean(&rest));
    }
    println!(
        "sudden load from rest: peak mean radial displacement {peak:.6e} m = {:.4} x static",
        peak / u_static
    );
    // exactly 2 for a single mode; the interior pressure also excites the (much faster)
    // thickness modes, which shift the peak by about 1 %.
    assert!((peak / u_static - 2.0).abs() < 0.03);
    // energy: work of the constant load equals kinetic + strain (average acceleration)
    let e = rest.energy();
    assert!(e.residual_j().abs() < 1e-9 * e.external_work_j);
}

#[test]
fn checkpoint_and_restore_repeat_a_step_exactly() {
    let model = plate_with_damping(1.0, 1e-5);
    let n_wet = model.wetted.nodes_rz_m.len();
    let mut s = TransientSolver::new(
        model,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
        &vec![0.0; n_wet],
        InitialState::Rest,
    )
    .unwrap();
    assert!(matches!(s.restore(), Err(StructError::NoCheckpoint)));
    s.advance(1e-4, &vec![1e3; n_wet]).unwrap();
    s.checkpoint();
    let a = s.advance(1e-4, &vec![2e3; n_wet]).unwrap();
    s.restore().unwrap();
    let b = s.advance(1e-4, &vec![2e3; n_wet]).unwrap();
    assert_eq!(a, b);
    assert!(matches!(
        s.advance(0.0, &vec![0.0; n_wet]),
        Err(StructError::InvalidTimeStep(_))
    ));
    assert!(matches!(
        s.advance(1e-4, &[0.0]),
        Err(StructError::PressureLength { .. })
    ));
}
