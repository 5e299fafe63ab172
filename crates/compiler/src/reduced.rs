//! The reduced system's runtime: IDA's unknowns are the states and the torn algebraic unknowns;
//! every substituted unknown is computed inside the residual by a compiled chain of operations
//! (see [`crate::reduce`] for how the chain is found). The exact Jacobian comes from
//! forward-mode dual numbers pushed through the chain, one pass per [`DualV::LANES`] colours of
//! a greedy column colouring of the reduced pattern.
//!
//! Contract: [`Reduced`] implements [`Form`]; the chains and tables it holds are fixed at compile
//! time, its scratch persists between evaluations (so that constants are written once), and no
//! evaluation allocates.

use kirchhoff_model::{Dual, DualV, Eval, Model, Scalar};

use crate::dae::{CompiledComponent, NodeSum, SlotRef};
use crate::form::{Form, Need};
use crate::full::Full;
use crate::reduce::Stretch;
use crate::structure::Rows;
use crate::subsystems::Subsystems;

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

impl Num for DualV {
    #[inline]
    fn call(m: &dyn Model, e: &Eval<DualV>, r: &mut [DualV]) {
        m.residuals_dualv(e, r)
    }
}

#[inline]
pub(crate) fn eval_sum<S: Num>(s: &NodeSum, z: &[S]) -> S {
    let mut acc = S::cst(0.0);
    for &(i, sg) in &s.terms {
        acc += z[i as usize] * sg;
    }
    acc
}

/// One operation of a compiled substitution chain (see [`schedule`]).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Op {
    /// Evaluate component `comp` into its rows of the full residual scratch.
    Eval(u32),
    /// `z[u] = rf[row] · nic`: the row's component was last evaluated with `z[u] = 0` and the
    /// row's other unknowns final.
    FromRow { u: u32, row: u32, nic: f64 },
    /// `z[u] = (node sum with z[u] = 0) · nic`.
    FromNode { u: u32, ns: u32, nic: f64 },
    /// `rf[row] = node sum` for a node row that stays in the reduced system.
    NodeRow(u32),
    /// `z[u] = z[from] + c`, `zp[u] = zp[from]` (a merged state).
    FromOffset { u: u32, from: u32, c: f64 },
    /// `z[u] = (affine row with z[u] = 0) · nic`.
    FromLin { u: u32, l: u32, nic: f64 },
    /// `rf[row] = affine row` for a kept affine row.
    LinRow { row: u32, l: u32 },
}

/// A substitution chain compiled for one caller: the unknowns it assigns (zeroed before it runs,
/// which is what the affine substitution needs) and its operations in order. A component
/// evaluation serves every later row of that component whose unknowns have not changed since.
#[derive(Default)]
pub(crate) struct Chain {
    /// Values of the assigned unknowns before the operations: zero, or the value of a constant.
    pub(crate) init: Vec<(u32, f64)>,
    pub(crate) ops: Vec<Op>,
}

/// Scratch of one scalar type.
#[derive(Default)]
pub(crate) struct Work<S> {
    pub(crate) z: Vec<S>,
    pub(crate) zp: Vec<S>,
    pub(crate) rf: Vec<S>,
    pub(crate) x: Vec<S>,
    pub(crate) dx: Vec<S>,
    pub(crate) rc: Vec<S>,
    /// Every component's local slots, kept between evaluations (see [`Gather`]).
    xs: Vec<S>,
    dxs: Vec<S>,
}

/// How the chain fills one component's slots, which live in [`Work::xs`] and [`Work::dxs`] from
/// `off` on and persist between evaluations: constants are written once, values of unknowns on
/// every evaluation, and derivatives only of the unknowns whose derivative the component's rows
/// read (the others stay zero).
/// The value entries are `terms[v0..v1]` and the derivative entries `terms[v1..d1]` of
/// [`Gathers::terms`], `(slot, unknown, sign)`.
#[derive(Clone, Copy)]
struct Gather {
    off: u32,
    v0: u32,
    v1: u32,
    d1: u32,
}

/// Every component's [`Gather`], with all entries in one array (locality in large models).
pub(crate) struct Gathers {
    of: Vec<Gather>,
    terms: Vec<(u16, u32, f64)>,
}

