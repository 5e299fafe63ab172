//! Stage 4, the checked structure: equations against unknowns, a maximum matching, index 1.
//!
//! Contract: [`check`] consumes the [`Equations`] and marks the differential unknowns (those
//! whose derivative some row reads). It reports a model whose equations cannot determine its
//! unknowns (`kirchhoff::structurally_singular`: the over- and under-determined parts named in
//! the netlist's words, equations in the order of the file) and a model of index > 1
//! (`kirchhoff::high_index`: the constraints, the states they fix and the components holding
//! those states), or returns the [`CheckedStructure`]. The matchings themselves are
//! [`crate::structure`]'s.

use kirchhoff_netlist::{Diagnostic, Netlist};

use crate::dae::{CompiledComponent, Origin, SlotRef};
use crate::equations::Equations;
use crate::err;
use crate::structure::{maximum_matching, over_determined, under_determined, Rows};

/// Equations that determine their unknowns, of index 1.
pub(crate) struct CheckedStructure<'n> {
    pub(crate) eqs: Equations<'n>,
    /// Whether each unknown's derivative appears.
    pub(crate) differential: Vec<bool>,
}

/// Checks the structure (see the module's contract).
pub(crate) fn check<'n>(netlist: &Netlist, eqs: Equations<'n>) -> Result<CheckedStructure<'n>, Diagnostic> {
    let (rows, n) = (&eqs.rows, eqs.names.len());
    let mut differential = vec![false; n];
    for row in rows.iter() {
        for &(u, _, d) in row {
            if d {
                differential[u as usize] = true;
            }
        }
    }
    let full: Rows<u32> = rows.filter_map(|&(u, _, _)| Some(u));
    let m = maximum_matching(&full, n);
    if rows.len() != n || m.iter().any(Option::is_none) {
        return Err(singular(netlist, &eqs, &full, &m));
    }
    // Index 1: the matrix [∂F/∂ẏ_differential, ∂F/∂y_algebraic] must be structurally regular.
    let index_rows: Rows<u32> =
        rows.filter_map(|&(u, y, d)| (if differential[u as usize] { d } else { y }).then_some(u));
    let m1 = maximum_matching(&index_rows, n);
    if m1.iter().any(Option::is_none) {
        return Err(high_index(netlist, &eqs, &differential, &index_rows, &m1));
    }
    Ok(CheckedStructure { eqs, differential })
}

/// Up to eight rows, described.
fn describe_rows(eqs: &Equations, rs: &[usize]) -> String {
    let mut v: Vec<String> = rs.iter().take(8).map(|&r| eqs.origins[r].text(&eqs.comps)).collect();
    if rs.len() > 8 {
        v.push(format!("and {} more", rs.len() - 8));
    }
    v.join(", ")
}

/// Up to eight unknowns, named.
fn describe_unknowns(eqs: &Equations, us: &[usize]) -> String {
    let mut v: Vec<String> = us.iter().take(8).map(|&u| format!("`{}`", eqs.names[u])).collect();
    if us.len() > 8 {
        v.push(format!("and {} more", us.len() - 8));
    }
    v.join(", ")
}

/// Diagnostics list equations in the order of the file (components are compiled in name
/// order); node sums come last.
fn row_file_pos(eqs: &Equations, r: usize) -> usize {
    match eqs.origins[r] {
        Origin::Component { comp, .. } => eqs.decls[comp].span.start,
        Origin::Node { .. } => usize::MAX,
    }
}

