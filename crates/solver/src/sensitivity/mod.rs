//! Forward sensitivities of a simulation: the outputs and their derivatives with respect to a
//! few parameters at given sample times ([`simulate_sensitivities`]), for fitting parameters to
//! data (`kirchhoff fit`).
//!
//! # The parameters
//! The compiler folds parameter values into the code it emits, so a compiled [`Dae`] has no
//! parameter to differentiate. The caller compiles the model four more times per free parameter
//! `p_k`, at `p_k − 2h`, `p_k − h`, `p_k + h`, `p_k + 2h` ([`Parameter::perturbed`]); these
//! systems must have the model's structure (unknowns, states, pattern, surfaces, time events,
//! outputs, modes), and their residuals, surfaces and outputs are evaluated at the main run's
//! points with the main run's modes set on them. Every derivative with respect to `p_k` below
//! is the fourth-order central difference
//!
//! ```text
//! ∂f/∂p_k ≈ (8·(f(p + h) − f(p − h)) − (f(p + 2h) − f(p − 2h))) / (12·h)
//! ```
//!
//! of such evaluations at the same `(t, y, ẏ)`. Within one mode the residual is a smooth
//! (mostly polynomial or rational) function of the parameters, so with `h` 1e-4 to 1e-3 of the
//! value (`kirchhoff fit` takes 1e-3) the truncation error, O(h⁴), and the rounding error, O(ε/h), are both about 1e-12 of
//! the derivative. This is the only difference quotient: the derivatives with respect to the
//! unknowns are exact (dual numbers), and the sensitivities themselves are integrated, not
//! differenced (IDAS's own default for `F_p` would be a second-order difference).
//!
//! # The sensitivity equations
//! With `s_k = ∂y/∂p_k`, differentiating `F(t, y, ẏ; p) = 0` gives the linear DAE
//!
//! ```text
//! F_y s_k + F_ẏ ṡ_k + F_p,k = 0
//! ```
//!
//! solved by IDAS alongside the states (`IDASensInit` with this residual, `IDA_STAGGERED`: once
//! the states of a step have converged and passed the error test, the sensitivities are
//! corrected). `F_y s + F_ẏ ṡ` comes from the exact Jacobian's two parts
//! ([`System::jacobian_parts`]); `F_p,k` from the difference above.
//!
//! **The corrector.** The discretised sensitivity equations are linear: the correction of the
//! predicted `s_k` is `−(F_y + cj·F_ẏ)⁻¹·r_k` exactly, with `r_k` their residual at the
//! prediction ([`sens_correct`], a sparse LU of the exact matrix, through
//! `sundials_wrapper::Ida::set_sens_linear_corrector`). IDAS's own Newton iteration would use
//! the states' iteration matrix, factored at an older `cj`; on the EHA it failed to converge 5
//! times in 2 s, and each failure retried the step with a new matrix, so that the states took
//! other steps than [`crate::simulate`]'s (3e-7 of an output's range apart at rtol 1e-10, 2e-4
//! at the model's own rtol 1e-6). With the exact corrector IDA's linear solver is never touched
//! by the sensitivities.
//!
//! **Error control.** The sensitivities are left out of IDAS's local error test
//! (`IDASetSensErrCon(false)`): the steps are then the states' alone, and with the exact
//! corrector they are [`crate::simulate`]'s to the bit (same steps on the RC, the EHA and its
//! duty cycle; the values are the plain run's rows), so the derivatives are those of the
//! numbers a plain run gives and a fit's Jacobian belongs to its residuals. Measured: with the
//! sensitivities in the error test the RC's sensitivities were 10× closer to the closed form
//! (2.5e-10 against 2.8e-9 at rtol 1e-10) but its values left the plain run's by 3.7e-9, and the
//! EHA took exactly the same steps either way (its sensitivities' errors stay within
//! `atol/|p_k|`). The sensitivities' accuracy rests on the states' steps: see the tests'
//! comments for the numbers. The sensitivity tolerances are set anyway
//! (`IDASensSStolerances`: the run's rtol and `atol/|p_k|`, so that the scaled sensitivity
//! `p_k·s_k` gets the states' absolute tolerance); with neither an error test nor a Newton
//! iteration on the sensitivities, `error_control: "states"` (`IDASetSuppressAlg`) has nothing
//! left to exclude from them.
//!
//! # Consistent sensitivities
//! The states' sensitivities `s_d` are integrated; the algebraic ones `s_a` and the derivatives
//! `ṡ_d` follow from the differentiated equations: with `s_d` fixed,
//!
//! ```text
//! [F_ẏ(:, d)  F_y(:, a)] · (ṡ_d, s_a) = −(F_y(:, d)·s_d + F_p)
//! ```
//!
//! (an index-1 DAE: the matrix is the one IDA's own consistent initialisation uses), solved by a
//! sparse LU. At the start `s_d` is the difference of the perturbed systems' initial values (a
//! parameter that is a state's start value gives 1 there, most give 0); every row is made
//! consistent the same way, at the values the rows were projected to, so that the derivatives
//! are those of the projected values.
//!
//! # Events
//! At a state event, surface `g_j` crossing at `τ` located by the run's scan, with `y⁻`, `ẏ⁻`,
//! `ÿ⁻`, `s⁻`, `ṡ⁻` at `τ` from IDAS's interpolant and the modes before the switch:
//!
//! ```text
//! dτ/dp_k = −(d/dδ g_j(τ, y⁻ + δ s_k⁻, ẏ⁻ + δ ṡ_k⁻; p + δ e_k)) / (d/dδ g_j(τ + δ, y⁻ + δ ẏ⁻, ẏ⁻ + δ ÿ⁻))
//! ```
//!
//! both at δ = 0 and both by the fourth-order difference (the numerator's with the perturbed
//! systems, so that a surface that depends on the parameter directly counts too). After the
//! switch and the consistent restart (`ẏ⁺`), the states, which are continuous, have
//! sensitivities
//!
//! ```text
//! s_d⁺ = s_d⁻ + (ẏ_d⁻ − ẏ_d⁺)·dτ/dp_k
//! ```
//!
//! and `s_a⁺`, `ṡ_d⁺` follow from the consistency solve in the new modes (`IDASensReInit`).
//! A time event has `dτ/dp_k = 0` unless its time differs between the perturbed systems (then
//! that time's difference). When several surfaces switch at one point, the one that triggered
//! the restart gives `dτ/dp`. No component of the library re-initialises a state at an event
//! (a component's reaction to a crossing can only change its modes), so the states' values are
//! continuous and the rule needs no derivative of a reset map.
//!
//! # Outputs
//! At a sample time, `s` from IDAS's interpolant is made consistent as above at the projected
//! row, then `do/dp_k = ∂o/∂y·s_k + ∂o/∂ẏ·ṡ_k + ∂o/∂p_k` ([`System::outputs_jacobian`] exactly,
//! `∂o/∂p_k` by the difference of the perturbed systems' outputs).

