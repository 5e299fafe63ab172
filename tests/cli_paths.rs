//! Command-line paths through the real binary, each against a number known from outside the
//! program: `--events` (no events, breakpoints at the file's times, a check valve opening at its
//! closed-form time), a successful `--set` (the RC charge with τ = 2 s), `components`, and the
//! chatter guard at its default settings.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_paths").join(test);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn kirchhoff(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN).args(args).current_dir(cwd).output().expect("run kirchhoff")
}

fn succeeded(out: &Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{what}: exit code {:?}, stderr:\n{stderr}", out.status.code());
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A CSV file as its header and its rows of fields.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("a header").split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(str::to_string).collect()).collect())
}

/// Simulates `text` (written to `test/model.ron`) with `--events`; the event rows.
fn events_of(test: &str, text: &str) -> Vec<Vec<String>> {
    let d = dir(test);
    std::fs::write(d.join("model.ron"), text).expect("write model");
    let out = kirchhoff(&["simulate", "model.ron", "-o", "out.csv", "--events", "events.csv"], &d);
    succeeded(&out, test);
    let (header, rows) = read_csv(&d.join("events.csv"));
    assert_eq!(header, ["t", "component", "event", "direction"]);
    rows
}

/// The RC model has no switching component and no time event but its source's step at t = 0,
/// which is the start: the events file is its header alone.
#[test]
fn events_file_of_the_rc_model_is_empty() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/rc.ron")).unwrap();
    let rows = events_of("rc_events", &text);
    assert!(rows.is_empty(), "events of the RC model: {rows:?}");
}

/// A `Step` at 0.3 s and a `Table` with breakpoints at 0.2 s and 0.7 s: the file's three times, in
/// order, each a time event of its block; the integral of their sum is ∫ = 1·0.5 − 1·0.3 + 2·0.7
/// = 1.6 at t = 1 s (each value times how long it is held).
#[test]
fn events_file_lists_the_breakpoints_at_the_file_s_times() {
    let text = r#"(version: 1,
        components: {
            "st": Step(time: 0.3, before: 0, after: 2),
            "tb": Table(times: [0.2, 0.7], values: [1, -1], before: 0),
            "sum": Sum(signs: [1, 1]),
            "int": Integrator(k: 1),
        },
        connections: [["st.y", "sum.u1"], ["tb.y", "sum.u2"], ["sum.y", "int.u"]],
        outputs: { "y": "int.y" },
        simulation: (stop: 1, output_step: 0.1),
    )"#;
    let rows = events_of("breakpoints", text);
    let want = [("0.2", "tb", "breakpoint"), ("0.3", "st", "step"), ("0.7", "tb", "breakpoint")];
    assert_eq!(rows.len(), want.len(), "{rows:?}");
    for (row, (t, comp, what)) in rows.iter().zip(want) {
        assert_eq!(row[0].parse::<f64>().unwrap(), t.parse::<f64>().unwrap(), "{row:?}");
        assert_eq!((row[1].as_str(), row[2].as_str(), row[3].as_str()), (comp, what, "time"));
    }
    let (_, out) = read_csv(&dir("breakpoints").join("out.csv"));
    let y_end: f64 = out.last().unwrap()[1].parse().unwrap();
    assert!((y_end - 1.6).abs() < 1e-6, "∫ = {y_end}, exact 1.6");
}