/// The gathers of all components, and the slot buffers' initial contents.
pub(crate) fn gathers(comps: &[CompiledComponent], rows: &Rows<(u32, bool, bool)>) -> (Gathers, Vec<f64>) {
    let mut of = Vec::with_capacity(comps.len());
    let mut terms = Vec::new();
    let mut init = Vec::new();
    let mut ders = Vec::new();
    for c in comps {
        let off = init.len() as u32;
        let v0 = terms.len() as u32;
        ders.clear();
        for (k, s) in c.slots.iter().enumerate() {
            match *s {
                SlotRef::Var { idx, sign } => {
                    init.push(0.0);
                    terms.push((k as u16, idx, sign));
                    let read =
                        (c.row0..c.row0 + c.neq).any(|j| rows[j].iter().any(|&(u, _, d)| d && u == idx));
                    if read {
                        ders.push((k as u16, idx, sign));
                    }
                }
                SlotRef::Const(v) => init.push(v),
            }
        }
        let v1 = terms.len() as u32;
        terms.extend_from_slice(&ders);
        of.push(Gather { off, v0, v1, d1: terms.len() as u32 });
    }
    (Gathers { of, terms }, init)
}

/// Every affine row, with all terms in one array: row `l`'s value terms are
/// `terms[a..b]` and its rate terms `terms[b..c]` for `spans[l] = (a, b, c, c0)`.
pub(crate) struct LinTable {
    spans: Vec<(u32, u32, u32, f64)>,
    terms: Vec<(u32, f64)>,
}

impl LinTable {
    pub(crate) fn new(lins: &[Lin]) -> Self {
        let mut spans = Vec::with_capacity(lins.len());
        let mut terms = Vec::new();
        for l in lins {
            let a = terms.len() as u32;
            terms.extend_from_slice(&l.terms);
            let b = terms.len() as u32;
            terms.extend_from_slice(&l.dterms);
            spans.push((a, b, terms.len() as u32, l.c0));
        }
        LinTable { spans, terms }
    }

    #[inline]
    fn eval<S: Num>(&self, l: u32, z: &[S], zp: &[S]) -> S {
        let (a, b, c, c0) = self.spans[l as usize];
        let mut acc = S::cst(c0);
        for &(i, k) in &self.terms[a as usize..b as usize] {
            acc += z[i as usize] * k;
        }
        for &(i, k) in &self.terms[b as usize..c as usize] {
            acc += zp[i as usize] * k;
        }
        acc
    }
}

impl<S: Num> Work<S> {
    pub(crate) fn new(full_n: usize, full_rows: usize, max_slots: usize, max_eq: usize) -> Self {
        Work {
            z: vec![S::default(); full_n],
            zp: vec![S::default(); full_n],
            rf: vec![S::default(); full_rows],
            x: vec![S::default(); max_slots],
            dx: vec![S::default(); max_slots],
            rc: vec![S::default(); max_eq],
            xs: Vec::new(),
            dxs: Vec::new(),
        }
    }

    /// Sets up the persistent slot buffers from their initial values.
    pub(crate) fn with_slots(mut self, init: &[f64]) -> Self {
        self.xs = init.iter().map(|&v| S::cst(v)).collect();
        self.dxs = vec![S::cst(0.0); init.len()];
        self
    }
}

/// A colour of the Jacobian: columns seeded together and the entries they yield.
pub(crate) struct Group {
    pub(crate) cols: Vec<u32>,
    /// (reduced row, reduced column, sparse value position).
    pub(crate) entries: Vec<(u32, u32, u32)>,
}

/// A component's residual row that is affine in its unknowns and their derivatives with
/// coefficients constant in time and in every mode (a gain, a sum, a motor's voltage equation,
/// Newton's law of a mass): evaluated as a sparse dot product instead of through the component.
#[derive(Clone, Debug)]
pub(crate) struct Lin {
    pub(crate) terms: Vec<(u32, f64)>,
    pub(crate) dterms: Vec<(u32, f64)>,
    pub(crate) c0: f64,
}