use std::time::Instant;

use kirchhoff_compiler::{Dae, System};
use sundials_wrapper::{CallbackError, CallbackResult, SensArgs, SensCorrection, SensOut};

use crate::ida::Problem;
use crate::run::{new_summary, Run};
use crate::{Failure, Options, Sink, SolveError, Summary};

pub(crate) mod hooks;
mod lu;

use lu::Factor;

/// Whether the sensitivities take part in IDAS's local error test (module documentation).
const ERROR_CONTROL: bool = false;

/// One free parameter: its value and the model compiled at value − 2h, − h, + h, + 2h.
pub struct Parameter {
    /// Its name (`cylinder.bulk_modulus`), for messages.
    pub name: String,
    /// Its value in the main model [SI].
    pub value: f64,
    /// The difference step `h` [SI], 1e-4 to 1e-3 of the value (`kirchhoff fit` takes 1e-3).
    pub step: f64,
    /// The model compiled at `value − 2h`, `value − h`, `value + h`, `value + 2h`.
    pub perturbed: [Dae; 4],
}

/// The outputs and their derivatives with respect to the parameters at the sample times.
#[derive(Debug, Clone)]
pub struct Sensitivities {
    /// The sample times [s].
    pub times: Vec<f64>,
    /// The model's outputs' names, in order.
    pub outputs: Vec<String>,
    /// `values[i * nout + o]`: output `o` at `times[i]` (the rows [`crate::simulate`] writes).
    pub values: Vec<f64>,
    /// `sens[(i * nout + o) * np + k]`: the derivative of `values[i * nout + o]` with respect to
    /// parameter `k`.
    pub sens: Vec<f64>,
    /// What the run did.
    pub summary: Summary,
}

