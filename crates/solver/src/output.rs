//! Output rows: sampled by interpolation up to each step's end ([`Run::emit_upto`]), projected
//! onto the equations where they need it ([`crate::project`]), checked to be finite, and the last
//! row at the stop time.

use kirchhoff_compiler::Dae;
use kirchhoff_compiler::System;

use crate::error::Fail;
use crate::run::Run;
use crate::SolveError;

/// What a session keeps while the run goes ([`crate::session`]): the values at the expected
/// communication points (`next`, `next + h`, … as IDA passes them, from its interpolant before
/// any restart), and the state at every point the rows were emitted up to (step ends, located
/// switches) for a communication point no one expected.
#[derive(Default)]
pub(crate) struct Capture {
    /// The next expected communication point and their spacing.
    pub(crate) next: f64,
    pub(crate) h: f64,
    /// Values at the expected points.
    pub(crate) rows: Vec<(f64, RowBuffers)>,
    /// `(t, y, ẏ)` at each emitted point, in time order.
    pub(crate) knots: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

/// Buffers for one row, kept across calls: rows are written after every step.
#[derive(Default, Clone)]
pub(crate) struct RowBuffers {
    pub(crate) vals: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) yp: Vec<f64>,
}

/// Every output value must be finite: a row with NaN or inf ends the run before it is written.
fn check_outputs(dae: &Dae, t: f64, vals: &[f64]) -> Result<(), Fail> {
    let Some(k) = vals.iter().position(|v| !v.is_finite()) else { return Ok(()) };
    Err((SolveError::NotFinite { t, output: dae.outputs[k].name.clone(), value: vals[k], hint: None }, None))
}