/// The reduced form of a compiled model: how IDA's unknowns map to the full ones and in which
/// order the substituted unknowns are computed.
pub(crate) struct Reduced {
    /// Full index of each reduced unknown.
    pub(crate) keep: Vec<u32>,
    /// Reduced index of each full unknown, `u32::MAX` where substituted.
    pub(crate) red_of: Vec<u32>,
    /// Full row of each reduced row.
    pub(crate) kept_rows: Vec<u32>,
    /// Number of substituted unknowns.
    pub(crate) nsub: usize,
    /// The residual's chain (every substitution, then the kept rows), the surfaces' and the
    /// outputs' (only the substitutions they read).
    pub(crate) all: Chain,
    pub(crate) surfaces: Chain,
    pub(crate) outputs: Chain,
    /// The independent subsystems, and each one's stretch of the residual's and the surfaces'
    /// chains and its surface components (see [`crate::subsystems`]).
    pub(crate) subs: Subsystems,
    pub(crate) all_stretches: Vec<Stretch>,
    pub(crate) surface_stretches: Vec<Stretch>,
    pub(crate) surface_comps_of: Vec<Vec<u32>>,
    /// Whether the outputs' chain reads derivatives.
    pub(crate) outputs_read_yp: bool,
    /// Rows dropped by merging states, each with the row of the state it follows (the two rows
    /// have equal residuals).
    pub(crate) merged_rows: Vec<(u32, u32)>,
    pub(crate) groups: Vec<Group>,
    pub(crate) gathers: Gathers,
    /// Components with surfaces.
    pub(crate) surface_comps: Vec<u32>,
    pub(crate) lins: LinTable,
    pub(crate) wf: Work<f64>,
    pub(crate) wd: Work<DualV>,
}

impl Reduced {
    /// Component evaluations per run of the residual's chain (a measure of its cost).
    pub(crate) fn evaluations(&self) -> usize {
        self.all.ops.iter().filter(|o| matches!(o, Op::Eval(_))).count()
    }

    /// The full unknowns in the `f64` scratch for IDA's `y`, `ẏ`, with what `need` names computed.
    fn expand_f64(&mut self, full: &Full, t: f64, y: &[f64], yp: &[f64], need: Need) {
        for (i, &k) in self.keep.iter().enumerate() {
            self.wf.z[k as usize] = y[i];
            self.wf.zp[k as usize] = yp[i];
        }
        let ch = match need {
            Need::All => &self.all,
            Need::Surfaces => &self.surfaces,
            Need::Outputs => &self.outputs,
        };
        run(ch, &full.comps, &self.gathers, &self.lins, &full.node_sums, &full.modes, t, &mut self.wf);
    }

    /// Reduced Jacobian entries `(row, col, sparse position, value)`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn jacobian(
        &mut self,
        full: &Full,
        t: f64,
        cy: f64,
        cyp: f64,
        y: &[f64],
        yp: &[f64],
        mut put: impl FnMut(usize, usize, u32, f64),
    ) {
        let w = &mut self.wd;
        for (i, &k) in self.keep.iter().enumerate() {
            w.z[k as usize] = DualV::cst(y[i]);
            w.zp[k as usize] = DualV::cst(yp[i]);
        }
        // Up to `DualV::LANES` colours per pass through the chain, one lane each.
        for chunk in self.groups.chunks(DualV::LANES) {
            for (lane, g) in chunk.iter().enumerate() {
                for &c in &g.cols {
                    let k = self.keep[c as usize] as usize;
                    w.z[k].d[lane] = cy;
                    w.zp[k].d[lane] = cyp;
                }
            }
            run(&self.all, &full.comps, &self.gathers, &self.lins, &full.node_sums, &full.modes, t, w);
            for (lane, g) in chunk.iter().enumerate() {
                for &(rr, col, pos) in &g.entries {
                    put(rr as usize, col as usize, pos, w.rf[self.kept_rows[rr as usize] as usize].d[lane]);
                }
                for &c in &g.cols {
                    let k = self.keep[c as usize] as usize;
                    w.z[k].d[lane] = 0.0;
                    w.zp[k].d[lane] = 0.0;
                }
            }
        }
    }
}

