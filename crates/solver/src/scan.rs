//! Event location: which surfaces crossed zero in the last step, and where.
//!
//! A surface crosses at a sign change between the step's ends ([`crossed`]), when it leaves an
//! exact zero ([`left_zero`]), or inside the step and back ([`Scan::screen`], [`Scan::find`]).
//! Every crossing is located by one bisection on IDA's interpolant ([`Scan::bisect`]).

use kirchhoff_compiler::System;
use kirchhoff_model::Direction;
use sundials_wrapper::Ida;

use crate::ida::Problem;

/// Whether a surface at `a` has crossed zero when it is at `g`: a sign change. A surface that
/// only reaches zero has not crossed yet: if it goes on, it leaves zero on the other side at the
/// start of the next interval ([`left_zero`]); if it turns back (a signal touching a limit at a
/// breakpoint), nothing switches.
pub(crate) fn crossed(a: f64, g: f64) -> bool {
    (a < 0.0 && g > 0.0) || (a > 0.0 && g < 0.0)
}

/// Whether a surface that was exactly zero at `a` has left zero by `g`: it moves into the
/// region on that side, and a mode chosen on the boundary (a ramp starting at a dead zone's
/// edge, `max(ramp, 0)` from 0) must follow it from the boundary on.
pub(crate) fn left_zero(a: f64, g: f64) -> bool {
    a == 0.0 && g != 0.0
}

/// Looks for surface crossings inside the last step, on IDA's interpolating polynomial.
///
/// Signs compared at the ends of a step miss a surface that crosses zero and comes back within
/// it. When the screen ([`Scan::screen`]) suspects one, the interval `[t_lo, t_hi]` is sampled at
/// [`Scan::SAMPLES`] points; a surface with a sign change between samples — or with an interior
/// extremum that a golden-section search on the interpolant pushes across zero — crossed inside
/// the step. The first such crossing is located by bisection on the interpolant.
pub(crate) struct Scan {
    /// The last step ends since the last restart, oldest first (at most [`Scan::HISTORY`]), and
    /// the surfaces there.
    hist_t: Vec<f64>,
    hist_g: Vec<Vec<f64>>,
    /// Each surface's rate at the last step end (from the polynomial through the history), and
    /// the rates at the new step end being screened.
    rate: Vec<f64>,
    rate_end: Vec<f64>,
    /// Steps that the screen sent to the full scan, and steps screened.
    pub(crate) scanned: usize,
    pub(crate) screened: usize,
    /// The state at the last point evaluated (a located crossing).
    pub(crate) y: Vec<f64>,
    pub(crate) yp: Vec<f64>,
    g: Vec<Vec<f64>>,
    ts: Vec<f64>,
    gtmp: Vec<f64>,
    /// Nodes pushed into the history since the run began, and for each surface the count at
    /// which its own history began (its last restart): the last `pushed − since[s]` nodes (at
    /// most all of them) lie on its current curve.
    pushed: u64,
    since: Vec<u64>,
    /// The largest of `since`: no surface's history is younger.
    latest: u64,
    /// The start rates were computed at a node the last restart removed: compute them again.
    rate_stale: bool,
    /// Each surface's independent subsystem, when the model has them.
    of_surface: Option<Vec<u32>>,
    /// While set, [`Scan::find`] and its evaluations cover only these subsystems and surfaces.
    only: Option<(Vec<u32>, Vec<usize>)>,
    /// Steps whose new surfaces alone (those of a subsystem a restart touched) were scanned.
    pub(crate) scanned_partly: usize,
}

impl Scan {
    const SAMPLES: usize = 8;
    const HISTORY: usize = 4;

    pub(crate) fn new(n: usize, nsurf: usize, of_surface: Option<Vec<u32>>) -> Self {
        Scan {
            hist_t: Vec::with_capacity(Self::HISTORY),
            hist_g: Vec::with_capacity(Self::HISTORY),
            rate: vec![0.0; nsurf],
            rate_end: vec![0.0; nsurf],
            scanned: 0,
            screened: 0,
            y: vec![0.0; n],
            yp: vec![0.0; n],
            g: vec![vec![0.0; nsurf]; Self::SAMPLES + 1],
            ts: vec![0.0; Self::SAMPLES + 1],
            gtmp: vec![0.0; nsurf],
            pushed: 0,
            since: vec![0; nsurf],
            latest: 0,
            rate_stale: false,
            of_surface,
            only: None,
            scanned_partly: 0,
        }
    }

