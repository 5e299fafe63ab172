//! The run loop: one IDA step at a time, then the crossings inside it, the step's checks, the
//! output rows up to it and the time events at its end.
//!
//! ```text
//! initialise (consistent values, modes, first row)      restart.rs
//! while t < stop:
//!     interrupted?                                      check_interrupt
//!     one step of IDA, up to the next time event
//!     stalled, overflowed?                              check_step
//!     crossings in the step, earliest first             crossings_in_step, scan.rs
//!         a switch inside it: restart there             restart.rs
//!     rows up to the step's end                         output.rs
//!     the last restart's switches still hold?           verify_switches
//!     time events at its end: switch, restart           events.rs
//! last row at the stop time                             output.rs
//! ```

use kirchhoff_compiler::System;
use std::collections::HashMap;

use kirchhoff_compiler::Dae;
use kirchhoff_model::Direction;
use sundials_wrapper::{Ida, Stats, Step, StepKind, Task};

use crate::error::Fail;
use crate::ida::{integrator, Problem};
use crate::output::RowBuffers;
use crate::profile::Part;
use crate::project::Projection;
use crate::scan::{crossed, left_zero, Scan};
use crate::summary::{add_stats, FinalState};
use crate::{LinearSolver, Options, Sink, SolveError, Summary};

/// Consecutive steps within 64 ulps of the time that mean the solver no longer advances. After a
/// restart IDA may begin with a few such steps and doubles them; a hundred in a row is no longer
/// a start but a collapse.
const STALL_STEPS: u32 = 100;

/// Steps after which the run must have covered more than 1e-9 of its length.
const PROGRESS_STEPS: u64 = 100_000;

/// Magnitude beyond which an unknown has left the range of numbers a physical model can mean
/// (products of two such values overflow `f64`).
const OVERFLOW: f64 = 1e150;

/// The counters of the whole run, or why it ended early.
pub(crate) type RunResult = Result<Stats, Fail>;

/// One run: the integrator with its model, the options, where the results go, and the state of
/// the loop between steps.
pub(crate) struct Run<'a> {
    pub(crate) ida: Ida<Problem>,
    pub(crate) opts: Options,
    pub(crate) sink: Box<dyn Sink + 'a>,
    pub(crate) summary: Summary,
    /// Counters of IDA runs before the last re-initialisation (IDAReInit resets them).
    pub(crate) acc: Stats,
    /// Index of the next output sample (with an output step).
    pub(crate) out_k: u64,
    /// Output, state and derivative buffers of `emit_upto`.
    pub(crate) out_buf: RowBuffers,
    /// Output points made consistent with the equations ([`crate::project`]), where they need it.
    pub(crate) projection: Option<Projection>,
    /// The time of the last (re-)initialisation: IDA's interpolant reaches no further back.
    pub(crate) last_restart: f64,
    /// The activity accounts, when asked for ([`crate::activity`]).
    pub(crate) activity: Option<crate::activity::Accounts>,
    /// A session's captured values ([`crate::session`]); `None` in `simulate`.
    pub(crate) capture: Option<crate::output::Capture>,
    /// Time and direction of each surface's last switch.
    pub(crate) last_switch: HashMap<usize, (f64, Direction)>,
    /// Limit surfaces already warned about.
    pub(crate) warned: Vec<usize>,
    /// Each surface's recent switching times, for the chattering guard.
    recent: Vec<Vec<f64>>,
    /// The model's time events, in order, and the next one due.
    pub(crate) time_events: Vec<f64>,
    pub(crate) next_te: usize,
    /// Time reached, and the time from which the current step is searched for crossings.
    pub(crate) t: f64,
    pub(crate) t_last: f64,
    pub(crate) scan: Scan,
    /// Surfaces at the last step end (or restart point), at the new one, and at the start of the
    /// part of the step still to be searched.
    pub(crate) g_prev: Vec<f64>,
    g_end: Vec<f64>,
    g_from: Vec<f64>,
    /// Steps in a row that did not advance.
    stalled: u32,
    /// Time at the last progress check and the steps since.
    progress: (f64, u64),
    /// The surfaces switched at the last restart and its time, checked after the next step.
    pub(crate) verify: (f64, Vec<usize>),
    /// The residual at the point of the switches being made, in the modes before them (its time
    /// and values), for the restart to judge whether the values are still consistent.
    pub(crate) r_before: Option<(f64, Vec<f64>)>,
    /// A sensitivity run's state ([`crate::sensitivity`]); `None` in `simulate`.
    pub(crate) sens: Option<Box<crate::sensitivity::hooks::SensRun>>,
    /// What the switches of the instant being restarted touched, when the model has independent
    /// subsystems and it is known; `None` means all of it.
    pub(crate) touched: Option<crate::restart::Touched>,
    /// IDA has run (a step, IDACalcIC) since its last re-initialisation in a restart: its
    /// counters hold work not yet added to `acc`.
    pub(crate) ida_ran: bool,
}

