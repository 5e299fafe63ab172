//! `simulate --profile`: where a run's time went, which states limited its steps, what each
//! kind of event cost, and which components the residual spends its time in.
//!
//! Off unless [`crate::Options::profile`] is set; then a [`Profiler`] rides in the integrator's
//! problem, so that IDA's callbacks and the run loop both reach it. What it measures:
//!
//! - **Time**, exclusive: every part is a frame on a stack, and a frame's time excludes the frames
//!   opened inside it. The residual and Jacobian callbacks are timed where IDA calls them (in a
//!   step or a consistent initialisation), and so are the linear solver's setups (the LU
//!   factorisation) and solves, whose operations in SUNDIALS' dense or KLU module are wrapped
//!   ([`sundials_wrapper::Ida::time_linear_solver`]); "IDA's own" is the time inside `IDASolve`
//!   less all of these: time stepping, the Newton iteration, the error test. Event location is
//!   `crossings_in_step` less what it calls (rows up to a crossing, a restart); restarts are
//!   IDAReInit and IDACalcIC with the choice of modes (and the initialisation at the start);
//!   output is the rows (interpolation, projection, sinks, activity). "Other" is the run's wall
//!   time less all of these: the checks between steps, the integrator's construction, the
//!   profiler's own per-step work.
//! - **Step limiter**: after every successful step, the unknown with the largest weighted local
//!   error `|wᵢ·eᵢ|` (IDAGetErrWeights, IDAGetEstLocalErrors; algebraic unknowns left out when
//!   they are not error-tested) limited that step.
//! - **Events**: a restart is charged with every event logged since the previous one (the
//!   crossing that caused it and the switches chosen in it). Its cost is the work from the
//!   restart's start until the first step whose size is at least the step size before the
//!   restart (the step size recovered), or until the next restart if it never does: steps,
//!   residual and Jacobian evaluations, wall time.
//! - **Components**: every [`SAMPLE_EVERY`]th residual evaluation is timed part by part
//!   ([`kirchhoff_compiler::ResidualCosts`]); a component's mean time in a sample is scaled to
//!   all the evaluations, and the rest of the residual's measured time is shared by the other
//!   parts (affine rows, node sums, substitutions) as their sampled times are.

use std::time::{Duration, Instant};

use kirchhoff_compiler::{Dae, ResidualCosts, System};
use sundials_wrapper::{linear_solver_time, Ida, LinearSolverTime};

use crate::error::Fail;
use crate::ida::Problem;
use crate::run::Run;

/// One residual evaluation in this many is timed component by component.
pub const SAMPLE_EVERY: u64 = 64;

/// A part of the run's time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Part {
    Residual,
    Jacobian,
    Ida,
    Events,
    Restarts,
    Output,
    LinearSetup,
    LinearSolve,
}

const PARTS: [(Part, &str); 8] = [
    (Part::Residual, "residual (the model's equations)"),
    (Part::Jacobian, "Jacobian (exact, dual numbers)"),
    (Part::LinearSetup, "linear solver setup (LU factorisation)"),
    (Part::LinearSolve, "linear solves"),
    (Part::Ida, "IDA's own (time stepping, Newton iteration, error test)"),
    (Part::Events, "event location (scan, bisection)"),
    (Part::Restarts, "restarts (IDAReInit, consistent values, modes)"),
    (Part::Output, "output (interpolation, sinks)"),
];

