//! The shells through the implicit integrators (issue 18, acceptance 3, first half): a clamped
//! steel plate of MITC4 quadrilaterals and of MITC3 triangles, its stiffness and consistent
//! mass (rotary inertia included) stepped by `struct_fe::dynamics::step`, the stepping code of
//! the axisymmetric model. Undamped and unloaded, average acceleration conserves
//! `(1/2) v'Mv + (1/2) u'Ku` exactly (docs/REFERENCES.md s. 8) whatever the steps, so the
//! drift is round-off, as for the axisymmetric element (`dynamics.rs`). Then the sparse
//! `shell::transient::ShellTransient`: per-material Rayleigh damping decaying a mode at
//! `alpha/2 + beta omega^2/2`, and generalised-alpha's amplification factor of the plate's
//! highest mode against the set rho_inf.

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use struct_fe::dynamics::{step, EquationKinematics, SchemeParameters, SecondOrderSystem};
use struct_fe::shell::mesh::rectangular_plate;
use struct_fe::shell::transient::{ShellInitialState, ShellTransient, WettedFace, WettedSide};
use struct_fe::shell::{
    ShellMaterial, ShellModel, ShellOptions, ShellSection, SplitKind, Supports,
};
use struct_fe::{Result, TimeScheme};

/// An LU factor of `c_m M + c_k K` with the `dt` and coefficients it was formed for.
type Factor = (
    f64,
    [f64; 3],
    nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
);

/// The free-free part of a shell model's dense matrices, as the stepping code sees it.
struct DenseShell {
    m: DMatrix<f64>,
    k: DMatrix<f64>,
    /// The factorised effective matrix and the step and coefficients it is for.
    factor: Option<Factor>,
}

impl SecondOrderSystem for DenseShell {
    fn size(&self) -> usize {
        self.m.nrows()
    }
    fn mul_mass(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice((&self.m * DVector::from_column_slice(x)).as_slice());
    }
    fn mul_damping(&self, _: &[f64], y: &mut [f64]) {
        y.fill(0.0);
    }
    fn mul_stiffness(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice((&self.k * DVector::from_column_slice(x)).as_slice());
    }
    fn solve_effective(&mut self, dt: f64, c: [f64; 3], rhs: &mut [f64]) -> Result<()> {
        let stale = !matches!(&self.factor, Some((d, cc, _)) if *d == dt && *cc == c);
        if stale {
            let a = &self.m * c[0] + &self.k * c[2];
            self.factor = Some((dt, c, a.lu()));
        }
        let (_, _, lu) = self.factor.as_ref().unwrap();
        let x = lu.solve(&DVector::from_column_slice(rhs)).unwrap();
        rhs.copy_from_slice(x.as_slice());
        Ok(())
    }
}

/// A 0.6 x 0.4 m steel plate 8 mm thick, clamped all round, on `nx x ny` cells: its model,
/// the clamped nodes' supports, and the free equations (every DOF of an interior node).
fn clamped_plate(split: SplitKind) -> (ShellModel, Supports, Vec<usize>) {
    let mesh = rectangular_plate(0.6, 0.4, 6, 4, split).unwrap();
    let boundary: Vec<usize> = mesh.group("boundary").unwrap().to_vec();
    let mut supports = Supports::new();
    supports.clamp(&boundary);
    let free = (0..mesh.nodes.len())
        .filter(|n| !boundary.contains(n))
        .flat_map(|n| (0..6).map(move |d| 6 * n + d))
        .collect();
    let section = ShellSection::new(0.008, ShellMaterial::isotropic(2.0e11, 0.3, 7850.0));
    let model = ShellModel::new(mesh, vec![section], ShellOptions::default()).unwrap();
    (model, supports, free)
}