/// A surface crossing located inside the last step: its time, the surfaces that crossed by then
/// with their directions, and the interpolated state there.
struct Located {
    t: f64,
    fired: Vec<(usize, Direction)>,
    y: Vec<f64>,
    yp: Vec<f64>,
}

/// What a located crossing did.
enum Crossing {
    /// Nothing switched; the rest of the step is searched from `t`, where the surfaces were `g`.
    Passed { t: f64, g: Vec<f64> },
    /// Nothing switched, and the crossing is at the step's end.
    AtEnd,
    /// Surfaces switched at the step's end, which is a time event's: the restart waits for the
    /// time events of this instant.
    AtStop(Vec<usize>),
    /// Surfaces switched inside the step: the run restarted there.
    Restarted,
}

/// A run's summary before its first step.
pub(crate) fn new_summary(n: usize, ls: LinearSolver, start: f64) -> Summary {
    Summary {
        stats: Stats::default(),
        events: Vec::new(),
        wall: std::time::Duration::ZERO,
        linear_solver: ls,
        n,
        t_end: start,
        t_last_row: f64::NEG_INFINITY,
        rows: 0,
        interior_events: 0,
        flickers_ignored: 0,
        restarts_without_ic: 0,
        restarts_local: 0,
        restarts_by_newton: 0,
        steps_scanned: 0,
        steps_scanned_in_part: 0,
        warnings: Vec::new(),
        activity: Vec::new(),
        final_state: None,
        profile: None,
    }
}

/// Simulates `dae` from the options' start to their stop with the linear solver `ls`; the run's
/// summary comes back whatever the result.
pub(crate) fn solve<'a>(
    dae: Dae,
    ls: LinearSolver,
    opts: Options,
    sink: Box<dyn Sink + 'a>,
) -> (RunResult, Summary) {
    let summary = new_summary(dae.n, ls, opts.settings.start);
    let mut run = match Run::new(dae, ls, opts, sink, summary) {
        Ok(run) => run,
        Err((e, summary)) => return (Err(e), summary),
    };
    let result = run.go();
    if result.is_err() {
        // A failed or interrupted run's profile up to there (a slow run is often stopped).
        run.summary.profile = run.take_profile();
    }
    (result, run.summary)
}

