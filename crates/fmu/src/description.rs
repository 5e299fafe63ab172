//! `modelDescription.xml` (FMI 2.0): the unit definitions, the variables, the model structure.

use std::fmt::Write;

use kirchhoff_model::units::Unit;

use crate::structure::Dependencies;
use crate::variables::{Role, Variables};

/// Which interfaces the FMU offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kinds {
    /// Model Exchange only.
    ModelExchange,
    /// Co-Simulation only.
    CoSimulation,
    /// Both.
    Both,
}

impl Kinds {
    /// Whether Model Exchange is offered.
    pub fn me(self) -> bool {
        matches!(self, Kinds::ModelExchange | Kinds::Both)
    }
    /// Whether Co-Simulation is offered.
    pub fn cs(self) -> bool {
        matches!(self, Kinds::CoSimulation | Kinds::Both)
    }
}

/// What the description says besides the variables.
#[derive(Clone, Debug)]
pub struct Header<'a> {
    /// The model's name (the FMU's and the shared object's).
    pub model_name: &'a str,
    /// The GUID.
    pub guid: &'a str,
    /// A description (the model file's first comment line, or its name).
    pub description: &'a str,
    /// Number of event indicators (the model's switching surfaces).
    pub event_indicators: usize,
    /// The default experiment: start, stop, tolerance, step.
    pub start: f64,
    /// Stop time.
    pub stop: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Output step, where the model has one.
    pub step: Option<f64>,
    /// The interfaces.
    pub kinds: Kinds,
}