/// Largest relative energy drift over 300 undamped average-acceleration steps from a mix of
/// the three lowest modes, the step changed every 20 steps (1/40, 1/27 and 1/20 of the lowest
/// period).
fn energy_drift(split: SplitKind) -> f64 {
    let (model, supports, free) = clamped_plate(split);
    let modes = model.natural_modes(&supports, 3).unwrap();
    let pick =
        |a: &DMatrix<f64>| DMatrix::from_fn(free.len(), free.len(), |i, j| a[(free[i], free[j])]);
    let mut sys = DenseShell {
        m: pick(&model.dense_mass()),
        k: pick(&model.dense_stiffness()),
        factor: None,
    };
    let shape = |mode: usize, i: usize| modes[mode].shape[free[i] / 6][free[i] % 6];
    let u0: Vec<f64> = (0..free.len())
        .map(|i| 1e-3 * shape(0, i) + 5e-4 * shape(1, i) - 2e-4 * shape(2, i))
        .collect();
    let n = free.len();
    let energy = |s: &EquationKinematics, sys: &DenseShell| {
        let (u, v) = (
            DVector::from_column_slice(&s.u),
            DVector::from_column_slice(&s.v),
        );
        0.5 * v.dot(&(&sys.m * &v)) + 0.5 * u.dot(&(&sys.k * &u))
    };
    // consistent initial acceleration: M a0 = -K u0
    let ku0 = &sys.k * DVector::from_column_slice(&u0);
    let a0 = sys.m.clone().lu().solve(&(-ku0)).unwrap();
    let mut s = EquationKinematics {
        u: u0,
        v: vec![0.0; n],
        a: a0.as_slice().to_vec(),
    };
    let e0 = energy(&s, &sys);
    let period = 2.0 * std::f64::consts::PI / modes[0].omega_rad_s;
    let p = TimeScheme::AverageAcceleration.parameters().unwrap();
    let zero = vec![0.0; n];
    let mut worst = 0.0f64;
    for k in 0..300 {
        let dt = period / 40.0 * (1.0 + 0.5 * ((k / 20) % 3) as f64);
        s = step(&mut sys, &p, dt, &s, &zero, &zero).unwrap();
        worst = worst.max((energy(&s, &sys) - e0).abs() / e0);
    }
    worst
}

#[test]
fn average_acceleration_conserves_a_clamped_shell_plates_energy_to_round_off() {
    for (split, name) in [(SplitKind::Quads, "MITC4"), (SplitKind::Triangles, "MITC3")] {
        let drift = energy_drift(split);
        println!("{name}: largest energy drift over 300 variable steps {drift:.2e}");
        // round-off: measured 7.1e-14 (MITC4) and 1.7e-14 (MITC3)
        assert!(drift < 1e-11, "{name}: {drift:.2e}");
    }
}

/// The clamped plate of [`clamped_plate`] (MITC4) as a sparse [`ShellTransient`] from nodal
/// displacements `u0`, at rest, unloaded (no wetted face), with the sections' damping.
fn plate_transient(
    model: &ShellModel,
    supports: &Supports,
    scheme: TimeScheme,
    u0: Vec<[f64; 6]>,
) -> ShellTransient {
    let n = u0.len();
    ShellTransient::new(
        model,
        supports,
        &WettedFace {
            cells: vec![],
            side: WettedSide::Positive,
        },
        scheme,
        ShellInitialState::Given {
            displacement: u0,
            velocity: vec![[0.0; 6]; n],
        },
        &[],
    )
    .unwrap()
}

