//! Netlist → [`Dae`]: instantiate, connect, eliminate aliases, analyse structure, emit.

use rustc_hash::FxHashMap as HashMap;

use kirchhoff_model::{Alias, Causality, Domain, Eval, Model, Pattern, Port, Start};
use kirchhoff_netlist::{did_you_mean, ComponentDecl, Diagnostic, Netlist, PortRef, Span};

use crate::dae::{
    CompiledComponent, Csc, Dae, NodeSum, Origin, Output, SlotRef, StructureStats, SurfaceInfo, TimeEvent,
};
use crate::structure::{maximum_matching, over_determined, under_determined, Rows};

/// A component while compiling.
struct Inst {
    model: Box<dyn Model>,
    ports: Vec<Port>,
    port_slot: Vec<u16>,
    var_base: usize,
    var_names: Vec<(&'static str, &'static str)>,
    /// Unit of each signal port as inferred, by port index (`"1"` when unknown; empty when no
    /// unit is known, so that physical components allocate nothing).
    signal_units: Vec<&'static str>,
    nslots: usize,
    offset: usize,
    span: Span,
}

/// Union-find over raw slots with a sign on each edge and an optional constant per class.
struct Classes {
    parent: Vec<u32>,
    sign: Vec<f64>,
    constant: Vec<Option<(f64, usize)>>,
}

impl Classes {
    fn new(n: usize) -> Self {
        Classes { parent: (0..n as u32).collect(), sign: vec![1.0; n], constant: vec![None; n] }
    }
    /// Root of `i` and the sign with `value(i) = sign · value(root)`.
    fn find(&mut self, i: usize) -> (usize, f64) {
        let mut s = 1.0;
        let mut r = i;
        while self.parent[r] as usize != r {
            s *= self.sign[r];
            r = self.parent[r] as usize;
        }
        // Path compression.
        let mut j = i;
        let mut sj = s;
        while self.parent[j] as usize != r {
            let next = self.parent[j] as usize;
            let snext = sj * self.sign[j];
            self.parent[j] = r as u32;
            self.sign[j] = sj;
            j = next;
            sj = snext;
        }
        (r, s)
    }
    /// `value(a) = sign · value(b)`. Returns the conflicting constants on failure.
    fn union(&mut self, a: usize, b: usize, sign: f64) -> Result<(), (usize, usize)> {
        let (ra, sa) = self.find(a);
        let (rb, sb) = self.find(b);
        if ra == rb {
            return Ok(());
        }
        // value(ra) = sa·value(a) = sa·sign·sb·value(rb)
        let s = sa * sign * sb;
        let ca = self.constant[ra];
        let cb = self.constant[rb];
        self.parent[ra] = rb as u32;
        self.sign[ra] = s;
        match (ca, cb) {
            (Some((va, wa)), Some((vb, wb))) if !same_value(va, s * vb) => {
                return Err((wa, wb));
            }
            (Some((va, wa)), None) => self.constant[rb] = Some((s * va, wa)),
            _ => {}
        }
        Ok(())
    }
    fn bind(&mut self, a: usize, value: f64) -> Result<(), (usize, usize)> {
        let (r, s) = self.find(a);
        match self.constant[r] {
            Some((v, w)) if !same_value(v, s * value) => Err((w, a)),
            Some(_) => Ok(()),
            None => {
                self.constant[r] = Some((s * value, a));
                Ok(())
            }
        }
    }
}

/// Two constants that are the same value to rounding (relative 1e-12, absolute below 1).
fn same_value(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// The name of raw slot `slot` (component slots laid out one after the other by `offset`).
fn raw_slot_name(decls: &[&ComponentDecl], insts: &[Inst], slot: usize) -> String {
    let ci = insts.partition_point(|i| i.offset <= slot) - 1;
    slot_name(&decls[ci].name, &insts[ci], slot - insts[ci].offset)
}

fn err(code: &'static str, message: String, netlist: &Netlist) -> Diagnostic {
    Diagnostic::new(code, message).in_file(&netlist.source)
}

/// Compiler options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompileOptions {
    /// Compute algebraic unknowns given by explicit equations inside the residual instead of
    /// handing them to IDA (on by default).
    pub substitute: bool,
}

impl Default for CompileOptions {
    fn default() -> Self {
        CompileOptions { substitute: true }
    }
}

/// Compiles a netlist into a DAE, or explains in the netlist's words why it cannot.
pub fn compile(netlist: &Netlist) -> Result<Dae, Diagnostic> {
    compile_with(netlist, CompileOptions::default())
}

