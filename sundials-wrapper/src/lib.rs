//! Safe ownership of SUNDIALS IDA (serial vectors, dense or KLU direct
//! linear solver) for Kirchhoff. This is the only crate of the workspace with
//! `unsafe` code.
//!
//! ```
//! use sundials_wrapper::{Atol, Ida, Task};
//! // y' = -y, y(0) = 1
//! let mut ida = Ida::new(0.0, &[1.0], &[-1.0], |_t, y, yp, r| {
//!     r[0] = yp[0] + y[0];
//!     Ok(())
//! })?;
//! ida.set_tolerances(1e-8, Atol::Scalar(1e-10))?;
//! ida.set_dense_solver(None)?;
//! let step = ida.solve(1.0, Task::Normal)?;
//! assert!((ida.y()[0] - (-step.t).exp()).abs() < 1e-6);
//! # Ok::<(), sundials_wrapper::Error>(())
//! ```
//!
//! # Ownership
//! [`Ida`] owns every C object it creates, each through its own RAII owner,
//! and frees them in this order (the field order of [`Ida`]): IDA memory
//! (`IDAFree`), then the sensitivities' own corrector if one was set, then the linear solver, then its matrix, then the vectors,
//! then the boxed user data (closures and the problem `P` of an
//! [`Ida<P>`](Ida)), then the `SUNContext` last.
//!
//! # Callbacks
//! Closures are called through generic `extern "C"` trampolines that never let
//! a panic cross into C: a panic is caught, IDA is told to stop (`-1`), and the
//! running call returns [`Error::Panic`]. [`CallbackError::Fatal`] becomes
//! [`Error::Callback`], [`CallbackError::Recoverable`] makes IDA retry with a
//! smaller step. The callback path does not allocate.
//!
//! # Threads
//! [`Ida`] is neither `Send` nor `Sync` (the closures are not required to be
//! `Send`, and IDA's memory is not thread-safe).
//!
//! # SUNDIALS version
//! Written against SUNDIALS 6.4.1 (Debian bookworm). That release has no
//! `IDAClearStopTime`; [`Ida::clear_stop_time`] emulates it (see there).
//! The library linked is IDAS (`libsundials_idas`, `sundials-sys` feature
//! `idas`): it exports the same `IDA*` functions as IDA, plus the forward
//! sensitivity functions (`IDASens*`), so the two cannot both be linked.
//!
//! With the `vendored` feature the crate links SUNDIALS 7 instead (built by
//! `sundials-sys` from its bundled sources) and compiles the few
//! version-specific parts under `cfg(sundials_version_major = "7")`: error
//! capture goes through `SUNContext_PushErrHandler`, and IDA's warnings, which
//! SUNDIALS 7 sends to its logger rather than to the error handler, are not
//! captured in [`Ida::last_ida_message`]; the logger prints them on stderr
//! (not SUNDIALS' default, stdout) unless `SUNLOGGER_WARNING_FILENAME` says
//! otherwise. [`sundials_version`] reports the library actually linked.
//!
//! # Restarts
//! IDA initialises its linear solver and root finding only before the first
//! step after `IDAInit`/`IDAReInit`. Replacing the linear solver or the root
//! functions after [`Ida::calc_ic`]/[`Ida::solve`] therefore makes the next
//! `solve`/`calc_ic` return [`Error::Invalid`] until [`Ida::reinit`] is
//! called (otherwise IDA would use an unfactored matrix: undefined
//! behaviour in C).

mod callbacks;
mod error;
mod handles;
mod sens;
mod sens_corrector;
mod timing;

use std::ffi::{c_char, c_int, c_long, CStr};
use std::marker::PhantomData;
use std::ptr;

use sundials_sys as sys;

use callbacks::{Erased, Failure, SparseIndex, UserData, UserDataOwner};
use handles::{Context, IdaMem, LinearSolver, LinearSystem, Matrix, NVector};

pub use error::{CallbackError, Error};
pub use sens::{SensArgs, SensOut, SensStats};
pub use sens_corrector::SensCorrection;
pub use timing::{linear_solver_time, LinearSolverTime};

// Loads suitesparse_sys so that its `-lklu -lamd -lcolamd -lbtf
// -lsuitesparseconfig` reach the link of the static SUNDIALS 7 (see Cargo.toml).
#[cfg(feature = "vendored")]
use suitesparse_sys as _;

// The cfg comes from this crate's build script (the `vendored` feature); the
// constant from the headers `sundials-sys` bound. A mismatch (for example
// `sundials-sys` silently building its vendored SUNDIALS 7 because the system
// headers are missing) stops the build here instead of failing on a missing
// function.
#[cfg(sundials_version_major = "6")]
const _: () = assert!(sys::SUNDIALS_VERSION_MAJOR == 6, "sundials-sys did not bind SUNDIALS 6 headers");
#[cfg(sundials_version_major = "7")]
const _: () = assert!(sys::SUNDIALS_VERSION_MAJOR == 7, "sundials-sys did not bind SUNDIALS 7 headers");

// `sundials/sundials_version.h` is not among the headers `sundials-sys` binds
// for SUNDIALS 6, so the declaration is written out; every SUNDIALS 6 library
// and SUNDIALS 7's `sundials_core` define it.
extern "C" {
    fn SUNDIALSGetVersion(version: *mut c_char, len: c_int) -> c_int;
}

/// The version string of the SUNDIALS library linked in (`SUNDIALSGetVersion`),
/// e.g. `"6.4.1"` for Debian bookworm's.
pub fn sundials_version() -> String {
    let mut buf = [0 as c_char; 32];
    // SAFETY: the declaration matches `sundials_version.h`; `buf` is writable
    // for `len` bytes, and SUNDIALS copies the version string, NUL-terminated,
    // only if it fits (it returns -1 otherwise).
    let flag = unsafe { SUNDIALSGetVersion(buf.as_mut_ptr(), buf.len() as c_int) };
    if flag != 0 {
        return String::from("unknown");
    }
    // SAFETY: on success the buffer holds a NUL-terminated string.
    unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().into_owned()
}

/// What every callback returns.
pub type CallbackResult = Result<(), CallbackError>;

/// A boxed dense Jacobian closure, as taken by [`Ida::set_dense_solver`].
pub type DenseJacFn = Box<dyn FnMut(&JacArgs, &mut DenseMatrixMut) -> CallbackResult>;

/// Absolute tolerance: one value for all components, or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Atol {
    /// Same absolute tolerance for every component (`IDASStolerances`).
    Scalar(f64),
    /// One absolute tolerance per component (`IDASVtolerances`).
    Vector(Vec<f64>),
}

/// Which unknowns `IDACalcIC` computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IcMode {
    /// `IDA_YA_YDP_INIT`: algebraic components of y and differential
    /// components of y' from the given differential y (needs [`Ida::set_id`]).
    YaYdp,
    /// `IDA_Y_INIT`: all of y from the given y'.
    Y,
}

/// How far `IDASolve` goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// `IDA_NORMAL`: step past `tout` and interpolate back to it.
    Normal,
    /// `IDA_ONE_STEP`: take one internal step and return.
    OneStep,
}