/// Per-material Rayleigh damping on the shells: the clamped plate's lowest mode, released from
/// rest with `C = alpha M + beta K` (section coefficients, assembled per element), stays in
/// its shape (Rayleigh damping does not couple modes) and decays as
/// `exp(-sigma t)`, `sigma = alpha/2 + beta omega^2/2` (the modal damping ratio
/// `zeta = alpha/(2 omega) + beta omega/2`; Clough & Penzien, *Dynamics of Structures*,
/// s. 12-5). `q(t + T_d) = exp(-sigma T_d) q(t)` exactly for a damped oscillator, so the rate is
/// read from the amplitude after whole damped periods (200 average-acceleration steps each,
/// period error (omega dt)^2/12 = 8e-5); the energy balance (kinetic + strain + dissipated =
/// initial) closes to round-off.
#[test]
fn rayleigh_damping_decays_a_shell_mode_at_alpha_over_2_plus_beta_omega2_over_2() {
    let (model, supports, _) = clamped_plate(SplitKind::Quads);
    let omega = model.natural_modes(&supports, 1).unwrap()[0].omega_rad_s;
    let (alpha, beta) = (0.01 * omega, 0.02 / omega);
    let mut sections = model.sections.clone();
    sections[0] = sections[0].clone().with_rayleigh(alpha, beta);
    let model = ShellModel::new(model.mesh.clone(), sections, model.options).unwrap();
    let mode = model.natural_modes(&supports, 1).unwrap().remove(0);
    let sigma = 0.5 * alpha + 0.5 * beta * omega * omega;
    let zeta = sigma / omega;
    let period = 2.0 * std::f64::consts::PI / (omega * (1.0 - zeta * zeta).sqrt());
    // the DOF of largest modal amplitude (the centre's deflection)
    let (node, dof) = (0..mode.shape.len())
        .flat_map(|n| (0..6).map(move |d| (n, d)))
        .max_by(|a, b| {
            mode.shape[a.0][a.1]
                .abs()
                .total_cmp(&mode.shape[b.0][b.1].abs())
        })
        .unwrap();
    let mut run = plate_transient(
        &model,
        &supports,
        TimeScheme::AverageAcceleration,
        mode.shape.clone(),
    );
    let q = |r: &ShellTransient| r.nodal_displacements()[node][dof] / mode.shape[node][dof];
    let (per_period, periods) = (200, 5);
    let zero = vec![0.0; run.equations()];
    for _ in 0..per_period * periods {
        run.advance_with_load(period / per_period as f64, zero.clone())
            .unwrap();
    }
    let measured = -q(&run).ln() / (periods as f64 * period);
    let e = run.energy();
    println!(
        "Rayleigh on a shell mode: omega {omega:.2} rad/s, zeta {zeta:.4}, decay rate {measured:.5} /s against {sigma:.5} /s ({:.1e}); energy residual {:.1e} of {:.3e} J",
        measured / sigma - 1.0,
        e.residual_j(),
        e.initial_j
    );
    assert_relative_eq!(measured, sigma, max_relative = 1e-3);
    assert!(e.damping_dissipation_j > 0.5 * e.initial_j);
    assert!(e.residual_j().abs() < 1e-10 * e.initial_j, "{e:?}");
}

/// The one-step amplification matrix of `step` for one mode `phi` (M-normalised) of the dense
/// plate: columns the modal state `(q, dt q', dt^2 q'')` after one step from the three unit
/// modal states.
fn amplification(
    sys: &mut DenseShell,
    p: &SchemeParameters,
    dt: f64,
    phi: &DVector<f64>,
) -> Matrix3<f64> {
    let n = phi.len();
    let zero = vec![0.0; n];
    let project = |x: &[f64], s: &DenseShell| phi.dot(&(&s.m * DVector::from_column_slice(x)));
    let mut a = Matrix3::zeros();
    for c in 0..3 {
        let scale = [1.0, 1.0 / dt, 1.0 / (dt * dt)][c];
        let unit: Vec<f64> = phi.iter().map(|x| x * scale).collect();
        let mut s0 = EquationKinematics {
            u: zero.clone(),
            v: zero.clone(),
            a: zero.clone(),
        };
        match c {
            0 => s0.u = unit,
            1 => s0.v = unit,
            _ => s0.a = unit,
        }
        let s1 = step(sys, p, dt, &s0, &zero, &zero).unwrap();
        a[(0, c)] = project(&s1.u, sys);
        a[(1, c)] = dt * project(&s1.v, sys);
        a[(2, c)] = dt * dt * project(&s1.a, sys);
    }
    a
}

