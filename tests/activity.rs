//! Power at every port (`comp.port.power`) and the activity index (`simulate --activity`),
//! against the closed forms of an RC charge: a 10 V step charges C = 1 mF through R = 1 kΩ
//! (models/rc.ron, τ = RC = 1 s), v(t) = 10·(1 − e^(−t)), i(t) = 10 mA·e^(−t).

mod common;

use std::process::Command;

use common::{column, repo_path};

/// The capacitor's pin power v·i = 0.1·(1 − e^(−t))·e^(−t) W, the resistor's input pin
/// 10 V·i = 0.1·e^(−t) W (its `n` pin sits at v), and the resistor's net power, the sum of its
/// two pins' powers, R·i² = 0.1·e^(−2t) W — to the run's tolerance (rtol 1e-8).
#[test]
fn port_power_outputs_match_the_closed_forms() {
    let text = std::fs::read_to_string(repo_path("models/rc.ron")).unwrap().replace(
        r#""v": "c.v","#,
        r#""v": "c.v", "pc": "c.p.power", "prp": "r.p.power", "prn": "r.n.power","#,
    );
    let mem = common::run("rc_power.ron", &text);
    assert_eq!(mem.units[mem.names.iter().position(|n| n == "pc").unwrap()], "W");
    let (t, pc, prp, prn) = (mem.t.clone(), column(&mem, "pc"), column(&mem, "prp"), column(&mem, "prn"));
    for k in 1..t.len() {
        let e = (-t[k]).exp();
        assert!((pc[k] - 0.1 * (1.0 - e) * e).abs() < 1e-8, "pc at {}: {}", t[k], pc[k]);
        assert!((prp[k] - 0.1 * e).abs() < 1e-8, "r.p.power at {}", t[k]);
        assert!((prp[k] + prn[k] - 0.1 * e * e).abs() < 1e-8, "R·i² at {}", t[k]);
    }
}

/// `simulate --activity`: over 0–5 s the resistor dissipates ∫R·i² dt = (C·V²/2)(1 − e^(−10)),
/// the capacitor takes up (C·V²/2)(1 − e^(−5))² (its power never changes sign), and the source
/// delivers their sum, C·V²·(1 − e^(−5)): each to 1e-6 relative, and the shares add to 100 %.
#[test]
fn the_activity_index_of_an_rc_charge() {
    let dir = std::env::temp_dir().join(format!("kirchhoff-activity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("activity.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["simulate", "models/rc.ron", "-q", "-o"])
        .arg(dir.join("rc.csv"))
        .arg("--activity")
        .arg(&csv)
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("component,type,energy [J],share [%]"));
    let rows: Vec<(String, f64, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].to_string(), f[2].parse().unwrap(), f[3].parse().unwrap())
        })
        .collect();
    let energy = |n: &str| rows.iter().find(|r| r.0 == n).unwrap().1;
    let (c, v, t) = (1e-3f64, 10.0f64, 5.0f64);
    let half = c * v * v / 2.0;
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(rel(energy("r"), half * (1.0 - (-2.0 * t).exp())) < 1e-6, "resistor {}", energy("r"));
    assert!(rel(energy("c"), half * (1.0 - (-t).exp()).powi(2)) < 1e-6, "capacitor {}", energy("c"));
    assert!(rel(energy("source"), c * v * v * (1.0 - (-t).exp())) < 1e-6, "source {}", energy("source"));
    assert_eq!(rows[0].0, "source", "largest first");
    let shares: f64 = rows.iter().map(|r| r.2).sum();
    assert!((shares - 100.0).abs() < 1e-4, "{shares}");
}

/// `simulate --outputs all`: every variable of every component by its path — the RC's
/// capacitor voltage is the closed form 10·(1 − e^(−t)) V and the current through the resistor's
/// pin `p` and into the capacitor's pin `p` is 10 mA·e^(−t), to the run's tolerance (rtol 1e-8).
#[test]
fn every_variable_on_request() {
    let dir = std::env::temp_dir().join(format!("kirchhoff-all-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("all.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(["simulate", "models/rc.ron", "-q", "--outputs", "all", "-o"])
        .arg(&csv)
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for name in ["source.p.v", "r.p.i", "c.v", "c.i", "c.p.i", "gnd.p.v"] {
        assert!(header.contains(&name), "{name} in {header:?}");
    }
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    for line in lines.skip(1) {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let e = (-f[0]).exp();
        assert!((f[col("c.v")] - 10.0 * (1.0 - e)).abs() < 1e-6, "c.v at {}", f[0]);
        assert!((f[col("r.p.i")] - 1e-2 * e).abs() < 1e-9, "r.p.i at {}", f[0]);
        assert!((f[col("c.p.i")] - 1e-2 * e).abs() < 1e-9, "c.p.i at {}", f[0]);
    }
}
