//! Why a run stopped early ([`SolveError`], [`Failure`]), and the hints that name the part of
//! the model at fault.

use kirchhoff_compiler::System;
use sundials_wrapper::Stats;

use crate::run::Run;
use crate::summary::add_stats;
use crate::Summary;

/// Why a run stopped early. The results up to [`Failure::summary`]`.t_end` were written.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// IDA failed.
    #[error("solver failed at t = {t:.9} s: {source}{}", hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    Ida {
        /// Time reached.
        t: f64,
        /// IDA's error.
        source: sundials_wrapper::Error,
        /// Where in the model, if known.
        hint: Option<String>,
    },
    /// A surface switched too often in too little time.
    #[error(
        "chattering at t = {t:.9} s: `{component}` ({surface}) switched {count} times within {window:e} s"
    )]
    Chattering {
        /// Time.
        t: f64,
        /// Component.
        component: String,
        /// Surface.
        surface: String,
        /// Crossings in the window.
        count: usize,
        /// Window [s].
        window: f64,
    },
    /// A limit of a component's physics was crossed (a chamber's volume reached zero).
    #[error(
        "{type_name} `{component}`: {surface} reached zero at t = {t:.9} s, outside the component's physics"
    )]
    Domain {
        /// Time.
        t: f64,
        /// Component.
        component: String,
        /// Its type.
        type_name: &'static str,
        /// The limit.
        surface: String,
    },
    /// A switching component's mode does not settle: the mode chosen from the values disagrees
    /// with the values it gives, and so does the one chosen before it.
    #[error("{type_name} `{component}`: its mode at the {surface} does not settle at t = {t:.9} s (each mode chosen from the values selects the other one); an algebraic loop through the block that has to jump between modes, such as a relay with hysteresis, is not supported")]
    NoConsistentMode {
        /// Time.
        t: f64,
        /// Component.
        component: String,
        /// Its type.
        type_name: &'static str,
        /// The surface.
        surface: String,
    },
    /// The solver stopped advancing: its step collapsed against the time.
    #[error("the solver stopped advancing at t = {t:.9} s (step {h:e} s){}", hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    Stalled {
        /// Time reached.
        t: f64,
        /// Last step size.
        h: f64,
        /// What it was fighting, if known.
        hint: Option<String>,
    },
    /// An unknown overflowed (or became not finite) in the solution.
    #[error("`{variable}` left the range of numbers at t = {t:.9} s (value {value:e}): the model is unstable or a value grows without bound")]
    Overflow {
        /// Time.
        t: f64,
        /// The variable.
        variable: String,
        /// Its value.
        value: f64,
    },
    /// An output is not finite.
    #[error("output `{output}` is not finite ({value}) at t = {t:.9} s{}", hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    NotFinite {
        /// Time.
        t: f64,
        /// Output name.
        output: String,
        /// Its value.
        value: f64,
        /// The surface at zero that explains it (a denominator), if there is one.
        hint: Option<String>,
    },
    /// The run was interrupted (SIGINT or SIGTERM).
    #[error("interrupted at t = {t:.9} s")]
    Interrupted {
        /// Time reached.
        t: f64,
    },
    /// The run's options or parameters are wrong (sample times out of order, a perturbed model
    /// with another structure).
    #[error("{0}")]
    Invalid(String),
    /// A sensitivity could not be computed.
    #[error("sensitivities failed at t = {t:.9} s: {message}")]
    Sensitivity {
        /// Time.
        t: f64,
        /// What went wrong.
        message: String,
    },
    /// Writing results failed.
    #[error("writing results failed: {0}")]
    Io(#[from] std::io::Error),
}

/// A failed run: the error and what was done before it.
#[derive(Debug)]
pub struct Failure {
    /// Why.
    pub error: SolveError,
    /// What had been done.
    pub summary: Summary,
}

/// An error of the run loop with IDA's counters up to it, where they could be read.
pub(crate) type Fail = (SolveError, Option<Stats>);

