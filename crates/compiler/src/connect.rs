//! Stage 3, the flat system: the instances' ports grouped into nodes (across equal, through
//! summing to zero), aliases and constants eliminated by union-find, each class of raw slots
//! one unknown or a constant.
//!
//! Contract: [`connect`] consumes the [`Instances`] and reports, in this order, the first
//! connection that is too short, names an unknown component or port, or joins two domains; a
//! signal node without exactly one writer; constants that conflict (`kirchhoff::conflicting_constants`,
//! pointing where the values meet); unconnected ports and inputs without a default (in file
//! order); signals whose units contradict each other (see [`crate::signals`]); and an electrical
//! circuit with no fixed potential. Otherwise it returns the [`FlatSystem`]: the nodes, the
//! node sums still to be written as equations, every raw slot's [`SlotRef`] and the unknowns'
//! names and units. Each unknown is named after the first raw slot of its class, so that the
//! names do not depend on the order of the unions, that is of the file.

use rustc_hash::FxHashMap as HashMap;

use kirchhoff_model::{Alias, Causality, Domain};
use kirchhoff_netlist::{did_you_mean, Diagnostic, Netlist, PortRef, Span};

use crate::dae::SlotRef;
use crate::err;
use crate::instantiate::{raw_slot_name, slot_name, slot_unit, Instances};
use crate::union_find::{Classes, UnionFind};

/// The instances connected: nodes, aliases and constants resolved into unknowns.
pub(crate) struct FlatSystem<'n> {
    pub(crate) inst: Instances<'n>,
    /// The ports `(component, port)` of each node.
    pub(crate) nodes: Vec<Vec<(usize, usize)>>,
    /// Nodes of three ports or more: the node and its through slots with their signs, to be
    /// summed to zero.
    pub(crate) node_sums_raw: Vec<(usize, Vec<(usize, f64)>)>,
    /// Equations that node joins and input defaults stand for (for the statistics).
    pub(crate) n_node_eqs: usize,
    /// Component aliases (for the statistics).
    pub(crate) n_alias: usize,
    /// For each raw slot held constant ([`SlotRef::Const`]), the raw slot whose constant it is
    /// (a source's, a ground's); `u32::MAX` for the others. What the classes of raw slots are
    /// still needed for after this stage, in a message: kept instead of them.
    pub(crate) held_by: Vec<u32>,
    /// Each raw slot as an unknown with a sign, or a constant.
    pub(crate) slot_ref: Vec<SlotRef>,
    /// Name and unit of each unknown.
    pub(crate) names: Vec<String>,
    pub(crate) units: Vec<&'static str>,
}

/// Ports grouped into nodes: a port's global id is `port_base[component] + port`.
struct Nodes {
    port_base: Vec<usize>,
    np: usize,
    nodes: Vec<Vec<(usize, usize)>>,
    /// Where each port is first named in `connections`.
    first_ref: Vec<Option<Span>>,
    connected: Vec<bool>,
}

/// Connects the instances (see the module's contract).
pub(crate) fn connect<'n>(netlist: &Netlist, mut inst: Instances<'n>) -> Result<FlatSystem<'n>, Diagnostic> {
    let nodes = resolve_nodes(netlist, &inst)?;
    let mut cls = Classes::new(inst.nraw);
    let (node_sums_raw, mut n_node_eqs) = join_nodes(netlist, &inst, &nodes, &mut cls)?;
    n_node_eqs += unconnected_ports(netlist, &inst, &nodes, &mut cls)?;
    let n_alias = component_aliases(netlist, &inst, &nodes, &mut cls)?;
    crate::signals::infer_signal_units(netlist, &mut inst, &nodes.nodes, &nodes.port_base, nodes.np)?;
    check_grounds(netlist, &inst, &nodes, &mut cls)?;
    let Unknowns { slot_ref, held_by, names, units } = unknowns(&inst, &mut cls);
    drop(cls);
    Ok(FlatSystem {
        inst,
        nodes: nodes.nodes,
        node_sums_raw,
        n_node_eqs,
        n_alias,
        held_by,
        slot_ref,
        names,
        units,
    })
}