/// The error for equations that cannot determine the unknowns (`m` a maximum matching of `full`).
fn singular(netlist: &Netlist, eqs: &Equations, full: &Rows<u32>, m: &[Option<u32>]) -> Diagnostic {
    let (neq, n) = (eqs.rows.len(), eqs.names.len());
    let (mut over_rows, over_cols) = over_determined(full, n, m);
    let (mut under_rows, under_cols) = under_determined(full, n, m);
    over_rows.sort_by_key(|&r| (row_file_pos(eqs, r), r));
    under_rows.sort_by_key(|&r| (row_file_pos(eqs, r), r));
    let mut msg = if neq == n {
        format!("the model's {n} equations cannot determine its {n} unknowns (structurally singular)")
    } else {
        format!("the model has {neq} equations for {n} unknowns")
    };
    let plural = |k: usize, what: &str| format!("{k} {what}{}", if k == 1 { "" } else { "s" });
    if !over_rows.is_empty() {
        msg.push_str(&format!(
            "; over-determined: {} ({}) for only {} ({})",
            plural(over_rows.len(), "equation"),
            describe_rows(eqs, &over_rows),
            plural(over_cols.len(), "unknown"),
            describe_unknowns(eqs, &over_cols),
        ));
    }
    if !under_cols.is_empty() {
        if under_rows.is_empty() {
            msg.push_str(&format!(
                "; under-determined: no equation determines {}",
                describe_unknowns(eqs, &under_cols)
            ));
        } else {
            msg.push_str(&format!(
                "; under-determined: {} ({}) in only {} ({})",
                plural(under_cols.len(), "unknown"),
                describe_unknowns(eqs, &under_cols),
                plural(under_rows.len(), "equation"),
                describe_rows(eqs, &under_rows),
            ));
        }
    }
    let mut d = err("kirchhoff::structurally_singular", msg, netlist).help(
        "check for a missing component (a source, a ground, a volume on a node) or a doubled \
         constraint (two voltage sources in parallel, two current or flow sources in series)",
    );
    let mut labelled: Vec<usize> = Vec::new();
    let mut label = |d: Diagnostic, comp: usize, text: String| {
        if labelled.contains(&comp) || labelled.len() >= 6 {
            return d;
        }
        labelled.push(comp);
        d.label(eqs.decls[comp].span.clone(), text)
    };
    for &r in &over_rows {
        if let Origin::Component { comp, what } = eqs.origins[r] {
            d = label(d, comp, format!("over-determined ({what})"));
        }
    }
    for &u in &under_cols {
        if let Some(comp) = owner_of_unknown(&eqs.comps, u) {
            d = label(d, comp, format!("`{}` is not determined", eqs.names[u]));
        }
    }
    d
}

/// The error for a model of index > 1 (`m1` a maximum matching of `index_rows`).
fn high_index(
    netlist: &Netlist,
    eqs: &Equations,
    differential: &[bool],
    index_rows: &Rows<u32>,
    m1: &[Option<u32>],
) -> Diagnostic {
    let (rows, origins, comps, decls) = (&eqs.rows, &eqs.origins, &eqs.comps, &eqs.decls);
    // The equations that cannot be solved for the derivatives and algebraic unknowns: they
    // constrain states (differential unknowns) without involving any derivative.
    let (mut bad, _) = over_determined(index_rows, eqs.names.len(), m1);
    bad.sort_by_key(|&r| (row_file_pos(eqs, r), r));
    let mut states: Vec<usize> = bad
        .iter()
        .flat_map(|&r| {
            rows[r].iter().filter(|&&(u, y, _)| y && differential[u as usize]).map(|&(u, _, _)| u as usize)
        })
        .collect();
    states.sort_unstable();
    states.dedup();
    // The components whose equations differentiate those states (the capacitor, the coil).
    let mut holders: Vec<usize> = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        if let Origin::Component { comp, .. } = origins[r] {
            if row.iter().any(|&(u, _, d)| d && states.binary_search(&(u as usize)).is_ok())
                && !holders.contains(&comp)
            {
                holders.push(comp);
            }
        }
    }
    let held_by = if holders.is_empty() {
        String::new()
    } else {
        let hs: Vec<String> =
            holders.iter().take(8).map(|&c| format!("{} `{}`", comps[c].type_name, comps[c].name)).collect();
        format!(" (the state{} of {})", if states.len() == 1 { "" } else { "s" }, hs.join(", "))
    };
    let mut d = err(
        "kirchhoff::high_index",
        format!(
            "the model has index > 1: {} constrain{} the state{} {}{held_by} algebraically",
            describe_rows(eqs, &bad),
            if bad.len() == 1 { "s" } else { "" },
            if states.len() == 1 { "" } else { "s" },
            describe_unknowns(eqs, &states)
        ),
        netlist,
    )
    .help(
        "a state is fixed by an algebraic constraint (a capacitor directly across a voltage source, an \
         inductor in series with a current source): add the resistance or compliance that separates them",
    );
    let mut labelled: Vec<usize> = Vec::new();
    for &r in &bad {
        if let Origin::Component { comp, what } = origins[r] {
            if !labelled.contains(&comp) && labelled.len() < 6 {
                labelled.push(comp);
                d = d.label(decls[comp].span.clone(), format!("constraint ({what})"));
            }
        }
    }
    for &comp in &holders {
        if !labelled.contains(&comp) && labelled.len() < 6 {
            labelled.push(comp);
            d = d.label(decls[comp].span.clone(), "its state");
        }
    }
    d
}

/// The component whose local slots include unknown `u`.
fn owner_of_unknown(comps: &[CompiledComponent], u: usize) -> Option<usize> {
    comps
        .iter()
        .position(|c| c.slots.iter().any(|s| matches!(s, SlotRef::Var { idx, .. } if *idx as usize == u)))
}
