//! The user data block handed to IDA, and the `extern "C"` trampolines that
//! turn IDA's callbacks into calls of Rust closures.
//!
//! Every trampoline is generic over the closure type and the problem type, so
//! the closure call is statically dispatched. The closure lives in its own
//! heap allocation ([`Erased`]), the problem value the closures work on
//! (`P` of [`crate::Ida`]) in another; [`UserData`] lives in a third one
//! whose address is given to
//! `IDASetUserData` and to the error handler (`IDASetErrHandlerFn` in
//! SUNDIALS 6, `SUNContext_PushErrHandler` in 7) and never changes while IDA
//! lives.
//! Neither allocation moves when the owning [`crate::Ida`] is moved.
//!
//! A trampoline
//! 1. builds slices over the `N_Vector` data (no allocation),
//! 2. runs the closure inside `catch_unwind`, so a panic never unwinds into C,
//! 3. returns 0 (ok), +1 (recoverable) or -1 (fatal or panic) to IDA, and
//! 4. on a fatal error or a panic stores what happened in
//!    [`UserData::failure`], so that the wrapper call that was running can
//!    return [`crate::Error::Callback`] / [`crate::Error::Panic`] instead of
//!    IDA's generic failure flag.

use std::any::Any;
use std::ffi::{c_char, c_int, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys as sys;

use crate::{CallbackError, CallbackResult, DenseMatrixMut, JacArgs};

/// A boxed value whose type is erased, freed with the right destructor.
pub(crate) struct Erased {
    pub(crate) ptr: *mut c_void,
    drop_fn: unsafe fn(*mut c_void),
}

unsafe fn drop_boxed<F>(p: *mut c_void) {
    // SAFETY: (caller contract) `p` came from `Box::<F>::into_raw` in
    // `Erased::new::<F>` and is dropped exactly once.
    drop(unsafe { Box::from_raw(p.cast::<F>()) });
}

impl Erased {
    pub(crate) fn new<F: 'static>(f: F) -> Self {
        Erased { ptr: Box::into_raw(Box::new(f)).cast(), drop_fn: drop_boxed::<F> }
    }
}

impl Drop for Erased {
    fn drop(&mut self) {
        // SAFETY: `ptr` and `drop_fn` were built together for the same `F` in
        // `Erased::new`, and `drop` runs once.
        unsafe { (self.drop_fn)(self.ptr) }
    }
}

/// What a callback reported before IDA was told to stop.
#[derive(Debug)]
pub(crate) enum Failure {
    Fatal { callback: &'static str, message: String, t: f64 },
    Panic { callback: &'static str, message: String },
}

/// The sparsity pattern, in SUNDIALS' index type, copied into the matrix
/// before each Jacobian call (`SUNMatZero` clears the index arrays too).
pub(crate) struct SparseIndex {
    pub(crate) ptrs: Vec<sys::sunindextype>,
    pub(crate) idx: Vec<sys::sunindextype>,
}

/// Everything the callbacks need. Lives in a `Box` at a stable address.
pub(crate) struct UserData {
    pub(crate) n: usize,
    /// The problem value (`P` of [`crate::Ida`]), handed as `&mut P` to every
    /// callback and, between IDA calls, to the owner of the `Ida`.
    pub(crate) problem: Erased,
    pub(crate) residual: Erased,
    pub(crate) nroots: usize,
    pub(crate) roots: Option<Erased>,
    pub(crate) jac: Option<Erased>,
    pub(crate) sparse: Option<SparseIndex>,
    /// The forward sensitivity residual closure ([`crate::Ida::sens_init`]).
    pub(crate) sens: Option<Erased>,
    /// The sensitivities' corrector closure ([`crate::Ida::set_sens_linear_corrector`]).
    pub(crate) sens_corrector: Option<Erased>,
    /// First fatal error or panic since the slot was last cleared.
    pub(crate) failure: Option<Failure>,
    /// Last message IDA sent to the error handler since the slot was cleared.
    pub(crate) last_message: String,
    /// Whether `last_message` holds anything (the `String` keeps capacity).
    pub(crate) has_message: bool,
}

fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&'static str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "<non-string panic payload>".to_owned()
    }
}

