//! The flat system's equations: every residual row with its [`Origin`] and its structure.
//!
//! Contract: [`equations`] consumes the [`FlatSystem`] and writes, component by component in
//! the canonical order, the start values (reporting `kirchhoff::conflicting_start` where rigidly
//! joined states are given different fixed values, and warning with `kirchhoff::unused_start`
//! of an initial value the file gives a variable that a source holds constant), the rows of the
//! component's equations with the unknowns each reads in `y` and in `ẏ` (the union over every
//! combination of its modes), its modes, surfaces and time events; then one row per node sum.
//! It returns the [`Equations`], the [`CompiledComponent`]s holding their models again.

use rustc_hash::FxHashMap as HashMap;

use kirchhoff_model::{Eval, Pattern, Port, Start};
use kirchhoff_netlist::{ComponentDecl, Diagnostic, Netlist};

use crate::connect::FlatSystem;
use crate::dae::{CompiledComponent, NodeSum, Origin, SlotRef, SurfaceInfo, TimeEvent};
use crate::err;
use crate::instantiate::{layout_slot_name, layout_slot_unit, Inst, Instances, Layout};
use crate::modes::decode_modes;
use crate::structure::Rows;
use crate::union_find::same_value;

/// The flat system written as equations, before their structure is checked.
pub(crate) struct Equations<'n> {
    pub(crate) decls: Vec<&'n ComponentDecl>,
    pub(crate) by_name: HashMap<&'n str, usize>,
    pub(crate) nraw: usize,
    pub(crate) nodes: Vec<Vec<(usize, usize)>>,
    pub(crate) n_node_eqs: usize,
    pub(crate) n_alias: usize,
    /// Name and unit of each unknown.
    pub(crate) names: Vec<String>,
    pub(crate) units: Vec<&'static str>,
    pub(crate) comps: Vec<CompiledComponent>,
    pub(crate) node_sums: Vec<NodeSum>,
    /// Where each row comes from.
    pub(crate) origins: Vec<Origin>,
    /// Each row's unknowns: (unknown, in y, in ẏ).
    pub(crate) rows: Rows<(u32, bool, bool)>,
    pub(crate) modes: Vec<i32>,
    pub(crate) surfaces: Vec<SurfaceInfo>,
    pub(crate) time_events: Vec<TimeEvent>,
    /// Start values, and which are fixed.
    pub(crate) y0: Vec<f64>,
    pub(crate) fixed: Vec<bool>,
    pub(crate) warnings: Vec<Diagnostic>,
}

/// Start values while they are gathered.
struct Starts {
    y0: Vec<f64>,
    fixed: Vec<bool>,
    start_owner: Vec<Option<u32>>,
    /// The `kirchhoff::unused_start` warnings, worded once every component is compiled (the
    /// instances' ports are dropped as the components are: a warning may name any slot).
    unused: Vec<UnusedStart>,
}

/// An initial value of component `ci`'s local slot `slot` that the raw slot `held_by` holds at
/// `c` instead.
struct UnusedStart {
    ci: usize,
    slot: usize,
    held_by: u32,
    value: f64,
    c: f64,
}

/// Per-component work buffers of the structural analysis.
#[derive(Default)]
struct Buffers {
    ymask: Vec<u64>,
    ydmask: Vec<u64>,
    x: Vec<Pattern>,
    dx: Vec<Pattern>,
    r: Vec<Pattern>,
    modes: Vec<i32>,
    /// The component's touched unknowns, seeds and surface reads while they are gathered (then
    /// copied into boxed slices of their exact length).
    touched: Vec<u32>,
    seeds: Vec<(u16, u16, f64)>,
    surface_reads: Vec<u32>,
    surface_slots: Vec<u16>,
}

/// What the structural pattern of one component's equations and surfaces gives.
struct CompPattern {
    touched: Box<[u32]>,
    seeds: Box<[(u16, u16, f64)]>,
    surface_reads: Box<[u32]>,
    surface_slots: Box<[u16]>,
}

