//! The liquid's added-mass operator on a shell (`docs/PROTOCOL.md`, "The added-mass
//! operator"): with `S` (`n` rows by `3 n` columns, row-major, Pa per m/s^2) the wetted
//! pressures at the end of the step are `loads - S a`, `a` the wetted nodes' accelerations
//! (three components each), so the end-of-step force is `L loads - M_a a1` with
//! `M_a = L S P` (`L` the consistent pressure load, `P` the wetted translations' equations).
//! `M_a` is dense on the wetted translational equations `E` and not symmetric:
//! `M_a = E W E'`. It enters the step as in [`crate::dynamics`] (force weight, solved exactly
//! by Woodbury's identity on the sparse Cholesky factor: `Y = B^-1 E` kept with the factor,
//! the capacitance LU `I + c W E' Y` redone when dt or the operator changes).

use super::{ShellError, ShellResult};
use nalgebra::{DMatrix, DVector, Dyn, LU};

/// `M_a = E W E'` of one operator.
pub(crate) struct AddedTerm {
    /// The wetted translational equations `E` (ascending).
    pub eqs: Vec<usize>,
    /// The dense block.
    pub w: DMatrix<f64>,
    /// The operator as received (to recognise it when it is sent again).
    operator: Vec<f64>,
    /// Changes with every new operator.
    pub version: u64,
}

impl AddedTerm {
    /// `loads[j]`: the (equation, force per Pa) pairs of wetted node j; `translation[j][d]`:
    /// the equation of its translation d, if free.
    pub fn new(
        loads: &[Vec<(usize, f64)>],
        translation: &[[Option<usize>; 3]],
        s: &[f64],
        version: u64,
    ) -> ShellResult<Self> {
        let n = loads.len();
        if s.len() != 3 * n * n {
            return Err(ShellError::Transient(format!(
                "an added-mass operator of {} values for {n} wetted nodes (expected n x 3n = {})",
                s.len(),
                3 * n * n
            )));
        }
        if let Some(i) = s.iter().position(|x| !x.is_finite()) {
            return Err(ShellError::NonFinite {
                what: format!("added-mass operator entry {i}"),
            });
        }
        let mut eqs: Vec<usize> = translation.iter().flatten().flatten().copied().collect();
        eqs.extend(loads.iter().flatten().map(|&(q, _)| q));
        eqs.sort_unstable();
        eqs.dedup();
        let pos = |q: usize| eqs.binary_search(&q).expect("collected above");
        let k = eqs.len();
        // L S: rows the equations of E, columns the 3n wetted accelerations
        let mut ls = DMatrix::<f64>::zeros(k, 3 * n);
        for (j, col) in loads.iter().enumerate() {
            for &(q, w) in col {
                let r = pos(q);
                for c in 0..3 * n {
                    ls[(r, c)] += w * s[j * 3 * n + c];
                }
            }
        }
        let mut w = DMatrix::<f64>::zeros(k, k);
        for (j, t) in translation.iter().enumerate() {
            for (d, q) in t.iter().enumerate() {
                if let Some(q) = q {
                    let c = pos(*q);
                    for r in 0..k {
                        w[(r, c)] += ls[(r, 3 * j + d)];
                    }
                }
            }
        }
        Ok(AddedTerm {
            eqs,
            w,
            operator: s.to_vec(),
            version,
        })
    }

    /// Whether `s` is the operator this term was built from.
    pub fn is(&self, s: &[f64]) -> bool {
        self.operator.as_slice() == s
    }

    /// y += c M_a x.
    pub fn mul_add(&self, c: f64, x: &[f64], y: &mut [f64]) {
        let z = DVector::from_iterator(self.eqs.len(), self.eqs.iter().map(|&q| x[q]));
        let wz = &self.w * z;
        for (i, &q) in self.eqs.iter().enumerate() {
            y[q] += c * wz[i];
        }
    }
}

/// `(B + c E W E')^-1` from `B^-1` and the columns `Y = B^-1 E`.
pub(crate) struct Woodbury {
    cw: DMatrix<f64>,
    lu: LU<f64, Dyn, Dyn>,
}

impl Woodbury {
    /// The capacitance matrix `I + c W E' Y` and its LU.
    pub fn new(term: &AddedTerm, c: f64, y: &[Vec<f64>]) -> Self {
        let k = term.eqs.len();
        let ety = DMatrix::from_fn(k, k, |r, col| y[col][term.eqs[r]]);
        let cw = &term.w * c;
        let cap = DMatrix::identity(k, k) + &cw * ety;
        Woodbury { cw, lu: cap.lu() }
    }

    /// x = B^-1 b already in `x`; makes it `(B + c E W E')^-1 b`.
    pub fn apply(&self, term: &AddedTerm, y: &[Vec<f64>], x: &mut [f64]) -> crate::Result<()> {
        let z = DVector::from_iterator(term.eqs.len(), term.eqs.iter().map(|&q| x[q]));
        let t = self
            .lu
            .solve(&(&self.cw * z))
            .ok_or(crate::StructError::Factorisation {
                matrix: "shell added-mass correction (Woodbury)",
                detail: "singular capacitance matrix".into(),
            })?;
        for (yk, tk) in y.iter().zip(t.iter()) {
            for (xi, yi) in x.iter_mut().zip(yk) {
                *xi -= tk * yi;
            }
        }
        Ok(())
    }
}

/// `Y = B^-1 E`, the unit columns of `eqs` solved by `solve`.
pub(crate) fn columns(n: usize, eqs: &[usize], solve: impl Fn(&mut [f64])) -> Vec<Vec<f64>> {
    eqs.iter()
        .map(|&q| {
            let mut x = vec![0.0; n];
            x[q] = 1.0;
            solve(&mut x);
            x
        })
        .collect()
}
