//! `simulate -o NAME.mat` through the real binary, read back by `scipy.io.loadmat` in the
//! environment `scripts/setup` makes: the RC charge against its closed form, the variables'
//! MATLAB names with the original names and units beside them, the events, an interrupted run's
//! partial file, and a sink that fails when the run ends (where a MAT file is written).

mod common;

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::python::run_python;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// Prints a MAT file's variables as JSON: each with its shape and its numbers (`data`, column
/// major) or, for a cell array, its strings (`cells`); the header text under `__header__`.
const READ_MAT: &str = r#"
import json, sys
import scipy.io
d = scipy.io.loadmat(sys.argv[1])
out = {"__header__": d["__header__"].decode()}
for k, v in d.items():
    if k.startswith("__"):
        continue
    if v.dtype == object:
        out[k] = {"shape": list(v.shape), "cells": ["".join(c.ravel()) for c in v.ravel(order="F")]}
    else:
        out[k] = {"shape": list(v.shape), "data": v.ravel(order="F").tolist()}
print(json.dumps(out))
"#;

/// One variable as scipy read it.
#[derive(Debug)]
struct Var {
    shape: Vec<usize>,
    data: Vec<f64>,
    cells: Vec<String>,
}

/// A MAT file read by scipy: its header text and variables by name.
fn load_mat(path: &Path) -> (String, BTreeMap<String, Var>) {
    let json = run_python(READ_MAT, &[path.to_str().expect("UTF-8 path")]);
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON from python");
    let mut vars = BTreeMap::new();
    for (k, x) in v.as_object().expect("an object") {
        if k == "__header__" {
            continue;
        }
        let list = |key: &str| x.get(key).and_then(|a| a.as_array()).cloned().unwrap_or_default();
        vars.insert(
            k.clone(),
            Var {
                shape: list("shape").iter().map(|n| n.as_u64().unwrap() as usize).collect(),
                data: list("data").iter().map(|n| n.as_f64().unwrap()).collect(),
                cells: list("cells").iter().map(|s| s.as_str().unwrap().to_string()).collect(),
            },
        );
    }
    (v["__header__"].as_str().unwrap().to_string(), vars)
}

fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mat_output").join(test);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn kirchhoff(args: &[&str], cwd: &Path) -> Output {
    let out = Command::new(BIN).args(args).current_dir(cwd).output().expect("run kirchhoff");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{args:?}: exit code {:?}, stderr:\n{stderr}", out.status.code());
    out
}

fn strings(s: &[&str]) -> Vec<String> {
    s.iter().map(|s| s.to_string()).collect()
}

/// models/rc.ron: v = 10·(1 − e^(−t/τ)) V with τ = R·C = 1 kΩ · 1 mF = 1 s, every 10 ms from 0 to
/// 5 s (501 rows); the file's rtol 1e-8 keeps the error far below 1e-6 V. The MAT file holds the
/// same numbers as the CSV of the same run (which prints 13 significant digits).
#[test]
fn rc_charge_as_mat_matches_the_closed_form() {
    let d = dir("rc");
    let model = common::repo_path("models/rc.ron");
    kirchhoff(&["simulate", model.to_str().unwrap(), "-o", "rc.mat", "-q"], &d);
    kirchhoff(&["simulate", model.to_str().unwrap(), "-o", "rc.csv", "-q"], &d);
    let (header, m) = load_mat(&d.join("rc.mat"));
    assert!(header.starts_with("MATLAB 5.0 MAT-file, Created by: Kirchhoff"), "{header}");
    let want: Vec<&str> = vec![
        "event_component",
        "event_direction",
        "event_t",
        "event_text",
        "names",
        "t",
        "units",
        "v",
        "vars",
    ];
    assert_eq!(m.keys().collect::<Vec<_>>(), want);
    assert_eq!(m["t"].shape, [501, 1]);
    assert_eq!(m["v"].shape, [501, 1]);
    for (k, (&t, &v)) in m["t"].data.iter().zip(&m["v"].data).enumerate() {
        assert!((t - 0.01 * k as f64).abs() < 1e-12, "row {k}: t = {t}");
        let exact = 10.0 * (1.0 - (-t).exp());
        assert!((v - exact).abs() < 1e-6, "t = {t}: v = {v} V, exact {exact} V");
    }
    assert_eq!(
        (&m["names"].cells, &m["units"].cells, &m["vars"].cells),
        (&strings(&["v"]), &strings(&["V"]), &strings(&["v"]))
    );
    assert_eq!(m["names"].shape, [1, 1]);
    assert_eq!(m["event_t"].shape, [0, 1], "the RC model has no event");

    let csv = std::fs::read_to_string(d.join("rc.csv")).unwrap();
    for (line, &v) in csv.lines().skip(1).zip(&m["v"].data) {
        let c: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert!((c - v).abs() <= 1e-12 * v.abs().max(1e-300), "CSV {c}, MAT {v}");
    }
}