/// Run `f`, catching panics; translate the outcome into IDA's convention.
///
/// # Safety
/// `ud` must point to the live `UserData` of the running solver, and no other
/// reference to its `failure` field may be alive.
pub(crate) unsafe fn guarded(
    ud: *mut UserData,
    callback: &'static str,
    t: f64,
    recoverable_allowed: bool,
    f: impl FnOnce() -> CallbackResult,
) -> c_int {
    let outcome = catch_unwind(AssertUnwindSafe(f));
    let failure = match outcome {
        Ok(Ok(())) => return 0,
        Ok(Err(CallbackError::Recoverable)) if recoverable_allowed => return 1,
        Ok(Err(CallbackError::Recoverable)) => Failure::Fatal {
            callback,
            message: "returned CallbackError::Recoverable, which IDA cannot recover from here".to_owned(),
            t,
        },
        Ok(Err(CallbackError::Fatal(message))) => Failure::Fatal { callback, message, t },
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            // Dropping a payload can itself panic; never let that reach C.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
            Failure::Panic { callback, message }
        }
    };
    // SAFETY: (caller contract) `ud` is live and its `failure` field is not
    // borrowed; only that field is touched.
    let slot = unsafe { &mut (*ud).failure };
    // Keep the first failure: later ones are usually consequences.
    if slot.is_none() {
        *slot = Some(failure);
    }
    -1
}

/// Slice over a serial `N_Vector`'s data.
///
/// # Safety
/// `v` must be a live serial vector of length `n` whose data is not mutably
/// aliased for `'a`.
pub(crate) unsafe fn slice<'a>(v: sys::N_Vector, n: usize) -> &'a [f64] {
    if n == 0 {
        return &[];
    }
    // SAFETY: (caller contract) the data array holds `n` doubles.
    unsafe {
        debug_assert_eq!(sys::N_VGetLength(v), n as sys::sunindextype);
        std::slice::from_raw_parts(sys::N_VGetArrayPointer(v), n)
    }
}

/// Mutable slice over a serial `N_Vector`'s data.
///
/// # Safety
/// As for [`slice`], and the data must not be aliased at all for `'a`.
pub(crate) unsafe fn slice_mut<'a>(v: sys::N_Vector, n: usize) -> &'a mut [f64] {
    if n == 0 {
        return &mut [];
    }
    // SAFETY: (caller contract) the data array holds `n` doubles, unaliased.
    unsafe {
        debug_assert_eq!(sys::N_VGetLength(v), n as sys::sunindextype);
        std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(v), n)
    }
}