/// Writes the flat system's equations (see the module's contract).
pub(crate) fn equations<'n>(netlist: &Netlist, flat: FlatSystem<'n>) -> Result<Equations<'n>, Diagnostic> {
    let FlatSystem { mut inst, nodes, node_sums_raw, n_node_eqs, n_alias, held_by, slot_ref, names, units } =
        flat;
    let n = names.len();
    // A square system has as many rows as unknowns (a wrong one grows them as needed).
    let mut origins = Vec::with_capacity(n);
    let mut comps = Vec::with_capacity(inst.insts.len());
    let mut rows: Rows<(u32, bool, bool)> = Rows::with_capacity(n); // (unknown, in y, in ẏ)
    let mut modes = Vec::new();
    let mut surfaces = Vec::new();
    let mut time_events = Vec::new();
    let mut st =
        Starts { y0: vec![0.0; n], fixed: vec![false; n], start_owner: vec![None; n], unused: Vec::new() };
    let mut buf = Buffers::default();
    for ci in 0..inst.insts.len() {
        let i = &inst.insts[ci];
        let slots: Box<[SlotRef]> = slot_ref[i.offset..i.offset + i.nslots].into();
        starts(netlist, &inst, &held_by, &names, ci, &slots, &mut st)?;
        let eqs = i.model.equations();
        let neq = eqs.len();
        let row0 = origins.len();
        for what in &eqs {
            origins.push(Origin::Component { comp: ci, what });
        }
        let nmodes = i.model.n_modes();
        let mode0 = modes.len();
        modes.resize(mode0 + nmodes, 0);
        let surf_names = i.model.surfaces();
        let shape = (neq, nmodes, surf_names.len());
        let pat = pattern(netlist.simulation.start, i, &slots, &st.y0, shape, &mut buf, &mut rows);
        let surf0 = surfaces.len();
        for (local, name) in surf_names.iter().enumerate() {
            surfaces.push(SurfaceInfo { comp: ci, local, name, limit: i.model.limit(local) });
        }
        for (local, t) in i.model.time_events().into_iter().enumerate() {
            time_events.push(TimeEvent { t, comp: ci, local });
        }
        comps.push(CompiledComponent {
            name: inst.decls[ci].name.clone(),
            type_name: inst.decls[ci].ty.name,
            model: Box::new(NoModel),
            slots,
            port_slot: Vec::new(), // moved in below, with the model
            signal_units: Vec::new(),
            var_base: i.var_base,
            row0,
            neq,
            mode0,
            nmodes,
            surf0,
            nsurf: surf_names.len(),
            surface_reads: pat.surface_reads,
            surface_slots: pat.surface_slots,
            touched: pat.touched,
            seeds: pat.seeds,
            jac_pos: Box::default(),
        });
        // What only named the instance's slots (the model names them again for a message).
        let i = &mut inst.insts[ci];
        i.ports = Vec::new();
        i.var_names = Vec::new();
    }
    let node_sums = node_sums(&nodes, &node_sums_raw, &slot_ref, &mut origins, &mut rows);
    let Instances { decls, insts, by_name, nraw } = inst;
    // Move the models in (kept out of `comps` above so that `insts` could be borrowed).
    for (c, i) in comps.iter_mut().zip(insts) {
        c.model = i.model;
        c.port_slot = i.port_slot;
        c.signal_units = i.signal_units;
    }
    let Starts { y0, fixed, unused, .. } = st;
    let warnings = unused_start_warnings(netlist, &decls, &comps, unused);
    Ok(Equations {
        decls,
        by_name,
        nraw,
        nodes,
        n_node_eqs,
        n_alias,
        names,
        units,
        comps,
        node_sums,
        origins,
        rows,
        modes,
        surfaces,
        time_events,
        y0,
        fixed,
        warnings,
    })
}

