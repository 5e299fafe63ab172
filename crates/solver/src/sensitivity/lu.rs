//! The LU factorisation of a matrix in the model's Jacobian pattern: dense with partial pivoting
//! for small systems (faer's sparse LU costs about 20 000 instructions for the EHA's 7
//! unknowns, most of the sensitivities' corrector), faer's sparse LU for large ones.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::MatMut;
use kirchhoff_compiler::Dae;

/// Systems up to this many unknowns are factored dense.
const DENSE_UP_TO: usize = 32;

/// A factorisation of matrices in one pattern, kept across calls.
pub(crate) struct Factor {
    n: usize,
    pattern: SymbolicSparseColMat<usize>,
    symbolic: Option<SymbolicLu<usize>>,
    sparse: Option<Lu<usize, f64>>,
    /// Dense column-major factors (L unit lower, U upper) and the row swaps.
    dense: Vec<f64>,
    piv: Vec<usize>,
}

impl Factor {
    pub(crate) fn new(dae: &Dae) -> Self {
        Factor::with_pattern(dae.n, dae.pattern.col_ptr.clone(), dae.pattern.row_idx.clone())
    }

    /// For an `n × n` pattern in CSC form (rows increasing within a column).
    fn with_pattern(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Self {
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let dense = if n <= DENSE_UP_TO { vec![0.0; n * n] } else { Vec::new() };
        Factor { n, pattern, symbolic: None, sparse: None, dense, piv: vec![0; n] }
    }

    /// The pattern's column starts and row indices.
    pub(crate) fn pattern(&self) -> (&[usize], &[usize]) {
        (self.pattern.col_ptr(), self.pattern.row_idx())
    }

    /// Factors the matrix whose entries are `values`, in the pattern's order. An error when it
    /// is singular (a zero pivot) or the factorisation fails.
    pub(crate) fn factor(&mut self, values: &[f64]) -> Result<(), ()> {
        let n = self.n;
        if n > DENSE_UP_TO {
            if self.symbolic.is_none() {
                self.symbolic = SymbolicLu::try_new(self.pattern.as_ref()).ok();
            }
            let symbolic = self.symbolic.clone().ok_or(())?;
            let mat = SparseColMatRef::new(self.pattern.as_ref(), values);
            self.sparse = Some(Lu::try_new_with_symbolic(symbolic, mat).map_err(|_| ())?);
            return Ok(());
        }
        let a = &mut self.dense;
        a.fill(0.0);
        let (cp, ri) = (self.pattern.col_ptr(), self.pattern.row_idx());
        for j in 0..n {
            for k in cp[j]..cp[j + 1] {
                a[j * n + ri[k]] += values[k];
            }
        }
        for k in 0..n {
            let p = (k..n).max_by(|&x, &y| a[k * n + x].abs().total_cmp(&a[k * n + y].abs())).unwrap_or(k);
            let pivot = a[k * n + p];
            if pivot == 0.0 || !pivot.is_finite() {
                return Err(());
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..n {
                    a.swap(j * n + k, j * n + p);
                }
            }
            for i in k + 1..n {
                a[k * n + i] /= pivot;
            }
            for j in k + 1..n {
                let akj = a[j * n + k];
                if akj != 0.0 {
                    for i in k + 1..n {
                        a[j * n + i] -= a[k * n + i] * akj;
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A·x = b` in place with the last factorisation.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        if n > DENSE_UP_TO {
            if let Some(lu) = &self.sparse {
                lu.solve_in_place(MatMut::from_column_major_slice_mut(b, n, 1));
            }
            return;
        }
        let a = &self.dense;
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        for k in 0..n {
            let bk = b[k];
            for i in k + 1..n {
                b[i] -= a[k * n + i] * bk;
            }
        }
        for k in (0..n).rev() {
            b[k] /= a[k * n + k];
            let bk = b[k];
            for i in 0..k {
                b[i] -= a[k * n + i] * bk;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Factor;

    /// A·x = b solved both ways (dense below the threshold, sparse above it) on a tridiagonal
    /// matrix with a full first row and column, which needs pivoting (its diagonal is small):
    /// the residual `A·x − b` must be at rounding.
    #[test]
    fn factors_solve_their_matrix_dense_and_sparse() {
        for n in [5usize, 7, 40, 100] {
            let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
            let entry = |i: usize, j: usize| -> Option<f64> {
                let d = i.abs_diff(j);
                match (i, j) {
                    _ if i == j => Some(1e-3 * (i + 1) as f64),
                    _ if d == 1 => Some(2.0 + 0.1 * (i + 2 * j) as f64),
                    (0, _) | (_, 0) => Some(0.5 / (1 + i + j) as f64),
                    _ => None,
                }
            };
            for j in 0..n {
                for i in 0..n {
                    if let Some(v) = entry(i, j) {
                        row_idx.push(i);
                        values.push(v);
                    }
                }
                col_ptr.push(row_idx.len());
            }
            let mut f = Factor::with_pattern(n, col_ptr.clone(), row_idx.clone());
            f.factor(&values).unwrap();
            let b: Vec<f64> = (0..n).map(|i| 1.0 + (i % 3) as f64).collect();
            let mut x = b.clone();
            f.solve(&mut x);
            let mut ax = vec![0.0; n];
            for j in 0..n {
                for k in col_ptr[j]..col_ptr[j + 1] {
                    ax[row_idx[k]] += values[k] * x[j];
                }
            }
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = ax.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst <= 1e-12 * scale.max(1.0), "n = {n}: residual {worst:e}");
        }
    }
}