/// The component and port a reference names, or why it names none.
fn resolve_port(netlist: &Netlist, inst: &Instances, r: &PortRef) -> Result<(usize, usize), Diagnostic> {
    let Some(&ci) = inst.by_name.get(r.component.as_str()) else {
        let mut d = err(
            "kirchhoff::unknown_component",
            format!("no component `{}` in this model", r.component),
            netlist,
        )
        .label(r.span.clone(), "unknown component");
        if let Some(s) = did_you_mean(&r.component, netlist.components.iter().map(|c| c.name.as_str())) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        return Err(d);
    };
    let i = &inst.insts[ci];
    let Some(pi) = i.ports.iter().position(|p| p.name == r.port) else {
        let names: Vec<&str> = i.ports.iter().map(|p| p.name).collect();
        let ty = inst.decls[ci].ty.name;
        let help = match did_you_mean(&r.port, names.iter().copied()) {
            Some(s) => {
                format!("did you mean `{}.{s}`? {ty} has ports: {}", r.component, names.join(", "))
            }
            None => format!("{ty} has ports: {}", names.join(", ")),
        };
        let what = if r.port.is_empty() {
            "a port reference is `component.port`".to_string()
        } else {
            format!("{ty} `{}` has no port `{}`", r.component, r.port)
        };
        return Err(err("kirchhoff::unknown_port", what, netlist)
            .label(r.span.clone(), "unknown port")
            .help(help));
    };
    Ok((ci, pi))
}

/// Resolves the connections into nodes of ports (union-find over (component, port)).
fn resolve_nodes(netlist: &Netlist, inst: &Instances) -> Result<Nodes, Diagnostic> {
    let insts = &inst.insts;
    let mut port_base = Vec::with_capacity(insts.len());
    let mut np = 0;
    for i in insts {
        port_base.push(np);
        np += i.ports.len();
    }
    let mut node_parent = UnionFind::new(np);
    let mut first_ref: Vec<Option<Span>> = vec![None; np];
    let mut connected = vec![false; np];
    for conn in &netlist.connections {
        if conn.ports.len() < 2 {
            let span = conn.ports.first().map_or(0..0, |p| p.span.clone());
            return Err(err(
                "kirchhoff::short_connection",
                "a connection needs at least two ports".into(),
                netlist,
            )
            .label(span, "alone here"));
        }
        let (c0, p0) = resolve_port(netlist, inst, &conn.ports[0])?;
        let d0 = insts[c0].ports[p0].domain;
        let a = port_base[c0] + p0;
        first_ref[a].get_or_insert(conn.ports[0].span.clone());
        connected[a] = true;
        for r in &conn.ports[1..] {
            let (ci, pi) = resolve_port(netlist, inst, r)?;
            let d = insts[ci].ports[pi].domain;
            if d != d0 {
                let (n0, n1) = (&conn.ports[0], r);
                return Err(err(
                    "kirchhoff::domain_mismatch",
                    format!(
                        "port `{}.{}` is {}, `{}.{}` is {}: they cannot be connected",
                        n0.component,
                        n0.port,
                        d0.name(),
                        r.component,
                        r.port,
                        d.name()
                    ),
                    netlist,
                )
                .label(n0.span.clone(), d0.name())
                .label(n1.span.clone(), d.name()));
            }
            let b = port_base[ci] + pi;
            first_ref[b].get_or_insert(r.span.clone());
            connected[b] = true;
            node_parent.union(a, b);
        }
    }
    // Group ports by node.
    let mut node_of_root: HashMap<usize, usize> = HashMap::default();
    let mut nodes: Vec<Vec<(usize, usize)>> = Vec::new();
    for (ci, i) in insts.iter().enumerate() {
        for pi in 0..i.ports.len() {
            let id = port_base[ci] + pi;
            if !connected[id] {
                continue;
            }
            let r = node_parent.find(id);
            let n = *node_of_root.entry(r).or_insert_with(|| {
                nodes.push(Vec::new());
                nodes.len() - 1
            });
            nodes[n].push((ci, pi));
        }
    }
    Ok(Nodes { port_base, np, nodes, first_ref, connected })
}

/// `component.port`.
fn pname(inst: &Instances, ci: usize, pi: usize) -> String {
    format!("{}.{}", inst.decls[ci].name, inst.insts[ci].ports[pi].name)
}

