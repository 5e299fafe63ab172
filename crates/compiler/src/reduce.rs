//! Substitution of explicit equations: an algebraic unknown `u` that an equation gives explicitly
//! (`r = ±u + f(others)`, such as `y = k·u`, `q = G·Δp`, a node's flow balance) is computed from
//! that equation in causal order inside the residual, instead of being solved for by IDA. IDA then
//! sees only the states and the algebraic unknowns of genuine loops ("tearing"), and its own work
//! per step — vector operations and the linear solve — shrinks with them.
//!
//! The reduced system has the same solutions as the full one. Its exact Jacobian comes from
//! forward-mode dual numbers pushed through the substitution chain, one pass per colour of a
//! greedy column colouring of the reduced sparsity pattern.

use kirchhoff_model::{Dual, Eval, Model, Scalar};

use crate::dae::{CompiledComponent, Csc, Dae, NodeSum, Origin, SlotRef};

/// Most reduced unknowns a substituted unknown may depend on (keeps the reduced Jacobian sparse).
const MAX_DEPENDENCE: usize = 12;

/// Largest system (unknowns after alias elimination) that substitution is tried on.
const MAX_UNKNOWNS: usize = 50_000;

/// Most colours of the reduced Jacobian; beyond, substitution is not worth it.
const MAX_COLOURS: usize = 48;

/// `f64` and [`Dual`] through one entry point.
pub(crate) trait Num: Scalar + Default {
    fn call(m: &dyn Model, e: &Eval<Self>, r: &mut [Self]);
}

impl Num for f64 {
    #[inline]
    fn call(m: &dyn Model, e: &Eval<f64>, r: &mut [f64]) {
        m.residuals_f64(e, r)
    }
}

impl Num for Dual {
    #[inline]
    fn call(m: &dyn Model, e: &Eval<Dual>, r: &mut [Dual]) {
        m.residuals_dual(e, r)
    }
}

/// Evaluates component `c` on the full unknowns `z`, `zp` into `r`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn eval_comp<S: Num>(
    c: &CompiledComponent,
    modes: &[i32],
    t: f64,
    z: &[S],
    zp: &[S],
    x: &mut [S],
    dx: &mut [S],
    r: &mut [S],
) {
    let ns = c.slots.len();
    for (k, s) in c.slots.iter().enumerate() {
        match *s {
            SlotRef::Var { idx, sign } => {
                x[k] = z[idx as usize] * sign;
                dx[k] = zp[idx as usize] * sign;
            }
            SlotRef::Const(v) => {
                x[k] = S::cst(v);
                dx[k] = S::cst(0.0);
            }
        }
    }
    let e = Eval::new(t, &x[..ns], &dx[..ns], &c.port_slot, c.var_base, &modes[c.mode0..c.mode0 + c.nmodes]);
    S::call(&*c.model, &e, &mut r[..c.neq]);
}

#[inline]
fn eval_sum<S: Num>(s: &NodeSum, z: &[S]) -> S {
    let mut acc = S::cst(0.0);
    for &(i, sg) in &s.terms {
        acc += z[i as usize] * sg;
    }
    acc
}

/// Where a substitution step's equation comes from.
#[derive(Clone, Copy, Debug)]
enum Src {
    Comp { comp: u32, j: u32 },
    Node { ns: u32 },
}

/// `z[u] = −r(z with z[u] = 0) / coef`, exact because `r` is affine in `z[u]` with slope `coef`.
#[derive(Clone, Copy, Debug)]
struct Step {
    u: u32,
    src: Src,
    row: u32,
    neg_inv_coef: f64,
}

/// Which substituted unknowns a caller needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Need {
    /// Every one (residual, events).
    All,
    /// Those the surfaces read.
    Surfaces,
    /// Those the outputs read.
    Outputs,
}

/// Scratch of one scalar type.
#[derive(Default)]
struct Work<S> {
    z: Vec<S>,
    zp: Vec<S>,
    rf: Vec<S>,
    x: Vec<S>,
    dx: Vec<S>,
    rc: Vec<S>,
}

