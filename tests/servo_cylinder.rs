//! The valve-controlled servo of `models/servo_cylinder.ron` against a hand-written version of its
//! equations (`tests/servo/hand.rs`), and the closed forms of its parts: the steady flow through an
//! open metering edge and the relief pressure at full flow.

mod common;
#[path = "servo/hand.rs"]
mod hand;

use common::{column, run};

/// The netlist's component for the hand-written model's surface (`-1` the command's step).
fn component(surface: i32) -> &'static str {
    match surface {
        -1 => "x_cmd",
        0 => "relief",
        1..=3 => "valve",
        4 | 5 => "friction",
        _ => "pid",
    }
}

/// At rtol 1e-9 the netlist and the hand-written equations give the same trajectory and the same
/// events, in the same order, at the same times.
#[test]
fn netlist_and_hand_written_servo_agree() {
    let (rtol, atol, stop, dt) = (1e-9, 1e-10, 1.0, 1e-3);
    let hand = hand::simulate(hand::Servo::nominal(), stop, dt, rtol, atol);
    let nl = kirchhoff::load(std::path::Path::new("models/servo_cylinder.ron")).unwrap();
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    opts.settings.rtol = rtol;
    opts.settings.atol = atol;
    let (m, s) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    assert_eq!(m.t.len(), hand.t.len());
    let names = ["x", "v", "Ps", "Pa", "Pb", "spool", "u"];
    let mut worst = [0.0f64; 7];
    for (c, name) in names.iter().enumerate() {
        let col = column(&m, name);
        for (k, value) in col.iter().enumerate() {
            assert!((m.t[k] - hand.t[k]).abs() < 1e-12);
            worst[c] = worst[c].max((value - hand.rows[k][c]).abs());
        }
    }
    eprintln!("max differences: {:?}", names.iter().zip(&worst).collect::<Vec<_>>());
    // Reached: x to 2e-11 m (1e-10 of the 0.2 m stroke), pressures to 0.3 Pa (2e-8 of the
    // 161 bar supply), spool and command to 2e-9. Asserted with a margin: x to 1e-9 of the stroke,
    // pressures to 1e-7 of the supply.
    assert!(worst[0] < 1e-9 * 0.2, "x: {:e} m", worst[0]);
    for (c, name) in [(2, "Ps"), (3, "Pa"), (4, "Pb")] {
        assert!(worst[c] < 1e-7 * 161e5, "{name}: {:e} Pa", worst[c]);
    }
    assert!(worst[5] < 1e-8 && worst[6] < 1e-8, "spool {:e}, u {:e}", worst[5], worst[6]);
    // Events as (time, component, direction of the crossing; 0 for the time event).
    let netlist: Vec<(f64, &str, i32)> =
        s.events.iter().map(|e| (e.t, e.component.as_str(), e.direction)).collect();
    let ours: Vec<(f64, &str, i32)> = hand.events.iter().map(|&(t, k, d)| (t, component(k), d)).collect();
    eprintln!("netlist events {netlist:?}\nhand events {ours:?}");
    let who = |v: &[(f64, &str, i32)]| v.iter().map(|e| (e.1.to_string(), e.2)).collect::<Vec<_>>();
    assert_eq!(who(&netlist), who(&ours), "the same events in the same order and directions");
    // Event times agree to 1e-7 s, but for the spool's stop at +1: from the third touch on the
    // spool grazes the stop (it overshoots 1 by 2e-6 of the stroke, then less), so the solutions'
    // own 1e-9 difference in the spool moves those crossings by up to 2e-5 s.
    let (mut dt_ev, mut dt_graze) = (0.0f64, 0.0f64);
    for ((a, b), &(_, k, _)) in netlist.iter().zip(&ours).zip(&hand.events) {
        let d = (a.0 - b.0).abs();
        if k == 2 {
            dt_graze = dt_graze.max(d);
        } else {
            dt_ev = dt_ev.max(d);
        }
    }
    eprintln!("{} events, times within {dt_ev:.2e} s (spool stop {dt_graze:.2e} s)", netlist.len());
    assert!(dt_ev < 1e-7, "event times differ by {dt_ev:e} s");
    assert!(dt_graze < 2e-5, "spool stop times differ by {dt_graze:e} s");
}

