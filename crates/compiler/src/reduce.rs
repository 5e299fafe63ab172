//! Substitution of explicit equations: an algebraic unknown `u` that an equation gives explicitly
//! (`r = ±u + f(others)`, such as `y = k·u`, `q = G·Δp`, a node's flow balance) is computed from
//! that equation in causal order inside the residual, instead of being solved for by IDA. IDA then
//! sees only the states and the algebraic unknowns of genuine loops ("tearing"), and its own work
//! per step — vector operations and the linear solve — shrinks with them.
//!
//! The reduced system has the same solutions as the full one. Its exact Jacobian comes from
//! forward-mode dual numbers pushed through the substitution chain, one pass per colour of a
//! greedy column colouring of the reduced sparsity pattern.

use std::ops::ControlFlow;

use kirchhoff_model::{Dual, DualV, Eval, Model, Scalar};

use crate::dae::{CompiledComponent, Csc, Dae, NodeSum, SlotRef};
use crate::modes::decode_modes;
use crate::structure::Rows;
use crate::union_find::UnionFind;

/// Most reduced unknowns a substituted unknown may depend on (keeps the reduced Jacobian sparse).
const MAX_DEPENDENCE: usize = 12;

/// Largest system (unknowns after alias elimination) that substitution is tried on.
const MAX_UNKNOWNS: usize = 50_000;

/// Most mode combinations of one component that the analyses below try; a component with more is
/// left to IDA as it is (its rows are neither substituted, merged nor made dot products).
const MAX_COMBOS: usize = 4096;

/// All mode combinations of a component, or `None` beyond [`MAX_COMBOS`].
fn mode_combos(values: &[Vec<i32>]) -> Option<usize> {
    values.iter().try_fold(1usize, |acc, v| acc.checked_mul(v.len().max(1))).filter(|&n| n <= MAX_COMBOS)
}

/// Calls `f(modes)` with component `c`'s modes set to each of their combinations in turn (the
/// first mode fastest; the other components' modes as they are) until `f` breaks, then puts
/// `c`'s modes back. `None`, without calling `f`, when `c` has more than [`MAX_COMBOS`]
/// combinations. The row analyses below probe components numerically this way.
fn for_each_mode_combo(
    c: &CompiledComponent,
    modes: &mut [i32],
    mut f: impl FnMut(&[i32]) -> ControlFlow<()>,
) -> Option<()> {
    let values: Vec<Vec<i32>> = (0..c.nmodes).map(|m| c.model.mode_values(m)).collect();
    let combos = mode_combos(&values)?;
    let own = c.mode0..c.mode0 + c.nmodes;
    let saved = modes[own.clone()].to_vec();
    for combo in 0..combos {
        decode_modes(&values, combo, &mut modes[own.clone()]);
        if f(modes).is_break() {
            break;
        }
    }
    modes[own].copy_from_slice(&saved);
    Some(())
}

/// Most colours of the reduced Jacobian; beyond, substitution is not worth it.
const MAX_COLOURS: usize = 48;

/// Sets the unknowns of component `c` in `w` to a random point around the starts `y0`: values
/// `y0 ± rel·(|y0| + abs)` and rates `± rel·(|y0| + abs)`, without derivative seeds.
fn random_point(
    c: &CompiledComponent,
    y0: &[f64],
    w: &mut Work<Dual>,
    rand: &mut impl FnMut() -> f64,
    rel: f64,
    abs: f64,
) {
    for &s in &c.slots {
        if let SlotRef::Var { idx, .. } = s {
            let y = y0[idx as usize];
            w.z[idx as usize] = Dual::new(y + rel * rand() * (y.abs() + abs), 0.0);
            w.zp[idx as usize] = Dual::new(rel * rand() * (y.abs() + abs), 0.0);
        }
    }
}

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
    Comp {
        comp: u32,
    },
    Node {
        ns: u32,
    },
    /// A second integral of the same rate: `z[u] = z[from] + c`, `ż[u] = ż[from]`.
    Offset {
        from: u32,
        c: f64,
    },
    /// A component row that is affine with constant coefficients (see [`Lin`]).
    Lin {
        l: u32,
    },
}

/// A component's residual row that is affine in its unknowns and their derivatives with
/// coefficients constant in time and in every mode (a gain, a sum, a motor's voltage equation,
/// Newton's law of a mass): evaluated as a sparse dot product instead of through the component.
#[derive(Clone, Debug)]
struct Lin {
    terms: Vec<(u32, f64)>,
    dterms: Vec<(u32, f64)>,
    c0: f64,
}

/// `z[u] = −r(z with z[u] = 0) / coef`, exact because `r` is affine in `z[u]` with slope `coef`.
#[derive(Clone, Copy, Debug)]
struct Step {
    u: u32,
    src: Src,
    row: u32,
    neg_inv_coef: f64,
}

