//! Consistent values and modes: at the start of the run and after every switch.

use kirchhoff_compiler::System;
use kirchhoff_model::Direction;
use sundials_wrapper::IcMode;

use crate::error::Fail;
use crate::run::Run;
use crate::summary::add_stats;
use crate::SolveError;

impl Run<'_> {
    /// At the start: consistent initial values, modes that agree with them, the limits the start
    /// is already past, and the first row.
    pub(crate) fn initialise(&mut self) -> Result<(), Fail> {
        let o = self.opts.settings.clone();
        let nsurf = self.g_prev.len();
        let first_target = self.next_target();
        let tout1 = o.start + (first_target - o.start).min(o.output_step.unwrap_or(f64::INFINITY));
        self.consistent_init(tout1, o.start)?;
        // The modes were chosen from the guesses; the consistent values may put a kink on its other
        // side (a dead zone fed by an algebraic signal): choose again from them until they agree.
        for pass in 0..=nsurf + 1 {
            let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
            let dae = &mut self.ida.problem_mut().dae;
            let before = dae.modes().to_vec();
            dae.init_modes(o.start, &y, &yp);
            if dae.modes() == before.as_slice() {
                break;
            }
            if pass == nsurf + 1 {
                // The choice never settles: each mode's consistent values select another one.
                let m = dae.modes().iter().zip(&before).position(|(a, b)| a != b).unwrap_or(0);
                let s = dae.surfaces.iter().position(|si| {
                    let c = &dae.components()[si.comp];
                    (c.mode0..c.mode0 + c.nmodes).contains(&m)
                });
                return Err(self.no_consistent_mode(s.unwrap_or(0), o.start));
            }
            let st = self.ida.stats().map_err(|e| self.fail(e))?;
            self.acc = add_stats(self.acc, st);
            self.ida.reinit(o.start, &y, &yp).map_err(|e| self.fail(e))?;
            self.consistent_init(tout1, o.start)?;
        }
        // A limit already below zero at the start (a chamber that begins with no volume).
        let g0 = self.surfaces_at_solution(o.start);
        let limits: Vec<(usize, kirchhoff_model::Limit)> = {
            let d = &self.ida.problem().dae;
            (0..nsurf).filter_map(|s| d.surfaces[s].limit.filter(|_| g0[s] < 0.0).map(|l| (s, l))).collect()
        };
        for (s, l) in limits {
            self.limit_crossed(s, l, o.start)?;
        }
        self.sens_start()?;
        self.emit_upto(o.start, true, true)?;
        self.restarted_at(o.start);
        Ok(())
    }

    /// The loop's surfaces and the scan's history start again at `t`, IDA's current point.
    pub(crate) fn restarted_at(&mut self, t: f64) {
        self.last_restart = t;
        if self.activity.is_some() {
            // The powers after the switch start a new segment (the jump takes no time).
            let _ = self.account_activity(t, true, true);
        }
        self.g_prev = self.surfaces_at_solution(t);
        self.scan.seed(t, &self.g_prev);
    }

    /// Notes the residual at the point `(t, y, ẏ)` where switches are about to be made, in the
    /// modes before them, unless it is noted for `t` already (an earlier switch of this instant).
    pub(crate) fn note_residual_before(&mut self, t: f64, y: &[f64], yp: &[f64]) {
        self.sens_note_modes(t);
        if self.r_before.as_ref().is_none_or(|(tb, _)| *tb != t) {
            self.r_before = Some((t, self.residual_at(t, y, yp)));
        }
    }

    /// The residual `F(t, y, ẏ)` in the current modes.
    pub(crate) fn residual_at(&mut self, t: f64, y: &[f64], yp: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; y.len()];
        self.ida.problem_mut().dae.residual(t, y, yp, &mut r);
        r
    }

    /// Whether surface `s`'s component chooses its modes from the sides of its surfaces.
    pub(crate) fn follows_sides(&self, s: usize) -> bool {
        let dae = &self.ida.problem().dae;
        dae.components()[dae.surfaces[s].comp].model.modes_follow_sides()
    }

    /// After a mode switch at `t`: re-initialise IDA from `(y, yp)`, recompute consistent algebraic
    /// variables and derivatives, and choose the modes again from the new values: every surface
    /// (but those that just fired, which sit at zero up to round-off) is offered to its component
    /// with the side it is on, and a component whose mode disagrees with that side switches
    /// ([`kirchhoff_model::Component::on_surface`]). Repeat while a switch changes the values
    /// (a jump through a kink, or across a whole band: a saturation hit by a step command).
    pub(crate) fn restart(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        next: f64,
        just_fired: &[usize],
    ) -> Result<(), Fail> {
        let nsurf = self.g_prev.len();
        let mut g_after = vec![0.0; nsurf];
        let h = (next - t)
            .min(self.opts.settings.output_step.unwrap_or(f64::INFINITY))
            .max(1e-12 * t.abs().max(1.0));
        let mut skip: Vec<usize> = just_fired.to_vec();
        let (mut y, mut yp) = (y.to_vec(), yp.to_vec());
        // The residual the values had before this pass's switches: IDA's own (at a step's end or
        // on its interpolant), then the consistent values'.
        let mut r_ref = self.r_before.take().filter(|(tb, _)| *tb == t).map(|(_, r)| r);
        for _ in 0..=nsurf.max(1) {
            let st = self.ida.stats().map_err(|e| self.fail(e))?;
            self.acc = add_stats(self.acc, st);
            self.ida.reinit(t, &y, &yp).map_err(|e| self.fail(e))?;
            let r_now = r_ref.as_ref().map(|_| self.residual_at(t, &y, &yp));
            if r_ref.as_deref().zip(r_now.as_deref()).is_some_and(|(r0, r)| still_consistent(r0, r)) {
                // A switch of a signal or a mode that left every equation as well satisfied as
                // before: IDA goes on from its values, as from those of a step (no IDACalcIC).
                self.summary.restarts_without_ic += 1;
            } else {
                self.consistent_init(t + h, t)?;
                y.copy_from_slice(self.ida.y());
                yp.copy_from_slice(self.ida.yp());
                r_ref = Some(self.residual_at(t, &y, &yp));
            }
            self.ida.problem_mut().dae.surface_values(t, &y, &yp, &mut g_after);
            let mut sides = Vec::new();
            for (s, &g) in g_after.iter().enumerate() {
                if skip.contains(&s) || !self.follows_sides(s) {
                    continue;
                }
                match g {
                    g if g > 0.0 => sides.push((s, Direction::Rising)),
                    g if g < 0.0 => sides.push((s, Direction::Falling)),
                    _ => {}
                }
            }
            let changed = self.offer_sides(t, &y, &yp, &sides)?;
            if changed.is_empty() {
                return Ok(());
            }
            skip.extend(changed);
        }
        Ok(())
    }

    /// `IDACalcIC` at `t` towards `tout1`: algebraic unknowns and the states' derivatives from
    /// the states.
    pub(crate) fn consistent_init(&mut self, tout1: f64, t: f64) -> Result<(), Fail> {
        // IDACalcIC's line search can stall on round-off when the tolerances are tight and a jump
        // (a load step) is large; a plain Newton iteration from the same guess then converges.
        let (y0, yp0) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
        let first = self.ida.calc_ic(IcMode::YaYdp, tout1);
        let result = match first {
            Ok(()) => Ok(()),
            Err(e) => {
                let retried = self
                    .ida
                    .set_line_search_off_ic(true)
                    .and_then(|()| self.ida.reinit(t, &y0, &yp0))
                    .and_then(|()| self.ida.calc_ic(IcMode::YaYdp, tout1));
                let _ = self.ida.set_line_search_off_ic(false);
                // Both can fail at tight tolerances after a large jump (a 30 mm command step
                // into a motor at rtol 1e-10: the line search backtracks on round-off). The
                // same problem, solved by Newton's method with the exact Jacobian from the same
                // guess, to rounding — the projection the rows use — then goes on from there.
                retried.or_else(|_| {
                    let (mut y, mut yp) = (y0.clone(), yp0.clone());
                    let dae = &mut self.ida.problem_mut().dae;
                    let mut projection = crate::project::Projection::new(dae);
                    let consistent = (0..4).any(|_| projection.apply(dae, t, &mut y, &mut yp));
                    if consistent {
                        self.summary.restarts_by_newton += 1;
                        self.ida.reinit(t, &y, &yp).map_err(|_| e)
                    } else {
                        let _ = self.ida.reinit(t, &y0, &yp0);
                        Err(e)
                    }
                })
            }
        };
        result.map_err(|e| {
            // IDA's local error estimates mean nothing before a first step (they are whatever
            // the memory held): the equation left furthest from zero names the part at fault.
            let hint = self
                .residual_hint(t)
                .unwrap_or_else(|| "no consistent initial conditions were found".to_string());
            (SolveError::Ida { t, source: e, hint: Some(hint) }, self.ida.stats().ok())
        })
    }
}

/// Whether values whose residual was `r0` (IDA's own solution, which its Newton iteration
/// accepted, or consistent values) are still consistent with residual `r` after a switch: every
/// equation is satisfied at least half as well as before (`|r_i| ≤ 2·|r0_i|`), so the
/// switch moved nothing beyond what IDA's tolerance already left. A signal step that changes a
/// derivative (a command step into a motor's voltage) or a force that jumps (an end stop engaging
/// at speed) fails, and IDACalcIC computes the new consistent values.
fn still_consistent(r0: &[f64], r: &[f64]) -> bool {
    r0.iter().zip(r).all(|(&a, &b)| b == a || b.abs() <= 2.0 * a.abs())
}