impl<'a> Run<'a> {
    /// The run of `dae` before its initialisation: the integrator, the header written.
    pub(crate) fn new(
        mut dae: Dae,
        ls: LinearSolver,
        opts: Options,
        mut sink: Box<dyn Sink + 'a>,
        summary: Summary,
    ) -> Result<Self, (Fail, Summary)> {
        let projection = Projection::for_model(&dae);
        let names: Vec<String> = dae.outputs.iter().map(|o| o.name.clone()).collect();
        let units: Vec<String> = dae.outputs.iter().map(|o| o.unit.to_string()).collect();
        if let Err(e) = sink.header(&names, &units) {
            return Err(((e.into(), None), summary));
        }
        // Modes at the start: time events at or before the start have happened.
        let (n, nsurf, y0) = (dae.n, dae.surfaces.len(), dae.y0.clone());
        dae.init_modes(opts.settings.start, &y0, &vec![0.0; n]);
        let time_events: Vec<f64> = dae.time_events.iter().map(|e| e.t).collect();
        let next_te = time_events.partition_point(|&t| t <= opts.settings.start);
        let mut ida = match integrator(dae, ls, &opts.settings) {
            Ok(ida) => ida,
            Err(e) => return Err((e, summary)),
        };
        Run::attach(&mut ida, &opts);
        let ida_subsystem_surfaces = ida.problem().dae.subsystems().map(|s| s.of_surface.clone());
        let start = opts.settings.start;
        let activity =
            opts.activity.then(|| crate::activity::Accounts::new(ida.problem().dae.components().len()));
        Ok(Run {
            ida,
            opts,
            sink,
            summary,
            acc: Stats::default(),
            out_k: 0,
            out_buf: RowBuffers::default(),
            capture: None,
            last_restart: start,
            activity,
            projection,
            last_switch: HashMap::default(),
            warned: Vec::new(),
            recent: vec![Vec::new(); nsurf],
            time_events,
            next_te,
            t: start,
            t_last: start,
            scan: Scan::new(n, nsurf, ida_subsystem_surfaces),
            g_prev: vec![0.0; nsurf],
            g_end: vec![0.0; nsurf],
            g_from: vec![0.0; nsurf],
            stalled: 0,
            progress: (start, 0),
            verify: (start, Vec::new()),
            r_before: None,
            sens: None,
            touched: None,
            ida_ran: true,
        })
    }
}