/// One operation of a compiled substitution chain (see [`schedule`]).
#[derive(Clone, Copy, Debug)]
enum Op {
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
struct Chain {
    /// Values of the assigned unknowns before the operations: zero, or the value of a constant.
    init: Vec<(u32, f64)>,
    ops: Vec<Op>,
}

/// Compiles `steps` into a [`Chain`]: each component is evaluated again only when a row taken
/// from it reads an unknown assigned after its last evaluation. With `kept`, the chain ends with
/// whatever evaluations the kept rows (the reduced residual) still need.
fn schedule(
    steps: &[Step],
    lins: &[Lin],
    rows: &Rows<(u32, bool, bool)>,
    n: usize,
    ncomps: usize,
    kept: Option<(&[u32], &[Src])>,
) -> Chain {
    const NEVER: i64 = i64::MIN;
    let mut written = vec![-1i64; n];
    let mut evaluated = vec![NEVER; ncomps];
    let mut clock = 0i64;
    let mut ops = Vec::with_capacity(steps.len() * 2);
    let fresh = |row: usize, at: i64, written: &[i64]| {
        at != NEVER && rows[row].iter().all(|&(v, _, _)| written[v as usize] < at)
    };
    let mut init = Vec::with_capacity(steps.len());
    for st in steps {
        match st.src {
            Src::Lin { l } if lins[l as usize].terms.is_empty() && lins[l as usize].dterms.is_empty() => {
                init.push((st.u, lins[l as usize].c0));
                continue; // a constant: assigned once, before the operations
            }
            _ => init.push((st.u, 0.0)),
        }
        match st.src {
            Src::Comp { comp, .. } => {
                if !fresh(st.row as usize, evaluated[comp as usize], &written) {
                    ops.push(Op::Eval(comp));
                    evaluated[comp as usize] = clock;
                    clock += 1;
                }
                ops.push(Op::FromRow { u: st.u, row: st.row, nic: st.neg_inv_coef });
            }
            Src::Node { ns } => ops.push(Op::FromNode { u: st.u, ns, nic: st.neg_inv_coef }),
            Src::Offset { from, c } => ops.push(Op::FromOffset { u: st.u, from, c }),
            Src::Lin { l } => ops.push(Op::FromLin { u: st.u, l, nic: st.neg_inv_coef }),
        }
        written[st.u as usize] = clock;
        clock += 1;
    }
    if let Some((kept_rows, src)) = kept {
        let mut nodes = Vec::new();
        for &j in kept_rows {
            match src[j as usize] {
                Src::Comp { comp, .. } => {
                    if !fresh(j as usize, evaluated[comp as usize], &written) {
                        ops.push(Op::Eval(comp));
                        evaluated[comp as usize] = clock;
                        clock += 1;
                    }
                }
                Src::Node { ns } => nodes.push(Op::NodeRow(ns)),
                Src::Lin { l } => nodes.push(Op::LinRow { row: j, l }),
                Src::Offset { .. } => {}
            }
        }
        ops.extend(nodes);
    }
    Chain { init, ops }
}

/// A deterministic generator of uniform samples in [−0.5, 0.5) (xorshift64) for the sample
/// points of the analyses; `seed` must not be zero.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut rng = seed;
    move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// The independent subsystems of a model (a fleet of separate machines in one file): a label per
/// unknown, equal for unknowns joined by a row, a component or a merged state.
fn subsystems(
    rows: &Rows<(u32, bool, bool)>,
    comps: &[CompiledComponent],
    steps: &[Step],
    n: usize,
) -> Vec<u32> {
    let mut p = UnionFind::new(n);
    let join = |p: &mut UnionFind, a: u32, b: u32| p.union(a as usize, b as usize);
    for row in rows.iter() {
        for w in row.windows(2) {
            join(&mut p, w[0].0, w[1].0);
        }
    }
    for c in comps {
        let mut vars = c.slots.iter().filter_map(|s| match *s {
            SlotRef::Var { idx, .. } => Some(idx),
            SlotRef::Const(_) => None,
        });
        if let Some(first) = vars.next() {
            for v in vars {
                join(&mut p, first, v);
            }
        }
    }
    for st in steps {
        if let Src::Offset { from, .. } = st.src {
            join(&mut p, st.u, from);
        }
    }
    (0..n).map(|i| p.find(i) as u32).collect()
}

/// Groups a chain's operations by independent subsystem, in the order the subsystems first
/// appear, keeping the order within each. Operations of different subsystems share no unknown
/// and no row, so the results are the same to the last bit; what changes is that one pass
/// through the chain works on one subsystem's memory at a time instead of sweeping the whole
/// model several times (a fleet of 1000 EHAs).
fn localize(
    ch: &mut Chain,
    sub: &[u32],
    comps: &[CompiledComponent],
    sums: &[NodeSum],
    rows: &Rows<(u32, bool, bool)>,
) {
    let unknown_of = |op: &Op| -> Option<u32> {
        match *op {
            Op::Eval(c) => comps[c as usize].slots.iter().find_map(|s| match *s {
                SlotRef::Var { idx, .. } => Some(idx),
                SlotRef::Const(_) => None,
            }),
            Op::FromRow { u, .. }
            | Op::FromNode { u, .. }
            | Op::FromOffset { u, .. }
            | Op::FromLin { u, .. } => Some(u),
            Op::NodeRow(ns) => rows[sums[ns as usize].row].first().map(|t| t.0),
            Op::LinRow { row, .. } => rows[row as usize].first().map(|t| t.0),
        }
    };
    let mut rank: rustc_hash::FxHashMap<u32, u32> = Default::default();
    let mut last = 0u32;
    let mut keyed: Vec<(u32, Op)> = Vec::with_capacity(ch.ops.len());
    for op in ch.ops.drain(..) {
        // An operation that touches no unknown stays with the one before it.
        if let Some(u) = unknown_of(&op) {
            let next = rank.len() as u32;
            last = *rank.entry(sub[u as usize]).or_insert(next);
        }
        keyed.push((last, op));
    }
    if rank.len() > 1 {
        keyed.sort_by_key(|&(k, _)| k); // stable
    }
    ch.ops = keyed.into_iter().map(|(_, op)| op).collect();
}

/// Reorders the substitution `steps` (a valid causal order) into another causal order that lets
/// one evaluation of a component serve several of its rows: among the steps whose inputs are all
/// computed, it takes first the rows that the last evaluated component still gives, then node
/// balances (no evaluation), then a component all of whose remaining rows are ready, and only
/// then a component that will have to be evaluated again later. Linear in the chain's size.
fn regroup(steps: &[Step], rows: &Rows<(u32, bool, bool)>, n: usize, ncomps: usize) -> Vec<Step> {
    let ns = steps.len();
    let mut producer = vec![u32::MAX; n];
    for (k, st) in steps.iter().enumerate() {
        producer[st.u as usize] = k as u32;
    }
    let mut users: Vec<Vec<u32>> = vec![Vec::new(); ns];
    let mut indeg = vec![0u32; ns];
    for (k, st) in steps.iter().enumerate() {
        if let Src::Offset { .. } = st.src {
            continue; // reads a kept state only
        }
        for &(v, _, _) in &rows[st.row as usize] {
            let m = producer[v as usize];
            if v != st.u && m != u32::MAX {
                users[m as usize].push(k as u32);
                indeg[k] += 1;
            }
        }
    }
    let comp_of = |k: usize| match steps[k].src {
        Src::Comp { comp } => Some(comp as usize),
        Src::Node { .. } | Src::Offset { .. } | Src::Lin { .. } => None,
    };
    let mut pending = vec![0u32; ncomps];
    for k in 0..ns {
        if let Some(c) = comp_of(k) {
            pending[c] += 1;
        }
    }
    let mut ready_of: Vec<Vec<u32>> = vec![Vec::new(); ncomps];
    let mut ready_cnt = vec![0u32; ncomps];
    let mut nodes: Vec<u32> = Vec::new();
    let mut complete: Vec<u32> = Vec::new();
    let mut any: Vec<u32> = Vec::new();
    let mut written = vec![-1i64; n];
    let mut clock = 0i64;
    let mut out: Vec<Step> = Vec::with_capacity(ns);
    let make_ready = |k: usize,
                      ready_of: &mut Vec<Vec<u32>>,
                      ready_cnt: &mut Vec<u32>,
                      nodes: &mut Vec<u32>,
                      complete: &mut Vec<u32>,
                      any: &mut Vec<u32>,
                      pending: &[u32]| match comp_of(k) {
        None => nodes.push(k as u32),
        Some(c) => {
            ready_of[c].push(k as u32);
            ready_cnt[c] += 1;
            if ready_cnt[c] == 1 {
                any.push(c as u32);
            }
            if ready_cnt[c] == pending[c] {
                complete.push(c as u32);
            }
        }
    };
    for (k, _) in indeg.iter().enumerate().filter(|(_, &d)| d == 0) {
        make_ready(k, &mut ready_of, &mut ready_cnt, &mut nodes, &mut complete, &mut any, &pending);
    }
    // The component evaluated last and when.
    let mut cur: Option<(usize, i64)> = None;
    while out.len() < ns {
        // A step to take now: a fresh row of the current component, or a node balance.
        let mut take: Option<usize> = None;
        if let Some((c, at)) = cur {
            let fresh = |k: u32, written: &[i64]| {
                let st = &steps[k as usize];
                rows[st.row as usize].iter().all(|&(v, _, _)| v == st.u || written[v as usize] < at)
            };
            if let Some(p) = ready_of[c].iter().position(|&k| fresh(k, &written)) {
                take = Some(ready_of[c].swap_remove(p) as usize);
            }
        }
        if take.is_none() {
            take = nodes.pop().map(|k| k as usize);
        }
        if take.is_none() {
            // Evaluate a component: one whose remaining rows are all ready, else any ready one.
            let pick = |stack: &mut Vec<u32>, ready_cnt: &[u32], pending: &[u32], full: bool| {
                while let Some(c) = stack.pop() {
                    let c = c as usize;
                    if ready_cnt[c] > 0 && (!full || ready_cnt[c] == pending[c]) {
                        return Some(c);
                    }
                }
                None
            };
            let c = pick(&mut complete, &ready_cnt, &pending, true)
                .or_else(|| pick(&mut any, &ready_cnt, &pending, false))
                .expect("a causal order exists");
            // `any` lost this entry; it stays a candidate while rows of it remain ready.
            any.push(c as u32);
            cur = Some((c, clock));
            clock += 1;
            take = ready_of[c].pop().map(|k| k as usize);
        }
        let k = take.expect("a ready step");
        if let Some(c) = comp_of(k) {
            ready_cnt[c] -= 1;
            pending[c] -= 1;
            if pending[c] > 0 && ready_cnt[c] == pending[c] {
                complete.push(c as u32);
            }
        }
        written[steps[k].u as usize] = clock;
        clock += 1;
        out.push(steps[k]);
        for &m in &users[k] {
            let m = m as usize;
            indeg[m] -= 1;
            if indeg[m] == 0 {
                make_ready(m, &mut ready_of, &mut ready_cnt, &mut nodes, &mut complete, &mut any, &pending);
            }
        }
    }
    out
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
struct Gathers {
    of: Vec<Gather>,
    terms: Vec<(u16, u32, f64)>,
}

/// The gathers of all components, and the slot buffers' initial contents.
fn gathers(comps: &[CompiledComponent], rows: &Rows<(u32, bool, bool)>) -> (Gathers, Vec<f64>) {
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
struct LinTable {
    spans: Vec<(u32, u32, u32, f64)>,
    terms: Vec<(u32, f64)>,
}

impl LinTable {
    fn new(lins: &[Lin]) -> Self {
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
    fn new(full_n: usize, full_rows: usize, max_slots: usize, max_eq: usize) -> Self {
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
    fn with_slots(mut self, init: &[f64]) -> Self {
        self.xs = init.iter().map(|&v| S::cst(v)).collect();
        self.dxs = vec![S::cst(0.0); init.len()];
        self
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
    /// Number of substituted unknowns.
    nsub: usize,
    /// The residual's chain (every substitution, then the kept rows), the surfaces' and the
    /// outputs' (only the substitutions they read).
    all: Chain,
    surfaces: Chain,
    outputs: Chain,
    /// Whether the outputs' chain reads derivatives.
    outputs_read_yp: bool,
    /// Rows dropped by merging states, each with the row of the state it follows (the two rows
    /// have equal residuals).
    pub(crate) merged_rows: Vec<(u32, u32)>,
    groups: Vec<Group>,
    gathers: Gathers,
    /// Components with surfaces.
    surface_comps: Vec<u32>,
    lins: LinTable,
    wf: Work<f64>,
    wd: Work<DualV>,
}

impl Elimination {
    /// Number of substituted unknowns.
    pub fn substituted(&self) -> usize {
        self.nsub
    }

    /// Whether the outputs' chain reads derivatives (then they need `ẏ` interpolated too).
    pub fn outputs_read_derivatives(&self) -> bool {
        self.outputs_read_yp
    }

    /// Component evaluations per run of the residual's chain (a measure of its cost).
    pub fn evaluations(&self) -> usize {
        self.all.ops.iter().filter(|o| matches!(o, Op::Eval(_))).count()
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
    for op in &ch.ops {
        match *op {
            Op::Eval(comp) => {
                let c = &comps[comp as usize];
                let g = gathers.of[comp as usize];
                let ns = c.slots.len();
                let x = &mut w.xs[g.off as usize..g.off as usize + ns];
                for &(k, idx, sign) in &gathers.terms[g.v0 as usize..g.v1 as usize] {
                    x[k as usize] = w.z[idx as usize] * sign;
                }
                let dx = &mut w.dxs[g.off as usize..g.off as usize + ns];
                for &(k, idx, sign) in &gathers.terms[g.v1 as usize..g.d1 as usize] {
                    dx[k as usize] = w.zp[idx as usize] * sign;
                }
                let e = Eval::new(
                    t,
                    &w.xs[g.off as usize..g.off as usize + ns],
                    &w.dxs[g.off as usize..g.off as usize + ns],
                    &c.port_slot,
                    c.var_base,
                    &modes[c.mode0..c.mode0 + c.nmodes],
                );
                S::call(&*c.model, &e, &mut w.rf[c.row0..c.row0 + c.neq]);
            }
            Op::FromRow { u, row, nic } => w.z[u as usize] = w.rf[row as usize] * nic,
            Op::FromNode { u, ns, nic } => w.z[u as usize] = eval_sum(&sums[ns as usize], &w.z) * nic,
            Op::NodeRow(ns) => {
                let s = &sums[ns as usize];
                w.rf[s.row] = eval_sum(s, &w.z);
            }
            Op::FromOffset { u, from, c } => {
                w.z[u as usize] = w.z[from as usize] + c;
                w.zp[u as usize] = w.zp[from as usize];
            }
            Op::FromLin { u, l, nic } => w.z[u as usize] = lins.eval(l, &w.z, &w.zp) * nic,
            Op::LinRow { row, l } => w.rf[row as usize] = lins.eval(l, &w.z, &w.zp),
        }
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
        let ch = match need {
            Need::All => &el.all,
            Need::Surfaces => &el.surfaces,
            Need::Outputs => &el.outputs,
        };
        run(ch, &self.comps, &el.gathers, &el.lins, &self.node_sums, &self.modes, t, &mut el.wf);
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

    /// Surfaces of the reduced system: the surfaces' chain, then each surface component on the
    /// slots its surfaces read (the others keep whatever the last evaluation left).
    pub(crate) fn reduced_surfaces(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        self.expand_f64(t, y, yp, Need::Surfaces);
        let Some(el) = self.elim.as_deref_mut() else { return };
        let w = &mut el.wf;
        for &ci in &el.surface_comps {
            let c = &self.comps[ci as usize];
            let off = el.gathers.of[ci as usize].off as usize;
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
                &self.modes[c.mode0..c.mode0 + c.nmodes],
            );
            c.model.surfaces_f64(&e, &mut g[c.surf0..c.surf0 + c.nsurf]);
        }
    }

    /// Reduced residual.
    pub(crate) fn reduced_residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.expand_f64(t, y, yp, Need::All);
        let Some(el) = self.elim.as_deref_mut() else { return };
        let w = &mut el.wf;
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
            w.z[k as usize] = DualV::cst(y[i]);
            w.zp[k as usize] = DualV::cst(yp[i]);
        }
        // Up to `DualV::LANES` colours per pass through the chain, one lane each.
        for chunk in el.groups.chunks(DualV::LANES) {
            for (lane, g) in chunk.iter().enumerate() {
                for &c in &g.cols {
                    let k = el.keep[c as usize] as usize;
                    w.z[k].d[lane] = 1.0;
                    w.zp[k].d[lane] = cj;
                }
            }
            run(&el.all, &self.comps, &el.gathers, &el.lins, &self.node_sums, &self.modes, t, w);
            for (lane, g) in chunk.iter().enumerate() {
                for &(rr, col, pos) in &g.entries {
                    put(rr as usize, col as usize, pos, w.rf[el.kept_rows[rr as usize] as usize].d[lane]);
                }
                for &c in &g.cols {
                    let k = el.keep[c as usize] as usize;
                    w.z[k].d[lane] = 0.0;
                    w.zp[k].d[lane] = 0.0;
                }
            }
        }
    }

    /// Substitutes every explicit equation it can (see the module documentation). `rows` is the
    /// structure of the full system: per row, `(unknown, in y, in ẏ)`.
    pub(crate) fn reduce(&mut self, rows: &Rows<(u32, bool, bool)>) {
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
                src[c.row0 + j] = Src::Comp { comp: ci as u32 };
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
        // Several integrals of one rate (the positions that a cylinder, a mass and a sensor each
        // integrate from the shared velocity of their node) are one state plus constant offsets:
        // d/dt (x_k − x_r) = 0. The first of each group stays; the others follow it.
        let mut merged_dep: Vec<(u32, u32)> = Vec::new();
        let mut merged_rows: Vec<(u32, u32)> = Vec::new();
        {
            // (rate, factor) → the group's first state, its start, its row. A map, not a scan:
            // a hydraulic line has one integrator per volume (the scan made this quadratic).
            let mut groups: rustc_hash::FxHashMap<(u32, u64), (u32, f64, usize)> = Default::default();
            for (j, x, v, f) in self.integrators(rows, &src) {
                let key = (v, f.to_bits());
                let x0 = self.y0[x as usize];
                match groups.get(&key) {
                    None => {
                        groups.insert(key, (x, x0, j));
                    }
                    Some(&(r, r0, jr)) => {
                        merged_rows.push((j as u32, jr as u32));
                        used[j] = true;
                        is_kept[x as usize] = false;
                        merged_dep.push((x, r));
                        steps.push(Step {
                            u: x,
                            src: Src::Offset { from: r, c: x0 - r0 },
                            row: j as u32,
                            neg_inv_coef: 0.0,
                        });
                    }
                }
            }
        }
        let mut remaining = known.iter().filter(|&&k| !k).count();
        let mut next_tear = 0usize;
        // Affine rows become dot products (after the merging, which reads the component rows).
        let mut lins: Vec<Lin> = Vec::new();
        for (j, l) in self.linear_rows(rows, &src) {
            if !used[j] {
                src[j] = Src::Lin { l: lins.len() as u32 };
                lins.push(l);
            }
        }
        // Dependence of each unknown on kept unknowns (full indices): a kept one on itself.
        let mut dep: Vec<Vec<u32>> = (0..n).map(|u| vec![u as u32]).collect();
        for &(x, r) in &merged_dep {
            dep[x as usize] = vec![r];
        }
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
        let mut steps = regroup(&steps, rows, n, self.comps.len());
        // Substitutions from affine rows and node balances are stored solved for their unknown,
        // `z[u] = c0 + Σ c_i·z_i` (the own term dropped, the slope ±1 folded in). A solved row
        // without terms is a constant, and constants are folded into the rows that read them.
        let mut konst: Vec<Option<f64>> = vec![None; n];
        for st in steps.iter_mut() {
            let (terms, dterms, c0) = match st.src {
                Src::Lin { l } => {
                    let l = &lins[l as usize];
                    (l.terms.clone(), l.dterms.clone(), l.c0)
                }
                Src::Node { ns } => (self.node_sums[ns as usize].terms.clone(), Vec::new(), 0.0),
                _ => continue,
            };
            let nic = st.neg_inv_coef;
            let mut solved = Lin { terms: Vec::new(), dterms: Vec::new(), c0: c0 * nic };
            for (i, c) in terms {
                match konst[i as usize] {
                    _ if i == st.u => {}
                    Some(v) => solved.c0 += c * nic * v,
                    None => solved.terms.push((i, c * nic)),
                }
            }
            // (A constant's rate is zero.)
            solved.dterms = dterms
                .into_iter()
                .filter(|&(i, _)| konst[i as usize].is_none())
                .map(|(i, c)| (i, c * nic))
                .collect();
            if solved.terms.is_empty() && solved.dterms.is_empty() {
                konst[st.u as usize] = Some(solved.c0);
            }
            st.src = Src::Lin { l: lins.len() as u32 };
            st.neg_inv_coef = 1.0;
            lins.push(solved);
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
        // The steps that surfaces and outputs need: the backward closure from the unknowns they read.
        let closure = |wanted: &mut Vec<bool>| -> Vec<Step> {
            let mut picked = Vec::new();
            for st in steps.iter().rev() {
                if wanted[st.u as usize] {
                    picked.push(*st);
                    if let Src::Offset { from, .. } = st.src {
                        wanted[from as usize] = true;
                        continue;
                    }
                    for &(v, _, _) in &rows[st.row as usize] {
                        wanted[v as usize] = true;
                    }
                }
            }
            picked.reverse();
            picked
        };
        let mut wanted = vec![false; n];
        for c in &self.comps {
            for &u in &c.surface_reads {
                wanted[u as usize] = true;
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
        let (max_slots, max_eq) = (self.max_slots(), self.max_eq());
        let outputs_read_yp = output_steps.iter().any(|st| {
            !matches!(st.src, Src::Offset { .. }) && rows[st.row as usize].iter().any(|&(_, _, d)| d)
        });
        let ncomps = self.comps.len();
        let (gathers, slot_init) = gathers(&self.comps, rows);
        let sub = subsystems(rows, &self.comps, &steps, n);
        let chain = |steps: &[Step], kept: Option<(&[u32], &[Src])>| {
            let mut ch = schedule(steps, &lins, rows, n, ncomps, kept);
            localize(&mut ch, &sub, &self.comps, &self.node_sums, rows);
            ch
        };
        let el = Elimination {
            nsub: steps.len(),
            all: chain(&steps, Some((&kept_rows, &src))),
            surfaces: chain(&surface_steps, None),
            outputs: chain(&output_steps, None),
            outputs_read_yp,
            merged_rows,
            lins: LinTable::new(&lins),
            surface_comps: (0..ncomps as u32).filter(|&c| self.comps[c as usize].nsurf > 0).collect(),
            keep: keep.clone(),
            kept_rows,
            groups,
            wf: Work::new(n, nrows, max_slots, max_eq).with_slots(&slot_init),
            wd: Work::new(n, nrows, max_slots, max_eq).with_slots(&slot_init),
            gathers,
        };
        // The reduced system replaces the full one in the public fields.
        self.names = keep.iter().map(|&k| std::mem::take(&mut self.names[k as usize])).collect();
        self.units = keep.iter().map(|&k| self.units[k as usize]).collect();
        self.differential = keep.iter().map(|&k| self.differential[k as usize]).collect();
        self.y0 = keep.iter().map(|&k| self.y0[k as usize]).collect();
        self.fixed = keep.iter().map(|&k| self.fixed[k as usize]).collect();
        self.pattern = Csc { col_ptr, row_idx };
        self.stats.substituted = el.substituted();
        self.stats.evaluations = el.evaluations();
        self.stats.merged = el.merged_rows.len();
        self.stats.differential = self.differential.iter().filter(|&&d| d).count();
        self.stats.algebraic = nred - self.stats.differential;
        self.stats.nnz = self.pattern.row_idx.len();
        self.n = nred;
        // Keep the full starts: substituted unknowns get their values from the chain, but a guess
        // for them was only a guess.
        self.elim = Some(Box::new(el));
    }

    /// Scratch for evaluating every component with dual numbers at sample points.
    fn sample_work(&self, nrows: usize) -> Work<Dual> {
        Work::new(self.n, nrows, self.max_slots(), self.max_eq())
    }

    /// Most equations of one component.
    fn max_eq(&self) -> usize {
        self.comps.iter().map(|c| c.neq).max().unwrap_or(0)
    }

    /// The component rows that are affine with constant coefficients: their values and dual
    /// derivatives at four random points (and random times) in every mode combination must be
    /// `c0 + Σ c_i·z_i + Σ d_i·ż_i` with the same `c_i`, `d_i` and, to rounding, the same `c0`.
    fn linear_rows(&mut self, rows: &Rows<(u32, bool, bool)>, src: &[Src]) -> Vec<(usize, Lin)> {
        let mut out = Vec::new();
        let mut w: Work<Dual> = self.sample_work(rows.len());
        let mut rand = uniform(0xA076_1D64_78BD_642Fu64);
        // Per row of the current component: its affine form so far, or `None` once disproved.
        let mut cand: Vec<Option<Lin>> = Vec::new();
        for (ci, c) in self.comps.iter().enumerate() {
            let own = |j: usize| matches!(src[j], Src::Comp { comp } if comp as usize == ci);
            if c.neq == 0 || !(c.row0..c.row0 + c.neq).all(own) {
                continue;
            }
            cand.clear();
            cand.extend(
                (0..c.neq).map(|_| Some(Lin { terms: Vec::new(), dterms: Vec::new(), c0: f64::NAN })),
            );
            let mut first = true;
            let y0 = &self.y0;
            let probed = for_each_mode_combo(c, &mut self.modes, |modes| {
                for _point in 0..4 {
                    random_point(c, y0, &mut w, &mut rand, 0.5, 1.0);
                    let t = 10.0 * (rand() + 0.5);
                    eval_comp(c, modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                    let r0: Vec<f64> = w.rc[..c.neq].iter().map(|d| d.v).collect();
                    let pass = |w: &mut Work<Dual>, u: u32, der: bool| -> Vec<f64> {
                        if der {
                            w.zp[u as usize].d = 1.0;
                        } else {
                            w.z[u as usize].d = 1.0;
                        }
                        eval_comp(c, modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                        w.zp[u as usize].d = 0.0;
                        w.z[u as usize].d = 0.0;
                        w.rc[..c.neq].iter().map(|d| d.d).collect()
                    };
                    let mut slope_y: Vec<Vec<f64>> = Vec::with_capacity(c.touched.len());
                    let mut slope_d: Vec<Vec<f64>> = Vec::with_capacity(c.touched.len());
                    for &u in &c.touched {
                        slope_y.push(pass(&mut w, u, false));
                        slope_d.push(pass(&mut w, u, true));
                    }
                    for (jl, slot) in cand.iter_mut().enumerate() {
                        let Some(l) = slot else { continue };
                        let mut terms = Vec::new();
                        let mut dterms = Vec::new();
                        let mut lin_part = 0.0;
                        let mut size = r0[jl].abs();
                        for (ti, &u) in c.touched.iter().enumerate() {
                            let (a, b) = (slope_y[ti][jl], slope_d[ti][jl]);
                            if a != 0.0 {
                                terms.push((u, a));
                                lin_part += a * w.z[u as usize].v;
                                size += (a * w.z[u as usize].v).abs();
                            }
                            if b != 0.0 {
                                dterms.push((u, b));
                                lin_part += b * w.zp[u as usize].v;
                                size += (b * w.zp[u as usize].v).abs();
                            }
                        }
                        let c0 = r0[jl] - lin_part;
                        let same = first
                            || (terms == l.terms && dterms == l.dterms && (c0 - l.c0).abs() <= 1e-12 * size);
                        if !same || !c0.is_finite() {
                            *slot = None;
                        } else if first {
                            *l = Lin { terms, dterms, c0 };
                        }
                    }
                    first = false;
                }
                ControlFlow::Continue(())
            });
            if probed.is_none() {
                continue;
            }
            if cand.iter().any(Option::is_some) {
                // The constant exactly: the row's value where every unknown and rate is zero.
                for &s in &c.slots {
                    if let SlotRef::Var { idx, .. } = s {
                        w.z[idx as usize] = Dual::new(0.0, 0.0);
                        w.zp[idx as usize] = Dual::new(0.0, 0.0);
                    }
                }
                eval_comp(c, &self.modes, 1.0, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                for (jl, l) in cand.iter_mut().enumerate() {
                    if let Some(l) = l {
                        let c0 = w.rc[jl].v;
                        if c0.is_finite() && (c0 - l.c0).abs() <= 1e-12 * (1.0 + c0.abs()) {
                            l.c0 = c0;
                        }
                    }
                }
            }
            for (jl, l) in cand.drain(..).enumerate() {
                if let Some(l) = l {
                    out.push((c.row0 + jl, l));
                }
            }
        }
        out
    }

    /// Rows `a·ẋ + b·v = 0` of components, with `x` differential, `v` another unknown and `a`, `b`
    /// constant (checked with dual numbers at three points in every mode combination):
    /// `(row, x, v, −b/a)`, so that `ẋ = (−b/a)·v`.
    fn integrators(&mut self, rows: &Rows<(u32, bool, bool)>, src: &[Src]) -> Vec<(usize, u32, u32, f64)> {
        let mut out = Vec::new();
        let mut w: Work<Dual> = self.sample_work(rows.len());
        let mut rand = uniform(0x3C6E_F372_FE94_F82Bu64);
        for (j, row) in rows.iter().enumerate() {
            let Src::Comp { comp } = src[j] else { continue };
            let (x, v) = match row {
                [(x, false, true), (v, true, false)] | [(v, true, false), (x, false, true)] => (*x, *v),
                _ => continue,
            };
            if !self.differential[x as usize] || x == v {
                continue;
            }
            let c = &self.comps[comp as usize];
            let jl = j - c.row0;
            let mut ab: Option<(f64, f64)> = None;
            let mut ok = true;
            let y0 = &self.y0;
            let probed = for_each_mode_combo(c, &mut self.modes, |modes| {
                for _point in 0..3 {
                    random_point(c, y0, &mut w, &mut rand, 0.5, 1.0);
                    let t = 10.0 * (rand() + 0.5);
                    w.zp[x as usize].d = 1.0;
                    eval_comp(c, modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                    w.zp[x as usize].d = 0.0;
                    let (a, r) = (w.rc[jl].d, w.rc[jl].v);
                    w.z[v as usize].d = 1.0;
                    eval_comp(c, modes, t, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
                    w.z[v as usize].d = 0.0;
                    let b = w.rc[jl].d;
                    let (xd, vv) = (w.zp[x as usize].v, w.z[v as usize].v);
                    let linear = (r - (a * xd + b * vv)).abs() <= 1e-12 * ((a * xd).abs() + (b * vv).abs());
                    if a == 0.0 || !linear || ab.is_some_and(|p| p != (a, b)) {
                        ok = false;
                        return ControlFlow::Break(());
                    }
                    ab = Some((a, b));
                }
                ControlFlow::Continue(())
            });
            if probed.is_none() {
                continue;
            }
            if let (true, Some((a, b))) = (ok, ab) {
                out.push((j, x, v, -b / a));
            }
        }
        out
    }

    /// For every row and each of its unknowns: `Some(slope)` when the row is affine in that
    /// unknown with slope ±1 (checked with dual numbers at three points in every mode combination),
    /// and the unknown is algebraic.
    fn explicit_slopes(&mut self, rows: &Rows<(u32, bool, bool)>, src: &[Src]) -> Vec<Vec<Option<f64>>> {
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
        let mut w: Work<Dual> = self.sample_work(rows.len());
        let mut rand = uniform(0x2545_F491_4F6C_DD1Du64);
        for c in self.comps.iter() {
            if c.neq == 0 {
                continue;
            }
            let y0 = &self.y0;
            let probed = for_each_mode_combo(c, &mut self.modes, |modes| {
                for _point in 0..3 {
                    random_point(c, y0, &mut w, &mut rand, 0.05, 1e-3);
                    for j in 0..c.neq {
                        let row = c.row0 + j;
                        for k in 0..rows[row].len() {
                            let prev = out[row][k];
                            if prev.is_none() {
                                continue;
                            }
                            let u = rows[row][k].0 as usize;
                            w.z[u].d = 1.0;
                            eval_comp(c, modes, 0.0, &w.z, &w.zp, &mut w.x, &mut w.dx, &mut w.rc);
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
                ControlFlow::Continue(())
            });
            if probed.is_none() {
                for j in 0..c.neq {
                    out[c.row0 + j].iter_mut().for_each(|o| *o = None);
                }
            }
        }
        out.into_iter().map(|r| r.into_iter().map(|s| s.filter(|v| !v.is_nan())).collect()).collect()
    }

    /// Full row of reduced row `row`.
    pub(crate) fn full_row(&self, row: usize) -> usize {
        self.elim.as_ref().map_or(row, |e| e.kept_rows[row] as usize)
    }

    /// Describes the origin of full row `row`.
    pub(crate) fn origin_text(&self, row: usize) -> String {
        self.origins[row].text(&self.comps)
    }
}

#[cfg(test)]
mod tests {
    use crate::{compile_with, CompileOptions, Dae};

    fn parse(text: &str) -> kirchhoff_netlist::Netlist {
        kirchhoff_netlist::parse("m.ron", text, kirchhoff_library::REGISTRY)
            .unwrap_or_else(|d| panic!("{}", d.render()))
    }

    fn both(text: &str) -> (Dae, Dae) {
        both_of(&parse(text))
    }

    fn both_of(nl: &kirchhoff_netlist::Netlist) -> (Dae, Dae) {
        let nl = nl.clone();
        let red = compile_with(&nl, CompileOptions { substitute: true }).unwrap();
        let full = compile_with(&nl, CompileOptions { substitute: false }).unwrap();
        assert!(red.elim.is_some(), "nothing substituted");
        (red, full)
    }

    /// The regrouped, scheduled chains against the unreduced system: at random points and in
    /// every mode the chain's full vector zeroes the substituted rows of the full residual, the
    /// kept rows equal the reduced residual, and surfaces and outputs equal the full system's.
    fn check(text: &str) {
        check_of(&parse(text));
    }

    fn check_of(nl: &kirchhoff_netlist::Netlist) {
        let (mut red, mut full) = both_of(nl);
        let el = red.elim.as_ref().unwrap();
        let (keep, kept_rows, merged) = (el.keep.clone(), el.kept_rows.clone(), el.merged_rows.clone());
        let mut rand = super::uniform(0x9E37_79B9_7F4A_7C15u64);
        let mut finite = 0;
        for trial in 0..24 {
            // A random valid value for every mode (the modes' structure is the union over them).
            for c in &red.comps {
                for m in 0..c.nmodes {
                    let vals = c.model.mode_values(m);
                    let k = ((rand() + 0.5) * vals.len() as f64) as usize;
                    red.modes[c.mode0 + m] = vals[k.min(vals.len() - 1)];
                }
            }
            full.modes.copy_from_slice(&red.modes);
            let y: Vec<f64> =
                keep.iter().map(|&k| full.y0[k as usize] * (1.0 + 0.02 * rand()) + 1e-6 * rand()).collect();
            let yp: Vec<f64> = (0..red.n).map(|_| 1e-3 * rand()).collect();
            let t = 0.05 * trial as f64;
            let mut r = vec![0.0; red.n];
            red.residual(t, &y, &yp, &mut r);
            let (z, zp) = red.take_full(t, &y, &yp, super::Need::All).unwrap();
            red.put_back(z.clone(), zp.clone());
            let mut rf = vec![0.0; full.n];
            full.residual(t, &z, &zp, &mut rf);
            let scale = z.iter().chain(&zp).fold(1.0f64, |a, v| a.max(v.abs()));
            for (j, v) in rf.iter().enumerate() {
                if let Some(&(_, jr)) = merged.iter().find(|m| m.0 as usize == j) {
                    // A merged state's integral: the same rate as the state it follows.
                    assert!(same(*v, rf[jr as usize]), "merged row {j}: {v} vs {}", rf[jr as usize]);
                    continue;
                }
                match kept_rows.iter().position(|&k| k as usize == j) {
                    // (Both NaN where a random point divides by zero, as in a `Division` block.)
                    // Affine rows are dot products in the reduced system: equal to rounding.
                    Some(ri) => assert!(
                        (v - r[ri]).abs() <= 1e-12 * scale || same(*v, r[ri]),
                        "kept row {j} ({}): {v} vs {}",
                        full.describe_row(j),
                        r[ri]
                    ),
                    None => assert!(
                        v.abs() <= 1e-12 * scale || v.is_nan() && z.iter().any(|x| x.is_nan()),
                        "row {j} ({}) = {v}",
                        full.describe_row(j)
                    ),
                }
            }
            // Leave other values in the scratch, so that the surfaces' and outputs' chains must
            // compute what they read themselves.
            let y2: Vec<f64> = y.iter().map(|v| v * 1.01 + 1e-6).collect();
            red.residual(t, &y2, &yp, &mut vec![0.0; red.n]);
            let (mut g, mut gf) = (vec![0.0; red.surfaces.len()], vec![0.0; full.surfaces.len()]);
            red.surface_values(t, &y, &yp, &mut g);
            full.surface_values(t, &z, &zp, &mut gf);
            finite += r.iter().filter(|v| v.is_finite()).count();
            assert!(g.iter().zip(&gf).all(|(a, b)| same(*a, *b)), "{g:?} vs {gf:?}");
            red.residual(t, &y2, &yp, &mut vec![0.0; red.n]);
            let (mut o, mut of) = (vec![0.0; red.outputs.len()], vec![0.0; full.outputs.len()]);
            red.output_values(t, &y, &yp, &mut o);
            full.output_values(t, &z, &zp, &mut of);
            assert!(o.iter().zip(&of).all(|(a, b)| same(*a, *b)), "{o:?} vs {of:?}");
        }
        // Most rows were compared as numbers.
        assert!(finite >= 20 * red.n, "{finite} finite rows of {}", 24 * red.n);
    }

    fn same(a: f64, b: f64) -> bool {
        a == b || a.is_nan() && b.is_nan()
    }

    #[test]
    fn chains_agree_with_the_full_system_eha() {
        check(include_str!("../../../models/eha.ron"));
        check(include_str!("../../../models/eha_endstop.ron"));
    }

    #[test]
    fn chains_agree_with_the_full_system_blocks() {
        check(include_str!("../../../models/eha_blocks.ron"));
        check(include_str!("../../../models/eha_duty_blocks.ron"));
    }

    /// Two copies of a model in one netlist, named `a_…` and `b_…`.
    fn twice(text: &str) -> kirchhoff_netlist::Netlist {
        let nl = parse(text);
        let mut out = nl.clone();
        out.components.clear();
        out.connections.clear();
        out.outputs.clear();
        for p in ["a_", "b_"] {
            for c in &nl.components {
                let mut c = c.clone();
                c.name = format!("{p}{}", c.name);
                out.components.push(c);
            }
            for k in &nl.connections {
                let mut k = k.clone();
                for r in &mut k.ports {
                    r.component = format!("{p}{}", r.component);
                }
                out.connections.push(k);
            }
            for o in &nl.outputs {
                let mut o = o.clone();
                o.name = format!("{p}{}", o.name);
                o.path = format!("{p}{}", o.path);
                out.outputs.push(o);
            }
        }
        out
    }

    /// A netlist of two independent machines: the chains still agree with the full system, and
    /// each chain works on one machine, then on the other (its operations grouped by subsystem).
    #[test]
    fn independent_subsystems_are_evaluated_one_after_the_other() {
        for text in
            [include_str!("../../../models/eha.ron"), include_str!("../../../models/eha_duty_blocks.ron")]
        {
            let nl = twice(text);
            check_of(&nl);
            let (red, _) = both_of(&nl);
            let el = red.elim.as_ref().unwrap();
            for ch in [&el.all, &el.surfaces, &el.outputs] {
                let copy_of = |op: &super::Op| -> Option<bool> {
                    let name = match *op {
                        super::Op::Eval(c) => red.comps[c as usize].name.as_str(),
                        super::Op::FromRow { u, .. }
                        | super::Op::FromNode { u, .. }
                        | super::Op::FromOffset { u, .. }
                        | super::Op::FromLin { u, .. } => red_full_name(&red, u),
                        super::Op::NodeRow(_) | super::Op::LinRow { .. } => return None,
                    };
                    Some(name.starts_with("b_"))
                };
                let seq: Vec<bool> = ch.ops.iter().filter_map(copy_of).collect();
                assert!(seq.contains(&false) && seq.contains(&true));
                let switches = seq.windows(2).filter(|w| w[0] != w[1]).count();
                assert_eq!(switches, 1, "the chain alternates between the copies {switches} times");
            }
        }
    }

    /// The name of full unknown `u` of a reduced system (its component's name is a prefix).
    fn red_full_name(red: &Dae, u: u32) -> &str {
        red.comps
            .iter()
            .find(|c| c.slots.iter().any(|s| matches!(*s, crate::dae::SlotRef::Var { idx, .. } if idx == u)))
            .map_or("", |c| c.name.as_str())
    }

    #[test]
    fn one_evaluation_serves_several_rows() {
        // Hand count for the EHA: the cylinder, the load mass and the position sensor each
        // integrate the rod velocity; two of those positions follow the third. Of the other 21
        // substitutions and 7 kept rows, only those of acc (polytropic law), cylinder (chamber
        // balances, nonlinear in x), x_cmd (a table in time), limit, cv1 and cv2 (laws that change
        // with the mode) are not affine with constant coefficients; every other row (gains, sums,
        // the pump's flows and torque, the motor, Newton's law, the kinematics, the accumulator's
        // volume balance, the node balances) is a dot product. Each of the six components is
        // evaluated once per residual.
        let (red, _) = both(include_str!("../../../models/eha.ron"));
        assert_eq!((red.n, red.stats.substituted, red.stats.merged), (7, 23, 2));
        assert_eq!(red.stats.evaluations, 6);
    }
}
