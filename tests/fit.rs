//! `kirchhoff fit` run as a user runs it: the real binary on the real model files.
//!
//! The expected values come from outside the fit: data written here from the RC circuit's closed
//! form v(t) = V·(1 − e^(−t/RC)); data simulated with known parameter values (`simulate --set`),
//! which the fit must recover starting from the model file's values; a parameter that the fitted
//! signals do not depend on at all (a load force multiplied by a zero force).

mod common;

use std::path::Path;

use common::{kirchhoff, ok, repo_path, s, scratch};

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn param(r: &serde_json::Value, path: &str) -> f64 {
    r["parameters"][path].as_f64().unwrap_or_else(|| panic!("no `{path}` in {}", r["parameters"]))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// R of the RC circuit from data written from the closed form (R = 1.5 kΩ, C = 1 mF, 10 V, at
/// irregular times with a unit in the header), starting from the file's 1 kΩ; also C, which with
/// R only enters as the product RC: the two are reported as not identifiable.
#[test]
fn rc_resistance_from_the_closed_form() {
    let dir = scratch("fit", "rc");
    let data = dir.join("rc.csv");
    let (r, c) = (1500.0, 1e-3);
    let mut text = String::from("time [ms],v [mV]\n");
    let mut t: f64 = 0.0;
    while t <= 5.0 {
        text.push_str(&format!("{},{}\n", t * 1e3, 1e4 * (1.0 - (-t / (r * c)).exp())));
        t += 0.0137 + 0.01 * (t * 7.0).sin().abs();
    }
    std::fs::write(&data, text).unwrap();
    let rep = dir.join("fit.json");
    let fitted = dir.join("fitted.ron");
    ok(&[
        "fit",
        "models/rc.ron",
        "--data",
        s(&data),
        "--free",
        "r.r=100..1e4 Ohm",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "--report",
        s(&rep),
        "-o",
        s(&fitted),
    ]);
    let j = report(&rep);
    let got = param(&j, "r.r");
    assert!(rel(got, r) < 1e-6, "R = {got}, expected {r}");
    assert_eq!(j["converged"], true);
    assert_eq!(j["identifiable"], true);
    // The fitted file: the value written in the file's unit, the comments of the original kept.
    let out = std::fs::read_to_string(&fitted).unwrap();
    let original = std::fs::read_to_string(repo_path("models/rc.ron")).unwrap();
    for line in original.lines().filter(|l| l.trim_start().starts_with("//")) {
        assert!(out.contains(line), "comment `{line}` lost");
    }
    assert!(out.contains("kOhm"), "{out}");
    let nl = kirchhoff::load(&fitted).unwrap();
    assert!(rel(nl.parameter_si("r.r").unwrap(), got) < 1e-11);

    // The same data under another tool's column name, matched with --map.
    let renamed = dir.join("renamed.csv");
    let text = std::fs::read_to_string(&data).unwrap().replacen("v [mV]", "Vc [mV]", 1);
    std::fs::write(&renamed, text).unwrap();
    let rep_map = dir.join("map.json");
    ok(&[
        "fit",
        "models/rc.ron",
        "--data",
        s(&renamed),
        "--free",
        "r.r=100..1e4 Ohm",
        "--map",
        "v=Vc",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "-q",
        "--report",
        s(&rep_map),
    ]);
    assert!(rel(param(&report(&rep_map), "r.r"), r) < 1e-6);

    // R and C: only RC is determined.
    let rep2 = dir.join("fit2.json");
    let out = ok(&[
        "fit",
        "models/rc.ron",
        "--data",
        s(&data),
        "--free",
        "r.r",
        "--free",
        "c.c",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "--report",
        s(&rep2),
    ]);
    let j = report(&rep2);
    assert_eq!(j["identifiable"], false, "{j}");
    let warn = String::from_utf8_lossy(&out.stderr);
    assert!(warn.contains("not identifiable"), "{warn}");
    // Along the flat direction R rises as C falls: their estimates are correlated −1.
    let rho = j["correlation"][0][1].as_f64().unwrap();
    assert!(rho < -0.999, "correlation {rho}");
    // What is determined is the product: RC = 1.5 s.
    let rc = param(&j, "r.r") * param(&j, "c.c");
    assert!(rel(rc, r * c) < 1e-6, "RC = {rc}");
}

/// `model` simulated with the bulk modulus 8e8 Pa and Kp 6500 V/m at rtol 1e-10, then fitted
/// for both from the file's values (6.5e8 Pa, 7400 V/m) on x and P1 at the same tolerance (the
/// recovery cannot be better than the runs' own error): the report.
fn fit_known_values(name: &str, model: &str) -> serde_json::Value {
    let dir = scratch("fit", name);
    let data = dir.join("data.csv");
    let tol = ["--rtol", "1e-10", "--atol", "1e-12"];
    let mut sim = vec!["simulate", model, "--set", "cylinder.bulk_modulus=8e8", "--set", "kp.k=6500", "-q"];
    sim.extend(tol);
    sim.extend(["-o", s(&data)]);
    ok(&sim);
    let rep = dir.join("fit.json");
    let mut fit = vec!["fit", model, "--data", s(&data), "--free", "cylinder.bulk_modulus", "--free", "kp.k"];
    fit.extend(["--signals", "x,P1"]);
    fit.extend(tol);
    fit.extend(["--report", s(&rep)]);
    ok(&fit);
    report(&rep)
}

/// The issue's case: the EHA's bulk modulus and gain both recovered to 1e-6.
#[test]
fn eha_bulk_modulus_and_gain_recovered() {
    let j = fit_known_values("eha", "models/eha.ron");
    let (b, k) = (param(&j, "cylinder.bulk_modulus"), param(&j, "kp.k"));
    assert!(rel(b, 8e8) < 1e-6, "bulk modulus {b}");
    assert!(rel(k, 6500.0) < 1e-6, "Kp {k}");
    assert!(j["cost_final"].as_f64().unwrap() < 1e-6 * j["cost_initial"].as_f64().unwrap());
}

/// The duty cycle, whose runs open and close the check valves hundreds of times: the fit goes
/// through the valve events and recovers the same two values.
#[test]
fn duty_cycle_fit_through_valve_events() {
    let j = fit_known_values("duty", "models/eha_duty.ron");
    let (b, k) = (param(&j, "cylinder.bulk_modulus"), param(&j, "kp.k"));
    assert!(rel(b, 8e8) < 1e-6, "bulk modulus {b}");
    assert!(rel(k, 6500.0) < 1e-6, "Kp {k}");
}

/// A parameter the fitted signals do not depend on (the external force's gain, with a zero
/// force) is reported as such.
#[test]
fn a_parameter_without_effect_is_reported() {
    let dir = scratch("fit", "flat");
    let data = dir.join("data.csv");
    ok(&["simulate", "models/eha.ron", "--set", "kp.k=6500", "--stop", "0.3", "-q", "-o", s(&data)]);
    let rep = dir.join("fit.json");
    let out = ok(&[
        "fit",
        "models/eha.ron",
        "--data",
        s(&data),
        "--free",
        "kp.k",
        "--free",
        "fex_sign.k",
        "--signals",
        "x",
        "--stop",
        "0.3",
        "--report",
        s(&rep),
    ]);
    let j = report(&rep);
    assert_eq!(j["identifiable"], false);
    let why = j["unidentifiable"].to_string();
    assert!(why.contains("fex_sign.k") && why.contains("do not depend"), "{why}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("fex_sign.k"));
}

/// Bad arguments and data get a clear error and a non-zero exit, before any run.
#[test]
fn bad_input_is_refused() {
    let dir = scratch("fit", "bad");
    let data = dir.join("data.csv");
    std::fs::write(&data, "t,x [m]\n0,0\n1,0.01\n").unwrap();
    let late = dir.join("late.csv");
    std::fs::write(&late, "t,x [m]\n0,0\n3,0.01\n").unwrap();
    let nocol = dir.join("nocol.csv");
    std::fs::write(&nocol, "t,y\n0,0\n1,1\n").unwrap();
    let cases: Vec<(Vec<&str>, u8, &str)> = vec![
        (vec!["--free", "cylinder.nope"], 2, "no parameter `nope`"),
        (vec!["--free", "nobody.k"], 2, "no component `nobody`"),
        (vec!["--free", "kp.k=9000..8000"], 2, "not below"),
        (vec!["--free", "kp.k=8000..9000"], 2, "outside the bounds"),
        (vec!["--free", "kp.k=7400..9000"], 2, "on a bound"),
        (vec!["--free", "kp.k", "--to", "NaN"], 2, "empty time window"),
        (vec!["--free", "cylinder.bulk_modulus=1..2 m"], 2, "not a unit of"),
        (vec!["--free", "kp.k", "--free", "kp.k"], 2, "twice"),
        (vec!["--free", "kp.k", "--signals", "zz"], 2, "not an output"),
        (vec!["--free", "kp.k", "--weight", "x=-1"], 2, "positive"),
        (vec!["--free", "kp.k", "--from", "1.5", "--to", "1.2"], 2, "empty time window"),
        (vec!["--free", "kp.k", "--map", "nope=x"], 2, "not an output"),
        (vec!["--free", "kp.k", "--map", "x"], 2, "expected OUTPUT=COLUMN"),
        (vec!["--free", "kp.k", "--map", "x=nope"], 1, "no column `nope`"),
    ];
    for (extra, code, msg) in cases {
        let mut args = vec!["fit", "models/eha.ron", "--data", s(&data)];
        args.extend(extra.iter());
        let out = kirchhoff(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code as i32), "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: expected `{msg}` in {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let out = kirchhoff(&["fit", "models/eha.ron", "--data", s(&late), "--free", "kp.k"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside the model's run"));
    let out = kirchhoff(&["fit", "models/eha.ron", "--data", s(&nocol), "--free", "kp.k"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no column"));
    // A data file that cannot be read is an I/O error (4), one that is not a table a data
    // error (1), as `compare`'s results files.
    let out = kirchhoff(&["fit", "models/eha.ron", "--data", "/nonexistent.csv", "--free", "kp.k"]);
    assert_eq!(out.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nonexistent.csv"));
    let garbled = dir.join("garbled.csv");
    std::fs::write(&garbled, "t,x [furlongs]\n0,0\n").unwrap();
    let out = kirchhoff(&["fit", "models/eha.ron", "--data", s(&garbled), "--free", "kp.k"]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("furlongs"));
}

/// Parameters whose units are twenty orders apart (a bulk modulus in Pa, a leakage in
/// m³/(s·Pa)) are judged on their relative effect: all three are identifiable, and the two that
/// were changed come back (to 1e-4 at the model's own rtol 1e-6; the leakage stays at the
/// file's 1e-13 to 1 %).
#[test]
fn identifiability_does_not_depend_on_units() {
    let dir = scratch("fit", "units");
    let data = dir.join("data.csv");
    ok(&[
        "simulate",
        "models/eha.ron",
        "--set",
        "cylinder.bulk_modulus=8e8",
        "--set",
        "kp.k=6500",
        "-q",
        "-o",
        s(&data),
    ]);
    let rep = dir.join("fit.json");
    ok(&[
        "fit",
        "models/eha.ron",
        "--data",
        s(&data),
        "--free",
        "cylinder.bulk_modulus",
        "--free",
        "cylinder.k_leak",
        "--free",
        "kp.k",
        "--signals",
        "x,P1",
        "-q",
        "--report",
        s(&rep),
    ]);
    let j = report(&rep);
    assert_eq!(j["identifiable"], true, "{}", j["unidentifiable"]);
    assert!(rel(param(&j, "cylinder.bulk_modulus"), 8e8) < 1e-4);
    assert!(rel(param(&j, "kp.k"), 6500.0) < 1e-4);
    assert!(rel(param(&j, "cylinder.k_leak"), 1e-13) < 1e-2);
}
