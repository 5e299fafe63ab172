//! `kirchhoff components`: the component library documented.

use std::io::Write;
use std::process::ExitCode;

use super::usage_diagnostic;
use crate::model::{param, Causality};
use crate::netlist::Diagnostic;

pub(super) fn components(name: Option<&str>) -> ExitCode {
    let reg = crate::library::REGISTRY;
    let mut out = std::io::stdout().lock();
    let Some(name) = name else {
        let mut domain = "";
        for t in reg {
            if t.domain != domain {
                domain = t.domain;
                let _ = writeln!(out, "{domain}:");
            }
            let _ = writeln!(out, "  {:<18} {}", t.name, t.summary);
        }
        let _ =
            writeln!(out, "\n`kirchhoff components NAME` shows ports, parameters, variables and equations.");
        return ExitCode::SUCCESS;
    };
    let Some(t) = reg.iter().find(|t| t.name == name) else {
        let mut d =
            Diagnostic::new("kirchhoff::unknown_component_type", format!("no component type `{name}`"));
        if let Some(s) = crate::netlist::did_you_mean(name, reg.iter().map(|t| t.name)) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        return usage_diagnostic(&d);
    };
    let _ = writeln!(out, "{} ({}): {}\n", t.name, t.domain, t.summary);
    let _ = writeln!(out, "Equations:\n  {}\n", t.doc);
    match t.example() {
        Ok(m) => {
            let _ = writeln!(out, "Ports:");
            for p in m.ports() {
                let kind = match p.causality {
                    Causality::Acausal => {
                        let (a, au) = p.domain.across();
                        let th = p.domain.through().map_or(String::new(), |(n, u)| {
                            format!(", {n} [{u}] positive into the component")
                        });
                        format!("{}: {a} [{au}]{th}", p.domain.name())
                    }
                    Causality::Input { default: None } => "signal input".into(),
                    Causality::Input { default: Some(d) } => format!("signal input (unconnected: {d})"),
                    Causality::Output => "signal output".into(),
                };
                let _ = writeln!(out, "  {:<10} {kind} — {}", p.name, p.doc);
            }
            // Own variables, then the other names of port slots: all are output paths.
            let vars: Vec<_> = m.variables().into_iter().map(|v| (v.name, v.unit, v.doc)).collect();
            let views = m.views().into_iter().map(|v| (v.name, v.unit, v.doc));
            let vars: Vec<_> = vars.into_iter().chain(views).collect();
            if !vars.is_empty() {
                let _ = writeln!(out, "Variables:");
                for (name, unit, doc) in vars {
                    let _ = writeln!(out, "  {name:<10} [{unit}] {doc}");
                }
            }
        }
        Err(e) => {
            let _ = writeln!(out, "(ports depend on parameters: {e})");
        }
    }
    if !t.params.is_empty() {
        let _ = writeln!(out, "Parameters:");
        for p in t.params {
            let def = match p.default {
                param::Default::Required => "required".to_string(),
                param::Default::Scalar(v) => format!("default {v}"),
                param::Default::List(l) => format!("default {l:?}"),
            };
            let check = p.check.describe();
            let _ = writeln!(
                out,
                "  {:<12} [{}] {def}{} — {}",
                p.name,
                p.unit,
                if check.is_empty() { String::new() } else { format!(", {check}") },
                p.doc
            );
        }
        if t.params.iter().any(|p| p.unit == "any") {
            let _ = writeln!(
                out,
                "  [any]: a number (SI) or a quantity with a unit (\"7400 V/m\", \"30 mm\"); a unit given here \
                 sets the units the compiler infers for the signals (a bare number's unit is unknown; \
                 a factor of exactly ±1 is a sign)"
            );
        }
    }
    ExitCode::SUCCESS
}
