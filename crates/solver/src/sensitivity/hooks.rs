//! The sensitivity run inside the run loop: its state ([`SensRun`]) and the points where the
//! loop calls it — the start, before and after every restart, the modes before a switch, the
//! time events of an instant, every row.

use kirchhoff_compiler::{Dae, System};

use super::{d4, sens_correct, sens_residual, Parameter, SensProjection};
use crate::error::Fail;
use crate::ida::Problem;
use crate::output::RowBuffers;
use crate::run::Run;
use crate::SolveError;

/// The offsets of the perturbed systems, in steps.
const OFFSETS: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];

/// The values at a restart's point before it: the state, its derivatives, the sensitivities,
/// the modes before the switches and the surface that triggered them.
struct Before {
    t: f64,
    y: Vec<f64>,
    yp: Vec<f64>,
    ypp: Vec<f64>,
    s: Vec<f64>,
    sp: Vec<f64>,
    modes: Vec<i32>,
    trigger: Option<usize>,
}

/// The sensitivity run's state between the loop's calls, and its results.
pub(crate) struct SensRun {
    ns: usize,
    n: usize,
    names: Vec<String>,
    /// The parameters' values.
    p: Vec<f64>,
    differential: Vec<bool>,
    projection: Option<SensProjection>,
    /// The sensitivities IDAS was last (re-)initialised with, and when.
    s_now: Vec<f64>,
    sp_now: Vec<f64>,
    t_now: f64,
    modes_before: Option<(f64, Vec<i32>)>,
    before: Option<Before>,
    fired_time_events: Vec<usize>,
    /// The rows: times, values, derivatives (see [`super::Sensitivities`]).
    pub(crate) times: Vec<f64>,
    pub(crate) values: Vec<f64>,
    pub(crate) sens: Vec<f64>,
}

impl SensRun {
    pub(crate) fn new(dae: &Dae, params: &[Parameter]) -> Self {
        let (ns, n) = (params.len(), dae.n);
        SensRun {
            ns,
            n,
            names: params.iter().map(|p| p.name.clone()).collect(),
            p: params.iter().map(|p| p.value).collect(),
            differential: dae.differential.clone(),
            projection: Some(SensProjection::new(dae)),
            s_now: vec![0.0; ns * n],
            sp_now: vec![0.0; ns * n],
            t_now: f64::NAN,
            modes_before: None,
            before: None,
            fired_time_events: Vec::new(),
            times: Vec::new(),
            values: Vec::new(),
            sens: Vec::new(),
        }
    }

    pub(crate) fn empty() -> Self {
        SensRun {
            ns: 0,
            n: 0,
            names: Vec::new(),
            p: Vec::new(),
            differential: Vec::new(),
            projection: None,
            s_now: Vec::new(),
            sp_now: Vec::new(),
            t_now: f64::NAN,
            modes_before: None,
            before: None,
            fired_time_events: Vec::new(),
            times: Vec::new(),
            values: Vec::new(),
            sens: Vec::new(),
        }
    }
}

/// The error of a sensitivity computation at `t`.
fn sens_error(t: f64, message: impl Into<String>) -> Fail {
    (SolveError::Sensitivity { t, message: message.into() }, None)
}

/// Makes `s`, `sp` consistent at `(t, y, ẏ)` in the problem's current modes: the states'
/// sensitivities stay, the algebraic ones and the states' derivatives are solved.
fn consistent(
    p: &mut Problem,
    proj: &mut SensProjection,
    t: f64,
    y: &[f64],
    yp: &[f64],
    s: &mut [f64],
    sp: &mut [f64],
) -> Result<(), Fail> {
    let Problem { dae, sens, .. } = p;
    let Some(m) = sens.as_deref_mut() else { return Err(sens_error(t, "no perturbed models")) };
    m.at(dae, t, y, yp);
    proj.solve(&m.parts, &m.fp, s, sp).map_err(|e| sens_error(t, e))
}

