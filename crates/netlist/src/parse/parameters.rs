//! The `parameters` block: the parameters tunable from outside, a list of
//! `"component.parameter"`, the string `"all"`, or named groups `{ "name": ["component.parameter",
//! ..] }` (each path exported as in a list, and the name one a `Submodel(..)` of the file may
//! set: its value goes to every path of the group). The seed reads its form; [`export_parameters`]
//! resolves the names against the components after the parse, with the outline's spans. Only
//! scalar numeric parameters are tunable: a list (a table's `times`) shapes the model and is
//! structural, an error when named and skipped by `"all"`, as are the inputs' start values
//! (they are the inputs' own).

use std::fmt;

use kirchhoff_model::Kind;
use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

use crate::diagnostic::{did_you_mean, Diagnostic, Span};
use crate::{ComponentDecl, Netlist, ParamExport, ParamGroup};

use super::context::Ctx;

/// `parameters` as read.
#[derive(Default)]
pub(super) enum RawParameters {
    /// Not given.
    #[default]
    None,
    /// `"all"`.
    All,
    /// The paths, in file order.
    List(Vec<String>),
    /// `{ "name": ["component.parameter", ..] }`: named groups, in file order.
    Groups(Vec<(String, Vec<String>)>),
}

pub(super) struct ParametersSeed<'c>(pub(super) &'c Ctx);