impl Sensitivities {
    /// The derivative of output `o` at sample `i` with respect to parameter `k`.
    ///
    /// # Panics
    /// When an index is out of range, as slice indexing does.
    pub fn get(&self, i: usize, o: usize, k: usize) -> f64 {
        let (nout, np) = (self.outputs.len(), self.sens.len() / self.values.len().max(1));
        self.sens[(i * nout + o) * np + k]
    }
}

/// The fourth-order central difference of `f` at the points `[−2h, −h, +h, +2h]`.
pub(crate) fn d4(f: [f64; 4], h: f64) -> f64 {
    (8.0 * (f[2] - f[1]) - (f[3] - f[0])) / (12.0 * h)
}

/// The perturbed systems IDAS's sensitivity residual evaluates, with its scratch.
pub(crate) struct Models {
    /// Per parameter, the four perturbed systems.
    pub(crate) perturbed: Vec<[Dae; 4]>,
    /// Per parameter, the step `h`.
    pub(crate) steps: Vec<f64>,
    /// `F_y`, `F_ẏ` in the pattern's order, and `F_p` (flat, parameter after parameter) at the
    /// point `key`: the staggered corrector evaluates the residual several times at one point.
    pub(crate) parts: Parts,
    pub(crate) fp: Vec<f64>,
    key: Option<Point>,
    r4: [Vec<f64>; 4],
    /// The sensitivities' corrector: `(F_y + cj·F_ẏ)`'s sparse LU.
    corrector: Corrector,
}

/// The exact corrector of the staggered sensitivities (see [`sens_correct`]).
struct Corrector {
    lu: Factor,
    m: Vec<f64>,
    rhs: Vec<f64>,
}

/// A point `(t, y, ẏ)` with the modes it was evaluated in.
type Point = (f64, Vec<f64>, Vec<f64>, Vec<i32>);

/// The Jacobian's two parts in the pattern's order.
pub(crate) struct Parts {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    pub(crate) fy: Vec<f64>,
    pub(crate) fyp: Vec<f64>,
}

impl Parts {
    fn new(dae: &Dae) -> Self {
        let nnz = dae.pattern.row_idx.len();
        Parts {
            col_ptr: dae.pattern.col_ptr.clone(),
            row_idx: dae.pattern.row_idx.clone(),
            fy: vec![0.0; nnz],
            fyp: vec![0.0; nnz],
        }
    }

    /// The position of entry `(row, col)` in the pattern (rows increase within a column).
    fn position(col_ptr: &[usize], row_idx: &[usize], row: usize, col: usize) -> Option<usize> {
        let (a, b) = (col_ptr[col], col_ptr[col + 1]);
        row_idx[a..b].binary_search(&row).ok().map(|k| a + k)
    }

    /// `∂F/∂y` and `∂F/∂ẏ` of `dae` at `(t, y, ẏ)`, exactly.
    pub(crate) fn evaluate(&mut self, dae: &mut Dae, t: f64, y: &[f64], yp: &[f64]) {
        self.fy.fill(0.0);
        self.fyp.fill(0.0);
        let (cp, ri) = (&self.col_ptr, &self.row_idx);
        let (fy, fyp) = (&mut self.fy, &mut self.fyp);
        dae.jacobian_parts(
            t,
            y,
            yp,
            |r, c, v| {
                if let Some(k) = Parts::position(cp, ri, r, c) {
                    fy[k] += v;
                }
            },
            |r, c, v| {
                if let Some(k) = Parts::position(cp, ri, r, c) {
                    fyp[k] += v;
                }
            },
        );
    }