/// Where a port is first named in `connections`, or its component.
fn pspan(inst: &Instances, nodes: &Nodes, ci: usize, pi: usize) -> Span {
    nodes.first_ref[nodes.port_base[ci] + pi].clone().unwrap_or_else(|| inst.insts[ci].span.clone())
}

/// Where raw slot `slot` is written: its port's place in `connections`, or the component.
fn slot_span(inst: &Instances, nodes: &Nodes, slot: usize) -> Span {
    let insts = &inst.insts;
    let ci = insts.partition_point(|i| i.offset <= slot) - 1;
    let k = slot - insts[ci].offset;
    if k >= insts[ci].var_base {
        return insts[ci].span.clone();
    }
    pspan(inst, nodes, ci, insts[ci].port_slot.partition_point(|&s| s as usize <= k) - 1)
}

/// Two constants joined: `first` was fixed before `second`, the report points at `second`,
/// where the values meet.
fn conflict(
    netlist: &Netlist,
    inst: &Instances,
    nodes: &Nodes,
    (first, second): (usize, usize),
) -> Diagnostic {
    let raw_name = |slot: usize| raw_slot_name(&inst.decls, &inst.insts, slot);
    err(
        "kirchhoff::conflicting_constants",
        format!("`{}` and `{}` are joined but fixed to different values", raw_name(first), raw_name(second)),
        netlist,
    )
    .label(slot_span(inst, nodes, second), format!("`{}` fixed here", raw_name(second)))
    .label(slot_span(inst, nodes, first), format!("`{}` fixed here", raw_name(first)))
    .help("two sources (or grounds at different levels) impose different values on one node")
}

/// Joins the slots of every node: a signal node's inputs to its one writer; a physical node's
/// across slots, and for two ports its through slots with opposite signs. Returns the node sums
/// of nodes of three ports or more, and the number of equations the joins stand for.
#[allow(clippy::type_complexity)]
fn join_nodes(
    netlist: &Netlist,
    inst: &Instances,
    nodes: &Nodes,
    cls: &mut Classes,
) -> Result<(Vec<(usize, Vec<(usize, f64)>)>, usize), Diagnostic> {
    let insts = &inst.insts;
    let conflict = |c| conflict(netlist, inst, nodes, c);
    let mut node_sums_raw: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
    let mut n_node_eqs = 0;
    for (n, ports) in nodes.nodes.iter().enumerate() {
        let domain = insts[ports[0].0].ports[ports[0].1].domain;
        let slot = |&(ci, pi): &(usize, usize)| insts[ci].offset + insts[ci].port_slot[pi] as usize;
        if domain == Domain::Signal {
            let writers: Vec<_> = ports
                .iter()
                .filter(|&&(ci, pi)| insts[ci].ports[pi].causality == Causality::Output)
                .collect();
            if writers.len() != 1 {
                let names: Vec<String> =
                    ports.iter().map(|&(c, p)| format!("`{}`", pname(inst, c, p))).collect();
                let mut d = if writers.is_empty() {
                    err(
                        "kirchhoff::undriven_signal",
                        format!("signal node {} has no output driving it", names.join(", ")),
                        netlist,
                    )
                    .help("connect exactly one signal output (a block's `y`, a sensor) to these inputs")
                } else {
                    err(
                        "kirchhoff::signal_conflict",
                        format!("signal node {} is driven by {} outputs", names.join(", "), writers.len()),
                        netlist,
                    )
                    .help("a signal has exactly one writer; use a Sum block to combine signals")
                };
                for &&(c, p) in &writers {
                    d = d.label(pspan(inst, nodes, c, p), "output");
                }
                if writers.is_empty() {
                    d = d.label(pspan(inst, nodes, ports[0].0, ports[0].1), "input");
                }
                return Err(d);
            }
            let w = slot(writers[0]);
            for p in ports {
                cls.union(slot(p), w, 1.0).map_err(conflict)?;
            }
            n_node_eqs += ports.len() - 1;
            continue;
        }
        let a0 = slot(&ports[0]);
        for p in &ports[1..] {
            cls.union(slot(p), a0, 1.0).map_err(conflict)?;
        }
        n_node_eqs += ports.len();
        if ports.len() == 2 {
            cls.union(slot(&ports[1]) + 1, slot(&ports[0]) + 1, -1.0).map_err(conflict)?;
        } else {
            node_sums_raw.push((n, ports.iter().map(|p| (slot(p) + 1, 1.0)).collect()));
        }
    }
    Ok((node_sums_raw, n_node_eqs))
}

