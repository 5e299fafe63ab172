//! The component documentation against the components: every name an equation text uses is a
//! parameter, a port, a variable path or a variable the component declares, every variable it
//! declares is an output path, and `kirchhoff components NAME` lists them.

mod common;

use std::collections::BTreeSet;
use std::process::Command;

use common::{column, run};
use kirchhoff::model::{ComponentType, Domain};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// Words of the equation texts that name no variable: prose, functions, indices and the
/// exponents of a polynomial. Only short words are checked (see [`documented_names`]), so only
/// short words need to be here.
const NOT_NAMES: &[&str] = &[
    "the", "for", "to", "on", "it", "at", "an", "in", "no", "its", "run", "t", "dt", "d", "max", "min", "k",
    "m", "n",
];

/// Names a type's equation text uses that its component may not know, with the reason.
const EXCEPTIONS: &[(&str, &[&str])] = &[
    // `u(k+1)`: the (k+1)-th input.
    ("Sum", &["u"]),
    // `u1·u2·…·un`.
    ("Product", &["un"]),
    // Y(s)/U(s) in the Laplace variable `s`; the states x1 … xn exist for a denominator of
    // order n ≥ 1, and the documentation's example instance has order 0.
    ("TransferFunction", &["s", "x1", "xn"]),
    // The function `sin`.
    ("Sine", &["sin"]),
    // `Δp`: the pressure drop a.p − b.p.
    ("Orifice", &["p"]),
    // Local symbols of the law: the opening `y`, the edge flows `q_PA` … and the edge law Q(a, Δp).
    ("ProportionalValve4x3", &["a", "p", "y", "q_PA", "q_BT", "q_PB", "q_AT"]),
    // Cell k's pressure p_k (p_1 … p_N are p1 … pN), branch k's flow q_k and length l.
    ("Line", &["dp_k", "dq_k", "l", "p_0", "p_", "q_0", "q_N", "q_", "q_k"]),
];

/// The short names and the dotted paths an equation text uses: a dotted path (`p.v`), or a word
/// of at most three characters, or one with a digit or an underscore (`v0`, `k_leak`). Words
/// with a capital (`D`, `F_stop`, `Y(s)`) are the text's own abbreviations. A derivative `dv`
/// names `v`.
fn documented_names(doc: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    for c in doc.chars().chain(std::iter::once(' ')) {
        // An apostrophe keeps the word together, to be skipped as prose (`port's`).
        if c.is_ascii_alphanumeric() || c == '_' || c == '\'' || (c == '.' && !word.is_empty()) {
            word.push(c);
            continue;
        }
        let w = word.trim_end_matches('.').to_string();
        word.clear();
        let first = w.chars().next();
        if !first.is_some_and(|f| f.is_ascii_lowercase()) || w.contains('\'') {
            continue;
        }
        let short = w.chars().count() <= 3 || w.contains('_') || w.chars().any(|c| c.is_ascii_digit());
        if w.contains('.') || short {
            out.push(w);
        }
    }
    out
}

/// Every name a component of type `t` answers to: parameters, ports, `port.across` and
/// `port.through` paths, own variables and views.
fn known_names(t: &ComponentType) -> BTreeSet<String> {
    let m = t.example().unwrap_or_else(|e| panic!("{}: no example instance: {e}", t.name));
    let mut names: BTreeSet<String> = t.params.iter().map(|p| p.name.to_string()).collect();
    for p in m.ports() {
        names.insert(p.name.to_string());
        if p.domain != Domain::Signal {
            names.insert(format!("{}.{}", p.name, p.domain.across().0));
            if let Some((th, _)) = p.domain.through() {
                names.insert(format!("{}.{th}", p.name));
            }
        }
    }
    names.extend(m.variables().iter().map(|v| v.name.to_string()));
    names.extend(m.views().iter().map(|v| v.name.to_string()));
    names
}

/// Regression: the Inductor documented `i` (`l·di/dt = p.v − n.v; i = p.i = −n.i`) but `l.i`
/// was no output path; Pump used `w`, Volume `p` and `q`, the two-pin sources `i`. Every name
/// an equation text uses must be one the component answers to.
#[test]
fn every_name_a_component_documents_is_addressable() {
    let mut missing = Vec::new();
    for t in kirchhoff::library::REGISTRY {
        let known = known_names(t);
        let allowed = EXCEPTIONS.iter().find(|(n, _)| *n == t.name).map_or(&[][..], |(_, a)| a);
        for name in documented_names(t.doc) {
            let derivative = name.strip_prefix('d').is_some_and(|rest| known.contains(rest));
            if !(known.contains(&name)
                || derivative
                || NOT_NAMES.contains(&name.as_str())
                || allowed.contains(&name.as_str()))
            {
                missing.push(format!("{}: `{name}` in \"{}\"", t.name, t.doc));
            }
        }
    }
    assert!(missing.is_empty(), "names documented but not declared:\n{}", missing.join("\n"));
}

/// Port, variable and view names of one component never collide: an output path names one slot.
#[test]
fn names_of_a_component_are_unique() {
    for t in kirchhoff::library::REGISTRY {
        let m = t.example().expect("example instance");
        let mut seen = BTreeSet::new();
        let ports = m.ports().into_iter().map(|p| p.name);
        let vars = m.variables().into_iter().map(|v| v.name);
        for name in ports.chain(vars).chain(m.views().into_iter().map(|v| v.name)) {
            assert!(seen.insert(name), "{}: `{name}` names two things", t.name);
        }
    }
}

