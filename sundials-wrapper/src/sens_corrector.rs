//! A corrector for the staggered sensitivities that solves their linear system exactly with the
//! caller's own factorisation, instead of IDAS's Newton iteration on the states' iteration
//! matrix.
//!
//! IDAS corrects the sensitivities after the states with a Newton iteration that shares the
//! states' iteration matrix (possibly factored at an older `cj`). When that iteration converges
//! too slowly it fails the step, which IDAS then retries with a smaller step and a fresh matrix:
//! the states' steps, and so their values, then differ from a run without sensitivities. The
//! sensitivity equations are linear, so one residual evaluation `r(0)` at the predicted
//! sensitivities and one solve `(F_y + cj·F_ẏ)·δ = −r(0)` give the corrector's exact solution;
//! this `SUNNonlinearSolver` does that with the caller's closure ([`Ida::set_sens_linear_corrector`])
//! and never touches IDA's linear solver, so the states' steps are those of a plain run.

use std::ffi::{c_int, c_long, c_void};

use sundials_sys as sys;

use crate::callbacks::{guarded, Erased, UserData};
use crate::{CallbackResult, Error, Ida, SensOut};

/// The layout of a `SUNDIALS` sensitivity wrapper vector's content
/// (`sundials_nvector_senswrapper.h`, unchanged since SUNDIALS 4; the header is not installed by
/// Debian, so it is written out).
#[repr(C)]
struct SensWrapperContent {
    vecs: *mut sys::N_Vector,
    nvecs: c_int,
    own_vecs: c_int,
}

/// The vectors of a sensitivity wrapper.
///
/// # Safety
/// `v` must be a live `N_Vector` of the sensitivity wrapper type.
unsafe fn wrapped<'a>(v: sys::N_Vector) -> &'a [sys::N_Vector] {
    // SAFETY: (caller contract) the content of a wrapper is a `SensWrapperContent` whose `vecs`
    // holds `nvecs` vectors.
    unsafe {
        let c = (*v).content.cast::<SensWrapperContent>();
        let n = usize::try_from((*c).nvecs).unwrap_or(0);
        if n == 0 || (*c).vecs.is_null() {
            return &[];
        }
        std::slice::from_raw_parts((*c).vecs, n)
    }
}

/// The corrector's failure flag: any negative value fails the step (`IDA_NLS_FAIL`); SUNDIALS 7
/// no longer has the `SUN_NLS_MEM_*` flags of 6.
const FAIL: c_int = -1;

/// The corrector's state, the content of its `SUNNonlinearSolver`.
struct Content {
    ud: *mut UserData,
    sys_fn: sys::SUNNonlinSolSysFn,
    /// The residual at the predicted sensitivities (a wrapper cloned from IDAS's on first use).
    res: sys::N_Vector,
    /// Iterations and convergence failures of the last solve (IDAS adds them to its counters
    /// after each solve).
    iters: c_long,
    fails: c_long,
}

/// What the corrector closure reads: the point and the residual of each parameter's
/// sensitivity equations at the predicted sensitivities.
pub struct SensCorrection<'a> {
    /// Time of the step being corrected.
    pub t: f64,
    /// IDA's `cj` of the step (`ẏ ≈ cj·y + …`): the corrections are solved with
    /// `F_y + cj·F_ẏ`.
    pub cj: f64,
    res: &'a [sys::N_Vector],
    n: usize,
}

impl SensCorrection<'_> {
    /// Number of parameters.
    pub fn ns(&self) -> usize {
        self.res.len()
    }

    /// The residual `r_k(0)` of parameter `k`'s sensitivity equations at the predicted values.
    pub fn residual(&self, k: usize) -> &[f64] {
        // SAFETY: the wrapper's vectors are live serial vectors of length `n`, read only during
        // the closure's call.
        unsafe { crate::callbacks::slice(self.res[k], self.n) }
    }
}

/// Owns the corrector's `SUNNonlinearSolver` (IDAS does not: `IDASetNonlinearSolverSensStg`
/// leaves the ownership with the caller). Dropped after the IDA memory (field order of [`Ida`]).
pub(crate) struct LinearCorrector(sys::SUNNonlinearSolver);

impl Drop for LinearCorrector {
    fn drop(&mut self) {
        // SAFETY: the solver was created in `set_sens_linear_corrector` and is freed once, here,
        // after `IDAFree` (field order), so IDAS no longer uses it; `free` below frees its
        // content.
        unsafe {
            sys::SUNNonlinSolFree(self.0);
        }
    }
}