    /// Forgets the past step ends (after a restart).
    pub(crate) fn reset(&mut self) {
        self.hist_t.clear();
        self.hist_g.clear();
        self.since.fill(self.pushed);
        self.latest = self.pushed;
    }

    /// Starts the history at a restart point.
    pub(crate) fn seed(&mut self, t: f64, g: &[f64]) {
        self.reset();
        self.hist_t.push(t);
        self.hist_g.push(g.to_vec());
        self.pushed += 1;
    }

    /// A restart at `t` that changed only some independent subsystems, whose surfaces are `fresh`:
    /// the history goes on through the restart point (`g` there) for the others, whose curves
    /// are those of before, and starts at `t` for `fresh`. A restart inside the last step
    /// discards the history beyond `t`. When every surface is fresh, [`Scan::seed`].
    pub(crate) fn restart_partial(&mut self, t: f64, g: &[f64], fresh: &[usize]) {
        if fresh.len() == self.gtmp.len() || self.of_surface.is_none() {
            return self.seed(t, g);
        }
        // (Those are step ends after the last restart's node: every surface's count of nodes
        // on its curve loses them too.)
        while self.hist_t.last().is_some_and(|&tl| tl > t) {
            self.hist_t.pop();
            self.hist_g.pop();
            self.pushed -= 1;
            self.rate_stale = true;
        }
        if self.hist_t.last() == Some(&t) {
            self.hist_g.last_mut().expect("a node at t").copy_from_slice(g);
        } else {
            let mut node = if self.hist_g.len() == Self::HISTORY {
                self.hist_t.remove(0);
                self.hist_g.remove(0)
            } else {
                vec![0.0; g.len()]
            };
            node.copy_from_slice(g);
            self.hist_t.push(t);
            self.hist_g.push(node);
            self.pushed += 1;
            // The rates saved at the last node are not this node's.
            self.rate_stale = true;
        }
        for &s in fresh {
            self.since[s] = self.pushed - 1;
        }
        if !fresh.is_empty() {
            self.latest = self.pushed - 1;
        }
    }

    /// How many of the history's last nodes lie on surface `s`'s current curve.
    fn usable(&self, s: usize) -> usize {
        (self.pushed.saturating_sub(self.since[s]) as usize).min(self.hist_t.len())
    }