/// Generalised-alpha on a shell plate: the amplification factor (spectral radius of the
/// one-step amplification matrix, measured by stepping the plate from the three unit modal
/// states) of the plate's highest mode tends to the set rho_inf as omega dt grows (Chung &
/// Hulbert 1993, J. Appl. Mech. 60: the scheme's three roots meet at -rho_inf at infinite
/// frequency, so at finite omega dt they sit at a distance of order (omega dt)^(-2/3), the
/// cube root of the O((omega dt)^-2) perturbation of a triple root). Measured for rho_inf = 0,
/// 0.5, 0.8: 3.5e-2, 2.7e-2, 2.6e-2 at omega dt = 158 (a step of 1/20 of the lowest period),
/// 1.6e-3, 1.2e-3, 1.2e-3 at omega dt = 1.6e4; asserted below 2e-3 there and shrinking by
/// 10^(2/3) = 4.64 per decade (4.63 to 4.66 measured; within 5 %) of omega dt. The lowest mode (omega dt = 0.31)
/// keeps a factor of 0.9965 (rho_inf = 0) to 0.99999 (0.8). The sparse `ShellTransient`
/// stepping the two modes together for 30 steps reproduces the powers of those matrices
/// (1e-9): in a run the high-frequency content loses the factor per step, the low mode not.
#[test]
fn generalised_alpha_damps_a_shell_plates_highest_mode_by_rho_inf_per_step() {
    let (model, supports, free) = clamped_plate(SplitKind::Quads);
    let pick =
        |a: &DMatrix<f64>| DMatrix::from_fn(free.len(), free.len(), |i, j| a[(free[i], free[j])]);
    let mut sys = DenseShell {
        m: pick(&model.dense_mass()),
        k: pick(&model.dense_stiffness()),
        factor: None,
    };
    // K phi = omega^2 M phi through M = L L'
    let l = sys.m.clone().cholesky().unwrap().l();
    let linv = l.clone().try_inverse().unwrap();
    let eig = (&linv * &sys.k * linv.transpose()).symmetric_eigen();
    let order: Vec<usize> = {
        let mut o: Vec<usize> = (0..free.len()).collect();
        o.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        o
    };
    let mode = |k: usize| linv.transpose() * eig.eigenvectors.column(order[k]);
    let (low, high) = (mode(0), mode(free.len() - 1));
    let w_low = eig.eigenvalues[order[0]].sqrt();
    let w_high = eig.eigenvalues[order[free.len() - 1]].sqrt();
    let dt = 2.0 * std::f64::consts::PI / w_low / 20.0;
    for rho_inf in [0.0, 0.5, 0.8] {
        let scheme = TimeScheme::GeneralizedAlpha { rho_inf };
        let p = scheme.parameters().unwrap();
        let radius = |a: &Matrix3<f64>| {
            a.complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        };
        let mut deviation = Vec::new();
        for f in [1.0, 10.0, 100.0] {
            let r = radius(&amplification(&mut sys, &p, f * dt, &high));
            println!(
                "rho_inf {rho_inf}: omega dt {:.3e} -> amplification {r:.6} ({:+.2e})",
                w_high * dt * f,
                r - rho_inf
            );
            deviation.push((r - rho_inf).abs());
        }
        assert!(deviation[2] < 2e-3, "{deviation:?}");
        let decade = deviation[1] / deviation[2];
        assert!(
            (decade / 10f64.powf(2.0 / 3.0) - 1.0).abs() < 0.05,
            "{deviation:?}"
        );
        let a_high = amplification(&mut sys, &p, dt, &high);
        let a_low = amplification(&mut sys, &p, dt, &low);
        let r_low = radius(&a_low);
        println!(
            "rho_inf {rho_inf}: lowest mode, omega dt {:.3} -> {r_low:.6}",
            w_low * dt
        );
        assert!(r_low > 0.996 && r_low <= 1.0 + 1e-12, "{r_low}");
        // the sparse transient, both modes at once
        let nodal = |x: &DVector<f64>| -> Vec<[f64; 6]> {
            let mut u = vec![[0.0; 6]; model.mesh.nodes.len()];
            for (i, &g) in free.iter().enumerate() {
                u[g / 6][g % 6] = x[i];
            }
            u
        };
        let mut run = plate_transient(&model, &supports, scheme, nodal(&(&low + &high)));
        let zero = vec![0.0; run.equations()];
        let mut x = Vector3::new(1.0, 0.0, -(w_high * dt).powi(2));
        let mut y = Vector3::new(1.0, 0.0, -(w_low * dt).powi(2));
        for _ in 0..30 {
            run.advance_with_load(dt, zero.clone()).unwrap();
            x = a_high * x;
            y = a_low * y;
        }
        let u = DVector::from_column_slice(&run.kinematics().u);
        let mu = DVector::from_column_slice(&run.mul_mass(u.as_slice()));
        let (q_high, q_low) = (high.dot(&mu), low.dot(&mu));
        assert!((q_high - x[0]).abs() < 1e-9, "{q_high} vs {}", x[0]);
        assert_relative_eq!(q_low, y[0], max_relative = 1e-9);
    }
}
