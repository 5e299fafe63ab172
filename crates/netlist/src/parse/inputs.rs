//! The `inputs` block: signals driven from outside, `{ "U": "drive.v" }` (start value 0) or
//! `{ "U": (port: "drive.v", start: "12 V") }`. Each becomes a component of type `Input` named
//! after its key, with `start`, connected to its port, so that the compiler sees an ordinary
//! component ([`add_inputs`]). The seed reads the block (names unique and valid, the start value
//! converted and checked, inside the parser so that its errors have ron's position); the checks
//! that need the whole file — the name against the components, the port against its component
//! and its node — run after the parse, with the outline's spans.

use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::fmt;

use kirchhoff_model::units::Dimension;
use kirchhoff_model::{Causality, ComponentType, ParamSpec, Params, Registry};
use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, Visitor};

use crate::diagnostic::{did_you_mean, Diagnostic, Span};
use crate::{ComponentDecl, Connection, InputDecl, Netlist, PortRef};

use super::context::{Ctx, Key};

/// The component type of an input.
const INPUT_TYPE: &str = "Input";

/// One entry of `inputs` as read.
pub(super) struct RawInput {
    pub(super) name: String,
    pub(super) port: String,
    /// The start value (SI) and the dimension it was written with; `None`: not given (0).
    pub(super) start: Option<(f64, Option<Dimension>)>,
    /// The strings the entry wrote (its key, its port, a start value written as a string).
    pub(super) strings: usize,
    /// The place of the port among them.
    pub(super) port_at: usize,
}

/// The registry's `Input` type and its `start` parameter.
fn input_type(registry: Registry) -> Option<(&'static ComponentType, &'static ParamSpec)> {
    let ty = registry.iter().copied().find(|t| t.name == INPUT_TYPE)?;
    Some((ty, ty.params.iter().find(|s| s.name == "start")?))
}

pub(super) struct InputsSeed<'c>(pub(super) &'c Ctx);

impl<'de> DeserializeSeed<'de> for InputsSeed<'_> {
    type Value = Vec<RawInput>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for InputsSeed<'_> {
    type Value = Vec<RawInput>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of input names to signal inputs, `{ \"U\": \"drive.v\" }`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let ctx = self.0;
        let mut out = Vec::new();
        let mut seen: HashSet<String> = HashSet::default();
        while let Some(name) = map.next_key::<String>()? {
            if !seen.insert(name.clone()) {
                return Err(ctx.fail(
                    "kirchhoff::duplicate_input",
                    format!("input `{name}` is named twice"),
                    None,
                ));
            }
            if name.is_empty() || name.contains('.') || name.chars().any(char::is_whitespace) {
                return Err(ctx.fail(
                    "kirchhoff::bad_name",
                    format!("`{name}` is not a valid input name"),
                    Some("use letters, digits and `_`, without dots or spaces".into()),
                ));
            }
            out.push(map.next_value_seed(InputSeed { ctx, name })?);
        }
        Ok(out)
    }
}

/// One input: its port as a string, or `(port: .., start: ..)`.
struct InputSeed<'c> {
    ctx: &'c Ctx,
    name: String,
}

impl<'de> DeserializeSeed<'de> for InputSeed<'_> {
    type Value = RawInput;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<RawInput, D::Error> {
        d.deserialize_any(self)
    }
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum NumOrStr {
    Num(f64),
    Str(String),
}

impl InputSeed<'_> {
    /// The start value (SI) and its dimension, checked like a parameter of the input.
    fn start<E: de::Error>(&self, v: NumOrStr) -> Result<(f64, Option<Dimension>), E> {
        let ctx = self.ctx;
        let Some((_, spec)) = input_type(ctx.registry) else {
            return Err(ctx.fail(
                "kirchhoff::no_input_type",
                format!("input `{}`: the component library has no `{INPUT_TYPE}` type", self.name),
                None,
            ));
        };
        let converted = match v {
            NumOrStr::Num(x) => spec.check.check(x).map(|()| (x, None)).map_err(|m| format!("`start` {m}")),
            NumOrStr::Str(s) => super::scalar_from_text(&s, spec),
        };
        converted.map_err(|m| {
            ctx.fail(
                "kirchhoff::bad_start",
                format!("input `{}`: start value: {m}", self.name),
                Some("a number (SI) or a quantity with a unit, such as \"12 V\"".into()),
            )
        })
    }
}