/// The start values of component `ci`, whose local slots are `slots`.
fn starts(
    netlist: &Netlist,
    inst: &Instances,
    held_by: &[u32],
    names: &[String],
    ci: usize,
    slots: &[SlotRef],
    st: &mut Starts,
) -> Result<(), Diagnostic> {
    let (decls, i) = (&inst.decls, &inst.insts[ci]);
    let Starts { y0, fixed, start_owner, unused } = st;
    for Start { slot, value, fixed: fx } in i.model.starts() {
        if let (SlotRef::Const(c), true) = (slots[slot], fx) {
            // An initial condition on a variable that a source (or ground) holds constant,
            // written in the file (a default the user did not write is not worth a word).
            let written =
                decls[ci].params.given_scalars().any(|g| same_value(g, value) || same_value(-g, value));
            if written && !same_value(c, value) {
                unused.push(UnusedStart { ci, slot, held_by: held_by[i.offset + slot], value, c });
            }
        }
        if let SlotRef::Var { idx, sign } = slots[slot] {
            let u = idx as usize;
            let v = sign * value;
            if fx {
                if fixed[u] && (y0[u] - v).abs() > 1e-12 * v.abs().max(1.0) {
                    let other = start_owner[u]
                        .map_or(String::new(), |o| format!(" and `{}`", decls[o as usize].name));
                    return Err(err(
                        "kirchhoff::conflicting_start",
                        format!(
                            "`{}` starts at {} in `{}`{other} says {}",
                            names[u], v, decls[ci].name, y0[u]
                        ),
                        netlist,
                    )
                    .label(i.span.clone(), "initial value given here")
                    .help("rigidly joined states must start equal"));
                }
                fixed[u] = true;
                y0[u] = v;
                start_owner[u] = Some(ci as u32);
            } else if !fixed[u] {
                y0[u] = v;
            }
        }
    }
    Ok(())
}

/// The `kirchhoff::unused_start` warnings, in the order they were found. `comps` hold their
/// models again; each component named is asked for its ports and variables.
fn unused_start_warnings(
    netlist: &Netlist,
    decls: &[&ComponentDecl],
    comps: &[CompiledComponent],
    unused: Vec<UnusedStart>,
) -> Vec<Diagnostic> {
    if unused.is_empty() {
        return Vec::new();
    }
    // The first raw slot of each component.
    let offsets: Vec<usize> = comps
        .iter()
        .scan(0, |o, c| {
            let at = *o;
            *o += c.slots.len();
            Some(at)
        })
        .collect();
    let layout_of = |ci: usize| {
        let c = &comps[ci];
        let ports = c.model.ports();
        let vars: Vec<_> = c.model.variables().iter().map(|v| (v.name, v.unit)).collect();
        (ports, vars)
    };
    let name_unit = |ci: usize, k: usize| {
        let c = &comps[ci];
        let (ports, vars) = layout_of(ci);
        let layout = Layout {
            ports: &ports,
            port_slot: &c.port_slot,
            var_base: c.var_base,
            var_names: &vars,
            signal_units: &c.signal_units,
        };
        (layout_slot_name(&decls[ci].name, &layout, k), layout_slot_unit(&layout, k))
    };
    unused
        .into_iter()
        .map(|UnusedStart { ci, slot, held_by, value, c }| {
            let by = match held_by {
                u32::MAX => String::new(),
                w => {
                    let w = w as usize;
                    let cj = offsets.partition_point(|&o| o <= w) - 1;
                    name_unit(cj, w - offsets[cj]).0
                }
            };
            let (name, unit) = name_unit(ci, slot);
            let (value, c) = (short(value), short(c));
            err(
                "kirchhoff::unused_start",
                format!(
                    "{} `{}`: `{name}` cannot start at {value} {unit}: `{by}` holds it at {c} {unit}",
                    decls[ci].ty.name, decls[ci].name
                ),
                netlist,
            )
            .label(decls[ci].span.clone(), "this initial value is not used")
            .help(format!(
                "the run starts from {c} {unit}; give the component's initial value as {c} or leave it out"
            ))
            .as_warning()
        })
        .collect()
}

