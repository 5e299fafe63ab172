//! `simulate --profile` and `--profile-json` through the real binary: the report names the
//! model's components and variables, its shares and times add up, its counts agree with IDA's
//! own counters and its event counts with the run's event log, and profiling changes no result.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn dir(test: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("profile").join(test);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn model(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(name).display().to_string()
}

fn kirchhoff(args: &[&str], cwd: &Path) -> Output {
    let out = Command::new(BIN).args(args).current_dir(cwd).output().expect("run kirchhoff");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{args:?}: exit code {:?}, stderr:\n{stderr}", out.status.code());
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs `model` with `--profile --profile-json` and once without; the profile, its report, and
/// the two runs' results and event logs.
struct Profiled {
    json: Value,
    report: String,
    events: String,
}

fn profiled(test: &str, model: &str) -> Profiled {
    let d = dir(test);
    let plain = kirchhoff(&["simulate", model, "-o", "plain.csv", "--events", "plain_events.csv"], &d);
    assert!(!String::from_utf8_lossy(&plain.stderr).contains("profile of"), "profiled without --profile");
    let args = ["simulate", model, "-o", "prof.csv", "--events", "prof_events.csv", "--profile"];
    let out = kirchhoff(&[&args[..], &["--profile-json", "profile.json"]].concat(), &d);
    // Profiling changes nothing the run computes: results and event log byte for byte.
    assert_eq!(read(&d.join("plain.csv")), read(&d.join("prof.csv")), "results differ with --profile");
    let events = read(&d.join("prof_events.csv"));
    assert_eq!(read(&d.join("plain_events.csv")), events, "event logs differ with --profile");
    let json = serde_json::from_str(&read(&d.join("profile.json"))).expect("profile JSON");
    Profiled { json, report: String::from_utf8_lossy(&out.stderr).into_owned(), events }
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The parts of the time, "other" included, are the run's total; the limiters' steps are the
/// steps counted, their shares 100 %.
fn check_sums(p: &Value) {
    let total = f(&p["total_s"]);
    let parts: f64 = p["parts"].as_array().unwrap().iter().map(|x| f(&x["s"])).sum();
    assert!(total > 0.0);
    assert!((parts - total).abs() <= 1e-9 * total.max(1.0), "parts {parts} s, total {total} s");
    let limiters = p["limiters"].as_array().unwrap();
    let steps: u64 = limiters.iter().map(|l| u(&l["steps"])).sum();
    assert_eq!(steps, u(&p["limiter_steps"]));
    let share: f64 = limiters.iter().map(|l| f(&l["share"])).sum();
    assert!((share - 1.0).abs() < 1e-12, "limiter shares sum to {share}");
    assert!(u(&p["limiter_steps"]) <= u(&p["steps"]));
    // What the callbacks and the timed linear solver saw is what IDA counted.
    assert_eq!(u(&p["residual_evals"]), u(&p["ida_residual_evals"]));
    assert_eq!(u(&p["jacobian_evals"]), u(&p["ida_jacobian_evals"]));
    assert_eq!(u(&p["linear_setups"]), u(&p["ida_linear_setups"]));
    assert!(u(&p["linear_solves"]) >= u(&p["ida_nonlinear_iterations"]));
}

/// The EHA duty cycle: 247 events (README, tests/eha.rs), at 246 distinct times (a breakpoint of
/// the command and the saturation it causes share one), each time one restart. The report names
/// components and variables by their paths in the model file.
#[test]
fn profile_of_the_eha_duty_cycle_names_its_components_and_counts_its_events() {
    let Profiled { json: p, report, events } = profiled("eha_duty", &model("eha_duty.ron"));
    check_sums(&p);
    let log: Vec<&str> = events.lines().skip(1).collect();
    assert_eq!(log.len(), 247);
    let mut times: Vec<&str> = log.iter().map(|l| l.split(',').next().unwrap()).collect();
    times.dedup();
    let by_kind = p["events"].as_array().unwrap();
    assert_eq!(by_kind.iter().map(|e| u(&e["events"])).sum::<u64>(), 247);
    assert_eq!(u(&p["restarts"]), times.len() as u64);
    assert_eq!(by_kind.iter().map(|e| u(&e["restarts"])).sum::<u64>(), times.len() as u64);
    // The log's own counts for the check valve that rings: 120 openings, 120 closings.
    let cv2_open = log.iter().filter(|l| l.contains(",cv2,open,")).count() as u64;
    let open = by_kind.iter().find(|e| e["what"] == "cv2 open").expect("cv2 open in the profile");
    assert_eq!((u(&open["events"]), u(&open["restarts"])), (cv2_open, cv2_open));

    // The limiters are IDA's 7 unknowns by path; the merged position names all three bodies.
    let limiters = p["limiters"].as_array().unwrap();
    assert_eq!(limiters.len(), 7);
    let x = limiters.iter().find(|l| l["variable"] == "cylinder.x").expect("cylinder.x");
    let mut merged: Vec<&str> =
        x["merged_with"].as_array().unwrap().iter().map(|m| m.as_str().unwrap()).collect();
    merged.sort_unstable();
    assert_eq!(merged, ["load.x", "x_sensor.y"]);
    let components = ["acc", "cv1", "cv2", "cylinder", "drive", "motor", "pump", "load", "limit", "x_sensor"];
    for l in limiters {
        let v = l["variable"].as_str().unwrap();
        assert!(components.iter().any(|c| v.starts_with(&format!("{c}."))), "limiter `{v}`");
    }
    // The residual's parts: components by name and type, the affine rows as one entry.
    let parts = p["components"].as_array().unwrap();
    assert!(parts.iter().any(|c| c["name"] == "cylinder" && c["type"] == "Cylinder"), "{parts:?}");
    assert!(parts.iter().any(|c| c["name"].as_str().unwrap().starts_with("affine rows (")));
    let samples = u(&p["residual_samples"]) + u(&p["residual_samples_dropped"]);
    assert_eq!(samples, u(&p["residual_evals"]) / u(&p["sample_every"]));
    // The parts cover the residual's measured time (the first of the time's parts).
    let residual = f(&p["parts"][0]["s"]);
    let split: f64 = parts.iter().map(|c| f(&c["s"])).sum();
    assert!(split >= residual * (1.0 - 1e-9), "residual {residual} s, its parts {split} s");

    for words in [
        "where the time went",
        "IDA's own",
        "what limits the step size",
        "cv2 open",
        "cylinder.x (merged with",
    ] {
        assert!(report.contains(words), "`{words}` not in the report:\n{report}");
    }
}

/// An RC circuit has one state, the capacitor's voltage: it limits every step (100 %), and
/// there are no events.
#[test]
fn the_only_state_of_an_rc_circuit_limits_every_step() {
    let Profiled { json: p, report, events } = profiled("rc", &model("rc.ron"));
    check_sums(&p);
    assert_eq!(events.lines().count(), 1, "the RC model has no events");
    let limiting: Vec<&Value> =
        p["limiters"].as_array().unwrap().iter().filter(|l| u(&l["steps"]) > 0).collect();
    assert_eq!(limiting.len(), 1, "{limiting:?}");
    assert_eq!(limiting[0]["variable"], "c.v");
    assert_eq!(f(&limiting[0]["share"]), 1.0);
    assert_eq!(u(&limiting[0]["steps"]), u(&p["steps"]), "every step has a local error estimate");
    assert_eq!(u(&p["restarts"]), 0);
    assert!(report.contains("100.00 %") && report.contains("c.v"), "{report}");
}

/// A profile that cannot be written is an I/O error (exit code 4) naming the file; the results
/// are written all the same.
#[test]
fn an_unwritable_profile_file_is_an_io_error() {
    let d = dir("unwritable");
    let out = Command::new(BIN)
        .args(["simulate", &model("rc.ron"), "-o", "rc.csv", "--profile-json", "no/such/dir/p.json"])
        .current_dir(&d)
        .output()
        .expect("run kirchhoff");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("no/such/dir/p.json"), "{stderr}");
    assert!(d.join("rc.csv").exists());
}

/// A run that fails (dy/dt = 1000·y overflows near t = 0.345 s, tests/failures.rs) still has its
/// profile up to the failure, whose parts add up as a complete run's do.
#[test]
fn a_failed_run_has_its_profile_up_to_the_failure() {
    let d = dir("failed");
    let text = r#"(version: 1,
        components: { "int": Integrator(k: 1000, y0: 1) },
        connections: [["int.y", "int.u"]],
        outputs: { "y": "int.y" },
        simulation: (stop: 2, output_step: 0.01))"#;
    std::fs::write(d.join("model.ron"), text).expect("write model");
    let out = Command::new(BIN)
        .args(["simulate", "model.ron", "-o", "out.csv", "--profile", "--profile-json", "p.json"])
        .current_dir(&d)
        .output()
        .expect("run kirchhoff");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("profile of") && stderr.contains("100.00 %"), "{stderr}");
    let p: Value = serde_json::from_str(&read(&d.join("p.json"))).expect("profile JSON");
    check_sums(&p);
    // The one state, named as the error names it.
    assert_eq!(p["limiters"][0]["variable"], "int.u");
    assert!(stderr.contains("`int.u` left the range"), "{stderr}");
}
