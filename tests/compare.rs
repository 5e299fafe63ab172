//! `compare`: the acausal EHA against its block diagram, a model against an independently written
//! CSV on another time grid, and the `kirchhoff compare` / `simulate --plot` commands themselves.

mod common;

use std::path::Path;
use std::process::Command;

use common::repo_path;
use kirchhoff::analysis::{self, Comparison, Results};
use kirchhoff::solver::Summary;

/// Simulates a model file at the given tolerances.
fn simulate(rel: &str, rtol: f64, atol: f64) -> (Results, Summary) {
    let mut nl = kirchhoff::load(&repo_path(rel)).unwrap_or_else(|d| panic!("{}", d.render()));
    nl.simulation.rtol = rtol;
    nl.simulation.atol = atol;
    let (mem, summary) = kirchhoff::run_netlist(&nl, &kirchhoff::solver::Options::new(nl.simulation.clone()))
        .unwrap_or_else(|e| panic!("{rel}: {e}"));
    (kirchhoff::results(&mem).expect("valid results"), summary)
}

fn compare_models(a: &str, b: &str, rtol: f64, atol: f64) -> (Comparison, Summary, Summary) {
    let ((ra, sa), (rb, sb)) = (simulate(a, rtol, atol), simulate(b, rtol, atol));
    let c = analysis::compare(&ra, &rb, &analysis::Options::default()).expect("comparable");
    (c, sa, sb)
}

fn max_abs(c: &Comparison, name: &str) -> f64 {
    c.signals.iter().find(|s| s.name_a == name).unwrap_or_else(|| panic!("`{name}` not compared")).max_abs
}

const OUTPUTS: [&str; 8] = ["x", "v", "i", "omega", "P1", "P2", "Pac", "U"];

/// Every EHA output is compared, on the full 1 ms grid.
fn assert_all_outputs(c: &Comparison, rows: usize) {
    let names: Vec<&str> = c.signals.iter().map(|s| s.name_a.as_str()).collect();
    assert_eq!(names, OUTPUTS);
    assert!(c.only_a.is_empty() && c.only_b.is_empty());
    assert_eq!(c.t.len(), rows);
}

#[test]
fn eha_blocks_agrees_with_the_acausal_eha_at_rtol_1e9() {
    let (c, sa, sb) = compare_models("models/eha.ron", "models/eha_blocks.ron", 1e-9, 1e-12);
    assert_all_outputs(&c, 2001);
    let (dx, dp1, dp2) = (max_abs(&c, "x"), max_abs(&c, "P1"), max_abs(&c, "P2"));
    eprintln!(
        "eha vs eha_blocks at rtol 1e-9: max |Δx| = {dx:.3e} m, |ΔP1| = {dp1:.3e} Pa, |ΔP2| = {dp2:.3e} Pa"
    );
    // The issue's targets. Both compile to the same 7 states (the block diagram's integrators),
    // so their errors are alike; each alone is ≈ 0.3 Pa from the rtol 1e-12 solution.
    assert!(dx < 1e-9, "max |Δx| = {dx:e} m");
    assert!(dp1 < 0.1, "max |ΔP1| = {dp1:e} Pa");
    // Both runs see exactly one event, the command step.
    assert_eq!((sa.events.len(), sb.events.len()), (1, 1));
    // The same step response, side by side: the paper's ≈ 0.5 s rise time in both.
    let x = c.signals.iter().find(|s| s.name_a == "x").unwrap();
    let (a, b) = x.step.expect("x is detected as a step response");
    assert!((a.rise_time - 0.50).abs() < 0.01, "rise time {}", a.rise_time);
    assert!((a.rise_time - b.rise_time).abs() < 1e-6 && (a.settling_time - b.settling_time).abs() < 1e-6);
}

