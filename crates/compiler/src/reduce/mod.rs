//! Stage 6, the reduced system: substitution of explicit equations. An algebraic unknown `u`
//! that an equation gives explicitly (`r = ±u + f(others)`, such as `y = k·u`, `q = G·Δp`, a
//! node's flow balance) is computed from that equation in causal order inside the residual,
//! instead of being solved for by IDA. IDA then sees only the states and the algebraic unknowns
//! of genuine loops ("tearing"), and its own work per step — vector operations and the linear
//! solve — shrinks with them.
//!
//! Contract: [`reduce`] replaces a [`Dae`]'s full form by a [`Reduced`] one with the same
//! solutions, or leaves it as it is (nothing to substitute, too large, or a Jacobian that would be
//! dense). The steps: the rows' sources, the probes of [`probe`], the causal order with tearing
//! and the merging of integrals of one rate ([`order`]), the affine rows solved for their unknowns,
//! the reduced pattern and its colouring ([`colour`]), the chains of [`schedule`].

mod colour;
mod order;
mod probe;
mod schedule;
#[cfg(test)]
mod tests;

#[cfg(test)]
use probe::uniform;

use crate::dae::{Csc, Dae, NodeSum, SlotRef};
use crate::full::Full;
use crate::reduced::{gathers, Lin, LinTable, Reduced, Work};
use crate::structure::Rows;
use crate::subsystems::Subsystems;
use probe::Probe;
pub(crate) use schedule::Stretch;
use schedule::{localize, regroup, schedule, subsystems};

/// Most reduced unknowns a substituted unknown may depend on (keeps the reduced Jacobian sparse).
const MAX_DEPENDENCE: usize = 12;

/// Largest system (unknowns after alias elimination) that substitution is tried on.
const MAX_UNKNOWNS: usize = 50_000;

/// Most colours of the reduced Jacobian; beyond, substitution is not worth it.
const MAX_COLOURS: usize = 48;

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

/// `z[u] = −r(z with z[u] = 0) / coef`, exact because `r` is affine in `z[u]` with slope `coef`.
#[derive(Clone, Copy, Debug)]
struct Step {
    u: u32,
    src: Src,
    row: u32,
    neg_inv_coef: f64,
}

/// Substitutes every explicit equation it can (see the module documentation). `rows` is the
/// structure of the full system: per row, `(unknown, in y, in ẏ)`.
pub(crate) fn reduce(dae: &mut Dae, rows: &Rows<(u32, bool, bool)>) {
    let n = dae.n;
    let nrows = rows.len();
    // Above this size the substitution's set-up costs more compile time than it saves and
    // the models (long lines, big ladders) keep their sparse full form.
    if n == 0 || n > MAX_UNKNOWNS {
        return;
    }
    let mut src = row_sources(&dae.full, nrows);
    let mut probe = Probe { full: &mut dae.full, y0: &dae.y0, differential: &dae.differential };
    let order::Order { steps, used, is_kept, merged_rows, mut lins, mut dep } =
        order::causal_order(&mut probe, rows, &mut src);
    if steps.is_empty() || steps.len() == n {
        // Nothing to substitute, or nothing would be left for IDA (a purely algebraic model):
        // IDA needs at least one unknown, so such a model is solved whole.
        return;
    }
    let mut steps = regroup(&steps, rows, n, dae.full.comps.len());
    solve_affine(&mut steps, &mut lins, &dae.full.node_sums, n);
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
    let Some((pattern, groups)) = colour::colour(rows, &kept_rows, &dep, keep.len()) else {
        // A dense row (a ground node shared by the whole model) would make every Jacobian
        // cost ~n residual passes: keep the full system, whose per-component seeding
        // handles dense rows.
        return;
    };
    let full = &dae.full;
    // The steps that surfaces and outputs need.
    let mut wanted = vec![false; n];
    for c in &full.comps {
        for &u in &c.surface_reads {
            wanted[u as usize] = true;
        }
    }
    let surface_steps = closure(&steps, rows, &mut wanted);
    let mut wanted = vec![false; n];
    for o in &dae.outputs {
        for slot in std::iter::once(o.slot).chain(o.times) {
            if let SlotRef::Var { idx, .. } = slot {
                wanted[idx as usize] = true;
            }
        }
    }
    let output_steps = closure(&steps, rows, &mut wanted);
    let outputs_read_yp = output_steps
        .iter()
        .any(|st| !matches!(st.src, Src::Offset { .. }) && rows[st.row as usize].iter().any(|&(_, _, d)| d));
    let ncomps = full.comps.len();
    let (gathers, slot_init) = gathers(&full.comps, rows);
    let (sub, count) = compact(&subsystems(rows, &full.comps, &steps, n));

    let chain = |steps: &[Step], kept: Option<(&[u32], &[Src])>| {
        let mut ch = schedule(steps, &lins, rows, n, ncomps, kept);
        let stretches = localize(&mut ch, &sub, count, &full.comps, &full.node_sums, rows);
        (ch, stretches)
    };
    let (all, all_stretches) = chain(&steps, Some((&kept_rows, &src)));
    let (surfaces, surface_stretches) = chain(&surface_steps, None);
    let (outputs, _) = chain(&output_steps, None);
    let of_component: Vec<u32> = full
        .comps
        .iter()
        .map(|c| {
            c.slots
                .iter()
                .find_map(|s| match *s {
                    SlotRef::Var { idx, .. } => Some(sub[idx as usize]),
                    SlotRef::Const(_) => None,
                })
                .unwrap_or(Subsystems::NONE)
        })
        .collect();
    let row_label = |j: u32| rows[j as usize].first().map_or(Subsystems::NONE, |t| sub[t.0 as usize]);
    let mut of_surface = vec![Subsystems::NONE; dae.surfaces.len()];
    for (ci, c) in full.comps.iter().enumerate() {
        of_surface[c.surf0..c.surf0 + c.nsurf].fill(of_component[ci]);
    }
    let subs = Subsystems::new(
        count,
        keep.iter().map(|&k| sub[k as usize]).collect(),
        kept_rows.iter().map(|&j| row_label(j)).collect(),
        of_surface,
        of_component,
    );
    let surface_comps: Vec<u32> = (0..ncomps as u32).filter(|&c| full.comps[c as usize].nsurf > 0).collect();
    let (max_slots, max_eq) = (full.max_slots, full.max_eq);
    let red = Reduced {
        nsub: steps.len(),
        all,
        surfaces,
        outputs,
        all_stretches,
        surface_stretches,
        surface_comps_of: {
            let mut by = vec![Vec::new(); count];
            for &c in &surface_comps {
                if let Some(v) = by.get_mut(subs.of_component[c as usize] as usize) {
                    v.push(c);
                }
            }
            by
        },
        subs,
        outputs_read_yp,
        merged_rows,
        lins: LinTable::new(&lins),
        surface_comps,
        keep,
        red_of,
        kept_rows,
        groups,
        wf: Work::new(n, nrows, max_slots, max_eq).with_slots(&slot_init),
        wd: Work::new(n, nrows, max_slots, max_eq).with_slots(&slot_init),
        gathers,
    };
    replace_description(dae, red, pattern);
}

