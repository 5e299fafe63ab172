//! Solves a compiled [`Dae`] with SUNDIALS IDA: consistent initial conditions, integration with
//! event location (sign changes at step ends and crossings inside a step, bisected on IDA's
//! interpolant), exact time events, mode switches with re-initialisation, chattering detection,
//! and output sampled by interpolation and streamed to a [`Sink`] while the run goes.
#![warn(missing_docs)]
// The error of the run loop carries IDA's message and the statistics up to the failure; it is
// returned once per run, so its size is irrelevant and boxing it would only add noise.
#![allow(clippy::result_large_err)]

use std::cell::RefCell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use kirchhoff_compiler::Dae;
use kirchhoff_model::Direction;
use sundials_wrapper::{Atol, CallbackError, IcMode, Ida, SparsePattern, Stats, StepKind, Task};

mod project;

/// Which linear solver IDA uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearSolver {
    /// Dense LU with the exact dense Jacobian.
    Dense,
    /// KLU sparse LU with the exact sparse Jacobian.
    Klu,
}

/// Systems with at least this many unknowns use KLU when the choice is automatic. Measured with
/// callgrind on RC ladders and the EHA against Debian's SUNDIALS 6.4.1 (docs/PERFORMANCE.md):
/// dense and KLU cost the same at 5–7 unknowns, KLU is 12 % cheaper at 13, 33 % at 25, 28 % on the
/// EHA's 30 and 64 % at 81 (Debian's dense LU is unblocked, without BLAS).
pub const KLU_THRESHOLD: usize = 8;

/// Run settings.
#[derive(Clone, Debug)]
pub struct Options {
    /// Start time [s].
    pub start: f64,
    /// Stop time [s].
    pub stop: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Output interval [s]; `None` outputs every internal step.
    pub output_step: Option<f64>,
    /// Largest step [s].
    pub max_step: Option<f64>,
    /// `None` chooses by size ([`KLU_THRESHOLD`]).
    pub linear_solver: Option<LinearSolver>,
    /// A surface crossing more than this many times within [`Options::chatter_window`] is chattering.
    pub chatter_count: usize,
    /// Time window for chattering detection [s].
    pub chatter_window: f64,
    /// Scan each step for surfaces that cross zero and come back within it (on by default; off
    /// only to measure what it finds).
    pub interior_scan: bool,
    /// Leave algebraic unknowns out of IDA's local error test (`IDASetSuppressAlg`). Faster when the
    /// algebraic unknowns are smooth functions of the states, but their interpolated outputs between
    /// steps are then not error-controlled; off by default.
    pub suppress_alg: bool,
    /// A negative absolute pressure is a warning (once per surface) instead of an error.
    pub allow_negative_pressure: bool,
    /// Set from outside (a signal handler) to end the run cleanly at the next step.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            start: 0.0,
            stop: 1.0,
            rtol: 1e-6,
            atol: 1e-8,
            output_step: None,
            max_step: None,
            linear_solver: None,
            chatter_count: 50,
            chatter_window: 1e-6,
            interior_scan: true,
            suppress_alg: false,
            allow_negative_pressure: false,
            interrupt: None,
        }
    }
}