impl Run<'_> {
    pub(crate) fn go(&mut self) -> RunResult {
        self.timed(Part::Restarts, Run::initialise)?;
        let stop = self.opts.settings.stop;
        self.advance_to(stop, false)?;
        self.last_row()?;
        self.finish()
    }

    /// Integrates from the time reached to `t_to` (at most the stop time), with every event on
    /// the way, and can go on from there. With `stop_there` IDA stops at `t_to`; otherwise it may
    /// step past it (as it steps past output times).
    pub(crate) fn advance_to(&mut self, t_to: f64, stop_there: bool) -> Result<(), Fail> {
        while self.t < t_to {
            // A target within rounding of the time reached is reached: a communication point
            // summed from fixed steps lands a few ulps past a time event the run has just
            // restarted at, and IDA refuses so short an interval after a restart ("tout too
            // close to t0").
            if t_to - self.t <= 8.0 * f64::EPSILON * t_to.abs() {
                break;
            }
            self.check_interrupt()?;
            self.r_before = None;
            let target = if stop_there { self.next_target().min(t_to) } else { self.next_target() };
            self.ida.set_stop_time(target).map_err(|e| self.fail(e))?;
            self.ida_ran = true;
            let step =
                self.timed(Part::Ida, |r| r.ida.solve(target, Task::OneStep)).map_err(|e| self.fail(e))?;
            self.check_step()?;
            self.profile_step();
            let Some(mut end_fired) = self.timed(Part::Events, |r| r.crossings_in_step(step, target))? else {
                continue; // restarted at a switch inside the step
            };
            self.t = step.t;
            self.t_last = step.t;
            std::mem::swap(&mut self.g_prev, &mut self.g_end);
            self.emit_upto(step.t, false, true)?;
            if self.verify_switches(step, target, &mut end_fired)? {
                continue; // restarted at the step's end
            }
            if step.kind == StepKind::StopTime {
                self.time_events_at_stop(&end_fired)?;
            }
        }
        Ok(())
    }

    /// The end of the run at the time reached: the final state and the counters.
    pub(crate) fn finish(&mut self) -> RunResult {
        self.summary.t_end = self.t;
        let p = self.ida.problem();
        self.summary.final_state = Some(FinalState {
            t: self.t,
            y: self.ida.y().to_vec(),
            yp: self.ida.yp().to_vec(),
            modes: p.dae.modes().to_vec(),
        });
        self.summary.steps_scanned = self.scan.scanned;
        self.summary.steps_scanned_in_part = self.scan.scanned_partly;
        if let Some(a) = self.activity.take() {
            self.summary.activity = a.into_activity(self.ida.problem().dae.components());
        }
        let last = self.ida.stats().map_err(|e| self.fail(e))?;
        self.summary.profile = self.take_profile();
        Ok(add_stats(self.acc, self.unaccounted(last)))
    }

    /// The next time the integration must stop at: a time event or the stop time.
    pub(crate) fn next_target(&self) -> f64 {
        let stop = self.opts.settings.stop;
        self.time_events.get(self.next_te).copied().unwrap_or(stop).min(stop)
    }

    /// A signal handler asked the run to end.
    fn check_interrupt(&self) -> Result<(), Fail> {
        let flag = self.opts.interrupt.as_ref();
        if flag.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
            return Err((SolveError::Interrupted { t: self.t }, self.stats_so_far()));
        }
        Ok(())
    }

    /// After each step: steps collapsed against the time ([`STALL_STEPS`] in a row: the solver no
    /// longer advances, as when a quotient or a power leaves its domain and IDA keeps shrinking its
    /// step in front of it), or an unknown that left the range of numbers, ends the run.
    fn check_step(&mut self) -> Result<(), Fail> {
        let (tn, h) = self.ida.last_interval().map_err(|e| self.fail(e))?;
        if tn <= self.t || h.abs() <= 64.0 * f64::EPSILON * tn.abs() {
            self.stalled += 1;
        } else {
            self.stalled = 0;
        }
        // Many steps without progress: 10^5 steps that together cover less than 1e-9 of the run.
        self.progress.1 += 1;
        if self.progress.1 >= PROGRESS_STEPS {
            if tn - self.progress.0 < 1e-9 * (self.opts.settings.stop - self.opts.settings.start) {
                self.stalled = STALL_STEPS;
            }
            self.progress = (tn, 0);
        }
        if self.stalled >= STALL_STEPS {
            let stats = self.stats_so_far();
            let hint = match (self.surface_at_zero(tn), self.hint()) {
                (Some(a), Some(b)) => Some(format!("{a}; {b}")),
                (a, b) => a.or(b),
            };
            return Err((SolveError::Stalled { t: tn, h, hint }, stats));
        }
        let y = self.ida.y();
        if let Some((k, &v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite() || v.abs() > OVERFLOW) {
            let variable = self.ida.problem().dae.names[k].clone();
            return Err((SolveError::Overflow { t: tn, variable, value: v }, self.stats_so_far()));
        }
        Ok(())
    }

    /// Crossings within the step: a sign change of a surface between the step's ends, or (the
    /// interior scan) one that begins and ends inside it, found on IDA's interpolant. The earliest
    /// wins; the state there is interpolated. A crossing that switches nothing (a flicker, a mode
    /// already taken) is passed, and the rest of the step is searched again from it.
    ///
    /// Returns the surfaces that switched at the step's end when that is a time event's (they
    /// restart with it), or `None` when a switch inside the step restarted the run there.
    fn crossings_in_step(&mut self, step: Step, target: f64) -> Result<Option<Vec<usize>>, Fail> {
        let nsurf = self.g_end.len();
        if nsurf == 0 {
            return Ok(Some(Vec::new()));
        }
        let (tn, h) = self.ida.last_interval().map_err(|e| self.fail(e))?;
        let mut from = self.t_last.max(tn - h);
        let (p, y, yp) = self.ida.solution_mut();
        p.dae.surface_values(step.t, y, yp, &mut self.g_end);
        self.g_from.copy_from_slice(&self.g_prev);
        let mut zero_passed: Vec<usize> = Vec::new();
        for pass in 0..4 * nsurf + 8 {
            let Some((event, interior)) = self.next_crossing(from, step.t, pass, &mut zero_passed)? else {
                break;
            };
            match self.take_crossing(event, interior, step, target)? {
                Crossing::Passed { t, g } => {
                    from = t;
                    self.g_from = g;
                    // A surface that left zero without switching anything is on its new side.
                    for s in zero_passed.drain(..) {
                        if self.g_from[s] == 0.0 {
                            self.g_from[s] = self.g_end[s].signum() * f64::MIN_POSITIVE;
                        }
                    }
                }
                Crossing::AtEnd => break,
                Crossing::AtStop(switched) => return Ok(Some(switched)),
                Crossing::Restarted => return Ok(None),
            }
        }
        Ok(Some(Vec::new()))
    }

    /// The earliest crossing in `[from, t_end]`, and whether the interior scan found it. Surfaces
    /// that start the interval exactly at zero and leave it are an event at its start, in the
    /// direction they move (`zero_passed` lists them).
    fn next_crossing(
        &mut self,
        from: f64,
        t_end: f64,
        pass: usize,
        zero_passed: &mut Vec<usize>,
    ) -> Result<Option<(Located, bool)>, Fail> {
        let nsurf = self.g_end.len();
        let (g_from, g_end) = (&self.g_from, &self.g_end);
        let side = |g: f64| if g > 0.0 { Direction::Rising } else { Direction::Falling };
        let leaving: Vec<(usize, Direction)> =
            (0..nsurf).filter(|&s| left_zero(g_from[s], g_end[s])).map(|s| (s, side(g_end[s]))).collect();
        if !leaving.is_empty() {
            let n = self.ida.n();
            let (mut y, mut yp) = (vec![0.0; n], vec![0.0; n]);
            self.ida.dky(from, 0, &mut y).map_err(|e| self.fail(e))?;
            self.ida.dky(from, 1, &mut yp).map_err(|e| self.fail(e))?;
            *zero_passed = leaving.iter().map(|&(s, _)| s).collect();
            return Ok(Some((Located { t: from, fired: leaving, y, yp }, false)));
        }
        let mut event = None;
        let crossing: Vec<usize> = (0..nsurf).filter(|&s| crossed(g_from[s], g_end[s])).collect();
        if !crossing.is_empty() {
            let (tc, fired) = self
                .scan
                .locate(&mut self.ida, from, t_end, &self.g_from, &self.g_end, &crossing)
                .map_err(|e| self.fail(e))?;
            event = Some((Located { t: tc, fired, y: self.scan.y.clone(), yp: self.scan.yp.clone() }, false));
        }
        if self.opts.interior_scan {
            let missed = if pass == 0 {
                self.scan.screen(&mut self.ida, from, t_end, &self.g_end)
            } else {
                self.scan.find(&mut self.ida, from, t_end)
            }
            .map_err(|e| self.fail(e))?;
            if let Some((ts, s, dir)) = missed {
                if event.as_ref().is_none_or(|(e, _)| ts < e.t) {
                    let (y, yp) = (self.scan.y.clone(), self.scan.yp.clone());
                    event = Some((Located { t: ts, fired: vec![(s, dir)], y, yp }, true));
                }
            }
        }
        Ok(event)
    }

    /// Writes the rows up to a located crossing, offers its surfaces to their components, and
    /// restarts the run there if one switched.
    fn take_crossing(
        &mut self,
        event: Located,
        interior: bool,
        step: Step,
        target: f64,
    ) -> Result<Crossing, Fail> {
        let Located { t: mut tc, fired, mut y, mut yp } = event;
        // A crossing a few ulps before a time event is at the time event: restarting in between
        // would leave IDA a step too short to take.
        if step.kind == StepKind::StopTime && step.t - tc <= 100.0 * f64::EPSILON * step.t.abs().max(1.0) {
            tc = step.t;
            y.copy_from_slice(self.ida.y());
            yp.copy_from_slice(self.ida.yp());
        }
        let at_end = tc >= step.t;
        let g_before = self.surfaces_at(tc, &y, &yp);
        // The rows up to the crossing, in the modes before it. At a limit of a component's
        // physics the row at the crossing itself may not be finite (a gas volume of zero): the
        // limit's error below is the one to report.
        let at_limit = {
            let d = &self.ida.problem().dae;
            fired.iter().any(|&(s, dir)| dir == Direction::Falling && d.surfaces[s].limit.is_some())
        };
        match self.emit_upto(tc, false, at_end) {
            Err((SolveError::NotFinite { .. }, _)) if at_limit => {}
            r => r?,
        }
        let comps = self.components_of(fired.iter().map(|&(s, _)| s));
        self.note_residual_before(tc, &y, &yp, &comps);
        let mut switched = Vec::new();
        for (s, dir) in fired {
            let mut recent = std::mem::take(&mut self.recent[s]);
            let r = self.surface_event(s, dir, tc, &y, &yp, &mut recent);
            self.recent[s] = recent;
            if r? {
                switched.push(s);
            }
        }
        if switched.is_empty() {
            return Ok(if at_end { Crossing::AtEnd } else { Crossing::Passed { t: tc, g: g_before } });
        }
        if at_end && step.kind == StepKind::StopTime {
            return Ok(Crossing::AtStop(switched));
        }
        // The step went past a switch: restart there; IDA's solution beyond `tc` belonged to the
        // old modes and is discarded.
        if interior {
            self.summary.interior_events += 1;
        }
        self.t = tc;
        self.t_last = tc;
        self.restart_profiled(tc, &y, &yp, target, &switched)?;
        self.restarted_at(tc);
        self.verify_after(tc, switched);
        Ok(Crossing::Restarted)
    }

    /// The surfaces that switched at the last restart sat at zero there, up to round-off; once
    /// the solution has moved on (past the flicker window), a mode that disagrees with the side
    /// its surface is on was the wrong choice: switch again at this step's end rather than go on
    /// in it. Switching straight back means neither mode holds (an algebraic loop through a
    /// saturation that has to jump, a relay with hysteresis): an error, not a result. Returns
    /// whether the run restarted here (at a time event's step the switches join `end_fired`).
    fn verify_switches(&mut self, step: Step, target: f64, end_fired: &mut Vec<usize>) -> Result<bool, Fail> {
        if self.verify.1.is_empty() || step.t - self.verify.0 <= self.flicker_window() {
            return Ok(false);
        }
        let (_, pending) = std::mem::take(&mut self.verify);
        let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
        let mut again = Vec::new();
        let pending: Vec<usize> = pending.into_iter().filter(|&s| self.follows_sides(s)).collect();
        if !pending.is_empty() {
            let comps = self.components_of(pending.iter().copied());
            self.note_residual_before(step.t, &y, &yp, &comps);
        }
        for s in pending {
            let dir = match self.g_prev[s] {
                g if g > 0.0 => Direction::Rising,
                g if g < 0.0 => Direction::Falling,
                _ => continue,
            };
            let back = self.last_switch.get(&s).is_some_and(|&(_, d)| d != dir);
            if back && self.would_switch(s, dir, step.t, &y, &yp) {
                return Err(self.no_consistent_mode(s, step.t));
            }
            let mut recent = std::mem::take(&mut self.recent[s]);
            let r = self.surface_event(s, dir, step.t, &y, &yp, &mut recent);
            self.recent[s] = recent;
            if r? {
                again.push(s);
            }
        }
        if again.is_empty() {
            return Ok(false);
        }
        if step.kind == StepKind::StopTime {
            end_fired.extend(again);
            return Ok(false);
        }
        if step.t >= self.opts.settings.stop {
            return Ok(false);
        }
        self.restart_profiled(step.t, &y, &yp, target, &again)?;
        self.restarted_at(step.t);
        self.verify_after(step.t, again);
        Ok(true)
    }

    /// Whether crossing surface `s` in direction `dir` would switch its component's modes (asked
    /// on a copy: the modes are restored).
    fn would_switch(&mut self, s: usize, dir: Direction, t: f64, y: &[f64], yp: &[f64]) -> bool {
        let dae = &mut self.ida.problem_mut().dae;
        let (comp, local) = (dae.surfaces[s].comp, dae.surfaces[s].local);
        let saved = dae.modes().to_vec();
        let switched = dae.on_surface(comp, local, dir, t, y, yp).is_some();
        dae.set_modes(&saved);
        switched
    }
}
