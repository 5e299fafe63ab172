//! Bad input through the real binary: every model below is wrong in one way. `kirchhoff check`
//! and `kirchhoff simulate` must exit with code 1 without panicking, and print
//! `error: FILE:LINE:COL: message` with the right line and column (computed here from the text),
//! the offending line of the file as a snippet, and the words that say what is wrong.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// A valid RC circuit that the cases below break.
const RC: &str = r#"(
    version: 1,
    components: {
        "source": VoltageSource(v: "10 V"),
        "r": Resistor(r: "1 kOhm"),
        "c": Capacitor(c: "1 mF"),
        "gnd": Ground,
    },
    connections: [
        ["source.p", "r.p"],
        ["r.n", "c.p"],
        ["c.n", "source.n", "gnd.p"],
    ],
    simulation: (stop: 1),
)
"#;

/// Where the error must point: the first (or last) occurrence of `needle`, shifted by `skip`
/// characters into it.
enum Loc {
    First(&'static str, usize),
    Last(&'static str, usize),
}

fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad_input").join(test);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn run(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN).args(args).current_dir(cwd).output().expect("run kirchhoff")
}

/// 1-based line and character column of byte `off`.
fn line_col(text: &str, off: usize) -> (usize, usize) {
    let line_start = text[..off].rfind('\n').map_or(0, |k| k + 1);
    (text[..off].matches('\n').count() + 1, text[line_start..off].chars().count() + 1)
}

fn assert_failed_cleanly(out: &Output, what: &str) -> String {
    assert_failed_with(out, 1, what)
}

/// Asserts exit code `code` without a panic; returns standard error.
fn assert_failed_with(out: &Output, code: i32, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{what}: exit code {:?}, stderr:\n{stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "{what}: panicked:\n{stderr}");
    assert!(!stderr.contains("RUST_BACKTRACE"), "{what}: panicked:\n{stderr}");
    stderr
}

/// Writes `text` to `test/model.ron`, runs `check` and `simulate` on it and checks the report.
fn expect_error(test: &str, text: &str, loc: Loc, words: &[&str]) -> String {
    let d = dir(test);
    let file = d.join(format!("{test}.ron"));
    std::fs::write(&file, text).expect("write model");
    let off = match loc {
        Loc::First(n, skip) => text.find(n).map(|o| o + skip),
        Loc::Last(n, skip) => text.rfind(n).map(|o| o + skip),
    }
    .expect("the location's text is in the model");
    let (line, col) = line_col(text, off);
    let snippet = text.lines().nth(line - 1).expect("line").trim();
    let path = file.display().to_string();
    let csv = d.join("out.csv");
    let mut reports = Vec::new();
    for args in [vec!["check", &path], vec!["simulate", &path, "-o", csv.to_str().expect("utf-8 path")]] {
        let out = run(&args, &d);
        let stderr = assert_failed_cleanly(&out, &format!("{test} ({})", args[0]));
        let first = stderr.lines().next().unwrap_or_default();
        let want = format!("error: {path}:{line}:{col}: ");
        assert!(first.starts_with(&want), "{test}: first line should start with `{want}`:\n{stderr}");
        assert!(stderr.contains(snippet), "{test}: the snippet `{snippet}` is not shown:\n{stderr}");
        for w in words {
            assert!(stderr.contains(w), "{test}: `{w}` missing from:\n{stderr}");
        }
        assert!(
            !csv.exists() && !d.join("out.csv.partial").exists(),
            "{test}: results written for a bad model"
        );
        reports.push(stderr);
    }
    reports.swap_remove(0)
}

#[test]
fn ron_syntax_error_missing_comma() {
    let text = RC.replace(r#""r": Resistor(r: "1 kOhm"),"#, r#""r": Resistor(r: "1 kOhm")"#);
    // ron notices the missing comma at the next entry, `"c"`, and says what it found there.
    expect_error(
        "syntax_comma",
        &text,
        Loc::First(r#""c": Capacitor"#, 0),
        &["RON syntax error", "found `\"c\"`"],
    );
}

#[test]
fn ron_syntax_error_bracket_too_many() {
    let text = RC.replace(r#"["r.n", "c.p"],"#, r#"["r.n", "c.p"]],"#);
    // The extra `]` ends `connections`; ron stops at the next connection, which is then outside
    // any list. The report points there and at the bracket that ended the list.
    expect_error(
        "syntax_bracket",
        &text,
        Loc::First(r#"["c.n""#, 0),
        &["RON syntax error", "found `[`", "`connections` ends here: is this bracket one too many?"],
    );
}

#[test]
fn unterminated_string() {
    let text = RC.replace(r#"Capacitor(c: "1 mF")"#, r#"Capacitor(c: "1 mF)"#);
    expect_error(
        "syntax_string",
        &text,
        Loc::First(r#""1 mF)"#, 0),
        &["Capacitor `c`: parameter `c`: the string runs over a line break", "closing `\"` missing?"],
    );
}

#[test]
fn unknown_component_type_suggests_the_closest() {
    let text = RC.replace("Resistor(", "Resistr(");
    expect_error(
        "unknown_type",
        &text,
        Loc::First("Resistr(", 0),
        &["unknown component type `Resistr` for `r`", "did you mean `Resistor`?"],
    );
}

#[test]
fn unknown_parameter_suggests_the_closest() {
    let text = RC.replace(r#"Capacitor(c: "1 mF")"#, r#"Capacitor(c: "1 mF", vo: "1 V")"#);
    expect_error(
        "unknown_parameter",
        &text,
        Loc::First("vo: ", 0),
        &["Capacitor has no parameter `vo` (in `c`)", "did you mean `v0`?"],
    );
}

#[test]
fn missing_parameter_points_at_the_type() {
    let text = RC.replace(r#"Resistor(r: "1 kOhm")"#, "Resistor()");
    expect_error(
        "missing_parameter",
        &text,
        Loc::First("Resistor()", 0),
        &["Resistor `r` needs parameter `r` [Ohm]"],
    );
}

#[test]
fn unknown_port_suggests_the_closest() {
    let text = RC.replace(r#"["r.n", "c.p"]"#, r#"["r.n", "c.pos"]"#);
    // `pos` is no edit-distance typo of `p`, but an abbreviation of it.
    expect_error(
        "unknown_port",
        &text,
        Loc::First(r#""c.pos""#, 0),
        &["Capacitor `c` has no port `pos`", "did you mean `c.p`?", "Capacitor has ports: p, n"],
    );
}

#[test]
fn unknown_component_in_a_connection_suggests_the_closest() {
    let text = RC.replace(r#"["source.p", "r.p"]"#, r#"["sorce.p", "r.p"]"#);
    expect_error(
        "unknown_component",
        &text,
        Loc::First(r#""sorce.p""#, 0),
        &["no component `sorce` in this model", "did you mean `source`?"],
    );
}

#[test]
fn unit_of_the_wrong_dimension_names_both() {
    let text = RC.replace(r#"Resistor(r: "1 kOhm")"#, r#"Resistor(r: "5 mm")"#);
    expect_error(
        "wrong_unit",
        &text,
        Loc::First(r#""5 mm""#, 0),
        &["Resistor `r`: parameter `r`", "`5 mm` is a length [m]", "expects a resistance [Ohm]"],
    );
}

#[test]
fn regression_column_after_non_ascii_unit() {
    // ron counts columns in bytes; `Ω` is two. The error must still point at `rr`.
    let text = RC.replace(r#"Resistor(r: "1 kOhm")"#, r#"Resistor(r: "1 kΩ", rr: 2)"#);
    expect_error("non_ascii_column", &text, Loc::First("rr: 2", 0), &["Resistor has no parameter `rr`"]);
}

#[test]
fn negative_mass_is_not_physical() {
    let text = r#"(
    version: 1,
    components: {
        "wall": Fixed,
        "spring": Spring(k: "100 N/m"),
        "load": Mass(m: "-2 kg"),
    },
    connections: [["wall.flange", "spring.a"], ["spring.b", "load.flange"]],
    simulation: (stop: 1),
)
"#;
    expect_error(
        "negative_mass",
        text,
        Loc::First(r#""-2 kg""#, 0),
        &["Mass `load`: parameter `m` must be > 0, got -2 [kg]"],
    );
}

#[test]
fn zero_volume_is_not_physical() {
    let text = r#"(
    version: 1,
    components: {
        "pump": FlowSource(q: "1 l/min"),
        "tank": Volume(volume: 0, p0: "1 bar"),
    },
    connections: [["pump.port", "tank.port"]],
    simulation: (stop: 1),
)
"#;
    expect_error(
        "zero_volume",
        text,
        Loc::First("volume: 0", 8),
        &["Volume `tank`: parameter `volume` must be > 0, got 0 [m^3]"],
    );
}

#[test]
fn duplicate_component_names() {
    let text = RC
        .replace("        \"gnd\": Ground,\n", "        \"gnd\": Ground,\n        \"r\": Resistor(r: 5),\n");
    expect_error(
        "duplicate_name",
        &text,
        Loc::Last(r#""r": Resistor"#, 0),
        &["duplicate component name `r`", "first defined here"],
    );
}

#[test]
fn ports_of_different_domains_cannot_be_connected() {
    let text = r#"(
    version: 1,
    components: {
        "source": VoltageSource(v: "10 V"),
        "r": Resistor(r: "1 kOhm"),
        "tank": Volume(volume: "1 l"),
        "gnd": Ground,
    },
    connections: [
        ["source.p", "r.p"],
        ["r.n", "tank.port"],
        ["source.n", "gnd.p"],
    ],
    simulation: (stop: 1),
)
"#;
    expect_error(
        "domain_mismatch",
        text,
        Loc::First(r#""r.n""#, 0),
        &["port `r.n` is electrical, `tank.port` is hydraulic: they cannot be connected"],
    );
}

#[test]
fn a_port_left_unconnected() {
    let text = RC.replace("        [\"r.n\", \"c.p\"],\n", "").replace(r#"["c.n","#, r#"["c.p", "c.n","#);
    expect_error(
        "unconnected_port",
        &text,
        Loc::First(r#""r": Resistor"#, 0),
        &["electrical port `r.n` is not connected", "connect `r.n` to another electrical port"],
    );
}

#[test]
fn a_circuit_without_ground_is_floating() {
    let text = RC.replace("        \"gnd\": Ground,\n", "").replace(r#", "gnd.p"]"#, "]");
    expect_error(
        "floating",
        &text,
        Loc::First(r#""source": Voltage"#, 0),
        &["the circuit of `source`, `r`, `c` has no ground", "add a `Ground`"],
    );
}

#[test]
fn over_determined_parallel_voltage_sources_name_both() {
    let text = r#"(
    version: 1,
    components: {
        "battery": VoltageSource(v: "12 V"),
        "charger": VoltageSource(v: "14 V"),
        "gnd": Ground,
    },
    connections: [
        ["battery.p", "charger.p"],
        ["battery.n", "charger.n", "gnd.p"],
    ],
    simulation: (stop: 1),
)
"#;
    let report = expect_error(
        "over_determined",
        text,
        Loc::First(r#""battery": Voltage"#, 0),
        &[
            "structurally singular",
            "over-determined: 2 equations (VoltageSource `battery` (source voltage), VoltageSource `charger` \
             (source voltage)) for only 1 unknown (`battery.p.v`)",
        ],
    );
    // Both components are marked in the snippet.
    assert_eq!(report.matches("over-determined (source voltage)").count(), 2, "{report}");
}

/// Regression: two pressure sources on one node were reported without file, line and column.
/// The report points at the second source's port in `connections` and marks the first.
#[test]
fn two_pressure_sources_on_one_node_point_at_the_node() {
    let text = r#"(
    version: 1,
    components: {
        "supply": PressureSource(p: "100 bar"),
        "chamber": Volume(volume: "1 l"),
        "tank": PressureSource(p: "1 bar"),
    },
    connections: [
        ["supply.port", "chamber.port", "tank.port"],
    ],
    simulation: (stop: 1),
)
"#;
    let report = expect_error(
        "conflicting_constants",
        text,
        Loc::First(r#""tank.port""#, 0),
        &[
            "kirchhoff::conflicting_constants",
            "`supply.port.p` and `tank.port.p` are joined but fixed to different values",
            "`tank.port.p` fixed here",
            "`supply.port.p` fixed here",
        ],
    );
    assert!(report.contains("two sources"), "{report}");
}

#[test]
fn under_determined_node_between_current_sources_names_it() {
    let text = r#"(
    version: 1,
    components: {
        "i1": CurrentSource(i: "1 A"),
        "i2": CurrentSource(i: "2 A"),
        "gnd": Ground,
    },
    connections: [
        ["i1.n", "i2.p"],
        ["i2.n", "i1.p", "gnd.p"],
    ],
    simulation: (stop: 1),
)
"#;
    // Nothing fixes the voltage of the node between the sources; both fix the one loop current.
    expect_error(
        "under_determined",
        text,
        Loc::First(r#""i1": Current"#, 0),
        &[
            "under-determined: no equation determines `i1.n.v`",
            "CurrentSource `i1` (source current), CurrentSource `i2` (source current)",
        ],
    );
}

#[test]
fn capacitor_across_a_voltage_source_is_high_index() {
    let text = r#"(
    version: 1,
    components: {
        "source": VoltageSource(v: "10 V"),
        "c": Capacitor(c: "1 mF"),
        "gnd": Ground,
    },
    connections: [
        ["source.p", "c.p"],
        ["c.n", "source.n", "gnd.p"],
    ],
    simulation: (stop: 1),
)
"#;
    let report = expect_error(
        "high_index",
        text,
        Loc::First(r#""source": Voltage"#, 0),
        &[
            "the model has index > 1",
            "VoltageSource `source` (source voltage), Capacitor `c` (voltage across) constrain the state `c.v` \
             (the state of Capacitor `c`) algebraically",
        ],
    );
    assert!(report.contains("constraint (voltage across)"), "{report}");
}

#[test]
fn inductor_in_series_with_a_current_source_is_high_index() {
    let text = r#"(
    version: 1,
    components: {
        "source": CurrentSource(i: "1 A"),
        "coil": Inductor(l: "10 mH"),
        "gnd": Ground,
    },
    connections: [["source.n", "coil.p"], ["coil.n", "source.p", "gnd.p"]],
    simulation: (stop: 1),
)
"#;
    expect_error(
        "high_index_inductor",
        text,
        Loc::First(r#""source": Current"#, 0),
        &[
            "index > 1",
            "CurrentSource `source` (source current) constrains the state `coil.p.i` (the state of Inductor \
             `coil`) algebraically",
        ],
    );
}

/// A model file that cannot be read is an I/O error (exit 4), like a results file in `compare`.
#[test]
fn missing_model_file() {
    let d = dir("missing_file");
    for command in ["check", "simulate"] {
        let out = run(&[command, "no_such_model.ron"], &d);
        let stderr = assert_failed_with(&out, 4, "missing file");
        assert!(stderr.contains("cannot read model file `no_such_model.ron`"), "{stderr}");
    }
    let out = run(&["compare", "no_such_model.ron", "no_such_model.ron"], &d);
    assert_failed_with(&out, 4, "compare of a missing model file");
}

#[test]
fn bad_parameter_override_suggests_the_closest() {
    let d = dir("bad_override");
    let file = d.join("rc.ron");
    std::fs::write(&file, RC).expect("write model");
    let path = file.display().to_string();
    // A command-line option: exit 2, like every unusable option.
    let out = run(&["simulate", &path, "--set", "r.rr=2 kOhm"], &d);
    let stderr = assert_failed_with(&out, 2, "bad --set");
    assert!(stderr.contains("Resistor `r` has no parameter `rr`"), "{stderr}");
    assert!(stderr.contains("did you mean `r`?"), "{stderr}");
    let out = run(&["simulate", &path, "--set", "r.r=5 mm"], &d);
    let stderr = assert_failed_with(&out, 2, "--set with a wrong unit");
    assert!(stderr.contains("length") && stderr.contains("resistance"), "{stderr}");
}

#[test]
fn signals_of_different_units_summed() {
    // The position error formed against a command given in volts: m − V.
    let text = r#"(
    version: 1,
    components: {
        "cmd": Table(times: [0.1], values: ["10 V"]),
        "pos": PositionSensor,
        "err": Sum(signs: [1, -1]),
        "m": Mass(m: 1),
    },
    connections: [["cmd.y", "err.u1"], ["pos.y", "err.u2"], ["pos.flange", "m.flange"]],
    outputs: { "e": "err.y" },
    simulation: (stop: 1),
)
"#;
    expect_error(
        "unit_mismatch",
        text,
        Loc::First("\"err\"", 0),
        &["Sum `err`", "do not agree", "`u1` is V", "`u2` is m", "must have the same unit"],
    );
}

#[test]
fn an_initial_value_on_a_variable_held_by_a_source_is_a_warning() {
    // The volume's pressure is the source's 3 MPa: its p0 = 2 MPa cannot be met. The run goes on
    // from 3 MPa (and stays there), and both commands say that p0 was not used.
    let text = r#"(
    version: 1,
    components: {
        "src": PressureSource(p: "3 MPa"),
        "vol": Volume(volume: "1 l", p0: "2 MPa"),
        "orifice": LaminarOrifice(g: "1e-10 m^3/(s*Pa)"),
        "tank": PressureSource(p: "0.1 MPa"),
    },
    connections: [["src.port", "vol.port", "orifice.a"], ["orifice.b", "tank.port"]],
    outputs: { "p": "vol.port.p", "q": "orifice.a.q" },
    simulation: (stop: 1, output_step: 0.5),
)
"#;
    let d = dir("unused_start");
    let file = d.join("unused_start.ron");
    std::fs::write(&file, text).expect("write model");
    let path = file.display().to_string();
    let (line, col) = line_col(text, text.find("\"vol\"").expect("vol"));
    for args in [vec!["check", &path], vec!["simulate", &path, "-o", "out.csv"]] {
        let out = run(&args, &d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{}: {stderr}", args[0]);
        let want = format!("warning: {path}:{line}:{col}: Volume `vol`: `vol.port.p` cannot start at 2e6 Pa");
        assert!(stderr.starts_with(&want), "{}: expected `{want}` in:\n{stderr}", args[0]);
        assert!(stderr.contains("`src.port.p` holds it at 3e6 Pa"), "{stderr}");
    }
    // The results: p = 3 MPa throughout; q = 1e-10·(3 − 0.1) MPa = 2.9e-4 m^3/s into the orifice.
    let csv = std::fs::read_to_string(d.join("out.csv")).expect("results");
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().expect("number")).collect()).collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r[1], 3e6);
        assert!((r[2] - 2.9e-4).abs() < 1e-12, "q = {}", r[2]);
    }
    // `-q` prints nothing but errors.
    let out = run(&["simulate", &path, "-q", "-o", "out.csv"], &d);
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    // A default the file does not write (p0 = 1e5 Pa) is not worth a word.
    let quiet = text.replace(r#"Volume(volume: "1 l", p0: "2 MPa")"#, r#"Volume(volume: "1 l")"#);
    assert_ne!(quiet, text);
    std::fs::write(&file, quiet).expect("write model");
    let out = run(&["check", &path], &d);
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_pressure_signal_driving_a_voltage_input() {
    // A pressure sensor wired straight to a voltage source's command: Pa into V. The error is at
    // the sensor and points at the source the other unit comes from.
    let text = r#"(
    version: 1,
    components: {
        "src": PressureSource(p: "3 MPa"),
        "ps": PressureSensor,
        "drive": SignalVoltageSource,
        "r": Resistor(r: "1 kOhm"),
        "gnd": Ground,
    },
    connections: [["src.port", "ps.port"], ["ps.y", "drive.v"], ["drive.p", "r.p"], ["drive.n", "r.n", "gnd.p"]],
    simulation: (stop: 1),
)
"#;
    let report = expect_error(
        "unit_mismatch_at_a_sensor",
        text,
        Loc::First("\"ps\":", 0),
        &[
            "PressureSensor `ps`: `y` is in Pa, but the signal it is connected to is in V",
            "`y` is V from here",
        ],
    );
    assert!(report.contains("\"drive\": SignalVoltageSource"), "the source is not shown:\n{report}");
}

#[test]
fn a_table_with_values_in_two_units() {
    let text = r#"(
    version: 1,
    components: {
        "cmd": Table(times: [0.1], values: ["30 mm"], before: "0 V"),
    },
    outputs: { "y": "cmd.y" },
    simulation: (stop: 1),
)
"#;
    expect_error(
        "table_in_two_units",
        text,
        Loc::First("\"cmd\"", 0),
        &["Table `cmd`: its parameters give `y` two units, m and V"],
    );
}

/// Each simulation setting that cannot be met, written in the model file: exit 1, pointing at
/// the setting's value and naming it. Regressions: `output_step: 1e-300` and `max_step: 1e-300`
/// ran for ever instead.
#[test]
fn simulation_settings_that_cannot_be_met_are_refused_at_their_value() {
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "output_step_tiny",
            "stop: 1, output_step: 1e-300",
            "1e-300",
            &["setting `output_step` (1e-300 s) would write 1.0e300 rows", "it must be at least 1e-8 s"],
        ),
        (
            "max_step_tiny",
            "stop: 1, max_step: 1e-300",
            "1e-300",
            &["setting `max_step` (1e-300 s) would force 1.0e300 steps", "it must be at least 1e-9 s"],
        ),
        (
            "output_step_against_a_long_run",
            r#"stop: 1e7, output_step: "10 ms""#,
            r#""10 ms""#,
            &["setting `output_step` (1e-2 s) would write 1.0e9 rows from 0 s to 10000000 s"],
        ),
        ("stop_at_start", "start: 2, stop: 2", "2)", &["setting `stop` (2 s) must be after `start` (2 s)"]),
        (
            "stop_before_start",
            "stop: 1, start: 3",
            "1, start",
            &["setting `stop` (1 s) must be after `start` (3 s)"],
        ),
        ("stop_inf", "stop: inf", "inf", &["setting `stop` inf is not a finite number"]),
        ("stop_nan", "stop: NaN", "NaN", &["setting `stop` NaN is not a finite number"]),
        ("start_nan", "start: NaN, stop: 1", "NaN", &["setting `start` NaN is not a finite number"]),
        ("rtol_zero", "stop: 1, rtol: 0", "0)", &["setting `rtol` must be > 0, got 0"]),
        ("atol_negative", "stop: 1, atol: -1e-9", "-1e-9", &["setting `atol` must be > 0, got -0.000000001"]),
        ("rtol_nan", "stop: 1, rtol: NaN", "NaN", &["setting `rtol` NaN is not a finite number"]),
        ("max_step_nan", "stop: 1, max_step: NaN", "NaN", &["setting `max_step` NaN is not a finite number"]),
        (
            "output_step_inf",
            "stop: 1, output_step: inf",
            "inf",
            &["setting `output_step` inf is not a finite"],
        ),
    ];
    for (test, settings, at, words) in cases {
        let text = RC.replace("simulation: (stop: 1)", &format!("simulation: ({settings})"));
        expect_error(test, &text, Loc::Last(at, 0), words);
    }
}

/// Writes the RC model to `test/rc.ron` and returns the directory and the path.
fn rc_file(test: &str) -> (PathBuf, String) {
    let d = dir(test);
    let file = d.join("rc.ron");
    std::fs::write(
        &file,
        RC.replace("simulation: (stop: 1)", r#"simulation: (stop: 1, output_step: "10 ms")"#),
    )
    .expect("write model");
    let path = file.display().to_string();
    (d, path)
}

/// Each run setting given on the command line that cannot be met: exit 2 before the run, the
/// option and the setting named, nothing written. Regressions: `--stop nan` exited 0 with one
/// row; a bad `--rtol` exited 1 in `simulate` but 2 in `compare`.
#[test]
fn command_line_settings_that_cannot_be_met_exit_2() {
    let (d, path) = rc_file("cli_settings");
    let cases: &[(&[&str], &[&str])] = &[
        (&["--stop", "nan"], &["--stop NaN: `stop` must be a finite time, got NaN"]),
        (&["--stop", "inf"], &["--stop inf: `stop` must be a finite time, got inf"]),
        (&["--stop", "0"], &["--stop 0: `stop` (0 s) must be after `start` (0 s)"]),
        (&["--stop=-1"], &["--stop -1: `stop` (-1 s) must be after `start` (0 s)"]),
        (&["--stop", "1e7"], &["--stop 10000000: `output_step` (1e-2 s) would write 1.0e9 rows"]),
        (&["--rtol", "0"], &["--rtol 0: `rtol` must be a finite number > 0, got 0"]),
        (&["--rtol", "NaN"], &["--rtol NaN: `rtol` must be a finite number > 0"]),
        (&["--atol=-1e-9"], &["--atol -0.000000001: `atol` must be a finite number > 0"]),
        (&["--atol", "inf"], &["--atol inf: `atol` must be a finite number > 0, got inf"]),
    ];
    let csv = d.join("out.csv");
    for (options, words) in cases {
        let mut args = vec!["simulate", &path, "-o", csv.to_str().expect("utf-8 path")];
        args.extend_from_slice(options);
        let stderr = assert_failed_with(&run(&args, &d), 2, &format!("simulate {options:?}"));
        for w in *words {
            assert!(stderr.contains(w), "simulate {options:?}: `{w}` missing from:\n{stderr}");
        }
        assert!(!csv.exists() && !d.join("out.csv.partial").exists(), "{options:?}: results written");
    }
    // `compare` refuses the same tolerances with the same code, even between two CSV files.
    for (options, word) in [
        (["--rtol", "0"], "--rtol 0: `rtol` must be a finite number > 0"),
        (["--atol", "nan"], "--atol NaN: `atol` must be a finite number > 0"),
    ] {
        let mut args = vec!["compare", &path, &path];
        args.extend_from_slice(&options);
        let stderr = assert_failed_with(&run(&args, &d), 2, &format!("compare {options:?}"));
        assert!(stderr.contains(word), "compare {options:?}: `{word}` missing from:\n{stderr}");
        let mut args = vec!["compare", "a.csv", "b.csv"];
        args.extend_from_slice(&options);
        assert_failed_with(&run(&args, &d), 2, &format!("compare of CSV files {options:?}"));
    }
}

/// An unusable argument is exit 2 in every command, before anything is computed.
#[test]
fn unusable_arguments_exit_2_in_every_command() {
    let (d, path) = rc_file("usage");
    let csv = d.join("out.csv");
    let out = run(&["simulate", &path, "-o", csv.to_str().expect("utf-8 path"), "--plot", "out.bmp"], &d);
    let stderr = assert_failed_with(&out, 2, "--plot out.bmp");
    assert!(stderr.contains(".png or .svg"), "{stderr}");
    assert!(!csv.exists(), "the run was made for a plot that cannot be drawn");
    let out = run(&["compare", &path, &path, "--plot", "out.pdf"], &d);
    assert_failed_with(&out, 2, "compare --plot out.pdf");
    let out = run(&["compare", &path, &path, "--tol", "v=-1"], &d);
    assert_failed_with(&out, 2, "compare --tol v=-1");
    let stderr = assert_failed_with(&run(&["components", "Resistr"], &d), 2, "components Resistr");
    assert!(stderr.contains("did you mean `Resistor`?"), "{stderr}");
    let stderr = assert_failed_with(&run(&["generate", "ladder", "0"], &d), 2, "generate ladder 0");
    assert!(stderr.contains("N must be at least 1"), "{stderr}");
    // clap's own errors (an unknown option, a value that is not a number) are 2 as well.
    assert_failed_with(&run(&["simulate", &path, "--stop", "soon"], &d), 2, "--stop soon");
    assert_failed_with(&run(&["check", &path, "--frobnicate"], &d), 2, "check --frobnicate");
}

/// Files that cannot be written or read: exit 4.
#[test]
fn files_that_cannot_be_written_or_read_exit_4() {
    let (d, path) = rc_file("io");
    let nowhere = d.join("no_such_dir").join("out.csv");
    let nowhere = nowhere.to_str().expect("utf-8 path");
    let stderr =
        assert_failed_with(&run(&["simulate", &path, "-o", nowhere], &d), 4, "-o into a missing dir");
    assert!(stderr.contains("cannot write"), "{stderr}");
    let csv = d.join("out.csv");
    let args = ["simulate", &path, "-o", csv.to_str().expect("utf-8 path"), "--events", nowhere];
    let stderr = assert_failed_with(&run(&args, &d), 4, "--events into a missing dir");
    assert!(stderr.contains("cannot write"), "{stderr}");
    let stderr = assert_failed_with(&run(&["compare", &path, "missing.csv"], &d), 4, "compare missing.csv");
    assert!(stderr.contains("missing.csv"), "{stderr}");
}
