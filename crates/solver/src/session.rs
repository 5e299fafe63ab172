//! A run that advances on request: the co-simulation of an FMU, or any caller that steps the
//! model, sets its inputs between steps and reads its outputs.
//!
//! It is [`crate::simulate`]'s run loop, stopped at the times the caller asks for instead of
//! running to the stop time: the same consistent initialisation, event location, restarts and
//! time events. IDA stops at every communication point (its stop time; its step history goes
//! on), where the values are IDA's own, made consistent and turned into outputs as `simulate`'s
//! rows are. An input that changed there is a time event: the run restarts with the new value.
//!
//! Letting IDA step past a communication point, as `simulate` steps past its output times, would
//! give `simulate`'s steps exactly; but a switch located beyond the point restarts IDA there, and
//! the solution between the point and the switch, which the next communication point may need,
//! is then gone. The stops cost few steps where IDA's own steps are shorter than the
//! communication step (the EHA: about four steps per millisecond), and the results agree with
//! `simulate`'s to the solution's own error.

use kirchhoff_compiler::Dae;
use sundials_wrapper::Stats;

use crate::error::Fail;
use crate::output::RowBuffers;
use crate::run::{new_summary, Run};
use crate::summary::add_stats;
use crate::{Event, Failure, Options, Sink, SolveError, Summary};

/// Takes no rows: a session's outputs are read on request.
struct NoRows;

impl Sink for NoRows {
    fn header(&mut self, _: &[String], _: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _: f64, _: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
    fn wants_rows(&self) -> bool {
        false
    }
}

/// A run that advances on request (see the module documentation).
pub struct Session {
    run: Run<'static>,
    /// The time the caller has reached, and the values there.
    t: f64,
    here: RowBuffers,
    /// Why the session failed, once it has: it does not go on.
    failed: Option<String>,
}

impl Session {
    /// Starts a session of `dae` at the options' start time: consistent initial values and modes.
    pub fn start(dae: Dae, opts: Options) -> Result<Session, Box<Failure>> {
        let ls = opts.linear_solver_for(dae.n);
        // The output step stays in the options although no rows are written: IDA's first step
        // after each (re-)initialisation is aimed at it, as in `simulate`.
        let summary = new_summary(dae.n, ls, opts.settings.start);
        let run = Run::new(dae, ls, opts, Box::new(NoRows), summary)
            .map_err(|((error, _), summary)| Box::new(Failure { error, summary }))?;
        let t = run.t;
        let mut s = Session { run, t, here: RowBuffers::default(), failed: None };
        let r = s.run.initialise();
        s.check(r)?;
        s.values_here();
        Ok(s)
    }

    /// The time reached.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The model, to set inputs ([`Dae::set_input`]) or read its description.
    pub fn dae_mut(&mut self) -> &mut Dae {
        &mut self.run.ida.problem_mut().dae
    }

    /// The model.
    pub fn dae(&self) -> &Dae {
        &self.run.ida.problem().dae
    }

    /// IDA's unknowns and their derivatives at the time reached (consistent with the equations).
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.here.y, &self.here.yp)
    }

    /// The outputs at the time reached.
    pub fn outputs(&self) -> &[f64] {
        &self.here.vals
    }

    /// The events so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.run.summary.events
    }

    /// IDA's counters so far, over every restart.
    pub fn stats(&self) -> Stats {
        self.run.ida.stats().map(|s| add_stats(self.run.acc, s)).unwrap_or(self.run.acc)
    }

    /// What the run did so far.
    pub fn summary(&self) -> &Summary {
        &self.run.summary
    }

    /// Integrates to `t_to` (after the time reached), with every event on the way.
    pub fn advance(&mut self, t_to: f64) -> Result<(), Box<Failure>> {
        if let Some(why) = &self.failed {
            return Err(self.failure(SolveError::Io(std::io::Error::other(why.clone()))));
        }
        if t_to <= self.t {
            return Ok(());
        }
        let settings = &mut self.run.opts.settings;
        if t_to > settings.stop {
            settings.stop = t_to;
        }
        let r = self.run.advance_to(t_to, true);
        self.check(r)?;
        self.t = t_to;
        self.values_here();
        Ok(())
    }

    /// An input changed at the time reached: the run restarts there, as at a time event.
    pub fn input_changed(&mut self) -> Result<(), Box<Failure>> {
        if let Some(why) = &self.failed {
            return Err(self.failure(SolveError::Io(std::io::Error::other(why.clone()))));
        }
        let t = self.t;
        let (y, yp) = (self.here.y.clone(), self.here.yp.clone());
        let next = self.run.next_target();
        self.run.last_switch.clear();
        let r = self.run.restart(t, &y, &yp, next, &[]);
        self.check(r)?;
        self.run.t = t;
        self.run.t_last = t;
        self.run.restarted_at(t);
        self.run.verify = (t, Vec::new());
        self.values_here();
        Ok(())
    }

    /// The values at the time reached: IDA's own, made consistent and the outputs computed as
    /// `simulate` does for its rows.
    fn values_here(&mut self) {
        let t = self.t;
        let mut row = std::mem::take(&mut self.here);
        let n = self.run.ida.n();
        row.vals.resize(self.dae().outputs.len(), 0.0);
        row.y.resize(n, 0.0);
        row.yp.resize(n, 0.0);
        // IDA stands at `t` (its stop time), or at the restart there.
        row.y.copy_from_slice(self.run.ida.y());
        row.yp.copy_from_slice(self.run.ida.yp());
        self.run.outputs_at(t, &mut row);
        self.here = row;
    }

    /// A step's result: a failure ends the session (its summary goes with the error).
    fn check(&mut self, r: Result<(), Fail>) -> Result<(), Box<Failure>> {
        match r {
            Ok(()) => Ok(()),
            Err((error, stats)) => {
                if let Some(s) = stats {
                    self.run.summary.stats = s;
                }
                self.failed = Some(error.to_string());
                Err(self.failure(error))
            }
        }
    }

    fn failure(&self, error: SolveError) -> Box<Failure> {
        Box::new(Failure { error, summary: self.run.summary.clone() })
    }
}
