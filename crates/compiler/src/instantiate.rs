//! Stage 2, instances: every declaration of the netlist built by its `ComponentType` from its
//! validated parameters (units converted to SI), in the canonical order of component names.
//!
//! Contract: [`instantiate`] either reports the first declaration whose parameters are invalid
//! (`kirchhoff::invalid_parameters`) or that has more local variables than a [`Pattern`] can
//! follow (`kirchhoff::too_many_slots`), or returns the [`Instances`]: each component with its
//! ports and the layout of its local slots (ports first, `across` then `through`, then its own
//! variables), all components' slots laid out one after the other ("raw slots"). Nothing is
//! connected yet. The order of the file (components, connections, ports within a connection)
//! changes neither the unknowns, nor the equations and their signs, nor the results.

use rustc_hash::FxHashMap as HashMap;

use kirchhoff_model::{Domain, Model, Pattern, Port};
use kirchhoff_netlist::{ComponentDecl, Diagnostic, Netlist, Span};

use crate::err;

/// A component while compiling.
pub(crate) struct Inst {
    pub(crate) model: Box<dyn Model>,
    pub(crate) ports: Vec<Port>,
    /// The first local slot of each port.
    pub(crate) port_slot: Vec<u16>,
    /// The first local slot of the component's own variables.
    pub(crate) var_base: usize,
    pub(crate) var_names: Vec<(&'static str, &'static str)>,
    /// Unit of each signal port as inferred, by port index (`"1"` when unknown; empty when no
    /// unit is known, so that physical components allocate nothing).
    pub(crate) signal_units: Vec<&'static str>,
    pub(crate) nslots: usize,
    /// The component's first raw slot.
    pub(crate) offset: usize,
    pub(crate) span: Span,
}

/// The components of a netlist, built, in the canonical (name) order.
pub(crate) struct Instances<'n> {
    /// The declarations, sorted by name; `decls[ci]` declares `insts[ci]`.
    pub(crate) decls: Vec<&'n ComponentDecl>,
    pub(crate) insts: Vec<Inst>,
    /// Index of each component by name.
    pub(crate) by_name: HashMap<&'n str, usize>,
    /// The number of raw slots of all components.
    pub(crate) nraw: usize,
}

/// Builds every component of `netlist` (see the module's contract).
pub(crate) fn instantiate(netlist: &Netlist) -> Result<Instances<'_>, Diagnostic> {
    // In the canonical order of component names: the unknowns, the equations and their signs
    // then do not depend on the order of the file (components, connections, ports within a
    // connection), and neither do the results, to the last bit.
    // Sorted by the first eight bytes of the name as a number first (most names differ there),
    // the whole name where those are equal: the order of names, stable, with fewer string
    // comparisons.
    let prefix = |name: &str| {
        let mut k = [0u8; 8];
        let n = name.len().min(8);
        k[..n].copy_from_slice(&name.as_bytes()[..n]);
        u64::from_be_bytes(k)
    };
    let mut keyed: Vec<(u64, &ComponentDecl)> =
        netlist.components.iter().map(|d| (prefix(&d.name), d)).collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.name.cmp(&b.1.name)));
    let decls: Vec<&ComponentDecl> = keyed.into_iter().map(|(_, d)| d).collect();
    let mut insts = Vec::with_capacity(decls.len());
    let mut offset = 0;
    let mut by_name: HashMap<&str, usize> =
        HashMap::with_capacity_and_hasher(decls.len(), Default::default());
    for (ci, decl) in decls.iter().enumerate() {
        let model = (decl.ty.build)(&decl.params).map_err(|m| {
            err("kirchhoff::invalid_parameters", format!("{} `{}`: {m}", decl.ty.name, decl.name), netlist)
                .label(decl.span.clone(), "this component")
        })?;
        let ports = model.ports();
        let mut port_slot = Vec::with_capacity(ports.len());
        let mut k = 0;
        for p in &ports {
            port_slot.push(k as u16);
            k += p.slots();
        }
        let var_base = k;
        let var_names: Vec<_> = model.variables().iter().map(|v| (v.name, v.unit)).collect();
        let nslots = k + var_names.len();
        if nslots > Pattern::MAX_SLOTS {
            return Err(err(
                "kirchhoff::too_many_slots",
                format!(
                    "{} `{}` has {nslots} local variables; at most {} are supported",
                    decl.ty.name,
                    decl.name,
                    Pattern::MAX_SLOTS
                ),
                netlist,
            ));
        }
        by_name.insert(decl.name.as_str(), ci);
        let signal_units = Vec::new();
        insts.push(Inst {
            model,
            signal_units,
            ports,
            port_slot,
            var_base,
            var_names,
            nslots,
            offset,
            span: decl.span.clone(),
        });
        offset += nslots;
    }
    Ok(Instances { decls, insts, by_name, nraw: offset })
}

