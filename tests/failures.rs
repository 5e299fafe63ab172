//! The solver-failure contract, through the real binary (issue 12 §2 and §4): every run ends. A
//! value leaving a block's domain, an overflow, a solver that stops advancing, a limit of a
//! component's physics: exit 3, a message naming the component and the time, and the `.partial`
//! file keeping every row up to the failure — rows that end within one output step of it, every
//! value finite. SIGINT/SIGTERM end a run cleanly with exit 130; a killed run keeps what was
//! flushed (at least once a second). Each failure time is derived from the model's closed form.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

/// A run that has not ended after this long is a hang.
const BUDGET: Duration = Duration::from_secs(60);

fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("failures").join(test);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

struct Ran {
    code: Option<i32>,
    stderr: String,
    /// Rows of the `.partial` file (time first).
    rows: Vec<Vec<f64>>,
}

/// Simulates `text` (as `name`.ron) with a wall-clock budget; reads the `.partial` file.
fn simulate(test: &str, text: &str) -> Ran {
    let d = dir(test);
    std::fs::write(d.join("m.ron"), text).unwrap();
    let _ = std::fs::remove_file(d.join("m.csv.partial"));
    let mut child = Command::new(BIN)
        .args(["simulate", "m.ron", "-o", "m.csv"])
        .current_dir(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run kirchhoff");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > BUDGET {
            let _ = child.kill();
            panic!("{test}: still running after {BUDGET:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert!(!stderr.contains("panicked"), "{test}: panicked:\n{stderr}");
    let rows = read_rows(&d.join("m.csv.partial"));
    Ran { code: status.code(), stderr, rows }
}

fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',').map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("bad field in `{l}`"))).collect()
        })
        .collect()
}

/// The time in `… at t = 1.000000000 s …`.
fn failure_time(stderr: &str) -> f64 {
    let k = stderr.find("at t = ").unwrap_or_else(|| panic!("no failure time in:\n{stderr}")) + 7;
    stderr[k..].split_whitespace().next().unwrap().parse().unwrap()
}

/// Exit 3 with every needle in the message; the partial file's rows finite, ending within one
/// output step `h` before the failure time, which must be `expected` within `tol`.
fn assert_failed_at(test: &str, r: &Ran, needles: &[&str], expected: Option<(f64, f64)>, h: f64) {
    assert_eq!(r.code, Some(3), "{test}: exit code, stderr:\n{}", r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "{test}: `{n}` missing from:\n{}", r.stderr);
    }
    let tf = failure_time(&r.stderr);
    if let Some((t, tol)) = expected {
        assert!((tf - t).abs() <= tol, "{test}: failed at {tf} s, expected {t} s");
    }
    assert!(!r.rows.is_empty(), "{test}: no rows kept");
    for row in &r.rows {
        assert!(row.iter().all(|v| v.is_finite()), "{test}: a value is not finite: {row:?}");
    }
    let last = r.rows.last().unwrap()[0];
    assert!(last <= tf && tf - last <= h * (1.0 + 1e-9), "{test}: last row at {last} s, failure at {tf} s");
}

#[test]
fn regression_a_denominator_reaching_zero_ends_the_run_naming_the_division() {
    // 1/r with r = 1 − t (a ramp from 1 to −1 over 2 s): the denominator is 0 at t = 1 s.
    // Before, this ran for ever and kept nothing.
    let r = simulate(
        "division",
        r#"(version: 1,
            components: { "one": Constant(k: 1), "r": LinearTable(times: [0, 2], values: [1, -1]),
                          "d": Division, "int": Integrator },
            connections: [["one.y", "d.u1"], ["r.y", "d.u2"], ["d.y", "int.u"]],
            outputs: { "q": "d.y", "i": "int.y" },
            simulation: (stop: 2, output_step: 0.01))"#,
    );
    assert_failed_at("division", &r, &["Division `d`", "denominator"], Some((1.0, 1e-6)), 0.01);
}

#[test]
fn regression_a_fractional_power_of_a_negative_base_ends_the_run_naming_the_power() {
    // √(1 − t): the base leaves the block's domain at t = 1 s.
    let r = simulate(
        "power",
        r#"(version: 1,
            components: { "r": LinearTable(times: [0, 2], values: [1, -1]), "p": Power(exponent: 0.5),
                          "int": Integrator },
            connections: [["r.y", "p.u"], ["p.y", "int.u"]],
            outputs: { "y": "p.y", "i": "int.y" },
            simulation: (stop: 2, output_step: 0.01))"#,
    );
    assert_failed_at("power", &r, &["Power `p`", "base"], Some((1.0, 1e-6)), 0.01);
}

