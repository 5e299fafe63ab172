//! Stage 5 → 6, emitting the runtime model: the exact Jacobian's sparse pattern, the outputs,
//! the statistics, then [`Dae::assemble`] and, with `substitute`, [`crate::reduce::reduce`].
//!
//! Contract: [`emit`] consumes the [`CheckedStructure`]; it reports only outputs that name no
//! variable (`kirchhoff::unknown_output`, see [`crate::outputs`]). The CSC pattern has one entry
//! per (row, unknown) read, rows sorted within each column; every component's and node sum's
//! Jacobian values are given their positions in it; time events are sorted by time.

use kirchhoff_netlist::{Diagnostic, Netlist};

use crate::check::CheckedStructure;
use crate::dae::{Csc, Dae, StructureStats};
use crate::equations::Equations;
use crate::outputs::resolve_outputs;
use crate::structure::Rows;

/// Emits the runtime model (see the module's contract).
pub(crate) fn emit(
    netlist: &Netlist,
    checked: CheckedStructure,
    substitute: bool,
) -> Result<Dae, Diagnostic> {
    let CheckedStructure { eqs, differential } = checked;
    let Equations {
        decls: _,
        by_name,
        nraw,
        nodes,
        n_node_eqs,
        n_alias,
        names,
        units,
        mut comps,
        mut node_sums,
        origins,
        rows,
        modes,
        surfaces,
        mut time_events,
        y0,
        fixed,
        warnings,
    } = eqs;
    let n = names.len();
    let (col_ptr, row_idx) = sparse_pattern(&rows, n);
    let pos_of = |r: usize, c: usize| -> u32 {
        let s = &row_idx[col_ptr[c]..col_ptr[c + 1]];
        s.binary_search(&r).map_or(u32::MAX, |k| (col_ptr[c] + k) as u32)
    };
    for c in comps.iter_mut() {
        let mut jp = vec![u32::MAX; c.touched.len() * c.neq];
        for (t, &u) in c.touched.iter().enumerate() {
            for j in 0..c.neq {
                jp[t * c.neq + j] = pos_of(c.row0 + j, u as usize);
            }
        }
        c.jac_pos = jp.into_boxed_slice();
    }
    for s in node_sums.iter_mut() {
        s.pos = s.terms.iter().map(|&(u, _)| pos_of(s.row, u as usize)).collect();
    }
    time_events.sort_by(|a, b| a.t.total_cmp(&b.t));

    // Outputs.
    let file_order: Vec<usize> = netlist.components.iter().map(|d| by_name[d.name.as_str()]).collect();
    let outputs = resolve_outputs(netlist, &comps, &file_order, &by_name)?;

    let ndiff = differential.iter().filter(|&&d| d).count();
    let stats = StructureStats {
        components: comps.len(),
        nodes: nodes.len(),
        raw_unknowns: nraw,
        raw_equations: comps.iter().map(|c| c.neq).sum::<usize>() + n_alias + n_node_eqs,
        eliminated: nraw - n,
        differential: ndiff,
        algebraic: n - ndiff,
        surfaces: surfaces.len(),
        modes: modes.len(),
        time_events: time_events.len(),
        nnz: row_idx.len(),
        substituted: 0,
        evaluations: comps.iter().filter(|c| c.neq > 0).count(),
        merged: 0,
    };
    let mut dae = Dae::assemble(
        names,
        units,
        differential,
        y0,
        fixed,
        comps,
        node_sums,
        origins,
        Csc { col_ptr, row_idx },
        modes,
        surfaces,
        time_events,
        outputs,
        stats,
    );
    dae.warnings = warnings;
    if substitute {
        crate::reduce::reduce(&mut dae, &rows);
    }
    Ok(dae)
}

/// The sparse pattern (CSC) of `rows` over `n` unknowns: column pointers and row indices.
fn sparse_pattern(rows: &Rows<(u32, bool, bool)>, n: usize) -> (Vec<usize>, Vec<usize>) {
    // Counting sort by column; rows are visited in order, so each column's rows come sorted.
    let mut count = vec![0usize; n + 1];
    for row in rows.iter() {
        for &(u, _, _) in row {
            count[u as usize + 1] += 1;
        }
    }
    for c in 0..n {
        count[c + 1] += count[c];
    }
    let mut fill = count.clone();
    let mut all_rows = vec![0usize; count[n]];
    for (r, row) in rows.iter().enumerate() {
        for &(u, _, _) in row {
            all_rows[fill[u as usize]] = r;
            fill[u as usize] += 1;
        }
    }
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(all_rows.len());
    col_ptr.push(0);
    for c in 0..n {
        for &r in &all_rows[count[c]..count[c + 1]] {
            // An unknown named twice in one row is one entry.
            if row_idx.len() == *col_ptr.last().unwrap_or(&0) || row_idx.last() != Some(&r) {
                row_idx.push(r);
            }
        }
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}
