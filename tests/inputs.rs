//! A model's interface from its file: `inputs` (signals set from outside, each an `Input`
//! component) and `parameters` (tunable from outside), checked against closed forms, through the
//! library and the command line.

mod common;

use std::process::Command;

use common::{column, max_rel_error, repo_path};
use kirchhoff::compiler::System;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// An RC circuit (R = 1 kΩ, C = 1 mF, RC = 1 s) charged from 0 V through a signal-driven
/// voltage source whose command is the input `U`.
const RC: &str = r#"(
    version: 1,
    components: {
        "drive": SignalVoltageSource,
        "r": Resistor(r: "1 kOhm"),
        "c": Capacitor(c: "1 mF", v0: "0 V"),
        "gnd": Ground,
    },
    connections: [["drive.p", "r.p"], ["r.n", "c.p"], ["c.n", "drive.n", "gnd.p"]],
    inputs: { "U": (port: "drive.v", start: "10 V") },
    outputs: { "v": "c.v", "u": "U.y" },
    simulation: (stop: 5, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
)"#;

fn netlist(text: &str) -> kirchhoff::netlist::Netlist {
    kirchhoff::netlist::parse("rc_input.ron", text, kirchhoff::library::REGISTRY)
        .unwrap_or_else(|d| panic!("{}", d.render()))
}

/// `set_input` changes the compiled model without recompiling. The RC law is
/// `v + RC·v̇ = U`; IDA's one unknown is `v` and its one row the input's `y − U = 0`, with
/// `y = v + RC·v̇` substituted: the residual is `v + RC·v̇ − U` exactly.
#[test]
fn set_input_changes_the_residual_as_the_rc_law_says() {
    let mut dae = kirchhoff::compiler::compile(&netlist(RC)).unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(dae.dimension(), 1, "{:?}", dae.names);
    let u = dae.components().iter().position(|c| c.name == "U").expect("the input's component");
    let mut r = [0.0];
    // U = 10 V: v = 3 V, v̇ = 7 V/s is on the law (3 + 1·7 − 10 = 0).
    dae.residual(0.0, &[3.0], &[7.0], &mut r);
    assert!(r[0].abs() < 1e-12, "{}", r[0]);
    assert!(dae.set_input(u, 4.0));
    // U = 4 V: 3 + 7 − 4 = 6; and v̇ = 1 V/s is on the law now.
    dae.residual(0.0, &[3.0], &[7.0], &mut r);
    assert!((r[0] - 6.0).abs() < 1e-12, "{}", r[0]);
    dae.residual(0.0, &[3.0], &[1.0], &mut r);
    assert!(r[0].abs() < 1e-12, "{}", r[0]);
    // Only an input takes a value.
    let resistor = dae.components().iter().position(|c| c.name == "r").unwrap();
    assert!(!dae.set_input(resistor, 1.0));
    assert!(!dae.set_input(dae.components().len(), 1.0));
}

/// The input holds its start value, so that the model runs with `simulate`:
/// v(t) = U·(1 − e^(−t/RC)), U = 10 V from the file and 5 V with `--set U.start=5`.
#[test]
fn an_input_holds_its_start_value_and_the_rc_charges_to_it() {
    for (set, u) in [(None, 10.0), (Some("U.start=5"), 5.0)] {
        let mut nl = netlist(RC);
        if let Some(s) = set {
            nl.set_parameter(s).unwrap_or_else(|d| panic!("{}", d.render()));
        }
        let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
        let (mem, _) = kirchhoff::run_netlist(&nl, &opts).unwrap_or_else(|e| panic!("{e}"));
        let err = max_rel_error(&mem.t, &column(&mem, "v"), |t| u * (1.0 - (-t).exp()));
        assert!(err < 1e-6, "U = {u} V: relative error {err:e}");
        assert!(column(&mem, "u").iter().all(|&x| x == u), "the input's signal is its value");
    }
}

/// The EHA plant without its controller, its motor voltage held at 0 V from a state at rest
/// (both chambers and the accumulator at 2.5 MPa, no load): nothing drives it, so it stays at
/// rest, x(t) = 0, v = i = ω = 0, P1 = P2 = Pac = 2.5 MPa.
#[test]
fn eha_plant_with_no_voltage_stays_at_rest() {
    let path = repo_path("models/eha_plant.ron");
    let text = std::fs::read_to_string(&path).expect("models/eha_plant.ron");
    let (mem, _) = kirchhoff::run("models/eha_plant.ron", &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(mem.t.last().copied(), Some(2.0));
    for name in ["x", "v", "i", "omega"] {
        let worst = column(&mem, name).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(worst < 1e-12, "{name}: {worst:e}");
    }
    for name in ["P1", "P2", "Pac"] {
        let worst = column(&mem, name).iter().fold(0.0f64, |m, p| m.max((p - 2.5e6).abs()));
        assert!(worst < 1e-6, "{name}: {worst:e} Pa from 2.5 MPa");
    }
    let nl = netlist(&text);
    let inputs: Vec<(&str, &str)> = nl.inputs.iter().map(|i| (i.name.as_str(), i.port.as_str())).collect();
    assert_eq!(inputs, [("U", "drive.v")]);
    let outputs: Vec<&str> = nl.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(outputs, ["x", "v", "i", "omega", "P1", "P2", "Pac"]);
    let params: Vec<(&str, f64, &str)> =
        nl.parameters.iter().map(|p| (p.path.as_str(), p.value, p.unit.as_str())).collect();
    assert_eq!(
        params,
        [
            ("cylinder.bulk_modulus", 6.5e8, "Pa"),
            ("pump.k_internal", 1e-13, "m^3/(s*Pa)"),
            ("pump.k_external", 1e-13, "m^3/(s*Pa)"),
            ("cylinder.k_leak", 1e-13, "m^3/(s*Pa)"),
            ("load.m", 20.0, "kg"),
        ]
    );
}

/// `check` lists the inputs and the parameters; `simulate --set U.start=…` runs the RC to the
/// new value: v(5 s) = 5·(1 − e^(−5)) V.
#[test]
fn the_command_line_lists_and_sets_the_inputs() {
    let dir = std::env::temp_dir().join(format!("kirchhoff_inputs_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("rc_input.ron");
    std::fs::write(&file, RC.replace("    simulation:", "    parameters: [\"r.r\"],\n    simulation:"))
        .unwrap();
    let out = Command::new(BIN).arg("check").arg(&file).output().expect("run kirchhoff");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("  inputs:\n    U                [V] drives drive.v, start 10 V\n"), "{stdout}");
    assert!(stdout.contains("  parameters:\n    r.r                      1000 Ohm\n"), "{stdout}");
    let csv = dir.join("out.csv");
    let out = Command::new(BIN)
        .arg("simulate")
        .arg(&file)
        .args(["--set", "U.start=5 V", "-o"])
        .arg(&csv)
        .output()
        .expect("run kirchhoff");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: Vec<f64> = text.lines().last().unwrap().split(',').map(|x| x.trim().parse().unwrap()).collect();
    let want = 5.0 * (1.0 - (-5.0f64).exp());
    assert_eq!(last[0], 5.0);
    assert!((last[1] - want).abs() < 1e-6 * 5.0, "v(5 s) = {}, expected {want}", last[1]);
    let _ = std::fs::remove_dir_all(&dir);
}