/// Why [`Ida::solve`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// `IDA_SUCCESS`: `tout` was reached (Normal) or one step was taken
    /// (OneStep).
    Reached,
    /// `IDA_ROOT_RETURN`: a root was found; see [`Ida::roots_found`].
    Root,
    /// `IDA_TSTOP_RETURN`: the stop time was reached (IDA then forgets it).
    StopTime,
}

/// The result of one [`Ida::solve`] call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The time `y()`/`yp()` refer to.
    pub t: f64,
    /// Why the call returned.
    pub kind: StepKind,
}

/// Arguments of a Jacobian callback: J = dF/dy + cj dF/dyp.
#[derive(Debug)]
pub struct JacArgs<'a> {
    /// Time.
    pub t: f64,
    /// The scalar cj (proportional to the inverse of the step size).
    pub cj: f64,
    /// Current y.
    pub y: &'a [f64],
    /// Current y'.
    pub yp: &'a [f64],
    /// Residual F(t, y, y') at the current point.
    pub r: &'a [f64],
}

/// Dense column-major view of IDA's `SUNDenseMatrix`, already zeroed when the
/// callback runs. Out-of-range indices panic (and the panic is reported as
/// [`Error::Panic`]).
#[derive(Debug)]
pub struct DenseMatrixMut<'a> {
    data: &'a mut [f64],
    n: usize,
}

impl DenseMatrixMut<'_> {
    /// Number of rows (= columns).
    pub fn n(&self) -> usize {
        self.n
    }

    #[inline]
    fn index(&self, row: usize, col: usize) -> usize {
        assert!(
            row < self.n && col < self.n,
            "dense Jacobian index ({row}, {col}) out of range for n = {}",
            self.n
        );
        col * self.n + row
    }

    /// J[row, col] = v.
    #[inline]
    pub fn set(&mut self, row: usize, col: usize, v: f64) {
        let i = self.index(row, col);
        self.data[i] = v;
    }

    /// J[row, col] += v.
    #[inline]
    pub fn add(&mut self, row: usize, col: usize, v: f64) {
        let i = self.index(row, col);
        self.data[i] += v;
    }

    /// J[row, col].
    #[inline]
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.data[self.index(row, col)]
    }

    /// Column `col` (length n).
    pub fn column_mut(&mut self, col: usize) -> &mut [f64] {
        assert!(col < self.n, "column {col} out of range for n = {}", self.n);
        &mut self.data[col * self.n..(col + 1) * self.n]
    }

    /// All entries, column-major (length n*n).
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        self.data
    }
}

/// Compressed sparse column pattern, fixed for the life of the solver.
///
/// The entries of column `j` are `row_idx[col_ptr[j]..col_ptr[j + 1]]`, in
/// strictly increasing row order. With [`SparseFormat::Csr`] the same arrays
/// are read as row pointers and column indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SparsePattern {
    /// Matrix size (n x n).
    pub n: usize,
    /// Column pointers, length n + 1, starting at 0, non-decreasing.
    pub col_ptr: Vec<usize>,
    /// Row index of each stored entry, length nnz.
    pub row_idx: Vec<usize>,
}

impl SparsePattern {
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The full (dense) pattern of an n x n matrix.
    pub fn dense(n: usize) -> Self {
        SparsePattern {
            n,
            col_ptr: (0..=n).map(|j| j * n).collect(),
            row_idx: (0..n).flat_map(|_| 0..n).collect(),
        }
    }

    /// Check the structure: `col_ptr.len() == n + 1`, `col_ptr[0] == 0`,
    /// non-decreasing, `col_ptr[n] == nnz`, row indices `< n` and strictly
    /// increasing within each column.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.n;
        if self.col_ptr.len() != n + 1 {
            return Err(Error::Invalid(format!(
                "sparse pattern: col_ptr has length {}, expected n + 1 = {}",
                self.col_ptr.len(),
                n + 1
            )));
        }
        if self.col_ptr[0] != 0 {
            return Err(Error::Invalid(format!(
                "sparse pattern: col_ptr[0] = {}, expected 0",
                self.col_ptr[0]
            )));
        }
        if self.col_ptr[n] != self.row_idx.len() {
            return Err(Error::Invalid(format!(
                "sparse pattern: col_ptr[n] = {} but row_idx has {} entries",
                self.col_ptr[n],
                self.row_idx.len()
            )));
        }
        for j in 0..n {
            let (a, b) = (self.col_ptr[j], self.col_ptr[j + 1]);
            if b < a {
                return Err(Error::Invalid(format!(
                    "sparse pattern: col_ptr decreases at column {j} ({a} > {b})"
                )));
            }
            let rows = &self.row_idx[a..b];
            for (k, &r) in rows.iter().enumerate() {
                if r >= n {
                    return Err(Error::Invalid(format!(
                        "sparse pattern: row index {r} >= n = {n} in column {j}"
                    )));
                }
                if k > 0 && rows[k - 1] >= r {
                    return Err(Error::Invalid(format!(
                        "sparse pattern: row indices not strictly increasing in column {j}"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// Storage of the KLU matrix (see [`Ida::set_klu_solver_with_format`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SparseFormat {
    /// Compressed sparse column (`CSC_MAT`), the default.
    #[default]
    Csc,
    /// Compressed sparse row (`CSR_MAT`): the pattern's `col_ptr` are row
    /// pointers and `row_idx` are column indices.
    Csr,
}

/// Format of [`Ida::print_all_stats`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatsFormat {
    /// `SUN_OUTPUTFORMAT_TABLE`.
    Table,
    /// `SUN_OUTPUTFORMAT_CSV`.
    Csv,
}

/// Integrator counters and step information.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// `IDAGetNumSteps`.
    pub steps: i64,
    /// `IDAGetNumResEvals` (not counting the difference-quotient Jacobian).
    pub residual_evals: i64,
    /// `IDAGetNumJacEvals` (0 without a linear solver).
    pub jacobian_evals: i64,
    /// `IDAGetNumLinResEvals`: residual calls of the difference-quotient
    /// Jacobian.
    pub residual_evals_for_fd_jacobian: i64,
    /// `IDAGetNumLinSolvSetups`.
    pub linear_setups: i64,
    /// `IDAGetNumNonlinSolvIters`.
    pub nonlinear_iters: i64,
    /// `IDAGetNumNonlinSolvConvFails` ("NLS fails").
    pub nonlinear_conv_fails: i64,
    /// `IDAGetNumErrTestFails`.
    pub error_test_fails: i64,
    /// `IDAGetNumGEvals`.
    pub root_evals: i64,
    /// `IDAGetLastStep`.
    pub last_step: f64,
    /// `IDAGetLastOrder`.
    pub last_order: i32,
    /// `IDAGetCurrentStep`.
    pub current_step: f64,
    /// `IDAGetCurrentOrder`.
    pub current_order: i32,
    /// `IDAGetCurrentTime`.
    pub current_time: f64,
    /// `IDAGetNumStepSolveFails` ("NLS step fails": steps rejected because
    /// the nonlinear solve failed, including recoverable callback failures).
    pub step_solve_fails: i64,
}

/// State of the stop time, tracked because SUNDIALS 6.4.1 cannot clear it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StopTime {
    /// No stop time set (or IDA reached it and forgot it).
    Unset,
    /// A user stop time is active in IDA.
    User,
    /// Cleared by the user; neutralised in IDA with `sign * f64::MAX` once
    /// the integration direction is known (`applied` = the sign used).
    Cleared { applied: Option<f64> },
}

/// An IDA integrator with its vectors, linear solver and callbacks, and the
/// problem value `P` they work on.
///
/// The integrator owns its problem ([`Ida::with_problem`]): every callback
/// gets it as `&mut P`, and between IDA calls its owner reaches it through
/// [`Ida::problem`], [`Ida::problem_mut`] and [`Ida::solution_mut`]. The
/// borrow checker then proves what a shared `Rc<RefCell<P>>` could only check
/// at run time: IDA's callbacks (which run only inside `&mut self` calls such
/// as [`Ida::solve`]) and the owner never use the problem at the same time.
/// [`Ida::new`] makes an `Ida<()>` whose closures capture what they need.
///
/// Fields are dropped in declaration order, which is the order the C objects
/// must be freed in: IDA memory first, then linear solver and matrix, then
/// vectors, then the closures and the problem, then the context last.
pub struct Ida<P = ()> {
    mem: IdaMem,
    /// The sensitivities' own corrector, if set ([`Ida::set_sens_linear_corrector`]); IDAS does
    /// not own it, so it is freed after the IDA memory.
    sens_corrector: Option<sens_corrector::LinearCorrector>,
    linear: Option<LinearSystem>,
    yy: NVector,
    yp: NVector,
    scratch: NVector,
    /// The forward sensitivities' vectors, once [`Ida::sens_init`] was called (IDAS's own
    /// sensitivity memory is freed with the IDA memory).
    sens: Option<Box<sens::SensVectors>>,
    user_data: UserDataOwner,
    ctx: Context,
    n: usize,
    stop: StopTime,
    /// `calc_ic` or `solve` ran since the last `IDAInit`/`IDAReInit`, so IDA's
    /// one-time setup (linear solver `linit`, root-function initial check) is
    /// done and will not run again until `IDAReInit`.
    started: bool,
    /// Set when the linear solver or the root functions were changed while
    /// `started`: IDA would use them without their setup, so `solve` and
    /// `calc_ic` refuse until `reinit`.
    restart_required: Option<&'static str>,
    /// The type of the problem boxed in `user_data.problem`.
    problem: PhantomData<P>,
}

impl<P> std::fmt::Debug for Ida<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ida")
            .field("n", &self.n)
            .field("has_linear_solver", &self.linear.is_some())
            .finish_non_exhaustive()
    }
}

/// Name of an IDA (or IDALS) return flag, from SUNDIALS.
fn flag_name(flag: c_int, linear: bool) -> String {
    // SAFETY: both functions accept any flag value and return a fresh
    // `malloc`ed NUL-terminated string (or NULL on allocation failure).
    let p: *mut c_char = unsafe {
        if linear {
            sys::IDAGetLinReturnFlagName(c_long::from(flag))
        } else {
            sys::IDAGetReturnFlagName(c_long::from(flag))
        }
    };
    if p.is_null() {
        return format!("flag {flag}");
    }
    // SAFETY: `p` is a NUL-terminated string allocated with `malloc`, owned by
    // us: read it once, then `free` it.
    unsafe {
        let s = CStr::from_ptr(p).to_string_lossy().into_owned();
        sys::free(p.cast());
        s
    }
}

fn check_len(what: &str, got: usize, expected: usize) -> Result<(), Error> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::Invalid(format!("{what} has length {got}, expected {expected}")))
    }
}

