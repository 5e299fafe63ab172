//! Events: a surface offered to its component (a switch, a limit of its physics, chattering),
//! the time events at a step's end, and the log.

use kirchhoff_compiler::System;
use kirchhoff_model::{Direction, Limit};

use crate::error::Fail;
use crate::run::Run;
use crate::{Event, SolveError};

impl Run<'_> {
    /// A surface crossed: let its component switch; log; watch for chattering with the surface's
    /// `recent` switching times.
    pub(crate) fn surface_event(
        &mut self,
        s: usize,
        d: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
        recent: &mut Vec<f64>,
    ) -> Result<bool, Fail> {
        let (comp, local, sname, limit) = {
            let si = &self.ida.problem().dae.surfaces[s];
            (si.comp, si.local, si.name, si.limit)
        };
        if let Some(limit) = limit {
            if d == Direction::Falling {
                self.limit_crossed(s, limit, t)?;
            }
            return Ok(false);
        }
        // A reversal within a few nanoseconds of the surface's last switch is round-off at the
        // restart point (|g| ~ 1e-7 of its scale after re-initialisation), not physics: ignore it.
        // The mode stays as switched; the next genuine crossing is found as usual.
        if let Some(&(tl, dl)) = self.last_switch.get(&s) {
            if dl != d && t - tl < self.flicker_window() {
                self.summary.flickers_ignored += 1;
                return Ok(false);
            }
        }
        let what = self.ida.problem_mut().dae.on_surface(comp, local, d, t, y, yp);
        let Some(what) = what else { return Ok(false) };
        self.last_switch.insert(s, (t, d));
        let component = self.ida.problem().dae.components()[comp].name.clone();
        recent.push(t);
        let w = self.opts.chatter_window;
        recent.retain(|&x| t - x <= w);
        if recent.len() > self.opts.chatter_count {
            let surface = sname.to_string();
            let e = SolveError::Chattering { t, component, surface, count: recent.len(), window: w };
            return Err((e, self.stats_so_far()));
        }
        self.log(Event { t, component, event: what.to_string(), direction: d.sign() })?;
        Ok(true)
    }

    /// Surfaces offered to their components with the side they are on (`sides`, in order), at a
    /// restart: what [`Run::surface_event`] does for each, except that these switches are not
    /// crossings and do not count towards chattering, and that the full values are expanded once
    /// for all the offers between two switches ([`System::on_surfaces`]) rather than once per
    /// surface, which made a restart of a model with N components cost O(N²). Returns the
    /// surfaces that switched.
    pub(crate) fn offer_sides(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        sides: &[(usize, Direction)],
    ) -> Result<Vec<usize>, Fail> {
        let mut changed = Vec::new();
        let mut batch: Vec<(usize, Direction)> = Vec::new();
        for &(s, d) in sides {
            if let Some(limit) = self.ida.problem().dae.surfaces[s].limit {
                if d == Direction::Falling {
                    // In order: the offers before a limit that is crossed are taken before it.
                    self.offer_batch(t, y, yp, &mut batch, &mut changed)?;
                    self.limit_crossed(s, limit, t)?;
                }
                continue;
            }
            if let Some(&(tl, dl)) = self.last_switch.get(&s) {
                if dl != d && t - tl < self.flicker_window() {
                    self.summary.flickers_ignored += 1;
                    continue;
                }
            }
            batch.push((s, d));
        }
        self.offer_batch(t, y, yp, &mut batch, &mut changed)?;
        Ok(changed)
    }

    /// The offers of [`Run::offer_sides`] up to a limit surface, at one expansion per switch.
    fn offer_batch(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        batch: &mut Vec<(usize, Direction)>,
        changed: &mut Vec<usize>,
    ) -> Result<(), Fail> {
        if batch.is_empty() {
            return Ok(());
        }
        let dae = &mut self.ida.problem_mut().dae;
        let offers: Vec<(usize, usize, Direction)> =
            batch.iter().map(|&(s, d)| (dae.surfaces[s].comp, dae.surfaces[s].local, d)).collect();
        let done = dae.on_surfaces(t, y, yp, &offers);
        for ((s, d), what) in batch.drain(..).zip(done) {
            let Some(what) = what else { continue };
            self.last_switch.insert(s, (t, d));
            let (component, sname) = {
                let dae = &self.ida.problem().dae;
                (dae.components()[dae.surfaces[s].comp].name.clone(), dae.surfaces[s].name)
            };
            // A switch of its own is one switch within the window (as `surface_event` with no
            // earlier ones): chattering only when the count allowed is zero.
            if self.opts.chatter_count == 0 {
                let (surface, window) = (sname.to_string(), self.opts.chatter_window);
                let e = SolveError::Chattering { t, component, surface, count: 1, window };
                return Err((e, self.stats_so_far()));
            }
            self.log(Event { t, component, event: what.to_string(), direction: d.sign() })?;
            changed.push(s);
        }
        Ok(())
    }

    /// How soon after a switch a reversal of the same surface is taken for round-off at the
    /// restart point: 1e-9 of the run's length (at least 1 ns).
    pub(crate) fn flicker_window(&self) -> f64 {
        1e-9 * (self.opts.settings.stop - self.opts.settings.start).abs().max(1.0)
    }

    /// Limit surface `s` is below zero at `t`: an error, or for a pressure that the run allows
    /// to go negative, a warning the first time.
    pub(crate) fn limit_crossed(&mut self, s: usize, limit: Limit, t: f64) -> Result<(), Fail> {
        let (component, type_name, surface) = {
            let dae = &self.ida.problem().dae;
            let si = &dae.surfaces[s];
            let c = &dae.components()[si.comp];
            (c.name.clone(), c.type_name, si.name.to_string())
        };
        if limit == Limit::Pressure && self.opts.settings.allow_negative_pressure {
            if !self.warned.contains(&s) {
                self.warned.push(s);
                self.summary.warnings.push(format!(
                    "{type_name} `{component}`: {surface} went negative at t = {t:.9} s (allowed by the run's settings)"
                ));
            }
            return Ok(());
        }
        Err((SolveError::Domain { t, component, type_name, surface }, self.stats_so_far()))
    }

    /// At a step that ended on a time event: the events of this instant, then one restart with
    /// them and with the surfaces that switched at the step's end (`end_fired`).
    pub(crate) fn time_events_at_stop(&mut self, end_fired: &[usize]) -> Result<(), Fail> {
        let t = self.t;
        let mut changed = !end_fired.is_empty();
        if self.next_te < self.time_events.len() && self.time_events[self.next_te] <= t {
            let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
            let due = self.time_events[self.next_te..].iter().take_while(|&&te| te <= t).count();
            let comps: Vec<usize> = {
                let dae = &self.ida.problem().dae;
                (self.next_te..self.next_te + due).map(|k| dae.time_events[k].comp).collect()
            };
            self.note_residual_before(t, &y, &yp, &comps);
        }
        while self.next_te < self.time_events.len() && self.time_events[self.next_te] <= t {
            let (what, component) = {
                let dae = &mut self.ida.problem_mut().dae;
                let what = dae.on_time_event(self.next_te);
                (what, dae.components()[dae.time_events[self.next_te].comp].name.clone())
            };
            self.sens_time_event(self.next_te);
            let comp = self.ida.problem().dae.time_events[self.next_te].comp;
            self.touch_component(comp);
            self.log(Event { t, component, event: what.to_string(), direction: 0 })?;
            self.next_te += 1;
            changed = true;
            // A time event changes the inputs' law (a table's breakpoint): a surface may turn back
            // at this instant (a ramp touching a limit and leaving it), which is physics, not the
            // round-off flicker of a restart.
            self.last_switch.clear();
        }
        if changed && t < self.opts.settings.stop {
            let next = self.next_target();
            let (y, yp) = (self.ida.y().to_vec(), self.ida.yp().to_vec());
            self.restart_profiled(t, &y, &yp, next, end_fired)?;
            self.restarted_at(t);
            self.verify_after(t, end_fired.to_vec());
        }
        Ok(())
    }

    /// Logs an event to the sink and the summary.
    pub(crate) fn log(&mut self, e: Event) -> Result<(), Fail> {
        self.sink.event(&e).map_err(|er| (er.into(), None))?;
        self.summary.events.push(e);
        Ok(())
    }

    /// Surface values at `(t, y, yp)` in the current modes (taken before a switch, to compare with).
    pub(crate) fn surfaces_at(&mut self, t: f64, y: &[f64], yp: &[f64]) -> Vec<f64> {
        let dae = &mut self.ida.problem_mut().dae;
        let mut g = vec![0.0; dae.surfaces.len()];
        dae.surface_values(t, y, yp, &mut g);
        g
    }

    /// Surface values at IDA's current point, time `t`.
    pub(crate) fn surfaces_at_solution(&mut self, t: f64) -> Vec<f64> {
        let (p, y, yp) = self.ida.solution_mut();
        let mut g = vec![0.0; p.dae.surfaces.len()];
        p.dae.surface_values(t, y, yp, &mut g);
        g
    }
}