/// `IDAResFn` trampoline for a residual closure of type `F`.
///
/// # Safety
/// Called by IDA only, with `user_data` = the solver's `UserData` whose
/// `residual` was built from an `F`; `yy`, `yp`, `rr` are distinct serial
/// vectors of length `n`.
pub(crate) unsafe extern "C" fn residual_trampoline<F, P>(
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int
where
    F: FnMut(&mut P, f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    P: 'static,
{
    let ud = user_data.cast::<UserData>();
    // SAFETY: see the function contract. IDA passes three different vectors
    // (the residual output is never one of the inputs), so the shared and the
    // mutable slices do not alias; the closure and the problem live in their
    // own allocations, disjoint from `UserData` and from each other, and IDA
    // does not re-enter the residual. No other reference to the problem is
    // alive: the IDA call that runs this callback borrows the `Ida` mutably.
    unsafe {
        let n = (*ud).n;
        let f = &mut *(*ud).residual.ptr.cast::<F>();
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        let y = slice(yy, n);
        let ypv = slice(yp, n);
        let r = slice_mut(rr, n);
        guarded(ud, "residual", t, true, || f(p, t, y, ypv, r))
    }
}

/// `IDARootFn` trampoline for a root closure of type `G`.
///
/// # Safety
/// Called by IDA only, with `user_data` = the solver's `UserData` whose
/// `roots` was built from a `G` and `problem` from a `P`; `gout` has `nroots`
/// entries.
pub(crate) unsafe extern "C" fn root_trampoline<G, P>(
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    gout: *mut sys::sunrealtype,
    user_data: *mut c_void,
) -> c_int
where
    G: FnMut(&mut P, f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    P: 'static,
{
    let ud = user_data.cast::<UserData>();
    // SAFETY: see the function contract; `gout` is IDA's own array of
    // `nrtfn` doubles, disjoint from the vectors' data; the problem is
    // borrowed as in `residual_trampoline`.
    unsafe {
        let n = (*ud).n;
        let nroots = (*ud).nroots;
        let Some(erased) = (*ud).roots.as_ref() else {
            return -1;
        };
        let g = &mut *erased.ptr.cast::<G>();
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        let y = slice(yy, n);
        let ypv = slice(yp, n);
        let out: &mut [f64] =
            if nroots == 0 { &mut [] } else { std::slice::from_raw_parts_mut(gout, nroots) };
        guarded(ud, "roots", t, false, || g(p, t, y, ypv, out))
    }
}

/// `IDALsJacFn` trampoline for a dense Jacobian closure of type `J`.
///
/// # Safety
/// Called by IDA only, with `user_data` = the solver's `UserData` whose `jac`
/// was built from a `J` and `problem` from a `P`; `jac` is the `n x n` dense
/// matrix attached to IDA.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn dense_jac_trampoline<J, P>(
    t: sys::sunrealtype,
    cj: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int
where
    J: FnMut(&mut P, &JacArgs, &mut DenseMatrixMut) -> CallbackResult + 'static,
    P: 'static,
{
    let ud = user_data.cast::<UserData>();
    // SAFETY: see the function contract. A dense `n x n` SUNMatrix stores
    // its entries contiguously, column-major, in `n*n` doubles that are
    // disjoint from the vectors' data; the problem is borrowed as in
    // `residual_trampoline`.
    unsafe {
        let n = (*ud).n;
        let Some(erased) = (*ud).jac.as_ref() else {
            return -1;
        };
        let f = &mut *erased.ptr.cast::<J>();
        let data: &mut [f64] = if n == 0 {
            &mut []
        } else {
            std::slice::from_raw_parts_mut(sys::SUNDenseMatrix_Data(jac), n * n)
        };
        data.fill(0.0);
        let args = JacArgs { t, cj, y: slice(yy, n), yp: slice(yp, n), r: slice(rr, n) };
        let mut m = DenseMatrixMut { data, n };
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        guarded(ud, "jacobian", t, true, || f(p, &args, &mut m))
    }
}

/// `IDALsJacFn` trampoline for a sparse (KLU) Jacobian closure of type `J`.
///
/// # Safety
/// Called by IDA only, with `user_data` = the solver's `UserData` whose `jac`
/// was built from a `J`, whose `problem` was built from a `P` and whose
/// `sparse` holds the pattern the `jac` matrix was allocated for (`n+1`
/// pointers, `nnz` indices and values).
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn sparse_jac_trampoline<J, P>(
    t: sys::sunrealtype,
    cj: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int
where
    J: FnMut(&mut P, &JacArgs, &mut [f64]) -> CallbackResult + 'static,
    P: 'static,
{
    let ud = user_data.cast::<UserData>();
    // SAFETY: see the function contract. The matrix was created with
    // exactly `nnz = idx.len()` entries and `n+1 = ptrs.len()` pointers, so
    // the copies stay in bounds; its arrays are disjoint from everything else.
    // The problem is borrowed as in `residual_trampoline`.
    unsafe {
        let n = (*ud).n;
        let (Some(erased), Some(sp)) = ((*ud).jac.as_ref(), (*ud).sparse.as_ref()) else {
            return -1;
        };
        let f = &mut *erased.ptr.cast::<J>();
        let nnz = sp.idx.len();
        std::ptr::copy_nonoverlapping(
            sp.ptrs.as_ptr(),
            sys::SUNSparseMatrix_IndexPointers(jac),
            sp.ptrs.len(),
        );
        let values: &mut [f64] = if nnz == 0 {
            &mut []
        } else {
            std::ptr::copy_nonoverlapping(sp.idx.as_ptr(), sys::SUNSparseMatrix_IndexValues(jac), nnz);
            std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_Data(jac), nnz)
        };
        values.fill(0.0);
        let args = JacArgs { t, cj, y: slice(yy, n), yp: slice(yp, n), r: slice(rr, n) };
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        guarded(ud, "jacobian", t, true, || f(p, &args, values))
    }
}

/// `IDASensResFn` trampoline for a sensitivity residual closure of type `S`.
///
/// # Safety
/// Called by IDAS only, with `user_data` = the solver's `UserData` whose `sens` was built from
/// an `S` and `problem` from a `P`; `yy`, `yp`, `rr` are serial vectors of length `n`, and
/// `yys`, `yps`, `rrs` arrays of `ns` such vectors, the outputs distinct from the inputs.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn sens_residual_trampoline<S, P>(
    ns: c_int,
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    yys: *mut sys::N_Vector,
    yps: *mut sys::N_Vector,
    rrs: *mut sys::N_Vector,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int
where
    S: FnMut(&mut P, &crate::SensArgs, &mut crate::SensOut) -> CallbackResult + 'static,
    P: 'static,
{
    let ud = user_data.cast::<UserData>();
    // SAFETY: see the function contract. The pointer arrays hold `ns` vectors each (IDAS's
    // own arrays, alive during the call); the closure and the problem live in their own
    // allocations, borrowed as in `residual_trampoline`.
    unsafe {
        let n = (*ud).n;
        let Some(erased) = (*ud).sens.as_ref() else {
            return -1;
        };
        let f = &mut *erased.ptr.cast::<S>();
        let ns = usize::try_from(ns).unwrap_or(0);
        let (s, sp, out) = if ns == 0 {
            (&[][..], &[][..], &[][..])
        } else {
            (
                std::slice::from_raw_parts(yys, ns),
                std::slice::from_raw_parts(yps, ns),
                std::slice::from_raw_parts(rrs, ns),
            )
        };
        let args = crate::SensArgs { t, y: slice(yy, n), yp: slice(yp, n), r: slice(rr, n), s, sp, n };
        let mut o = crate::SensOut { r: out, n };
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        guarded(ud, "sensitivity residual", t, true, || f(p, &args, &mut o))
    }
}

/// A C string IDA handed over, or `""` for null.
///
/// # Safety
/// `p` is null or a NUL-terminated string that lives for `'a`.
unsafe fn c_text<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    if p.is_null() {
        std::borrow::Cow::Borrowed("")
    } else {
        // SAFETY: (caller contract) NUL-terminated and alive for `'a`.
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// Replace the stored message with `[module kind code in function] msg`.
///
/// # Safety
/// `ud` must point to the live `UserData` of the solver, and no other
/// reference into it may be alive (error handlers run outside user callbacks).
unsafe fn store_message(ud: *mut UserData, module: &str, kind: &str, code: c_int, function: &str, msg: &str) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        use std::fmt::Write;
        // SAFETY: (caller contract) `ud` is live and not otherwise borrowed.
        let ud = unsafe { &mut *ud };
        ud.last_message.clear();
        let _ = write!(ud.last_message, "[{module} {kind} {code} in {function}] {msg}");
        ud.has_message = true;
    }));
}

