//! Consistent values and modes: at the start of the run and after every switch.

use faer::linalg::solvers::Solve;
use kirchhoff_compiler::{Subsystems, System};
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

    /// The loop's surfaces and the scan's history start again at `t`, IDA's current point: the
    /// history of every surface when the whole model was re-initialised, of the surfaces of
    /// the subsystems the switches touched when only those changed (the others' curves go on
    /// smoothly through `t`, and their history with them).
    pub(crate) fn restarted_at(&mut self, t: f64) {
        self.last_restart = t;
        if self.activity.is_some() {
            // The powers after the switch start a new segment (the jump takes no time).
            let _ = self.account_activity(t, true, true);
        }
        self.g_prev = self.surfaces_at_solution(t);
        match self.touched.take().filter(|x| x.t == t).and_then(|x| self.fresh_surfaces(x)) {
            Some(fresh) => self.scan.restart_partial(t, &self.g_prev, &fresh),
            None => self.scan.seed(t, &self.g_prev),
        }
    }

    /// The surfaces of the subsystems an instant's switches touched (its own record, and every
    /// component whose modes changed), when the model has more than one.
    fn fresh_surfaces(&self, x: Touched) -> Option<Vec<usize>> {
        let dae = &self.ida.problem().dae;
        let subs = dae.subsystems().filter(|s| s.count > 1)?;
        let mut labels = x.labels;
        let modes = dae.modes();
        for (ci, c) in dae.components().iter().enumerate() {
            let m = c.mode0..c.mode0 + c.nmodes;
            if c.nmodes > 0 && modes[m.clone()] != x.modes[m] {
                labels.push(subs.of_component[ci]);
            }
        }
        labels.retain(|&l| l != Subsystems::NONE);
        labels.sort_unstable();
        labels.dedup();
        Some(labels.iter().flat_map(|&l| subs.surfaces(l as usize)).map(|&s| s as usize).collect())
    }

    /// Notes the residual at the point `(t, y, ẏ)` where switches of the components `comps` are
    /// about to be made, in the modes before them, unless it is noted for `t` already (an
    /// earlier switch of this instant). In a model of several independent subsystems only the
    /// rows of the subsystems those components belong to are computed (the others cannot
    /// change), and the instant's record of what it touched grows by them.
    pub(crate) fn note_residual_before(&mut self, t: f64, y: &[f64], yp: &[f64], comps: &[usize]) {
        self.sens_note_modes(t);
        let fresh = self.r_before.as_ref().is_none_or(|(tb, _)| *tb != t);
        let dae = &mut self.ida.problem_mut().dae;
        let Some(subs) = dae.subsystems().filter(|s| s.count > 1) else {
            if fresh {
                self.r_before = Some((t, self.residual_at(t, y, yp)));
                self.touched = None;
            }
            return;
        };
        let mut labels: Vec<u32> =
            comps.iter().map(|&c| subs.of_component[c]).filter(|&l| l != Subsystems::NONE).collect();
        labels.sort_unstable();
        labels.dedup();
        if fresh {
            self.r_before = Some((t, vec![0.0; dae.n]));
            self.touched = Some(Touched { t, labels: Vec::new(), modes: dae.modes().to_vec() });
        }
        // A record of this instant that covers every row already needs nothing more.
        let (Some((_, r)), Some(x)) = (self.r_before.as_mut(), self.touched.as_mut()) else { return };
        for l in labels {
            if !x.labels.contains(&l) {
                dae.residual_of(l as usize, t, y, yp, r);
                x.labels.push(l);
            }
        }
    }

    /// The components of the surfaces `surfaces`.
    pub(crate) fn components_of(&self, surfaces: impl IntoIterator<Item = usize>) -> Vec<usize> {
        let dae = &self.ida.problem().dae;
        surfaces.into_iter().map(|s| dae.surfaces[s].comp).collect()
    }

    /// Component `comp` changed at this instant other than by its modes (a time event of its
    /// own): its subsystem is touched.
    pub(crate) fn touch_component(&mut self, comp: usize) {
        let Some(subs) = self.ida.problem().dae.subsystems() else { return };
        let l = subs.of_component[comp];
        if let Some(x) = self.touched.as_mut().filter(|_| l != Subsystems::NONE) {
            if !x.labels.contains(&l) {
                x.labels.push(l);
            }
        }
    }

    /// The surfaces `switched` at `t` are checked after the next step ([`Run::verify_switches`]),
    /// with those still waiting from an earlier restart: a restart confined to other subsystems
    /// did not offer them their sides again.
    pub(crate) fn verify_after(&mut self, t: f64, mut switched: Vec<usize>) {
        let (_, waiting) = std::mem::take(&mut self.verify);
        for s in waiting {
            if !switched.contains(&s) {
                switched.push(s);
            }
        }
        self.verify = (t, switched);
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
        // In a model of independent subsystems, the ones the instant's switches touched (their
        // rows of `r_ref` are the ones computed): the others' equations, values and modes are
        // as they were, so their residual and their surfaces' sides cannot have changed.
        let mut within: Option<Vec<u32>> =
            self.touched.as_ref().filter(|x| x.t == t && r_ref.is_some()).map(|x| {
                let mut labels: Vec<u32> =
                    x.labels.iter().copied().filter(|&l| l != Subsystems::NONE).collect();
                labels.sort_unstable();
                labels.dedup();
                labels
            });
        for _ in 0..=nsurf.max(1) {
            // Only when IDA has run (stepped, or IDACalcIC) since it was last re-initialised do
            // its counters hold work not yet added: IDAReInit resets IDA's own counters, but the
            // linear solver's only when IDA next runs.
            if self.ida_ran {
                let st = self.ida.stats().map_err(|e| self.fail(e))?;
                self.acc = add_stats(self.acc, st);
            }
            self.ida_ran = false;
            self.ida.reinit(t, &y, &yp).map_err(|e| self.fail(e))?;
            let r_now = match (&r_ref, &within) {
                (Some(r0), Some(labels)) => {
                    let mut r = r0.clone();
                    let dae = &mut self.ida.problem_mut().dae;
                    for &l in labels {
                        dae.residual_of(l as usize, t, &y, &yp, &mut r);
                    }
                    Some(r)
                }
                (Some(_), None) => Some(self.residual_at(t, &y, &yp)),
                (None, _) => None,
            };
            let local = match (r_ref.as_deref(), r_now.as_deref()) {
                (Some(r0), Some(r)) if still_consistent(r0, r) => {
                    // A switch of a signal or a mode that left every equation as well satisfied
                    // as before: IDA goes on from its values, as from those of a step (no
                    // IDACalcIC).
                    self.summary.restarts_without_ic += 1;
                    Some(None)
                }
                // The equations it left unsatisfied belong to a few small independent
                // subsystems (one machine of a fleet): their values alone are made consistent.
                (Some(r0), Some(r)) => self.consistent_locally(t, &mut y, &mut yp, r0, r).map(Some),
                _ => None,
            };
            match local {
                Some(None) => {}
                Some(Some(r_new)) => {
                    self.summary.restarts_local += 1;
                    self.ida.reinit(t, &y, &yp).map_err(|e| self.fail(e))?;
                    r_ref = Some(r_new);
                }
                None => {
                    self.ida_ran = true;
                    self.consistent_init(t + h, t)?;
                    // IDACalcIC may move every algebraic unknown: every part is touched.
                    self.touched = None;
                    within = None;
                    y.copy_from_slice(self.ida.y());
                    yp.copy_from_slice(self.ida.yp());
                    r_ref = Some(self.residual_at(t, &y, &yp));
                }
            }
            let offered: Vec<usize> = {
                let dae = &mut self.ida.problem_mut().dae;
                let of_within = within.as_ref().zip(dae.subsystems()).map(|(labels, subs)| {
                    let mut offered: Vec<usize> =
                        labels.iter().flat_map(|&l| subs.surfaces(l as usize)).map(|&s| s as usize).collect();
                    offered.sort_unstable();
                    offered
                });
                match (&within, of_within) {
                    (Some(labels), Some(offered)) => {
                        for &l in labels {
                            dae.surface_values_of(l as usize, t, &y, &yp, &mut g_after);
                        }
                        offered
                    }
                    _ => {
                        dae.surface_values(t, &y, &yp, &mut g_after);
                        (0..nsurf).collect()
                    }
                }
            };
            let mut sides = Vec::new();
            for s in offered {
                let g = g_after[s];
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

/// What the switches of one instant touched: the independent subsystems
/// ([`kirchhoff_compiler::Subsystems`]) whose equations, modes or values changed, besides those
/// whose modes differ from `modes`, the modes before the switches.
pub(crate) struct Touched {
    pub(crate) t: f64,
    pub(crate) labels: Vec<u32>,
    pub(crate) modes: Vec<i32>,
}

/// Largest independent subsystem made consistent on its own after a switch (its block of the
/// equations is solved dense); a larger one goes to IDACalcIC with the rest of the model.
const LOCAL_BLOCK: usize = 64;

/// Newton iterations at most for one subsystem's consistent values (a linear block takes one and
/// a second to confirm it; a nonlinear one, from the values before a jump, a few more).
const LOCAL_ITERATIONS: usize = 12;

impl Run<'_> {
    /// After a switch at `t` whose new residual `r` leaves some rows less satisfied than `r0`,
    /// the residual before it: the consistent values of the independent subsystems those rows
    /// belong to, each alone — what IDACalcIC computes (the states fixed, their derivatives and
    /// the algebraic unknowns solved from `F = 0`), by Newton's method on the subsystem's block
    /// of the equations with the exact Jacobian, at a cost in that subsystem's size. The other
    /// subsystems keep IDA's values, which are as consistent as they were. Returns the new
    /// residual (`r` with those rows replaced), or `None`, with `y`, `ẏ` as they came, when the
    /// model has no independent subsystems, one is larger than [`LOCAL_BLOCK`], or the iteration
    /// does not converge: then IDACalcIC does it for the whole model.
    fn consistent_locally(
        &mut self,
        t: f64,
        y: &mut [f64],
        yp: &mut [f64],
        r0: &[f64],
        r: &[f64],
    ) -> Option<Vec<f64>> {
        let dae = &mut self.ida.problem_mut().dae;
        let subs = dae.subsystems()?;
        let mut labels: Vec<u32> =
            (0..r.len()).filter(|&i| !consistent_row(r0[i], r[i])).map(|i| subs.of_row[i]).collect();
        labels.sort_unstable();
        labels.dedup();
        if labels.contains(&Subsystems::NONE) {
            return None; // a row of no subsystem (none has no unknown): the whole model's IDACalcIC
        }
        let mut blocks = Vec::with_capacity(labels.len());
        for &l in &labels {
            let (cols, rows) = (subs.unknowns(l as usize), subs.rows(l as usize));
            if cols.is_empty() || cols.len() != rows.len() || cols.len() > LOCAL_BLOCK {
                return None;
            }
            let rate: Vec<bool> = cols.iter().map(|&c| dae.differential[c as usize]).collect();
            blocks.push((l as usize, cols.to_vec(), rows.to_vec(), rate));
        }
        let (y0, yp0) = (y.to_vec(), yp.to_vec());
        let mut r_new = r.to_vec();
        for (l, cols, rows, rate) in &blocks {
            let block = Block { s: *l, cols, rows, rate };
            if !block.newton(dae, t, y, yp, r0, &mut r_new) {
                y.copy_from_slice(&y0);
                yp.copy_from_slice(&yp0);
                return None;
            }
        }
        if let Some(x) = self.touched.as_mut() {
            x.labels.extend_from_slice(&labels);
        }
        Some(r_new)
    }
}

/// One independent subsystem's unknowns, rows and which unknowns are states (their derivative
/// is solved for), in IDA's indices, ascending.
struct Block<'a> {
    s: usize,
    cols: &'a [u32],
    rows: &'a [u32],
    rate: &'a [bool],
}

impl Block<'_> {
    /// Newton's method on the block from `(y, ẏ)` until its rows are as satisfied as before the
    /// switch (`|r_i| ≤ 2·|r0_i|`) or the step reaches rounding (every unknown moved by at most
    /// 1e-10 of itself, or of 1e-8 of the largest of its kind in the block when it is near zero);
    /// `r` holds the block's residual at the end. A step that leaves the equations' domain (a
    /// residual that is not finite), a singular block, or no convergence in
    /// [`LOCAL_ITERATIONS`] steps fails.
    fn newton(
        &self,
        dae: &mut kirchhoff_compiler::Dae,
        t: f64,
        y: &mut [f64],
        yp: &mut [f64],
        r0: &[f64],
        r: &mut [f64],
    ) -> bool {
        let m = self.cols.len();
        let (rows, cols) = (self.rows, self.cols);
        let mut converged = false;
        for _ in 0..LOCAL_ITERATIONS {
            dae.residual_of(self.s, t, y, yp, r);
            if !rows.iter().all(|&i| r[i as usize].is_finite()) {
                return false;
            }
            if converged || rows.iter().all(|&i| consistent_row(r0[i as usize], r[i as usize])) {
                return true;
            }
            let mut a = faer::Mat::<f64>::zeros(m, m);
            let mut outside = false;
            dae.consistency_block(self.s, t, y, yp, |i, j, v| {
                match (rows.binary_search(&(i as u32)), cols.binary_search(&(j as u32))) {
                    (Ok(a_i), Ok(a_j)) => a[(a_i, a_j)] += v,
                    _ => outside = true,
                }
            });
            if outside {
                return false;
            }
            let mut b = faer::Mat::<f64>::from_fn(m, 1, |k, _| r[rows[k] as usize]);
            a.partial_piv_lu().solve_in_place(b.as_mut());
            if !(0..m).all(|k| b[(k, 0)].is_finite()) {
                return false;
            }
            let value = |k: usize, y: &[f64], yp: &[f64]| {
                let c = cols[k] as usize;
                if self.rate[k] {
                    yp[c]
                } else {
                    y[c]
                }
            };
            let largest = |rate: bool, y: &[f64], yp: &[f64]| {
                (0..m).filter(|&k| self.rate[k] == rate).map(|k| value(k, y, yp).abs()).fold(0.0f64, f64::max)
            };
            let scale = [largest(false, y, yp), largest(true, y, yp)];
            let mut moved = 0.0f64;
            for (k, &c) in cols.iter().enumerate() {
                let v = if self.rate[k] { &mut yp[c as usize] } else { &mut y[c as usize] };
                let near = (1e-8 * scale[self.rate[k] as usize]).max(f64::MIN_POSITIVE);
                moved = moved.max(b[(k, 0)].abs() / v.abs().max(near));
                *v -= b[(k, 0)];
            }
            // The residual at the last iterate is computed at the top of the next pass.
            converged = moved <= 1e-10;
        }
        // The last step converged: its residual, for the caller.
        dae.residual_of(self.s, t, y, yp, r);
        converged && rows.iter().all(|&i| r[i as usize].is_finite())
    }
}

/// Whether a row whose residual was `a` is still consistent at `b` (see [`still_consistent`]).
fn consistent_row(a: f64, b: f64) -> bool {
    b == a || b.abs() <= 2.0 * a.abs()
}

/// Whether values whose residual was `r0` (IDA's own solution, which its Newton iteration
/// accepted, or consistent values) are still consistent with residual `r` after a switch: every
/// equation is satisfied at least half as well as before (`|r_i| ≤ 2·|r0_i|`), so the
/// switch moved nothing beyond what IDA's tolerance already left. A signal step that changes a
/// derivative (a command step into a motor's voltage) or a force that jumps (an end stop engaging
/// at speed) fails, and IDACalcIC computes the new consistent values.
fn still_consistent(r0: &[f64], r: &[f64]) -> bool {
    r0.iter().zip(r).all(|(&a, &b)| consistent_row(a, b))
}