#[test]
fn regression_an_exponential_blow_up_is_an_overflow_error() {
    // dy/dt = 1000·y, y(0) = 1: y = e^(1000 t) passes the overflow bound 1e150 at
    // t = ln(1e150)/1000 = 0.34539 s (and f64's range near 0.71 s, where the run used to hang).
    let r = simulate(
        "blow_up",
        r#"(version: 1,
            components: { "int": Integrator(k: 1000, y0: 1) },
            connections: [["int.y", "int.u"]],
            outputs: { "y": "int.y" },
            simulation: (stop: 2, output_step: 0.01))"#,
    );
    let t = 150.0 * 10f64.ln() / 1000.0;
    assert_failed_at("blow_up", &r, &["`int.", "range of numbers"], Some((t, 1e-3)), 0.01);
}

#[test]
fn regression_an_unstable_transfer_function_ends_the_run() {
    // s⁴ − 2s³ + 3s² − 4s + 5 has roots with positive real parts: the response grows without
    // bound (it used to run for ever).
    let r = simulate(
        "unstable_tf",
        r#"(version: 1,
            components: { "s": Step(time: 0.1, after: 1), "tf": TransferFunction(num: [1], den: [1, -2, 3, -4, 5]) },
            connections: [["s.y", "tf.u"]],
            outputs: { "y": "tf.y" },
            simulation: (stop: 1000, output_step: 0.1))"#,
    );
    assert_failed_at("unstable_tf", &r, &["`tf.", "range of numbers"], None, 0.1);
}

#[test]
fn regression_a_piston_pushed_through_a_soft_stop_stops_where_a_chamber_vanishes() {
    // 1 L/min into chamber 2 drives the piston towards −x at q/A = 8.8 mm/s, through the soft
    // lower stop (1e6 N/m) at −50 mm; chamber 1's volume v1 + A·x = 152 cm³ + 19 cm²·x is zero at
    // x = −80 mm. Before, the run went on to x = −0.22 m at 125 MPa and exited 0.
    let r = simulate(
        "soft_stop",
        r#"(version: 1,
            components: {
                "src": FlowSource(q: "1 l/min"), "tank": PressureSource(p: "1 bar"),
                "cyl": Cylinder(area: "19 cm^2", v1: "152 cm^3", v2: "152 cm^3", bulk_modulus: "1.4 GPa",
                                x_min: "-50 mm", x_max: "50 mm", stop_stiffness: "1e6 N/m"),
                "load": Mass(m: "20 kg"), "damper": Damper(d: "1e5 N*s/m"), "wall": Fixed,
            },
            connections: [["src.port", "cyl.b"], ["cyl.a", "tank.port"],
                          ["cyl.rod", "load.flange", "damper.b"], ["damper.a", "wall.flange"]],
            outputs: { "x": "load.x", "pb": "cyl.b.p" },
            simulation: (stop: 20, output_step: 0.01))"#,
    );
    assert_failed_at("soft_stop", &r, &["Cylinder `cyl`", "chamber 1 volume"], None, 0.01);
    let x_last = r.rows.last().unwrap()[1];
    // Within one output step (8.8e-3 m/s · 0.01 s ≈ 0.09 mm) before the chamber vanishes.
    assert!(x_last > -0.08 && x_last < -0.08 + 2e-4, "last x = {x_last} m");
}

#[test]
fn regression_an_overfilled_accumulator_stops_where_its_gas_volume_vanishes() {
    // 1 L/s into a 1 L gas volume: v_gas − v = 0 at t = 1 s exactly. Before, the results got inf
    // and then NaN with exit 0.
    let r = simulate(
        "accumulator",
        r#"(version: 1,
            components: { "src": FlowSource(q: "1 l/s"), "acc": GasAccumulator(p0: "1 MPa", v_gas: "1 l") },
            connections: [["src.port", "acc.port"]],
            outputs: { "p": "acc.port.p", "v": "acc.v" },
            simulation: (stop: 2, output_step: 0.01))"#,
    );
    assert_failed_at("accumulator", &r, &["GasAccumulator `acc`", "gas volume"], Some((1.0, 1e-9)), 0.01);
}

