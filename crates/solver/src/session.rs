//! A run that advances on request: the co-simulation of an FMU, or any caller that steps the
//! model, sets its inputs between steps and reads its outputs.
//!
//! It is [`crate::simulate`]'s run loop, stopped at the times the caller asks for instead of
//! running to the stop time: the same consistent initialisation, event location, restarts and
//! time events.
//!
//! Without inputs IDA steps past a communication point as `simulate` steps past its output
//! times, and the values there come from its interpolant, made consistent and turned into
//! outputs as `simulate`'s rows are: the steps are `simulate`'s, and so are the values. A switch
//! located beyond the point restarts IDA there, and the solution between the point and the
//! switch would be gone for the next point; so while the run goes, the values at the next points
//! expected (the last spacing repeated: a master with a fixed step) are taken from the
//! interpolant before any restart. A point no one expected that falls in such a stretch is
//! interpolated (cubic Hermite) between the states at the step ends and switches around it.
//!
//! With inputs IDA stops at every communication point, where an input that changed is a time
//! event: the run restarts there with the new value (and a switch beyond the point must not have
//! changed the modes already).

use kirchhoff_compiler::Dae;
use sundials_wrapper::Stats;

use crate::error::Fail;
use crate::output::RowBuffers;
use crate::run::{new_summary, Run};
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
    /// Whether IDA stops at every communication point (the model has inputs).
    stop_at_points: bool,
    /// The time the caller has reached, and the values there.
    t: f64,
    here: RowBuffers,
    /// Why the session failed, once it has: it does not go on.
    failed: Option<String>,
}

impl Session {
    /// Starts a session of `dae` at the options' start time: consistent initial values and modes.
    /// `stop_at_points`: IDA stops at every time [`Session::advance`] is asked for, so that an
    /// input may change there ([`Session::input_changed`]).
    pub fn start(dae: Dae, opts: Options, stop_at_points: bool) -> Result<Session, Box<Failure>> {
        let ls = opts.linear_solver_for(dae.n);
        // The output step stays in the options although no rows are written: IDA's first step
        // after each (re-)initialisation is aimed at it, as in `simulate`.
        let summary = new_summary(dae.n, ls, opts.settings.start);
        let run = Run::new(dae, ls, opts, Box::new(NoRows), summary)
            .map_err(|((error, _), summary)| Box::new(Failure { error, summary }))?;
        let t = run.t;
        let mut s = Session { run, stop_at_points, t, here: RowBuffers::default(), failed: None };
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
        self.run.stats_so_far().unwrap_or(self.run.acc)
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
        let h = t_to - self.t;
        let taken = self.take_captured(t_to);
        if !taken {
            if self.run.t < t_to {
                // Expect the next points at the same spacing.
                let capture = self.run.capture.get_or_insert_with(Default::default);
                capture.rows.clear();
                capture.next = t_to;
                capture.h = h;
                let r = self.run.advance_to(t_to, self.stop_at_points);
                self.check(r)?;
            }
            if !self.take_captured(t_to) {
                self.values_at(t_to);
            }
        }
        self.t = t_to;
        // The knots before the time reached are no longer needed but the last one.
        if let Some(c) = self.run.capture.as_mut() {
            let keep = c.knots.partition_point(|k| k.0 <= t_to).saturating_sub(1);
            c.knots.drain(..keep);
        }
        Ok(())
    }

    /// The values at `t_to` taken while the run passed it, if they were.
    fn take_captured(&mut self, t_to: f64) -> bool {
        let Some(c) = self.run.capture.as_mut() else { return false };
        let close = |t: f64| (t - t_to).abs() <= 1e-12 * t_to.abs().max(1.0);
        let Some(k) = c.rows.iter().position(|r| close(r.0)) else { return false };
        let (_, row) = c.rows.swap_remove(k);
        c.rows.retain(|r| r.0 > t_to);
        self.here = row;
        true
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
        // The input's change is not measured against the residual before it: IDACalcIC.
        self.run.r_before = None;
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
        self.values_at(self.t);
    }

    /// The values at `t`, which the run has reached or passed: IDA's own where it stands there,
    /// its interpolant where `t` lies in its last step (no restart since), else cubic Hermite
    /// interpolation between the emitted points around `t`; then made consistent and the
    /// outputs computed.
    fn values_at(&mut self, t: f64) {
        let mut row = std::mem::take(&mut self.here);
        let n = self.run.ida.n();
        row.vals.resize(self.dae().outputs.len(), 0.0);
        row.y.resize(n, 0.0);
        row.yp.resize(n, 0.0);
        let (tn, h) = self.run.ida.last_interval().unwrap_or((self.run.t, 0.0));
        let last_restart = self.run.last_restart;
        if self.run.t == t || (t - self.run.t).abs() <= 8.0 * f64::EPSILON * t.abs() {
            row.y.copy_from_slice(self.run.ida.y());
            row.yp.copy_from_slice(self.run.ida.yp());
        } else if t >= tn - h && t >= last_restart && t <= tn && self.run.t == tn {
            let ok =
                self.run.ida.dky(t, 0, &mut row.y).is_ok() && self.run.ida.dky(t, 1, &mut row.yp).is_ok();
            if !ok {
                self.hermite(t, &mut row);
            }
        } else {
            self.hermite(t, &mut row);
        }
        self.run.outputs_at(t, &mut row);
        self.here = row;
    }

    /// Cubic Hermite interpolation at `t` between the emitted points around it.
    fn hermite(&self, t: f64, row: &mut RowBuffers) {
        let Some(c) = self.run.capture.as_ref() else { return };
        let k = c.knots.partition_point(|k| k.0 < t).clamp(1, c.knots.len().max(1));
        let (Some(a), Some(b)) = (c.knots.get(k - 1), c.knots.get(k).or(c.knots.get(k - 1))) else { return };
        let h = b.0 - a.0;
        if h <= 0.0 {
            row.y.copy_from_slice(&a.1);
            row.yp.copy_from_slice(&a.2);
            return;
        }
        let s = ((t - a.0) / h).clamp(0.0, 1.0);
        let (h00, h10, h01, h11) = (
            2.0 * s.powi(3) - 3.0 * s * s + 1.0,
            s.powi(3) - 2.0 * s * s + s,
            -2.0 * s.powi(3) + 3.0 * s * s,
            s.powi(3) - s * s,
        );
        let (d00, d10, d01, d11) = (
            6.0 * s * s - 6.0 * s,
            3.0 * s * s - 4.0 * s + 1.0,
            -6.0 * s * s + 6.0 * s,
            3.0 * s * s - 2.0 * s,
        );
        for i in 0..row.y.len() {
            row.y[i] = h00 * a.1[i] + h10 * h * a.2[i] + h01 * b.1[i] + h11 * h * b.2[i];
            row.yp[i] = (d00 * a.1[i] + d01 * b.1[i]) / h + d10 * a.2[i] + d11 * b.2[i];
        }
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
