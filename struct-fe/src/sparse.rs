//! Symmetric sparse matrices sharing one pattern (lower triangle, CSC) and their Cholesky
//! factorisations with faer, the symbolic analysis (AMD ordering, elimination tree) done once.

use crate::error::{Result, StructError};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{Argsort, Pair, SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{MatMut, Side};

/// The common pattern of stiffness, mass, damping and effective matrices.
pub struct SymmetricPattern {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    cholesky: SymbolicLlt<usize>,
    /// Position of the diagonal entry of each column in the value array.
    diagonal: Vec<usize>,
    /// Number of (row, col) contributions expected by `assemble`.
    contributions: usize,
}

impl SymmetricPattern {
    /// Builds the pattern from the (row >= col) index pairs of every element contribution, in
    /// assembly order; runs the symbolic Cholesky analysis once.
    pub fn new(n: usize, pairs: &[(usize, usize)]) -> Result<Self> {
        let idx: Vec<Pair<usize, usize>> = pairs.iter().map(|&(r, c)| Pair::new(r, c)).collect();
        let (symbolic, argsort) =
            SymbolicSparseColMat::try_new_from_indices(n, n, &idx).map_err(|e| {
                StructError::Factorisation {
                    matrix: "sparsity pattern",
                    detail: format!("{e:?}"),
                }
            })?;
        let cholesky = SymbolicLlt::try_new(symbolic.as_ref(), Side::Lower).map_err(|e| {
            StructError::Factorisation {
                matrix: "symbolic Cholesky analysis",
                detail: format!("{e:?}"),
            }
        })?;
        let cp = symbolic.col_ptr();
        let ri = symbolic.row_idx();
        let mut diagonal = Vec::with_capacity(n);
        for j in 0..n {
            let pos =
                (cp[j]..cp[j + 1])
                    .find(|&p| ri[p] == j)
                    .ok_or(StructError::Factorisation {
                        matrix: "sparsity pattern",
                        detail: format!("equation {j} has no diagonal entry"),
                    })?;
            diagonal.push(pos);
        }
        Ok(SymmetricPattern {
            n,
            symbolic,
            argsort,
            cholesky,
            diagonal,
            contributions: pairs.len(),
        })
    }

    /// Matrix order.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Stored (lower-triangle) non-zeros.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Sums the contributions (one value per pair given to `new`, same order) into CSC values.
    pub fn assemble(&self, contributions: &[f64]) -> Result<Vec<f64>> {
        assert_eq!(contributions.len(), self.contributions);
        let m = SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, contributions)
            .map_err(|e| StructError::Factorisation {
                matrix: "assembled matrix",
                detail: format!("{e:?}"),
            })?;
        Ok(m.val().to_vec())
    }

    /// The (row, column) of every stored value, in value-array order (row >= column).
    pub fn entries(&self) -> Vec<(usize, usize)> {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        (0..self.n)
            .flat_map(|j| (cp[j]..cp[j + 1]).map(move |p| (ri[p], j)))
            .collect()
    }

    /// Index of the diagonal entry of column `j` in the value array.
    pub fn diagonal_position(&self, j: usize) -> usize {
        self.diagonal[j]
    }

    /// y = A x for the symmetric matrix whose lower triangle has values `vals`.
    pub fn mul(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        for j in 0..self.n {
            let xj = x[j];
            let mut acc = 0.0;
            for p in cp[j]..cp[j + 1] {
                let i = ri[p];
                let a = vals[p];
                y[i] += a * xj;
                if i != j {
                    acc += a * x[i];
                }
            }
            y[j] += acc;
        }
    }

    /// x' A x.
    pub fn quadratic_form(&self, vals: &[f64], x: &[f64]) -> f64 {
        let mut y = vec![0.0; self.n];
        self.mul(vals, x, &mut y);
        dot(x, &y)
    }

    /// Dense copy (for the modal analysis of small models).
    pub fn to_dense(&self, vals: &[f64]) -> nalgebra::DMatrix<f64> {
        let mut a = nalgebra::DMatrix::zeros(self.n, self.n);
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        for j in 0..self.n {
            for p in cp[j]..cp[j + 1] {
                a[(ri[p], j)] = vals[p];
                a[(j, ri[p])] = vals[p];
            }
        }
        a
    }

    /// Numeric Cholesky factorisation reusing the symbolic analysis.
    pub fn factorise(&self, vals: &[f64], matrix: &'static str) -> Result<Factorisation> {
        let a = SparseColMatRef::new(self.symbolic.as_ref(), vals);
        let llt = Llt::try_new_with_symbolic(self.cholesky.clone(), a, Side::Lower).map_err(|e| {
            StructError::Factorisation {
                matrix,
                detail: format!("{e:?} (the matrix is not positive definite: a part of the model is unconstrained or a property is zero)"),
            }
        })?;
        Ok(Factorisation { llt, n: self.n })
    }
}

/// A numeric Cholesky factorisation.
pub struct Factorisation {
    llt: Llt<usize, f64>,
    n: usize,
}

impl Factorisation {
    /// Solves A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let m = MatMut::from_column_major_slice_mut(b, self.n, 1);
        self.llt.solve_in_place(m);
    }
}

/// Dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