/// Escapes text for an XML attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A number as XML writes it: the shortest text that reads back to the same `f64`.
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The model description.
pub fn model_description(h: &Header, vars: &Variables, deps: &Dependencies) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="Kirchhoff {}" variableNamingConvention="flat" numberOfEventIndicators="{}">"#,
        escape(h.model_name),
        escape(h.guid),
        escape(h.description),
        env!("CARGO_PKG_VERSION"),
        h.event_indicators
    );
    // The importer may neither copy nor restore the state; no directional derivatives (yet).
    let common = format!(
        r#"modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false""#,
        escape(h.model_name)
    );
    if h.kinds.me() {
        let _ = writeln!(x, r#"  <ModelExchange {common} completedIntegratorStepNotNeeded="false"/>"#);
    }
    if h.kinds.cs() {
        let _ = writeln!(
            x,
            r#"  <CoSimulation {common} canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"/>"#
        );
    }
    unit_definitions(&mut x, vars);
    let _ = write!(
        x,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" tolerance="{}""#,
        num(h.start),
        num(h.stop),
        num(h.tolerance)
    );
    if let Some(step) = h.step {
        let _ = write!(x, r#" stepSize="{}""#, num(step));
    }
    let _ = writeln!(x, "/>");
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &vars.all {
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
            escape(&v.name),
            v.vr,
            escape(&v.description),
            v.causality(),
            v.variability()
        );
        if let Some(i) = v.initial() {
            let _ = write!(x, r#" initial="{i}""#);
        }
        let _ = write!(x, r#"><Real unit="{}""#, escape(&v.unit));
        if let Role::Derivative { of, .. } = v.role {
            let _ = write!(x, r#" derivative="{}""#, of + 1);
        }
        if let Some(s) = v.start {
            let _ = write!(x, r#" start="{}""#, num(s));
        }
        let _ = writeln!(x, "/></ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    model_structure(&mut x, vars, deps);
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The units of the variables, each with its SI base-unit exponents and factor.
fn unit_definitions(x: &mut String, vars: &Variables) {
    let mut units: Vec<&str> = vars.all.iter().map(|v| v.unit.as_str()).collect();
    units.sort_unstable();
    units.dedup();
    let _ = writeln!(x, "  <UnitDefinitions>");
    for u in units {
        let _ = write!(x, r#"    <Unit name="{}">"#, escape(u));
        if let Ok(unit) = Unit::parse(u) {
            let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
            let mut attrs = String::new();
            for (name, e) in names.iter().zip(unit.dim.exponents()) {
                if e != 0 {
                    let _ = write!(attrs, r#" {name}="{e}""#);
                }
            }
            if unit.factor != 1.0 {
                let _ = write!(attrs, r#" factor="{}""#, num(unit.factor));
            }
            let _ = write!(x, "<BaseUnit{attrs}/>");
        }
        let _ = writeln!(x, "</Unit>");
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
}

/// Outputs, derivatives and initial unknowns with their dependencies (indices are 1-based
/// positions in the variable list, which are the value references plus one).
fn model_structure(x: &mut String, vars: &Variables, deps: &Dependencies) {
    let list = |d: &Option<Vec<u32>>| -> String {
        match d {
            None => String::new(),
            Some(d) => {
                let idx: Vec<String> = d.iter().map(|vr| (vr + 1).to_string()).collect();
                format!(r#" dependencies="{}""#, idx.join(" "))
            }
        }
    };
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<(u32, Option<Vec<u32>>)> = vars
        .all
        .iter()
        .filter_map(|v| match v.role {
            Role::Output(k) => Some((v.vr, deps.outputs.get(k).cloned().flatten())),
            _ => None,
        })
        .collect();
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for (vr, d) in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{}"{}/>"#, vr + 1, list(d));
        }
        let _ = writeln!(x, "    </Outputs>");
    }
    if !vars.states.is_empty() {
        let _ = writeln!(x, "    <Derivatives>");
        for k in 0..vars.states.len() {
            let d = deps.derivatives.get(k).cloned().flatten();
            let _ = writeln!(x, r#"      <Unknown index="{}"{}/>"#, vars.derivative_vr(k) + 1, list(&d));
        }
        let _ = writeln!(x, "    </Derivatives>");
    }
    // Initial unknowns: every output, state and derivative is calculated at initialisation, from
    // the parameters and the inputs (no dependency list: all of them).
    let initial: Vec<u32> = vars
        .all
        .iter()
        .filter(|v| matches!(v.role, Role::Output(_) | Role::State { .. } | Role::Derivative { .. }))
        .map(|v| v.vr)
        .collect();
    if !initial.is_empty() {
        let _ = writeln!(x, "    <InitialUnknowns>");
        for vr in initial {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, vr + 1);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
}

/// The GUID of a model: a hash of the model file's text, Kirchhoff's version and the interfaces
/// offered, written as a GUID. The runtime computes it again from the model it carries and
/// refuses an importer that asks for another.
pub fn guid(model_text: &str, kinds: Kinds) -> String {
    let tag = format!("{}|{:?}|", env!("CARGO_PKG_VERSION"), kinds);
    let h1 = fnv1a(0xcbf2_9ce4_8422_2325, tag.as_bytes().iter().chain(model_text.as_bytes()));
    let h2 = fnv1a(0x6c62_272e_07bb_0142, model_text.as_bytes().iter().chain(tag.as_bytes()));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    )
}

/// FNV-1a, 64 bits.
fn fnv1a<'a>(seed: u64, bytes: impl Iterator<Item = &'a u8>) -> u64 {
    bytes.fold(seed, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// XML's five predefined entities (XML 1.0, section 4.6).
    #[test]
    fn escapes_the_predefined_entities() {
        assert_eq!(escape(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
    }

    /// The GUID has the 8-4-4-4-12 hex form in braces, and changes with the model text.
    #[test]
    fn guid_changes_with_the_model() {
        let a = guid("(version: 1)", Kinds::Both);
        let b = guid("(version: 1) ", Kinds::Both);
        assert_ne!(a, b);
        assert_eq!(a.len(), 38);
        let parts: Vec<usize> = a.trim_matches(|c| c == '{' || c == '}').split('-').map(str::len).collect();
        assert_eq!(parts, vec![8, 4, 4, 4, 12]);
        assert_ne!(guid("(version: 1)", Kinds::CoSimulation), a);
    }
}