impl<'de> Visitor<'de> for InputSeed<'_> {
    type Value = RawInput;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a signal input `\"component.port\"` or `(port: \"component.port\", start: ..)`")
    }
    fn visit_str<E: de::Error>(self, s: &str) -> Result<RawInput, E> {
        Ok(RawInput { name: self.name, port: s.to_string(), start: None, strings: 2, port_at: 1 })
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawInput, A::Error> {
        let ctx = self.ctx;
        let (mut port, mut start, mut strings, mut port_at) = (None, None, 1, 0);
        while let Some(Key(key)) = map.next_key::<Key>()? {
            let twice = match &*key {
                "port" => port.is_some(),
                "start" => start.is_some(),
                _ => false,
            };
            if twice {
                return Err(ctx.fail("kirchhoff::duplicate_field", format!("`{key}` is given twice"), None));
            }
            match &*key {
                "port" => {
                    port = Some(map.next_value::<String>()?);
                    port_at = strings;
                    strings += 1;
                }
                "start" => {
                    let v: NumOrStr = map.next_value()?;
                    strings += usize::from(matches!(v, NumOrStr::Str(_)));
                    start = Some(self.start(v)?);
                }
                other => {
                    return Err(ctx.fail(
                        "kirchhoff::unknown_field",
                        format!("input `{}` has no field `{other}`", self.name),
                        Some("an input takes `port` and `start`".into()),
                    ))
                }
            }
        }
        let Some(port) = port else {
            return Err(ctx.fail(
                "kirchhoff::missing_port",
                format!("input `{}` names no port", self.name),
                Some("add `port: \"component.port\"`".into()),
            ));
        };
        Ok(RawInput { name: self.name, port, start, strings, port_at })
    }
}