impl Form for Reduced {
    fn expand<'a>(
        &'a mut self,
        full: &Full,
        t: f64,
        y: &'a [f64],
        yp: &'a [f64],
        need: Need,
    ) -> (&'a [f64], &'a [f64]) {
        self.expand_f64(full, t, y, yp, need);
        (&self.wf.z, &self.wf.zp)
    }

    fn residual(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.expand_f64(full, t, y, yp, Need::All);
        for (ri, &row) in self.kept_rows.iter().enumerate() {
            r[ri] = self.wf.rf[row as usize];
        }
    }

    fn jacobian_sparse(
        &mut self,
        full: &mut Full,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        values: &mut [f64],
    ) {
        self.jacobian(full, t, 1.0, cj, y, yp, |_, _, pos, v| values[pos as usize] += v);
    }

    fn jacobian_dense(
        &mut self,
        full: &mut Full,
        t: f64,
        cy: f64,
        cyp: f64,
        y: &[f64],
        yp: &[f64],
        set: &mut dyn FnMut(usize, usize, f64),
    ) {
        self.jacobian(full, t, cy, cyp, y, yp, |r, c, _, v| set(r, c, v));
    }

    /// The surfaces' chain, then each surface component on the slots its surfaces read (the
    /// others keep whatever the last evaluation left).
    fn surfaces(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        self.expand_f64(full, t, y, yp, Need::Surfaces);
        surface_components(&self.surface_comps, full, &self.gathers, t, &mut self.wf, g);
    }

    fn subsystems(&self) -> Option<&Subsystems> {
        Some(&self.subs)
    }

    fn expand_of<'a>(
        &'a mut self,
        full: &Full,
        s: usize,
        t: f64,
        y: &'a [f64],
        yp: &'a [f64],
    ) -> (&'a [f64], &'a [f64]) {
        fill_kept(self.subs.unknowns(s), &self.keep, y, yp, &mut self.wf);
        let p = Parts::of(full, &self.gathers, &self.lins);
        run_stretch(&self.all, self.all_stretches[s], &p, t, &mut self.wf);
        (&self.wf.z, &self.wf.zp)
    }

    fn expanded(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.wf.z, &self.wf.zp))
    }

    fn residual_of(&mut self, full: &mut Full, s: usize, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.expand_of(full, s, t, y, yp);
        for &ri in self.subs.rows(s) {
            r[ri as usize] = self.wf.rf[self.kept_rows[ri as usize] as usize];
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn consistency_block(
        &mut self,
        full: &mut Full,
        s: usize,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rate: &[bool],
        set: &mut dyn FnMut(usize, usize, f64),
    ) {
        let w = &mut self.wd;
        let cols = self.subs.unknowns(s);
        fill_kept(cols, &self.keep, y, yp, w);
        let p = Parts::of(full, &self.gathers, &self.lins);
        // A state's column is ∂F/∂ẏ, an algebraic unknown's ∂F/∂y: one lane per column.
        for chunk in cols.chunks(DualV::LANES) {
            for (lane, &c) in chunk.iter().enumerate() {
                let k = self.keep[c as usize] as usize;
                if rate[c as usize] {
                    w.zp[k].d[lane] = 1.0;
                } else {
                    w.z[k].d[lane] = 1.0;
                }
            }
            run_stretch(&self.all, self.all_stretches[s], &p, t, w);
            for &ri in self.subs.rows(s) {
                let v = &w.rf[self.kept_rows[ri as usize] as usize];
                for (lane, &c) in chunk.iter().enumerate() {
                    if v.d[lane] != 0.0 {
                        set(ri as usize, c as usize, v.d[lane]);
                    }
                }
            }
            for &c in chunk {
                let k = self.keep[c as usize] as usize;
                w.z[k].d = [0.0; DualV::LANES];
                w.zp[k].d = [0.0; DualV::LANES];
            }
        }
    }

    fn surfaces_of(&mut self, full: &mut Full, s: usize, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        fill_kept(self.subs.unknowns(s), &self.keep, y, yp, &mut self.wf);
        let p = Parts::of(full, &self.gathers, &self.lins);
        run_stretch(&self.surfaces, self.surface_stretches[s], &p, t, &mut self.wf);
        surface_components(&self.surface_comps_of[s], full, &self.gathers, t, &mut self.wf, g);
    }

    /// One pass of the outputs' chain per [`DualV::LANES`] columns for `∂/∂y`, one for `∂/∂ẏ`.
    fn outputs_jacobian(
        &mut self,
        full: &Full,
        t: f64,
        y: &[f64],
        yp: &[f64],
        wanted: &[usize],
        put: &mut dyn FnMut(usize, usize, f64, f64),
    ) {
        let w = &mut self.wd;
        for (i, &k) in self.keep.iter().enumerate() {
            w.z[k as usize] = DualV::cst(y[i]);
            w.zp[k as usize] = DualV::cst(yp[i]);
        }
        let nred = self.keep.len();
        let mut dy = vec![[0.0; DualV::LANES]; wanted.len()];
        for c0 in (0..nred).step_by(DualV::LANES) {
            let cols = c0..(c0 + DualV::LANES).min(nred);
            for wrt_rate in [false, true] {
                for (lane, c) in cols.clone().enumerate() {
                    let k = self.keep[c] as usize;
                    if wrt_rate {
                        w.zp[k].d[lane] = 1.0;
                    } else {
                        w.z[k].d[lane] = 1.0;
                    }
                }
                run(
                    &self.outputs,
                    &full.comps,
                    &self.gathers,
                    &self.lins,
                    &full.node_sums,
                    &full.modes,
                    t,
                    w,
                );
                for (j, &u) in wanted.iter().enumerate() {
                    for (lane, c) in cols.clone().enumerate() {
                        let d = w.z[u].d[lane];
                        if !wrt_rate {
                            dy[j][lane] = d;
                        } else if d != 0.0 || dy[j][lane] != 0.0 {
                            put(j, c, dy[j][lane], d);
                        }
                    }
                }
                for (lane, c) in cols.clone().enumerate() {
                    let k = self.keep[c] as usize;
                    w.z[k].d[lane] = 0.0;
                    w.zp[k].d[lane] = 0.0;
                }
            }
        }
    }

    fn full_row(&self, row: usize) -> usize {
        self.kept_rows[row] as usize
    }

    fn reduced_index(&self, u: usize) -> Option<usize> {
        let r = self.red_of[u];
        (r != u32::MAX).then_some(r as usize)
    }

    fn outputs_read_derivatives(&self) -> bool {
        self.outputs_read_yp
    }

    fn residual_timed(
        &mut self,
        full: &mut Full,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
        costs: &mut crate::profile::ResidualCosts,
    ) {
        crate::profile::reduced_residual_timed(self, full, t, y, yp, r, costs);
    }

    fn affine_rows(&self) -> usize {
        crate::profile::affine_rows(self)
    }

    fn merged(&self) -> Vec<(usize, usize)> {
        crate::profile::merged(self)
    }

    #[cfg(test)]
    fn as_reduced(&self) -> Option<&Reduced> {
        Some(self)
    }
}

/// Each surface component of `comps` on the slots its surfaces read, from the expanded values in
/// `w` (the other slots keep whatever the last evaluation left), into its entries of `g`.
fn surface_components(
    comps: &[u32],
    full: &Full,
    gathers: &Gathers,
    t: f64,
    w: &mut Work<f64>,
    g: &mut [f64],
) {
    for &ci in comps {
        let c = &full.comps[ci as usize];
        let off = gathers.of[ci as usize].off as usize;
        let ns = c.slots.len();
        for &k in &c.surface_slots {
            if let SlotRef::Var { idx, sign } = c.slots[k as usize] {
                w.xs[off + k as usize] = w.z[idx as usize] * sign;
                w.dxs[off + k as usize] = w.zp[idx as usize] * sign;
            }
        }
        let e = Eval::new(
            t,
            &w.xs[off..off + ns],
            &w.dxs[off..off + ns],
            &c.port_slot,
            c.var_base,
            &full.modes[c.mode0..c.mode0 + c.nmodes],
        );
        c.model.surfaces_f64(&e, &mut g[c.surf0..c.surf0 + c.nsurf]);
    }
}

/// The model's parts a chain's operations read, fixed while the chain runs.
pub(crate) struct Parts<'a> {
    pub(crate) comps: &'a [CompiledComponent],
    pub(crate) gathers: &'a Gathers,
    pub(crate) lins: &'a LinTable,
    pub(crate) sums: &'a [NodeSum],
    pub(crate) modes: &'a [i32],
}