/// [`compile`] with options.
pub fn compile_with(netlist: &Netlist, options: CompileOptions) -> Result<Dae, Diagnostic> {
    // 1. Instantiate, in the canonical order of component names: the unknowns, the equations
    // and their signs then do not depend on the order of the file (components, connections,
    // ports within a connection), and neither do the results, to the last bit.
    let mut decls: Vec<&ComponentDecl> = netlist.components.iter().collect();
    decls.sort_by(|a, b| a.name.cmp(&b.name));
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
    let nraw = offset;

    // 2. Resolve connections into nodes of ports (union-find over (component, port)).
    let port_id =
        |ci: usize, pi: usize, insts: &[Inst]| insts[..ci].iter().map(|i| i.ports.len()).sum::<usize>() + pi;
    let mut port_base = Vec::with_capacity(insts.len());
    let mut np = 0;
    for i in &insts {
        port_base.push(np);
        np += i.ports.len();
    }
    let _ = port_id;
    let mut node_parent: Vec<usize> = (0..np).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut first_ref: Vec<Option<Span>> = vec![None; np];
    let mut connected = vec![false; np];
    let resolve = |r: &PortRef| -> Result<(usize, usize), Diagnostic> {
        let Some(&ci) = by_name.get(r.component.as_str()) else {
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
        let inst = &insts[ci];
        let Some(pi) = inst.ports.iter().position(|p| p.name == r.port) else {
            let names: Vec<&str> = inst.ports.iter().map(|p| p.name).collect();
            let ty = decls[ci].ty.name;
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
    };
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
        let (c0, p0) = resolve(&conn.ports[0])?;
        let d0 = insts[c0].ports[p0].domain;
        let a = port_base[c0] + p0;
        first_ref[a].get_or_insert(conn.ports[0].span.clone());
        connected[a] = true;
        for r in &conn.ports[1..] {
            let (ci, pi) = resolve(r)?;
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
            let (ra, rb) = (root(&mut node_parent, a), root(&mut node_parent, b));
            node_parent[ra] = rb;
        }
    }
    // Group ports by node.
    let mut node_of_root: HashMap<usize, usize> = HashMap::default();
    let mut nodes: Vec<Vec<(usize, usize)>> = Vec::new();
    for (ci, inst) in insts.iter().enumerate() {
        for pi in 0..inst.ports.len() {
            let id = port_base[ci] + pi;
            if !connected[id] {
                continue;
            }
            let r = root(&mut node_parent, id);
            let n = *node_of_root.entry(r).or_insert_with(|| {
                nodes.push(Vec::new());
                nodes.len() - 1
            });
            nodes[n].push((ci, pi));
        }
    }
    let pname = |ci: usize, pi: usize| format!("{}.{}", decls[ci].name, insts[ci].ports[pi].name);
    let pspan = |ci: usize, pi: usize| {
        first_ref[port_base[ci] + pi].clone().unwrap_or_else(|| insts[ci].span.clone())
    };

    // 3. Aliases: nodes, component aliases, constants.
    let mut cls = Classes::new(nraw);
    let raw_name = |slot: usize| raw_slot_name(&decls, &insts, slot);
    // Where raw slot `slot` is written: its port's place in `connections`, or the component.
    let slot_span = |slot: usize| {
        let ci = insts.partition_point(|i| i.offset <= slot) - 1;
        let k = slot - insts[ci].offset;
        if k >= insts[ci].var_base {
            return insts[ci].span.clone();
        }
        pspan(ci, insts[ci].port_slot.partition_point(|&s| s as usize <= k) - 1)
    };
    // `first` was fixed before `second`: the report points at `second`, where the values meet.
    let conflict = |(first, second): (usize, usize)| {
        err(
            "kirchhoff::conflicting_constants",
            format!(
                "`{}` and `{}` are joined but fixed to different values",
                raw_name(first),
                raw_name(second)
            ),
            netlist,
        )
        .label(slot_span(second), format!("`{}` fixed here", raw_name(second)))
        .label(slot_span(first), format!("`{}` fixed here", raw_name(first)))
        .help("two sources (or grounds at different levels) impose different values on one node")
    };
    let mut node_sums_raw: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
    let mut n_node_eqs = 0;
    for (n, ports) in nodes.iter().enumerate() {
        let domain = insts[ports[0].0].ports[ports[0].1].domain;
        let slot = |&(ci, pi): &(usize, usize)| insts[ci].offset + insts[ci].port_slot[pi] as usize;
        if domain == Domain::Signal {
            let writers: Vec<_> = ports
                .iter()
                .filter(|&&(ci, pi)| insts[ci].ports[pi].causality == Causality::Output)
                .collect();
            if writers.len() != 1 {
                let names: Vec<String> = ports.iter().map(|&(c, p)| format!("`{}`", pname(c, p))).collect();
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
                    d = d.label(pspan(c, p), "output");
                }
                if writers.is_empty() {
                    d = d.label(pspan(ports[0].0, ports[0].1), "input");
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
    // Unconnected ports: the errors in file order, then the defaults of unconnected inputs.
    for decl in &netlist.components {
        let ci = by_name[decl.name.as_str()];
        let inst = &insts[ci];
        for (pi, p) in inst.ports.iter().enumerate() {
            if connected[port_base[ci] + pi] {
                continue;
            }
            match p.causality {
                Causality::Output | Causality::Input { default: Some(_) } => {}
                Causality::Input { default: None } => {
                    return Err(err(
                        "kirchhoff::unconnected_input",
                        format!("signal input `{}` is not connected", pname(ci, pi)),
                        netlist,
                    )
                    .label(inst.span.clone(), "this component")
                    .help(format!("connect `{}` to a signal output", pname(ci, pi))));
                }
                Causality::Acausal => {
                    return Err(err(
                        "kirchhoff::unconnected_port",
                        format!("{} port `{}` is not connected", p.domain.name(), pname(ci, pi)),
                        netlist,
                    )
                    .label(inst.span.clone(), "this component")
                    .help(format!(
                        "connect `{}` to another {} port in `connections`",
                        pname(ci, pi),
                        p.domain.name()
                    )));
                }
            }
        }
    }
    for (ci, inst) in insts.iter().enumerate() {
        for (pi, p) in inst.ports.iter().enumerate() {
            if connected[port_base[ci] + pi] {
                continue;
            }
            if let Causality::Input { default: Some(v) } = p.causality {
                cls.bind(inst.offset + inst.port_slot[pi] as usize, v).map_err(conflict)?;
                n_node_eqs += 1;
            }
        }
    }
    let mut n_alias = 0;
    for inst in &insts {
        for a in inst.model.aliases() {
            n_alias += 1;
            match a {
                Alias::Slots { a, b, sign } => {
                    cls.union(inst.offset + a, inst.offset + b, sign).map_err(conflict)?
                }
                Alias::Const { a, value } => cls.bind(inst.offset + a, value).map_err(conflict)?,
            }
        }
    }

    // Units of the signals (for headers and plots), and signals whose units contradict each other.
    {
        let mut unknown = vec![usize::MAX; np];
        let mut n_sig = 0;
        for ports in &nodes {
            if insts[ports[0].0].ports[ports[0].1].domain == Domain::Signal {
                for &(ci, pi) in ports {
                    unknown[port_base[ci] + pi] = n_sig;
                }
                n_sig += 1;
            }
        }
        for (ci, inst) in insts.iter().enumerate() {
            for (pi, p) in inst.ports.iter().enumerate() {
                if p.domain == Domain::Signal && unknown[port_base[ci] + pi] == usize::MAX {
                    unknown[port_base[ci] + pi] = n_sig;
                    n_sig += 1;
                }
            }
        }
        let rules: Vec<_> = insts
            .iter()
            .enumerate()
            .map(|(ci, inst)| (ci, inst.model.unit_rules(&decls[ci].params)))
            .filter(|(_, r)| !r.is_empty())
            .collect();
        let of = |ci: usize, pi: usize| {
            let inst = &insts[ci];
            (pi < inst.ports.len() && inst.ports[pi].domain == Domain::Signal)
                .then(|| unknown[port_base[ci] + pi])
        };
        match crate::units::infer(n_sig, rules, of) {
            Ok(dims) => {
                for (ci, inst) in insts.iter_mut().enumerate() {
                    for (pi, p) in inst.ports.iter().enumerate() {
                        if p.domain == Domain::Signal {
                            if let Some(d) = dims[unknown[port_base[ci] + pi]] {
                                inst.signal_units.resize(inst.ports.len(), "1");
                                inst.signal_units[pi] = d.symbol();
                            }
                        }
                    }
                }
            }
            Err(c) => return Err(unit_conflict(netlist, &decls, &insts, &c, of)),
        }
    }

    // 4. Floating electrical circuits: every island of electrical ports needs a fixed potential.
    {
        let mut island: Vec<usize> = (0..np).collect();
        for ports in &nodes {
            if insts[ports[0].0].ports[ports[0].1].domain != Domain::Electrical {
                continue;
            }
            let a = port_base[ports[0].0] + ports[0].1;
            for p in &ports[1..] {
                let (ra, rb) = (root(&mut island, a), root(&mut island, port_base[p.0] + p.1));
                island[ra] = rb;
            }
        }
        for (ci, inst) in insts.iter().enumerate() {
            let el: Vec<usize> =
                (0..inst.ports.len()).filter(|&pi| inst.ports[pi].domain == Domain::Electrical).collect();
            for w in el.windows(2) {
                let (ra, rb) =
                    (root(&mut island, port_base[ci] + w[0]), root(&mut island, port_base[ci] + w[1]));
                island[ra] = rb;
            }
        }
        let mut grounded: HashMap<usize, bool> = HashMap::default();
        let mut members: HashMap<usize, Vec<(usize, usize)>> = HashMap::default();
        for (ci, inst) in insts.iter().enumerate() {
            for (pi, p) in inst.ports.iter().enumerate() {
                if p.domain != Domain::Electrical {
                    continue;
                }
                let r = root(&mut island, port_base[ci] + pi);
                let (cr, _) = cls.find(inst.offset + inst.port_slot[pi] as usize);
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
    }

    // 5. Classes → unknowns.
    // Each unknown is the value of the first slot of its class (which slot is the union-find
    // root depends on the order of the unions, that is of the file): its name and its sign.
    let mut unknown_of_root: Vec<u32> = vec![u32::MAX; nraw];
    let mut first_sign: Vec<f64> = vec![1.0; nraw];
    let mut names = Vec::new();
    let mut units = Vec::new();
    let mut slot_ref = Vec::with_capacity(nraw);
    let mut ci = 0;
    for s in 0..nraw {
        while insts[ci].offset + insts[ci].nslots <= s {
            ci += 1;
        }
        let (r, sign) = cls.find(s);
        let sr = if let Some((v, _)) = cls.constant[r] {
            SlotRef::Const(sign * v)
        } else {
            if unknown_of_root[r] == u32::MAX {
                unknown_of_root[r] = names.len() as u32;
                first_sign[r] = sign;
                let k = s - insts[ci].offset;
                names.push(slot_name(&decls[ci].name, &insts[ci], k));
                units.push(slot_unit(&insts[ci], k));
            }
            // value(s) = sign·value(root) and value(root) = first_sign·value(first slot).
            SlotRef::Var { idx: unknown_of_root[r], sign: sign * first_sign[r] }
        };
        slot_ref.push(sr);
    }
    let n = names.len();

    // 6. Equations, their origins and structure.
    let mut origins = Vec::new();
    let mut comps = Vec::with_capacity(insts.len());
    let mut rows: Rows<(u32, bool, bool)> = Rows::new(); // (unknown, in y, in ẏ)
    let mut modes = Vec::new();
    let mut surfaces = Vec::new();
    let mut time_events = Vec::new();
    let mut y0 = vec![0.0; n];
    let mut fixed = vec![false; n];
    let mut start_owner: Vec<Option<usize>> = vec![None; n];
    let mut warnings = Vec::new();
    /// Per-component work buffers of the structural analysis.
    #[derive(Default)]
    struct Buffers {
        ymask: Vec<u64>,
        ydmask: Vec<u64>,
        x: Vec<Pattern>,
        dx: Vec<Pattern>,
        r: Vec<Pattern>,
        modes: Vec<i32>,
    }
    let mut buf = Buffers::default();
    for (ci, inst) in insts.iter().enumerate() {
        let slots = slot_ref[inst.offset..inst.offset + inst.nslots].to_vec();
        for Start { slot, value, fixed: fx } in inst.model.starts() {
            if let (SlotRef::Const(c), true) = (slots[slot], fx) {
                // An initial condition on a variable that a source (or ground) holds constant,
                // written in the file (a default the user did not write is not worth a word).
                let written =
                    decls[ci].params.given_scalars().any(|g| same_value(g, value) || same_value(-g, value));
                if written && !same_value(c, value) {
                    let (r, _) = cls.find(inst.offset + slot);
                    let named = |slot: usize| raw_slot_name(&decls, &insts, slot);
                    let by = cls.constant[r].map(|(_, w)| named(w)).unwrap_or_default();
                    let (name, unit) = (named(inst.offset + slot), slot_unit(inst, slot));
                    let (value, c) = (short(value), short(c));
                    warnings.push(
                        err(
                            "kirchhoff::unused_start",
                            format!(
                                "{} `{}`: `{name}` cannot start at {value} {unit}: `{by}` holds it at {c} {unit}",
                                decls[ci].ty.name, decls[ci].name
                            ),
                            netlist,
                        )
                        .label(inst.span.clone(), "this initial value is not used")
                        .help(format!(
                            "the run starts from {c} {unit}; give the component's initial value as {c} or leave it out"
                        ))
                        .as_warning(),
                    );
                }
            }
            if let SlotRef::Var { idx, sign } = slots[slot] {
                let i = idx as usize;
                let v = sign * value;
                if fx {
                    if fixed[i] && (y0[i] - v).abs() > 1e-12 * v.abs().max(1.0) {
                        let other =
                            start_owner[i].map_or(String::new(), |o| format!(" and `{}`", decls[o].name));
                        return Err(err(
                            "kirchhoff::conflicting_start",
                            format!(
                                "`{}` starts at {} in `{}`{other} says {}",
                                names[i], v, decls[ci].name, y0[i]
                            ),
                            netlist,
                        )
                        .label(inst.span.clone(), "initial value given here")
                        .help("rigidly joined states must start equal"));
                    }
                    fixed[i] = true;
                    y0[i] = v;
                    start_owner[i] = Some(ci);
                } else if !fixed[i] {
                    y0[i] = v;
                }
            }
        }
        let eqs = inst.model.equations();
        let neq = eqs.len();
        let row0 = origins.len();
        for what in &eqs {
            origins.push(Origin::Component { comp: ci, what });
        }
        let nmodes = inst.model.n_modes();
        let mode0 = modes.len();
        modes.resize(mode0 + nmodes, 0);
        // Structural pattern, union over every combination of mode values. The buffers are
        // reused from component to component.
        let (ymask, ydmask) = (&mut buf.ymask, &mut buf.ydmask);
        ymask.clear();
        ymask.resize(neq, 0);
        ydmask.clear();
        ydmask.resize(neq, 0);
        let values: Vec<Vec<i32>> = (0..nmodes).map(|m| inst.model.mode_values(m)).collect();
        let combos: usize = values.iter().map(|v| v.len().max(1)).product::<usize>().min(4096);
        let x = &mut buf.x;
        x.clear();
        x.extend((0..inst.nslots).map(|k| Pattern::var(slots[k].value(&y0).max(1e-3), k)));
        let dx = &mut buf.dx;
        dx.clear();
        dx.extend((0..inst.nslots).map(|k| Pattern::der(0.0, k)));
        let r = &mut buf.r;
        r.clear();
        r.resize(neq, Pattern::default());
        let mode_buf = &mut buf.modes;
        mode_buf.clear();
        mode_buf.resize(nmodes, 0);
        for combo in 0..combos {
            decode_modes(&values, combo, mode_buf);
            let e = Eval::new(netlist.simulation.start, x, dx, &inst.port_slot, inst.var_base, mode_buf);
            inst.model.residuals_pattern(&e, r);
            for j in 0..neq {
                ymask[j] |= r[j].y;
                ydmask[j] |= r[j].yd;
            }
        }
        let mut touched: Vec<u32> = Vec::new();
        let mut seeds: Vec<Vec<(u16, f64)>> = Vec::new();
        for (k, s) in slots.iter().enumerate() {
            if let SlotRef::Var { idx, sign } = *s {
                let any = (0..neq).any(|j| (ymask[j] | ydmask[j]) >> k & 1 == 1);
                if !any {
                    continue;
                }
                match touched.iter().position(|&u| u == idx) {
                    Some(t) => seeds[t].push((k as u16, sign)),
                    None => {
                        touched.push(idx);
                        seeds.push(vec![(k as u16, sign)]);
                    }
                }
            }
        }
        for j in 0..neq {
            rows.push_row(touched.iter().enumerate().filter_map(|(t, &u)| {
                let iny = seeds[t].iter().any(|&(k, _)| ymask[j] >> k & 1 == 1);
                let inyd = seeds[t].iter().any(|&(k, _)| ydmask[j] >> k & 1 == 1);
                (iny || inyd).then_some((u, iny, inyd))
            }));
        }
        let surf_names = inst.model.surfaces();
        let surf0 = surfaces.len();
        // The unknowns the surfaces read, over every mode combination (the substitution computes
        // only those before evaluating the surfaces).
        let mut surface_reads: Vec<u32> = Vec::new();
        let mut surface_slots: Vec<u16> = Vec::new();
        if !surf_names.is_empty() {
            let mut g = vec![Pattern::default(); surf_names.len()];
            let mut smask = 0u64;
            for combo in 0..combos {
                decode_modes(&values, combo, mode_buf);
                let e = Eval::new(netlist.simulation.start, x, dx, &inst.port_slot, inst.var_base, mode_buf);
                inst.model.surfaces_pattern(&e, &mut g);
                for p in &g {
                    smask |= p.y | p.yd;
                }
            }
            for (k, s) in slots.iter().enumerate() {
                if let SlotRef::Var { idx, .. } = *s {
                    if smask >> k & 1 == 1 {
                        surface_slots.push(k as u16);
                        if !surface_reads.contains(&idx) {
                            surface_reads.push(idx);
                        }
                    }
                }
            }
        }
        for (local, name) in surf_names.iter().enumerate() {
            surfaces.push(SurfaceInfo { comp: ci, local, name, limit: inst.model.limit(local) });
        }
        for (local, t) in inst.model.time_events().into_iter().enumerate() {
            time_events.push(TimeEvent { t, comp: ci, local });
        }
        comps.push(CompiledComponent {
            name: decls[ci].name.clone(),
            type_name: decls[ci].ty.name,
            model: Box::new(NoModel),
            slots,
            port_slot: Vec::new(), // moved in below, with the model
            signal_units: Vec::new(),
            var_base: inst.var_base,
            row0,
            neq,
            mode0,
            nmodes,
            surf0,
            nsurf: surf_names.len(),
            surface_reads,
            surface_slots,
            touched,
            seeds,
            jac_pos: Vec::new(),
        });
    }
    let mut node_sums = Vec::new();
    for (node, terms) in &node_sums_raw {
        let row = origins.len();
        origins
            .push(Origin::Node { ports: nodes[*node].iter().map(|&(c, p)| (c as u32, p as u16)).collect() });
        // Terms merged per unknown, in order of first appearance. A ground node can have as many
        // ports as the model has components: look terms up in a map, not by scanning (a scan
        // of the few terms of an ordinary node is cheaper than a map).
        let mut t: Vec<(u32, f64)> = Vec::with_capacity(terms.len());
        let mut at: HashMap<u32, usize> = HashMap::default();
        let small = terms.len() <= 16;
        for &(s, sg) in terms {
            if let SlotRef::Var { idx, sign } = slot_ref[s] {
                let found = if small { t.iter().position(|&(u, _)| u == idx) } else { at.get(&idx).copied() };
                match found {
                    Some(k) => t[k].1 += sg * sign,
                    None => {
                        if !small {
                            at.insert(idx, t.len());
                        }
                        t.push((idx, sg * sign));
                    }
                }
            }
        }
        t.retain(|&(_, s)| s != 0.0);
        rows.push_row(t.iter().map(|&(u, _)| (u, true, false)));
        node_sums.push(NodeSum { row, terms: t, pos: Vec::new() });
    }
    // Move the models in (kept out of `comps` above so that `insts` could be borrowed).
    for (c, inst) in comps.iter_mut().zip(insts) {
        c.model = inst.model;
        c.port_slot = inst.port_slot;
        c.signal_units = inst.signal_units;
    }
    let neq = rows.len();

    // 7. Differential unknowns and structural checks.
    let mut differential = vec![false; n];
    for row in rows.iter() {
        for &(u, _, d) in row {
            if d {
                differential[u as usize] = true;
            }
        }
    }
    let describe_rows = |rs: &[usize]| -> String {
        let mut v: Vec<String> = rs.iter().take(8).map(|&r| describe_origin(&origins, &comps, r)).collect();
        if rs.len() > 8 {
            v.push(format!("and {} more", rs.len() - 8));
        }
        v.join(", ")
    };
    let describe_unknowns = |us: &[usize]| -> String {
        let mut v: Vec<String> = us.iter().take(8).map(|&u| format!("`{}`", names[u])).collect();
        if us.len() > 8 {
            v.push(format!("and {} more", us.len() - 8));
        }
        v.join(", ")
    };
    // Diagnostics list equations in the order of the file (components are compiled in name
    // order); node sums come last.
    let row_file_pos = |r: usize| match origins[r] {
        Origin::Component { comp, .. } => decls[comp].span.start,
        Origin::Node { .. } => usize::MAX,
    };
    let full: Rows<u32> = rows.filter_map(|&(u, _, _)| Some(u));
    let m = maximum_matching(&full, n);
    if neq != n || m.iter().any(Option::is_none) {
        let (mut over_rows, over_cols) = over_determined(&full, n, &m);
        let (mut under_rows, under_cols) = under_determined(&full, n, &m);
        over_rows.sort_by_key(|&r| (row_file_pos(r), r));
        under_rows.sort_by_key(|&r| (row_file_pos(r), r));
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
                describe_rows(&over_rows),
                plural(over_cols.len(), "unknown"),
                describe_unknowns(&over_cols),
            ));
        }
        if !under_cols.is_empty() {
            if under_rows.is_empty() {
                msg.push_str(&format!(
                    "; under-determined: no equation determines {}",
                    describe_unknowns(&under_cols)
                ));
            } else {
                msg.push_str(&format!(
                    "; under-determined: {} ({}) in only {} ({})",
                    plural(under_cols.len(), "unknown"),
                    describe_unknowns(&under_cols),
                    plural(under_rows.len(), "equation"),
                    describe_rows(&under_rows),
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
            d.label(decls[comp].span.clone(), text)
        };
        for &r in &over_rows {
            if let Origin::Component { comp, what } = origins[r] {
                d = label(d, comp, format!("over-determined ({what})"));
            }
        }
        for &u in &under_cols {
            if let Some(comp) = owner_of_unknown(&comps, u) {
                d = label(d, comp, format!("`{}` is not determined", names[u]));
            }
        }
        return Err(d);
    }
    // Index 1: the matrix [∂F/∂ẏ_differential, ∂F/∂y_algebraic] must be structurally regular.
    let index_rows: Rows<u32> =
        rows.filter_map(|&(u, y, d)| (if differential[u as usize] { d } else { y }).then_some(u));
    let m1 = maximum_matching(&index_rows, n);
    if m1.iter().any(Option::is_none) {
        // The equations that cannot be solved for the derivatives and algebraic unknowns: they
        // constrain states (differential unknowns) without involving any derivative.
        let (mut bad, _) = over_determined(&index_rows, n, &m1);
        bad.sort_by_key(|&r| (row_file_pos(r), r));
        let mut states: Vec<usize> = bad
            .iter()
            .flat_map(|&r| {
                rows[r]
                    .iter()
                    .filter(|&&(u, y, _)| y && differential[u as usize])
                    .map(|&(u, _, _)| u as usize)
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
            let hs: Vec<String> = holders
                .iter()
                .take(8)
                .map(|&c| format!("{} `{}`", comps[c].type_name, comps[c].name))
                .collect();
            format!(" (the state{} of {})", if states.len() == 1 { "" } else { "s" }, hs.join(", "))
        };
        let mut d = err(
            "kirchhoff::high_index",
            format!(
                "the model has index > 1: {} constrain{} the state{} {}{held_by} algebraically",
                describe_rows(&bad),
                if bad.len() == 1 { "s" } else { "" },
                if states.len() == 1 { "" } else { "s" },
                describe_unknowns(&states)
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
        return Err(d);
    }

    // 8. Sparse pattern (CSC) and value positions.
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
        c.jac_pos = jp;
    }
    for s in node_sums.iter_mut() {
        s.pos = s.terms.iter().map(|&(u, _)| pos_of(s.row, u as usize)).collect();
    }
    time_events.sort_by(|a, b| a.t.total_cmp(&b.t));

    // 9. Outputs.
    let file_order: Vec<usize> = netlist.components.iter().map(|d| by_name[d.name.as_str()]).collect();
    let outputs = resolve_outputs(netlist, &comps, &file_order)?;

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
    if options.substitute {
        dae.reduce(&rows);
    }
    Ok(dae)
}

/// The component whose local slots include unknown `u`.
fn owner_of_unknown(comps: &[CompiledComponent], u: usize) -> Option<usize> {
    comps
        .iter()
        .position(|c| c.slots.iter().any(|s| matches!(s, SlotRef::Var { idx, .. } if *idx as usize == u)))
}

fn describe_origin(origins: &[Origin], comps: &[CompiledComponent], r: usize) -> String {
    origins[r].text(comps)
}

/// The name of local slot `k` of component `cname`: `r1.p.v`, `r1.i`, `gain.y`.
fn slot_name(cname: &str, inst: &Inst, k: usize) -> String {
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

/// A number for a message: `2e6` rather than `2000000`, `0.25` as it is.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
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

/// The SI unit of local slot `k` of a component.
fn slot_unit(inst: &Inst, k: usize) -> &'static str {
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

/// Every variable path of a component: signal ports, `port.across`, `port.through`, own variables,
/// then the other names of slots it documents ([`kirchhoff_model::View`]).
pub fn variable_paths(c: &CompiledComponent) -> Vec<(String, usize, &'static str)> {
    let mut out = Vec::new();
    for_each_variable(c, |a, b, k, unit| out.push((dotted(&[a, b]), k, unit)));
    out
}

/// Calls `f(a, b, slot, unit)` for every variable path `a` or `a.b` (`b` empty) of `c`, in the
/// order of [`variable_paths`].
fn for_each_variable(
    c: &CompiledComponent,
    mut f: impl FnMut(&'static str, &'static str, usize, &'static str),
) {
    for (pi, p) in c.model.ports().iter().enumerate() {
        let k = c.port_slot[pi] as usize;
        if p.domain == Domain::Signal {
            f(p.name, "", k, c.signal_units.get(pi).copied().unwrap_or("1"));
        } else {
            let (a, au) = p.domain.across();
            f(p.name, a, k, au);
            if let Some((t, tu)) = p.domain.through() {
                f(p.name, t, k + 1, tu);
            }
        }
    }
    for (vi, v) in c.model.variables().iter().enumerate() {
        f(v.name, "", c.var_base + vi, v.unit);
    }
    for v in c.model.views() {
        f(v.name, "", v.slot, v.unit);
    }
}

/// The non-empty `parts` joined by dots (`r1.p.v`), built by hand rather than with `format!`: a
/// large model names hundreds of thousands of these.
fn dotted(parts: &[&str]) -> String {
    let mut s = String::with_capacity(parts.iter().map(|p| p.len() + 1).sum());
    for p in parts.iter().filter(|p| !p.is_empty()) {
        if !s.is_empty() {
            s.push('.');
        }
        s.push_str(p);
    }
    s
}

/// The outputs the model names, or every variable of every component in file order.
/// `comps` is in canonical (name) order; `file_order[k]` is the index of the file's k-th component.
fn resolve_outputs(
    netlist: &Netlist,
    comps: &[CompiledComponent],
    file_order: &[usize],
) -> Result<Vec<Output>, Diagnostic> {
    let mut outputs = Vec::new();
    if netlist.outputs.is_empty() {
        for &ci in file_order {
            let c = &comps[ci];
            for_each_variable(c, |a, b, k, unit| {
                outputs.push(Output { name: dotted(&[&c.name, a, b]), slot: c.slots[k], unit });
            });
        }
        return Ok(outputs);
    }
    for o in &netlist.outputs {
        let (comp, rest) = o.path.split_once('.').unwrap_or((o.path.as_str(), ""));
        let Ok(ci) = comps.binary_search_by(|c| c.name.as_str().cmp(comp)) else {
            let mut d = err(
                "kirchhoff::unknown_output",
                format!("output `{}`: no component `{comp}`", o.name),
                netlist,
            )
            .label(o.span.clone(), "unknown component");
            if let Some(s) = did_you_mean(comp, netlist.components.iter().map(|c| c.name.as_str())) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            return Err(d);
        };
        // Matched piece by piece: no string is built for the variables not asked for.
        let mut found = None;
        for_each_variable(&comps[ci], |a, b, k, unit| {
            let is = if b.is_empty() {
                rest == a
            } else {
                rest.len() == a.len() + 1 + b.len()
                    && rest.starts_with(a)
                    && rest.ends_with(b)
                    && rest.as_bytes()[a.len()] == b'.'
            };
            if is && found.is_none() {
                found = Some((k, unit));
            }
        });
        let Some((k, unit)) = found else {
            let paths = variable_paths(&comps[ci]);
            let all: Vec<String> = paths.iter().map(|(p, _, _)| format!("{comp}.{p}")).collect();
            let help = match did_you_mean(rest, paths.iter().map(|(p, _, _)| p.as_str())) {
                Some(s) => format!("did you mean `{comp}.{s}`? available: {}", all.join(", ")),
                None => format!("available: {}", all.join(", ")),
            };
            return Err(err(
                "kirchhoff::unknown_output",
                format!("output `{}`: {} `{comp}` has no variable `{rest}`", o.name, comps[ci].type_name),
                netlist,
            )
            .label(o.span.clone(), "unknown variable")
            .help(help));
        };
        outputs.push(Output { name: o.name.clone(), slot: comps[ci].slots[k], unit });
    }
    Ok(outputs)
}

/// Mode combination number `combo` of a component whose modes take the `values`, into `out`
/// (mixed-radix digits, the first mode fastest).
pub(crate) fn decode_modes(values: &[Vec<i32>], combo: usize, out: &mut [i32]) {
    let mut rest = combo;
    for (m, vals) in values.iter().enumerate() {
        let l = vals.len().max(1);
        out[m] = vals.get(rest % l).copied().unwrap_or(0);
        rest /= l;
    }
}

/// Placeholder while the real instance is still borrowed; replaced before `compile` returns.
struct NoModel;
impl kirchhoff_model::Component for NoModel {
    fn ports(&self) -> Vec<Port> {
        Vec::new()
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn residuals<S: kirchhoff_model::Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The alias-eliminated system these hand counts describe (substitution off; it is tested
    /// in `substitution_keeps_the_states_and_balances`).
    fn compile_text(text: &str) -> Result<Dae, Diagnostic> {
        let nl = kirchhoff_netlist::parse("m.ron", text, kirchhoff_library::REGISTRY)
            .unwrap_or_else(|d| panic!("{}", d.render()));
        compile_with(&nl, CompileOptions { substitute: false })
    }

    #[test]
    fn substitution_keeps_the_states_and_balances() {
        let nl = kirchhoff_netlist::parse("m.ron", RC, kirchhoff_library::REGISTRY).unwrap();
        let dae = compile(&nl).unwrap();
        // The RC circuit's 5 unknowns: c.v is the state; the node voltages, the loop current and
        // the ground current are each given by one explicit equation.
        assert_eq!((dae.n, dae.stats.substituted), (1, 4));
        assert_eq!(dae.differential, vec![true]);
        assert_eq!(dae.names, vec!["c.v".to_string()]);
        // The reduced residual vanishes exactly on the RC law v' = (10 V − v)/(R·C), R·C = 1 s.
        let mut dae = dae;
        let mut r = [0.0];
        dae.modes.iter_mut().for_each(|m| *m = 1);
        dae.residual(0.0, &[3.0], &[7.0], &mut r);
        assert!(r[0].abs() < 1e-12, "{}", r[0]);
        dae.residual(0.0, &[3.0], &[0.0], &mut r);
        assert!(r[0].abs() > 1e-3, "{}", r[0]);
    }

    const RC: &str = r#"(
        version: 1,
        components: {
            "source": VoltageSource(v: "10 V"),
            "r": Resistor(r: "1 kOhm"),
            "c": Capacitor(c: "1 mF"),
            "gnd": Ground,
        },
        connections: [["source.p", "r.p"], ["r.n", "c.p"], ["c.n", "source.n", "gnd.p"]],
        simulation: (stop: 1),
    )"#;

    #[test]
    fn rc_counts_match_a_hand_count() {
        let dae = compile_text(RC).unwrap_or_else(|d| panic!("{}", d.render()));
        // Raw slots: source 4, r 4, c 4 + v, gnd 2 = 15. Left after elimination: the two node
        // voltages, the loop current (every two-port node and component alias joins it), the
        // ground current (three-port node sum) and c.v.
        assert_eq!(dae.stats.raw_unknowns, 15);
        assert_eq!(dae.n, 5);
        assert_eq!((dae.stats.differential, dae.stats.algebraic), (1, 4));
        assert_eq!(dae.stats.nodes, 3);
        // Each unknown is named after the first slot of its class in name order (c, gnd, r,
        // source): the node r.n = c.p, the loop current, c.v, the ground current, the node
        // source.p = r.p.
        assert_eq!(dae.names, ["c.p.v", "c.p.i", "c.v", "gnd.p.i", "r.p.v"]);
        // Equations: source, resistor, capacitor (2), one node sum.
        assert_eq!(dae.origins.len(), 5);
        assert_eq!(dae.node_sums.len(), 1);
    }

    #[test]
    fn loop_current_signs_follow_the_pins() {
        let dae = compile_text(RC).unwrap();
        let c = |name: &str| dae.comps.iter().find(|c| c.name == name).unwrap();
        // Slots 1 and 3 are p.i and n.i. The current into source.p leaves through r.p, so
        // r.p.i = −source.p.i; the resistor's own alias gives r.n.i = −r.p.i = source.p.i.
        let (s, r) = (c("source"), c("r"));
        let SlotRef::Var { idx, sign } = s.slots[1] else { panic!("source.p.i is a constant") };
        assert_eq!(r.slots[1], SlotRef::Var { idx, sign: -sign });
        assert_eq!(r.slots[3], SlotRef::Var { idx, sign });
        // Ground pins a constant potential.
        assert_eq!(c("gnd").slots[0], SlotRef::Const(0.0));
    }

    #[test]
    fn conflicting_grounds_are_reported() {
        let text = r#"(
            version: 1,
            components: {
                "a": PressureSource(p: "1 bar"),
                "b": PressureSource(p: "2 bar"),
            },
            connections: [["a.port", "b.port"]],
            simulation: (stop: 1),
        )"#;
        let d = compile_text(text).err().expect("two pressures on one node");
        assert_eq!(d.code, "kirchhoff::conflicting_constants");
        assert!(d.message.contains("`a.port.p`") && d.message.contains("`b.port.p`"), "{}", d.message);
    }

    #[test]
    fn rc_jacobian_pattern_matches_a_hand_count() {
        // Unknowns v1 = r.p.v (= source.p.v), v2 = c.p.v, i = c.p.i, ig = gnd.p.i, c.v. Rows:
        // source {v1}; resistor {v1, v2, i}; c "voltage across" {c.v, v2}; c "charge balance"
        // {c.v (ẏ), i}; ground node sum {ig}: c.n.i = i and source.n.i = −i cancel. 9 entries.
        let dae = compile_text(RC).unwrap();
        assert_eq!(dae.nnz(), 9);
        let sum = &dae.node_sums[0];
        assert_eq!(sum.terms.len(), 1, "the loop current cancels in the ground node: {:?}", sum.terms);
        assert_eq!(dae.names[sum.terms[0].0 as usize], "gnd.p.i");
    }
}