unsafe extern "C" fn nls_type(_nls: sys::SUNNonlinearSolver) -> sys::SUNNonlinearSolver_Type {
    sys::SUNNonlinearSolver_Type_SUNNONLINEARSOLVER_ROOTFIND
}

unsafe extern "C" fn nls_ok(_nls: sys::SUNNonlinearSolver) -> c_int {
    0
}

unsafe extern "C" fn nls_setup(_nls: sys::SUNNonlinearSolver, _y: sys::N_Vector, _mem: *mut c_void) -> c_int {
    0
}

unsafe extern "C" fn nls_set_sys(nls: sys::SUNNonlinearSolver, f: sys::SUNNonlinSolSysFn) -> c_int {
    // SAFETY: `nls` is ours, its content a `Content` (set in `set_sens_linear_corrector`).
    unsafe { (*(*nls).content.cast::<Content>()).sys_fn = f };
    0
}

unsafe extern "C" fn nls_set_lsetup(_nls: sys::SUNNonlinearSolver, _f: sys::SUNNonlinSolLSetupFn) -> c_int {
    0
}

unsafe extern "C" fn nls_set_lsolve(_nls: sys::SUNNonlinearSolver, _f: sys::SUNNonlinSolLSolveFn) -> c_int {
    0
}

unsafe extern "C" fn nls_set_ctest(
    _nls: sys::SUNNonlinearSolver,
    _f: sys::SUNNonlinSolConvTestFn,
    _data: *mut c_void,
) -> c_int {
    0
}

unsafe extern "C" fn nls_set_max_iters(_nls: sys::SUNNonlinearSolver, _m: c_int) -> c_int {
    0
}

unsafe extern "C" fn nls_num_iters(nls: sys::SUNNonlinearSolver, out: *mut c_long) -> c_int {
    // SAFETY: as in `nls_set_sys`; `out` is IDAS's out-pointer.
    unsafe { *out = (*(*nls).content.cast::<Content>()).iters };
    0
}

unsafe extern "C" fn nls_cur_iter(_nls: sys::SUNNonlinearSolver, out: *mut c_int) -> c_int {
    // SAFETY: `out` is IDAS's out-pointer.
    unsafe { *out = 0 };
    0
}

unsafe extern "C" fn nls_num_fails(nls: sys::SUNNonlinearSolver, out: *mut c_long) -> c_int {
    // SAFETY: as in `nls_num_iters`.
    unsafe { *out = (*(*nls).content.cast::<Content>()).fails };
    0
}

unsafe extern "C" fn nls_free(nls: sys::SUNNonlinearSolver) -> c_int {
    if nls.is_null() {
        return 0;
    }
    // SAFETY: the content is the `Box<Content>` leaked in `set_sens_linear_corrector`, freed
    // once here with its residual wrapper; then the empty solver itself.
    unsafe {
        let c = Box::from_raw((*nls).content.cast::<Content>());
        if !c.res.is_null() {
            sys::N_VDestroy(c.res);
        }
        (*nls).content = std::ptr::null_mut();
        sys::SUNNonlinSolFreeEmpty(nls);
    }
    0
}