/// What a run's profile found ([`crate::Summary::profile`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    /// The run's wall time [s] ([`crate::Summary::wall`]).
    pub total: f64,
    /// Where it went, exclusive [s]: the measured parts, then "other" (the rest of `total`).
    pub parts: Vec<(String, f64)>,
    /// Residual and Jacobian evaluations seen by the callbacks.
    pub residual_evals: u64,
    /// Jacobian evaluations seen by the callbacks.
    pub jacobian_evals: u64,
    /// Linear solver setups (factorisations) and solves timed.
    pub linear_setups: u64,
    /// Linear solves timed.
    pub linear_solves: u64,
    /// Successful steps that had a limiting unknown.
    pub steps: u64,
    /// IDA's unknowns and the steps each limited, most often first.
    pub limiters: Vec<Limiter>,
    /// Restarts after events (not the initialisation).
    pub restarts: u64,
    /// The events by what happened, costliest first (residual evaluations).
    pub events: Vec<EventCost>,
    /// Each component's share of the residual, largest first (sampled).
    pub components: Vec<ComponentCost>,
    /// Residual evaluations timed part by part and kept.
    pub samples: u64,
    /// Residual evaluations timed and dropped (the first, and those interrupted).
    pub samples_dropped: u64,
}

/// An unknown that limited steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Limiter {
    /// Its path (`cylinder.x`, `pump.a.p`).
    pub variable: String,
    /// Variables that follow it as merged states, by path.
    pub merged_with: Vec<String>,
    /// Steps it limited.
    pub steps: u64,
}

/// The events of one kind and what their restarts cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventCost {
    /// What switched: `component event`, several joined with ` + ` when they restart together.
    pub what: String,
    /// Events logged.
    pub events: u64,
    /// Restarts.
    pub restarts: u64,
    /// Restarts after which the step size recovered before the next restart.
    pub recovered: u64,
    /// Steps, residual and Jacobian evaluations from the restarts' starts until the step size
    /// recovered.
    pub steps: u64,
    /// Residual evaluations in that time.
    pub residual_evals: u64,
    /// Jacobian evaluations in that time.
    pub jacobian_evals: u64,
    /// Wall time in that time [s].
    pub seconds: f64,
}

/// A part of the residual and its estimated time over all residual evaluations.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentCost {
    /// The component (or `affine rows (N rows)`, `node sums`, `substitutions`, the three
    /// together when their samples could not tell them apart).
    pub name: String,
    /// Its type, empty for the parts that are not components.
    pub type_name: String,
    /// A component's mean time in the sampled evaluations times the number of evaluations; for
    /// the other parts, their share of the rest of the residual's measured time [s].
    pub seconds: f64,
}

/// An open frame of [`Profiler`].
struct Frame {
    part: Part,
    start: Instant,
    /// Time of the frames closed inside it.
    inner: Duration,
    /// The thread's linear solver time at its start, and the part of it inside its inner frames.
    linear: Duration,
    linear_inner: Duration,
}

/// The thread's linear solver time, setups and solves.
fn linear_total() -> Duration {
    let t = linear_solver_time();
    t.setup + t.solve
}

/// The work since a restart began, until the step size recovers.
struct Window {
    what: String,
    events: u64,
    h_before: f64,
    steps: u64,
    residuals: u64,
    jacobians: u64,
    start: Instant,
}

/// The profiler of one run (see the module documentation).
pub(crate) struct Profiler {
    /// Open frames: part, start, time of the frames inside it, and the linear solver's time
    /// at its start and inside those frames.
    stack: Vec<Frame>,
    spent: [Duration; 8],
    /// The thread's linear solver time when the run began.
    linear0: LinearSolverTime,
    residuals: u64,
    jacobians: u64,
    costs: ResidualCosts,
    /// Steps each unknown limited; scratch for the weights and the errors; the unknowns that
    /// take part in the error test.
    limited: Vec<u64>,
    w: Vec<f64>,
    e: Vec<f64>,
    tested: Vec<bool>,
    window: Option<Window>,
    events: Vec<EventCost>,
    restarts: u64,
    /// Events already charged to a restart.
    charged: usize,
}

impl Profiler {
    /// A profiler for `dae`; `states_only` when only the states are error-tested.
    pub(crate) fn new(dae: &Dae, states_only: bool) -> Self {
        let n = dae.n;
        Profiler {
            stack: Vec::with_capacity(8),
            spent: [Duration::ZERO; 8],
            linear0: linear_solver_time(),
            residuals: 0,
            jacobians: 0,
            costs: ResidualCosts::new(dae),
            limited: vec![0; n],
            w: vec![0.0; n],
            e: vec![0.0; n],
            tested: dae.differential.iter().map(|&d| d || !states_only).collect(),
            window: None,
            events: Vec::new(),
            restarts: 0,
            charged: 0,
        }
    }

