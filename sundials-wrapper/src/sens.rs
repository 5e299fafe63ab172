//! Forward sensitivities (IDAS): `IDASensInit` with a user sensitivity residual, the staggered
//! corrector, tolerances, re-initialisation and the interpolated sensitivities.
//!
//! For `ns` parameters `p_k` the sensitivities `s_k = ∂y/∂p_k` satisfy the linear DAE
//! `F_y s_k + F_ẏ ṡ_k + F_p,k = 0`; the closure given to [`Ida::sens_init`] computes its
//! residual for every `k` at once ([`SensArgs`], [`SensOut`]). Sensitivities are passed in and
//! out as one flat slice of `ns·n` values, parameter after parameter (`s[k·n + i]`).
//!
//! [`Ida::reinit`] switches the sensitivities off (`IDASensToggleOff`): IDA's own
//! [`Ida::calc_ic`] would otherwise correct them with the states, and the caller is the one who
//! knows their consistent values after a restart. [`Ida::sens_reinit`] switches them on again,
//! and [`Ida::solve`] refuses to step until it has been called.

use std::ffi::c_int;

use sundials_sys as sys;

use crate::callbacks::{self, Erased};
use crate::handles::NVector;
use crate::{check_len, CallbackResult, Error, Ida};

/// The vectors the sensitivities are handed to IDAS in and read back through (IDAS copies
/// them; it keeps no pointer into them).
pub(crate) struct SensVectors {
    pub(crate) ns: usize,
    values: Vec<NVector>,
    derivatives: Vec<NVector>,
    value_ptrs: Vec<sys::N_Vector>,
    derivative_ptrs: Vec<sys::N_Vector>,
    /// The sensitivities were switched off by a re-initialisation and not set again.
    pub(crate) stale: bool,
}

/// The sensitivities' counters ([`Ida::sens_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensStats {
    /// Calls of the sensitivity residual.
    pub residual_evals: i64,
    /// Iterations of the sensitivities' corrector.
    pub nonlinear_iters: i64,
    /// Its convergence failures (each one retries the step).
    pub nonlinear_conv_fails: i64,
    /// Linear solver setups it asked for.
    pub linear_setups: i64,
}

/// What the sensitivity residual closure reads: the point and every parameter's `s_k`, `ṡ_k`.
pub struct SensArgs<'a> {
    /// Time.
    pub t: f64,
    /// The states' values.
    pub y: &'a [f64],
    /// Their derivatives.
    pub yp: &'a [f64],
    /// The residual `F(t, y, ẏ)` at the point.
    pub r: &'a [f64],
    pub(crate) s: &'a [sys::N_Vector],
    pub(crate) sp: &'a [sys::N_Vector],
    pub(crate) n: usize,
}

impl SensArgs<'_> {
    /// Number of parameters.
    pub fn ns(&self) -> usize {
        self.s.len()
    }

    /// `s_k = ∂y/∂p_k`.
    pub fn s(&self, k: usize) -> &[f64] {
        // SAFETY: IDAS hands `ns` live serial vectors of length `n` (the
        // trampoline's contract), read only during this call; `k` is bounds
        // checked by the slice index.
        unsafe { callbacks::slice(self.s[k], self.n) }
    }

    /// `ṡ_k`.
    pub fn sp(&self, k: usize) -> &[f64] {
        // SAFETY: as in `s`.
        unsafe { callbacks::slice(self.sp[k], self.n) }
    }
}

/// Where the sensitivity residual closure writes: one residual per parameter.
pub struct SensOut<'a> {
    pub(crate) r: &'a [sys::N_Vector],
    pub(crate) n: usize,
}

impl SensOut<'_> {
    /// The residual of parameter `k`'s sensitivity equations, to be filled.
    pub fn get_mut(&mut self, k: usize) -> &mut [f64] {
        // SAFETY: IDAS hands `ns` live serial output vectors of length `n`,
        // distinct from the inputs; `&mut self` makes each borrow exclusive.
        unsafe { callbacks::slice_mut(self.r[k], self.n) }
    }
}

impl SensVectors {
    fn new(ns: usize, n: usize, ctx: &crate::handles::Context) -> Result<Self, Error> {
        let values = (0..ns).map(|_| NVector::new(n, ctx)).collect::<Result<Vec<_>, _>>()?;
        let derivatives = (0..ns).map(|_| NVector::new(n, ctx)).collect::<Result<Vec<_>, _>>()?;
        let value_ptrs = values.iter().map(NVector::raw).collect();
        let derivative_ptrs = derivatives.iter().map(NVector::raw).collect();
        Ok(SensVectors { ns, values, derivatives, value_ptrs, derivative_ptrs, stale: false })
    }

    fn load(&mut self, s: &[f64], sp: &[f64]) {
        let n = s.len() / self.ns.max(1);
        for k in 0..self.ns {
            self.values[k].as_mut_slice().copy_from_slice(&s[k * n..(k + 1) * n]);
            self.derivatives[k].as_mut_slice().copy_from_slice(&sp[k * n..(k + 1) * n]);
        }
    }
}