/// The lines of `kirchhoff components NAME` between `Variables:` and the next section.
fn listed_variables(name: &str) -> Vec<String> {
    let out = Command::new(BIN).args(["components", name]).output().expect("run kirchhoff");
    assert_eq!(out.status.code(), Some(0), "components {name}");
    let text = String::from_utf8(out.stdout).expect("utf-8");
    text.lines()
        .skip_while(|l| *l != "Variables:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().next().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn components_inductor_lists_i_under_variables() {
    assert_eq!(listed_variables("Inductor"), ["i"]);
    assert_eq!(listed_variables("Capacitor"), ["v", "i"]);
    assert_eq!(listed_variables("Resistor"), ["i"]);
    assert_eq!(listed_variables("Volume"), ["p", "q"]);
    assert_eq!(listed_variables("Pump"), ["w"]);
    assert_eq!(listed_variables("Inertia"), ["phi", "w"]);
}

/// Regression: `Torque` took `f`, documented as a force.
#[test]
fn components_torque_takes_tau() {
    let out = Command::new(BIN).args(["components", "Torque"]).output().expect("run kirchhoff");
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let params: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != "Parameters:")
        .skip(1)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(params, ["tau"], "{text}");
    assert!(text.contains("  tau        signal input"), "{text}");
    assert!(!text.contains("force"), "{text}");
}

/// Regression: `components Saturation` printed no ports (its example limits were equal).
#[test]
fn components_lists_the_ports_of_a_band_block() {
    for name in ["Saturation", "DeadZone"] {
        let out = Command::new(BIN).args(["components", name]).output().expect("run kirchhoff");
        let text = String::from_utf8(out.stdout).expect("utf-8");
        assert!(text.contains("Ports:\n  u "), "{name}:\n{text}");
        assert!(!text.contains("ports depend on parameters"), "{name}:\n{text}");
    }
}

/// `l.i` is the inductor's current: equal to `l.p.i` at every output, and to the RL step's closed
/// form i(t) = V/R·(1 − e^(−tR/L)); `r.i` is the same loop current, and the source's `i` (from
/// its p to its n through it) is its negative.
#[test]
fn an_inductor_current_is_addressed_as_l_i() {
    let text = r#"(
        version: 1,
        components: {
            "source": VoltageSource(v: "10 V"),
            "r": Resistor(r: "10 Ohm"),
            "l": Inductor(l: "500 mH"),
            "gnd": Ground,
        },
        connections: [["source.p", "r.p"], ["r.n", "l.p"], ["l.n", "source.n", "gnd.p"]],
        outputs: { "i": "l.i", "i_pin": "l.p.i", "ir": "r.i", "is": "source.i" },
        simulation: (stop: 0.5, output_step: "1 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = run("rl_views.ron", text);
    assert_eq!(mem.units, ["A", "A", "A", "A"]);
    let (i, pin, ir, is) = (column(&mem, "i"), column(&mem, "i_pin"), column(&mem, "ir"), column(&mem, "is"));
    assert_eq!(i, pin, "l.i and l.p.i are one unknown");
    let (v, r, l) = (10.0, 10.0, 0.5);
    let exact = |t: f64| v / r * (1.0 - (-t * r / l).exp());
    let err = mem.t.iter().zip(&i).map(|(&t, &x)| (x - exact(t)).abs()).fold(0.0, f64::max);
    assert!(err < 1e-6 * v / r, "l.i off its closed form by {err:e} A");
    for k in 0..i.len() {
        assert_eq!(ir[k], i[k], "r.i at row {k}");
        assert_eq!(is[k], -i[k], "source.i at row {k}");
    }
}

/// A volume's `p` and `q` are its port's; a pump's `w` is its shaft's.
#[test]
fn volume_and_pump_views_are_their_ports() {
    let text = r#"(
        version: 1,
        components: {
            "fill": FlowSource(q: "0.6 l/min"),
            "chamber": Volume(volume: "1 l", p0: "1 bar"),
            "pump": Pump(displacement: "1e-6 m^3/rad"),
            "a": PressureSource(p: "2 bar"),
            "b": PressureSource(p: "2 bar"),
            "case": PressureSource(p: "1 bar"),
            "rotor": Inertia(j: "0.1 kg*m^2", w0: "10 rad/s"),
        },
        connections: [
            ["fill.port", "chamber.port"],
            ["pump.a", "a.port"], ["pump.b", "b.port"], ["pump.case", "case.port"],
            ["pump.shaft", "rotor.flange"],
        ],
        outputs: { "p": "chamber.p", "port_p": "chamber.port.p", "q": "chamber.q", "w": "pump.w" },
        simulation: (stop: 1, output_step: "0.1 s", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = run("views.ron", text);
    assert_eq!(mem.units, ["Pa", "Pa", "m^3/s", "rad/s"]);
    assert_eq!(column(&mem, "p"), column(&mem, "port_p"));
    // p = p0 + β·q·t/V with the default β = 1.5e9 Pa; the pump's pressures are equal, so the
    // shaft feels no torque and keeps its speed.
    for (k, &t) in mem.t.iter().enumerate() {
        let exact = 1e5 + 1.5e9 * 1e-5 * t / 1e-3;
        assert!((column(&mem, "p")[k] - exact).abs() <= 1e-6 * exact, "p at t = {t}");
        assert!((column(&mem, "q")[k] - 1e-5).abs() <= 1e-12, "q at t = {t}");
        assert!((column(&mem, "w")[k] - 10.0).abs() <= 1e-9, "w at t = {t}");
    }
}