/// Unconnected ports: the errors in file order, then the defaults of unconnected inputs bound.
/// Returns the number of defaults.
fn unconnected_ports(
    netlist: &Netlist,
    inst: &Instances,
    nodes: &Nodes,
    cls: &mut Classes,
) -> Result<usize, Diagnostic> {
    let (insts, port_base, connected) = (&inst.insts, &nodes.port_base, &nodes.connected);
    for decl in &netlist.components {
        let ci = inst.by_name[decl.name.as_str()];
        let i = &insts[ci];
        for (pi, p) in i.ports.iter().enumerate() {
            if connected[port_base[ci] + pi] {
                continue;
            }
            match p.causality {
                Causality::Output | Causality::Input { default: Some(_) } => {}
                Causality::Input { default: None } => {
                    return Err(err(
                        "kirchhoff::unconnected_input",
                        format!("signal input `{}` is not connected", pname(inst, ci, pi)),
                        netlist,
                    )
                    .label(i.span.clone(), "this component")
                    .help(format!("connect `{}` to a signal output", pname(inst, ci, pi))));
                }
                Causality::Acausal => {
                    return Err(err(
                        "kirchhoff::unconnected_port",
                        format!("{} port `{}` is not connected", p.domain.name(), pname(inst, ci, pi)),
                        netlist,
                    )
                    .label(i.span.clone(), "this component")
                    .help(format!(
                        "connect `{}` to another {} port in `connections`",
                        pname(inst, ci, pi),
                        p.domain.name()
                    )));
                }
            }
        }
    }
    let mut n_defaults = 0;
    for (ci, i) in insts.iter().enumerate() {
        for (pi, p) in i.ports.iter().enumerate() {
            if connected[port_base[ci] + pi] {
                continue;
            }
            if let Causality::Input { default: Some(v) } = p.causality {
                cls.bind(i.offset + i.port_slot[pi] as usize, v)
                    .map_err(|c| conflict(netlist, inst, nodes, c))?;
                n_defaults += 1;
            }
        }
    }
    Ok(n_defaults)
}

/// The components' own aliases (`Alias::Slots`, `Alias::Const`); returns how many.
fn component_aliases(
    netlist: &Netlist,
    inst: &Instances,
    nodes: &Nodes,
    cls: &mut Classes,
) -> Result<usize, Diagnostic> {
    let conflict = |c| conflict(netlist, inst, nodes, c);
    let mut n_alias = 0;
    for i in &inst.insts {
        for a in i.model.aliases() {
            n_alias += 1;
            match a {
                Alias::Slots { a, b, sign } => {
                    cls.union(i.offset + a, i.offset + b, sign).map_err(conflict)?
                }
                Alias::Const { a, value } => cls.bind(i.offset + a, value).map_err(conflict)?,
            }
        }
    }
    Ok(n_alias)
}