/// A volume charged by a constant flow through a check valve to a tank (the circuit of
/// `tests/eha_components.rs`): the valve opens when p = p_tank + crack, at
/// t = (p_tank + crack − p0)·V/(β·q) = 1.5e5 Pa · 1e-3 m³ / (1e9 Pa · 1e-5 m³/s) = 15 ms, rising, and
/// never closes (the flow keeps it open).
#[test]
fn events_file_has_the_check_valve_opening_at_its_closed_form_time() {
    let (v, beta, p0, q, pt, crack) = (1e-3, 1e9, 1e5, 1e-5, 2e5, 5e4);
    let text = format!(
        r#"(version: 1,
        components: {{
            "src": FlowSource(q: {q}),
            "vol": Volume(volume: {v}, bulk_modulus: {beta}, p0: {p0}),
            "cv": CheckValve(k: 1e-9, crack: {crack}),
            "tank": PressureSource(p: {pt}),
        }},
        connections: [["src.port", "vol.port", "cv.a"], ["cv.b", "tank.port"]],
        outputs: {{ "p": "vol.port.p" }},
        simulation: (stop: 0.05, output_step: "1 ms", rtol: 1e-10, atol: 1e-12),
    )"#
    );
    let rows = events_of("check_valve", &text);
    assert_eq!(rows.len(), 1, "{rows:?}");
    let t_open = (pt + crack - p0) * v / (beta * q);
    let t: f64 = rows[0][0].parse().unwrap();
    assert!((t - t_open).abs() < 1e-9, "opens at {t} s, exact {t_open} s");
    assert_eq!((rows[0][1].as_str(), rows[0][2].as_str(), rows[0][3].as_str()), ("cv", "open", "rising"));
}

/// `--set r.r="2 kOhm"` on models/rc.ron: τ = R·C = 2 kΩ · 1 mF = 2 s, and the written CSV follows
/// v = 10·(1 − e^(−t/τ)) (the file's rtol 1e-8 keeps the error far below 1e-6 V); with the file's
/// 1 kΩ the difference would reach 2.4 V.
#[test]
fn set_overrides_a_parameter_in_the_run() {
    let d = dir("set");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/rc.ron");
    let out = kirchhoff(&["simulate", model.to_str().unwrap(), "-o", "rc.csv", "--set", "r.r=2 kOhm"], &d);
    succeeded(&out, "--set");
    let (header, rows) = read_csv(&d.join("rc.csv"));
    assert_eq!(header, ["t", "v"]);
    assert_eq!(rows.len(), 501, "0 to 5 s every 10 ms");
    let tau = 2e3 * 1e-3;
    for r in &rows {
        let (t, v): (f64, f64) = (r[0].parse().unwrap(), r[1].parse().unwrap());
        let exact = 10.0 * (1.0 - (-t / tau).exp());
        assert!((v - exact).abs() < 1e-6, "t = {t}: v = {v} V, exact {exact} V");
    }
}

/// `kirchhoff components` lists every type a model file may name, each once, under its domain.
#[test]
fn components_lists_every_type() {
    let out = succeeded(&kirchhoff(&["components"], Path::new(".")), "components");
    let listed: Vec<&str> =
        out.lines().filter(|l| l.starts_with("  ")).filter_map(|l| l.split_whitespace().next()).collect();
    let registry: Vec<&str> = kirchhoff::library::REGISTRY.iter().map(|t| t.name).collect();
    assert_eq!(listed.len(), registry.len(), "listed {listed:?}");
    for t in kirchhoff::library::REGISTRY {
        assert_eq!(listed.iter().filter(|n| **n == t.name).count(), 1, "{} in\n{out}", t.name);
        // Under its domain's heading: the last heading above its line is `domain:`.
        let at = out.lines().position(|l| l.split_whitespace().next() == Some(t.name)).unwrap();
        let heading = out.lines().take(at).filter(|l| !l.starts_with(' ')).last().unwrap_or_default();
        assert_eq!(heading, format!("{}:", t.domain), "{} is listed under `{heading}`", t.name);
    }
    // The types the model files and the README use are among them.
    for name in ["Resistor", "Capacitor", "DcMotor", "Pump", "CheckValve", "Cylinder", "Saturation"] {
        assert!(listed.contains(&name), "{name} missing");
    }
}

