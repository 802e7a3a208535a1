//! The shells through the implicit integrators (issue 18, acceptance 3, first half): a clamped
//! steel plate of MITC4 quadrilaterals and of MITC3 triangles, its stiffness and consistent
//! mass (rotary inertia included) stepped by `struct_fe::dynamics::step`, the stepping code of
//! the axisymmetric model. Undamped and unloaded, average acceleration conserves
//! `(1/2) v'Mv + (1/2) u'Ku` exactly (docs/REFERENCES.md s. 8) whatever the steps, so the
//! drift is round-off, as for the axisymmetric element (`dynamics.rs`).

use nalgebra::{DMatrix, DVector};
use struct_fe::dynamics::{step, EquationKinematics, SecondOrderSystem};
use struct_fe::shell::mesh::rectangular_plate;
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