impl<'a> Parts<'a> {
    /// The parts of `full` and the reduced form's tables.
    fn of(full: &'a Full, gathers: &'a Gathers, lins: &'a LinTable) -> Self {
        Parts { comps: &full.comps, gathers, lins, sums: &full.node_sums, modes: &full.modes }
    }
}

/// IDA's `y`, `ẏ` of the reduced unknowns `unknowns` into their full entries of `w` (constant
/// scalars: a dual number's derivative lanes zero).
fn fill_kept<S: Num>(unknowns: &[u32], keep: &[u32], y: &[f64], yp: &[f64], w: &mut Work<S>) {
    for &i in unknowns {
        let k = keep[i as usize] as usize;
        w.z[k] = S::cst(y[i as usize]);
        w.zp[k] = S::cst(yp[i as usize]);
    }
}

/// Runs a compiled chain on `w.z` (kept entries already filled).
#[inline]
#[allow(clippy::too_many_arguments)]
fn run<S: Num>(
    ch: &Chain,
    comps: &[CompiledComponent],
    gathers: &Gathers,
    lins: &LinTable,
    sums: &[NodeSum],
    modes: &[i32],
    t: f64,
    w: &mut Work<S>,
) {
    for &(u, v) in &ch.init {
        w.z[u as usize] = S::cst(v);
    }
    let parts = Parts { comps, gathers, lins, sums, modes };
    for op in &ch.ops {
        apply(*op, &parts, t, w);
    }
}