#[test]
fn regression_an_output_that_is_not_finite_is_an_error_not_a_result() {
    // 1/y with y an integrator starting at 0: infinite at t = 0. It used to write inf and exit 0.
    let d = dir("inverse");
    std::fs::write(
        d.join("m.ron"),
        r#"(version: 1,
            components: { "one": Constant(k: 1), "k": Constant(k: 1), "int": Integrator, "d": Division },
            connections: [["one.y", "d.u1"], ["int.y", "d.u2"], ["k.y", "int.u"]],
            outputs: { "q": "d.y" },
            simulation: (stop: 1, output_step: 0.1))"#,
    )
    .unwrap();
    let out = Command::new(BIN).args(["simulate", "m.ron", "-o", "m.csv"]).current_dir(&d).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("`q` is not finite") && stderr.contains("Division `d`"), "{stderr}");
    assert!(!d.join("m.csv").exists(), "no complete results file for a failed run");
    assert!(read_rows(&d.join("m.csv.partial")).is_empty());
}

/// A long run: a lightly damped oscillator over 10^6 s, one row per second.
const LONG: &str = r#"(version: 1,
    components: {
        "wall": Fixed, "spring": Spring(k: "100 N/m", s0: "0.1 m"), "damper": Damper(d: "1e-6 N*s/m"),
        "mass": Mass(m: "1 kg", x0: "0.1 m"),
    },
    connections: [["wall.flange", "spring.a", "damper.a"], ["spring.b", "damper.b", "mass.flange"]],
    outputs: { "x": "mass.x", "v": "mass.v" },
    simulation: (stop: 1e6, output_step: 1, rtol: 1e-10, atol: 1e-12))"#;

fn start_long(test: &str) -> (std::process::Child, PathBuf) {
    let d = dir(test);
    std::fs::write(d.join("m.ron"), LONG).unwrap();
    let child = Command::new(BIN)
        .args(["simulate", "m.ron", "-o", "m.csv"])
        .current_dir(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run kirchhoff");
    (child, d)
}

#[test]
fn sigterm_ends_a_run_cleanly_with_its_results_so_far() {
    let (mut child, d) = start_long("sigterm");
    std::thread::sleep(Duration::from_millis(1500));
    let ok = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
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
    assert!(stderr.contains("interrupted at t = "), "{stderr}");
    let rows = read_rows(&d.join("m.csv.partial"));
    assert!(rows.len() > 1, "rows kept: {}", rows.len());
    // Complete up to the last output time: one row per second from 0, each with t, x, v, and
    // x within the initial amplitude 0.1 m (the damping only takes energy out).
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], k as f64);
        assert!(r[1].abs() <= 0.1 * (1.0 + 1e-6), "{r:?}");
    }
    let last = rows.last().unwrap()[0];
    assert!(stderr.contains(&format!("results up to t = {last:.9} s")), "{stderr}");
}

#[test]
fn a_killed_run_keeps_what_was_flushed() {
    // SIGKILL cannot be caught: what survives is what was flushed, at least once a second.
    let (mut child, d) = start_long("sigkill");
    std::thread::sleep(Duration::from_millis(2500));
    child.kill().unwrap();
    child.wait().unwrap();
    let text = std::fs::read_to_string(d.join("m.csv.partial")).unwrap();
    assert!(text.lines().count() > 2, "nothing flushed in 2.5 s:\n{text}");
}

const DRAINED: &str = r#"(version: 1,
    components: { "src": FlowSource(q: "-1 ml/s"), "vol": Volume(volume: "1 l", bulk_modulus: "1 GPa", p0: "1 bar") },
    connections: [["src.port", "vol.port"]],
    outputs: { "p": "vol.port.p" },
    simulation: (stop: 0.2, output_step: "1 ms"NEGATIVE))"#;

#[test]
fn a_negative_absolute_pressure_ends_the_run_unless_allowed() {
    // 1 ml/s drawn from 1 L at β = 1 GPa: dp/dt = β·q/V = −1e6 Pa/s, so p = 1e5 − 1e6·t reaches
    // zero at t = 0.1 s.
    let r = simulate("negative_pressure", &DRAINED.replace("NEGATIVE", ""));
    assert_failed_at(
        "negative_pressure",
        &r,
        &["Volume `vol`", "pressure (absolute)"],
        Some((0.1, 1e-9)),
        1e-3,
    );
    // Allowed: a warning, once, and the run goes on to p(0.2 s) = −1e5 Pa.
    let r =
        simulate("negative_pressure_warn", &DRAINED.replace("NEGATIVE", r#", negative_pressure: "warn""#));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stderr.matches("warning:").count(), 1, "{}", r.stderr);
    assert!(r.stderr.contains("went negative at t = 0.1"), "{}", r.stderr);
    let rows = read_rows(&dir("negative_pressure_warn").join("m.csv"));
    let last = rows.last().unwrap();
    assert_eq!(last[0], 0.2);
    assert!((last[1] + 1e5).abs() < 1e-3, "p(0.2 s) = {}", last[1]);
}