impl Run<'_> {
    /// At the start, once the values are consistent: the states' initial sensitivities from the
    /// perturbed systems' start values, the rest from the consistency solve; IDAS set up.
    pub(crate) fn sens_start(&mut self) -> Result<(), Fail> {
        let Some(mut st) = self.sens.take() else { return Ok(()) };
        let t = self.opts.settings.start;
        let r = self.sens_start_with(&mut st, t);
        self.sens = Some(st);
        r
    }

    fn sens_start_with(&mut self, st: &mut SensRun, t: f64) -> Result<(), Fail> {
        let (ns, n) = (st.ns, st.n);
        let (mut s, mut sp) = (vec![0.0; ns * n], vec![0.0; ns * n]);
        {
            let (p, y, yp) = self.ida.solution_mut();
            let m = p.sens.as_deref().ok_or_else(|| sens_error(t, "no perturbed models"))?;
            for k in 0..ns {
                for i in (0..n).filter(|&i| st.differential[i]) {
                    let f = std::array::from_fn(|j| m.perturbed[k][j].y0[i]);
                    s[k * n + i] = d4(f, m.steps[k]);
                }
            }
            let (y, yp) = (y.to_vec(), yp.to_vec());
            let proj = st.projection.as_mut().ok_or_else(|| sens_error(t, "no projection"))?;
            consistent(p, proj, t, &y, &yp, &mut s, &mut sp)?;
        }
        self.check_finite(st, t, &s, &sp)?;
        let rtol = self.opts.settings.rtol;
        let atol = self.opts.settings.atol;
        // A scaled sensitivity p_k·s_k gets the states' absolute tolerance.
        let atol_s: Vec<f64> = st.p.iter().map(|v| if *v != 0.0 { atol / v.abs() } else { atol }).collect();
        let ida_err =
            |e| (SolveError::Ida { t, source: e, hint: Some("setting up the sensitivities".into()) }, None);
        self.ida.sens_init(&s, &sp, sens_residual).map_err(ida_err)?;
        self.ida.sens_tolerances(rtol, &atol_s).map_err(ida_err)?;
        self.ida.set_sens_err_con(super::ERROR_CONTROL).map_err(ida_err)?;
        self.ida.set_sens_linear_corrector(sens_correct).map_err(ida_err)?;
        // IDACalcIC ran IDAS's one-time setup before the sensitivities existed: IDAReInit at the
        // same consistent point makes the first step set them up too (the counters so far kept).
        let st0 = self.ida.stats().map_err(ida_err)?;
        self.acc = crate::summary::add_stats(self.acc, st0);
        let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
        self.ida.reinit(t, &y, &yp).map_err(ida_err)?;
        self.ida_ran = false;
        self.ida.sens_reinit(&s, &sp).map_err(ida_err)?;
        st.s_now = s;
        st.sp_now = sp;
        st.t_now = t;
        Ok(())
    }

    /// A non-finite sensitivity is an error naming the parameter.
    fn check_finite(&self, st: &SensRun, t: f64, s: &[f64], sp: &[f64]) -> Result<(), Fail> {
        let n = st.n.max(1);
        if let Some(i) = s.iter().chain(sp).position(|v| !v.is_finite()) {
            let k = (i % (st.ns * n)) / n;
            let var = &self.ida.problem().dae.names[i % n];
            return Err(sens_error(
                t,
                format!(
                    "the sensitivity of `{var}` to `{}` is not finite",
                    st.names.get(k).map_or("?", |s| s)
                ),
            ));
        }
        Ok(())
    }

    /// Notes the modes before the switches of the instant `t` (the loop is about to make them).
    pub(crate) fn sens_note_modes(&mut self, t: f64) {
        let Some(st) = self.sens.as_deref_mut() else { return };
        if st.modes_before.as_ref().is_none_or(|(tb, _)| *tb != t) {
            st.modes_before = Some((t, self.ida.problem().dae.modes().to_vec()));
        }
    }

    /// A time event of this instant was applied.
    pub(crate) fn sens_time_event(&mut self, k: usize) {
        if let Some(st) = self.sens.as_deref_mut() {
            st.fired_time_events.push(k);
        }
    }

    /// Before a restart at `t` from `(y, ẏ)`: the sensitivities there from IDAS's interpolant
    /// (it is lost with the re-initialisation), and what triggered it.
    pub(crate) fn sens_before_restart(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        just_fired: &[usize],
    ) -> Result<(), Fail> {
        let Some(mut st) = self.sens.take() else { return Ok(()) };
        let (ns, n) = (st.ns, st.n);
        let (mut s, mut sp, mut ypp) = (vec![0.0; ns * n], vec![0.0; ns * n], vec![0.0; n]);
        let r = if t == st.t_now {
            s.copy_from_slice(&st.s_now);
            sp.copy_from_slice(&st.sp_now);
            Ok(())
        } else {
            // ÿ only where IDA's order allows it (order 1 has no second derivative): the surfaces
            // that read ẏ then lose its rate in dτ/dp's denominator.
            if self.ida.dky(t, 2, &mut ypp).is_err() {
                ypp.fill(0.0);
            }
            self.ida.sens_dky(t, 0, &mut s).and_then(|()| self.ida.sens_dky(t, 1, &mut sp))
        };
        let modes = match st.modes_before.take() {
            Some((tb, m)) if tb == t => m,
            _ => self.ida.problem().dae.modes().to_vec(),
        };
        st.before = Some(Before {
            t,
            y: y.to_vec(),
            yp: yp.to_vec(),
            ypp,
            s,
            sp,
            modes,
            trigger: just_fired.first().copied(),
        });
        self.sens = Some(st);
        r.map_err(|e| self.fail(e))
    }

    /// After a restart at `t`: the states' sensitivities jump by `(ẏ⁻ − ẏ⁺)·dτ/dp`, the rest is
    /// solved in the new modes, and IDAS is re-initialised with them.
    pub(crate) fn sens_after_restart(&mut self, t: f64) -> Result<(), Fail> {
        let Some(mut st) = self.sens.take() else { return Ok(()) };
        let r = self.sens_after_restart_with(&mut st, t);
        self.sens = Some(st);
        r
    }

    fn sens_after_restart_with(&mut self, st: &mut SensRun, t: f64) -> Result<(), Fail> {
        let (ns, n) = (st.ns, st.n);
        let Some(b) = st.before.take().filter(|b| b.t == t) else {
            return Err(sens_error(t, "a restart without the sensitivities before it"));
        };
        let fired = std::mem::take(&mut st.fired_time_events);
        let dtau = self.event_time_sensitivity(&b, &fired)?;
        let (y1, yp1) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
        let (mut s, mut sp) = (b.s.clone(), b.sp.clone());
        for k in 0..ns {
            if dtau[k] != 0.0 {
                for i in (0..n).filter(|&i| st.differential[i]) {
                    s[k * n + i] += (b.yp[i] - yp1[i]) * dtau[k];
                }
            }
        }
        {
            let proj = st.projection.as_mut().ok_or_else(|| sens_error(t, "no projection"))?;
            consistent(self.ida.problem_mut(), proj, t, &y1, &yp1, &mut s, &mut sp)?;
        }
        self.check_finite(st, t, &s, &sp)?;
        self.ida.sens_reinit(&s, &sp).map_err(|e| self.fail(e))?;
        st.s_now = s;
        st.sp_now = sp;
        st.t_now = t;
        Ok(())
    }

    /// `dτ/dp_k` of the event before a restart: by the surface that triggered it, else by the
    /// first time event of the instant, else 0 (module documentation).
    ///
    /// Two rare cases are approximations, known and left: a restart where a time event and a
    /// surface switch at the same step end takes the surface's `dτ/dp` and not the time event's
    /// (they coincide only by accident, and then the two rules give the same time); and a
    /// restart that re-examines the sides of surfaces after a switch (`verify_switches`) applies
    /// the crossing rule at a point where the surface is not exactly zero. The interpolated
    /// `s`, `ṡ` in the numerator are IDAS's, not made consistent first (their algebraic part),
    /// and `ÿ` is 0 when IDAS's order is 1.
    fn event_time_sensitivity(&mut self, b: &Before, fired: &[usize]) -> Result<Vec<f64>, Fail> {
        let t = b.t;
        let p = self.ida.problem_mut();
        let Problem { dae, sens, .. } = p;
        let Some(m) = sens.as_deref_mut() else { return Err(sens_error(t, "no perturbed models")) };
        let ns = m.perturbed.len();
        let n = dae.n;
        if let Some(j) = b.trigger {
            let nsurf = dae.surfaces.len();
            let mut g = vec![0.0; nsurf];
            // The rate of the surface along the solution, in the modes before the switch.
            let span = (self.opts.settings.stop - self.opts.settings.start).abs().max(t.abs()).max(1e-300);
            let dt = 1e-6 * span;
            let now = dae.modes().to_vec();
            dae.set_modes(&b.modes);
            let mut rate = [0.0; 4];
            let (mut yd, mut ypd) = (vec![0.0; n], vec![0.0; n]);
            for (r, off) in rate.iter_mut().zip(OFFSETS) {
                let d = off * dt;
                for i in 0..n {
                    yd[i] = b.y[i] + d * b.yp[i];
                    ypd[i] = b.yp[i] + d * b.ypp[i];
                }
                dae.surface_values(t + d, &yd, &ypd, &mut g);
                *r = g[j];
            }
            dae.set_modes(&now);
            let den = d4(rate, dt);
            let mut dtau = vec![0.0; ns];
            for (k, four) in m.perturbed.iter_mut().enumerate() {
                let h = m.steps[k];
                let mut vals = [0.0; 4];
                for ((v, sys), off) in vals.iter_mut().zip(four.iter_mut()).zip(OFFSETS) {
                    let d = off * h;
                    for i in 0..n {
                        yd[i] = b.y[i] + d * b.s[k * n + i];
                        ypd[i] = b.yp[i] + d * b.sp[k * n + i];
                    }
                    sys.set_modes(&b.modes);
                    sys.surface_values(t, &yd, &ypd, &mut g);
                    *v = g[j];
                }
                let num = d4(vals, h);
                if num == 0.0 {
                    continue;
                }
                if !(den.is_finite() && den != 0.0) {
                    let si = &dae.surfaces[j];
                    let c = &dae.components()[si.comp];
                    return Err(sens_error(
                        t,
                        format!(
                            "{} `{}`: its {} touches zero without crossing (rate {den:e}), so the event's time has no derivative",
                            c.type_name, c.name, si.name
                        ),
                    ));
                }
                dtau[k] = -num / den;
            }
            return Ok(dtau);
        }
        if let Some(&te) = fired.first() {
            let dtau = (0..ns)
                .map(|k| d4(std::array::from_fn(|j| m.perturbed[k][j].time_events[te].t), m.steps[k]))
                .collect();
            return Ok(dtau);
        }
        Ok(vec![0.0; ns])
    }

    /// The row at `tk` (values already in `row.vals`, at the projected `row.y`, `row.yp`): its
    /// outputs' sensitivities, recorded with it.
    pub(crate) fn sens_row(&mut self, tk: f64, row: &RowBuffers) -> Result<(), Fail> {
        let Some(mut st) = self.sens.take() else { return Ok(()) };
        let r = self.sens_row_with(&mut st, tk, row);
        self.sens = Some(st);
        r
    }

    fn sens_row_with(&mut self, st: &mut SensRun, tk: f64, row: &RowBuffers) -> Result<(), Fail> {
        let (ns, n) = (st.ns, st.n);
        let (mut s, mut sp) = (vec![0.0; ns * n], vec![0.0; ns * n]);
        if tk == st.t_now {
            s.copy_from_slice(&st.s_now);
        } else {
            self.ida.sens_dky(tk, 0, &mut s).map_err(|e| self.fail(e))?;
        }
        // Without algebraic unknowns left to IDAS and outputs that read no derivative (the
        // EHA), the interpolated states' sensitivities are consistent as they are and ṡ is
        // not needed: the consistency solve (two Jacobian passes, the residual's difference in
        // every parameter, an LU) is skipped, as the rows' projection is.
        let needs = {
            let dae = &self.ida.problem().dae;
            dae.differential.iter().any(|d| !d) || dae.outputs_need_derivatives()
        };
        if needs {
            let proj = st.projection.as_mut().ok_or_else(|| sens_error(tk, "no projection"))?;
            consistent(self.ida.problem_mut(), proj, tk, &row.y, &row.yp, &mut s, &mut sp)?;
        }
        self.check_finite(st, tk, &s, &sp)?;
        let Problem { dae, sens, .. } = self.ida.problem_mut();
        let Some(m) = sens.as_deref_mut() else { return Err(sens_error(tk, "no perturbed models")) };
        let nout = dae.outputs.len();
        let mut dout = vec![0.0; nout * ns];
        dae.outputs_jacobian(tk, &row.y, &row.yp, |o, c, a, b| {
            for k in 0..ns {
                dout[o * ns + k] += a * s[k * n + c] + b * sp[k * n + c];
            }
        });
        let mut o4: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; nout]);
        let modes = dae.modes();
        for (k, four) in m.perturbed.iter_mut().enumerate() {
            for (sys, out) in four.iter_mut().zip(o4.iter_mut()) {
                sys.set_modes(modes);
                sys.output_values(tk, &row.y, &row.yp, out);
            }
            for o in 0..nout {
                dout[o * ns + k] += d4([o4[0][o], o4[1][o], o4[2][o], o4[3][o]], m.steps[k]);
            }
        }
        if let Some(i) = dout.iter().position(|v| !v.is_finite()) {
            let (o, k) = (i / ns, i % ns);
            return Err(sens_error(
                tk,
                format!(
                    "the sensitivity of output `{}` to `{}` is not finite",
                    dae.outputs[o].name, st.names[k]
                ),
            ));
        }
        st.times.push(tk);
        st.values.extend_from_slice(&row.vals);
        st.sens.extend_from_slice(&dout);
        Ok(())
    }
}