/// Output names that are not MATLAB identifiers get valid, distinct variable names, and `names`
/// and `units` keep the originals in the file's order. The circuit is the check valve of
/// `tests/cli_paths.rs`: 10 µl/s into 1 l at β = 1 GPa from 1 bar opens a valve that cracks at
/// 0.5 bar above a 2 bar tank at t = (2e5 + 5e4 − 1e5) Pa · 1e-3 m³ / (1e9 Pa · 1e-5 m³/s) = 15 ms,
/// rising, and it never closes.
#[test]
fn names_units_and_events_round_trip() {
    let d = dir("names");
    let text = r#"(version: 1,
        components: {
            "src": FlowSource(q: 1e-5),
            "vol": Volume(volume: 1e-3, bulk_modulus: 1e9, p0: 1e5),
            "cv": CheckValve(k: 1e-9, crack: 5e4),
            "tank": PressureSource(p: 2e5),
        },
        connections: [["src.port", "vol.port", "cv.a"], ["cv.b", "tank.port"]],
        outputs: { "vol.p": "vol.port.p", "2p": "vol.port.p", "t": "vol.port.p", "end": "cv.a.q",
                   "Δp": "vol.port.p", "vol_p": "vol.port.p" },
        simulation: (stop: 0.05, output_step: "1 ms", rtol: 1e-10, atol: 1e-12),
    )"#;
    std::fs::write(d.join("m.ron"), text).unwrap();
    kirchhoff(&["simulate", "m.ron", "-o", "m.mat", "-q"], &d);
    let (_, m) = load_mat(&d.join("m.mat"));
    let names = strings(&["vol.p", "2p", "t", "end", "Δp", "vol_p"]);
    let vars = strings(&["vol_p", "x2p", "t_2", "xEnd", "x_p", "vol_p_2"]);
    assert_eq!(m["names"].cells, names);
    assert_eq!(m["units"].cells, strings(&["Pa", "Pa", "Pa", "m^3/s", "Pa", "Pa"]));
    assert_eq!(m["vars"].cells, vars);
    assert_eq!(m["vars"].shape, [6, 1]);
    // Before the valve opens the volume fills at dp/dt = β·q/V = 1e7 Pa/s from 1e5 Pa.
    let p = &m["vol_p"].data;
    for v in &vars {
        assert_eq!(m[v.as_str()].data.len(), m["t"].data.len(), "{v}");
    }
    for (&t, &p) in m["t"].data.iter().zip(p).take_while(|(&t, _)| t < 0.015) {
        assert!((p - (1e5 + 1e7 * t)).abs() < 1e-3, "t = {t}: p = {p} Pa");
    }
    assert_eq!(m["x2p"].data, *p);
    assert_eq!(m["event_t"].shape, [1, 1]);
    assert!((m["event_t"].data[0] - 0.015).abs() < 1e-9, "opens at {:?}", m["event_t"].data);
    assert_eq!(m["event_component"].cells, strings(&["cv"]));
    assert_eq!(m["event_text"].cells, strings(&["open"]));
    assert_eq!(m["event_direction"].data, [1.0]);
}

/// SIGTERM ends a long run (a lightly damped oscillator, one row per second over 10^6 s) cleanly:
/// the `.partial` MAT file is complete and valid, one row per second from 0 up to the time the
/// message names, and x never beyond its initial amplitude 0.1 m (damping only takes energy out).
#[test]
fn an_interrupted_run_leaves_a_valid_mat_file() {
    let d = dir("sigterm");
    let text = r#"(version: 1,
        components: {
            "wall": Fixed, "spring": Spring(k: "100 N/m", s0: "0.1 m"), "damper": Damper(d: "1e-6 N*s/m"),
            "mass": Mass(m: "1 kg", x0: "0.1 m"),
        },
        connections: [["wall.flange", "spring.a", "damper.a"], ["spring.b", "damper.b", "mass.flange"]],
        outputs: { "x": "mass.x" },
        simulation: (stop: 1e6, output_step: 1, rtol: 1e-10, atol: 1e-12))"#;
    std::fs::write(d.join("m.ron"), text).unwrap();
    let mut child = Command::new(BIN)
        .args(["simulate", "m.ron", "-o", "m.mat"])
        .current_dir(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run kirchhoff");
    std::thread::sleep(Duration::from_millis(1000));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "the run did not end after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(!d.join("m.mat").exists(), "no complete results file for an interrupted run");
    let (_, m) = load_mat(&d.join("m.mat.partial"));
    let (t, x) = (&m["t"].data, &m["x"].data);
    assert!(t.len() > 1, "rows kept: {}", t.len());
    for (k, (&t, &x)) in t.iter().zip(x).enumerate() {
        assert_eq!(t, k as f64);
        assert!(x.abs() <= 0.1 * (1.0 + 1e-6), "t = {t}: x = {x}");
    }
    let last = t.last().unwrap();
    assert!(stderr.contains(&format!("results up to t = {last:.9} s")), "{stderr}");
}

/// A sink that takes every row and fails when the run ends, as a MAT file on a full disk would.
struct FailsAtFinish(usize);

impl kirchhoff::solver::Sink for FailsAtFinish {
    fn header(&mut self, _names: &[String], _units: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _t: f64, _values: &[f64]) -> std::io::Result<()> {
        self.0 += 1;
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Err(std::io::Error::other("disk full"))
    }
}

/// The solver used to drop the error of a sink's `finish` and report success: a MAT file that
/// could not be written would have been a successful run without results. models/rc.ron writes
/// its 501 rows (0 to 5 s every 10 ms), then the run fails with the sink's error.
#[test]
fn regression_a_sink_failing_at_finish_fails_the_run() {
    let path = common::repo_path("models/rc.ron");
    let nl = kirchhoff::parse("rc.ron", &std::fs::read_to_string(&path).unwrap()).expect("parses");
    let dae = kirchhoff::compiler::compile(&nl).expect("compiles");
    let mut sink = FailsAtFinish(0);
    let r =
        kirchhoff::solver::simulate(dae, &kirchhoff::solver::Options::new(nl.simulation.clone()), &mut sink);
    let f = r.expect_err("the sink's finish failed");
    assert!(
        matches!(&f.error, kirchhoff::solver::SolveError::Io(e) if e.to_string() == "disk full"),
        "{}",
        f.error
    );
    assert_eq!(sink.0, 501);
    assert_eq!(f.summary.rows, 501);
}