/// Checks the inputs against the netlist's components and connections and adds each as a
/// component of type `Input` and a connection to its port. `strs`: the spans of the strings
/// of `inputs` in file order.
pub(super) fn add_inputs(
    nl: &mut Netlist,
    raw: Vec<RawInput>,
    strs: &[Span],
    registry: Registry,
) -> Result<(), Diagnostic> {
    if raw.is_empty() {
        return Ok(());
    }
    let span_at = |i: usize| strs.get(i).cloned().unwrap_or(0..0);
    let source = nl.source.clone();
    let err = |code, message: String, span: Span, label: &str| {
        Diagnostic::new(code, message).label(span, label.to_string()).in_file(&source)
    };
    let Some((ty, _)) = input_type(registry) else {
        let message = format!("the component library has no `{INPUT_TYPE}` type for the inputs");
        return Err(err("kirchhoff::no_input_type", message, span_at(0), "here"));
    };
    let drivers = Drivers::of(nl);
    let mut decls: Vec<InputDecl> = Vec::with_capacity(raw.len());
    let mut port_spans: Vec<Span> = Vec::with_capacity(raw.len());
    let mut k = 0;
    for input in &raw {
        let (key, at) = (span_at(k), span_at(k + input.port_at));
        k += input.strings;
        let (name, port) = (&input.name, &input.port);
        if let Some(c) = nl.component(name) {
            return Err(err(
                "kirchhoff::input_name_taken",
                format!("input `{name}` has the name of a component"),
                key,
                "this input",
            )
            .label(c.span.clone(), "the component")
            .help("an input is a component of its own: give it a name no component has"));
        }
        if let Err((code, m, help)) = check_port(nl, port) {
            let d = err(code, format!("input `{name}`: {m}"), at, "this port");
            return Err(match help {
                Some(h) => d.help(h),
                None => d,
            });
        }
        if let Some(j) = decls.iter().position(|d| d.port == *port) {
            return Err(err(
                "kirchhoff::input_driven_twice",
                format!("`{port}` is named by two inputs, `{}` and `{name}`", decls[j].name),
                at,
                "named again here",
            )
            .label(port_spans[j].clone(), "first named here"));
        }
        if let Some(driver) = drivers.driver(nl, port) {
            return Err(err(
                "kirchhoff::input_already_driven",
                format!(
                    "input `{name}`: `{port}` is already driven by `{}.{}`",
                    driver.component, driver.port
                ),
                at,
                "this port",
            )
            .label(driver.span.clone(), "its driver")
            .help("a signal has one writer: remove the input or the driver's connection"));
        }
        decls.push(InputDecl { name: name.clone(), port: port.clone(), span: key });
        port_spans.push(at);
    }
    for ((input, decl), at) in raw.into_iter().zip(&decls).zip(port_spans) {
        let mut params = Params::defaults_or_examples(ty.params);
        if let Some((start, dim)) = input.start {
            // Checked by the seed already.
            let _ = params.set_with_dim("start", start, dim);
        }
        nl.components.push(ComponentDecl { name: decl.name.clone(), ty, params, span: decl.span.clone() });
        let (component, port) = decl.port.rsplit_once('.').unwrap_or_default();
        nl.connections.push(Connection {
            ports: vec![
                PortRef { component: decl.name.clone(), port: "y".into(), span: decl.span.clone() },
                PortRef { component: component.into(), port: port.into(), span: at },
            ],
        });
    }
    nl.inputs = decls;
    Ok(())
}

/// A failed check: code, message, help.
type Failure = (&'static str, String, Option<String>);

/// Checks that `path` is `component.port` and names a signal input.
fn check_port(nl: &Netlist, path: &str) -> Result<(), Failure> {
    let Some((comp, port)) = path.rsplit_once('.') else {
        return Err((
            "kirchhoff::bad_input_port",
            format!("`{path}` is not `component.port`"),
            Some("an input drives a signal input of a component, such as \"drive.v\"".into()),
        ));
    };
    let Some(decl) = nl.component(comp) else {
        let names = nl.components.iter().map(|c| c.name.as_str());
        let help = did_you_mean(comp, names).map(|s| format!("did you mean `{s}`?"));
        return Err(("kirchhoff::unknown_component", format!("no component `{comp}` in this model"), help));
    };
    let ports = (decl.ty.build)(&decl.params).map(|m| m.ports()).unwrap_or_default();
    let Some(p) = ports.iter().find(|p| p.name == port) else {
        let names: Vec<&str> = ports.iter().map(|p| p.name).collect();
        return Err((
            "kirchhoff::unknown_port",
            format!("{} `{comp}` has no port `{port}`", decl.ty.name),
            Some(format!("its ports: {}", names.join(", "))),
        ));
    };
    if !matches!(p.causality, Causality::Input { .. }) {
        let what = match p.causality {
            Causality::Output => "a signal output".to_string(),
            _ => format!("a physical ({}) port", p.domain.name()),
        };
        return Err((
            "kirchhoff::not_a_signal_input",
            format!("`{path}` is {what}, not a signal input"),
            Some("an input drives a signal input (`kirchhoff components TYPE` lists the ports)".into()),
        ));
    }
    Ok(())
}

/// The connections as nodes of port references, to find the writer of a signal.
struct Drivers {
    /// The connections holding each `component.port`.
    by_port: HashMap<String, Vec<usize>>,
}

impl Drivers {
    fn of(nl: &Netlist) -> Self {
        let mut by_port: HashMap<String, Vec<usize>> = HashMap::default();
        for (c, conn) in nl.connections.iter().enumerate() {
            for r in &conn.ports {
                by_port.entry(format!("{}.{}", r.component, r.port)).or_default().push(c);
            }
        }
        Drivers { by_port }
    }

    /// The signal output on the node of `port` (the connections that share ports with it, one
    /// after the other), if any.
    fn driver<'n>(&self, nl: &'n Netlist, port: &str) -> Option<&'n PortRef> {
        let mut seen: HashSet<usize> = HashSet::default();
        let mut todo: Vec<usize> = self.by_port.get(port).cloned().unwrap_or_default();
        while let Some(c) = todo.pop() {
            if !seen.insert(c) {
                continue;
            }
            for r in &nl.connections[c].ports {
                if is_output(nl, r) {
                    return Some(r);
                }
                let path = format!("{}.{}", r.component, r.port);
                todo.extend(self.by_port.get(&path).into_iter().flatten().filter(|k| !seen.contains(k)));
            }
        }
        None
    }
}