/// At the file's own tolerances (rtol 1e-6) the run has the same events as the hand-written
/// reference at rtol 1e-9, and x within 8e-9 m of it (asserted to 1e-7 m, 5e-7 of the stroke).
#[test]
fn the_file_tolerance_run_is_close_to_the_reference() {
    let hand = hand::simulate(hand::Servo::nominal(), 1.0, 1e-3, 1e-9, 1e-10);
    let nl = kirchhoff::load(std::path::Path::new("models/servo_cylinder.ron")).unwrap();
    let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    let (m, s) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    let who: Vec<(&str, i32)> = s.events.iter().map(|e| (e.component.as_str(), e.direction)).collect();
    let ours: Vec<(&str, i32)> = hand.events.iter().map(|&(_, k, d)| (component(k), d)).collect();
    assert_eq!(who, ours);
    let x = column(&m, "x");
    let dx = x.iter().zip(&hand.rows).map(|(a, b)| (a - b[0]).abs()).fold(0.0, f64::max);
    eprintln!("file tolerance: max |Δx| = {dx:e} m");
    assert!(dx < 1e-7, "max |Δx| = {dx:e} m");
}

/// The servo's valve (5 mm² per edge, cd 0.7, 850 kg/m³) held at half stroke between a 160 bar
/// supply and a 40 bar load line on A (B at 20 bar, tank at 1 bar): the orifice equation
/// q = cd·a·sqrt(2Δp/ρ) (Merritt, Hydraulic Control Systems, eq. 3-11) with a = 0.5·5 mm² gives
/// q_PA for Δp = 120 bar and q_BT for Δp = 19 bar. Δp ≫ dp_transition (1e4 Pa): the laminar
/// transition lowers q by the factor (1 + (1e4/Δp)²)^(−1/4) (the component's documented law),
/// 1.7e-7 at 120 bar and 6.9e-6 at 19 bar; with that factor the flows agree to 1e-9.
#[test]
fn steady_flow_through_an_open_metering_edge_is_the_orifice_equation() {
    let text = r#"(
        version: 1,
        components: {
            "supply": PressureSource(p: "160 bar"), "tank": PressureSource(p: "1 bar"),
            "load_a": PressureSource(p: "40 bar"), "load_b": PressureSource(p: "20 bar"),
            "cmd": Constant(k: 0.5),
            "valve": ProportionalValve4x3(area_max: "5 mm^2", cd: 0.7, density: "850 kg/m^3"),
        },
        connections: [
            ["supply.port", "valve.P"], ["tank.port", "valve.T"],
            ["load_a.port", "valve.A"], ["load_b.port", "valve.B"], ["cmd.y", "valve.u"],
        ],
        outputs: { "qa": "valve.A.q", "qb": "valve.B.q", "qp": "valve.P.q", "spool": "valve.x" },
        simulation: (start: 0, stop: 0.2, output_step: "10 ms", rtol: 1e-10, atol: 1e-14),
    )"#;
    let m = run("edge.ron", text);
    let last = m.t.len() - 1;
    // The spool settles on 0.5 as e^(−ζ·ωn·t) = e^(−0.8·300·0.2) ≈ 1e-21: held open.
    assert!((column(&m, "spool")[last] - 0.5).abs() < 1e-9);
    let q = |dp: f64| 0.7 * 0.5 * 5e-6 * (2.0 * dp / 850.0).sqrt();
    let transition = |dp: f64| (1.0 + (1e4 / dp).powi(2)).powf(-0.25);
    let (q_pa, q_bt) = (q(120e5), q(19e5));
    // A.q = q_AT − q_PA = −q_PA (flow out of the valve into the load line), B.q = q_BT.
    let (qa, qb, qp) = (column(&m, "qa")[last], column(&m, "qb")[last], column(&m, "qp")[last]);
    eprintln!("q_PA = {:.6} l/min (closed form {:.6}), q_BT = {:.6} l/min", -qa * 6e4, q_pa * 6e4, qb * 6e4);
    // The square-root law to within the transition's share, 0.25·(1e4/Δp)² to first order.
    assert!((-qa / q_pa - 1.0).abs() < 0.26 * (1e4f64 / 120e5).powi(2), "q_PA {} vs {}", -qa, q_pa);
    assert!((qb / q_bt - 1.0).abs() < 0.26 * (1e4f64 / 19e5).powi(2), "q_BT {} vs {}", qb, q_bt);
    // And exactly, with the transition's factor.
    assert!((-qa / (q_pa * transition(120e5)) - 1.0).abs() < 1e-9, "q_PA with the transition");
    assert!((qb / (q_bt * transition(19e5)) - 1.0).abs() < 1e-9, "q_BT with the transition");
    assert!((qp + qa).abs() < 1e-9 * q_pa, "P.q = q_PA");
}