    /// The first crossing in `(t_lo, t_hi]` of the surfaces `crossing`, whose signs at the ends
    /// (`g_lo`, `g_hi`) differ: bisection on IDA's interpolant to a few ulps of `t`, for the
    /// earliest time by which any of them has crossed. Returns that time and every surface that
    /// has crossed by then, with its direction; the state there is in `self.y`, `self.yp`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn locate(
        &mut self,
        ida: &mut Ida<Problem>,
        t_lo: f64,
        t_hi: f64,
        g_lo: &[f64],
        g_hi: &[f64],
        crossing: &[usize],
    ) -> Result<(f64, Vec<(usize, Direction)>), sundials_wrapper::Error> {
        let (b, moved) =
            self.bisect(ida, t_lo, t_hi, 80, |g| !crossing.iter().any(|&s| crossed(g_lo[s], g[s])))?;
        // The state (and the surfaces) at `b`.
        if !moved {
            self.gtmp.copy_from_slice(g_hi);
        } else {
            self.eval(ida, b)?;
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
    /// end's distance is the step scanned on IDA's interpolant ([`Scan::find`]). The first step
    /// after a restart, which has no such history (two nodes), is always scanned: the whole step
    /// after a restart of the whole model, the restarted subsystems' surfaces alone after a
    /// restart of some ([`Scan::restart_partial`]).
    pub(crate) fn screen(
        &mut self,
        ida: &mut Ida<Problem>,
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
        self.pushed += 1;
        self.screened += 1;
        let k = self.hist_t.len();
        // Surfaces whose curve began too recently for a polynomial (a restart of their
        // subsystem in the last two steps) are scanned on their own, unless the whole step is.
        let young: Vec<usize> = if k < 3 || self.pushed.saturating_sub(self.latest) >= 3 {
            Vec::new()
        } else {
            (0..g_end.len()).filter(|&s| self.usable(s) < 3).collect()
        };
        let suspicious = k < 3 || {
            let ts = &self.hist_t;
            // The start's rate is the one computed when it was the end of the previous step
            // (from the nodes up to it); right after the history has grown to three, from those.
            let w_end = weights(ts, k - 1);
            if k == 3 || self.rate_stale {
                rates(&weights(ts, k - 2), &self.hist_g, &mut self.rate);
                self.rate_stale = false;
            }
            rates(&w_end, &self.hist_g, &mut self.rate_end);
            if k == Self::HISTORY && self.pushed.saturating_sub(self.latest) < Self::HISTORY as u64 {
                // Surfaces whose curve has three of the nodes: the polynomial through those.
                let (w3_start, w3_end) = (weights(&ts[1..], 1), weights(&ts[1..], 2));
                let three: Vec<usize> = (0..g_end.len()).filter(|&s| self.usable(s) == 3).collect();
                for s in three {
                    let rate = |w: &[f64; Self::HISTORY]| {
                        let mut acc = -0.0;
                        for (wi, g) in w.iter().zip(&self.hist_g[1..]) {
                            acc += wi * g[s];
                        }
                        acc
                    };
                    self.rate[s] = rate(&w3_start);
                    self.rate_end[s] = rate(&w3_end);
                }
            }
            let (g0, g1) = (&self.hist_g[k - 2], &self.hist_g[k - 1]);
            let mut any = false;
            for (s, (&r0, &r1)) in self.rate.iter().zip(&self.rate_end).enumerate() {
                let (a, b) = (g0[s], g1[s]);
                if any || a == 0.0 || b == 0.0 || (a > 0.0) != (b > 0.0) {
                    continue; // IDA itself reports sign changes at the step ends.
                }
                if young.binary_search(&s).is_ok() {
                    continue; // scanned below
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
            // The new end's rates are the next step's start rates.
            std::mem::swap(&mut self.rate, &mut self.rate_end);
            any
        };
        if suspicious {
            self.scanned += 1;
            return self.find(ida, t_lo, t_hi);
        }
        if young.is_empty() {
            return Ok(None);
        }
        let Some(of) = self.of_surface.as_ref() else { return self.find(ida, t_lo, t_hi) };
        let mut labels: Vec<u32> = young.iter().map(|&s| of[s]).collect();
        labels.sort_unstable();
        labels.dedup();
        self.scanned_partly += 1;
        self.only = Some((labels, young));
        let found = self.find(ida, t_lo, t_hi);
        self.only = None;
        found
    }

    /// Surfaces at time `t` on the interpolant, into `self.gtmp` (state into `self.y`, `self.yp`).
    fn eval(&mut self, ida: &mut Ida<Problem>, t: f64) -> Result<(), sundials_wrapper::Error> {
        // Surfaces may read derivatives (through substituted unknowns such as a capacitor's
        // current C·v̇): interpolate both.
        ida.dky(t, 0, &mut self.y)?;
        ida.dky(t, 1, &mut self.yp)?;
        let dae = &mut ida.problem_mut().dae;
        match &self.only {
            Some((labels, _)) => {
                for &l in labels {
                    dae.surface_values_of(l as usize, t, &self.y, &self.yp, &mut self.gtmp);
                }
            }
            None => dae.surface_values(t, &self.y, &self.yp, &mut self.gtmp),
        }
        Ok(())
    }

    fn g_at(&mut self, ida: &mut Ida<Problem>, t: f64, s: usize) -> Result<f64, sundials_wrapper::Error> {
        self.eval(ida, t)?;
        Ok(self.gtmp[s])
    }

    /// The earliest time in `(a, b]` at which the surfaces on IDA's interpolant have crossed:
    /// `before(g)` says they have not yet (true at `a`, false at `b`). Bisection to a few ulps of the time
    /// or at most `rounds` halvings (which decide alone when the bracket starts at t = 0, where
    /// the relative criterion never holds). Returns that time and whether it is a bisection point
    /// rather than `b` itself. `self.y`, `self.yp`, `self.gtmp` hold the last point evaluated,
    /// which need not be the one returned.
    fn bisect(
        &mut self,
        ida: &mut Ida<Problem>,
        mut a: f64,
        mut b: f64,
        rounds: usize,
        before: impl Fn(&[f64]) -> bool,
    ) -> Result<(f64, bool), sundials_wrapper::Error> {
        let mut moved = false;
        for _ in 0..rounds {
            if b - a <= 4.0 * f64::EPSILON * b.abs().max(1e-300) {
                break;
            }
            let c = 0.5 * (a + b);
            self.eval(ida, c)?;
            if before(&self.gtmp) {
                a = c;
            } else {
                b = c;
                moved = true;
            }
        }
        Ok((b, moved))
    }

    /// The first crossing strictly inside `(t_lo, t_hi)` of a surface whose signs at both ends
    /// agree: `(t, surface, direction)`, with `self.y`, `self.yp` the state there.
    pub(crate) fn find(
        &mut self,
        ida: &mut Ida<Problem>,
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
            self.eval(ida, t)?;
            self.g[k].copy_from_slice(&self.gtmp);
        }
        let nsurf = self.gtmp.len();
        let among: Vec<usize> = match &self.only {
            Some((_, surfaces)) => surfaces.clone(),
            None => (0..nsurf).collect(),
        };
        let mut best: Option<(f64, f64, usize)> = None; // (a, b, surface): sign change in [a, b]
        for s in among {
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
                bracket = self.hidden_crossing(ida, s, side, t_hi)?;
            }
            if let Some((a, b)) = bracket {
                if best.is_none_or(|(ba, _, _)| a < ba) {
                    best = Some((a, b, s));
                }
            }
        }
        let Some((a, b, s)) = best else { return Ok(None) };
        let side = self.g[0][s].signum();
        // Keep `a` on the original side.
        let (b, _) = self.bisect(ida, a, b, 60, |g| g[s] * side > 0.0)?;
        self.eval(ida, b)?;
        ida.dky(b, 1, &mut self.yp)?;
        let dir = if side < 0.0 { Direction::Rising } else { Direction::Falling };
        Ok(Some((b, s, dir)))
    }

    /// For surface `s` on the `side` of zero at every sample of the step: the sample closest to
    /// zero may sit next to a hidden crossing. Refines the extremum between its neighbours
    /// (clipped to the step) by golden-section search on the interpolant and returns a bracket
    /// `(sample before, point past zero)` if the extremum crosses.
    fn hidden_crossing(
        &mut self,
        ida: &mut Ida<Problem>,
        s: usize,
        side: f64,
        t_hi: f64,
    ) -> Result<Option<(f64, f64)>, sundials_wrapper::Error> {
        let m = Self::SAMPLES;
        let k = (0..=m).min_by(|&a, &b| (self.g[a][s] * side).total_cmp(&(self.g[b][s] * side)));
        // Only worth it when that sample is within about one sample-to-sample change of zero:
        // a smooth surface cannot overshoot its samples by more within one step.
        let near = k.is_some_and(|k| {
            let gk = self.g[k][s] * side;
            let dl = if k > 0 { (self.g[k - 1][s] - self.g[k][s]).abs() } else { 0.0 };
            let dr = if k < m { (self.g[k + 1][s] - self.g[k][s]).abs() } else { 0.0 };
            gk <= 2.0 * dl.max(dr)
        });
        let (Some(k), true) = (k, near) else { return Ok(None) };
        let (mut a, mut b) = (self.ts[k.saturating_sub(1)], self.ts[(k + 1).min(m)]);
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let mut c = b - phi * (b - a);
        let mut d = a + phi * (b - a);
        let mut fc = self.g_at(ida, c, s)? * side;
        let mut fd = self.g_at(ida, d, s)? * side;
        for _ in 0..40 {
            if fc.min(fd) <= 0.0 || (b - a) <= 1e-13 * t_hi.abs().max(1.0) {
                break;
            }
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - phi * (b - a);
                fc = self.g_at(ida, c, s)? * side;
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + phi * (b - a);
                fd = self.g_at(ida, d, s)? * side;
            }
        }
        let from = self.ts[k.saturating_sub(1)];
        Ok(if fc <= 0.0 {
            Some((from, c))
        } else if fd <= 0.0 {
            Some((from, d))
        } else {
            None
        })
    }
}

/// The weights of the rate at node `j` of the polynomial through the nodes `ts` (Lagrange form):
/// ṗ(t_j) = Σ_i g_i·L_i'(t_j), computed once for all surfaces.
fn weights(ts: &[f64], j: usize) -> [f64; Scan::HISTORY] {
    let k = ts.len();
    let mut w = [0.0f64; Scan::HISTORY];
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
}

/// Every surface's rate from the weights `w` of the history's nodes: `out[s] = Σ_i w_i·g_i[s]`,
/// summed node by node from −0.0 (as `Iterator::sum` of `f64` does, so that the rates are the
/// same to the last bit as summing surface by surface), one pass over each node's contiguous
/// values.
fn rates(w: &[f64; Scan::HISTORY], hist: &[Vec<f64>], out: &mut [f64]) {
    out.fill(-0.0);
    for (&wi, g) in w.iter().zip(hist) {
        for (o, &x) in out.iter_mut().zip(g) {
            *o += wi * x;
        }
    }
}
