//! One RAII owner per SUNDIALS handle.
//!
//! Every owner holds a non-null handle that it created and frees it exactly
//! once in `Drop`. The order in which the owners are dropped is fixed by the
//! field order of [`crate::Ida`]; see the comment there.

use std::ffi::c_void;
use std::ptr::{self, NonNull};

use sundials_sys as sys;

use crate::Error;

/// Owns a `SUNContext`; freed last, after every object created from it.
pub(crate) struct Context(sys::SUNContext);

impl Context {
    pub(crate) fn new() -> Result<Self, Error> {
        let mut ctx: sys::SUNContext = ptr::null_mut();
        // SAFETY: `ctx` is a valid out-pointer; `comm_no_mpi()` is the
        // communicator of a non-MPI build (a null `void*` in SUNDIALS 6,
        // `SUN_COMM_NULL` in 7).
        let flag = unsafe { sys::SUNContext_Create(sys::comm_no_mpi(), &mut ctx) };
        if flag != 0 || ctx.is_null() {
            return Err(Error::Ida {
                function: "SUNContext_Create",
                flag,
                flag_name: "SUNContext_Create failure".into(),
                message: String::new(),
            });
        }
        let ctx = Context(ctx);
        #[cfg(sundials_version_major = "7")]
        ctx.warnings_to_stderr()?;
        Ok(ctx)
    }

    /// SUNDIALS 7 sends IDA's warnings (not its errors) to the context's
    /// logger, which prints them on stdout by default; send them to stderr
    /// instead, so that they never mix with a program's output, unless the
    /// user chose a destination with `SUNLOGGER_WARNING_FILENAME`.
    #[cfg(sundials_version_major = "7")]
    fn warnings_to_stderr(&self) -> Result<(), Error> {
        if std::env::var_os("SUNLOGGER_WARNING_FILENAME").is_some() {
            return Ok(());
        }
        let mut logger: sys::SUNLogger = ptr::null_mut();
        // SAFETY: the context is live; `logger` is a valid out-pointer.
        let flag = unsafe { sys::SUNContext_GetLogger(self.0, &mut logger) };
        if flag != 0 || logger.is_null() {
            return Err(sun_error("SUNContext_GetLogger", flag));
        }
        // SAFETY: `logger` is the context's live logger (owned and freed by
        // the context); "stderr" is a NUL-terminated name that SUNDIALS maps
        // to the `stderr` stream without opening a file.
        let flag = unsafe { sys::SUNLogger_SetWarningFilename(logger, c"stderr".as_ptr()) };
        if flag != 0 {
            return Err(sun_error("SUNLogger_SetWarningFilename", flag));
        }
        Ok(())
    }

    pub(crate) fn raw(&self) -> sys::SUNContext {
        self.0
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context was created by `SUNContext_Create`, is freed
        // only here, and every object created from it (IDA memory, solvers,
        // matrices, vectors) is owned by fields dropped before this one.
        unsafe {
            sys::SUNContext_Free(&mut self.0);
        }
    }
}

/// The error for a SUNDIALS 7 core function that returned a `SUNErrCode`
/// (these have no IDA flag name; `SUNGetErrMsg` describes the code).
#[cfg(sundials_version_major = "7")]
pub(crate) fn sun_error(function: &'static str, flag: sys::SUNErrCode) -> Error {
    // SAFETY: `SUNGetErrMsg` accepts any code and returns a pointer to a
    // static NUL-terminated string (or null).
    let p = unsafe { sys::SUNGetErrMsg(flag) };
    let message = if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null pointers from `SUNGetErrMsg` are static C strings.
        unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned()
    };
    Error::Ida { function, flag, flag_name: format!("SUNErrCode {flag}"), message }
}

/// Owns a serial `N_Vector`.
pub(crate) struct NVector {
    raw: sys::N_Vector,
    len: usize,
}

impl NVector {
    pub(crate) fn new(len: usize, ctx: &Context) -> Result<Self, Error> {
        let n = sys::sunindextype::try_from(len)
            .map_err(|_| Error::Invalid(format!("vector length {len} does not fit sunindextype")))?;
        // SAFETY: `ctx` is a live context; `n` is a non-negative length.
        let raw = unsafe { sys::N_VNew_Serial(n, ctx.raw()) };
        if raw.is_null() {
            return Err(Error::Null { function: "N_VNew_Serial" });
        }
        let v = NVector { raw, len };
        v.as_mut_slice_unchecked().fill(0.0);
        Ok(v)
    }