/// The corrector's solve: `r(0)` through IDAS's system function, then the closure's
/// corrections `δ_k = −(F_y + cj·F_ẏ)⁻¹·r_k(0)` into `ycor`.
///
/// # Safety
/// Called by IDAS only, on the solver made by `set_sens_linear_corrector::<L, P>`, with `ycor`
/// a sensitivity wrapper of `ns` serial vectors of length `n` and `mem` the IDA memory.
unsafe extern "C" fn nls_solve<L, P>(
    nls: sys::SUNNonlinearSolver,
    _y0: sys::N_Vector,
    ycor: sys::N_Vector,
    _w: sys::N_Vector,
    _tol: sys::sunrealtype,
    _call_lsetup: c_int,
    mem: *mut c_void,
) -> c_int
where
    L: FnMut(&mut P, &SensCorrection, &mut SensOut) -> CallbackResult + 'static,
    P: 'static,
{
    // SAFETY: see the function contract; the content is ours, and the user data, closure and
    // problem are borrowed as in the other trampolines (IDAS runs inside a `&mut Ida` call).
    unsafe {
        let c = &mut *(*nls).content.cast::<Content>();
        c.iters = 0;
        c.fails = 0;
        let Some(sys_fn) = c.sys_fn else { return FAIL };
        if c.res.is_null() {
            c.res = sys::N_VClone(ycor);
            if c.res.is_null() {
                return FAIL;
            }
        }
        sys::N_VConst(0.0, ycor);
        let flag = sys_fn(ycor, c.res, mem);
        if flag != 0 {
            c.fails += 1;
            return flag;
        }
        let (mut cj, mut t) = (0.0, 0.0);
        if sys::IDAGetCurrentCj(mem, &mut cj) != 0 || sys::IDAGetCurrentTime(mem, &mut t) != 0 {
            return FAIL;
        }
        let ud = c.ud;
        let n = (*ud).n;
        let Some(erased) = (*ud).sens_corrector.as_ref() else { return FAIL };
        let f = &mut *erased.ptr.cast::<L>();
        let p = &mut *(*ud).problem.ptr.cast::<P>();
        let args = SensCorrection { t, cj, res: wrapped(c.res), n };
        let mut out = SensOut { r: wrapped(ycor), n };
        c.iters += 1;
        match guarded(ud, "sensitivity corrector", t, true, || f(p, &args, &mut out)) {
            0 => 0,
            f if f > 0 => {
                c.fails += 1;
                sys::SUN_NLS_CONV_RECVR
            }
            _ => {
                c.fails += 1;
                FAIL
            }
        }
    }
}

impl<P: 'static> Ida<P> {
    /// Replaces IDAS's Newton corrector of the staggered sensitivities with an exact linear
    /// solve (module documentation): `solve(problem, args, out)` must write
    /// `out.get_mut(k) = −(F_y + args.cj·F_ẏ)⁻¹·args.residual(k)` at the step's point (the one
    /// the sensitivity residual was just evaluated at). After [`Ida::sens_init`].
    pub fn set_sens_linear_corrector<L>(&mut self, solve: L) -> Result<(), Error>
    where
        L: FnMut(&mut P, &SensCorrection, &mut SensOut) -> CallbackResult + 'static,
    {
        self.clear_slots();
        if self.sens.is_none() {
            return Err(Error::Invalid("sensitivities are not initialised".into()));
        }
        if self.sens_corrector.is_some() {
            return Err(Error::Invalid("the sensitivity corrector is already set".into()));
        }
        // SAFETY: `ctx` is live; the empty solver's ops are all NULL until set below.
        let nls = unsafe { sys::SUNNonlinSolNewEmpty(self.ctx.raw()) };
        if nls.is_null() {
            return Err(Error::Null { function: "SUNNonlinSolNewEmpty" });
        }
        let content =
            Box::new(Content { ud: self.ud(), sys_fn: None, res: std::ptr::null_mut(), iters: 0, fails: 0 });
        // SAFETY: `nls` is a fresh solver with an ops table; the content is freed by `nls_free`,
        // which `SUNNonlinSolFree` calls (owned by `LinearCorrector` from here on).
        unsafe {
            (*nls).content = Box::into_raw(content).cast();
            let ops = &mut *(*nls).ops;
            ops.gettype = Some(nls_type);
            ops.initialize = Some(nls_ok);
            ops.setup = Some(nls_setup);
            ops.solve = Some(nls_solve::<L, P>);
            ops.free = Some(nls_free);
            ops.setsysfn = Some(nls_set_sys);
            ops.setlsetupfn = Some(nls_set_lsetup);
            ops.setlsolvefn = Some(nls_set_lsolve);
            ops.setctestfn = Some(nls_set_ctest);
            ops.setmaxiters = Some(nls_set_max_iters);
            ops.getnumiters = Some(nls_num_iters);
            ops.getcuriter = Some(nls_cur_iter);
            ops.getnumconvfails = Some(nls_num_fails);
        }
        let owner = LinearCorrector(nls);
        // SAFETY: no callback runs here; the closure is in place before IDAS can call the solve.
        unsafe { (*self.ud()).sens_corrector = Some(Erased::new(solve)) };
        // SAFETY: `mem` is live with staggered sensitivities; `nls` lives until after IDAFree.
        let flag = unsafe { sys::IDASetNonlinearSolverSensStg(self.mem.raw(), nls) };
        if flag < 0 {
            return Err(self.make_ida_error("IDASetNonlinearSolverSensStg", flag, false));
        }
        self.sens_corrector = Some(owner);
        if self.started {
            self.restart_required = Some("the sensitivity corrector was replaced");
        }
        Ok(())
    }
}