    /// `out = F_y·s + F_ẏ·ṡ` (`s`, `ṡ` of length n).
    fn apply(&self, s: &[f64], sp: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for j in 0..self.col_ptr.len() - 1 {
            let (sj, spj) = (s[j], sp[j]);
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                out[self.row_idx[k]] += self.fy[k] * sj + self.fyp[k] * spj;
            }
        }
    }
}

impl Models {
    fn new(dae: &Dae, params: &mut Vec<Parameter>) -> Self {
        let n = dae.n;
        let np = params.len();
        let steps = params.iter().map(|p| p.step).collect();
        let perturbed = params.drain(..).map(|p| p.perturbed).collect();
        Models {
            perturbed,
            steps,
            parts: Parts::new(dae),
            fp: vec![0.0; np * n],
            key: None,
            r4: std::array::from_fn(|_| vec![0.0; n]),
            corrector: Corrector {
                lu: Factor::new(dae),
                m: vec![0.0; dae.pattern.row_idx.len()],
                rhs: vec![0.0; n],
            },
        }
    }

    /// `F_y`, `F_ẏ` and `F_p` at `(t, y, ẏ)` in `dae`'s current modes (cached for the last
    /// point and modes).
    pub(crate) fn at(&mut self, dae: &mut Dae, t: f64, y: &[f64], yp: &[f64]) {
        let same =
            |(kt, ky, kyp, km): &Point| *kt == t && ky == y && kyp == yp && km.as_slice() == dae.modes();
        if self.key.as_ref().is_some_and(same) {
            return;
        }
        self.parts.evaluate(dae, t, y, yp);
        let n = dae.n;
        let modes = dae.modes();
        for (k, four) in self.perturbed.iter_mut().enumerate() {
            for (j, m) in four.iter_mut().enumerate() {
                m.set_modes(modes);
                m.residual(t, y, yp, &mut self.r4[j]);
            }
            let h = self.steps[k];
            for i in 0..n {
                self.fp[k * n + i] = d4([self.r4[0][i], self.r4[1][i], self.r4[2][i], self.r4[3][i]], h);
            }
        }
        self.key = Some((t, y.to_vec(), yp.to_vec(), dae.modes().to_vec()));
    }
}

/// IDAS's sensitivity residual: `F_y s_k + F_ẏ ṡ_k + F_p,k` for every parameter.
pub(crate) fn sens_residual(p: &mut Problem, a: &SensArgs, out: &mut SensOut) -> CallbackResult {
    let Problem { dae, sens, .. } = p;
    let Some(m) = sens.as_deref_mut() else {
        return Err(CallbackError::Fatal("no perturbed models for the sensitivities".into()));
    };
    m.at(dae, a.t, a.y, a.yp);
    let n = dae.n;
    for k in 0..a.ns() {
        let o = out.get_mut(k);
        m.parts.apply(a.s(k), a.sp(k), o);
        for (v, fp) in o.iter_mut().zip(&m.fp[k * n..(k + 1) * n]) {
            *v += fp;
        }
        if !o.iter().all(|v| v.is_finite()) {
            return Err(CallbackError::Recoverable);
        }
    }
    Ok(())
}