/// The servo's supply (20 l/min into 1 l, relief cracking at 150 bar above a 1 bar tank with
/// k = 20 l/min / 10 bar) with the valve centred, so that the cylinder draws nothing: all the
/// pump's flow passes the relief valve and the supply settles at p_tank + crack + Q/k = 161 bar
/// (`components ReliefValve`). Started at 1 bar, the relief opens once the volume has filled to
/// 151 bar, at t = (V/B)·150 bar/Q = 0.03 s; then the pressure approaches 161 bar with the time
/// constant V/(B·k) = 2 ms.
#[test]
fn relief_pressure_at_full_flow() {
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "20 l/min"),
            "supply": Volume(volume: "1 l", bulk_modulus: "1.5e9 Pa", p0: "1 bar"),
            "relief": ReliefValve(crack: "150 bar", k: "3.3333333333e-10 m^3/(s*Pa)"),
            "tank": PressureSource(p: "1 bar"),
            "cmd": Constant(k: 0),
            "valve": ProportionalValve4x3(area_max: "5 mm^2"),
            "cylinder": Cylinder(area: "942.4778 mm^2", v1: "120 cm^3", v2: "120 cm^3", bulk_modulus: "1.2e9 Pa"),
            "load": Mass(m: "50 kg"),
        },
        connections: [
            ["pump.port", "supply.port", "relief.a", "valve.P"], ["tank.port", "relief.b", "valve.T"],
            ["valve.A", "cylinder.a"], ["valve.B", "cylinder.b"], ["cylinder.rod", "load.flange"],
            ["cmd.y", "valve.u"],
        ],
        outputs: { "ps": "supply.p", "qr": "relief.a.q" },
        simulation: (start: 0, stop: 0.2, output_step: "1 ms", rtol: 1e-10, atol: 1e-12),
    )"#;
    let m = run("relief.ron", text);
    let last = m.t.len() - 1;
    let q = 20e-3 / 60.0;
    let expected = 1e5 + 150e5 + q / 3.3333333333e-10;
    let (ps, qr) = (column(&m, "ps")[last], column(&m, "qr")[last]);
    eprintln!(
        "supply {:.6} bar (closed form {:.6}), relief flow {:.6} l/min",
        ps / 1e5,
        expected / 1e5,
        qr * 6e4
    );
    assert!((ps / expected - 1.0).abs() < 1e-9, "ps {ps} vs {expected}");
    assert!((qr / q - 1.0).abs() < 1e-9, "all the pump's flow through the relief");
    // Before the relief opens the volume fills linearly: at 20 ms, 1 bar + Q·t·B/V = 101 bar.
    let k = m.t.iter().position(|&t| (t - 0.02).abs() < 1e-9).unwrap();
    assert!((column(&m, "ps")[k] - (1e5 + q * 0.02 * 1.5e9 / 1e-3)).abs() < 1.0);
}