/// Whether `r` is a signal output of its component.
fn is_output(nl: &Netlist, r: &PortRef) -> bool {
    let Some(decl) = nl.component(&r.component) else { return false };
    let ports = (decl.ty.build)(&decl.params).map(|m| m.ports()).unwrap_or_default();
    ports.iter().any(|p| p.name == r.port && p.causality == Causality::Output)
}

#[cfg(test)]
mod tests {
    use crate::parse::testing::{at, error, labels};

    use crate::{parse, InputDecl};

    /// An RC circuit charged through a signal-driven voltage source, its command an input.
    const RC: &str = r#"(
    version: 1,
    components: {
        "drive": SignalVoltageSource,
        "r": Resistor(r: "1 kOhm"),
        "c": Capacitor(c: "1 mF"),
        "gnd": Ground,
        "k": Constant(k: 2),
    },
    connections: [["drive.p", "r.p"], ["r.n", "c.p"], ["c.n", "drive.n", "gnd.p"]],
    inputs: { "U": "drive.v" },
    simulation: (stop: 1),
)"#;

    fn ok(text: &str) -> crate::Netlist {
        parse("m.ron", text, kirchhoff_library::REGISTRY).map_err(|d| d.render()).unwrap()
    }

    #[test]
    fn an_input_is_a_component_connected_to_its_port() {
        let nl = ok(RC);
        let span = {
            let (l, c) = at(RC, r#""U""#);
            nl.source.offset(l, c)..nl.source.offset(l, c) + 3
        };
        assert_eq!(nl.inputs, vec![InputDecl { name: "U".into(), port: "drive.v".into(), span }]);
        let u = nl.component("U").expect("the input's component");
        assert_eq!((u.ty.name, u.params.get("start")), ("Input", 0.0));
        let last = nl.connections.last().unwrap();
        let ports: Vec<String> = last.ports.iter().map(|p| format!("{}.{}", p.component, p.port)).collect();
        assert_eq!(ports, ["U.y", "drive.v"]);
        // The long form: the start value in SI, with the unit it was written with.
        let long = ok(&RC.replace(r#""drive.v" }"#, r#"(start: "12 mV", port: "drive.v") }"#));
        let u = long.component("U").unwrap();
        assert_eq!(u.params.get("start"), 12e-3);
        assert_eq!(u.params.dim("start", 0).map(|d| d.symbol()), Some("V"));
        assert_eq!(long.inputs[0].port, "drive.v");
        let bare = ok(&RC.replace(r#""drive.v" }"#, r#"(port: "drive.v", start: 5) }"#));
        assert_eq!(bare.component("U").unwrap().params.get("start"), 5.0);
    }

    /// Each error of an input, at its place in the file.
    #[test]
    fn input_errors_point_at_the_input() {
        let cases: &[(&str, &str, &str, &str)] = &[
            // (replacement of the inputs block, code, message, where the first label points)
            (
                r#"{ "k": "drive.v" }"#,
                "input_name_taken",
                "input `k` has the name of a component",
                r#""k": "d"#,
            ),
            (
                r#"{ "U": "drive" }"#,
                "bad_input_port",
                "input `U`: `drive` is not `component.port`",
                r#""drive" }"#,
            ),
            (
                r#"{ "U": "drove.v" }"#,
                "unknown_component",
                "input `U`: no component `drove` in this model",
                r#""drove.v""#,
            ),
            (
                r#"{ "U": "drive.w" }"#,
                "unknown_port",
                "input `U`: SignalVoltageSource `drive` has no port `w`",
                r#""drive.w""#,
            ),
            (
                r#"{ "U": "drive.p" }"#,
                "not_a_signal_input",
                "input `U`: `drive.p` is a physical (electrical) port, not a signal input",
                r#""drive.p" }"#,
            ),
            (
                r#"{ "U": "k.y" }"#,
                "not_a_signal_input",
                "input `U`: `k.y` is a signal output, not a signal input",
                r#""k.y""#,
            ),
            (
                r#"{ "U": "drive.v", "V": (port: "drive.v") }"#,
                "input_driven_twice",
                "`drive.v` is named by two inputs, `U` and `V`",
                r#""drive.v") }"#,
            ),
            (
                r#"{ "U": "drive.v", "U": "drive.v" }"#,
                "duplicate_input",
                "input `U` is named twice",
                r#""U": "drive.v" }"#,
            ),
            (
                r#"{ "U": (port: "drive.v", start: "12 qV") }"#,
                "bad_start",
                "input `U`: start value: ",
                r#""12 qV""#,
            ),
            (r#"{ "U": (start: 1) }"#, "missing_port", "input `U` names no port", r#"1) }"#),
        ];
        for &(block, code, message, place) in cases {
            let text = RC.replace(r#"{ "U": "drive.v" }"#, block);
            let Err(d) = parse("m.ron", &text, kirchhoff_library::REGISTRY) else { panic!("{block} parsed") };
            assert_eq!(d.code, format!("kirchhoff::{code}"), "{block}: {}", d.render());
            assert!(d.message.starts_with(message), "{block}: {}", d.message);
            // The last occurrence: a name or port given twice is pointed at where it is repeated.
            let off = text.rfind(place).unwrap();
            assert_eq!(labels(&d)[0].0, line_col(&text, off), "{block}: {}", d.render());
            assert!(d.render().contains("m.ron:"), "{}", d.render());
        }
    }

    /// `(line, column)` of byte offset `off`, as the diagnostics count them.
    fn line_col(text: &str, off: usize) -> (usize, usize) {
        let line = text[..off].matches('\n').count() + 1;
        let start = text[..off].rfind('\n').map_or(0, |k| k + 1);
        (line, text[start..off].chars().count() + 1)
    }

    /// A port already written by a connection: the error names the driver and points at it,
    /// also when the driver reaches the port through another connection of the same node.
    #[test]
    fn an_input_to_a_driven_port_names_the_driver() {
        let text = RC.replace(r#"["drive.p", "r.p"]"#, r#"["k.y", "drive.v"], ["drive.p", "r.p"]"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::input_already_driven");
        assert_eq!(d.message, "input `U`: `drive.v` is already driven by `k.y`");
        let l = labels(&d);
        assert_eq!(l[1], (at(&text, r#""k.y""#), "its driver".to_string()));
        // Through a second connection of the node: k.y → g.u, and g.u with drive.v.
        let text = RC
            .replace(r#""k": Constant(k: 2),"#, r#""k": Constant(k: 2), "g": Gain(k: 1),"#)
            .replace(r#"["drive.p", "r.p"]"#, r#"["g.y", "drive.v"], ["k.y", "g.u"], ["drive.p", "r.p"]"#)
            .replace(r#"inputs: { "U": "drive.v" }"#, r#"inputs: { "U": "g.u" }"#);
        let d = error(&text);
        assert_eq!(d.message, "input `U`: `g.u` is already driven by `k.y`");
    }
}