#[test]
fn eha_blocks_is_the_same_system_as_the_acausal_eha() {
    // At rtol 1e-12 the two take the same steps; what is left is rounding.
    let (c, sa, sb) = compare_models("models/eha.ron", "models/eha_blocks.ron", 1e-12, 1e-14);
    assert_all_outputs(&c, 2001);
    let (dx, dp1) = (max_abs(&c, "x"), max_abs(&c, "P1"));
    eprintln!(
        "eha vs eha_blocks at rtol 1e-12: max |Δx| = {dx:.3e} m, |ΔP1| = {dp1:.3e} Pa, steps {} and {}",
        sa.stats.steps, sb.stats.steps
    );
    assert!(dx < 1e-12, "max |Δx| = {dx:e} m");
    assert!(dp1 < 1e-3, "max |ΔP1| = {dp1:e} Pa");
}

#[test]
fn eha_duty_blocks_agrees_with_the_acausal_duty_cycle() {
    let (c, sa, sb) = compare_models("models/eha_duty.ron", "models/eha_duty_blocks.ron", 1e-9, 1e-12);
    assert_all_outputs(&c, 2501);
    let (dx, dp1) = (max_abs(&c, "x"), max_abs(&c, "P1"));
    eprintln!("eha_duty vs eha_duty_blocks at rtol 1e-9: max |Δx| = {dx:.3e} m, |ΔP1| = {dp1:.3e} Pa");
    assert!(dx < 1e-9, "max |Δx| = {dx:e} m");
    // Each model is ≈ 9 Pa from the rtol 1e-12 solution by 2.5 s: P1 + P2 is a nearly neutral
    // mode, so the steps' local errors in it add up, and the two runs, whose steps part after
    // 0.2 s, stay within a few pascals of each other (the 0.1 Pa agreement needs rtol 1e-11, see
    // below; `solver_error_tells_…` shows the difference is within both runs' own error).
    assert!(dp1 < 5.0, "max |ΔP1| = {dp1:e} Pa");
    // The same events in the same order at the same times: CheckValve `cvK` open/close is the
    // Max block `maxK` selecting u1/u2, `limit` is `U`, `fex` is `Fex`.
    let rename = |c: &str, e: &str| -> (String, String) {
        let c = match c {
            "cv1" => "max1",
            "cv2" => "max2",
            "limit" => "U",
            "fex" => "Fex",
            other => other,
        };
        let e = match e {
            "open" => "select u1",
            "close" => "select u2",
            other => other,
        };
        (c.to_string(), e.to_string())
    };
    assert_eq!(sa.events.len(), sb.events.len());
    assert!(sa.events.len() > 200, "{} events", sa.events.len());
    let mut worst: f64 = 0.0;
    for (ea, eb) in sa.events.iter().zip(&sb.events) {
        assert_eq!(
            rename(&ea.component, &ea.event),
            (eb.component.clone(), eb.event.clone()),
            "at t = {}",
            ea.t
        );
        worst = worst.max((ea.t - eb.t).abs());
    }
    eprintln!("{} events, largest difference of event times {worst:.2e} s", sa.events.len());
    assert!(worst < 1e-6, "event times differ by up to {worst:e} s");
}

/// RC charge of models/rc.ron: v = 10·(1 − e^(−t/τ)), τ = 1 s; the current through the resistor,
/// i = (10 − v)/R = 10 mA·e^(−t/τ).
fn rc_exact(t: f64) -> (f64, f64) {
    (10.0 * (1.0 - (-t).exp()), 0.01 * (-t).exp())
}

