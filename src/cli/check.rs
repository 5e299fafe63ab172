//! `kirchhoff check`: a model compiled without solving, its structure printed.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use super::{load_model, model_error, print_warnings};

pub(super) fn check(model: &Path) -> ExitCode {
    let t0 = Instant::now();
    let nl = match load_model(model) {
        Ok(n) => n,
        Err(code) => return code,
    };
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
    print_warnings(&dae);
    let s = &dae.stats;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}: ok ({:.1} ms)", model.display(), t0.elapsed().as_secs_f64() * 1e3);
    let _ = writeln!(out, "  components  {}", s.components);
    let _ = writeln!(out, "  nodes       {}", s.nodes);
    let _ = writeln!(
        out,
        "  before alias elimination: {} unknowns, {} equations",
        s.raw_unknowns, s.raw_equations
    );
    let after_alias = s.raw_unknowns - s.eliminated;
    let _ = writeln!(
        out,
        "  after alias elimination:  {after_alias} unknowns, {after_alias} equations ({} eliminated)",
        s.eliminated
    );
    let _ = writeln!(
        out,
        "  after substitution:       {} unknowns for IDA ({} algebraic unknowns computed from explicit equations)",
        dae.n, s.substituted
    );
    if s.merged > 0 {
        let _ = writeln!(
            out,
            "  merged states:            {} (integrals of a rate another state already integrates, kept as offsets)",
            s.merged
        );
    }
    if s.substituted > 0 {
        let _ = writeln!(
            out,
            "  residual evaluation:      {} component evaluations in causal order",
            s.evaluations
        );
    }
    let _ = writeln!(out, "  IDA sees: differential {}, algebraic {}", s.differential, s.algebraic);
    let _ =
        writeln!(out, "  Jacobian nonzeros {} ({:.1} per row)", s.nnz, s.nnz as f64 / dae.n.max(1) as f64);
    let _ = writeln!(out, "  surfaces {}, modes {}, time events {}", s.surfaces, s.modes, s.time_events);
    if dae.components().len() <= 50 {
        let _ = writeln!(out, "  components (in file order):");
        let in_file_order =
            nl.components.iter().filter_map(|d| dae.components().iter().find(|c| c.name == d.name));
        for c in in_file_order {
            let surf: Vec<&str> = dae.surfaces[c.surf0..c.surf0 + c.nsurf].iter().map(|x| x.name).collect();
            let _ = writeln!(
                out,
                "    {:<16} {:<18} {} equations{}",
                c.name,
                c.type_name,
                c.neq,
                if surf.is_empty() { String::new() } else { format!(", surfaces: {}", surf.join(", ")) }
            );
        }
    }
    if !nl.outputs.is_empty() && dae.outputs.len() <= 50 {
        let cols: Vec<String> = dae
            .outputs
            .iter()
            .map(|o| if o.unit == "1" { o.name.clone() } else { format!("{} [{}]", o.name, o.unit) })
            .collect();
        let _ = writeln!(out, "  outputs: {}", cols.join(", "));
    }
    print_interface(&mut out, &nl, &dae);
    if !nl.submodels.is_empty() {
        let _ = writeln!(out, "  sub-models:");
        print_submodels(&mut out, &nl.submodels, 2);
    }
    // The process ends here: freeing hundreds of thousands of small allocations one by one
    // would only delay the exit (about 3 % of `check`'s instructions for a 10^5-component model).
    std::mem::forget(dae);
    std::mem::forget(nl);
    ExitCode::SUCCESS
}

/// The tree of included sub-models, one indented line each: flattened name and file.
fn print_submodels(out: &mut impl Write, subs: &[crate::netlist::SubmodelInfo], depth: usize) {
    for s in subs {
        let _ = writeln!(out, "{:indent$}{}  ({})", "", s.name, s.file, indent = 2 * depth);
        print_submodels(out, &s.children, depth + 1);
    }
}

/// The model's interface as its file declares it: the inputs (unit as inferred, the port each
/// drives, the start value) and the parameters tunable from outside.
fn print_interface(out: &mut impl Write, nl: &crate::netlist::Netlist, dae: &crate::compiler::Dae) {
    let with_unit = |v: f64, unit: &str| {
        let v = if v == 0.0 || (1e-3..1e6).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") };
        if unit == "1" {
            v
        } else {
            format!("{v} {unit}")
        }
    };
    if !nl.inputs.is_empty() {
        let _ = writeln!(out, "  inputs:");
        for input in &nl.inputs {
            let c = dae.components().iter().find(|c| c.name == input.name);
            let unit = c.and_then(|c| c.signal_units.first().copied()).unwrap_or("1");
            let start = nl.component(&input.name).map_or(0.0, |d| d.params.get("start"));
            let _ = writeln!(
                out,
                "    {:<16} [{unit}] drives {}, start {}",
                input.name,
                input.port,
                with_unit(start, unit)
            );
        }
    }
    if !nl.parameters.is_empty() {
        let _ = writeln!(out, "  parameters:");
        for p in &nl.parameters {
            let _ = writeln!(out, "    {:<24} {}", p.path, with_unit(p.value, &p.unit));
        }
    }
}
