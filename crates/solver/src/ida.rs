//! The IDA integrator for a model: it owns the [`Problem`] (the model and what its callbacks saw),
//! so that the callbacks and the run loop share it through `&mut` borrows, never at the same time.

use kirchhoff_compiler::Dae;
use kirchhoff_compiler::System;
use sundials_wrapper::{Atol, CallbackError, Ida, SparseFormat, SparsePattern};

use crate::error::Fail;
use crate::profile::Profiler;
use crate::{ErrorControl, LinearSolver, Settings, SolveError};

/// What IDA's callbacks work on.
pub(crate) struct Problem {
    /// The model.
    pub(crate) dae: Dae,
    /// The last residual row that was not finite, for the failure hint.
    pub(crate) bad_row: Option<usize>,
    /// The run's profiler, when it is profiled ([`crate::profile`]).
    pub(crate) profile: Option<Box<Profiler>>,
    /// The perturbed systems of a sensitivity run ([`crate::sensitivity`]).
    pub(crate) sens: Option<Box<crate::sensitivity::Models>>,
}

impl Problem {
    /// `f` on the model, timed as the Jacobian when the run is profiled.
    #[inline]
    fn timed_jacobian(&mut self, f: impl FnOnce(&mut Dae)) {
        match self.profile.as_deref_mut() {
            None => f(&mut self.dae),
            Some(prof) => {
                prof.jacobian();
                f(&mut self.dae);
                prof.leave();
            }
        }
    }
}

/// The integrator of `dae` from `(start, y0, 0)`, with the linear solver `ls` and the options'
/// tolerances and step limits ([`Settings`]). Surfaces are not given to IDA's root finding: IDA would
/// interpolate the solution at every step's end to evaluate them (IDAGetSolution) although the
/// step's own solution is at hand. Sign changes at the step ends are found by the run loop and
/// located by bisection on IDA's interpolant ([`crate::scan`]), together with the crossings inside
/// a step that IDA could not see.
pub(crate) fn integrator(dae: Dae, ls: LinearSolver, o: &Settings) -> Result<Ida<Problem>, Fail> {
    let n = dae.n;
    let (y0, differential) = (dae.y0.clone(), dae.differential.clone());
    let pattern = (ls == LinearSolver::Klu).then(|| SparsePattern {
        n,
        col_ptr: dae.pattern.col_ptr.clone(),
        row_idx: dae.pattern.row_idx.clone(),
    });
    let ida_err = |e: sundials_wrapper::Error| (SolveError::Ida { t: o.start, source: e, hint: None }, None);
    let problem = Problem { dae, bad_row: None, profile: None, sens: None };
    let mut ida = Ida::with_problem(o.start, &y0, &vec![0.0; n], problem, |p: &mut Problem, t, y, yp, r| {
        match p.profile.as_deref_mut() {
            None => p.dae.residual(t, y, yp, r),
            Some(prof) => prof.residual(&mut p.dae, t, y, yp, r),
        }
        if let Some(row) = r.iter().position(|v| !v.is_finite()) {
            p.bad_row = Some(row);
            return Err(CallbackError::Recoverable);
        }
        Ok(())
    })
    .map_err(ida_err)?;
    ida.set_tolerances(o.rtol, Atol::Scalar(o.atol)).map_err(ida_err)?;
    match pattern {
        None => ida.set_problem_dense_solver(|p: &mut Problem, a, m| {
            p.timed_jacobian(|dae| dae.jacobian_dense(a.t, a.cj, a.y, a.yp, |r, c, v| m.add(r, c, v)));
            Ok(())
        }),
        Some(pattern) => {
            ida.set_problem_klu_solver(pattern, SparseFormat::Csc, |p: &mut Problem, a, values| {
                p.timed_jacobian(|dae| dae.jacobian_sparse(a.t, a.cj, a.y, a.yp, values));
                Ok(())
            })
        }
    }
    .map_err(ida_err)?;
    ida.set_id(&differential).map_err(ida_err)?;
    // Algebraic unknowns (port flows, torques, signals) follow the states exactly through the
    // algebraic equations; testing their local error only shrinks steps (index-1 DAE).
    ida.set_suppress_alg(o.error_control == ErrorControl::States).map_err(ida_err)?;
    ida.set_max_num_steps(1_000_000).map_err(ida_err)?;
    if let Some(h) = o.max_step {
        ida.set_max_step(h).map_err(ida_err)?;
    }
    Ok(ida)
}
