//! Wall time of the linear solver's setups (the factorisation) and solves, for profiling.
//!
//! [`Ida::time_linear_solver`] points the `setup` and `solve` operations of the integrator's
//! dense or KLU solver at wrappers that call the module's own functions and add their time to
//! counters of the calling thread ([`linear_solver_time`]). The counters hold plain numbers, no
//! pointer to any integrator, so a solver timed on one thread and used on another only counts
//! there. Off unless asked for: an untimed solver keeps SUNDIALS' operations.

use std::cell::Cell;
use std::ffi::c_int;
use std::time::{Duration, Instant};

use sundials_sys as sys;

use crate::{Error, Ida};

/// Time in the linear solver's setups and solves on this thread, summed over every timed
/// solver since the thread started.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearSolverTime {
    /// `SUNLinSolSetup` (the LU factorisation, dense or KLU).
    pub setup: Duration,
    /// Setups.
    pub setups: u64,
    /// `SUNLinSolSolve` (the triangular solves).
    pub solve: Duration,
    /// Solves.
    pub solves: u64,
}

thread_local! {
    static CLOCK: Cell<LinearSolverTime> = const { Cell::new(LinearSolverTime {
        setup: Duration::ZERO,
        setups: 0,
        solve: Duration::ZERO,
        solves: 0,
    }) };
}

/// The linear solver time of this thread so far (see [`Ida::time_linear_solver`]).
pub fn linear_solver_time() -> LinearSolverTime {
    CLOCK.try_with(Cell::get).unwrap_or_default()
}

fn add(setup: bool, d: Duration) {
    // A thread being torn down has no counters left: the time is dropped.
    let _ = CLOCK.try_with(|c| {
        let mut t = c.get();
        if setup {
            t.setup += d;
            t.setups += 1;
        } else {
            t.solve += d;
            t.solves += 1;
        }
        c.set(t);
    });
}

/// A linear solver module whose operations are wrapped.
trait Module {
    /// Its setup: `SUNLinSolSetup_*`.
    unsafe fn setup(s: sys::SUNLinearSolver, a: sys::SUNMatrix) -> c_int;
    /// Its solve: `SUNLinSolSolve_*`.
    unsafe fn solve(
        s: sys::SUNLinearSolver,
        a: sys::SUNMatrix,
        x: sys::N_Vector,
        b: sys::N_Vector,
        tol: f64,
    ) -> c_int;
}

struct Dense;
struct Klu;

impl Module for Dense {
    unsafe fn setup(s: sys::SUNLinearSolver, a: sys::SUNMatrix) -> c_int {
        // SAFETY: the caller passes the arguments IDA passed to the dense module's setup.
        unsafe { sys::SUNLinSolSetup_Dense(s, a) }
    }
    unsafe fn solve(
        s: sys::SUNLinearSolver,
        a: sys::SUNMatrix,
        x: sys::N_Vector,
        b: sys::N_Vector,
        tol: f64,
    ) -> c_int {
        // SAFETY: as in `setup`, for the solve.
        unsafe { sys::SUNLinSolSolve_Dense(s, a, x, b, tol) }
    }
}

impl Module for Klu {
    unsafe fn setup(s: sys::SUNLinearSolver, a: sys::SUNMatrix) -> c_int {
        // SAFETY: the caller passes the arguments IDA passed to the KLU module's setup.
        unsafe { sys::SUNLinSolSetup_KLU(s, a) }
    }
    unsafe fn solve(
        s: sys::SUNLinearSolver,
        a: sys::SUNMatrix,
        x: sys::N_Vector,
        b: sys::N_Vector,
        tol: f64,
    ) -> c_int {
        // SAFETY: as in `setup`, for the solve.
        unsafe { sys::SUNLinSolSolve_KLU(s, a, x, b, tol) }
    }
}

unsafe extern "C" fn timed_setup<M: Module>(s: sys::SUNLinearSolver, a: sys::SUNMatrix) -> c_int {
    let t0 = Instant::now();
    // SAFETY: installed only on a solver of module `M` (see `time_linear_solver`), so these are
    // the arguments of `M`'s own setup. Nothing here can panic.
    let flag = unsafe { M::setup(s, a) };
    add(true, t0.elapsed());
    flag
}

unsafe extern "C" fn timed_solve<M: Module>(
    s: sys::SUNLinearSolver,
    a: sys::SUNMatrix,
    x: sys::N_Vector,
    b: sys::N_Vector,
    tol: f64,
) -> c_int {
    let t0 = Instant::now();
    // SAFETY: as in `timed_setup`, for the solve.
    let flag = unsafe { M::solve(s, a, x, b, tol) };
    add(false, t0.elapsed());
    flag
}

impl<P> Ida<P> {
    /// Times the linear solver's setups and solves from now on ([`linear_solver_time`]). Needs
    /// the dense or KLU solver attached ([`Ida::set_problem_dense_solver`],
    /// [`Ida::set_problem_klu_solver`]); a solver attached later is not timed.
    pub fn time_linear_solver(&mut self) -> Result<(), Error> {
        let Some(linear) = &self.linear else {
            return Err(Error::Invalid("no linear solver to time".into()));
        };
        let s = linear.solver.raw();
        // SAFETY: `s` is the live solver this integrator owns.
        let id = unsafe { sys::SUNLinSolGetID(s) };
        // SAFETY: `s` is live and its operations table (`ops`, allocated for this solver alone by
        // `SUNLinSolNewEmpty`) is not read while we write it: no IDA call is running (`&mut self`).
        // The wrappers call the module's own functions, which the table held.
        unsafe {
            let ops = &mut *(*s).ops;
            match id {
                sys::SUNLinearSolver_ID_SUNLINEARSOLVER_DENSE => {
                    ops.setup = Some(timed_setup::<Dense>);
                    ops.solve = Some(timed_solve::<Dense>);
                }
                sys::SUNLinearSolver_ID_SUNLINEARSOLVER_KLU => {
                    ops.setup = Some(timed_setup::<Klu>);
                    ops.solve = Some(timed_solve::<Klu>);
                }
                _ => return Err(Error::Invalid(format!("linear solver {id} cannot be timed"))),
            }
        }
        Ok(())
    }
}