/// Receives results while the run goes.
pub trait Sink {
    /// Called once with the output names and units.
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()>;
    /// One row at time `t`.
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()>;
    /// An event happened (already in the summary too).
    fn event(&mut self, _e: &Event) -> std::io::Result<()> {
        Ok(())
    }
    /// The run ended (successfully or not): flush.
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Collects everything in memory (tests, `compare`).
#[derive(Debug, Default, Clone)]
pub struct Memory {
    /// Output names.
    pub names: Vec<String>,
    /// Output units.
    pub units: Vec<String>,
    /// Times.
    pub t: Vec<f64>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Memory {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

impl Sink for Memory {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        self.units = units.to_vec();
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.t.push(t);
        self.rows.push(values.to_vec());
        Ok(())
    }
}

/// A logged event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time [s].
    pub t: f64,
    /// Component name.
    pub component: String,
    /// What happened (`open`, `close`, `step`, `saturate_high`...).
    pub event: String,
    /// Surface direction (+1 rising, −1 falling), 0 for time events.
    pub direction: i32,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Summary {
    /// IDA's counters (summed over restarts by IDA itself; IDAReInit keeps them).
    pub stats: Stats,
    /// Events in order.
    pub events: Vec<Event>,
    /// Wall time of the solve.
    pub wall: Duration,
    /// Linear solver used.
    pub linear_solver: LinearSolver,
    /// Number of unknowns.
    pub n: usize,
    /// Last time reached.
    pub t_end: f64,
    /// Time of the last output row written (`-inf` before the first).
    pub t_last_row: f64,
    /// Output rows written.
    pub rows: usize,
    /// Crossings found inside a step (both ends on the same side) rather than by IDA.
    pub interior_events: usize,
    /// Reversals of a surface within nanoseconds of its last switch, ignored as round-off.
    pub flickers_ignored: usize,
    /// Steps whose cubic screen sent them to the full interior scan.
    pub steps_scanned: usize,
    /// Warnings (a negative pressure that the run allows), in order.
    pub warnings: Vec<String>,
}

impl Summary {
    /// Events counted by `component.event`, sorted by name.
    pub fn event_counts(&self) -> Vec<(String, usize)> {
        let mut m: std::collections::BTreeMap<String, usize> = Default::default();
        for e in &self.events {
            *m.entry(format!("{}.{}", e.component, e.event)).or_default() += 1;
        }
        m.into_iter().collect()
    }
}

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

/// Non-finite residual rows seen by the callbacks, for the failure hint.
#[derive(Default)]
struct Trouble {
    row: Option<usize>,
}

/// Simulates `dae` with `opts`, streaming to `sink`.
pub fn simulate(dae: Dae, opts: &Options, sink: &mut dyn Sink) -> Result<Summary, Box<Failure>> {
    let wall0 = Instant::now();
    let n = dae.n;
    let ls = opts.linear_solver.unwrap_or(if n >= KLU_THRESHOLD {
        LinearSolver::Klu
    } else {
        LinearSolver::Dense
    });
    let mut summary = Summary {
        stats: Stats::default(),
        events: Vec::new(),
        wall: Duration::ZERO,
        linear_solver: ls,
        n,
        t_end: opts.start,
        t_last_row: f64::NEG_INFINITY,
        rows: 0,
        interior_events: 0,
        flickers_ignored: 0,
        steps_scanned: 0,
        warnings: Vec::new(),
    };
    let dae = Rc::new(RefCell::new(dae));
    let trouble = Rc::new(RefCell::new(Trouble::default()));
    let mut run = Run {
        dae: dae.clone(),
        trouble: trouble.clone(),
        opts,
        sink,
        summary: &mut summary,
        out_k: 0,
        acc: Stats::default(),
        last_switch: Default::default(),
        out_buf: Default::default(),
        warned: Vec::new(),
        last_row_t: f64::NEG_INFINITY,
        projection: project::Projection::for_model(&dae.borrow()),
        progress: (opts.start, 0),
    };
    let result = run.go(ls);
    let _ = run.sink.finish();
    summary.wall = wall0.elapsed();
    match result {
        Ok(stats) => {
            summary.stats = stats;
            Ok(summary)
        }
        Err((error, stats)) => {
            if let Some(s) = stats {
                summary.stats = s;
            }
            Err(Box::new(Failure { error, summary }))
        }
    }
}

struct Run<'a> {
    dae: Rc<RefCell<Dae>>,
    trouble: Rc<RefCell<Trouble>>,
    opts: &'a Options,
    sink: &'a mut dyn Sink,
    summary: &'a mut Summary,
    out_k: u64,
    /// Counters of IDA runs before the last re-initialisation (IDAReInit resets them).
    acc: Stats,
    /// Time and direction of each surface's last switch.
    last_switch: std::collections::HashMap<usize, (f64, Direction)>,
    /// Output, state and derivative buffers of `emit_upto`.
    out_buf: (Vec<f64>, Vec<f64>, Vec<f64>),
    /// Limit surfaces already warned about.
    warned: Vec<usize>,
    /// Time of the last row written.
    last_row_t: f64,
    /// Output points made consistent with the equations ([`project`]), where they need it.
    projection: Option<project::Projection>,
    /// Time at the last progress check and the steps since.
    progress: (f64, u64),
}

type RunResult = Result<Stats, (SolveError, Option<Stats>)>;

/// A surface crossing located inside the last step: its time, the surfaces that crossed by then
/// with their directions, and the interpolated state there.
struct Located {
    t: f64,
    fired: Vec<(usize, Direction)>,
    y: Vec<f64>,
    yp: Vec<f64>,
}

impl Run<'_> {
    fn go(&mut self, ls: LinearSolver) -> RunResult {
        let o = self.opts;
        let (n, y0, names, units, differential, nsurf) = {
            let d = self.dae.borrow();
            let names: Vec<String> = d.outputs.iter().map(|o| o.name.clone()).collect();
            let units: Vec<String> = d.outputs.iter().map(|o| o.unit.to_string()).collect();
            (d.n, d.y0.clone(), names, units, d.differential.clone(), d.surfaces.len())
        };
        self.sink.header(&names, &units).map_err(|e| (e.into(), None))?;
        // Modes at the start: time events at or before the start have happened.
        {
            let mut d = self.dae.borrow_mut();
            d.init_modes(o.start, &y0, &vec![0.0; n]);
        }
        let ida_err =
            |e: sundials_wrapper::Error| (SolveError::Ida { t: o.start, source: e, hint: None }, None);
        let dae_r = self.dae.clone();
        let tr = self.trouble.clone();
        let mut ida = Ida::new(o.start, &y0, &vec![0.0; n], move |t, y, yp, r| {
            dae_r.borrow_mut().residual(t, y, yp, r);
            if let Some(row) = r.iter().position(|v| !v.is_finite()) {
                tr.borrow_mut().row = Some(row);
                return Err(CallbackError::Recoverable);
            }
            Ok(())
        })
        .map_err(ida_err)?;
        ida.set_tolerances(o.rtol, Atol::Scalar(o.atol)).map_err(ida_err)?;
        match ls {
            LinearSolver::Dense => {
                let dae_j = self.dae.clone();
                ida.set_dense_solver(Some(Box::new(move |a, m| {
                    dae_j.borrow_mut().jacobian_dense(a.t, a.cj, a.y, a.yp, |r, c, v| m.add(r, c, v));
                    Ok(())
                })))
                .map_err(ida_err)?;
            }
            LinearSolver::Klu => {
                let pattern = {
                    let d = self.dae.borrow();
                    SparsePattern {
                        n,
                        col_ptr: d.pattern.col_ptr.clone(),
                        row_idx: d.pattern.row_idx.clone(),
                    }
                };
                let dae_j = self.dae.clone();
                ida.set_klu_solver(pattern, move |a, values| {
                    dae_j.borrow_mut().jacobian_sparse(a.t, a.cj, a.y, a.yp, values);
                    Ok(())
                })
                .map_err(ida_err)?;
            }
        }
        ida.set_id(&differential).map_err(ida_err)?;
        // Algebraic unknowns (port flows, torques, signals) follow the states exactly through the
        // algebraic equations; testing their local error only shrinks steps (index-1 DAE).
        ida.set_suppress_alg(o.suppress_alg).map_err(ida_err)?;
        ida.set_max_num_steps(1_000_000).map_err(ida_err)?;
        if let Some(h) = o.max_step {
            ida.set_max_step(h).map_err(ida_err)?;
        }
        // Surfaces are not given to IDA's root finding: IDA would interpolate the solution at
        // every step's end to evaluate them (IDAGetSolution) although the step's own solution is
        // at hand. Sign changes at the step ends are found here and located by bisection on IDA's
        // interpolant, together with the crossings inside a step that IDA could not see.
        let time_events: Vec<f64> = self.dae.borrow().time_events.iter().map(|e| e.t).collect();
        let mut next_te = time_events.partition_point(|&t| t <= o.start);
        let first_target = time_events.get(next_te).copied().unwrap_or(o.stop).min(o.stop);
        let tout1 = o.start + (first_target - o.start).min(o.output_step.unwrap_or(f64::INFINITY));
        self.consistent_init(&mut ida, tout1, o.start)?;
        // The modes were chosen from the guesses; the consistent values may put a kink on its other
        // side (a dead zone fed by an algebraic signal): choose again from them until they agree.
        for pass in 0..=nsurf + 1 {
            let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
            let before = self.dae.borrow().modes.clone();
            self.dae.borrow_mut().init_modes(o.start, &y, &yp);
            if self.dae.borrow().modes == before {
                break;
            }
            if pass == nsurf + 1 {
                // The choice never settles: each mode's consistent values select another one.
                let m = self.dae.borrow().modes.iter().zip(&before).position(|(a, b)| a != b).unwrap_or(0);
                let s = self.dae.borrow().surfaces.iter().position(|si| {
                    let c = &self.dae.borrow().comps[si.comp];
                    (c.mode0..c.mode0 + c.nmodes).contains(&m)
                });
                return Err(self.no_consistent_mode(s.unwrap_or(0), o.start, &ida));
            }
            let st = ida.stats().map_err(|e| self.fail(&ida, e))?;
            self.acc = add_stats(self.acc, st);
            ida.reinit(o.start, &y, &yp).map_err(|e| self.fail(&ida, e))?;
            self.consistent_init(&mut ida, tout1, o.start)?;
        }
        // A limit already below zero at the start (a chamber that begins with no volume).
        {
            let g0 = self.surfaces_at(o.start, ida.y(), ida.yp());
            let limits: Vec<(usize, kirchhoff_model::Limit)> = {
                let d = self.dae.borrow();
                (0..nsurf)
                    .filter_map(|s| d.surfaces[s].limit.filter(|_| g0[s] < 0.0).map(|l| (s, l)))
                    .collect()
            };
            for (s, l) in limits {
                self.limit_crossed(s, l, o.start, &ida)?;
            }
        }
        self.emit_upto(&ida, o.start, true, true)?;

        let mut t = o.start;
        let mut t_last = o.start;
        let mut recent: Vec<Vec<f64>> = vec![Vec::new(); nsurf];
        let mut scan = Scan::new(n, nsurf);
        // Surfaces at the last step end (or restart point) and at the new one.
        let mut g_prev = self.surfaces_at(o.start, ida.y(), ida.yp());
        let mut g_end = vec![0.0; nsurf];
        // Surfaces at the start of the part of the step still to be searched.
        let mut g_from = vec![0.0; nsurf];
        scan.seed(o.start, &g_prev);
        let mut stalled = 0;
        // The surfaces switched at the last restart and its time, checked after the next step.
        let mut verify: (f64, Vec<usize>) = (o.start, Vec::new());
        let flicker = 1e-9 * (o.stop - o.start).abs().max(1.0);
        while t < o.stop {
            if o.interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
                return Err((SolveError::Interrupted { t }, stats));
            }
            let target = time_events.get(next_te).copied().unwrap_or(o.stop).min(o.stop);
            ida.set_stop_time(target).map_err(|e| self.fail(&ida, e))?;
            let step = ida.solve(target, Task::OneStep).map_err(|e| self.fail(&ida, e))?;
            self.check_step(&ida, t, &mut stalled)?;
            // Crossings within the step: a sign change of a surface between the step's ends, or
            // (the interior scan) one that begins and ends inside it, found on IDA's interpolant.
            // The earliest wins; the state there is interpolated. A crossing that switches
            // nothing (a flicker, a mode already taken) is passed, and the rest of the step is
            // searched again from it.
            let mut end_fired: Vec<usize> = Vec::new();
            let mut restarted = false;
            let mut zero_passed: Vec<usize> = Vec::new();
            if nsurf > 0 {
                let (tn, h) = ida.last_interval().map_err(|e| self.fail(&ida, e))?;
                let mut from = t_last.max(tn - h);
                self.dae.borrow_mut().surface_values(step.t, ida.y(), ida.yp(), &mut g_end);
                g_from.copy_from_slice(&g_prev);
                for pass in 0..4 * nsurf + 8 {
                    let mut event: Option<Located> = None;
                    let mut interior = false;
                    // Surfaces that start the interval exactly at zero and leave it: an event at
                    // its start, in the direction they move.
                    let leaving: Vec<(usize, Direction)> = (0..nsurf)
                        .filter(|&s| left_zero(g_from[s], g_end[s]))
                        .map(|s| (s, if g_end[s] > 0.0 { Direction::Rising } else { Direction::Falling }))
                        .collect();
                    if !leaving.is_empty() {
                        let (mut y, mut yp) = (vec![0.0; n], vec![0.0; n]);
                        ida.dky(from, 0, &mut y).map_err(|e| self.fail(&ida, e))?;
                        ida.dky(from, 1, &mut yp).map_err(|e| self.fail(&ida, e))?;
                        zero_passed = leaving.iter().map(|&(s, _)| s).collect();
                        event = Some(Located { t: from, fired: leaving, y, yp });
                    } else {
                        let mut dae = self.dae.borrow_mut();
                        let crossing: Vec<usize> =
                            (0..nsurf).filter(|&s| crossed(g_from[s], g_end[s])).collect();
                        if !crossing.is_empty() {
                            let (tc, fired) = scan
                                .locate(&ida, &mut dae, from, step.t, &g_from, &g_end, &crossing)
                                .map_err(|e| self.fail(&ida, e))?;
                            event = Some(Located { t: tc, fired, y: scan.y.clone(), yp: scan.yp.clone() });
                        }
                        if o.interior_scan {
                            let missed = if pass == 0 {
                                scan.screen(&ida, &mut dae, from, step.t, &g_end)
                            } else {
                                scan.find(&ida, &mut dae, from, step.t)
                            }
                            .map_err(|e| self.fail(&ida, e))?;
                            if let Some((ts, s, dir)) = missed {
                                if event.as_ref().is_none_or(|e| ts < e.t) {
                                    event = Some(Located {
                                        t: ts,
                                        fired: vec![(s, dir)],
                                        y: scan.y.clone(),
                                        yp: scan.yp.clone(),
                                    });
                                    interior = true;
                                }
                            }
                        }
                    }
                    let Some(Located { t: mut tc, fired, mut y, mut yp }) = event else { break };
                    // A crossing a few ulps before a time event is at the time event: restarting
                    // in between would leave IDA a step too short to take.
                    if step.kind == StepKind::StopTime
                        && step.t - tc <= 100.0 * f64::EPSILON * step.t.abs().max(1.0)
                    {
                        tc = step.t;
                        y.copy_from_slice(ida.y());
                        yp.copy_from_slice(ida.yp());
                    }
                    let at_end = tc >= step.t;
                    let g_before = self.surfaces_at(tc, &y, &yp);
                    // The rows up to the crossing, in the modes before it. At a limit of a
                    // component's physics the row at the crossing itself may not be finite (a gas
                    // volume of zero): the limit's error below is the one to report.
                    let at_limit = {
                        let d = self.dae.borrow();
                        fired
                            .iter()
                            .any(|&(s, dir)| dir == Direction::Falling && d.surfaces[s].limit.is_some())
                    };
                    match self.emit_upto(&ida, tc, false, at_end) {
                        Err((SolveError::NotFinite { .. }, _)) if at_limit => {}
                        r => r?,
                    }
                    let mut switched = Vec::new();
                    for (s, dir) in fired {
                        if self.surface_event(s, dir, tc, &y, &yp, &mut recent, &ida)? {
                            switched.push(s);
                        }
                    }
                    if !switched.is_empty() {
                        if at_end && step.kind == StepKind::StopTime {
                            // Restart once, below, with the time events of this instant.
                            end_fired = switched;
                        } else {
                            // The step went past a switch: restart there; IDA's solution beyond
                            // `tc` belonged to the old modes and is discarded.
                            if interior {
                                self.summary.interior_events += 1;
                            }
                            t = tc;
                            t_last = tc;
                            self.restart(&mut ida, t, &y, &yp, target, &switched)?;
                            g_prev = self.surfaces_at(t, ida.y(), ida.yp());
                            scan.reset();
                            scan.seed(t, &g_prev);
                            verify = (t, switched);
                            restarted = true;
                        }
                        break;
                    }
                    if at_end {
                        break;
                    }
                    from = tc;
                    g_from = g_before;
                    // A surface that left zero without switching anything is on its new side.
                    for s in zero_passed.drain(..) {
                        if g_from[s] == 0.0 {
                            g_from[s] = g_end[s].signum() * f64::MIN_POSITIVE;
                        }
                    }
                }
            }
            if restarted {
                continue;
            }
            t = step.t;
            t_last = t;
            std::mem::swap(&mut g_prev, &mut g_end);
            self.emit_upto(&ida, t, false, true)?;
            // The surfaces that switched at the last restart sat at zero there, up to round-off;
            // once the solution has moved on (past the flicker window), a mode that disagrees
            // with the side its surface is on was the wrong choice: switch again here rather than
            // go on in it. Switching straight back means neither mode holds (an algebraic loop
            // through a saturation that jumps, a relay with hysteresis): an error, not a result.
            if !verify.1.is_empty() && t - verify.0 > flicker {
                let (_, pending) = std::mem::take(&mut verify);
                let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
                let mut again = Vec::new();
                for s in pending {
                    let dir = match g_prev[s] {
                        g if g > 0.0 => Direction::Rising,
                        g if g < 0.0 => Direction::Falling,
                        _ => continue,
                    };
                    let back = self.last_switch.get(&s).is_some_and(|&(_, d)| d != dir);
                    if back && self.would_switch(s, dir, t, &y, &yp) {
                        return Err(self.no_consistent_mode(s, t, &ida));
                    }
                    if self.surface_event(s, dir, t, &y, &yp, &mut recent, &ida)? {
                        again.push(s);
                    }
                }
                if !again.is_empty() {
                    if step.kind == StepKind::StopTime {
                        end_fired.extend(again);
                    } else if t < o.stop {
                        self.restart(&mut ida, t, &y, &yp, target, &again)?;
                        g_prev = self.surfaces_at(t, ida.y(), ida.yp());
                        scan.reset();
                        scan.seed(t, &g_prev);
                        verify = (t, again);
                        continue;
                    }
                }
            }
            if step.kind == StepKind::StopTime {
                let mut changed = !end_fired.is_empty();
                while next_te < time_events.len() && time_events[next_te] <= t {
                    let (what, component) = {
                        let mut dae = self.dae.borrow_mut();
                        let what = dae.on_time_event(next_te);
                        (what, dae.comps[dae.time_events[next_te].comp].name.clone())
                    };
                    self.log(Event { t, component, event: what.to_string(), direction: 0 })?;
                    next_te += 1;
                    changed = true;
                    // A time event changes the inputs' law (a table's breakpoint): a surface may
                    // turn back at this instant (a ramp touching a limit and leaving it), which is
                    // physics, not the round-off flicker of a restart.
                    self.last_switch.clear();
                }
                if changed && t < o.stop {
                    let next = time_events.get(next_te).copied().unwrap_or(o.stop).min(o.stop);
                    let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
                    self.restart(&mut ida, t, &y, &yp, next, &end_fired)?;
                    g_prev = self.surfaces_at(t, ida.y(), ida.yp());
                    scan.reset();
                    scan.seed(t, &g_prev);
                    verify = (t, end_fired.clone());
                }
            }
        }
        // The last row is always at the stop time, also when the output step does not divide the
        // run (or is longer than it).
        if o.output_step.is_some() && t >= o.stop && self.last_row_t < o.stop {
            let mut vals = vec![0.0; self.dae.borrow().outputs.len()];
            let (mut y, mut yp) = (ida.y().to_vec(), ida.yp().to_vec());
            if let Some(p) = self.projection.as_mut() {
                p.apply(&mut self.dae.borrow_mut(), o.stop, &mut y, &mut yp);
            }
            self.dae.borrow_mut().output_values(o.stop, &y, &yp, &mut vals);
            check_outputs(&self.dae.borrow(), o.stop, &vals)?;
            self.sink.row(o.stop, &vals).map_err(|e| (e.into(), None))?;
            self.summary.rows += 1;
            self.last_row_t = o.stop;
            self.summary.t_last_row = o.stop;
        }
        self.summary.t_end = t;
        self.summary.steps_scanned = scan.scanned;
        let last = ida.stats().map_err(|e| self.fail(&ida, e))?;
        Ok(add_stats(self.acc, last))
    }

    /// The surface nearest to zero at the solver's current point, if one is at zero to within
    /// 1e-9 (a denominator or a power's base at the edge of its domain, where the solver stalls).
    fn surface_at_zero(&self, t: f64, ida: &Ida) -> Option<String> {
        self.surface_at_zero_of(t, ida.y(), ida.yp())
    }

    fn surface_at_zero_of(&self, t: f64, y: &[f64], yp: &[f64]) -> Option<String> {
        let g = self.surfaces_at(t, y, yp);
        let (s, v) = g.iter().enumerate().min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
        if v.abs() > 1e-9 {
            return None;
        }
        let dae = self.dae.borrow();
        let si = &dae.surfaces[s];
        let c = &dae.comps[si.comp];
        Some(format!("{} `{}`: its {} is {v:e}", c.type_name, c.name, si.name))
    }

    /// A not-finite output with the surface at zero that explains it, if there is one (a
    /// division's denominator).
    fn with_zero_hint(
        &self,
        (e, st): (SolveError, Option<Stats>),
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> (SolveError, Option<Stats>) {
        match e {
            SolveError::NotFinite { t: te, output, value, .. } => {
                let hint = self.surface_at_zero_of(t, y, yp);
                (SolveError::NotFinite { t: te, output, value, hint }, st)
            }
            e => (e, st),
        }
    }

    /// After each step: steps collapsed against the time ([`STALL_STEPS`] in a row: the solver no
    /// longer advances, as when a quotient or a power leaves its domain and IDA keeps shrinking its
    /// step in front of it), or an unknown that left the range of numbers, ends the run.
    fn check_step(
        &mut self,
        ida: &Ida,
        t_before: f64,
        stalled: &mut u32,
    ) -> Result<(), (SolveError, Option<Stats>)> {
        let (tn, h) = ida.last_interval().map_err(|e| self.fail(ida, e))?;
        if tn <= t_before || h.abs() <= 64.0 * f64::EPSILON * tn.abs() {
            *stalled += 1;
        } else {
            *stalled = 0;
        }
        // Many steps without progress: 10^5 steps that together cover less than 1e-9 of the run.
        self.progress.1 += 1;
        if self.progress.1 >= PROGRESS_STEPS {
            if tn - self.progress.0 < 1e-9 * (self.opts.stop - self.opts.start) {
                *stalled = STALL_STEPS;
            }
            self.progress = (tn, 0);
        }
        if *stalled >= STALL_STEPS {
            let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
            let hint = match (self.surface_at_zero(tn, ida), self.hint(ida)) {
                (Some(a), Some(b)) => Some(format!("{a}; {b}")),
                (a, b) => a.or(b),
            };
            return Err((SolveError::Stalled { t: tn, h, hint }, stats));
        }
        if let Some((k, &v)) = ida.y().iter().enumerate().find(|(_, v)| !v.is_finite() || v.abs() > OVERFLOW)
        {
            let variable = self.dae.borrow().names[k].clone();
            let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
            return Err((SolveError::Overflow { t: tn, variable, value: v }, stats));
        }
        Ok(())
    }

    /// A surface crossed: let its component switch; log; watch for chattering.
    #[allow(clippy::too_many_arguments)]
    fn surface_event(
        &mut self,
        s: usize,
        d: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
        recent: &mut [Vec<f64>],
        ida: &Ida,
    ) -> Result<bool, (SolveError, Option<Stats>)> {
        let (comp, local, sname, limit) = {
            let dae = self.dae.borrow();
            let si = &dae.surfaces[s];
            (si.comp, si.local, si.name, si.limit)
        };
        if let Some(limit) = limit {
            if d == Direction::Falling {
                self.limit_crossed(s, limit, t, ida)?;
            }
            return Ok(false);
        }
        // A reversal within a few nanoseconds of the surface's last switch is round-off at the
        // restart point (|g| ~ 1e-7 of its scale after re-initialisation), not physics: ignore it.
        // The mode stays as switched; the next genuine crossing is found as usual.
        let flicker = 1e-9 * (self.opts.stop - self.opts.start).abs().max(1.0);
        if let Some(&(tl, dl)) = self.last_switch.get(&s) {
            if dl != d && t - tl < flicker {
                self.summary.flickers_ignored += 1;
                return Ok(false);
            }
        }
        let what = self.dae.borrow_mut().on_surface(comp, local, d, t, y, yp);
        let Some(what) = what else { return Ok(false) };
        self.last_switch.insert(s, (t, d));
        let component = self.dae.borrow().comps[comp].name.clone();
        let r = &mut recent[s];
        r.push(t);
        let w = self.opts.chatter_window;
        r.retain(|&x| t - x <= w);
        if r.len() > self.opts.chatter_count {
            let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
            return Err((
                SolveError::Chattering {
                    t,
                    component,
                    surface: sname.to_string(),
                    count: r.len(),
                    window: w,
                },
                stats,
            ));
        }
        self.log(Event { t, component, event: what.to_string(), direction: d.sign() })?;
        Ok(true)
    }

    /// Whether crossing surface `s` in direction `dir` would switch its component's modes (asked
    /// on a copy: the modes are restored).
    fn would_switch(&self, s: usize, dir: Direction, t: f64, y: &[f64], yp: &[f64]) -> bool {
        let mut dae = self.dae.borrow_mut();
        let (comp, local) = (dae.surfaces[s].comp, dae.surfaces[s].local);
        let saved = dae.modes.clone();
        let switched = dae.on_surface(comp, local, dir, t, y, yp).is_some();
        dae.modes = saved;
        switched
    }

    fn no_consistent_mode(&self, s: usize, t: f64, ida: &Ida) -> (SolveError, Option<Stats>) {
        let dae = self.dae.borrow();
        let si = &dae.surfaces[s];
        let c = &dae.comps[si.comp];
        let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
        (
            SolveError::NoConsistentMode {
                t,
                component: c.name.clone(),
                type_name: c.type_name,
                surface: si.name.to_string(),
            },
            stats,
        )
    }

    /// Limit surface `s` is below zero at `t`: an error, or for a pressure that the run allows
    /// to go negative, a warning the first time.
    fn limit_crossed(
        &mut self,
        s: usize,
        limit: kirchhoff_model::Limit,
        t: f64,
        ida: &Ida,
    ) -> Result<(), (SolveError, Option<Stats>)> {
        let (component, type_name, surface) = {
            let dae = self.dae.borrow();
            let si = &dae.surfaces[s];
            let c = &dae.comps[si.comp];
            (c.name.clone(), c.type_name, si.name.to_string())
        };
        if limit == kirchhoff_model::Limit::Pressure && self.opts.allow_negative_pressure {
            if !self.warned.contains(&s) {
                self.warned.push(s);
                self.summary.warnings.push(format!(
                    "{type_name} `{component}`: {surface} went negative at t = {t:.9} s (allowed by the run's settings)"
                ));
            }
            return Ok(());
        }
        let stats = ida.stats().ok().map(|st| add_stats(self.acc, st));
        Err((SolveError::Domain { t, component, type_name, surface }, stats))
    }

    fn log(&mut self, e: Event) -> Result<(), (SolveError, Option<Stats>)> {
        self.sink.event(&e).map_err(|er| (er.into(), None))?;
        self.summary.events.push(e);
        Ok(())
    }

    /// Surface values at `(t, y, yp)` in the current modes (taken before a switch, to compare with).
    fn surfaces_at(&self, t: f64, y: &[f64], yp: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.dae.borrow().surfaces.len()];
        self.dae.borrow_mut().surface_values(t, y, yp, &mut g);
        g
    }

    /// After a mode switch at `t`: re-initialise IDA from `(y, yp)`, recompute consistent algebraic
    /// variables and derivatives, and choose the modes again from the new values: every surface
    /// (but those that just fired, which sit at zero up to round-off) is offered to its component
    /// with the side it is on, and a component whose mode disagrees with that side switches
    /// ([`kirchhoff_model::Component::on_surface`]). Repeat while a switch changes the values
    /// (a jump through a kink, or across a whole band: a saturation hit by a step command).
    fn restart(
        &mut self,
        ida: &mut Ida,
        t: f64,
        y: &[f64],
        yp: &[f64],
        next: f64,
        just_fired: &[usize],
    ) -> Result<(), (SolveError, Option<Stats>)> {
        let nsurf = self.dae.borrow().surfaces.len();
        let mut g_after = vec![0.0; nsurf];
        let h = (next - t).min(self.opts.output_step.unwrap_or(f64::INFINITY)).max(1e-12 * t.abs().max(1.0));
        let mut skip: Vec<usize> = just_fired.to_vec();
        let (mut y, mut yp) = (y.to_vec(), yp.to_vec());
        for _ in 0..=nsurf.max(1) {
            let st = ida.stats().map_err(|e| self.fail(ida, e))?;
            self.acc = add_stats(self.acc, st);
            ida.reinit(t, &y, &yp).map_err(|e| self.fail(ida, e))?;
            self.consistent_init(ida, t + h, t)?;
            y.copy_from_slice(ida.y());
            yp.copy_from_slice(ida.yp());
            self.dae.borrow_mut().surface_values(t, &y, &yp, &mut g_after);
            let mut changed = Vec::new();
            for (s, &g) in g_after.iter().enumerate() {
                if skip.contains(&s) {
                    continue;
                }
                let dir = match g {
                    g if g > 0.0 => Direction::Rising,
                    g if g < 0.0 => Direction::Falling,
                    _ => continue,
                };
                let mut recent = vec![Vec::new(); nsurf];
                if self.surface_event(s, dir, t, &y, &yp, &mut recent, ida)? {
                    changed.push(s);
                }
            }
            if changed.is_empty() {
                return Ok(());
            }
            skip.extend(changed);
        }
        Ok(())
    }

    fn consistent_init(
        &mut self,
        ida: &mut Ida,
        tout1: f64,
        t: f64,
    ) -> Result<(), (SolveError, Option<Stats>)> {
        // IDACalcIC's line search can stall on round-off when the tolerances are tight and a jump
        // (a load step) is large; a plain Newton iteration from the same guess then converges.
        let first = ida.calc_ic(IcMode::YaYdp, tout1);
        let result = match first {
            Ok(()) => Ok(()),
            Err(e) => {
                let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
                let retried = ida
                    .set_line_search_off_ic(true)
                    .and_then(|()| ida.reinit(t, &y, &yp))
                    .and_then(|()| ida.calc_ic(IcMode::YaYdp, tout1));
                let _ = ida.set_line_search_off_ic(false);
                retried.map_err(|_| e)
            }
        };
        result.map_err(|e| {
            let hint = self.hint(ida);
            (
                SolveError::Ida {
                    t,
                    source: e,
                    hint: Some(
                        hint.unwrap_or_else(|| "no consistent initial conditions were found".to_string()),
                    ),
                },
                ida.stats().ok(),
            )
        })
    }

    fn fail(&self, ida: &Ida, e: sundials_wrapper::Error) -> (SolveError, Option<Stats>) {
        let stats = ida.stats().ok().map(|s| add_stats(self.acc, s));
        let t = stats.map_or(self.summary.t_end, |s| s.current_time);
        (SolveError::Ida { t, source: e, hint: self.hint(ida) }, stats)
    }

    /// Names the part of the model most likely at fault.
    fn hint(&self, ida: &Ida) -> Option<String> {
        let dae = self.dae.borrow();
        if let Some(row) = self.trouble.borrow().row {
            return Some(format!("the residual of {} was not finite", dae.describe_row(row)));
        }
        let n = dae.n;
        let (mut w, mut e) = (vec![0.0; n], vec![0.0; n]);
        if ida.err_weights(&mut w).is_ok() && ida.estimated_local_errors(&mut e).is_ok() {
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

    /// Writes the output rows due up to time `t` by interpolation, or from IDA's current solution
    /// where `t` is its time (`at_solution`; not so at an event located inside the last step).
    fn emit_upto(
        &mut self,
        ida: &Ida,
        t: f64,
        first: bool,
        at_solution: bool,
    ) -> Result<(), (SolveError, Option<Stats>)> {
        let mut dae = self.dae.borrow_mut();
        // Buffers kept across calls: this runs after every step.
        let (mut vals, mut y, mut yp) = std::mem::take(&mut self.out_buf);
        vals.resize(dae.outputs.len(), 0.0);
        y.resize(dae.n, 0.0);
        yp.resize(dae.n, 0.0);
        // The projection starts from the interpolated derivatives.
        let need_yp = dae.outputs_need_derivatives() || self.projection.is_some();
        let io = |e: std::io::Error| (SolveError::Io(e), None);
        match self.opts.output_step {
            None => {
                if at_solution {
                    y.copy_from_slice(ida.y());
                    yp.copy_from_slice(ida.yp());
                } else {
                    let bad = |e| (SolveError::Ida { t, source: e, hint: None }, None);
                    ida.dky(t, 0, &mut y).map_err(bad)?;
                    ida.dky(t, 1, &mut yp).map_err(bad)?;
                }
                if let Some(p) = self.projection.as_mut() {
                    p.apply(&mut dae, t, &mut y, &mut yp);
                }
                dae.output_values(t, &y, &yp, &mut vals);
                if first || t > self.summary.t_end {
                    if let Err(e) = check_outputs(&dae, t, &vals) {
                        drop(dae);
                        return Err(self.with_zero_hint(e, t, &y, &yp));
                    }
                    self.sink.row(t, &vals).map_err(io)?;
                    self.summary.rows += 1;
                    self.last_row_t = t;
                    self.summary.t_last_row = t;
                }
            }
            Some(h) => loop {
                let raw = self.opts.start + self.out_k as f64 * h;
                if raw > self.opts.stop + 1e-9 * h {
                    break;
                }
                // The last sample may fall a rounding error past the stop time: put it at the stop.
                let tk = raw.min(self.opts.stop);
                if tk > t + 1e-12 * t.abs().max(1.0) {
                    break;
                }
                if at_solution && (tk - t).abs() <= 1e-14 * t.abs().max(1.0) {
                    y.copy_from_slice(ida.y());
                    yp.copy_from_slice(ida.yp());
                } else {
                    let bad = |e| (SolveError::Ida { t: tk, source: e, hint: None }, None);
                    ida.dky(tk, 0, &mut y).map_err(bad)?;
                    if need_yp {
                        ida.dky(tk, 1, &mut yp).map_err(bad)?;
                    }
                }
                if let Some(p) = self.projection.as_mut() {
                    p.apply(&mut dae, tk, &mut y, &mut yp);
                }
                dae.output_values(tk, &y, &yp, &mut vals);
                if let Err(e) = check_outputs(&dae, tk, &vals) {
                    drop(dae);
                    return Err(self.with_zero_hint(e, tk, &y, &yp));
                }
                self.sink.row(tk, &vals).map_err(io)?;
                self.summary.rows += 1;
                self.last_row_t = tk;
                self.summary.t_last_row = tk;
                self.out_k += 1;
            },
        }
        self.out_buf = (vals, y, yp);
        self.summary.t_end = t;
        Ok(())
    }
}

/// Every output value must be finite: a row with NaN or inf ends the run before it is written.
fn check_outputs(dae: &Dae, t: f64, vals: &[f64]) -> Result<(), (SolveError, Option<Stats>)> {
    let Some(k) = vals.iter().position(|v| !v.is_finite()) else { return Ok(()) };
    Err((SolveError::NotFinite { t, output: dae.outputs[k].name.clone(), value: vals[k], hint: None }, None))
}

/// Consecutive steps within 64 ulps of the time that mean the solver no longer advances. After a
/// restart IDA may begin with a few such steps and doubles them; a hundred in a row is no longer
/// a start but a collapse.
const STALL_STEPS: u32 = 100;

/// Steps after which the run must have covered more than 1e-9 of its length.
const PROGRESS_STEPS: u64 = 100_000;

/// Magnitude beyond which an unknown has left the range of numbers a physical model can mean
/// (products of two such values overflow `f64`).
const OVERFLOW: f64 = 1e150;

/// Counters of two IDA runs added; step information from the later one.
fn add_stats(a: Stats, b: Stats) -> Stats {
    Stats {
        steps: a.steps + b.steps,
        residual_evals: a.residual_evals + b.residual_evals,
        jacobian_evals: a.jacobian_evals + b.jacobian_evals,
        residual_evals_for_fd_jacobian: a.residual_evals_for_fd_jacobian + b.residual_evals_for_fd_jacobian,
        linear_setups: a.linear_setups + b.linear_setups,
        nonlinear_iters: a.nonlinear_iters + b.nonlinear_iters,
        nonlinear_conv_fails: a.nonlinear_conv_fails + b.nonlinear_conv_fails,
        error_test_fails: a.error_test_fails + b.error_test_fails,
        root_evals: a.root_evals + b.root_evals,
        step_solve_fails: a.step_solve_fails + b.step_solve_fails,
        ..b
    }
}

/// Whether a surface at `a` has crossed zero when it is at `g`: a sign change. A surface that
/// only reaches zero has not crossed yet: if it goes on, it leaves zero on the other side at the
/// start of the next interval ([`left_zero`]); if it turns back (a signal touching a limit at a
/// breakpoint), nothing switches.
fn crossed(a: f64, g: f64) -> bool {
    (a < 0.0 && g > 0.0) || (a > 0.0 && g < 0.0)
}

/// Whether a surface that was exactly zero at `a` has left zero by `g`: it moves into the
/// region on that side, and a mode chosen on the boundary (a ramp starting at a dead zone's
/// edge, `max(ramp, 0)` from 0) must follow it from the boundary on.
fn left_zero(a: f64, g: f64) -> bool {
    a == 0.0 && g != 0.0
}

/// Looks for surface crossings inside the last step, on IDA's interpolating polynomial.
///
/// Signs compared at the ends of a step miss a surface that crosses zero and comes back within
/// it. When the screen ([`Scan::screen`]) suspects one, the interval `[t_lo, t_hi]` is sampled at
/// [`Scan::SAMPLES`] points; a surface with a sign change between samples — or with an interior
/// extremum that a golden-section search on the interpolant pushes across zero — crossed inside
/// the step. The first such crossing is located by bisection on the interpolant.
struct Scan {
    /// The last step ends since the last restart, oldest first (at most [`Scan::HISTORY`]), and
    /// the surfaces there.
    hist_t: Vec<f64>,
    hist_g: Vec<Vec<f64>>,
    /// Each surface's rate at the last step end (from the polynomial through the history).
    rate: Vec<f64>,
    /// Steps that the screen sent to the full scan, and steps screened.
    pub scanned: usize,
    pub screened: usize,
    y: Vec<f64>,
    yp: Vec<f64>,
    g: Vec<Vec<f64>>,
    ts: Vec<f64>,
    gtmp: Vec<f64>,
}

impl Scan {
    const SAMPLES: usize = 8;
    const HISTORY: usize = 4;

    fn new(n: usize, nsurf: usize) -> Self {
        Scan {
            hist_t: Vec::with_capacity(Self::HISTORY),
            hist_g: Vec::with_capacity(Self::HISTORY),
            rate: vec![0.0; nsurf],
            scanned: 0,
            screened: 0,
            y: vec![0.0; n],
            yp: vec![0.0; n],
            g: vec![vec![0.0; nsurf]; Self::SAMPLES + 1],
            ts: vec![0.0; Self::SAMPLES + 1],
            gtmp: vec![0.0; nsurf],
        }
    }

    /// Forgets the past step ends (after a restart).
    fn reset(&mut self) {
        self.hist_t.clear();
        self.hist_g.clear();
    }

    /// Starts the history at a restart point.
    fn seed(&mut self, t: f64, g: &[f64]) {
        self.reset();
        self.hist_t.push(t);
        self.hist_g.push(g.to_vec());
    }

    /// The first crossing in `(t_lo, t_hi]` of the surfaces `crossing`, whose signs at the ends
    /// (`g_lo`, `g_hi`) differ: bisection on IDA's interpolant to a few ulps of `t`, for the
    /// earliest time by which any of them has crossed. Returns that time and every surface that
    /// has crossed by then, with its direction; the state there is in `self.y`, `self.yp`.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        ida: &Ida,
        dae: &mut Dae,
        t_lo: f64,
        t_hi: f64,
        g_lo: &[f64],
        g_hi: &[f64],
        crossing: &[usize],
    ) -> Result<(f64, Vec<(usize, Direction)>), sundials_wrapper::Error> {
        let (mut a, mut b) = (t_lo, t_hi);
        let mut at_b_from_end = true;
        for _ in 0..80 {
            if b - a <= 4.0 * f64::EPSILON * b.abs().max(1e-300) {
                break;
            }
            let c = 0.5 * (a + b);
            self.eval(ida, dae, c)?;
            if crossing.iter().any(|&s| crossed(g_lo[s], self.gtmp[s])) {
                b = c;
                at_b_from_end = false;
            } else {
                a = c;
            }
        }
        // The state (and the surfaces) at `b`.
        if at_b_from_end {
            self.gtmp.copy_from_slice(g_hi);
        } else {
            self.eval(ida, dae, b)?;
        }
        ida.dky(b, 0, &mut self.y)?;
        ida.dky(b, 1, &mut self.yp)?;
        let mut fired: Vec<(usize, Direction)> = crossing
            .iter()
            .filter(|&&s| crossed(g_lo[s], self.gtmp[s]))
            .map(|&s| (s, if g_lo[s] < 0.0 { Direction::Rising } else { Direction::Falling }))
            .collect();
        if fired.is_empty() {
            // Round-off between the interpolant and the step's own solution at `t_hi`.
            fired = crossing
                .iter()
                .map(|&s| (s, if g_lo[s] < 0.0 { Direction::Rising } else { Direction::Falling }))
                .collect();
        }
        Ok((b, fired))
    }

    /// Cheap screen of the step `[t_lo, t_hi]` whose end has the surfaces `g_end`. Each surface
    /// with the same sign at both ends gets the polynomial through its values at the last three or
    /// four step ends (computed for the sign test anyway: no extra evaluation). Only when that
    /// curve, as a cubic Hermite over the step, turns towards zero by at least half of the nearer
    /// end's distance is the step scanned on IDA's interpolant ([`Scan::find`]). The first two
    /// steps after a restart, which have no such history, are always scanned.
    fn screen(
        &mut self,
        ida: &Ida,
        dae: &mut Dae,
        t_lo: f64,
        t_hi: f64,
        g_end: &[f64],
    ) -> Result<Option<(f64, usize, Direction)>, sundials_wrapper::Error> {
        let h = t_hi - t_lo;
        // The previous step's end is this step's start (up to the rounding of tn − h).
        let continues = self.hist_t.last().is_some_and(|&t0| (t0 - t_lo).abs() <= 1e-9 * h);
        if !continues {
            self.reset();
        }
        let mut g = if self.hist_g.len() == Self::HISTORY {
            self.hist_t.remove(0);
            self.hist_g.remove(0)
        } else {
            vec![0.0; self.gtmp.len()]
        };
        g.copy_from_slice(g_end);
        self.hist_t.push(t_hi);
        self.hist_g.push(g);
        self.screened += 1;
        let k = self.hist_t.len();
        let suspicious = k < 3 || {
            let ts = &self.hist_t;
            // The rate at node `j` of the polynomial through all `k` nodes (Lagrange form):
            // ṗ(t_j) = Σ_i g_i·L_i'(t_j), with weights computed once for all surfaces.
            let weights = |j: usize| {
                let mut w = [0.0f64; Self::HISTORY];
                for (i, wi) in w.iter_mut().enumerate().take(k) {
                    *wi = if i == j {
                        (0..k).filter(|&m| m != j).map(|m| 1.0 / (ts[j] - ts[m])).sum::<f64>()
                    } else {
                        let mut c = 1.0 / (ts[i] - ts[j]);
                        for m in (0..k).filter(|&m| m != i && m != j) {
                            c *= (ts[j] - ts[m]) / (ts[i] - ts[m]);
                        }
                        c
                    };
                }
                w
            };
            let rate_at = |w: &[f64; Self::HISTORY], s: usize| -> f64 {
                w.iter().zip(&self.hist_g).map(|(wi, g)| wi * g[s]).sum()
            };
            // The start's rate is the one computed when it was the end of the previous step
            // (from the nodes up to it); right after the history has grown to three, from those.
            let w_end = weights(k - 1);
            if k == 3 {
                let w_start = weights(k - 2);
                for s in 0..self.rate.len() {
                    self.rate[s] = rate_at(&w_start, s);
                }
            }
            let (g0, g1) = (&self.hist_g[k - 2], &self.hist_g[k - 1]);
            let mut any = false;
            for s in 0..g1.len() {
                let (a, b) = (g0[s], g1[s]);
                let r1 = rate_at(&w_end, s);
                let r0 = std::mem::replace(&mut self.rate[s], r1);
                if any || a == 0.0 || b == 0.0 || (a > 0.0) != (b > 0.0) {
                    continue; // IDA itself reports sign changes at the step ends.
                }
                let side = a.signum();
                let (da, db) = (r0 * h * side, r1 * h * side);
                let (a, b) = (a * side, b * side);
                // The Hermite basis functions of the slopes stay within ±4/27 on [0, 1], so the
                // curve cannot come nearer to zero than min(a, b) − 4/27·(|da| + |db|).
                if 4.0 / 27.0 * (da.abs() + db.abs()) < 0.5 * a.min(b) {
                    continue;
                }
                // Hermite cubic p(u) on [0, 1]; its minimum over the interior extrema.
                let c3 = 2.0 * a - 2.0 * b + da + db;
                let c2 = -3.0 * a + 3.0 * b - 2.0 * da - db;
                let p = |u: f64| ((c3 * u + c2) * u + da) * u + a;
                let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, da);
                let mut lowest = a.min(b);
                let mut consider = |u: f64| {
                    if u > 0.0 && u < 1.0 {
                        lowest = lowest.min(p(u));
                    }
                };
                if qa.abs() < 1e-300 {
                    if qb != 0.0 {
                        consider(-qc / qb);
                    }
                } else {
                    let disc = qb * qb - 4.0 * qa * qc;
                    if disc >= 0.0 {
                        let r = disc.sqrt();
                        consider((-qb + r) / (2.0 * qa));
                        consider((-qb - r) / (2.0 * qa));
                    }
                }
                any = lowest <= 0.5 * a.min(b);
            }
            any
        };
        if !suspicious {
            return Ok(None);
        }
        self.scanned += 1;
        self.find(ida, dae, t_lo, t_hi)
    }

    /// Surfaces at time `t` on the interpolant, into `self.gtmp` (state into `self.y`, `self.yp`).
    fn eval(&mut self, ida: &Ida, dae: &mut Dae, t: f64) -> Result<(), sundials_wrapper::Error> {
        // Surfaces may read derivatives (through substituted unknowns such as a capacitor's
        // current C·v̇): interpolate both.
        ida.dky(t, 0, &mut self.y)?;
        ida.dky(t, 1, &mut self.yp)?;
        dae.surface_values(t, &self.y, &self.yp, &mut self.gtmp);
        Ok(())
    }

    fn g_at(&mut self, ida: &Ida, dae: &mut Dae, t: f64, s: usize) -> Result<f64, sundials_wrapper::Error> {
        self.eval(ida, dae, t)?;
        Ok(self.gtmp[s])
    }

    /// The first crossing strictly inside `(t_lo, t_hi)` of a surface whose signs at both ends
    /// agree: `(t, surface, direction)`, with `self.y`, `self.yp` the state there.
    fn find(
        &mut self,
        ida: &Ida,
        dae: &mut Dae,
        t_lo: f64,
        t_hi: f64,
    ) -> Result<Option<(f64, usize, Direction)>, sundials_wrapper::Error> {
        let m = Self::SAMPLES;
        if t_hi <= t_lo {
            return Ok(None);
        }
        for k in 0..=m {
            let t = t_lo + (t_hi - t_lo) * k as f64 / m as f64;
            self.ts[k] = t;
            self.eval(ida, dae, t)?;
            self.g[k].copy_from_slice(&self.gtmp);
        }
        let nsurf = self.gtmp.len();
        let mut best: Option<(f64, f64, usize)> = None; // (a, b, surface): sign change in [a, b]
        for s in 0..nsurf {
            let g0 = self.g[0][s];
            let gm = self.g[m][s];
            if g0 == 0.0 || (g0 > 0.0) != (gm > 0.0) || gm == 0.0 {
                continue; // IDA reports (or just reported) this one.
            }
            let side = g0.signum();
            // Sign change between samples.
            let mut bracket =
                (1..=m).find(|&k| self.g[k][s] * side <= 0.0).map(|k| (self.ts[k - 1], self.ts[k]));
            if bracket.is_none() {
                // The sample closest to zero, if interior, may hide a crossing: refine the extremum.
                // The sample closest to zero may sit next to a hidden crossing: refine the extremum
                // between its neighbours (clipped to the step) by golden-section search.
                let k = (0..=m).min_by(|&a, &b| (self.g[a][s] * side).total_cmp(&(self.g[b][s] * side)));
                // Only worth it when that sample is within about one sample-to-sample change of zero:
                // a smooth surface cannot overshoot its samples by more within one step.
                let near = k.is_some_and(|k| {
                    let gk = self.g[k][s] * side;
                    let dl = if k > 0 { (self.g[k - 1][s] - self.g[k][s]).abs() } else { 0.0 };
                    let dr = if k < m { (self.g[k + 1][s] - self.g[k][s]).abs() } else { 0.0 };
                    gk <= 2.0 * dl.max(dr)
                });
                if let (Some(k), true) = (k, near) {
                    {
                        let (mut a, mut b) = (self.ts[k.saturating_sub(1)], self.ts[(k + 1).min(m)]);
                        let phi = 0.5 * (5f64.sqrt() - 1.0);
                        let mut c = b - phi * (b - a);
                        let mut d = a + phi * (b - a);
                        let mut fc = self.g_at(ida, dae, c, s)? * side;
                        let mut fd = self.g_at(ida, dae, d, s)? * side;
                        for _ in 0..40 {
                            if fc.min(fd) <= 0.0 || (b - a) <= 1e-13 * t_hi.abs().max(1.0) {
                                break;
                            }
                            if fc < fd {
                                b = d;
                                d = c;
                                fd = fc;
                                c = b - phi * (b - a);
                                fc = self.g_at(ida, dae, c, s)? * side;
                            } else {
                                a = c;
                                c = d;
                                fc = fd;
                                d = a + phi * (b - a);
                                fd = self.g_at(ida, dae, d, s)? * side;
                            }
                        }
                        let from = self.ts[k.saturating_sub(1)];
                        if fc <= 0.0 {
                            bracket = Some((from, c));
                        } else if fd <= 0.0 {
                            bracket = Some((from, d));
                        }
                    }
                }
            }
            if let Some((a, b)) = bracket {
                if best.is_none_or(|(ba, _, _)| a < ba) {
                    best = Some((a, b, s));
                }
            }
        }
        let Some((mut a, mut b, s)) = best else { return Ok(None) };
        let side = self.g[0][s].signum();
        // Bisection to the first crossing; keep `a` on the original side.
        for _ in 0..60 {
            if b - a <= 4.0 * f64::EPSILON * b.abs().max(1e-300) {
                break;
            }
            let c = 0.5 * (a + b);
            if self.g_at(ida, dae, c, s)? * side > 0.0 {
                a = c;
            } else {
                b = c;
            }
        }
        self.eval(ida, dae, b)?;
        ida.dky(b, 1, &mut self.yp)?;
        let dir = if side < 0.0 { Direction::Rising } else { Direction::Falling };
        Ok(Some((b, s, dir)))
    }
}