/// IDAS's corrector of the staggered sensitivities: the sensitivity equations are linear, so the
/// correction of the predicted `s_k` is `−(F_y + cj·F_ẏ)⁻¹·r_k` exactly, with `r_k` their
/// residual there ([`sens_residual`] has just evaluated it, and `F_y`, `F_ẏ` with it, at the
/// step's point). IDAS's own Newton iteration would share the states' iteration matrix and,
/// when it converged too slowly, fail and retry the step: the states' steps would then no
/// longer be those of [`crate::simulate`].
pub(crate) fn sens_correct(p: &mut Problem, c: &SensCorrection, out: &mut SensOut) -> CallbackResult {
    let Some(m) = p.sens.as_deref_mut() else {
        return Err(CallbackError::Fatal("no perturbed models for the sensitivities".into()));
    };
    if m.key.as_ref().is_none_or(|k| k.0 != c.t) {
        return Err(CallbackError::Fatal(format!(
            "the sensitivity corrector at t = {} found no Jacobian evaluated there",
            c.t
        )));
    }
    let co = &mut m.corrector;
    for ((v, fy), fyp) in co.m.iter_mut().zip(&m.parts.fy).zip(&m.parts.fyp) {
        *v = fy + c.cj * fyp;
    }
    // A singular iteration matrix: IDAS retries the step with another one.
    if co.lu.factor(&co.m).is_err() {
        return Err(CallbackError::Recoverable);
    }
    for k in 0..c.ns() {
        for (x, r) in co.rhs.iter_mut().zip(c.residual(k)) {
            *x = -r;
        }
        co.lu.solve(&mut co.rhs);
        if !co.rhs.iter().all(|v| v.is_finite()) {
            return Err(CallbackError::Recoverable);
        }
        out.get_mut(k).copy_from_slice(&co.rhs);
    }
    Ok(())
}

/// The consistency solve of the sensitivities (module documentation): `(ṡ_d, s_a)` from `s_d`.
pub(crate) struct SensProjection {
    differential: Vec<bool>,
    lu: Factor,
    m: Vec<f64>,
    rhs: Vec<f64>,
}

impl SensProjection {
    pub(crate) fn new(dae: &Dae) -> Self {
        SensProjection {
            differential: dae.differential.clone(),
            lu: Factor::new(dae),
            m: vec![0.0; dae.pattern.row_idx.len()],
            rhs: vec![0.0; dae.n],
        }
    }

    /// With `parts` and `fp` at the point: keeps each `s_k`'s states, solves its algebraic part
    /// and its states' derivatives (`s`, `sp` flat, `ns·n`). An error when the matrix is
    /// singular.
    pub(crate) fn solve(
        &mut self,
        parts: &Parts,
        fp: &[f64],
        s: &mut [f64],
        sp: &mut [f64],
    ) -> Result<(), String> {
        let n = self.differential.len();
        {
            let (col_ptr, _) = self.lu.pattern();
            for (j, &d) in self.differential.iter().enumerate() {
                for k in col_ptr[j]..col_ptr[j + 1] {
                    self.m[k] = if d { parts.fyp[k] } else { parts.fy[k] };
                }
            }
        }
        self.lu.factor(&self.m).map_err(|()| {
            "the sensitivities' consistency matrix [F_ẏ(:, states) F_y(:, algebraic)] is singular".to_string()
        })?;
        for k in 0..fp.len() / n.max(1) {
            let (sk, spk) = (&mut s[k * n..(k + 1) * n], &mut sp[k * n..(k + 1) * n]);
            for (r, f) in self.rhs.iter_mut().zip(&fp[k * n..(k + 1) * n]) {
                *r = -f;
            }
            let (col_ptr, row_idx) = self.lu.pattern();
            for (j, &d) in self.differential.iter().enumerate() {
                if d {
                    let entries = col_ptr[j]..col_ptr[j + 1];
                    for (&r, &f) in row_idx[entries.clone()].iter().zip(&parts.fy[entries]) {
                        self.rhs[r] -= f * sk[j];
                    }
                }
            }
            self.lu.solve(&mut self.rhs);
            for (j, &d) in self.differential.iter().enumerate() {
                if d {
                    spk[j] = self.rhs[j];
                } else {
                    sk[j] = self.rhs[j];
                }
            }
        }
        if s.iter().chain(sp.iter()).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err("the consistent sensitivities are not finite".into())
        }
    }
}

