//! FMUs checked from outside: FMPy (the Modelica Association's reference Python FMI tool, from
//! the setup's `.venv`) validates and simulates `kirchhoff export-fmu`'s archives, and its
//! results are set against `kirchhoff simulate` of the same model file.
//!
//! The FMU runtime is the test build's `target/release/deps/libkirchhoff_fmi.so` (see `runtime`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::python::python;
use common::repo_path;

/// The FMU runtime `libkirchhoff_fmi.so`, once per test binary. `cargo test --workspace` builds
/// it (a `cdylib` and `rlib`, in `deps/` as a dependency of kirchhoff-fmi's own tests);
/// `cargo build --workspace --tests` is then a no-op, and builds it with the same features when
/// only this test runs.
fn runtime() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let st = Command::new(env!("CARGO"))
            .args(["build", "--release", "--workspace", "--tests"])
            .current_dir(repo_path(""))
            .status()
            .expect("run cargo");
        assert!(st.success(), "building the FMU runtime failed");
        let p = Path::new(env!("CARGO_BIN_EXE_kirchhoff")).with_file_name("deps").join("libkirchhoff_fmi.so");
        assert!(p.is_file(), "{} was not built", p.display());
        p
    })
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kirchhoff-fmu-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Exports `models/MODEL.ron` into `dir` and returns the FMU's path.
fn export(model: &str, dir: &Path, kind: &str) -> PathBuf {
    let fmu = dir.join(format!("{model}.fmu"));
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["export-fmu", &format!("models/{model}.ron"), "-o"])
        .arg(&fmu)
        .args(["--kind", kind, "--runtime"])
        .arg(runtime())
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "export-fmu failed: {}", String::from_utf8_lossy(&out.stderr));
    fmu
}

/// A CSV as a header and rows of numbers.
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

/// What `tests/python/fmpy_run.py` reports.
struct FmpyRun {
    problems: usize,
    events: usize,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn fmpy(fmu: &Path, kind: &str, extra: &[&str]) -> FmpyRun {
    let out_csv = fmu.with_extension(format!("{kind}.csv"));
    let out = Command::new(python())
        .arg(repo_path("tests/python/fmpy_run.py"))
        .arg(fmu)
        .arg(kind)
        .arg(&out_csv)
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "FMPy failed: {}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (header, rows) = read_csv(&out_csv);
    FmpyRun {
        problems: report["problems"].as_array().unwrap().len(),
        events: report["events"].as_u64().unwrap() as usize,
        header,
        rows,
    }
}

/// `kirchhoff simulate models/MODEL.ron`: the results and the number of events.
fn simulate(model: &str, dir: &Path) -> (Vec<String>, Vec<Vec<f64>>, usize) {
    simulate_with(model, dir, &[])
}

/// The same with `--set` assignments.
fn simulate_with(model: &str, dir: &Path, set: &[&str]) -> (Vec<String>, Vec<Vec<f64>>, usize) {
    let csv = dir.join(format!("{model}.sim.csv"));
    let events = dir.join(format!("{model}.events.csv"));
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["simulate", &format!("models/{model}.ron"), "-q", "-o"])
        .arg(&csv)
        .arg("--events")
        .arg(&events)
        .args(set.iter().flat_map(|a| ["--set", a]))
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "simulate failed: {}", String::from_utf8_lossy(&out.stderr));
    let (h, rows) = read_csv(&csv);
    let n = std::fs::read_to_string(&events).unwrap().lines().count() - 1;
    (h, rows, n)
}

/// The largest difference of column `name` between two runs at the times both have.
fn max_diff(a: (&[String], &[Vec<f64>]), b: (&[String], &[Vec<f64>]), name: &str) -> (f64, usize) {
    let (ia, ib) = (a.0.iter().position(|n| n == name).unwrap(), b.0.iter().position(|n| n == name).unwrap());
    let (mut worst, mut n) = (0.0f64, 0);
    for rb in b.1 {
        let k = a.1.partition_point(|r| r[0] < rb[0] - 1e-9);
        if let Some(ra) = a.1.get(k).filter(|r| (r[0] - rb[0]).abs() < 1e-9) {
            worst = worst.max((ra[ia] - rb[ib]).abs());
            n += 1;
        }
    }
    (worst, n)
}