/// The structural pattern of one component's equations, the union over every combination of
/// mode values, pushed as rows; and the unknowns its surfaces read. `shape` is the component's
/// numbers of equations, modes and surfaces. The buffers are reused from component to component.
fn pattern(
    t0: f64,
    inst: &Inst,
    slots: &[SlotRef],
    y0: &[f64],
    (neq, nmodes, nsurf): (usize, usize, usize),
    buf: &mut Buffers,
    rows: &mut Rows<(u32, bool, bool)>,
) -> CompPattern {
    let (ymask, ydmask) = (&mut buf.ymask, &mut buf.ydmask);
    ymask.clear();
    ymask.resize(neq, 0);
    ydmask.clear();
    ydmask.resize(neq, 0);
    let values: Vec<Vec<i32>> = (0..nmodes).map(|m| inst.model.mode_values(m)).collect();
    let combos: usize = values.iter().map(|v| v.len().max(1)).product::<usize>().min(4096);
    let x = &mut buf.x;
    x.clear();
    x.extend((0..inst.nslots).map(|k| Pattern::var(slots[k].value(y0).max(1e-3), k)));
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
        let e = Eval::new(t0, x, dx, &inst.port_slot, inst.var_base, mode_buf);
        inst.model.residuals_pattern(&e, r);
        for j in 0..neq {
            ymask[j] |= r[j].y;
            ydmask[j] |= r[j].yd;
        }
    }
    let touched = &mut buf.touched;
    touched.clear();
    // (index into `touched`, slot, sign), in slot order, then grouped by the index (stable).
    let seeds = &mut buf.seeds;
    seeds.clear();
    for (k, s) in slots.iter().enumerate() {
        if let SlotRef::Var { idx, sign } = *s {
            let any = (0..neq).any(|j| (ymask[j] | ydmask[j]) >> k & 1 == 1);
            if !any {
                continue;
            }
            let t = touched.iter().position(|&u| u == idx).unwrap_or_else(|| {
                touched.push(idx);
                touched.len() - 1
            });
            seeds.push((t as u16, k as u16, sign));
        }
    }
    seeds.sort_by_key(|&(t, _, _)| t);
    for j in 0..neq {
        rows.push_row(seeds.chunk_by(|a, b| a.0 == b.0).filter_map(|group| {
            let u = touched[group[0].0 as usize];
            let iny = group.iter().any(|&(_, k, _)| ymask[j] >> k & 1 == 1);
            let inyd = group.iter().any(|&(_, k, _)| ydmask[j] >> k & 1 == 1);
            (iny || inyd).then_some((u, iny, inyd))
        }));
    }
    // The unknowns the surfaces read, over every mode combination (the substitution computes
    // only those before evaluating the surfaces).
    let surface_reads = &mut buf.surface_reads;
    surface_reads.clear();
    let surface_slots = &mut buf.surface_slots;
    surface_slots.clear();
    if nsurf > 0 {
        let mut g = vec![Pattern::default(); nsurf];
        let mut smask = 0u64;
        for combo in 0..combos {
            decode_modes(&values, combo, mode_buf);
            let e = Eval::new(t0, x, dx, &inst.port_slot, inst.var_base, mode_buf);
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
    CompPattern {
        touched: touched[..].into(),
        seeds: seeds[..].into(),
        surface_reads: surface_reads[..].into(),
        surface_slots: surface_slots[..].into(),
    }
}

/// One row per node of three ports or more: the sum of its through unknowns.
fn node_sums(
    nodes: &[Vec<(usize, usize)>],
    node_sums_raw: &[(usize, Vec<(usize, f64)>)],
    slot_ref: &[SlotRef],
    origins: &mut Vec<Origin>,
    rows: &mut Rows<(u32, bool, bool)>,
) -> Vec<NodeSum> {
    let mut node_sums = Vec::with_capacity(node_sums_raw.len());
    for (node, terms) in node_sums_raw {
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
    node_sums
}

/// A number for a message: `2e6` rather than `2000000`, `0.25` as it is.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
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