impl Run<'_> {
    /// IDA's error `e` at the current time, with the counters so far and a hint.
    pub(crate) fn fail(&self, e: sundials_wrapper::Error) -> Fail {
        let stats = self.stats_so_far();
        let t = stats.map_or(self.summary.t_end, |s| s.current_time);
        (SolveError::Ida { t, source: e, hint: self.hint() }, stats)
    }

    /// The counters so far, if IDA can give them (for an error of the run's own).
    pub(crate) fn stats_so_far(&self) -> Option<Stats> {
        self.ida.stats().ok().map(|st| add_stats(self.acc, self.unaccounted(st)))
    }

    /// IDA's counters `st` less what `acc` has already taken: all of them, unless IDA has not
    /// run since a restart re-initialised it, whose linear solver then still shows the counts
    /// before it (they are reset only when IDA next runs).
    pub(crate) fn unaccounted(&self, st: Stats) -> Stats {
        if self.ida_ran {
            st
        } else {
            Stats { jacobian_evals: 0, residual_evals_for_fd_jacobian: 0, ..st }
        }
    }

    /// The mode of surface `s`'s component does not settle at `t`.
    pub(crate) fn no_consistent_mode(&self, s: usize, t: f64) -> Fail {
        let dae = &self.ida.problem().dae;
        let si = &dae.surfaces[s];
        let c = &dae.components()[si.comp];
        let (component, type_name, surface) = (c.name.clone(), c.type_name, si.name.to_string());
        (SolveError::NoConsistentMode { t, component, type_name, surface }, self.stats_so_far())
    }

    /// Names the part of the model most likely at fault.
    pub(crate) fn hint(&self) -> Option<String> {
        let problem = self.ida.problem();
        let dae = &problem.dae;
        if let Some(row) = problem.bad_row {
            return Some(format!("the residual of {} was not finite", dae.describe_row(row)));
        }
        let n = dae.n;
        let (mut w, mut e) = (vec![0.0; n], vec![0.0; n]);
        if self.ida.err_weights(&mut w).is_ok() && self.ida.estimated_local_errors(&mut e).is_ok() {
            let (k, v) = w
                .iter()
                .zip(&e)
                .map(|(a, b)| (a * b).abs())
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            if v > 0.0 && v.is_finite() {
                return Some(format!("the largest local error is in `{}`", dae.names[k]));
            }
        }
        None
    }

    /// After a failed consistent initialisation: a residual that is not finite, else the equation
    /// furthest from zero at IDA's last iterate, in words.
    pub(crate) fn residual_hint(&mut self, t: f64) -> Option<String> {
        let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
        let problem = self.ida.problem_mut();
        if let Some(row) = problem.bad_row {
            return Some(format!("the residual of {} was not finite", problem.dae.describe_row(row)));
        }
        let mut r = vec![0.0; y.len()];
        problem.dae.residual(t, &y, &yp, &mut r);
        let (k, v) = r.iter().enumerate().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
        (v.abs() > 0.0).then(|| {
            format!(
                "no consistent initial conditions were found; the equation furthest from zero is {} (residual {v:.3e})",
                problem.dae.describe_row(k)
            )
        })
    }

    /// The surface nearest to zero at the solver's current point, if one is at zero to within
    /// 1e-9 (a denominator or a power's base at the edge of its domain, where the solver stalls).
    pub(crate) fn surface_at_zero(&mut self, t: f64) -> Option<String> {
        let g = self.surfaces_at_solution(t);
        self.surface_at_zero_in(&g)
    }

    /// The surface nearest to zero at `(t, y, yp)`, as [`Run::surface_at_zero`].
    fn surface_at_zero_of(&mut self, t: f64, y: &[f64], yp: &[f64]) -> Option<String> {
        let g = self.surfaces_at(t, y, yp);
        self.surface_at_zero_in(&g)
    }

    fn surface_at_zero_in(&self, g: &[f64]) -> Option<String> {
        let (s, v) = g.iter().enumerate().min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
        if v.abs() > 1e-9 {
            return None;
        }
        let dae = &self.ida.problem().dae;
        let si = &dae.surfaces[s];
        let c = &dae.components()[si.comp];
        Some(format!("{} `{}`: its {} is {v:e}", c.type_name, c.name, si.name))
    }

    /// A not-finite output with the surface at zero that explains it, if there is one (a
    /// division's denominator).
    pub(crate) fn with_zero_hint(&mut self, (e, st): Fail, t: f64, y: &[f64], yp: &[f64]) -> Fail {
        match e {
            SolveError::NotFinite { t: te, output, value, .. } => {
                let hint = self.surface_at_zero_of(t, y, yp);
                (SolveError::NotFinite { t: te, output, value, hint }, st)
            }
            e => (e, st),
        }
    }
}
