//! Output points projected onto the model's equations.
//!
//! Between IDA's steps the solution is its interpolating polynomial, and even at a step's end it
//! satisfies the equations only to the Newton iteration's tolerance: a constant read as
//! 1.9999995, a capacitor's pin voltage 2.6e-5 V away from the capacitor's own. Before a row is
//! written, the point is made consistent the way IDA's own initial-condition calculation does it:
//! the states `y_d` stay as interpolated (they carry the error-controlled solution), and the
//! algebraic unknowns `y_a` with the states' derivatives `ẏ_d` are solved from all the equations
//! `F(t, y_d, y_a, ẏ_d) = 0` by Newton's method with the exact Jacobian, to rounding.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::MatMut;
use kirchhoff_compiler::Dae;
use kirchhoff_compiler::System;

/// The projection's scratch: the Jacobian's pattern, its symbolic LU, value buffers.
pub(crate) struct Projection {
    /// Whether each unknown is a state (its derivative is solved for) or algebraic.
    differential: Vec<bool>,
    pattern: SymbolicSparseColMat<usize>,
    symbolic: Option<SymbolicLu<usize>>,
    j0: Vec<f64>,
    j1: Vec<f64>,
    r: Vec<f64>,
    /// The point as it came in, to return to when the iteration breaks down.
    start: (Vec<f64>, Vec<f64>),
}

/// Newton iterations at most; from an interpolated point (relative error ~1e-7) two reach
/// rounding, the others only confirm it.
const ITERATIONS: usize = 4;

impl Projection {
    /// The projection for `dae`, or `None` when every output is already exact: no algebraic
    /// unknown left to IDA and no output computed from derivatives (then the outputs are the
    /// interpolated states and functions of them, which the substitution evaluates exactly).
    pub(crate) fn for_model(dae: &Dae) -> Option<Projection> {
        if dae.outputs_need_derivatives() {
            return Some(Projection::new(dae));
        }
        // Outputs that are states (or constants) are exact as interpolated: the projection keeps
        // the states. (An RC ladder's capacitor voltages: its ground node's balance, a row of
        // every capacitor, made the projection's sparse LU nearly dense, 190 s for 10⁴ sections.)
        let state = |o: &kirchhoff_compiler::dae::Output| {
            o.times.is_none()
                && match o.slot {
                    kirchhoff_compiler::SlotRef::Const(_) => true,
                    kirchhoff_compiler::SlotRef::Var { idx, .. } => {
                        dae.reduced_index(idx as usize).is_some_and(|r| dae.differential[r])
                    }
                }
        };
        if dae.differential.iter().all(|&d| d) || dae.outputs.iter().all(state) {
            return None;
        }
        Some(Projection::new(dae))
    }

    /// The projection for `dae`, whatever its outputs need.
    pub(crate) fn new(dae: &Dae) -> Projection {
        let differential = dae.differential.clone();
        let n = dae.n;
        let pattern = SymbolicSparseColMat::new_checked(
            n,
            n,
            dae.pattern.col_ptr.clone(),
            None,
            dae.pattern.row_idx.clone(),
        );
        let nnz = dae.pattern.row_idx.len();
        Projection {
            differential,
            pattern,
            symbolic: None,
            j0: vec![0.0; nnz],
            j1: vec![0.0; nnz],
            r: vec![0.0; n],
            start: (vec![0.0; n], vec![0.0; n]),
        }
    }

    /// Makes `(y, yp)` at `t` consistent: `y_a` and `ẏ_d` solved from `F = 0` with `y_d` fixed.
    /// A singular matrix, or a residual or step that is not finite, leaves the point as it came
    /// in (the row is then what IDA's interpolant gives). Returns whether the point is consistent
    /// (the iteration reached rounding, or the residual was zero).
    pub(crate) fn apply(&mut self, dae: &mut Dae, t: f64, y: &mut [f64], yp: &mut [f64]) -> bool {
        self.start.0.copy_from_slice(y);
        self.start.1.copy_from_slice(yp);
        for _ in 0..ITERATIONS {
            dae.residual(t, y, yp, &mut self.r);
            if self.r.iter().all(|&v| v == 0.0) {
                return true;
            }
            if !self.r.iter().all(|v| v.is_finite()) {
                return self.restore(y, yp);
            }
            // ∂F/∂y from cj = 0, ∂F/∂ẏ = J(cj = 1) − J(cj = 0); a state's column is ∂F/∂ẏ, an
            // algebraic unknown's ∂F/∂y (index 1: it has no derivative in the equations).
            self.j0.iter_mut().for_each(|v| *v = 0.0);
            self.j1.iter_mut().for_each(|v| *v = 0.0);
            dae.jacobian_sparse(t, 0.0, y, yp, &mut self.j0);
            dae.jacobian_sparse(t, 1.0, y, yp, &mut self.j1);
            let col_ptr = self.pattern.col_ptr();
            for (j, &d) in self.differential.iter().enumerate() {
                if d {
                    for k in col_ptr[j]..col_ptr[j + 1] {
                        self.j1[k] -= self.j0[k];
                    }
                } else {
                    for k in col_ptr[j]..col_ptr[j + 1] {
                        self.j1[k] = self.j0[k];
                    }
                }
            }
            if self.symbolic.is_none() {
                self.symbolic = SymbolicLu::try_new(self.pattern.as_ref()).ok();
            }
            let Some(symbolic) = self.symbolic.clone() else { return self.restore(y, yp) };
            let m = SparseColMatRef::new(self.pattern.as_ref(), &self.j1);
            let Ok(lu) = Lu::try_new_with_symbolic(symbolic, m) else { return self.restore(y, yp) };
            lu.solve_in_place(MatMut::from_column_major_slice_mut(&mut self.r, dae.n, 1));
            if !self.r.iter().all(|v| v.is_finite()) {
                return self.restore(y, yp);
            }
            let mut largest = 0.0f64;
            for (j, &d) in self.differential.iter().enumerate() {
                let v = if d { &mut yp[j] } else { &mut y[j] };
                largest = largest.max(self.r[j].abs() / v.abs().max(f64::MIN_POSITIVE));
                *v -= self.r[j];
            }
            if largest <= 4.0 * f64::EPSILON {
                return true;
            }
        }
        // Four iterations without reaching rounding: the last iterate is still the better point.
        false
    }

    /// The iteration broke down (a residual or step that is not finite, a singular matrix):
    /// the point as it came in rather than a half-way one.
    fn restore(&self, y: &mut [f64], yp: &mut [f64]) -> bool {
        y.copy_from_slice(&self.start.0);
        yp.copy_from_slice(&self.start.1);
        false
    }
}