    /// Opens a frame of `part`.
    pub(crate) fn enter(&mut self, part: Part) {
        let linear = linear_total();
        self.stack.push(Frame {
            part,
            start: Instant::now(),
            inner: Duration::ZERO,
            linear,
            linear_inner: Duration::ZERO,
        });
    }

    /// Closes the innermost frame: its time less its inner frames' and less the linear solver's
    /// time in it goes to its part.
    pub(crate) fn leave(&mut self) {
        let Some(f) = self.stack.pop() else { return };
        let d = f.start.elapsed();
        let linear = linear_total().saturating_sub(f.linear);
        let own_linear = linear.saturating_sub(f.linear_inner);
        self.spent[f.part as usize] += d.saturating_sub(f.inner).saturating_sub(own_linear);
        if let Some(outer) = self.stack.last_mut() {
            outer.inner += d;
            outer.linear_inner += linear;
        }
    }

    /// The residual callback: `dae`'s residual, every [`SAMPLE_EVERY`]th one timed by parts.
    pub(crate) fn residual(&mut self, dae: &mut Dae, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.enter(Part::Residual);
        self.residuals += 1;
        if self.residuals % SAMPLE_EVERY == 0 {
            dae.residual_timed(t, y, yp, r, &mut self.costs);
        } else {
            dae.residual(t, y, yp, r);
        }
        self.leave();
    }

    /// The Jacobian callback begins.
    pub(crate) fn jacobian(&mut self) {
        self.enter(Part::Jacobian);
        self.jacobians += 1;
    }

    /// A step of size `h` succeeded: its limiting unknown (the errors are in `self.e`, the weights
    /// in `self.w`), and whether the step size has recovered since the last restart.
    fn step(&mut self, h: f64) {
        let mut best = (0.0, usize::MAX);
        for (k, (&w, &e)) in self.w.iter().zip(&self.e).enumerate() {
            let v = (w * e).abs();
            if self.tested[k] && v > best.0 && v.is_finite() {
                best = (v, k);
            }
        }
        if best.1 != usize::MAX {
            self.limited[best.1] += 1;
        }
        if let Some(w) = &mut self.window {
            w.steps += 1;
            if h.abs() >= w.h_before {
                self.close_window();
            }
        }
    }

    /// A restart begins after a step of size `h_before`.
    fn restart_begins(&mut self, h_before: f64) {
        self.close_window_as(false);
        self.restarts += 1;
        self.window = Some(Window {
            what: String::new(),
            events: 0,
            h_before: h_before.abs(),
            steps: 0,
            residuals: self.residuals,
            jacobians: self.jacobians,
            start: Instant::now(),
        });
    }

    /// The restart is done: it is charged with the events logged since the last one.
    fn restart_done(&mut self, events: &[crate::Event]) {
        let (what, n) = self.uncharged(events);
        if let Some(w) = &mut self.window {
            w.what = what;
            w.events = n;
        }
    }