/// The EHA as a Co-Simulation FMU with 1 ms communication steps, run by FMPy, agrees with
/// `kirchhoff simulate models/eha.ron` to the solution's own error: the bound is
/// x within 1e-7 m (the run's rtol is 1e-6 on a 10 mm stroke). Without inputs the FMU takes
/// simulate's steps and interpolates as simulate does, so here they agree to the CSV's 13
/// digits (x to 1e-14 m). FMPy validates the archive without a problem.
#[test]
fn eha_co_simulation_agrees_with_simulate() {
    let dir = scratch("eha-cs");
    let fmu = export("eha", &dir, "both");
    let run = fmpy(&fmu, "CS", &["--step", "1e-3"]);
    assert_eq!(run.problems, 0, "fmpy.validation.validate_fmu found problems");
    let (h, rows, _) = simulate("eha", &dir);
    let (dx, n) = max_diff((&h, &rows), (&run.header, &run.rows), "x");
    assert_eq!(n, 2001, "every 1 ms row of 0–2 s compared");
    assert!(dx < 1e-14, "max |Δx| = {dx:e} m");
    // The final value: 10 mm commanded, reached to within the proportional loop's offset.
    let x_end = run.rows.last().unwrap()[run.header.iter().position(|n| n == "x").unwrap()];
    assert!((x_end - 0.01).abs() < 1e-5, "x(2 s) = {x_end}");
}

/// The duty cycle as Co-Simulation: FMPy's run logs every event `simulate` logs (the check
/// valves' openings and closings located inside the steps, the tables' breakpoints: the same
/// count as simulate's event log), and x agrees to the solution's own error (rtol 1e-7 here).
#[test]
fn duty_cycle_co_simulation_sees_every_valve_event() {
    let dir = scratch("duty-cs");
    let fmu = export("eha_duty", &dir, "cs");
    let run = fmpy(&fmu, "CS", &["--step", "1e-3"]);
    assert_eq!(run.problems, 0);
    let (h, rows, events) = simulate("eha_duty", &dir);
    assert_eq!(run.events, events, "events logged by the FMU under FMPy vs simulate's event log");
    let (dx, _) = max_diff((&h, &rows), (&run.header, &run.rows), "x");
    assert!(dx < 1e-7, "max |Δx| = {dx:e} m");
}

/// Model Exchange under FMPy's CVode at rtol 1e-10: another integrator on the same equations.
/// The agreement reached with `simulate` (IDA at rtol 1e-6) is stated in docs/fmu.md; the bound
/// here is the same x within 1e-7 m, and FMPy sees the EHA's command step as a time event.
#[test]
fn eha_model_exchange_under_cvode() {
    let dir = scratch("eha-me");
    let fmu = export("eha", &dir, "me");
    let run = fmpy(&fmu, "ME", &["--rtol", "1e-10", "--step", "1e-3"]);
    assert_eq!(run.problems, 0);
    let (h, rows, _) = simulate("eha", &dir);
    let (dx, n) = max_diff((&h, &rows), (&run.header, &run.rows), "x");
    assert!(n > 1900, "{n} rows at common times");
    assert!(dx < 1e-7, "max |Δx| = {dx:e} m");
    assert!(run.events >= 1, "the command step at 0.1 s is an event");
}

/// The duty cycle as Model Exchange: FMPy's CVode must see every valve event through the event
/// indicators. At rtol 1e-10 its steps are short enough that no check-valve opening closes again
/// within one of them (CVode compares the indicators' signs at its step ends; `simulate` also
/// scans inside each step): all of simulate's events, and x within the same 1e-7 m.
#[test]
fn duty_cycle_model_exchange_sees_every_valve_event() {
    let dir = scratch("duty-me");
    let fmu = export("eha_duty", &dir, "me");
    let run = fmpy(&fmu, "ME", &["--rtol", "1e-10", "--step", "1e-3"]);
    assert_eq!(run.problems, 0);
    let (h, rows, events) = simulate("eha_duty", &dir);
    assert_eq!(run.events, events, "events logged by the FMU under FMPy's CVode vs simulate's");
    let (dx, _) = max_diff((&h, &rows), (&run.header, &run.rows), "x");
    assert!(dx < 1e-7, "max |Δx| = {dx:e} m");
}

/// The FMU needs nothing installed but the C library: `ldd` of its binary lists no SUNDIALS,
/// KLU or other shared library beyond libc, libm, libgcc_s and the loader; and the binary stays
/// under the 10 MB.
#[test]
fn the_binary_is_self_contained_and_small() {
    let rt = runtime();
    let out = Command::new("ldd").arg(rt).output().expect("run ldd");
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let lib = line.split_whitespace().next().unwrap();
        let allowed = ["linux-vdso", "libc.so", "libm.so", "libgcc_s.so", "ld-linux", "/lib64/ld-linux"];
        assert!(allowed.iter().any(|a| lib.contains(a)), "the FMU binary needs {lib}:\n{text}");
    }
    let bytes = std::fs::metadata(rt).unwrap().len();
    assert!(bytes < 10_000_000, "{bytes} bytes");
}