/// The name of raw slot `slot` (component slots laid out one after the other by `offset`).
pub(crate) fn raw_slot_name(decls: &[&ComponentDecl], insts: &[Inst], slot: usize) -> String {
    let ci = insts.partition_point(|i| i.offset <= slot) - 1;
    slot_name(&decls[ci].name, &insts[ci], slot - insts[ci].offset)
}

/// What a component's local slots are named after and take their units from: its ports and
/// their first slots, its own variables. Borrowed from an [`Inst`], or from a compiled
/// component's model asked again (for a message, once the instances are gone).
pub(crate) struct Layout<'a> {
    pub(crate) ports: &'a [Port],
    pub(crate) port_slot: &'a [u16],
    pub(crate) var_base: usize,
    pub(crate) var_names: &'a [(&'static str, &'static str)],
    pub(crate) signal_units: &'a [&'static str],
}

impl Inst {
    /// The layout of the component's slots.
    pub(crate) fn layout(&self) -> Layout<'_> {
        Layout {
            ports: &self.ports,
            port_slot: &self.port_slot,
            var_base: self.var_base,
            var_names: &self.var_names,
            signal_units: &self.signal_units,
        }
    }
}

/// The name of local slot `k` of component `cname`: `r1.p.v`, `r1.i`, `gain.y`.
pub(crate) fn slot_name(cname: &str, inst: &Inst, k: usize) -> String {
    layout_slot_name(cname, &inst.layout(), k)
}

/// [`slot_name`] of a [`Layout`].
pub(crate) fn layout_slot_name(cname: &str, inst: &Layout, k: usize) -> String {
    if k >= inst.var_base {
        return dotted(&[cname, inst.var_names[k - inst.var_base].0]);
    }
    let pi = inst.port_slot.partition_point(|&s| s as usize <= k) - 1;
    let p = &inst.ports[pi];
    if p.domain == Domain::Signal {
        dotted(&[cname, p.name])
    } else if k == inst.port_slot[pi] as usize {
        dotted(&[cname, p.name, p.domain.across().0])
    } else {
        dotted(&[cname, p.name, p.domain.through().map_or("", |t| t.0)])
    }
}

/// The SI unit of local slot `k` of a component.
pub(crate) fn slot_unit(inst: &Inst, k: usize) -> &'static str {
    layout_slot_unit(&inst.layout(), k)
}

/// [`slot_unit`] of a [`Layout`].
pub(crate) fn layout_slot_unit(inst: &Layout, k: usize) -> &'static str {
    if k >= inst.var_base {
        return inst.var_names[k - inst.var_base].1;
    }
    let pi = inst.port_slot.partition_point(|&s| s as usize <= k) - 1;
    let p = &inst.ports[pi];
    if p.domain == Domain::Signal {
        inst.signal_units.get(pi).copied().unwrap_or("1")
    } else if k == inst.port_slot[pi] as usize {
        p.domain.across().1
    } else {
        p.domain.through().map_or("1", |t| t.1)
    }
}

/// The non-empty `parts` joined by dots (`r1.p.v`), built by hand rather than with `format!`: a
/// large model names hundreds of thousands of these.
pub(crate) fn dotted(parts: &[&str]) -> String {
    let mut s = String::with_capacity(parts.iter().map(|p| p.len() + 1).sum());
    for p in parts.iter().filter(|p| !p.is_empty()) {
        if !s.is_empty() {
            s.push('.');
        }
        s.push_str(p);
    }
    s
}