    /// The events not charged yet, as one name, and how many; they are charged now.
    fn uncharged(&mut self, events: &[crate::Event]) -> (String, u64) {
        let new = &events[self.charged.min(events.len())..];
        self.charged = events.len();
        let mut kinds: Vec<String> = Vec::new();
        for e in new {
            let k = format!("{} {}", e.component, e.event);
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        (kinds.join(" + "), new.len() as u64)
    }

    /// The account of the events of kind `what`.
    fn account(&mut self, what: &str) -> &mut EventCost {
        let k = match self.events.iter().position(|e| e.what == what) {
            Some(k) => k,
            None => {
                self.events.push(EventCost { what: what.to_string(), ..Default::default() });
                self.events.len() - 1
            }
        };
        &mut self.events[k]
    }

    /// The work since the last restart goes to its events; `recovered` unless the run went on
    /// to another restart or to its end first.
    fn close_window(&mut self) {
        self.close_window_as(true);
    }

    fn close_window_as(&mut self, recovered: bool) {
        let Some(w) = self.window.take() else { return };
        let (res, jac) = (self.residuals - w.residuals, self.jacobians - w.jacobians);
        let a = self.account(&w.what);
        a.events += w.events;
        a.restarts += 1;
        a.recovered += u64::from(recovered);
        a.steps += w.steps;
        a.residual_evals += res;
        a.jacobian_evals += jac;
        a.seconds += w.start.elapsed().as_secs_f64();
    }

    /// What the profiler found, with the names from `dae` and the events of the run.
    pub(crate) fn finish(mut self, dae: &Dae, events: &[crate::Event]) -> Profile {
        // A window still open when the next restart came is not recovered; one open at the end is
        // closed as it stands.
        self.close_window_as(false);
        let linear = linear_solver_time();
        self.spent[Part::LinearSetup as usize] = linear.setup.saturating_sub(self.linear0.setup);
        self.spent[Part::LinearSolve as usize] = linear.solve.saturating_sub(self.linear0.solve);
        let (what, n) = self.uncharged(events);
        if n > 0 {
            // Events at the stop time: logged, no restart.
            self.account(&what).events += n;
        }
        let mut events = std::mem::take(&mut self.events);
        events.sort_by(|a, b| b.residual_evals.cmp(&a.residual_evals).then(a.what.cmp(&b.what)));
        let mut limiters: Vec<Limiter> = dae
            .merged_states()
            .into_iter()
            .enumerate()
            .map(|(k, merged_with)| Limiter {
                variable: dae.names[k].clone(),
                merged_with,
                steps: self.limited[k],
            })
            .collect();
        limiters.sort_by(|a, b| b.steps.cmp(&a.steps).then(a.variable.cmp(&b.variable)));
        Profile {
            total: 0.0,
            parts: PARTS
                .iter()
                .map(|&(p, name)| (name.to_string(), self.spent[p as usize].as_secs_f64()))
                .collect(),
            residual_evals: self.residuals,
            jacobian_evals: self.jacobians,
            linear_setups: linear.setups - self.linear0.setups,
            linear_solves: linear.solves - self.linear0.solves,
            steps: self.limited.iter().sum(),
            limiters,
            restarts: self.restarts,
            events,
            components: self.component_costs(dae),
            samples: self.costs.samples,
            samples_dropped: self.costs.dropped,
        }
    }

    /// The components' sampled time scaled to all residual evaluations; the residual's measured
    /// time less theirs shared by the other parts in proportion to their sampled time (each of
    /// those is timed once a run, near the clock's resolution). Largest first.
    fn component_costs(&self, dae: &Dae) -> Vec<ComponentCost> {
        let c = &self.costs;
        if c.samples == 0 {
            return Vec::new();
        }
        let scale = self.residuals as f64 / c.samples as f64;
        let part = |name: String, type_name: &str, seconds: f64| ComponentCost {
            name,
            type_name: type_name.to_string(),
            seconds,
        };
        let mut out: Vec<ComponentCost> = dae
            .components()
            .iter()
            .zip(&c.component)
            .filter(|(_, &s)| s > 0.0)
            .map(|(comp, &s)| part(comp.name.clone(), comp.type_name, s * scale))
            .collect();
        let components: f64 = out.iter().map(|p| p.seconds).sum();
        let rest = (self.spent[Part::Residual as usize].as_secs_f64() - components).max(0.0);
        let sampled = c.affine + c.node_sums + c.substitutions;
        if sampled > 0.0 {
            let share = |s: f64| rest * s / sampled;
            if c.affine_rows > 0 {
                out.push(part(format!("affine rows ({} rows)", c.affine_rows), "", share(c.affine)));
            }
            out.push(part("node sums".into(), "", share(c.node_sums)));
            out.push(part("substitutions".into(), "", share(c.substitutions)));
        } else {
            // No lap of theirs rose above the clock's own cost: they are not split.
            out.push(part("affine rows, node sums, substitutions".into(), "", rest));
        }
        out.retain(|p| p.seconds > 0.0);
        out.sort_by(|a, b| b.seconds.total_cmp(&a.seconds).then(a.name.cmp(&b.name)));
        out
    }
}

impl Profile {
    /// The parts with "other" (the run's time not in any part) at the end, for a run of `total`.
    pub(crate) fn with_total(mut self, total: Duration) -> Self {
        self.total = total.as_secs_f64();
        let measured: f64 = self.parts.iter().map(|p| p.1).sum();
        self.parts.push((
            "other (checks between steps, set-up, the profiler)".into(),
            (self.total - measured).max(0.0),
        ));
        self
    }
}

impl Run<'_> {
    /// Runs `f` inside a frame of `part` when the run is profiled.
    #[inline]
    pub(crate) fn timed<T>(&mut self, part: Part, f: impl FnOnce(&mut Self) -> T) -> T {
        if self.ida.problem().profile.is_none() {
            return f(self);
        }
        self.profiler(|p| p.enter(part));
        let r = f(self);
        self.profiler(Profiler::leave);
        r
    }