/// Floating electrical circuits: every island of electrical ports needs a fixed potential.
fn check_grounds(
    netlist: &Netlist,
    inst: &Instances,
    nodes: &Nodes,
    cls: &mut Classes,
) -> Result<(), Diagnostic> {
    let (decls, insts, port_base) = (&inst.decls, &inst.insts, &nodes.port_base);
    let mut island = UnionFind::new(nodes.np);
    for ports in &nodes.nodes {
        if insts[ports[0].0].ports[ports[0].1].domain != Domain::Electrical {
            continue;
        }
        let a = port_base[ports[0].0] + ports[0].1;
        for p in &ports[1..] {
            island.union(a, port_base[p.0] + p.1);
        }
    }
    for (ci, i) in insts.iter().enumerate() {
        let el: Vec<usize> =
            (0..i.ports.len()).filter(|&pi| i.ports[pi].domain == Domain::Electrical).collect();
        for w in el.windows(2) {
            island.union(port_base[ci] + w[0], port_base[ci] + w[1]);
        }
    }
    let mut grounded: HashMap<usize, bool> = HashMap::default();
    let mut members: HashMap<usize, Vec<(usize, usize)>> = HashMap::default();
    for (ci, i) in insts.iter().enumerate() {
        for (pi, p) in i.ports.iter().enumerate() {
            if p.domain != Domain::Electrical {
                continue;
            }
            let r = island.find(port_base[ci] + pi);
            let (cr, _) = cls.find(i.offset + i.port_slot[pi] as usize);
            let g = grounded.entry(r).or_insert(false);
            *g |= cls.constant[cr].is_some();
            members.entry(r).or_default().push((ci, pi));
        }
    }
    // Report the floating circuit, and its components, in the order of the file.
    let in_file_order = |cs: &mut Vec<usize>| {
        cs.sort_by_key(|&c| (decls[c].span.start, c));
        cs.dedup();
    };
    let mut floating: Vec<(usize, usize)> = grounded
        .iter()
        .filter(|(_, &g)| !g)
        .map(|(&r, _)| (members[&r].iter().map(|&(c, _)| decls[c].span.start).min().unwrap_or(0), r))
        .collect();
    floating.sort_unstable();
    if let Some(&(_, r)) = floating.first() {
        let mut cs: Vec<usize> = members[&r].iter().map(|&(c, _)| c).collect();
        in_file_order(&mut cs);
        let mut d = err(
            "kirchhoff::floating_circuit",
            format!(
                "the circuit of {} has no ground: its potentials are not fixed",
                cs.iter().map(|&c| format!("`{}`", decls[c].name)).collect::<Vec<_>>().join(", ")
            ),
            netlist,
        )
        .help("add a `Ground` component and connect its `p` to one node of this circuit");
        d = d.label(insts[cs[0]].span.clone(), "part of the floating circuit");
        return Err(d);
    }
    Ok(())
}

/// What [`unknowns`] gives (see [`FlatSystem`]).
struct Unknowns {
    slot_ref: Vec<SlotRef>,
    held_by: Vec<u32>,
    names: Vec<String>,
    units: Vec<&'static str>,
}

/// Classes → unknowns: every raw slot's [`SlotRef`] (and the slot holding each constant one),
/// and the unknowns' names and units.
fn unknowns(inst: &Instances, cls: &mut Classes) -> Unknowns {
    let (decls, insts, nraw) = (&inst.decls, &inst.insts, inst.nraw);
    // Each unknown is the value of the first slot of its class (which slot is the union-find
    // root depends on the order of the unions, that is of the file): its name and its sign.
    let mut unknown_of_root: Vec<u32> = vec![u32::MAX; nraw];
    let mut first_sign: Vec<f64> = vec![1.0; nraw];
    // The first slot of each unknown's class and its component, named once they are counted
    // (so that the names and units take exactly the room they need).
    let mut first: Vec<(u32, u32)> = Vec::new();
    let mut slot_ref = Vec::with_capacity(nraw);
    let mut held_by = vec![u32::MAX; nraw];
    let mut ci = 0;
    for (s, held) in held_by.iter_mut().enumerate() {
        while insts[ci].offset + insts[ci].nslots <= s {
            ci += 1;
        }
        let (r, sign) = cls.find(s);
        let sr = if let Some((v, w)) = cls.constant[r] {
            *held = w as u32;
            SlotRef::Const(sign * v)
        } else {
            if unknown_of_root[r] == u32::MAX {
                unknown_of_root[r] = first.len() as u32;
                first_sign[r] = sign;
                first.push((ci as u32, (s - insts[ci].offset) as u32));
            }
            // value(s) = sign·value(root) and value(root) = first_sign·value(first slot).
            SlotRef::Var { idx: unknown_of_root[r], sign: sign * first_sign[r] }
        };
        slot_ref.push(sr);
    }
    drop((unknown_of_root, first_sign));
    let mut names = Vec::with_capacity(first.len());
    let mut units = Vec::with_capacity(first.len());
    for &(ci, k) in &first {
        let (ci, k) = (ci as usize, k as usize);
        names.push(slot_name(&decls[ci].name, &insts[ci], k));
        units.push(slot_unit(&insts[ci], k));
    }
    Unknowns { slot_ref, held_by, names, units }
}