impl Run<'_> {
    /// Writes the output rows due up to time `t` by interpolation, or from IDA's current solution
    /// where `t` is its time (`at_solution`; not so at an event located inside the last step).
    /// Without an output step, a row at every step's end (and at `t` itself when `first`).
    pub(crate) fn emit_upto(&mut self, t: f64, first: bool, at_solution: bool) -> Result<(), Fail> {
        self.timed(crate::profile::Part::Output, |r| r.emit_rows_upto(t, first, at_solution))
    }

    /// [`Run::emit_upto`], untimed.
    fn emit_rows_upto(&mut self, t: f64, first: bool, at_solution: bool) -> Result<(), Fail> {
        if self.capture.is_some() {
            self.capture_upto(t, at_solution)?;
        }
        if self.activity.is_some() {
            self.account_activity(t, at_solution, false)?;
        }
        if !self.sink.wants_rows() {
            self.summary.t_end = t;
            return Ok(());
        }
        // An error drops the buffers: the next call starts from fresh ones.
        let mut row = std::mem::take(&mut self.out_buf);
        let dae = &self.ida.problem().dae;
        row.vals.resize(dae.outputs.len(), 0.0);
        row.y.resize(dae.n, 0.0);
        row.yp.resize(dae.n, 0.0);
        // The projection starts from the interpolated derivatives.
        let need_yp = dae.outputs_need_derivatives() || self.projection.is_some();
        if let Some(times) = self.opts.sample_times.clone() {
            self.emit_listed(&times, t, at_solution, need_yp, &mut row)?;
        } else {
            match self.opts.settings.output_step {
                None => self.emit_at(t, first, at_solution, &mut row)?,
                Some(h) => self.emit_samples(h, t, at_solution, need_yp, &mut row)?,
            }
        }
        self.out_buf = row;
        self.summary.t_end = t;
        Ok(())
    }

    /// A session's values up to `t` (see [`Capture`]), from IDA's solution or its interpolant.
    fn capture_upto(&mut self, t: f64, at_solution: bool) -> Result<(), Fail> {
        let Some(mut c) = self.capture.take() else { return Ok(()) };
        let n = self.ida.n();
        let nout = self.ida.problem().dae.outputs.len();
        let bad = |tk: f64| move |e| (SolveError::Ida { t: tk, source: e, hint: None }, None);
        while c.h > 0.0 && c.next <= t {
            let tk = c.next;
            let mut row = RowBuffers { vals: vec![0.0; nout], y: vec![0.0; n], yp: vec![0.0; n] };
            if at_solution && tk == t {
                row.y.copy_from_slice(self.ida.y());
                row.yp.copy_from_slice(self.ida.yp());
            } else {
                self.ida.dky(tk, 0, &mut row.y).map_err(bad(tk))?;
                self.ida.dky(tk, 1, &mut row.yp).map_err(bad(tk))?;
            }
            self.outputs_at(tk, &mut row);
            c.rows.push((tk, row));
            c.next += c.h;
        }
        let (mut y, mut yp) = (vec![0.0; n], vec![0.0; n]);
        if at_solution {
            y.copy_from_slice(self.ida.y());
            yp.copy_from_slice(self.ida.yp());
        } else {
            self.ida.dky(t, 0, &mut y).map_err(bad(t))?;
            self.ida.dky(t, 1, &mut yp).map_err(bad(t))?;
        }
        c.knots.push((t, y, yp));
        self.capture = Some(c);
        Ok(())
    }

    /// The row at `t` itself, when it is after the last one (or the first).
    fn emit_at(&mut self, t: f64, first: bool, at_solution: bool, row: &mut RowBuffers) -> Result<(), Fail> {
        if at_solution {
            row.y.copy_from_slice(self.ida.y());
            row.yp.copy_from_slice(self.ida.yp());
        } else {
            let bad = |e| (SolveError::Ida { t, source: e, hint: None }, None);
            self.ida.dky(t, 0, &mut row.y).map_err(bad)?;
            self.ida.dky(t, 1, &mut row.yp).map_err(bad)?;
        }
        if first || t > self.summary.t_end {
            self.outputs_at(t, row);
            self.write_row(t, row)?;
        }
        Ok(())
    }

    /// The rows at the multiples of the output step `h` up to `t`.
    fn emit_samples(
        &mut self,
        h: f64,
        t: f64,
        at_solution: bool,
        need_yp: bool,
        row: &mut RowBuffers,
    ) -> Result<(), Fail> {
        loop {
            let raw = self.opts.settings.start + self.out_k as f64 * h;
            if raw > self.opts.settings.stop + 1e-9 * h {
                break;
            }
            // The last sample may fall a rounding error past the stop time: put it at the stop.
            let tk = raw.min(self.opts.settings.stop);
            if tk > t + 1e-12 * t.abs().max(1.0) {
                break;
            }
            if at_solution && (tk - t).abs() <= 1e-14 * t.abs().max(1.0) {
                row.y.copy_from_slice(self.ida.y());
                row.yp.copy_from_slice(self.ida.yp());
            } else {
                let bad = |e| (SolveError::Ida { t: tk, source: e, hint: None }, None);
                self.ida.dky(tk, 0, &mut row.y).map_err(bad)?;
                if need_yp {
                    self.ida.dky(tk, 1, &mut row.yp).map_err(bad)?;
                }
            }
            self.outputs_at(tk, row);
            self.write_row(tk, row)?;
            self.out_k += 1;
        }
        Ok(())
    }

    /// The rows at the listed sample times up to `t` ([`crate::Options::sample_times`]).
    fn emit_listed(
        &mut self,
        times: &[f64],
        t: f64,
        at_solution: bool,
        need_yp: bool,
        row: &mut RowBuffers,
    ) -> Result<(), Fail> {
        while let Some(&tk) = times.get(self.out_k as usize) {
            if tk > t + 1e-12 * t.abs().max(1.0) {
                break;
            }
            if at_solution && (tk - t).abs() <= 1e-14 * t.abs().max(1.0) {
                row.y.copy_from_slice(self.ida.y());
                row.yp.copy_from_slice(self.ida.yp());
            } else {
                let bad = |e| (SolveError::Ida { t: tk, source: e, hint: None }, None);
                self.ida.dky(tk, 0, &mut row.y).map_err(bad)?;
                if need_yp {
                    self.ida.dky(tk, 1, &mut row.yp).map_err(bad)?;
                }
            }
            self.outputs_at(tk, row);
            self.write_row(tk, row)?;
            self.out_k += 1;
        }
        Ok(())
    }

    /// The outputs at `(t, row.y, row.yp)`, after the projection where there is one.
    pub(crate) fn outputs_at(&mut self, t: f64, row: &mut RowBuffers) {
        let dae = &mut self.ida.problem_mut().dae;
        if let Some(p) = self.projection.as_mut() {
            let _ = p.apply(dae, t, &mut row.y, &mut row.yp);
        }
        dae.output_values(t, &row.y, &row.yp, &mut row.vals);
    }

    /// Checks the row's values and writes it.
    fn write_row(&mut self, t: f64, row: &RowBuffers) -> Result<(), Fail> {
        if let Err(e) = check_outputs(&self.ida.problem().dae, t, &row.vals) {
            return Err(self.with_zero_hint(e, t, &row.y, &row.yp));
        }
        self.sink.row(t, &row.vals).map_err(|e| (SolveError::Io(e), None))?;
        self.summary.rows += 1;
        self.summary.t_last_row = t;
        Ok(())
    }

    /// The last row is always at the stop time, also when the output step does not divide the
    /// run (or is longer than it).
    pub(crate) fn last_row(&mut self) -> Result<(), Fail> {
        let stop = self.opts.settings.stop;
        let listed = self.opts.sample_times.is_some();
        if listed
            || self.opts.settings.output_step.is_none()
            || self.t < stop
            || self.summary.t_last_row >= stop
        {
            return Ok(());
        }
        let mut row = std::mem::take(&mut self.out_buf);
        row.vals.resize(self.ida.problem().dae.outputs.len(), 0.0);
        row.y.clear();
        row.y.extend_from_slice(self.ida.y());
        row.yp.clear();
        row.yp.extend_from_slice(self.ida.yp());
        self.outputs_at(stop, &mut row);
        self.write_row(stop, &row)?;
        self.out_buf = row;
        Ok(())
    }
}