impl<S: Num> Work<S> {
    fn new(full_n: usize, full_rows: usize, max_slots: usize, max_eq: usize) -> Self {
        Work {
            z: vec![S::default(); full_n],
            zp: vec![S::default(); full_n],
            rf: vec![S::default(); full_rows],
            x: vec![S::default(); max_slots],
            dx: vec![S::default(); max_slots],
            rc: vec![S::default(); max_eq],
        }
    }
}

/// A colour of the Jacobian: columns seeded together and the entries they yield.
struct Group {
    cols: Vec<u32>,
    /// (reduced row, reduced column, sparse value position).
    entries: Vec<(u32, u32, u32)>,
}

/// The substitution of a [`Dae`]: how reduced unknowns map to the full ones and in which order
/// the substituted unknowns are computed.
pub struct Elimination {
    /// Full index of each reduced unknown.
    pub keep: Vec<u32>,
    /// Full row of each reduced row.
    pub kept_rows: Vec<u32>,
    steps: Vec<Step>,
    /// The steps the surfaces need, in order, and those the outputs need.
    surface_steps: Vec<Step>,
    output_steps: Vec<Step>,
    comps_needed: Vec<u32>,
    sums_needed: Vec<u32>,
    groups: Vec<Group>,
    wf: Work<f64>,
    wd: Work<Dual>,
}

impl Elimination {
    /// Number of substituted unknowns.
    pub fn substituted(&self) -> usize {
        self.steps.len()
    }
}