/// `kirchhoff components Resistor`: its law, both electrical pins with their units, and the
/// resistance in ohms, required and positive.
#[test]
fn components_resistor_shows_ports_parameters_and_equations() {
    let out = succeeded(&kirchhoff(&["components", "Resistor"], Path::new(".")), "components Resistor");
    let section = |name: &str| -> Vec<String> {
        let mut lines = out.lines().skip_while(|l| l.trim() != name).skip(1);
        let mut v = Vec::new();
        for l in lines.by_ref() {
            if !l.starts_with(' ') {
                break;
            }
            v.push(l.split_whitespace().collect::<Vec<_>>().join(" "));
        }
        v
    };
    assert!(out.starts_with("Resistor (electrical)"), "{out}");
    assert_eq!(section("Equations:"), ["p.v − n.v = r·i; i = p.i = −n.i"], "{out}");
    let ports = section("Ports:");
    assert_eq!(ports.len(), 2, "{out}");
    assert!(ports[0].starts_with("p electrical: v [V], i [A] positive into the component"), "{out}");
    assert!(ports[1].starts_with("n electrical: v [V], i [A] positive into the component"), "{out}");
    let params = section("Parameters:");
    assert_eq!(params.len(), 1, "{out}");
    assert!(params[0].starts_with("r [Ohm] required, > 0"), "{out}");
    // An unknown name is a usage error naming it, not a panic.
    let bad = kirchhoff(&["components", "Resistorr"], Path::new("."));
    assert_ne!(bad.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("Resistorr"));
}

/// A relay feedback loop that truly chatters: x'' = −M·sign(x), the sign a `Saturation(±1)` of
/// −10^6·x, with M = 10^14 m/s² and x(0) = A = 1 mm at rest. It is a bang-bang oscillator of period
/// T = 4·√(2A/M) = 17.9 ns (a quarter period falls from A under constant acceleration M), so each
/// limit of the saturation is crossed twice per period, at T/4 + k·T/2. At the default guard (more
/// than 50 switches of one surface within 1 µs) the 51st crossing of the lower limit, at
/// T/4 + 50·T/2 = 25.25·T = 452 ns, stops the run: exit 3, the error names the component and the
/// surface, and the partial results up to there are kept.
#[test]
fn chatter_guard_at_default_settings_stops_a_relay_loop() {
    let (amp, accel) = (1e-3f64, 1e14f64);
    let text = format!(
        r#"(version: 1,
        components: {{
            "x": Integrator(k: 1, y0: {amp}),
            "v": Integrator(k: {accel}, y0: 0),
            "kx": Gain(k: -1e6),
            "relay": Saturation(max: 1, min: -1),
        }},
        connections: [["x.y", "kx.u"], ["kx.y", "relay.u"], ["relay.y", "v.u"], ["v.y", "x.u"]],
        outputs: {{ "x": "x.y" }},
        simulation: (stop: 1e-5),
    )"#
    );
    let d = dir("chatter");
    std::fs::write(d.join("relay.ron"), text).unwrap();
    let out = kirchhoff(&["simulate", "relay.ron", "-o", "relay.csv"], &d);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("chattering"), "{stderr}");
    assert!(stderr.contains("`relay` (lower limit) switched 51 times within 1e-6 s"), "{stderr}");
    let t: f64 = stderr
        .split("chattering at t = ")
        .nth(1)
        .and_then(|s| s.split(" s:").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no time in\n{stderr}"));
    let period = 4.0 * (2.0 * amp / accel).sqrt();
    // The message gives the time to 1 ns; the linear band of the saturation (|x| < 1 µm, 1e-3 of A)
    // shifts the crossings by less than that.
    assert!((t - 25.25 * period).abs() < 2e-9, "stopped at {t} s, exact {} s", 25.25 * period);
    assert!(!d.join("relay.csv").exists(), "a failed run leaves no complete results file");
    let (_, rows) = read_csv(&d.join("relay.csv.partial"));
    assert!(rows.len() > 100, "{} rows kept", rows.len());
    let last: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!(last <= t + 1e-9 && last > t - period, "last row at {last} s, failure at {t} s");
    // Every kept x is within the amplitude: energy is conserved in the bang-bang oscillation.
    for r in &rows {
        let x: f64 = r[1].parse().unwrap();
        assert!(x.is_finite() && x.abs() <= amp * (1.0 + 1e-4), "x = {x}");
    }
}
