//! The outputs of the runtime model: the variables a netlist names in `outputs`, or every
//! variable of every component in file order.
//!
//! Contract: [`resolve_outputs`] returns each output's name, [`SlotRef`](crate::SlotRef) and unit, or reports
//! the first output that names no component or no variable of its component
//! (`kirchhoff::unknown_output`, with the nearest name and the variables available).

use kirchhoff_model::Domain;
use kirchhoff_netlist::{did_you_mean, Diagnostic, Netlist};
use rustc_hash::FxHashMap;

use crate::dae::{CompiledComponent, Output};
use crate::err;
use crate::instantiate::dotted;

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

/// The slot and unit of the first variable path `a` or `a.b` of `c` (in the order of
/// [`variable_paths`]) for which `is(a, b)` holds. The model is asked for its variables and
/// views only when no port matches.
fn find_variable(
    c: &CompiledComponent,
    mut is: impl FnMut(&'static str, &'static str) -> bool,
) -> Option<(usize, &'static str)> {
    for (pi, p) in c.model.ports().iter().enumerate() {
        let k = c.port_slot[pi] as usize;
        if p.domain == Domain::Signal {
            if is(p.name, "") {
                return Some((k, c.signal_units.get(pi).copied().unwrap_or("1")));
            }
        } else {
            let (a, au) = p.domain.across();
            if is(p.name, a) {
                return Some((k, au));
            }
            if let Some((t, tu)) = p.domain.through() {
                if is(p.name, t) {
                    return Some((k + 1, tu));
                }
            }
        }
    }
    for (vi, v) in c.model.variables().iter().enumerate() {
        if is(v.name, "") {
            return Some((c.var_base + vi, v.unit));
        }
    }
    c.model.views().into_iter().find(|v| is(v.name, "")).map(|v| (v.slot, v.unit))
}

/// The outputs the model names, or every variable of every component in file order.
/// `comps` is in canonical (name) order; `file_order[k]` is the index of the file's k-th component;
/// `by_name` the index of each component by name (the instances' map).
pub(crate) fn resolve_outputs(
    netlist: &Netlist,
    comps: &[CompiledComponent],
    file_order: &[usize],
    by_name: &FxHashMap<&str, usize>,
) -> Result<Vec<Output>, Diagnostic> {
    let mut outputs = Vec::new();
    if netlist.outputs.is_empty() {
        for &ci in file_order {
            let c = &comps[ci];
            for_each_variable(c, |a, b, k, unit| {
                outputs.push(Output { name: dotted(&[&c.name, a, b]), slot: c.slots[k], unit, times: None });
            });
        }
        return Ok(outputs);
    }
    // Components by name: the map when there are many outputs to resolve (a binary search over
    // the names compared strings 6 million times for the 10^5-segment line's outputs).
    let many = netlist.outputs.len() > 64;
    let find = |name: &str| {
        if many {
            by_name.get(name).copied()
        } else {
            comps.binary_search_by(|x| x.name.as_str().cmp(name)).ok()
        }
    };
    for o in &netlist.outputs {
        // A flattened sub-model's components have dots in their names (`plant.load.x`): the
        // longest dotted prefix that names a component is the component.
        let split = o
            .path
            .match_indices('.')
            .rev()
            .map(|(k, _)| (&o.path[..k], &o.path[k + 1..]))
            .find_map(|(c, rest)| find(c).map(|ci| (c, rest, Some(ci))));
        let (comp, rest, ci) = split.unwrap_or_else(|| {
            let (c, rest) = o.path.split_once('.').unwrap_or((o.path.as_str(), ""));
            (c, rest, find(c))
        });
        let Some(ci) = ci else {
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
        let found = find_variable(&comps[ci], |a, b| {
            if b.is_empty() {
                rest == a
            } else {
                rest.len() == a.len() + 1 + b.len()
                    && rest.starts_with(a)
                    && rest.ends_with(b)
                    && rest.as_bytes()[a.len()] == b'.'
            }
        });
        if found.is_none() {
            if let Some((across, through)) = power_slots(&comps[ci], rest) {
                outputs.push(Output { name: o.name.clone(), slot: across, unit: "W", times: Some(through) });
                continue;
            }
        }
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
        outputs.push(Output { name: o.name.clone(), slot: comps[ci].slots[k], unit, times: None });
    }
    Ok(outputs)
}

/// `port.power` of a physical port of `c`: the slots of its across and through variables (their
/// product is the power into the component, W, in every domain: V·A, Pa·m³/s, N·m/s, N·m·rad/s).
pub fn power_slots(c: &CompiledComponent, path: &str) -> Option<(crate::SlotRef, crate::SlotRef)> {
    let port = path.strip_suffix(".power")?;
    let (pi, p) = c.model.ports().into_iter().enumerate().find(|(_, p)| p.name == port)?;
    p.domain.through()?;
    let k = c.port_slot[pi] as usize;
    Some((c.slots[k], c.slots[k + 1]))
}

/// The net power into component `c` at the full unknowns `z`: the sum over its physical ports of
/// across × through (positive into the component: what it dissipates or stores; negative for
/// what it delivers).
pub fn component_power(c: &CompiledComponent, z: &[f64]) -> f64 {
    let mut p = 0.0;
    for (pi, port) in c.model.ports().iter().enumerate() {
        if port.domain.through().is_some() {
            let k = c.port_slot[pi] as usize;
            p += c.slots[k].value(z) * c.slots[k + 1].value(z);
        }
    }
    p
}
