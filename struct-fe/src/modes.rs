//! Natural modes of small models: the dense generalised symmetric eigenproblem
//! `K phi = omega^2 M phi` on the free DOFs, reduced to standard form with the Cholesky factor
//! of M (`L^-1 K L^-T`).

use crate::error::{Result, StructError};
use crate::model::Model;

/// Largest number of free DOFs accepted by the dense eigen solver.
pub const DENSE_MODES_LIMIT: usize = 4000;

/// One natural mode.
#[derive(Clone, Debug)]
pub struct Mode {
    /// Circular frequency, rad/s.
    pub omega_rad_s: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Mass-normalised shape in equation space (`phi' M phi = 1`).
    pub shape: Vec<f64>,
}

/// The lowest `count` natural modes (all of them if `count` exceeds the DOFs), ascending.
/// Zero-frequency rigid modes of free parts are included (omega close to 0).
pub fn natural_modes(model: &Model, count: usize) -> Result<Vec<Mode>> {
    let n = model.equations();
    if n > DENSE_MODES_LIMIT {
        return Err(StructError::TooLargeForDenseModes {
            dofs: n,
            limit: DENSE_MODES_LIMIT,
        });
    }
    let k = model.pattern.to_dense(&model.stiffness);
    let m = model.pattern.to_dense(&model.mass);
    let chol = nalgebra::Cholesky::new(m).ok_or(StructError::Factorisation {
        matrix: "dense mass matrix",
        detail: "not positive definite".into(),
    })?;
    let l = chol.l();
    // A = L^-1 K L^-T
    let y = l
        .solve_lower_triangular(&k)
        .expect("Cholesky factor is non-singular");
    let a = l
        .solve_lower_triangular(&y.transpose())
        .expect("Cholesky factor is non-singular");
    let a = (&a + a.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(a);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lt = l.transpose();
    Ok(idx
        .into_iter()
        .take(count)
        .map(|i| {
            let lam = eig.eigenvalues[i].max(0.0);
            let z = eig.eigenvectors.column(i).into_owned();
            let phi = lt
                .solve_upper_triangular(&z)
                .expect("Cholesky factor is non-singular");
            let omega = lam.sqrt();
            Mode {
                omega_rad_s: omega,
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                shape: phi.iter().copied().collect(),
            }
        })
        .collect())
}
