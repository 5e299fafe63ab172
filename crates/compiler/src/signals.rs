//! The units of the signals (for headers and plots), part of connecting the instances.
//!
//! Contract: [`infer_signal_units`] numbers the signals (one per signal node, one per
//! unconnected signal port), infers their units from the components' `unit_rules` with
//! [`crate::units::infer`] and records each known unit in [`Inst::signal_units`]; or reports
//! the first component whose signals' units contradict each other (`kirchhoff::unit_mismatch`),
//! labelled at the components that fixed the other units.

use kirchhoff_model::Domain;
use kirchhoff_netlist::{ComponentDecl, Diagnostic, Netlist};

use crate::err;
use crate::instantiate::{Inst, Instances};

/// Infers the signals' units (see the module's contract). `nodes` are the ports of each node,
/// `port_base[c] + p` the global id of port `p` of component `c`, `np` the number of ports.
pub(crate) fn infer_signal_units(
    netlist: &Netlist,
    inst: &mut Instances,
    nodes: &[Vec<(usize, usize)>],
    port_base: &[usize],
    np: usize,
) -> Result<(), Diagnostic> {
    let (decls, insts) = (&inst.decls, &mut inst.insts);
    let mut unknown = vec![usize::MAX; np];
    let mut n_sig = 0;
    for ports in nodes {
        if insts[ports[0].0].ports[ports[0].1].domain == Domain::Signal {
            for &(ci, pi) in ports {
                unknown[port_base[ci] + pi] = n_sig;
            }
            n_sig += 1;
        }
    }
    for (ci, i) in insts.iter().enumerate() {
        for (pi, p) in i.ports.iter().enumerate() {
            if p.domain == Domain::Signal && unknown[port_base[ci] + pi] == usize::MAX {
                unknown[port_base[ci] + pi] = n_sig;
                n_sig += 1;
            }
        }
    }
    let rules: Vec<_> = insts
        .iter()
        .enumerate()
        .map(|(ci, i)| (ci, i.model.unit_rules(&decls[ci].params)))
        .filter(|(_, r)| !r.is_empty())
        .collect();
    let result = {
        let insts: &[Inst] = insts;
        let of = |ci: usize, pi: usize| {
            let i = &insts[ci];
            (pi < i.ports.len() && i.ports[pi].domain == Domain::Signal).then(|| unknown[port_base[ci] + pi])
        };
        crate::units::infer(n_sig, rules, of).map_err(|c| unit_conflict(netlist, decls, insts, &c, of))
    };
    let dims = result?;
    for (ci, i) in insts.iter_mut().enumerate() {
        for (pi, p) in i.ports.iter().enumerate() {
            if p.domain == Domain::Signal {
                if let Some(d) = dims[unknown[port_base[ci] + pi]] {
                    i.signal_units.resize(i.ports.len(), "1");
                    i.signal_units[pi] = d.symbol();
                }
            }
        }
    }
    Ok(())
}

/// The error for signals whose units contradict each other at component `c.component`, with a
/// label at each other component that fixed one of its signals' units. `of(component, port)` is
/// the signal unknown of a port (`None` for a physical port).
fn unit_conflict(
    netlist: &Netlist,
    decls: &[&ComponentDecl],
    insts: &[Inst],
    c: &crate::units::Conflict,
    of: impl Fn(usize, usize) -> Option<usize>,
) -> Diagnostic {
    let ci = c.component;
    let (decl, inst) = (decls[ci], &insts[ci]);
    let port = |pi: usize| inst.ports[pi].name;
    let dim = |pi: usize| of(ci, pi).and_then(|u| c.dims[u]);
    let sym = |d: Option<kirchhoff_model::units::Dimension>| d.map_or("of unknown unit", |d| d.symbol());
    let rule = sym(Some(c.rule.dim));
    let message = match c.rule.terms[..] {
        // A port whose unit the component fixes itself (a sensor's output, a source's input)...
        [(p, _)] if dim(p).is_some() => {
            if of(ci, p).and_then(|u| c.set_by[u]) == Some(ci) {
                // ... and fixes differently through another of its parameters.
                format!("its parameters give `{}` two units, {} and {rule}", port(p), sym(dim(p)))
            } else {
                format!("`{}` is in {rule}, but the signal it is connected to is in {}", port(p), sym(dim(p)))
            }
        }
        _ => {
            let found: Vec<String> = (0..inst.ports.len())
                .filter(|&pi| inst.ports[pi].domain == Domain::Signal)
                .map(|pi| format!("`{}` is {}", port(pi), sym(dim(pi))))
                .collect();
            format!("the units of its signals do not agree: {}", found.join(", "))
        }
    };
    let relation = match c.rule.terms[..] {
        [(y, 1), (u, -1)] if c.rule.dim.is_dimensionless() => {
            format!("`{}` and `{}` must have the same unit", port(y), port(u))
        }
        [(y, 1), (u, -1)] => format!("unit of `{}` = {rule} × unit of `{}`", port(y), port(u)),
        [(p, 1)] => format!("`{}` must be {rule} here", port(p)),
        ref terms => {
            let lhs: Vec<String> = terms.iter().map(|&(pi, e)| format!("`{}`^{e}", port(pi))).collect();
            format!("{} must be {rule}", lhs.join(" · "))
        }
    };
    let mut d =
        err("kirchhoff::unit_mismatch", format!("{} `{}`: {message}", decl.ty.name, decl.name), netlist)
            .label(decl.span.clone(), "this component")
            .help(format!(
                "{relation}; the units come from sensors, from the inputs of physical components and from \
             parameters written with a unit (a bare number's unit is unknown)"
            ));
    // Where the units this component disagrees with were fixed: other components, once each.
    let mut labelled: Vec<usize> = Vec::new();
    for pi in 0..inst.ports.len() {
        let Some(u) = of(ci, pi) else { continue };
        if let (Some(o), Some(dm)) = (c.set_by[u].filter(|&o| o != ci), c.dims[u]) {
            if !labelled.contains(&o) {
                labelled.push(o);
                d = d.label(decls[o].span.clone(), format!("`{}` is {} from here", port(pi), dm.symbol()));
            }
        }
    }
    d
}