impl<P: 'static> Ida<P> {
    /// `IDASensInit` with the staggered corrector (`IDA_STAGGERED`: the sensitivities are
    /// corrected after the states have converged, with the states' Jacobian) for `ns =
    /// s0.len() / n` parameters, from `s0`, `sp0` (flat, parameter after parameter), and the
    /// sensitivity residual `res(problem, args, out)`: `out.get_mut(k) = F_y s_k + F_ẏ ṡ_k +
    /// F_p,k`. Once only per integrator. Tolerances: [`Ida::sens_tolerances`] (IDAS's default
    /// estimates them from the states').
    ///
    /// IDAS sets up the sensitivities' corrector in the one-time setup of the first
    /// `IDACalcIC`/`IDASolve` after `IDAInit`/`IDAReInit`: after [`Ida::calc_ic`] or
    /// [`Ida::solve`], [`Ida::solve`] refuses until [`Ida::reinit`] and [`Ida::sens_reinit`].
    pub fn sens_init<S>(&mut self, s0: &[f64], sp0: &[f64], res: S) -> Result<(), Error>
    where
        S: FnMut(&mut P, &SensArgs, &mut SensOut) -> CallbackResult + 'static,
    {
        self.clear_slots();
        if self.sens.is_some() {
            return Err(Error::Invalid("sensitivities are already initialised".into()));
        }
        if s0.is_empty() || s0.len() % self.n != 0 {
            return Err(Error::Invalid(format!(
                "sensitivities of length {} are not a positive multiple of n = {}",
                s0.len(),
                self.n
            )));
        }
        check_len("sp0", sp0.len(), s0.len())?;
        let ns = s0.len() / self.n;
        let nsc = c_int::try_from(ns).map_err(|_| Error::Invalid(format!("{ns} parameters is too many")))?;
        let mut v = Box::new(SensVectors::new(ns, self.n, &self.ctx)?);
        v.load(s0, sp0);
        // SAFETY: no callback runs here; the slot is filled before IDAS can call the trampoline
        // (it calls it only from `IDASolve`/`IDACalcIC`).
        unsafe { (*self.ud()).sens = Some(Erased::new(res)) };
        // SAFETY: `mem` is live; the trampoline is instantiated with `S` and `P`, the types of
        // the closure just stored and of the boxed problem; the vector arrays hold `ns` live
        // serial vectors of length n, which IDAS copies.
        let flag = unsafe {
            sys::IDASensInit(
                self.mem.raw(),
                nsc,
                sys::IDA_STAGGERED,
                Some(callbacks::sens_residual_trampoline::<S, P>),
                v.value_ptrs.as_mut_ptr(),
                v.derivative_ptrs.as_mut_ptr(),
            )
        };
        if flag < 0 {
            // SAFETY: no callback runs here.
            unsafe { (*self.ud()).sens = None };
            return Err(self.make_ida_error("IDASensInit", flag, false));
        }
        self.sens = Some(v);
        if self.started {
            // IDAS sets up the sensitivities' corrector in its one-time setup, which
            // `calc_ic`/`solve` already ran.
            self.restart_required = Some("sensitivities were initialised");
        }
        Ok(())
    }

    /// `IDASensReInit` (staggered) from `s`, `sp` at the integrator's current initial point:
    /// after [`Ida::reinit`] and any [`Ida::calc_ic`], before the next [`Ida::solve`].
    pub fn sens_reinit(&mut self, s: &[f64], sp: &[f64]) -> Result<(), Error> {
        self.clear_slots();
        let n = self.n;
        let Some(v) = self.sens.as_deref_mut() else {
            return Err(Error::Invalid("sensitivities are not initialised".into()));
        };
        check_len("sensitivities", s.len(), v.ns * n)?;
        check_len("sensitivity derivatives", sp.len(), v.ns * n)?;
        v.load(s, sp);
        // SAFETY: `mem` is live with sensitivities initialised; the arrays hold `ns` live
        // vectors, which IDAS copies.
        let flag = unsafe {
            sys::IDASensReInit(
                self.mem.raw(),
                sys::IDA_STAGGERED,
                v.value_ptrs.as_mut_ptr(),
                v.derivative_ptrs.as_mut_ptr(),
            )
        };
        if flag < 0 {
            return Err(self.make_ida_error("IDASensReInit", flag, false));
        }
        if let Some(v) = self.sens.as_deref_mut() {
            v.stale = false;
        }
        Ok(())
    }

    /// `IDASensSStolerances`: relative tolerance and one absolute tolerance per parameter.
    pub fn sens_tolerances(&mut self, rtol: f64, atol: &[f64]) -> Result<(), Error> {
        self.clear_slots();
        let ns = self
            .sens
            .as_ref()
            .map(|v| v.ns)
            .ok_or(Error::Invalid("sensitivities are not initialised".into()))?;
        check_len("sensitivity atol", atol.len(), ns)?;
        let mut a = atol.to_vec();
        // SAFETY: `mem` is live with sensitivities; `a` holds `ns` values, which IDAS copies.
        let flag = unsafe { sys::IDASensSStolerances(self.mem.raw(), rtol, a.as_mut_ptr()) };
        self.check("IDASensSStolerances", flag)
    }

    /// `IDASetSensErrCon`: whether the sensitivities take part in the local error test (and so
    /// in the choice of the steps).
    pub fn set_sens_err_con(&mut self, on: bool) -> Result<(), Error> {
        self.clear_slots();
        // SAFETY: `mem` is live.
        let flag = unsafe { sys::IDASetSensErrCon(self.mem.raw(), c_int::from(on)) };
        self.check("IDASetSensErrCon", flag)
    }

    /// `IDAGetSensDky`: the `k`-th derivative of the sensitivities' interpolating polynomial at
    /// `t` (within the last step), into `out` (flat, `ns·n`).
    pub fn sens_dky(&self, t: f64, k: i32, out: &mut [f64]) -> Result<(), Error> {
        self.clear_slots();
        let n = self.n;
        let Some(v) = self.sens.as_deref() else {
            return Err(Error::Invalid("sensitivities are not initialised".into()));
        };
        check_len("sensitivity output", out.len(), v.ns * n)?;
        // The pointer array is copied: IDAS only writes the vectors' data.
        let mut ptrs = v.value_ptrs.clone();
        // SAFETY: `mem` is live with sensitivities; `ptrs` holds `ns` live serial vectors of
        // length n that IDAS writes and no Rust reference borrows now.
        let flag = unsafe { sys::IDAGetSensDky(self.mem.raw(), t, k, ptrs.as_mut_ptr()) };
        self.check("IDAGetSensDky", flag)?;
        for (kk, vec) in v.values.iter().enumerate() {
            out[kk * n..(kk + 1) * n].copy_from_slice(vec.as_slice());
        }
        Ok(())
    }

    /// Number of parameters whose sensitivities are computed (0 without [`Ida::sens_init`]).
    pub fn sens_count(&self) -> usize {
        self.sens.as_ref().map_or(0, |v| v.ns)
    }

    /// `IDAGetSensNumResEvals`: calls of the sensitivity residual.
    pub fn sens_residual_evals(&self) -> Result<i64, Error> {
        let mut v: std::ffi::c_long = 0;
        // SAFETY: `mem` is live; out-pointer valid.
        let flag = unsafe { sys::IDAGetSensNumResEvals(self.mem.raw(), &mut v) };
        self.check("IDAGetSensNumResEvals", flag)?;
        #[allow(clippy::useless_conversion)] // `c_long` is 32-bit on some targets
        Ok(i64::from(v))
    }

    /// The sensitivities' counters since the last (re-)initialisation: residual evaluations,
    /// nonlinear iterations and convergence failures of their corrector, and the linear solver
    /// setups it asked for (`IDAGetSensNumResEvals`, `IDAGetSensNonlinSolvStats`,
    /// `IDAGetSensNumLinSolvSetups`).
    pub fn sens_stats(&self) -> Result<SensStats, Error> {
        let residual_evals = self.sens_residual_evals()?;
        let (mut iters, mut fails, mut setups): (std::ffi::c_long, std::ffi::c_long, std::ffi::c_long) =
            (0, 0, 0);
        // SAFETY: `mem` is live; out-pointers valid.
        let flag = unsafe { sys::IDAGetSensNonlinSolvStats(self.mem.raw(), &mut iters, &mut fails) };
        self.check("IDAGetSensNonlinSolvStats", flag)?;
        // SAFETY: as above.
        let flag = unsafe { sys::IDAGetSensNumLinSolvSetups(self.mem.raw(), &mut setups) };
        self.check("IDAGetSensNumLinSolvSetups", flag)?;
        #[allow(clippy::useless_conversion)] // `c_long` is 32-bit on some targets
        Ok(SensStats {
            residual_evals,
            nonlinear_iters: i64::from(iters),
            nonlinear_conv_fails: i64::from(fails),
            linear_setups: i64::from(setups),
        })
    }

    /// After `IDAReInit`: the sensitivities are switched off until [`Ida::sens_reinit`].
    pub(crate) fn sens_off_after_reinit(&mut self) -> Result<(), Error> {
        if self.sens.is_none() {
            return Ok(());
        }
        // SAFETY: `mem` is live with sensitivities initialised.
        let flag = unsafe { sys::IDASensToggleOff(self.mem.raw()) };
        self.check("IDASensToggleOff", flag)?;
        if let Some(v) = self.sens.as_deref_mut() {
            v.stale = true;
        }
        Ok(())
    }
}