/// Runs the substitution chain on `w.z` (kept entries already filled).
#[inline]
fn chain<S: Num>(
    steps: &[Step],
    comps: &[CompiledComponent],
    sums: &[NodeSum],
    modes: &[i32],
    t: f64,
    w: &mut Work<S>,
) {
    for st in steps {
        let u = st.u as usize;
        w.z[u] = S::cst(0.0);
        let r = match st.src {
            Src::Comp { comp, j } => {
                let c = &comps[comp as usize];
                eval_comp(c, modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                w.rc[j as usize]
            }
            Src::Node { ns } => eval_sum(&sums[ns as usize], &w.z),
        };
        w.z[u] = r * st.neg_inv_coef;
    }
}

impl Dae {
    /// Full unknowns `z`, `zp` (`f64`) for reduced `y`, `yp`, in the elimination's scratch.
    fn expand_f64(&mut self, t: f64, y: &[f64], yp: &[f64], need: Need) {
        let Some(el) = self.elim.as_deref_mut() else { return };
        for (i, &k) in el.keep.iter().enumerate() {
            el.wf.z[k as usize] = y[i];
            el.wf.zp[k as usize] = yp[i];
        }
        let steps = match need {
            Need::All => &el.steps,
            Need::Surfaces => &el.surface_steps,
            Need::Outputs => &el.output_steps,
        };
        chain(steps, &self.comps, &self.node_sums, &self.modes, t, &mut el.wf);
    }

    /// Takes the expanded full vectors out of the scratch (no allocation) to call a full-system
    /// method; [`Dae::put_back`] returns them.
    pub(crate) fn take_full(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        need: Need,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        self.elim.as_ref()?;
        self.expand_f64(t, y, yp, need);
        let el = self.elim.as_deref_mut()?;
        Some((std::mem::take(&mut el.wf.z), std::mem::take(&mut el.wf.zp)))
    }

    pub(crate) fn put_back(&mut self, z: Vec<f64>, zp: Vec<f64>) {
        if let Some(el) = self.elim.as_deref_mut() {
            el.wf.z = z;
            el.wf.zp = zp;
        }
    }

    /// Reduced residual.
    pub(crate) fn reduced_residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.expand_f64(t, y, yp, Need::All);
        let Some(el) = self.elim.as_deref_mut() else { return };
        let w = &mut el.wf;
        for &c in &el.comps_needed {
            let c = &self.comps[c as usize];
            eval_comp(c, &self.modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
            w.rf[c.row0..c.row0 + c.neq].copy_from_slice(&w.rc[..c.neq]);
        }
        for &s in &el.sums_needed {
            let s = &self.node_sums[s as usize];
            w.rf[s.row] = eval_sum(s, &w.z);
        }
        for (ri, &row) in el.kept_rows.iter().enumerate() {
            r[ri] = w.rf[row as usize];
        }
    }

    /// Reduced Jacobian entries `(row, col, sparse position, value)`.
    pub(crate) fn reduced_jacobian(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut put: impl FnMut(usize, usize, u32, f64),
    ) {
        let Some(el) = self.elim.as_deref_mut() else { return };
        let w = &mut el.wd;
        for (i, &k) in el.keep.iter().enumerate() {
            w.z[k as usize] = Dual::new(y[i], 0.0);
            w.zp[k as usize] = Dual::new(yp[i], 0.0);
        }
        for g in &el.groups {
            for &c in &g.cols {
                let k = el.keep[c as usize] as usize;
                w.z[k].d = 1.0;
                w.zp[k].d = cj;
            }
            chain(&el.steps, &self.comps, &self.node_sums, &self.modes, t, w);
            for &c in &el.comps_needed {
                let c = &self.comps[c as usize];
                eval_comp(c, &self.modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                w.rf[c.row0..c.row0 + c.neq].copy_from_slice(&w.rc[..c.neq]);
            }
            for &s in &el.sums_needed {
                let s = &self.node_sums[s as usize];
                w.rf[s.row] = eval_sum(s, &w.z);
            }
            for &(rr, col, pos) in &g.entries {
                put(rr as usize, col as usize, pos, w.rf[el.kept_rows[rr as usize] as usize].d);
            }
            for &c in &g.cols {
                let k = el.keep[c as usize] as usize;
                w.z[k].d = 0.0;
                w.zp[k].d = 0.0;
            }
        }
    }

    /// Substitutes every explicit equation it can (see the module documentation). `rows` is the
    /// structure of the full system: per row, `(unknown, in y, in ẏ)`.
    pub(crate) fn reduce(&mut self, rows: &[Vec<(u32, bool, bool)>]) {
        let n = self.n;
        let nrows = rows.len();
        // Above this size the substitution's set-up costs more compile time than it saves and
        // the models (long lines, big ladders) keep their sparse full form.
        if n == 0 || n > MAX_UNKNOWNS {
            return;
        }
        // Which comp/node each row belongs to.
        let mut src: Vec<Src> = vec![Src::Node { ns: 0 }; nrows];
        for (ci, c) in self.comps.iter().enumerate() {
            for j in 0..c.neq {
                src[c.row0 + j] = Src::Comp { comp: ci as u32, j: j as u32 };
            }
        }
        for (si, s) in self.node_sums.iter().enumerate() {
            src[s.row] = Src::Node { ns: si as u32 };
        }
        // Slopes of each row in each of its algebraic unknowns, checked constant at three points
        // and over the modes: `Some(c)` with |c| = 1, or `None`.
        let slope = self.explicit_slopes(rows, &src);

        // Greedy causal ordering with tearing.
        let mut known: Vec<bool> = self.differential.clone();
        let mut used = vec![false; nrows];
        let mut rows_of: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (j, row) in rows.iter().enumerate() {
            for &(u, _, _) in row {
                rows_of[u as usize].push(j as u32);
            }
        }
        let mut open: Vec<usize> =
            rows.iter().map(|r| r.iter().filter(|&&(u, _, _)| !known[u as usize]).count()).collect();
        let mut queue: Vec<usize> = (0..nrows).filter(|&j| open[j] == 1).collect();
        let mut steps: Vec<Step> = Vec::new();
        let mut is_kept = vec![true; n];
        let mut remaining = known.iter().filter(|&&k| !k).count();
        let mut next_tear = 0usize;
        // Dependence of each unknown on kept unknowns (full indices): a kept one on itself.
        let mut dep: Vec<Vec<u32>> = (0..n).map(|u| vec![u as u32]).collect();
        fn mark_known(
            u: usize,
            known: &mut [bool],
            open: &mut [usize],
            queue: &mut Vec<usize>,
            rows_of: &[Vec<u32>],
        ) {
            known[u] = true;
            for &r in &rows_of[u] {
                open[r as usize] -= 1;
                if open[r as usize] == 1 {
                    queue.push(r as usize);
                }
            }
        }
        while remaining > 0 {
            while let Some(j) = queue.pop() {
                if used[j] || open[j] != 1 {
                    continue;
                }
                let Some(k) = rows[j].iter().position(|&(u, _, _)| !known[u as usize]) else { continue };
                let u = rows[j][k].0 as usize;
                let Some(c) = slope[j][k] else { continue };
                // Substituting must not make the reduced Jacobian dense: a substituted unknown
                // may depend on at most MAX_DEPENDENCE reduced unknowns.
                let mut d: Vec<u32> = Vec::new();
                for &(v, _, _) in &rows[j] {
                    if v as usize != u {
                        d.extend_from_slice(&dep[v as usize]);
                    }
                }
                d.sort_unstable();
                d.dedup();
                if d.len() > MAX_DEPENDENCE {
                    continue;
                }
                dep[u] = d;
                used[j] = true;
                is_kept[u] = false;
                steps.push(Step { u: u as u32, src: src[j], row: j as u32, neg_inv_coef: -1.0 / c });
                remaining -= 1;
                mark_known(u, &mut known, &mut open, &mut queue, &rows_of);
            }
            if remaining == 0 {
                break;
            }
            // Stuck: keep (tear) an unknown. Small systems take the one in the most unused rows;
            // large ones the next in order, so that tearing stays linear in the model's size.
            let tear = if n <= 2000 {
                (0..n)
                    .filter(|&u| !known[u])
                    .max_by_key(|&u| rows_of[u].iter().filter(|&&r| !used[r as usize]).count())
                    .expect("an unknown remains")
            } else {
                while known[next_tear] {
                    next_tear += 1;
                }
                next_tear
            };
            remaining -= 1;
            mark_known(tear, &mut known, &mut open, &mut queue, &rows_of);
        }
        if steps.is_empty() || steps.len() == n {
            // Nothing to substitute, or nothing would be left for IDA (a purely algebraic model):
            // IDA needs at least one unknown, so such a model is solved whole.
            return;
        }
        let keep: Vec<u32> = (0..n as u32).filter(|&u| is_kept[u as usize]).collect();
        let mut red_of = vec![u32::MAX; n];
        for (i, &k) in keep.iter().enumerate() {
            red_of[k as usize] = i as u32;
        }
        let kept_rows: Vec<u32> = (0..nrows as u32).filter(|&j| !used[j as usize]).collect();
        // Dependence on reduced unknowns: map the kept full indices.
        for d in dep.iter_mut() {
            for v in d.iter_mut() {
                *v = red_of[*v as usize];
            }
        }
        let nred = keep.len();
        let mut cols: Vec<Vec<u32>> = vec![Vec::new(); nred];
        for (rr, &j) in kept_rows.iter().enumerate() {
            let mut d: Vec<u32> = Vec::new();
            for &(v, _, _) in &rows[j as usize] {
                d.extend_from_slice(&dep[v as usize]);
            }
            d.sort_unstable();
            d.dedup();
            for c in d {
                cols[c as usize].push(rr as u32);
            }
        }
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        for c in &mut cols {
            c.sort_unstable();
            row_idx.extend(c.iter().map(|&r| r as usize));
            col_ptr.push(row_idx.len());
        }
        // Greedy colouring: columns sharing a row get different colours.
        let mut rows_cols: Vec<Vec<u32>> = vec![Vec::new(); nred];
        for (c, rs) in cols.iter().enumerate() {
            for &r in rs {
                rows_cols[r as usize].push(c as u32);
            }
        }
        let mut colour = vec![u32::MAX; nred];
        let mut forbidden: Vec<usize> = Vec::new();
        let mut ncol = 0u32;
        for c in 0..nred {
            forbidden.clear();
            for &r in &cols[c] {
                for &o in &rows_cols[r as usize] {
                    if colour[o as usize] != u32::MAX {
                        forbidden.push(colour[o as usize] as usize);
                    }
                }
            }
            let mut k = 0u32;
            while forbidden.contains(&(k as usize)) {
                k += 1;
            }
            colour[c] = k;
            ncol = ncol.max(k + 1);
            if ncol as usize > MAX_COLOURS {
                // A dense row (a ground node shared by the whole model) would make every Jacobian
                // cost ~n residual passes: keep the full system, whose per-component seeding
                // handles dense rows.
                return;
            }
        }
        let mut groups: Vec<Group> =
            (0..ncol).map(|_| Group { cols: Vec::new(), entries: Vec::new() }).collect();
        for c in 0..nred {
            let g = &mut groups[colour[c] as usize];
            g.cols.push(c as u32);
            for (p, &r) in (col_ptr[c]..col_ptr[c + 1]).zip(&cols[c]) {
                g.entries.push((r, c as u32, p as u32));
            }
        }
        let comps_needed: Vec<u32> = (0..self.comps.len() as u32)
            .filter(|&c| {
                let c = &self.comps[c as usize];
                (c.row0..c.row0 + c.neq).any(|j| !used[j])
            })
            .collect();
        let sums_needed: Vec<u32> =
            (0..self.node_sums.len() as u32).filter(|&s| !used[self.node_sums[s as usize].row]).collect();
        // The steps that surfaces and outputs need: the backward closure from the unknowns they read.
        let closure = |wanted: &mut Vec<bool>| -> Vec<Step> {
            let mut picked = Vec::new();
            for st in steps.iter().rev() {
                if wanted[st.u as usize] {
                    picked.push(*st);
                    for &(v, _, _) in &rows[st.row as usize] {
                        wanted[v as usize] = true;
                    }
                }
            }
            picked.reverse();
            picked
        };
        let mut wanted = vec![false; n];
        for c in self.comps.iter().filter(|c| c.nsurf > 0) {
            for s in &c.slots {
                if let SlotRef::Var { idx, .. } = s {
                    wanted[*idx as usize] = true;
                }
            }
        }
        let surface_steps = closure(&mut wanted);
        let mut wanted = vec![false; n];
        for o in &self.outputs {
            if let SlotRef::Var { idx, .. } = o.slot {
                wanted[idx as usize] = true;
            }
        }
        let output_steps = closure(&mut wanted);
        let max_slots = self.max_slots();
        let max_eq = self.comps.iter().map(|c| c.neq).max().unwrap_or(0);
        let el = Elimination {
            surface_steps,
            output_steps,
            keep: keep.clone(),
            kept_rows,
            steps,
            comps_needed,
            sums_needed,
            groups,
            wf: Work::new(n, nrows, max_slots, max_eq),
            wd: Work::new(n, nrows, max_slots, max_eq),
        };
        // The reduced system replaces the full one in the public fields.
        let pick = |v: &Vec<String>| keep.iter().map(|&k| v[k as usize].clone()).collect::<Vec<_>>();
        self.names = pick(&self.names);
        self.units = pick(&self.units);
        self.differential = keep.iter().map(|&k| self.differential[k as usize]).collect();
        self.y0 = keep.iter().map(|&k| self.y0[k as usize]).collect();
        self.fixed = keep.iter().map(|&k| self.fixed[k as usize]).collect();
        self.pattern = Csc { col_ptr, row_idx };
        self.stats.substituted = el.substituted();
        self.stats.algebraic = nred - self.stats.differential;
        self.stats.nnz = self.pattern.row_idx.len();
        self.n = nred;
        // Keep the full starts: substituted unknowns get their values from the chain, but a guess
        // for them was only a guess.
        self.elim = Some(Box::new(el));
    }

    /// For every row and each of its unknowns: `Some(slope)` when the row is affine in that
    /// unknown with slope ±1 (checked with dual numbers at three points in every mode combination),
    /// and the unknown is algebraic.
    fn explicit_slopes(&mut self, rows: &[Vec<(u32, bool, bool)>], src: &[Src]) -> Vec<Vec<Option<f64>>> {
        let n = self.n;
        let mut out: Vec<Vec<Option<f64>>> = rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|&(u, in_y, in_yp)| {
                        (in_y && !in_yp && !self.differential[u as usize]).then_some(f64::NAN)
                    })
                    .collect()
            })
            .collect();
        // Node sums: the slopes are the terms' signs.
        for (j, row) in rows.iter().enumerate() {
            if let Src::Node { ns } = src[j] {
                let s = &self.node_sums[ns as usize];
                for (k, &(u, _, _)) in row.iter().enumerate() {
                    if out[j][k].is_some() {
                        let c = s.terms.iter().find(|t| t.0 == u).map_or(0.0, |t| t.1);
                        out[j][k] = (c.abs() == 1.0).then_some(c);
                    }
                }
            }
        }
        let max_slots = self.max_slots();
        let max_eq = self.comps.iter().map(|c| c.neq).max().unwrap_or(0);
        let mut w: Work<Dual> = Work::new(n, rows.len(), max_slots, max_eq);
        let mut rng = 0x2545_F491_4F6C_DD1Du64;
        let mut rand = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let saved_modes = self.modes.clone();
        for (ci, c) in self.comps.iter().enumerate() {
            if c.neq == 0 {
                continue;
            }
            let values: Vec<Vec<i32>> = (0..c.nmodes).map(|m| c.model.mode_values(m)).collect();
            let combos: usize = values.iter().map(|v| v.len().max(1)).product::<usize>().min(16);
            for combo in 0..combos {
                let mut rest = combo;
                for (m, vals) in values.iter().enumerate() {
                    let l = vals.len().max(1);
                    self.modes[c.mode0 + m] = vals.get(rest % l).copied().unwrap_or(0);
                    rest /= l;
                }
                for _point in 0..3 {
                    for &s in &c.slots {
                        if let SlotRef::Var { idx, .. } = s {
                            let y0 = self.y0[idx as usize];
                            w.z[idx as usize] = Dual::new(y0 + 0.05 * rand() * (y0.abs() + 1e-3), 0.0);
                            w.zp[idx as usize] = Dual::new(0.05 * rand() * (y0.abs() + 1e-3), 0.0);
                        }
                    }
                    for j in 0..c.neq {
                        let row = c.row0 + j;
                        for k in 0..rows[row].len() {
                            let prev = out[row][k];
                            if prev.is_none() {
                                continue;
                            }
                            let u = rows[row][k].0 as usize;
                            w.z[u].d = 1.0;
                            eval_comp(c, &self.modes, 0.0, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                            w.z[u].d = 0.0;
                            let d = w.rc[j].d;
                            out[row][k] = match prev {
                                Some(p) if p.is_nan() && (d.abs() - 1.0).abs() < 1e-12 => Some(d),
                                Some(p) if p == d => Some(d),
                                _ => None,
                            };
                        }
                    }
                }
            }
            let _ = ci;
            self.modes[c.mode0..c.mode0 + c.nmodes]
                .copy_from_slice(&saved_modes[c.mode0..c.mode0 + c.nmodes]);
        }
        out.into_iter().map(|r| r.into_iter().map(|s| s.filter(|v| !v.is_nan())).collect()).collect()
    }

    /// Full row of reduced row `row`.
    pub(crate) fn full_row(&self, row: usize) -> usize {
        self.elim.as_ref().map_or(row, |e| e.kept_rows[row] as usize)
    }

    /// Describes the origin of full row `row`.
    pub(crate) fn origin_text(&self, row: usize) -> String {
        match &self.origins[row] {
            Origin::Component { comp, what } => {
                let c = &self.comps[*comp];
                format!("{} `{}` ({what})", c.type_name, c.name)
            }
            Origin::Node { ports } => format!("the flow balance of node {ports}"),
        }
    }
}