    fn profiler(&mut self, f: impl FnOnce(&mut Profiler)) {
        if let Some(p) = self.ida.problem_mut().profile.as_deref_mut() {
            f(p);
        }
    }

    /// After a successful step: its limiting unknown, the recovery after a restart.
    #[inline]
    pub(crate) fn profile_step(&mut self) {
        let Some(mut p) = self.ida.problem_mut().profile.take() else { return };
        let h = self.ida.last_interval().map_or(0.0, |(_, h)| h);
        if self.ida.err_weights(&mut p.w).is_err() || self.ida.estimated_local_errors(&mut p.e).is_err() {
            p.e.fill(0.0);
        }
        p.step(h);
        self.ida.problem_mut().profile = Some(p);
    }

    /// [`Run::restart`], accounted to the events logged since the last one when profiled.
    pub(crate) fn restart_profiled(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        next: f64,
        just_fired: &[usize],
    ) -> Result<(), Fail> {
        if self.sens.is_none() {
            return self.restart_profiled_plain(t, y, yp, next, just_fired);
        }
        self.sens_before_restart(t, y, yp, just_fired)?;
        self.restart_profiled_plain(t, y, yp, next, just_fired)?;
        self.sens_after_restart(t)
    }

    /// [`Run::restart_profiled`] without the sensitivities.
    fn restart_profiled_plain(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        next: f64,
        just_fired: &[usize],
    ) -> Result<(), Fail> {
        if self.ida.problem().profile.is_none() {
            return self.restart(t, y, yp, next, just_fired);
        }
        let h = self.ida.last_interval().map_or(0.0, |(_, h)| h);
        self.profiler(|p| p.restart_begins(h));
        let r = self.timed(Part::Restarts, |run| run.restart(t, y, yp, next, just_fired));
        let events = std::mem::take(&mut self.summary.events);
        self.profiler(|p| p.restart_done(&events));
        self.summary.events = events;
        r
    }

    /// Profiles the run of `ida` when the options ask for it.
    pub(crate) fn attach(ida: &mut Ida<Problem>, opts: &crate::Options) {
        if opts.profile {
            let states_only = opts.settings.error_control == crate::ErrorControl::States;
            let p = Profiler::new(&ida.problem().dae, states_only);
            ida.problem_mut().profile = Some(Box::new(p));
            // Dense and KLU can always be timed; were one not, its time would stay in IDA's own.
            let _ = ida.time_linear_solver();
        }
    }

    /// The profile of the run so far, when it is profiled (the profiler is gone afterwards).
    pub(crate) fn take_profile(&mut self) -> Option<Profile> {
        let p = self.ida.problem_mut().profile.take()?;
        Some(p.finish(&self.ida.problem().dae, &self.summary.events))
    }
}