/// The subsystems' labels made `0..count`, in the order of their first unknowns.
fn compact(roots: &[u32]) -> (Vec<u32>, usize) {
    let mut label = vec![u32::MAX; roots.len()];
    let mut count = 0u32;
    let out = roots
        .iter()
        .map(|&r| {
            let l = &mut label[r as usize];
            if *l == u32::MAX {
                *l = count;
                count += 1;
            }
            *l
        })
        .collect();
    (out, count as usize)
}

/// Which component or node sum each row belongs to.
fn row_sources(full: &Full, nrows: usize) -> Vec<Src> {
    let mut src: Vec<Src> = vec![Src::Node { ns: 0 }; nrows];
    for (ci, c) in full.comps.iter().enumerate() {
        for j in 0..c.neq {
            src[c.row0 + j] = Src::Comp { comp: ci as u32 };
        }
    }
    for (si, s) in full.node_sums.iter().enumerate() {
        src[s.row] = Src::Node { ns: si as u32 };
    }
    src
}

/// Substitutions from affine rows and node balances are stored solved for their unknown,
/// `z[u] = c0 + Σ c_i·z_i` (the own term dropped, the slope ±1 folded in). A solved row
/// without terms is a constant, and constants are folded into the rows that read them.
fn solve_affine(steps: &mut [Step], lins: &mut Vec<Lin>, node_sums: &[NodeSum], n: usize) {
    let mut konst: Vec<Option<f64>> = vec![None; n];
    for st in steps.iter_mut() {
        let (terms, dterms, c0) = match st.src {
            Src::Lin { l } => {
                let l = &lins[l as usize];
                (l.terms.clone(), l.dterms.clone(), l.c0)
            }
            Src::Node { ns } => (node_sums[ns as usize].terms.clone(), Vec::new(), 0.0),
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
}

/// The steps that a caller reading the unknowns marked in `wanted` needs: the backward closure
/// of the chain from them, in the chain's order.
fn closure(steps: &[Step], rows: &Rows<(u32, bool, bool)>, wanted: &mut [bool]) -> Vec<Step> {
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
}

/// The reduced system replaces the full one in the description's fields and as the form.
fn replace_description(dae: &mut Dae, red: Reduced, pattern: Csc) {
    let keep = &red.keep;
    dae.names = keep.iter().map(|&k| std::mem::take(&mut dae.names[k as usize])).collect();
    dae.units = keep.iter().map(|&k| dae.units[k as usize]).collect();
    dae.differential = keep.iter().map(|&k| dae.differential[k as usize]).collect();
    dae.y0 = keep.iter().map(|&k| dae.y0[k as usize]).collect();
    dae.fixed = keep.iter().map(|&k| dae.fixed[k as usize]).collect();
    dae.pattern = pattern;
    dae.stats.substituted = red.nsub;
    dae.stats.evaluations = red.evaluations();
    dae.stats.merged = red.merged_rows.len();
    dae.stats.differential = dae.differential.iter().filter(|&&d| d).count();
    dae.stats.algebraic = keep.len() - dae.stats.differential;
    dae.stats.nnz = dae.pattern.row_idx.len();
    dae.n = keep.len();
    dae.form = Box::new(red);
}