/// A model with an input, a parameter changed from outside: the EHA plant exported, its bulk
/// modulus listed as a tunable parameter with its start value from the file (6.5e8 Pa) and unit,
/// its input `U` [V] — read back from the archive's modelDescription.xml by FMPy.
#[test]
fn the_plants_interface_in_the_model_description() {
    let dir = scratch("plant-md");
    let fmu = export("eha_plant", &dir, "cs");
    let script = "import sys\nfrom fmpy import read_model_description\nmd = read_model_description(sys.argv[1])\n\
                  for v in md.modelVariables:\n    print(v.name, v.causality, v.variability, v.start, v.unit)\n";
    let out = common::python::run_python(script, &[fmu.to_str().unwrap()]);
    assert!(out.lines().any(|l| l == "cylinder.bulk_modulus parameter fixed 650000000.0 Pa"), "{out}");
    assert!(out.lines().any(|l| l == "U input continuous 0.0 V"), "{out}");
    for o in ["x", "v", "i", "omega", "P1", "P2", "Pac"] {
        assert!(out.lines().any(|l| l.starts_with(&format!("{o} output continuous"))), "{o}: {out}");
    }
}

/// A parameter and an input set from outside before initialisation: the plant under a held
/// U = 10 V with a bulk modulus of 8e8 Pa, as FMPy's start values, is the plant simulated by
/// `kirchhoff simulate --set U.start=10 --set cylinder.bulk_modulus=8e8` (the same equations,
/// no events: the piston moves 9.7 mm in 2 s, short of its 40 mm stop — within the solution's
/// error).
#[test]
fn parameters_and_inputs_set_from_outside() {
    let dir = scratch("plant-set");
    let fmu = export("eha_plant", &dir, "cs");
    let run = fmpy(&fmu, "CS", &["--step", "1e-3", "--set", "U=10", "--set", "cylinder.bulk_modulus=8e8"]);
    assert_eq!(run.problems, 0);
    let (h, rows, events) = simulate_with("eha_plant", &dir, &["U.start=10", "cylinder.bulk_modulus=8e8"]);
    assert_eq!(run.events, events);
    let (dx, n) = max_diff((&h, &rows), (&run.header, &run.rows), "x");
    assert_eq!(n, 2001);
    assert!(dx < 1e-7, "max |Δx| = {dx:e} m");
    // The run is not the file's: with the defaults (U = 0 V) the plant stays at rest.
    let x_end = run.rows.last().unwrap()[run.header.iter().position(|n| n == "x").unwrap()];
    assert!(x_end.abs() > 1e-3, "x(2 s) = {x_end}");
}

/// The paper's integration experiment: the plant as a Co-Simulation FMU, the controller
/// U = sat(Kp·(x_cmd − x), ±270 V), Kp = 7400 V/m, in Python at a 1 ms sample-and-hold
/// (examples/fmu_closed_loop.py), set against `models/eha.ron` by `kirchhoff compare`. The
/// held command lags the continuous one by half a sample on average, so the two loops differ by
/// about the displacement in half a millisecond: under 30 µm at the stroke's speeds (v stays
/// below 40 mm/s; 0.5 ms × 40 mm/s = 20 µm, with margin). Both settle to the same final value
/// (the held and the continuous loop have the same equilibrium): within 1 µm.
#[test]
fn the_papers_closed_loop_through_the_fmu() {
    let dir = scratch("closed-loop");
    let fmu = export("eha_plant", &dir, "cs");
    let csv = dir.join("closed_loop.csv");
    let out = Command::new(python())
        .arg(repo_path("examples/fmu_closed_loop.py"))
        .arg(&fmu)
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (h, rows, _) = simulate("eha", &dir);
    let (hc, rc) = read_csv(&csv);
    let (dx, n) = max_diff((&h, &rows), (&hc, &rc), "x");
    assert!(n >= 2000, "{n}");
    assert!(dx < 3e-5, "max |Δx| = {dx:e} m");
    let end = |h: &[String], r: &[Vec<f64>]| r.last().unwrap()[h.iter().position(|n| n == "x").unwrap()];
    assert!((end(&h, &rows) - end(&hc, &rc)).abs() < 1e-6);
    // kirchhoff compare reads the script's CSV as it reads any results file.
    let cmp = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["compare", "models/eha.ron"])
        .arg(&csv)
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(cmp.status.success(), "{}", String::from_utf8_lossy(&cmp.stderr));
}