/// Runs one subsystem's stretch `st` of a compiled chain (its unknowns' kept entries already
/// filled): what [`run`] computes for that subsystem, and nothing else.
#[inline]
fn run_stretch<S: Num>(ch: &Chain, st: Stretch, p: &Parts, t: f64, w: &mut Work<S>) {
    for &(u, v) in &ch.init[st.init.0 as usize..st.init.1 as usize] {
        w.z[u as usize] = S::cst(v);
    }
    for op in &ch.ops[st.ops.0 as usize..st.ops.1 as usize] {
        apply(*op, p, t, w);
    }
}

/// One operation of a chain on the scratch `w`.
#[inline(always)]
pub(crate) fn apply<S: Num>(op: Op, p: &Parts, t: f64, w: &mut Work<S>) {
    match op {
        Op::Eval(comp) => {
            let c = &p.comps[comp as usize];
            let g = p.gathers.of[comp as usize];
            let ns = c.slots.len();
            let x = &mut w.xs[g.off as usize..g.off as usize + ns];
            for &(k, idx, sign) in &p.gathers.terms[g.v0 as usize..g.v1 as usize] {
                x[k as usize] = w.z[idx as usize] * sign;
            }
            let dx = &mut w.dxs[g.off as usize..g.off as usize + ns];
            for &(k, idx, sign) in &p.gathers.terms[g.v1 as usize..g.d1 as usize] {
                dx[k as usize] = w.zp[idx as usize] * sign;
            }
            let e = Eval::new(
                t,
                &w.xs[g.off as usize..g.off as usize + ns],
                &w.dxs[g.off as usize..g.off as usize + ns],
                &c.port_slot,
                c.var_base,
                &p.modes[c.mode0..c.mode0 + c.nmodes],
            );
            S::call(&*c.model, &e, &mut w.rf[c.row0..c.row0 + c.neq]);
        }
        Op::FromRow { u, row, nic } => w.z[u as usize] = w.rf[row as usize] * nic,
        Op::FromNode { u, ns, nic } => w.z[u as usize] = eval_sum(&p.sums[ns as usize], &w.z) * nic,
        Op::NodeRow(ns) => {
            let s = &p.sums[ns as usize];
            w.rf[s.row] = eval_sum(s, &w.z);
        }
        Op::FromOffset { u, from, c } => {
            w.z[u as usize] = w.z[from as usize] + c;
            w.zp[u as usize] = w.zp[from as usize];
        }
        Op::FromLin { u, l, nic } => w.z[u as usize] = p.lins.eval(l, &w.z, &w.zp) * nic,
        Op::LinRow { row, l } => w.rf[row as usize] = p.lins.eval(l, &w.z, &w.zp),
    }
}