/// A CSV written from the closed form on a 1.7 ms grid over 0…4.5 s, the time column in the
/// middle and called `time [s]`, units in brackets, an extra column the model does not have.
fn write_rc_csv(path: &Path) {
    let mut text = String::from("i [A],time [s],v [V]\n");
    for k in 0..=(4.5f64 / 1.7e-3) as usize {
        let t = k as f64 * 1.7e-3;
        let (v, i) = rc_exact(t);
        text.push_str(&format!("{i:.15e},{t:.6},{v:.15e}\n"));
    }
    std::fs::write(path, text).unwrap();
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("kirchhoff-compare-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn model_against_a_csv_on_another_grid_with_units_and_columns_in_another_order() {
    let dir = scratch("csv");
    let csv = dir.join("rc_exact.csv");
    write_rc_csv(&csv);
    let b = Results::read_csv(&csv).unwrap();
    assert_eq!(b.names(), vec!["i", "v"]);
    assert_eq!(b.get("v").unwrap().unit, "V");
    let (a, _) = simulate("models/rc.ron", 1e-8, 1e-10);
    let c = analysis::compare(&a, &b, &analysis::Options::default()).unwrap();
    // A's 10 ms grid within B's 0…4.4999 s range: t = 0, 0.01, …, 4.49.
    assert_eq!(c.t.len(), 450);
    assert_eq!(c.t.last().copied(), Some(4.49));
    assert_eq!((c.only_a.len(), c.only_b.clone()), (0, vec!["i".to_string()]));
    let v = &c.signals[0];
    assert_eq!((v.name_a.as_str(), v.unit.as_str()), ("v", "V"));
    // B interpolated linearly between its 1.7 ms samples: error ≤ h²/8·max|v''| = 3.6e-6 V, plus
    // the solver's own error (≈ 1e-7 V at rtol 1e-8).
    assert!(v.max_abs < 4e-6, "max |Δv| = {:e}", v.max_abs);
    // The interpolation itself is checked: B's values at A's times are the closed form within
    // the same bound.
    let interp_err = c.t.iter().zip(&v.b).map(|(&t, &b)| (b - rc_exact(t).0).abs()).fold(0.0, f64::max);
    assert!(interp_err <= (1.7e-3f64).powi(2) / 8.0 * 10.0 + 1e-12, "{interp_err:e}");
    // Step metrics of both: the charge is detected as a step; with the final value taken at
    // 4.49 s, 10 % and 90 % of the way are reached at −ln(1 − p·(1 − e^(−4.49))).
    let (ma, mb) = v.step.expect("the RC charge is a step response");
    let reach = |p: f64| -(1.0 - p * (1.0 - (-4.49f64).exp())).ln();
    let rise = reach(0.9) - reach(0.1);
    assert!((ma.rise_time - rise).abs() < 1e-4 && (mb.rise_time - rise).abs() < 1e-4, "{ma:?} {mb:?}");
    // The same through the command line, with a tolerance that holds and one that does not.
    let bin = env!("CARGO_BIN_EXE_kirchhoff");
    let ok = Command::new(bin)
        .args([
            "compare",
            repo_path("models/rc.ron").to_str().unwrap(),
            csv.to_str().unwrap(),
            "--tol",
            "v=1e-5",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(ok.status.success(), "{stdout}{}", String::from_utf8_lossy(&ok.stderr));
    assert!(
        stdout.contains("450 common times") && stdout.contains("only in B (not compared): i"),
        "{stdout}"
    );
    let tight = Command::new(bin)
        .args([
            "compare",
            repo_path("models/rc.ron").to_str().unwrap(),
            csv.to_str().unwrap(),
            "--tol",
            "v=1 uV",
        ])
        .output()
        .unwrap();
    assert_eq!(tight.status.code(), Some(5), "{}", String::from_utf8_lossy(&tight.stderr));
    assert!(String::from_utf8_lossy(&tight.stderr).contains("`v` differs by up to"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn map_and_unknown_signals_on_the_command_line() {
    let dir = scratch("map");
    let csv = dir.join("renamed.csv");
    let mut text = String::from("time,capacitor [V]\n");
    for k in 0..=500 {
        let t = k as f64 * 0.01;
        text.push_str(&format!("{t},{:.15e}\n", rc_exact(t).0));
    }
    std::fs::write(&csv, text).unwrap();
    let bin = env!("CARGO_BIN_EXE_kirchhoff");
    let model = repo_path("models/rc.ron");
    let run = |extra: &[&str]| {
        let mut args = vec!["compare", model.to_str().unwrap(), csv.to_str().unwrap()];
        args.extend_from_slice(extra);
        Command::new(bin).args(&args).output().unwrap()
    };
    let mapped = run(&["--map", "v=capacitor", "--tol", "v=1e-6"]);
    let out = String::from_utf8_lossy(&mapped.stdout);
    assert!(mapped.status.success(), "{out}{}", String::from_utf8_lossy(&mapped.stderr));
    assert!(out.contains("v=capacitor"), "{out}");
    let bad = run(&["--map", "v=nothing"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("B has no signal `nothing`"));
    let bad_tol = run(&["--tol", "w=1"]);
    assert_eq!(bad_tol.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compare_and_simulate_write_png_and_svg_plots() {
    let dir = scratch("plots");
    let bin = env!("CARGO_BIN_EXE_kirchhoff");
    let png = dir.join("cmp.png");
    let svg = dir.join("cmp.svg");
    for out in [&png, &svg] {
        let r = Command::new(bin)
            .current_dir(&dir)
            .args(["compare", repo_path("models/msd.ron").to_str().unwrap()])
            .arg(repo_path("models/msd.ron"))
            .args(["--rtol", "1e-7", "--plot", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "a PNG of {} bytes", bytes.len());
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("t [s]") && text.contains("A − B"));

    let out = dir.join("rc.png");
    let r = Command::new(bin)
        .current_dir(&dir)
        .args(["simulate", repo_path("models/rc.ron").to_str().unwrap(), "--plot", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(&std::fs::read(&out).unwrap()[..4], b"\x89PNG");
    assert!(dir.join("rc.csv").exists());
    let bad = Command::new(bin)
        .current_dir(&dir)
        .args(["simulate", repo_path("models/rc.ron").to_str().unwrap(), "--plot", "rc.pdf"])
        .output()
        .unwrap();
    // An unusable argument (exit 2), refused before the run.
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains(".png or .svg"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn eha_duty_blocks_agrees_to_a_tenth_of_a_pascal_at_rtol_1e11() {
    let (c, sa, sb) = compare_models("models/eha_duty.ron", "models/eha_duty_blocks.ron", 1e-11, 1e-12);
    assert_all_outputs(&c, 2501);
    let (dx, dp1) = (max_abs(&c, "x"), max_abs(&c, "P1"));
    eprintln!("eha_duty vs eha_duty_blocks at rtol 1e-11: max |Δx| = {dx:.3e} m, |ΔP1| = {dp1:.3e} Pa");
    assert!(dx < 1e-10, "max |Δx| = {dx:e} m");
    assert!(dp1 < 0.1, "max |ΔP1| = {dp1:e} Pa");
    // The same number of events in both formulations (which events, and when, is proved against the
    // hand-written model in `tests/eha_hand.rs`).
    assert_eq!(sa.events.len(), sb.events.len());
}

/// `kirchhoff compare A B --solver-error` at rtol 1e-9: the table row of `signal` in the solver-error
/// section, as (max |A−B|, own error A, own error B, verdict).
fn solver_error_row(a: &str, b: &str, signal: &str) -> (f64, f64, f64, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["compare", a, b, "--rtol", "1e-9", "--atol", "1e-12", "--solver-error"])
        .output()
        .expect("run kirchhoff");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(out.status.code(), Some(0), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let section =
        text.split("solver error:").nth(1).unwrap_or_else(|| panic!("no solver-error table:\n{text}"));
    let line = section
        .lines()
        .find(|l| l.split_whitespace().next() == Some(signal))
        .unwrap_or_else(|| panic!("no row `{signal}`:\n{section}"));
    let f: Vec<&str> = line.split_whitespace().collect();
    let num = |k: usize| f[k].parse::<f64>().unwrap_or_else(|_| panic!("`{}` in `{line}`", f[k]));
    (num(1), num(2), num(3), f[4..].join(" "))
}

#[test]
fn solver_error_tells_the_solver_s_error_from_a_modelling_difference() {
    // The duty cycle at rtol 1e-9: the two models differ by ≈ 2.6 Pa in P1, but each run is
    // ≈ 9 Pa from its own run at rtol 1e-11, so the difference is the solver's, not the models'.
    let (a, b) = (repo_path("models/eha_duty.ron"), repo_path("models/eha_duty_blocks.ron"));
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let (d, ea, eb, verdict) = solver_error_row(a, b, "P1");
    eprintln!("P1: |A−B| = {d:.3e} Pa, own errors {ea:.3e} and {eb:.3e} Pa: {verdict}");
    assert!(d > 0.1 && d < ea + eb, "|A−B| = {d}, own errors {ea} and {eb}");
    assert!(ea > 1.0 && eb > 1.0, "own errors {ea} and {eb} Pa");
    assert_eq!(verdict, "within the solver's error");
    // The block diagram with its internal leakage 1 % too large (1.01e-13 instead of 1e-13
    // m^3/(s·Pa)): a real modelling difference, and it is told apart on P1 and x.
    let text = std::fs::read_to_string(b).expect("model");
    let from = r#""Qil":      Sum(signs: ["1e-13 m^3/(s*Pa)", "-1e-13 m^3/(s*Pa)"])"#;
    assert!(text.contains(from), "eha_duty_blocks.ron's Qil line changed");
    let wrong =
        text.replace(from, r#""Qil":      Sum(signs: ["1.01e-13 m^3/(s*Pa)", "-1.01e-13 m^3/(s*Pa)"])"#);
    let bad = scratch("solver_error").join("leak_1_percent.ron");
    std::fs::write(&bad, wrong).expect("write model");
    for signal in ["P1", "x"] {
        let (d, ea, eb, verdict) = solver_error_row(a, bad.to_str().unwrap(), signal);
        eprintln!("1 % leakage, {signal}: |A−B| = {d:.3e}, own errors {ea:.3e} and {eb:.3e}: {verdict}");
        assert!(d > 10.0 * (ea + eb), "{signal}: |A−B| = {d}, own errors {ea} and {eb}");
        assert_eq!(verdict, "LARGER than the solver's error");
    }
}

#[test]
fn check_lists_the_outputs_with_their_inferred_units() {
    let model = repo_path("models/eha_blocks.ron");
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff")).arg("check").arg(&model).output().expect("run");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    let want = "  outputs: x [m], v [m/s], i [A], omega [rad/s], P1 [Pa], P2 [Pa], Pac [Pa], U [V]";
    assert!(text.lines().any(|l| l == want), "no `{want}` in:\n{text}");
}

/// `kirchhoff compare A B extra…`.
fn kirchhoff_compare(a: &Path, b: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .arg("compare")
        .args([a, b])
        .args(extra)
        .output()
        .expect("run kirchhoff")
}

/// Simulates `model` with `kirchhoff simulate -o` into `dir` and returns its results CSV (no units
/// in the header: SI, 13 significant digits) as (header names, rows).
fn own_results(model: &str, dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv = dir.join("own.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["simulate", repo_path(model).to_str().unwrap(), "-o", csv.to_str().unwrap()])
        .output()
        .expect("run kirchhoff");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).expect("results");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names = lines.next().expect("header").split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect()).collect();
    (names, rows)
}

/// Writes `rows` under `header`, each column multiplied by its factor (SI → the header's units),
/// in Rust's shortest round-trip form.
fn write_rescaled(path: &Path, header: &[&str], factors: &[f64], rows: &[Vec<f64>]) {
    let mut text = header.join(",") + "\n";
    for r in rows {
        let fields: Vec<String> = r.iter().zip(factors).map(|(v, f)| format!("{}", v * f)).collect();
        text += &(fields.join(",") + "\n");
    }
    std::fs::write(path, text).expect("write CSV");
}

/// The main table's row of `signal` in `compare`'s output: (unit, max |A−B|, max rel).
fn table_row(stdout: &str, signal: &str) -> (String, f64, f64) {
    let line = stdout
        .lines()
        .skip_while(|l| !l.starts_with("signal"))
        .find(|l| l.split_whitespace().next() == Some(signal))
        .unwrap_or_else(|| panic!("no row `{signal}` in:\n{stdout}"));
    let f: Vec<&str> = line.split_whitespace().collect();
    let num = |k: usize| f[k].parse::<f64>().unwrap_or_else(|_| panic!("`{}` in `{line}`", f[k]));
    (f[1].to_string(), num(2), num(4))
}

#[test]
fn rc_against_its_own_results_in_ms_and_mv_agrees_after_conversion() {
    // Issue 12 §5: this file compared as 39.8 V apart with a 4 s rise time, its units unapplied.
    let dir = scratch("rc_ms");
    let (names, rows) = own_results("models/rc.ron", &dir);
    assert_eq!(names, ["t", "v"]);
    let csv = dir.join("rc_ms.csv");
    write_rescaled(&csv, &["time [ms]", "v [mV]"], &[1e3, 1e3], &rows);
    // The solver's tolerance on v: rtol 1e-8 of the 10 V it charges to, plus atol 1e-10 V
    // (models/rc.ron's settings).
    let out = kirchhoff_compare(&repo_path("models/rc.ron"), &csv, &["--tol", "v=1.0001e-7 V"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    // Times in ms are times: 0 … 5000 ms is the model's 0 … 5 s, all 501 rows in common.
    assert!(stdout.contains("501 common times from 0 s to 5 s"), "{stdout}");
    assert!(stdout.contains("B: time [ms] → s (×0.001)\nB: v [mV] → V (×0.001)\n"), "{stdout}");
    // The same run, so what is left is the CSV's 13 significant digits (≤ 5e-13 of a value)
    // and the conversions' rounding.
    let (unit, d, rel) = table_row(&stdout, "v");
    assert_eq!(unit, "V");
    assert!(d < 1e-11 && rel < 1e-12, "max |Δv| = {d:e} V, relative {rel:e}");
    // The same step response on both sides: the rise time of v = 10·(1 − e^(−t)) measured to the
    // last sample (t = 5 s), −ln(1 − 0.9·(1 − e^(−5))) + ln(1 − 0.1·(1 − e^(−5))) = 2.1391 s.
    let reach = |p: f64| -(1.0 - p * (1.0 - (-5f64).exp())).ln();
    let rise = format!("{:.5}", reach(0.9) - reach(0.1));
    assert_eq!(rise, "2.13910");
    assert!(stdout.contains(&format!("{rise} | {rise}")), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The EHA's own results as Amesim exports them by default: x in mm, ω in rpm, pressures in bar
/// (absolute, as Kirchhoff's: gauge or absolute is not a unit), one unit in parentheses.
const AMESIM_HEADER: [&str; 9] =
    ["time [s]", "x [mm]", "v [m/s]", "i [A]", "omega [rpm]", "P1 [bar]", "P2 [bar]", "Pac (bar)", "U [V]"];
/// SI → those units: 1 m = 1000 mm, 1 rad/s = 60/(2π) rpm, 1 Pa = 1e-5 bar.
const AMESIM_FACTORS: [f64; 9] = [1.0, 1e3, 1.0, 1.0, 60.0 / std::f64::consts::TAU, 1e-5, 1e-5, 1e-5, 1.0];

fn write_eha_as_amesim(dir: &Path, header: &[&str]) -> std::path::PathBuf {
    let (names, rows) = own_results("models/eha.ron", dir);
    assert_eq!(names, ["t", "x", "v", "i", "omega", "P1", "P2", "Pac", "U"]);
    let csv = dir.join("eha_amesim.csv");
    write_rescaled(&csv, header, &AMESIM_FACTORS, &rows);
    csv
}

#[test]
fn eha_against_its_own_results_in_mm_bar_and_rpm_as_amesim_exports_them() {
    let dir = scratch("eha_amesim");
    let csv = write_eha_as_amesim(&dir, &AMESIM_HEADER);
    // Tolerances at the model's own rtol 1e-6 of each signal's size: 10 mm stroke, ≈ 300 rad/s,
    // 2.5 MPa.
    let out = kirchhoff_compare(
        &repo_path("models/eha.ron"),
        &csv,
        &["--tol", "x=1e-8", "--tol", "omega=3e-4", "--tol", "P1=2.5 Pa", "--tol", "Pac=2.5 Pa"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    for line in [
        "B: x [mm] → m (×0.001)",
        "B: omega [rpm] → rad/s (×0.10472)",
        "B: P1 [bar] → Pa (×100000)",
        "B: Pac (bar) → Pa (×100000)",
        "B: in SI already: time [s], v [m/s], i [A], U [V]",
    ] {
        assert!(stdout.lines().any(|l| l == line), "no `{line}` in:\n{stdout}");
    }
    // The same run on both sides: every signal agrees to the CSV's 13 digits, in SI units.
    for (signal, unit) in [("x", "m"), ("omega", "rad/s"), ("P1", "Pa"), ("P2", "Pa"), ("Pac", "Pa")] {
        let (u, d, rel) = table_row(&stdout, signal);
        assert_eq!(u, unit, "{signal}");
        assert!(rel < 1e-12, "{signal}: max |Δ| = {d:e} {u}, relative {rel:e}");
    }
    // Step metrics for x alone: the velocity, current, speed and pressures go up and come back,
    // and their "overshoot" (275 005 % for v) was no step response.
    let steps = stdout.split("step responses").nth(1).expect("a step table");
    let rows: Vec<&str> = steps.lines().skip(2).filter_map(|l| l.split_whitespace().next()).collect();
    assert_eq!(rows, ["x"], "{steps}");
    // With --step they are given, and marked as describing no step.
    let all = kirchhoff_compare(&repo_path("models/eha.ron"), &csv, &["--step"]);
    let stdout = String::from_utf8_lossy(&all.stdout);
    assert!(stdout.lines().any(|l| l.starts_with("v* ")), "{stdout}");
    assert!(stdout.contains("* v, i, omega, P1, P2, Pac, U: no step response in A or B"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_column_whose_unit_contradicts_the_signal_is_an_error_naming_file_column_and_units() {
    let dir = scratch("contradicting");
    let mut header = AMESIM_HEADER;
    header[5] = "P1 [mm]";
    let bad = write_eha_as_amesim(&dir, &header);
    let model = repo_path("models/eha.ron");
    let out = kirchhoff_compare(&model, &bad, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let want = format!(
        "error: units do not agree: `P1` of A ({}) is a pressure [Pa], but column `P1 [mm]` of B ({}) is a \
         length [m]",
        model.display(),
        bad.display()
    );
    assert!(stderr.starts_with(&want), "{stderr}");
    assert!(out.stdout.is_empty(), "no comparison is printed");
    // Between two files: each column with its own unit.
    let good = dir.join("good.csv");
    std::fs::copy(&bad, &good).unwrap();
    let text = std::fs::read_to_string(&good).unwrap().replacen("P1 [mm]", "P1 [bar]", 1);
    std::fs::write(&good, text).unwrap();
    let out = kirchhoff_compare(&good, &bad, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("column `P1 [bar]` of A ({}) is a pressure [Pa]", good.display())));
    assert!(stderr.contains(&format!("column `P1 [mm]` of B ({}) is a length [m]", bad.display())));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unknown_bracketed_unit_is_an_error() {
    let dir = scratch("unknown_unit");
    let mut header = AMESIM_HEADER;
    header[5] = "P1 [psi]";
    let bad = write_eha_as_amesim(&dir, &header);
    let out = kirchhoff_compare(&repo_path("models/eha.ron"), &bad, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(
        stderr.trim_end(),
        format!("error: {}: column `P1 [psi]`: unknown unit `psi` in `psi`", bad.display())
    );
    // A temperature with an offset is refused the same way, not converted by a factor alone.
    let text = std::fs::read_to_string(&bad).unwrap().replacen("P1 [psi]", "P1 (degC)", 1);
    std::fs::write(&bad, text).unwrap();
    let out = kirchhoff_compare(&repo_path("models/eha.ron"), &bad, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("column `P1 (degC)`") && stderr.contains("offset from kelvin"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