impl Ida {
    /// Create the integrator (`IDACreate` + `IDAInit`) for F(t, y, y') = 0
    /// with residual closure `residual(t, y, yp, r)` filling `r`.
    ///
    /// Tolerances ([`Ida::set_tolerances`]) and a linear solver
    /// ([`Ida::set_dense_solver`] or [`Ida::set_klu_solver`]) must be set
    /// before [`Ida::solve`].
    pub fn new<F>(t0: f64, y0: &[f64], yp0: &[f64], mut residual: F) -> Result<Ida, Error>
    where
        F: FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    {
        Ida::with_problem(t0, y0, yp0, (), move |_: &mut (), t, y, yp, r| residual(t, y, yp, r))
    }

    /// Dense direct solver; `None` = IDA's internal difference-quotient
    /// Jacobian. Replaces (and frees) any previous linear solver.
    ///
    /// IDA initialises its linear solver only once, before the first step
    /// after `IDAInit`/`IDAReInit`; a solver replaced after `calc_ic`/`solve`
    /// would be used uninitialised, so `solve`/`calc_ic` then return
    /// [`Error::Invalid`] until [`Ida::reinit`] is called.
    pub fn set_dense_solver(&mut self, jac: Option<DenseJacFn>) -> Result<(), Error> {
        match jac {
            Some(mut j) => self.set_problem_dense_solver(move |_: &mut (), a, m| j(a, m)),
            None => {
                self.clear_slots();
                let system = self.new_dense_system()?;
                self.attach_linear_system(system)
            }
        }
    }

    /// Dense direct solver with a statically dispatched Jacobian closure
    /// (same as `set_dense_solver(Some(Box::new(jac)))` without the box).
    pub fn set_dense_solver_with<J>(&mut self, mut jac: J) -> Result<(), Error>
    where
        J: FnMut(&JacArgs, &mut DenseMatrixMut) -> CallbackResult + 'static,
    {
        self.set_problem_dense_solver(move |_: &mut (), a, m| jac(a, m))
    }

    /// KLU sparse solver (CSC) with a user Jacobian that fills `values`
    /// (len nnz, zeroed before the call) in the pattern's order. Replaces (and
    /// frees) any previous linear solver.
    pub fn set_klu_solver<J>(&mut self, pattern: SparsePattern, jac: J) -> Result<(), Error>
    where
        J: FnMut(&JacArgs, &mut [f64]) -> CallbackResult + 'static,
    {
        self.set_klu_solver_with_format(pattern, SparseFormat::Csc, jac)
    }

    /// KLU sparse solver with an explicit storage format. With
    /// [`SparseFormat::Csr`] the pattern describes rows (`col_ptr` = row
    /// pointers, `row_idx` = column indices) and `values` is in row order;
    /// KLU then solves with the transposed factorisation, like SUNDIALS'
    /// `idaRoberts_klu.c` example does.
    pub fn set_klu_solver_with_format<J>(
        &mut self,
        pattern: SparsePattern,
        format: SparseFormat,
        mut jac: J,
    ) -> Result<(), Error>
    where
        J: FnMut(&JacArgs, &mut [f64]) -> CallbackResult + 'static,
    {
        self.set_problem_klu_solver(pattern, format, move |_: &mut (), a, v| jac(a, v))
    }

    /// `IDARootInit`: find roots of the `nroots` functions g(t, y, yp, gout).
    /// `nroots = 0` disables root finding. Root functions cannot ask for a
    /// retry: [`CallbackError::Recoverable`] ends the integration with
    /// [`Error::Callback`], like `Fatal`. Changing the number of root
    /// functions resets the directions to "both". Changing the root functions
    /// after `calc_ic`/`solve` requires [`Ida::reinit`] before solving again
    /// (IDA only initialises root finding on its first step).
    pub fn set_roots<G>(&mut self, nroots: usize, mut g: G) -> Result<(), Error>
    where
        G: FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    {
        self.set_problem_roots(nroots, move |_: &mut (), t, y, yp, out| g(t, y, yp, out))
    }
}

