//! Solves a compiled [`Dae`] with SUNDIALS IDA: consistent initial conditions, integration with
//! event location (sign changes at step ends and crossings inside a step, bisected on IDA's
//! interpolant), exact time events, mode switches with re-initialisation, chattering detection,
//! and output sampled by interpolation and streamed to a [`Sink`] while the run goes.
//!
//! | module | what it holds |
//! |---|---|
//! | `options` | [`Options`]: the model's [`Settings`] with the run's guards; the choice of [`LinearSolver`] |
//! | `sink`, `summary` | where the results go ([`Sink`], [`Memory`]) and what the run did ([`Summary`], [`Event`]) |
//! | `error` | why a run stopped early ([`SolveError`], [`Failure`]) and the hints naming the model's part |
//! | `ida` | the integrator, which owns the model its callbacks evaluate |
//! | `run` | the run loop, one step at a time |
//! | `scan` | event location: crossings at and inside a step, one bisection on IDA's interpolant |
//! | `events` | a crossing offered to its component, limits, chattering, time events |
//! | `restart` | consistent initialisation at the start and after every switch |
//! | `session` | [`Session`]: the run loop advanced on request (an FMU's co-simulation) |
//! | `activity` | each component's ∫\|P\| dt, Amesim's activity index |
//! | `profile` | `simulate --profile`: time by part, step-limiting unknowns, event costs, component costs |
//! | `output`, `project` | the rows: sampling, projection onto the equations, the last row at the stop |
//! | `sensitivity` | [`simulate_sensitivities`]: the outputs' derivatives with respect to parameters (IDAS) |
#![warn(missing_docs)]
// The error of the run loop carries IDA's message and the statistics up to the failure; it is
// returned once per run, so its size is irrelevant and boxing it would only add noise.
#![allow(clippy::result_large_err)]

use std::time::Instant;

use kirchhoff_compiler::Dae;

mod activity;
mod error;
mod events;
mod ida;
mod options;
mod output;
mod profile;
mod project;
mod restart;
mod run;
mod scan;
mod sensitivity;
mod session;
mod sink;
mod summary;

pub use error::{Failure, SolveError};
pub use options::{ErrorControl, LinearSolver, Options, Settings, KLU_THRESHOLD};
pub use profile::{ComponentCost, EventCost, Limiter, Profile, SAMPLE_EVERY};
pub use sensitivity::{simulate_sensitivities, Parameter, Sensitivities};
pub use session::Session;
pub use sink::{Memory, Sink};
pub use summary::{Activity, Event, FinalState, Summary};

/// Makes `(y, yp)` at `t` consistent with `dae`'s equations in its current modes, as the rows are
/// made before they are written: the states stay, the algebraic unknowns and the states'
/// derivatives are solved from `F(t, y, ẏ) = 0` by Newton's method with the exact Jacobian, to
/// rounding. IDA's own point satisfies the equations only to its Newton tolerance. A point where
/// the iteration breaks down (a singular matrix, a value that is not finite) is left as it came in.
/// Returns whether the point is consistent to rounding.
pub fn make_consistent(dae: &mut Dae, t: f64, y: &mut [f64], yp: &mut [f64]) -> bool {
    project::Projection::new(dae).apply(dae, t, y, yp)
}

/// [`make_consistent`] kept for repeated use on one model (an FMU's derivatives at every call):
/// the pattern and the symbolic factorisation are made once.
pub struct Consistency(project::Projection);

impl Consistency {
    /// The scratch for `dae`.
    pub fn new(dae: &Dae) -> Self {
        Consistency(project::Projection::new(dae))
    }

    /// As [`make_consistent`]: the states stay, the algebraic unknowns and the states'
    /// derivatives are solved from `F(t, y, ẏ) = 0`. Returns whether the point is consistent to
    /// rounding; the iteration goes on from where a previous call left it.
    pub fn apply(&mut self, dae: &mut Dae, t: f64, y: &mut [f64], yp: &mut [f64]) -> bool {
        self.0.apply(dae, t, y, yp)
    }
}

/// Simulates `dae` with `opts`, streaming to `sink`.
pub fn simulate(dae: Dae, opts: &Options, sink: &mut dyn Sink) -> Result<Summary, Box<Failure>> {
    let wall0 = Instant::now();
    let ls = opts.linear_solver_for(dae.n);
    if let Err(message) = options::check_sample_times(opts) {
        let summary = run::new_summary(dae.n, ls, opts.settings.start);
        return Err(Box::new(Failure { error: SolveError::Invalid(message), summary }));
    }
    let (result, mut summary) = run::solve(dae, ls, opts.clone(), Box::new(&mut *sink));
    // A sink that writes at the end (a MAT file) fails here: that fails a run that had succeeded;
    // a run that had already failed keeps its first error.
    let finished = sink.finish();
    let result = match (result, finished) {
        (Ok(stats), Err(e)) => Err((SolveError::Io(e), Some(stats))),
        (r, _) => r,
    };
    summary.wall = wall0.elapsed();
    summary.profile = summary.profile.take().map(|p| p.with_total(summary.wall));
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