/// Whether `other` has the structure of `dae` (what the sensitivity run evaluates on it), or
/// what differs.
fn structure_differs(dae: &Dae, other: &Dae) -> Option<&'static str> {
    if other.n != dae.n {
        Some("its number of unknowns")
    } else if other.differential != dae.differential {
        Some("which unknowns are states")
    } else if other.pattern.col_ptr != dae.pattern.col_ptr || other.pattern.row_idx != dae.pattern.row_idx {
        Some("the Jacobian's pattern")
    } else if other.surfaces.len() != dae.surfaces.len() {
        Some("its number of surfaces")
    } else if other.time_events.len() != dae.time_events.len() {
        Some("its number of time events")
    } else if other.outputs.len() != dae.outputs.len() {
        Some("its outputs")
    } else if other.modes().len() != dae.modes().len() {
        Some("its modes")
    } else {
        None
    }
}

/// Checks the options and the parameters of a sensitivity run.
fn check(dae: &Dae, params: &[Parameter], opts: &Options) -> Result<(), String> {
    if opts.sample_times.is_none() {
        return Err("a sensitivity run needs the sample times (Options::sample_times)".into());
    }
    crate::options::check_sample_times(opts)?;
    if params.is_empty() {
        return Err("a sensitivity run needs at least one parameter".into());
    }
    for p in params {
        if !(p.step.is_finite() && p.step > 0.0) {
            return Err(format!("parameter `{}`: the difference step {} is not positive", p.name, p.step));
        }
        for (m, off) in p.perturbed.iter().zip(["− 2h", "− h", "+ h", "+ 2h"]) {
            if let Some(what) = structure_differs(dae, m) {
                return Err(format!(
                    "parameter `{}`: the model compiled at {} {off} (h = {}) changes the model's structure ({what} differs); its sensitivities cannot be computed",
                    p.name, p.value, p.step
                ));
            }
        }
    }
    Ok(())
}

/// A sink that takes the rows and keeps nothing: the sensitivity run records its rows itself.
struct Discard;

impl Sink for Discard {
    fn header(&mut self, _names: &[String], _units: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _t: f64, _values: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
}

/// Simulates `dae` as [`crate::simulate`] does, with the forward sensitivities of its outputs
/// with respect to `params` at `opts.sample_times` (required), by the method of the module
/// documentation. Events, restarts, time events, the chattering guard and the interrupt work as
/// in [`crate::simulate`]; a failure keeps what was done in its summary.
pub fn simulate_sensitivities(
    dae: Dae,
    mut params: Vec<Parameter>,
    opts: &Options,
) -> Result<Sensitivities, Box<Failure>> {
    let wall0 = Instant::now();
    let ls = opts.linear_solver_for(dae.n);
    let summary = new_summary(dae.n, ls, opts.settings.start);
    if let Err(message) = check(&dae, &params, opts) {
        return Err(Box::new(Failure { error: SolveError::Invalid(message), summary }));
    }
    let outputs: Vec<String> = dae.outputs.iter().map(|o| o.name.clone()).collect();
    let state = hooks::SensRun::new(&dae, &params);
    let models = Models::new(&dae, &mut params);
    let mut run = match Run::new(dae, ls, opts.clone(), Box::new(Discard), summary) {
        Ok(run) => run,
        Err((e, summary)) => return Err(Box::new(Failure { error: e.0, summary })),
    };
    run.ida.problem_mut().sens = Some(Box::new(models));
    run.sens = Some(Box::new(state));
    let result = run.go();
    let mut summary = std::mem::replace(&mut run.summary, new_summary(0, ls, 0.0));
    summary.wall = wall0.elapsed();
    let state = run.sens.take();
    match result {
        Ok(stats) => {
            summary.stats = stats;
            let s = state.map_or_else(hooks::SensRun::empty, |s| *s);
            Ok(Sensitivities { times: s.times, outputs, values: s.values, sens: s.sens, summary })
        }
        Err((error, stats)) => {
            if let Some(st) = stats {
                summary.stats = st;
            }
            Err(Box::new(Failure { error, summary }))
        }
    }
}