impl<P: 'static> Ida<P> {
    /// Create the integrator (`IDACreate` + `IDAInit`) for F(t, y, y') = 0
    /// that owns `problem`: the residual closure `residual(problem, t, y, yp,
    /// r)` fills `r`, and the Jacobian closures
    /// ([`Ida::set_problem_dense_solver`], [`Ida::set_problem_klu_solver`])
    /// get the problem too.
    ///
    /// Tolerances ([`Ida::set_tolerances`]) and a linear solver must be set
    /// before [`Ida::solve`].
    pub fn with_problem<F>(t0: f64, y0: &[f64], yp0: &[f64], problem: P, residual: F) -> Result<Ida<P>, Error>
    where
        F: FnMut(&mut P, f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    {
        let n = y0.len();
        if n == 0 {
            return Err(Error::Invalid("the system has no unknowns".into()));
        }
        check_len("yp0", yp0.len(), n)?;
        let ctx = Context::new()?;
        let mut yy = NVector::new(n, &ctx)?;
        let mut yp = NVector::new(n, &ctx)?;
        let scratch = NVector::new(n, &ctx)?;
        yy.as_mut_slice().copy_from_slice(y0);
        yp.as_mut_slice().copy_from_slice(yp0);
        let user_data = UserDataOwner::new(UserData {
            n,
            problem: Erased::new(problem),
            residual: Erased::new(residual),
            nroots: 0,
            roots: None,
            jac: None,
            sparse: None,
            sens: None,
            sens_corrector: None,
            failure: None,
            last_message: String::with_capacity(256),
            has_message: false,
        });
        let mem = IdaMem::new(&ctx)?;
        let ida = Ida {
            mem,
            sens_corrector: None,
            linear: None,
            yy,
            yp,
            scratch,
            sens: None,
            user_data,
            ctx,
            n,
            stop: StopTime::Unset,
            started: false,
            restart_required: None,
            problem: PhantomData,
        };
        let ud = ida.user_data.ptr().cast();
        ida.capture_errors(ud)?;
        // SAFETY: `mem` is live; the residual trampoline is instantiated with
        // the closure type stored in `user_data.residual` and the problem type
        // stored in `user_data.problem`, whose boxed blocks
        // outlives the IDA memory (field order), and the vectors are live
        // serial vectors of length n (IDA copies them).
        let flag = unsafe {
            sys::IDAInit(
                ida.mem.raw(),
                Some(callbacks::residual_trampoline::<F, P>),
                t0,
                ida.yy.raw(),
                ida.yp.raw(),
            )
        };
        ida.check("IDAInit", flag)?;
        // SAFETY: `mem` is live and `ud` outlives it.
        let flag = unsafe { sys::IDASetUserData(ida.mem.raw(), ud) };
        ida.check("IDASetUserData", flag)?;
        Ok(ida)
    }

    /// Route IDA's error messages into the user data (see
    /// [`Ida::last_ida_message`]) instead of stderr.
    #[cfg(sundials_version_major = "6")]
    fn capture_errors(&self, ud: *mut std::ffi::c_void) -> Result<(), Error> {
        // SAFETY: `mem` is live; `ud` is the stable address of the boxed user
        // data, which outlives the IDA memory (field order); the handler only
        // touches that block.
        let flag = unsafe { sys::IDASetErrHandlerFn(self.mem.raw(), Some(callbacks::error_handler), ud) };
        self.check("IDASetErrHandlerFn", flag)
    }

    /// Route IDA's error messages into the user data (see
    /// [`Ida::last_ida_message`]) instead of SUNDIALS' logger.
    ///
    /// SUNDIALS 7 removed `IDASetErrHandlerFn`: errors go to a stack of
    /// handlers on the context, all of which are called, and the bottom one
    /// (`SUNLogErrHandlerFn`) prints to stderr. The stack is cleared and ours
    /// pushed alone, which is what `IDASetErrHandlerFn` did in 6.
    #[cfg(sundials_version_major = "7")]
    fn capture_errors(&self, ud: *mut std::ffi::c_void) -> Result<(), Error> {
        let ctx = self.ctx.raw();
        // SAFETY: `ctx` is live and owned by this `Ida`; popping its handlers
        // only frees their list nodes.
        let flag = unsafe { sys::SUNContext_ClearErrHandlers(ctx) };
        if flag != 0 {
            return Err(handles::sun_error("SUNContext_ClearErrHandlers", flag));
        }
        // SAFETY: `ctx` is live; `ud` is the stable address of the boxed user
        // data. Everything that can report to the context (IDA memory, linear
        // solver, matrix, vectors) is freed before the user data (field
        // order), and `SUNContext_Free`, which runs after it, only frees the
        // handler list without calling it.
        let flag = unsafe { sys::SUNContext_PushErrHandler(ctx, Some(callbacks::error_handler), ud) };
        if flag != 0 {
            return Err(handles::sun_error("SUNContext_PushErrHandler", flag));
        }
        Ok(())
    }

    /// Number of unknowns.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The problem the callbacks work on.
    pub fn problem(&self) -> &P {
        // SAFETY: `user_data.problem` was built from a `P` in `with_problem`
        // and is never replaced; callbacks, the only other users, run
        // inside calls that borrow `self` mutably, so none runs while this
        // shared borrow lives. The problem's allocation is disjoint from
        // `UserData`, which `&self` methods may still write (`clear_slots`).
        unsafe { &*(*self.ud()).problem.ptr.cast::<P>() }
    }

    /// The problem, mutably, between IDA calls.
    pub fn problem_mut(&mut self) -> &mut P {
        // SAFETY: as in `problem`; `&mut self` excludes every other borrow of
        // the problem (through `problem`, `solution_mut` or a callback).
        unsafe { &mut *(*self.ud()).problem.ptr.cast::<P>() }
    }

    /// The problem, mutably, with the current `y()` and `yp()`: for
    /// evaluating the problem at IDA's current solution.
    pub fn solution_mut(&mut self) -> (&mut P, &[f64], &[f64]) {
        // SAFETY: as in `problem_mut`; the vectors' data are separate
        // allocations owned by `yy` and `yp`, disjoint from the problem's.
        let p = unsafe { &mut *(*self.ud()).problem.ptr.cast::<P>() };
        (p, self.yy.as_slice(), self.yp.as_slice())
    }

    fn ud(&self) -> *mut UserData {
        self.user_data.ptr()
    }

    /// Forget any stored callback failure and error-handler message.
    fn clear_slots(&self) {
        // SAFETY: no callback is running (we are outside any IDA call) and no
        // reference into the user data is alive.
        unsafe {
            let ud = &mut *self.ud();
            ud.failure = None;
            ud.has_message = false;
            ud.last_message.clear();
        }
    }

    /// The last message IDA sent to its error handler (errors and warnings,
    /// e.g. the inactive-root warning) during the most recent wrapper call
    /// (every call that reaches IDA clears it first). With SUNDIALS 7
    /// (feature `vendored`) errors only: IDA 7 sends warnings to its logger.
    pub fn last_ida_message(&self) -> Option<String> {
        // SAFETY: no IDA call is running, so nothing writes the user data.
        let ud = unsafe { &*self.ud() };
        ud.has_message.then(|| ud.last_message.clone())
    }

    /// `IDAGetCurrentTime` and `IDAGetLastStep`: the interval `[t − h, t]` on which [`Ida::dky`]
    /// interpolates after a step. Cheaper than [`Ida::stats`] for use after every step.
    pub fn last_interval(&self) -> Result<(f64, f64), Error> {
        let (mut t, mut h) = (0.0, 0.0);
        // SAFETY: `mem` is live; `t` is a valid out-pointer.
        let flag = unsafe { sys::IDAGetCurrentTime(self.mem.raw(), &mut t) };
        self.check("IDAGetCurrentTime", flag)?;
        // SAFETY: `mem` is live; `h` is a valid out-pointer.
        let flag = unsafe { sys::IDAGetLastStep(self.mem.raw(), &mut h) };
        self.check("IDAGetLastStep", flag)?;
        Ok((t, h))
    }

    fn current_time_raw(&self) -> Option<f64> {
        let mut t = 0.0;
        // SAFETY: `mem` is live; `t` is a valid out-pointer.
        let flag = unsafe { sys::IDAGetCurrentTime(self.mem.raw(), &mut t) };
        (flag == sys::IDA_SUCCESS).then_some(t)
    }

    fn make_ida_error(&self, function: &'static str, flag: c_int, linear: bool) -> Error {
        let mut message = self.last_ida_message().unwrap_or_default();
        if message.is_empty() {
            message.push_str("no message from IDA");
        }
        if let Some(t) = self.current_time_raw() {
            message.push_str(&format!(" (IDA current time t = {t:e})"));
        }
        Error::Ida { function, flag, flag_name: flag_name(flag, linear), message }
    }

    /// Error for a failed call that may have run callbacks: a stored callback
    /// failure wins over IDA's generic flag.
    fn callback_or_ida_error(&self, function: &'static str, flag: c_int) -> Error {
        // SAFETY: the IDA call has returned; nothing else borrows the slot.
        let failure = unsafe { (*self.ud()).failure.take() };
        match failure {
            Some(Failure::Fatal { callback, message, t }) => Error::Callback { callback, message, t },
            Some(Failure::Panic { callback, message }) => Error::Panic { callback, message },
            None => self.make_ida_error(function, flag, false),
        }
    }

    fn check(&self, function: &'static str, flag: c_int) -> Result<(), Error> {
        if flag < 0 {
            Err(self.make_ida_error(function, flag, false))
        } else {
            Ok(())
        }
    }

    fn check_ls(&self, function: &'static str, flag: c_int) -> Result<(), Error> {
        if flag < 0 {
            Err(self.make_ida_error(function, flag, true))
        } else {
            Ok(())
        }
    }

    /// Relative tolerance and absolute tolerance(s).
    pub fn set_tolerances(&mut self, rtol: f64, atol: Atol) -> Result<(), Error> {
        self.clear_slots();
        match atol {
            Atol::Scalar(a) => {
                // SAFETY: `mem` is live.
                let flag = unsafe { sys::IDASStolerances(self.mem.raw(), rtol, a) };
                self.check("IDASStolerances", flag)
            }
            Atol::Vector(v) => {
                check_len("atol", v.len(), self.n)?;
                self.scratch.as_mut_slice().copy_from_slice(&v);
                // SAFETY: `mem` is live; IDA copies the vector's contents.
                let flag = unsafe { sys::IDASVtolerances(self.mem.raw(), rtol, self.scratch.raw()) };
                self.check("IDASVtolerances", flag)
            }
        }
    }

    /// Attach a new linear system, then free the previous one.
    fn attach_linear_system(&mut self, sys_new: LinearSystem) -> Result<(), Error> {
        // SAFETY: `mem`, the solver and the matrix are live; the solver and
        // matrix stay alive (owned by `self.linear`) until IDA is freed or
        // they are replaced by another successful call.
        let flag =
            unsafe { sys::IDASetLinearSolver(self.mem.raw(), sys_new.solver.raw(), sys_new.matrix.raw()) };
        // On failure `sys_new` is dropped here; IDA keeps no reference to it.
        self.check_ls("IDASetLinearSolver", flag)?;
        if self.started {
            self.restart_required = Some("the linear solver was replaced");
        }
        // IDA's previous interface memory was released by the call above, so
        // the previous solver and matrix can be freed now.
        self.linear = Some(sys_new);
        // SAFETY: no callback runs here; the Jacobian slot and its trampoline
        // registration are reset together (IDA now uses its DQ Jacobian).
        unsafe {
            (*self.ud()).jac = None;
            (*self.ud()).sparse = None;
        }
        Ok(())
    }

    fn new_dense_system(&self) -> Result<LinearSystem, Error> {
        let n = self.n as sys::sunindextype;
        // SAFETY: `ctx` is live; n > 0.
        let matrix =
            Matrix::from_raw(unsafe { sys::SUNDenseMatrix(n, n, self.ctx.raw()) }, "SUNDenseMatrix")?;
        // SAFETY: `yy` and `matrix` are live and compatible (n x n, serial).
        let solver = LinearSolver::from_raw(
            unsafe { sys::SUNLinSol_Dense(self.yy.raw(), matrix.raw(), self.ctx.raw()) },
            "SUNLinSol_Dense",
        )?;
        Ok(LinearSystem { solver, matrix })
    }

    /// Dense direct solver with a Jacobian closure `jac(problem, args,
    /// matrix)`. Replaces (and frees) any previous linear solver; see
    /// [`Ida::set_dense_solver`] for replacing it after the start.
    pub fn set_problem_dense_solver<J>(&mut self, jac: J) -> Result<(), Error>
    where
        J: FnMut(&mut P, &JacArgs, &mut DenseMatrixMut) -> CallbackResult + 'static,
    {
        self.clear_slots();
        let system = self.new_dense_system()?;
        self.attach_linear_system(system)?;
        // SAFETY: `mem` is live with a dense n x n matrix attached; the
        // trampoline is instantiated with `J` and with `P`, the type of the
        // boxed problem (fixed by `Ida<P>`), and the slot is empty (reset by
        // `attach_linear_system`) until the registration succeeded, so IDA
        // never calls the trampoline with a closure of another type.
        let flag = unsafe { sys::IDASetJacFn(self.mem.raw(), Some(callbacks::dense_jac_trampoline::<J, P>)) };
        self.check_ls("IDASetJacFn", flag)?;
        // SAFETY: no callback runs here.
        unsafe { (*self.ud()).jac = Some(Erased::new(jac)) };
        Ok(())
    }

    /// KLU sparse solver with a Jacobian closure `jac(problem, args,
    /// values)` that fills `values` (len nnz, zeroed before the call) in the
    /// pattern's order, stored as `format` says (see
    /// [`Ida::set_klu_solver_with_format`]). Replaces (and frees) any
    /// previous linear solver.
    pub fn set_problem_klu_solver<J>(
        &mut self,
        pattern: SparsePattern,
        format: SparseFormat,
        jac: J,
    ) -> Result<(), Error>
    where
        J: FnMut(&mut P, &JacArgs, &mut [f64]) -> CallbackResult + 'static,
    {
        self.clear_slots();
        check_len("sparse pattern size n", pattern.n, self.n)?;
        pattern.validate()?;
        let nnz = pattern.nnz();
        if nnz == 0 {
            return Err(Error::Invalid("sparse pattern has no entries".into()));
        }
        let to_idx = |v: &[usize]| -> Result<Vec<sys::sunindextype>, Error> {
            v.iter()
                .map(|&x| {
                    sys::sunindextype::try_from(x)
                        .map_err(|_| Error::Invalid(format!("index {x} overflows sunindextype")))
                })
                .collect()
        };
        let index = SparseIndex { ptrs: to_idx(&pattern.col_ptr)?, idx: to_idx(&pattern.row_idx)? };
        let n = self.n as sys::sunindextype;
        let kind = match format {
            SparseFormat::Csc => sys::CSC_MAT,
            SparseFormat::Csr => sys::CSR_MAT,
        } as c_int;
        // SAFETY: `ctx` is live; sizes are positive and fit sunindextype.
        let matrix = Matrix::from_raw(
            unsafe { sys::SUNSparseMatrix(n, n, nnz as sys::sunindextype, kind, self.ctx.raw()) },
            "SUNSparseMatrix",
        )?;
        // SAFETY: the matrix has n + 1 index pointers and nnz index values
        // (its NNZ was set to `nnz` above); the copies stay in bounds.
        unsafe {
            ptr::copy_nonoverlapping(
                index.ptrs.as_ptr(),
                sys::SUNSparseMatrix_IndexPointers(matrix.raw()),
                index.ptrs.len(),
            );
            ptr::copy_nonoverlapping(index.idx.as_ptr(), sys::SUNSparseMatrix_IndexValues(matrix.raw()), nnz);
        }
        // SAFETY: `yy` and `matrix` are live and compatible (serial, n x n
        // sparse).
        let solver = LinearSolver::from_raw(
            unsafe { sys::SUNLinSol_KLU(self.yy.raw(), matrix.raw(), self.ctx.raw()) },
            "SUNLinSol_KLU",
        )?;
        self.attach_linear_system(LinearSystem { solver, matrix })?;
        // SAFETY: no callback runs here; the pattern must be in place before
        // the trampoline can be called.
        unsafe { (*self.ud()).sparse = Some(index) };
        // SAFETY: `mem` is live with the sparse matrix attached; the
        // trampoline is instantiated with `J` and with `P`, the type of the
        // boxed problem, and the Jacobian slot stays
        // empty until the registration succeeded.
        let flag =
            unsafe { sys::IDASetJacFn(self.mem.raw(), Some(callbacks::sparse_jac_trampoline::<J, P>)) };
        self.check_ls("IDASetJacFn", flag)?;
        // SAFETY: no callback runs here.
        unsafe { (*self.ud()).jac = Some(Erased::new(jac)) };
        Ok(())
    }

    /// `IDASetId`: `true` = differential, `false` = algebraic.
    pub fn set_id(&mut self, differential: &[bool]) -> Result<(), Error> {
        self.clear_slots();
        check_len("id", differential.len(), self.n)?;
        for (d, &s) in self.scratch.as_mut_slice().iter_mut().zip(differential) {
            *d = if s { 1.0 } else { 0.0 };
        }
        // SAFETY: `mem` is live; IDA copies the vector.
        let flag = unsafe { sys::IDASetId(self.mem.raw(), self.scratch.raw()) };
        self.check("IDASetId", flag)
    }

    /// `IDASetSuppressAlg`: exclude algebraic components from the error test
    /// (needs [`Ida::set_id`]).
    pub fn set_suppress_alg(&mut self, on: bool) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetSuppressAlg(self.mem.raw(), c_int::from(on)) };
        self.check("IDASetSuppressAlg", flag)
    }

    /// `IDASetLineSearchOffIC`: turn the line search of [`Ida::calc_ic`] off (`true`) or on.
    pub fn set_line_search_off_ic(&mut self, off: bool) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetLineSearchOffIC(self.mem.raw(), c_int::from(off)) };
        self.check("IDASetLineSearchOffIC", flag)
    }

    /// [`Ida::set_roots`] with root functions `g(problem, t, y, yp, gout)`.
    pub fn set_problem_roots<G>(&mut self, nroots: usize, g: G) -> Result<(), Error>
    where
        G: FnMut(&mut P, f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    {
        self.clear_slots();
        let nrt = c_int::try_from(nroots)
            .map_err(|_| Error::Invalid(format!("{nroots} root functions is too many")))?;
        // SAFETY: no callback runs here. Emptying the slot first means that,
        // whatever the outcome of `IDARootInit`, IDA never calls a trampoline
        // with a closure of another type or a wrong length.
        unsafe {
            (*self.ud()).roots = None;
            (*self.ud()).nroots = 0;
        }
        let g_fn: sys::IDARootFn = if nroots == 0 { None } else { Some(callbacks::root_trampoline::<G, P>) };
        // SAFETY: `mem` is live; the trampoline matches `G` and the boxed
        // problem's type `P`.
        let flag = unsafe { sys::IDARootInit(self.mem.raw(), nrt, g_fn) };
        if self.started {
            self.restart_required = Some("the root functions were changed");
        }
        self.check("IDARootInit", flag)?;
        if nroots > 0 {
            // SAFETY: no callback runs here.
            unsafe {
                (*self.ud()).roots = Some(Erased::new(g));
                (*self.ud()).nroots = nroots;
            }
        }
        Ok(())
    }

    fn nroots(&self) -> usize {
        // SAFETY: no callback runs here.
        unsafe { (*self.ud()).nroots }
    }

    /// `IDASetRootDirection`: per root, +1 only increasing, -1 only
    /// decreasing, 0 both.
    pub fn set_root_directions(&mut self, dirs: &[i32]) -> Result<(), Error> {
        self.clear_slots();
        check_len("root directions", dirs.len(), self.nroots())?;
        let mut d: Vec<c_int> = dirs.to_vec();
        // SAFETY: `mem` is live; `d` has nrtfn entries; IDA copies them.
        let flag = unsafe { sys::IDASetRootDirection(self.mem.raw(), d.as_mut_ptr()) };
        self.check("IDASetRootDirection", flag)
    }

    /// `IDASetNoInactiveRootWarn`.
    pub fn set_no_inactive_root_warning(&mut self) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetNoInactiveRootWarn(self.mem.raw()) };
        self.check("IDASetNoInactiveRootWarn", flag)
    }

    /// `IDASetStopTime`. IDA forgets the stop time once it is reached
    /// ([`StepKind::StopTime`]).
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetStopTime(self.mem.raw(), t) };
        self.check("IDASetStopTime", flag)?;
        self.stop = StopTime::User;
        Ok(())
    }

    /// Disable a stop time set earlier.
    ///
    /// SUNDIALS 6.4.1 has no `IDAClearStopTime` (it appeared in 6.5.1), so
    /// this is emulated: at the next [`Ida::solve`] the stop time is moved to
    /// `±f64::MAX` in the direction of integration, where it never triggers.
    pub fn clear_stop_time(&mut self) -> Result<(), Error> {
        if self.stop != StopTime::Unset {
            self.stop = StopTime::Cleared { applied: None };
        }
        Ok(())
    }

    fn neutralise_stop_time(&mut self, tout: f64) -> Result<(), Error> {
        let StopTime::Cleared { applied } = self.stop else {
            return Ok(());
        };
        let mut nst: c_long = 0;
        // SAFETY: `mem` is live; out-pointer valid.
        let flag = unsafe { sys::IDAGetNumSteps(self.mem.raw(), &mut nst) };
        self.check("IDAGetNumSteps", flag)?;
        let direction = if nst > 0 {
            let mut h = 0.0;
            // SAFETY: `mem` is live; out-pointer valid.
            let flag = unsafe { sys::IDAGetCurrentStep(self.mem.raw(), &mut h) };
            self.check("IDAGetCurrentStep", flag)?;
            h
        } else {
            tout - self.current_time_raw().unwrap_or(tout)
        };
        let sign = if direction < 0.0 { -1.0 } else { 1.0 };
        if applied != Some(sign) {
            // SAFETY: `mem` is live.
            let flag = unsafe { sys::IDASetStopTime(self.mem.raw(), sign * f64::MAX) };
            self.check("IDASetStopTime", flag)?;
            self.stop = StopTime::Cleared { applied: Some(sign) };
        }
        Ok(())
    }

    /// `IDASetMaxStep` (0 = no limit).
    pub fn set_max_step(&mut self, h: f64) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetMaxStep(self.mem.raw(), h) };
        self.check("IDASetMaxStep", flag)
    }

    /// `IDASetInitStep` (0 = IDA's estimate).
    pub fn set_init_step(&mut self, h: f64) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetInitStep(self.mem.raw(), h) };
        self.check("IDASetInitStep", flag)
    }

    /// `IDASetMaxNumSteps` per `solve` call (default 500; <= 0 = default).
    pub fn set_max_num_steps(&mut self, n: i64) -> Result<(), Error> {
        self.clear_slots();
        let n = c_long::try_from(n)
            .map_err(|_| Error::Invalid(format!("max steps {n} does not fit a C long")))?;
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetMaxNumSteps(self.mem.raw(), n) };
        self.check("IDASetMaxNumSteps", flag)
    }

    /// `IDASetMaxOrd` (1..=5).
    pub fn set_max_order(&mut self, q: i32) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetMaxOrd(self.mem.raw(), q) };
        self.check("IDASetMaxOrd", flag)
    }

    /// Checks before a call that runs IDA's one-time setup or steps.
    fn ready_to_run(&mut self) -> Result<(), Error> {
        if self.linear.is_none() {
            return Err(Error::Invalid(
                "no linear solver: call set_dense_solver or set_klu_solver first".into(),
            ));
        }
        if let Some(why) = self.restart_required {
            return Err(Error::Invalid(format!("{why} after the integration started; call reinit first")));
        }
        self.started = true;
        Ok(())
    }

    /// `IDACalcIC`, then copies `IDAGetConsistentIC` into `y()`/`yp()`.
    pub fn calc_ic(&mut self, mode: IcMode, tout1: f64) -> Result<(), Error> {
        self.ready_to_run()?;
        self.clear_slots();
        let icopt = match mode {
            IcMode::YaYdp => sys::IDA_YA_YDP_INIT,
            IcMode::Y => sys::IDA_Y_INIT,
        };
        // SAFETY: `mem` is live and initialised; callbacks get the user data
        // registered in `new`.
        let flag = unsafe { sys::IDACalcIC(self.mem.raw(), icopt, tout1) };
        if flag < 0 {
            return Err(self.callback_or_ida_error("IDACalcIC", flag));
        }
        // SAFETY: `mem` is live; `yy`/`yp` are live serial vectors of length
        // n that IDA fills.
        let flag = unsafe { sys::IDAGetConsistentIC(self.mem.raw(), self.yy.raw(), self.yp.raw()) };
        self.check("IDAGetConsistentIC", flag)
    }

    /// `IDASolve` towards `tout`. Afterwards `y()`/`yp()` hold the solution at
    /// `step.t`.
    pub fn solve(&mut self, tout: f64, task: Task) -> Result<Step, Error> {
        if self.sens.as_ref().is_some_and(|v| v.stale) {
            return Err(Error::Invalid(
                "the sensitivities were switched off by reinit; call sens_reinit before solve".into(),
            ));
        }
        self.ready_to_run()?;
        self.neutralise_stop_time(tout)?;
        self.clear_slots();
        let itask = match task {
            Task::Normal => sys::IDA_NORMAL,
            Task::OneStep => sys::IDA_ONE_STEP,
        };
        let mut tret = 0.0;
        // SAFETY: `mem` is live and initialised; `yy`/`yp` are live serial
        // vectors of length n that IDA writes the solution into; callbacks
        // get the user data registered in `new`.
        let flag =
            unsafe { sys::IDASolve(self.mem.raw(), tout, &mut tret, self.yy.raw(), self.yp.raw(), itask) };
        let kind = match flag {
            sys::IDA_SUCCESS => StepKind::Reached,
            sys::IDA_ROOT_RETURN => StepKind::Root,
            sys::IDA_TSTOP_RETURN => {
                // IDA 6.4.1 unsets its stop time when it returns this flag.
                self.stop = StopTime::Unset;
                StepKind::StopTime
            }
            f if f < 0 => return Err(self.callback_or_ida_error("IDASolve", f)),
            f => {
                return Err(Error::Ida {
                    function: "IDASolve",
                    flag: f,
                    flag_name: flag_name(f, false),
                    message: "unexpected positive return flag".into(),
                })
            }
        };
        Ok(Step { t: tret, kind })
    }

    /// Current y (after `new`/`reinit`: y0; after `calc_ic`: the consistent
    /// y0; after `solve`: y at `step.t`).
    pub fn y(&self) -> &[f64] {
        self.yy.as_slice()
    }

    /// Current y', like [`Ida::y`].
    pub fn yp(&self) -> &[f64] {
        self.yp.as_slice()
    }

    /// `IDAGetRootInfo`: after [`StepKind::Root`], `out[i]` is +1 / -1 if
    /// g_i crossed zero increasing / decreasing, 0 otherwise.
    pub fn roots_found(&self, out: &mut [i32]) -> Result<(), Error> {
        let nroots = self.nroots();
        if nroots == 0 {
            return Err(Error::Invalid("no root functions are set".into()));
        }
        check_len("roots_found output", out.len(), nroots)?;
        self.clear_slots();
        // SAFETY: `mem` is live; `out` has nrtfn entries.
        let flag = unsafe { sys::IDAGetRootInfo(self.mem.raw(), out.as_mut_ptr()) };
        self.check("IDAGetRootInfo", flag)
    }

    /// `IDAGetDky`: k-th derivative of the interpolating polynomial at `t`
    /// (within the last step), without stepping.
    pub fn dky(&self, t: f64, k: i32, out: &mut [f64]) -> Result<(), Error> {
        check_len("dky output", out.len(), self.n)?;
        self.clear_slots();
        // SAFETY: `mem` and `scratch` are live; IDA writes n values into
        // `scratch`, which no Rust reference borrows at this time.
        let flag = unsafe { sys::IDAGetDky(self.mem.raw(), t, k, self.scratch.raw()) };
        self.check("IDAGetDky", flag)?;
        out.copy_from_slice(self.scratch.as_slice());
        Ok(())
    }

    /// `IDAReInit`: restart from (t0, y0, yp0), keeping the linear solver,
    /// root functions and options. Forward sensitivities, if any, are switched
    /// off until [`Ida::sens_reinit`] gives their values at `t0`.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], yp0: &[f64]) -> Result<(), Error> {
        check_len("y0", y0.len(), self.n)?;
        check_len("yp0", yp0.len(), self.n)?;
        self.clear_slots();
        self.yy.as_mut_slice().copy_from_slice(y0);
        self.yp.as_mut_slice().copy_from_slice(yp0);
        // SAFETY: `mem` is live; IDA copies the vectors.
        let flag = unsafe { sys::IDAReInit(self.mem.raw(), t0, self.yy.raw(), self.yp.raw()) };
        self.check("IDAReInit", flag)?;
        self.sens_off_after_reinit()?;
        self.started = false;
        self.restart_required = None;
        Ok(())
    }

    /// `IDAGetErrWeights`.
    pub fn err_weights(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("err_weights output", out.len(), self.n)?;
        self.clear_slots();
        // SAFETY: as in `dky`.
        let flag = unsafe { sys::IDAGetErrWeights(self.mem.raw(), self.scratch.raw()) };
        self.check("IDAGetErrWeights", flag)?;
        out.copy_from_slice(self.scratch.as_slice());
        Ok(())
    }

    /// `IDAGetEstLocalErrors`.
    pub fn estimated_local_errors(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("estimated_local_errors output", out.len(), self.n)?;
        self.clear_slots();
        // SAFETY: as in `dky`.
        let flag = unsafe { sys::IDAGetEstLocalErrors(self.mem.raw(), self.scratch.raw()) };
        self.check("IDAGetEstLocalErrors", flag)?;
        out.copy_from_slice(self.scratch.as_slice());
        Ok(())
    }

    /// Counters and step information.
    pub fn stats(&self) -> Result<Stats, Error> {
        self.clear_slots();
        let mem = self.mem.raw();
        let long = |name: &'static str,
                    f: unsafe extern "C" fn(*mut std::ffi::c_void, *mut c_long) -> c_int|
         -> Result<i64, Error> {
            let mut v: c_long = 0;
            // SAFETY: `mem` is live; `v` is a valid out-pointer; `f` is one of
            // IDA's `IDAGetNum*` getters with this exact signature.
            let flag = unsafe { f(mem, &mut v) };
            self.check(name, flag)?;
            #[allow(clippy::useless_conversion)] // `c_long` is 32-bit on some targets
            Ok(i64::from(v))
        };
        let real = |name: &'static str,
                    f: unsafe extern "C" fn(*mut std::ffi::c_void, *mut f64) -> c_int|
         -> Result<f64, Error> {
            let mut v = 0.0;
            // SAFETY: as above, for the `sunrealtype` getters.
            let flag = unsafe { f(mem, &mut v) };
            self.check(name, flag)?;
            Ok(v)
        };
        let int = |name: &'static str,
                   f: unsafe extern "C" fn(*mut std::ffi::c_void, *mut c_int) -> c_int|
         -> Result<i32, Error> {
            let mut v: c_int = 0;
            // SAFETY: as above, for the `int` getters.
            let flag = unsafe { f(mem, &mut v) };
            self.check(name, flag)?;
            Ok(v)
        };
        let has_ls = self.linear.is_some();
        Ok(Stats {
            steps: long("IDAGetNumSteps", sys::IDAGetNumSteps)?,
            residual_evals: long("IDAGetNumResEvals", sys::IDAGetNumResEvals)?,
            jacobian_evals: if has_ls { long("IDAGetNumJacEvals", sys::IDAGetNumJacEvals)? } else { 0 },
            residual_evals_for_fd_jacobian: if has_ls {
                long("IDAGetNumLinResEvals", sys::IDAGetNumLinResEvals)?
            } else {
                0
            },
            linear_setups: long("IDAGetNumLinSolvSetups", sys::IDAGetNumLinSolvSetups)?,
            nonlinear_iters: long("IDAGetNumNonlinSolvIters", sys::IDAGetNumNonlinSolvIters)?,
            nonlinear_conv_fails: long("IDAGetNumNonlinSolvConvFails", sys::IDAGetNumNonlinSolvConvFails)?,
            error_test_fails: long("IDAGetNumErrTestFails", sys::IDAGetNumErrTestFails)?,
            root_evals: long("IDAGetNumGEvals", sys::IDAGetNumGEvals)?,
            last_step: real("IDAGetLastStep", sys::IDAGetLastStep)?,
            last_order: int("IDAGetLastOrder", sys::IDAGetLastOrder)?,
            current_step: real("IDAGetCurrentStep", sys::IDAGetCurrentStep)?,
            current_order: int("IDAGetCurrentOrder", sys::IDAGetCurrentOrder)?,
            current_time: real("IDAGetCurrentTime", sys::IDAGetCurrentTime)?,
            step_solve_fails: long("IDAGetNumStepSolveFails", sys::IDAGetNumStepSolveFails)?,
        })
    }

    /// The text `IDAPrintAllStats` prints (table or CSV), as a string.
    pub fn print_all_stats(&self, format: StatsFormat) -> Result<String, Error> {
        if self.linear.is_none() {
            return Err(Error::Invalid("no linear solver attached".into()));
        }
        self.clear_slots();
        let fmt = match format {
            StatsFormat::Table => sys::SUNOutputFormat_SUN_OUTPUTFORMAT_TABLE,
            StatsFormat::Csv => sys::SUNOutputFormat_SUN_OUTPUTFORMAT_CSV,
        };
        let mut buf: *mut c_char = ptr::null_mut();
        let mut size: usize = 0;
        // SAFETY: valid out-pointers; glibc's `open_memstream` keeps them
        // updated until `fclose`.
        let file = unsafe { sys::open_memstream(&mut buf, &mut size) };
        if file.is_null() {
            return Err(Error::Null { function: "open_memstream" });
        }
        // SAFETY: `mem` is live; `file` is an open stream.
        let flag = unsafe { sys::IDAPrintAllStats(self.mem.raw(), file, fmt) };
        // SAFETY: `file` is open and closed exactly once; afterwards `buf`
        // holds `size` bytes (plus a NUL) allocated with `malloc`, which we
        // copy and then free.
        let text = unsafe {
            sys::fclose(file);
            let text = if buf.is_null() {
                String::new()
            } else {
                let bytes = std::slice::from_raw_parts(buf.cast::<u8>(), size);
                String::from_utf8_lossy(bytes).into_owned()
            };
            sys::free(buf.cast());
            text
        };
        self.check("IDAPrintAllStats", flag)?;
        Ok(text)
    }
}