impl<'de> DeserializeSeed<'de> for ParametersSeed<'_> {
    type Value = RawParameters;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for ParametersSeed<'_> {
    type Value = RawParameters;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of parameters `[\"component.parameter\", ..]` or `\"all\"`")
    }
    fn visit_str<E: de::Error>(self, s: &str) -> Result<RawParameters, E> {
        if s == "all" {
            return Ok(RawParameters::All);
        }
        Err(self.0.fail(
            "kirchhoff::bad_parameters",
            format!("`parameters: \"{s}\"`: expected a list of parameters or \"all\""),
            Some("write `parameters: [\"component.parameter\", ..]` or `parameters: \"all\"`".into()),
        ))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawParameters, A::Error> {
        let mut out = Vec::new();
        while let Some(s) = seq.next_element::<String>()? {
            out.push(s);
        }
        Ok(RawParameters::List(out))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawParameters, A::Error> {
        let mut out: Vec<(String, Vec<String>)> = Vec::new();
        while let Some((name, sets)) = map.next_entry::<String, Vec<String>>()? {
            if out.iter().any(|(n, _)| *n == name) || name.contains('.') {
                return Err(self.0.fail(
                    "kirchhoff::bad_parameters",
                    format!("parameter `{name}` is declared twice or has a dot in its name"),
                    None,
                ));
            }
            out.push((name, sets));
        }
        Ok(RawParameters::Groups(out))
    }
}

/// The value (SI) of scalar parameter `param` of `decl` and its unit as the compiler prints
/// units (`"1"` when dimensionless or unknown).
pub(crate) fn exported_value(decl: &ComponentDecl, param: &str) -> (f64, String) {
    let unit = decl.params.dim(param, 0).map_or("1", |d| d.symbol());
    (decl.params.get(param), unit.to_string())
}

/// Resolves `raw` against the components of `nl` into [`Netlist::parameters`]. `strs`: the
/// spans of the strings of `parameters` in file order.
pub(super) fn export_parameters(
    nl: &mut Netlist,
    raw: RawParameters,
    strs: &[Span],
) -> Result<(), Diagnostic> {
    let span_at = |i: usize| strs.get(i).cloned().unwrap_or(0..0);
    let is_input = |name: &str| nl.inputs.iter().any(|i| i.name == name);
    let mut out: Vec<ParamExport> = Vec::new();
    let mut groups_out: Vec<ParamGroup> = Vec::new();
    match raw {
        RawParameters::None => {}
        RawParameters::All => {
            let span = span_at(0);
            for decl in nl.components.iter().filter(|d| !is_input(&d.name)) {
                for spec in decl.ty.params.iter().filter(|s| s.kind == Kind::Scalar) {
                    let (value, unit) = exported_value(decl, spec.name);
                    let path = format!("{}.{}", decl.name, spec.name);
                    out.push(ParamExport { path, value, unit, span: span.clone() });
                }
            }
        }
        RawParameters::List(_) | RawParameters::Groups(_) => {
            let (paths, groups) = listed(raw, span_at);
            groups_out = groups;
            for (path, span) in paths {
                let fail = |code, message: String, help: Option<String>| {
                    let d = Diagnostic::new(code, message).label(span.clone(), "this parameter");
                    let d = match help {
                        Some(h) => d.help(h),
                        None => d,
                    };
                    d.in_file(&nl.source)
                };
                if let Some(first) = out.iter().find(|e| e.path == path) {
                    if !groups_out.is_empty() {
                        continue;
                    }
                    return Err(fail(
                        "kirchhoff::duplicate_parameter",
                        format!("`{path}` is listed twice"),
                        None,
                    )
                    .label(first.span.clone(), "first listed here"));
                }
                let (value, unit) = resolve(nl, &path).map_err(|(code, m, h)| fail(code, m, h))?;
                out.push(ParamExport { path, value, unit, span });
            }
        }
    }
    nl.parameters = out;
    nl.parameter_groups = groups_out;
    Ok(())
}

/// The paths of a list or of groups, each with its span, and the groups. In a group's strings,
/// its name comes before the paths it sets.
fn listed(raw: RawParameters, span_at: impl Fn(usize) -> Span) -> (Vec<(String, Span)>, Vec<ParamGroup>) {
    match raw {
        RawParameters::List(paths) => {
            (paths.into_iter().enumerate().map(|(k, p)| (p, span_at(k))).collect(), Vec::new())
        }
        RawParameters::Groups(groups) => {
            let (mut k, mut flat, mut out) = (0, Vec::new(), Vec::new());
            for (name, sets) in groups {
                let span = span_at(k);
                for p in &sets {
                    k += 1;
                    flat.push((p.clone(), span_at(k)));
                }
                k += 1;
                out.push(ParamGroup { name, sets, span });
            }
            (flat, out)
        }
        RawParameters::None | RawParameters::All => (Vec::new(), Vec::new()),
    }
}

/// The value and unit of the tunable parameter `path`, or why it is none: code, message, help.
fn resolve(nl: &Netlist, path: &str) -> Result<(f64, String), (&'static str, String, Option<String>)> {
    let Some((comp, param)) = path.rsplit_once('.') else {
        let help = Some("name a parameter as `component.parameter`, such as \"load.m\"".into());
        return Err((
            "kirchhoff::bad_parameter_path",
            format!("`{path}` is not `component.parameter`"),
            help,
        ));
    };
    let Some(decl) = nl.component(comp) else {
        let help = did_you_mean(comp, nl.components.iter().map(|c| c.name.as_str()))
            .map(|s| format!("did you mean `{s}`?"));
        return Err(("kirchhoff::unknown_component", format!("no component `{comp}` in this model"), help));
    };
    let specs = decl.ty.params;
    let Some(spec) = specs.iter().find(|s| s.name == param) else {
        let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
        let has = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        let help = match did_you_mean(param, names.iter().copied()) {
            Some(s) => format!("did you mean `{s}`? {} takes: {has}", decl.ty.name),
            None => format!("{} takes: {has}", decl.ty.name),
        };
        let message = format!("{} `{comp}` has no parameter `{param}`", decl.ty.name);
        return Err(("kirchhoff::unknown_parameter", message, Some(help)));
    };
    if nl.inputs.iter().any(|i| i.name == comp) {
        let message = format!("`{path}` is the start value of input `{comp}`, not a parameter");
        let help = Some("an input's start value is the input's own: it is set with the input".into());
        return Err(("kirchhoff::input_start_parameter", message, help));
    }
    if spec.kind != Kind::Scalar {
        let message = format!("`{path}` is a list: it shapes the model and cannot be tuned from outside");
        let help = Some("only parameters of one number are tunable".into());
        return Err(("kirchhoff::structural_parameter", message, help));
    }
    Ok(exported_value(decl, param))
}

#[cfg(test)]
mod tests {
    use crate::parse;
    use crate::parse::testing::{at, labels, BASE};

    /// The base model with a table and a gain, and `parameters` as given.
    fn with(parameters: &str) -> String {
        BASE.replace(
            r#""gnd": Ground,"#,
            r#""gnd": Ground, "t": Table(times: [0, 1], values: ["1 V", "2 V"]), "g": Gain(k: "7400 V/m"),"#,
        )
        .replace("    simulation:", &format!("    parameters: {parameters},\n    simulation:"))
    }

    fn parsed(text: &str) -> Result<crate::Netlist, crate::Diagnostic> {
        parse("m.ron", text, kirchhoff_library::REGISTRY)
    }

    #[test]
    fn listed_parameters_in_file_order_with_si_values_and_units() {
        let text = with(r#"["c.c", "g.k", "r.r"]"#);
        let nl = parsed(&text).map_err(|d| d.render()).unwrap();
        let got: Vec<(&str, f64, &str)> =
            nl.parameters.iter().map(|p| (p.path.as_str(), p.value, p.unit.as_str())).collect();
        // 1 mF, 7400 V/m and 1 kΩ in SI.
        assert_eq!(got, [("c.c", 1e-3, "F"), ("g.k", 7400.0, "V/m"), ("r.r", 1e3, "Ohm")]);
        assert_eq!(nl.source.line_col(nl.parameters[1].span.start), at(&text, r#""g.k""#));
    }

    /// `"all"`: every scalar parameter, components in file order, parameters in declaration
    /// order; the table's lists are structural and left out.
    #[test]
    fn all_lists_every_scalar_parameter() {
        let nl = parsed(&with(r#""all""#)).map_err(|d| d.render()).unwrap();
        let mut want = Vec::new();
        for d in &nl.components {
            for s in d.ty.params.iter().filter(|s| s.kind == kirchhoff_model::Kind::Scalar) {
                want.push(format!("{}.{}", d.name, s.name));
            }
        }
        let got: Vec<&str> = nl.parameters.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(got, want);
        assert!(got.contains(&"r.r") && got.contains(&"t.before") && !got.contains(&"t.times"), "{got:?}");
        assert!(got.iter().position(|p| *p == "source.v") < got.iter().position(|p| *p == "r.r"));
    }

    /// `--set` and `set_parameter_si` keep the exported value up to date.
    #[test]
    fn setting_an_exported_parameter_updates_it() {
        let mut nl = parsed(&with(r#"["r.r", "g.k"]"#)).unwrap();
        nl.set_parameter("r.r=2 kOhm").map_err(|d| d.render()).unwrap();
        assert_eq!(nl.parameters[0].value, 2e3);
        nl.set_parameter_si("g.k", 5.0).map_err(|d| d.render()).unwrap();
        assert_eq!((nl.parameters[1].value, nl.parameters[1].unit.as_str()), (5.0, "V/m"));
        assert_eq!(nl.component("g").unwrap().params.get("k"), 5.0);
        // A bare SI number through `--set` too.
        nl.set_parameter("r.r=1500").unwrap();
        assert_eq!(nl.parameters[0].value, 1500.0);
        let d = nl.set_parameter_si("r.r", -1.0).unwrap_err();
        assert!(d.message.contains("must be > 0"), "{}", d.message);
        assert!(nl.set_parameter_si("r.x", 1.0).is_err() && nl.set_parameter_si("rr", 1.0).is_err());
    }

    #[test]
    fn parameter_errors_point_at_the_name() {
        let cases: &[(&str, &str, &str, &str)] = &[
            (r#"["rr.r"]"#, "unknown_component", "no component `rr` in this model", r#""rr.r""#),
            (r#"["r.x"]"#, "unknown_parameter", "Resistor `r` has no parameter `x`", r#""r.x""#),
            (r#"["r"]"#, "bad_parameter_path", "`r` is not `component.parameter`", r#""r"]"#),
            (r#"["r.r", "c.c", "r.r"]"#, "duplicate_parameter", "`r.r` is listed twice", r#""r.r"]"#),
            (r#"["t.times"]"#, "structural_parameter", "`t.times` is a list", r#""t.times""#),
            (r#""some""#, "bad_parameters", "`parameters: \"some\"`", r#""some""#),
        ];
        for &(list, code, message, place) in cases {
            let text = with(list);
            let d = parsed(&text).expect_err(list);
            assert_eq!(d.code, format!("kirchhoff::{code}"), "{list}: {}", d.render());
            assert!(d.message.starts_with(message), "{list}: {}", d.message);
            let off = text.rfind(place).unwrap();
            let (line, start) = (text[..off].matches('\n').count() + 1, text[..off].rfind('\n').unwrap() + 1);
            assert_eq!(labels(&d)[0].0, (line, text[start..off].chars().count() + 1), "{list}");
        }
        let d = parsed(&with(r#"["r.x"]"#)).unwrap_err();
        assert!(d.help.as_deref().is_some_and(|h| h.ends_with("Resistor takes: r")), "{:?}", d.help);
        let d = parsed(&with(r#"["r.r", "c.c", "r.r"]"#)).unwrap_err();
        assert_eq!(
            labels(&d)[1],
            (at(&with(r#"["r.r", "c.c", "r.r"]"#), r#""r.r""#), "first listed here".into())
        );
    }

    /// An input's start value is the input's own, not a parameter: refused when named, left
    /// out of `"all"`.
    #[test]
    fn an_inputs_start_is_not_a_parameter() {
        let text = |p: &str| {
            BASE.replace(r#""source": VoltageSource(v: "10 V"),"#, r#""source": SignalVoltageSource,"#)
                .replace(
                    "    simulation:",
                    &format!("    inputs: {{ \"U\": \"source.v\" }},\n    parameters: {p},\n    simulation:"),
                )
        };
        let nl = parsed(&text(r#""all""#)).map_err(|d| d.render()).unwrap();
        assert!(nl.parameters.iter().all(|p| !p.path.starts_with("U.")), "{:?}", nl.parameters);
        let d = parsed(&text(r#"["U.start"]"#)).unwrap_err();
        assert_eq!(d.code, "kirchhoff::input_start_parameter");
    }
}