    pub(crate) fn raw(&self) -> sys::N_Vector {
        self.raw
    }

    pub(crate) fn as_slice(&self) -> &[f64] {
        if self.len == 0 {
            return &[];
        }
        // SAFETY: a serial vector created by `N_VNew_Serial(len)` owns a data
        // array of exactly `len` doubles that lives as long as the vector;
        // the returned borrow is tied to `&self`, and SUNDIALS only writes to
        // it during calls that take `&mut Ida`.
        unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(self.raw), self.len) }
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [f64] {
        self.as_mut_slice_unchecked()
    }

    /// Mutable view through `&self`: only used for scratch vectors whose
    /// contents are never borrowed across calls, and on fresh vectors.
    #[allow(clippy::mut_from_ref)]
    pub(crate) fn as_mut_slice_unchecked(&self) -> &mut [f64] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: as in `as_slice`; callers never keep another borrow of this
        // vector's data alive at the same time (the struct is `!Sync`, and
        // scratch data is only borrowed transiently inside one method).
        unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(self.raw), self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: created by `N_VNew_Serial`, destroyed only here; IDA keeps
        // its own clones, never this handle, beyond `IDAFree` (which runs
        // first, see `Ida`'s field order).
        unsafe { sys::N_VDestroy(self.raw) }
    }
}

/// Owns a `SUNMatrix`.
pub(crate) struct Matrix(NonNull<sys::_generic_SUNMatrix>);

impl Matrix {
    pub(crate) fn from_raw(raw: sys::SUNMatrix, function: &'static str) -> Result<Self, Error> {
        NonNull::new(raw).map(Matrix).ok_or(Error::Null { function })
    }
    pub(crate) fn raw(&self) -> sys::SUNMatrix {
        self.0.as_ptr()
    }
}

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: the matrix was created by a SUNDIALS constructor and is
        // destroyed only here, after the linear solver using it (see
        // `LinearSystem`'s field order) and after IDA's memory.
        unsafe { sys::SUNMatDestroy(self.raw()) }
    }
}

/// Owns a `SUNLinearSolver`.
pub(crate) struct LinearSolver(NonNull<sys::_generic_SUNLinearSolver>);

impl LinearSolver {
    pub(crate) fn from_raw(raw: sys::SUNLinearSolver, function: &'static str) -> Result<Self, Error> {
        NonNull::new(raw).map(LinearSolver).ok_or(Error::Null { function })
    }
    pub(crate) fn raw(&self) -> sys::SUNLinearSolver {
        self.0.as_ptr()
    }
}

impl Drop for LinearSolver {
    fn drop(&mut self) {
        // SAFETY: created by a SUNDIALS constructor, freed only here; IDA no
        // longer references it: either it was replaced by
        // `IDASetLinearSolver` (whose `lfree` dropped IDA's reference) or
        // `IDAFree` already ran.
        unsafe {
            sys::SUNLinSolFree(self.raw());
        }
    }
}

/// A linear solver together with the matrix it factors. Field order frees the
/// solver before the matrix.
pub(crate) struct LinearSystem {
    pub(crate) solver: LinearSolver,
    pub(crate) matrix: Matrix,
}

/// Owns the IDA memory block (`IDACreate`/`IDAFree`).
pub(crate) struct IdaMem(NonNull<c_void>);

impl IdaMem {
    pub(crate) fn new(ctx: &Context) -> Result<Self, Error> {
        // SAFETY: `ctx` is a live context.
        let raw = unsafe { sys::IDACreate(ctx.raw()) };
        NonNull::new(raw).map(IdaMem).ok_or(Error::Null { function: "IDACreate" })
    }
    pub(crate) fn raw(&self) -> *mut c_void {
        self.0.as_ptr()
    }
}

impl Drop for IdaMem {
    fn drop(&mut self) {
        let mut p = self.0.as_ptr();
        // SAFETY: `p` came from `IDACreate` and is freed only here. `IDAFree`
        // frees IDA's own vectors and its linear-solver interface memory but
        // not the user-owned solver, matrix and vectors, which are dropped
        // after this.
        unsafe { sys::IDAFree(&mut p) }
    }
}