/// `IDAErrHandlerFn` (SUNDIALS 6): store the message instead of printing it.
///
/// # Safety
/// Called by IDA only, with `eh_data` = the solver's `UserData`, and
/// NUL-terminated (or null) strings.
#[cfg(sundials_version_major = "6")]
pub(crate) unsafe extern "C" fn error_handler(
    error_code: c_int,
    module: *const c_char,
    function: *const c_char,
    msg: *mut c_char,
    eh_data: *mut c_void,
) {
    // SAFETY: IDA passes NUL-terminated C strings (or null) that live for the
    // duration of this call.
    let (module, function, msg) = unsafe { (c_text(module), c_text(function), c_text(msg)) };
    let kind = if error_code == sys::IDA_WARNING { "warning" } else { "error" };
    // SAFETY: `eh_data` is the solver's `UserData` (registered in
    // `Ida::new`); IDA calls the handler outside of any user callback, so no
    // other reference into it is alive.
    unsafe { store_message(eh_data.cast(), &module, kind, error_code, &function, &msg) };
}

/// `SUNErrHandlerFn` (SUNDIALS 7): store the message instead of logging it.
///
/// SUNDIALS 7 replaced IDA's error handler with a stack of handlers on the
/// `SUNContext`; IDA reports its failures there with its own flag as the
/// error code (warnings go to the `SUNLogger` instead, see
/// `handles::Context::new`). There is no module name any more, so the source
/// file's stem stands in for it (`IDA`, `IDA_LS`, `IDA_IC`...).
///
/// # Safety
/// Called by SUNDIALS only, with `err_user_data` = the solver's `UserData`,
/// and NUL-terminated (or null) strings.
#[cfg(sundials_version_major = "7")]
pub(crate) unsafe extern "C" fn error_handler(
    _line: c_int,
    function: *const c_char,
    file: *const c_char,
    msg: *const c_char,
    err_code: sys::SUNErrCode,
    err_user_data: *mut c_void,
    _sunctx: sys::SUNContext,
) {
    // SAFETY: SUNDIALS passes NUL-terminated C strings (or null) that live for
    // the duration of this call.
    let (function, file, msg) = unsafe { (c_text(function), c_text(file), c_text(msg)) };
    let stem = file.rsplit(['/', '\\']).next().unwrap_or("").split('.').next().unwrap_or("");
    let module = if stem.is_empty() { "SUNDIALS".to_owned() } else { stem.to_ascii_uppercase() };
    // SAFETY: `err_user_data` is the solver's `UserData` (pushed in
    // `Ida::new`); SUNDIALS calls the handler outside of any user callback,
    // so no other reference into it is alive.
    unsafe { store_message(err_user_data.cast(), &module, "error", err_code, &function, &msg) };
}

/// Owns the boxed [`UserData`] through a raw pointer, so that the C side and
/// the wrapper never hold conflicting Rust references to it. The allocation
/// never moves, whatever happens to the owning [`crate::Ida`].
pub(crate) struct UserDataOwner(std::ptr::NonNull<UserData>);

impl UserDataOwner {
    pub(crate) fn new(ud: UserData) -> Self {
        UserDataOwner(std::ptr::NonNull::from(Box::leak(Box::new(ud))))
    }

    /// The stable address given to IDA.
    pub(crate) fn ptr(&self) -> *mut UserData {
        self.0.as_ptr()
    }
}

impl Drop for UserDataOwner {
    fn drop(&mut self) {
        // SAFETY: the pointer came from `Box::leak` in `new` and is freed only
        // here, after `IDAFree` (field order of `Ida`), so IDA can no longer
        // call back into it.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}
