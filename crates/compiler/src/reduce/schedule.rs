//! Scheduling of the substitution chain: the causal order of the substitution steps regrouped
//! so that one evaluation of a component serves several of its rows ([`regroup`]), compiled into
//! a [`Chain`] of operations ([`schedule`]), and the chain's operations grouped by independent
//! subsystem ([`subsystems`], [`localize`]).
//!
//! Contract: every function keeps a valid causal order (a step runs after every step whose
//! unknown it reads), so the chain computes the same values to the last bit in any of them.

use super::{Src, Step};
use crate::dae::{CompiledComponent, NodeSum, SlotRef};
use crate::reduced::{Chain, Lin, Op};
use crate::structure::Rows;
use crate::union_find::UnionFind;

/// Compiles `steps` into a [`Chain`]: each component is evaluated again only when a row taken
/// from it reads an unknown assigned after its last evaluation. With `kept`, the chain ends with
/// whatever evaluations the kept rows (the reduced residual) still need.
pub(super) fn schedule(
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

/// The independent subsystems of a model (a fleet of separate machines in one file): a label per
/// unknown, equal for unknowns joined by a row, a component or a merged state.
pub(super) fn subsystems(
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
/// model several times (a fleet of 1000 EHAs). `sub` labels the unknowns `0..count`.
///
/// Returns each subsystem's stretch of the chain: its operations `ops[a..b]` and its initial
/// values `init[c..d]` (sorted by subsystem here), `(a, b, c, d)` per label, so that one
/// subsystem can be evaluated alone.
pub(super) fn localize(
    ch: &mut Chain,
    sub: &[u32],
    count: usize,
    comps: &[CompiledComponent],
    sums: &[NodeSum],
    rows: &Rows<(u32, bool, bool)>,
) -> Vec<Stretch> {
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
    let mut label_of_rank: Vec<u32> = Vec::new();
    let mut last = 0u32;
    let mut keyed: Vec<(u32, Op)> = Vec::with_capacity(ch.ops.len());
    for op in ch.ops.drain(..) {
        // An operation that touches no unknown stays with the one before it.
        if let Some(u) = unknown_of(&op) {
            let next = rank.len() as u32;
            last = *rank.entry(sub[u as usize]).or_insert_with(|| {
                label_of_rank.push(sub[u as usize]);
                next
            });
        }
        keyed.push((last, op));
    }
    if rank.len() > 1 {
        keyed.sort_by_key(|&(k, _)| k); // stable
    }
    let mut stretches = vec![Stretch::default(); count];
    for (i, &(k, _)) in keyed.iter().enumerate() {
        if let Some(&l) = label_of_rank.get(k as usize) {
            let st = &mut stretches[l as usize];
            if st.ops.1 == 0 {
                st.ops.0 = i as u32;
            }
            st.ops.1 = i as u32 + 1;
        }
    }
    ch.ops = keyed.into_iter().map(|(_, op)| op).collect();
    ch.init.sort_by_key(|&(u, _)| sub[u as usize]); // stable
    for (i, &(u, _)) in ch.init.iter().enumerate() {
        let st = &mut stretches[sub[u as usize] as usize];
        if st.init.1 == 0 {
            st.init.0 = i as u32;
        }
        st.init.1 = i as u32 + 1;
    }
    stretches
}

/// One subsystem's part of a chain: its operations and its initial values, as index ranges
/// `[start, end)` (see [`localize`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Stretch {
    pub(crate) ops: (u32, u32),
    pub(crate) init: (u32, u32),
}

/// Reorders the substitution `steps` (a valid causal order) into another causal order that lets
/// one evaluation of a component serve several of its rows: among the steps whose inputs are all
/// computed, it takes first the rows that the last evaluated component still gives, then node
/// balances (no evaluation), then a component all of whose remaining rows are ready, and only
/// then a component that will have to be evaluated again later. Linear in the chain's size.
pub(super) fn regroup(steps: &[Step], rows: &Rows<(u32, bool, bool)>, n: usize, ncomps: usize) -> Vec<Step> {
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
