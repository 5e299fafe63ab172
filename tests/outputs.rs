//! Every output row satisfies the model's algebraic equations at its time to rounding (issue 12
//! §3): the rows are not IDA's interpolant of the algebraic unknowns but the interpolated states
//! with the algebraic unknowns and the derivatives solved from the equations. The expected
//! relations are the components' own laws, written here independently.

mod common;

use common::{column, run};

/// Relative rounding bound for a relation evaluated on f64 values.
const ROUNDING: f64 = 1e-12;

#[test]
fn regression_orifice_flow_obeys_its_law_at_every_output() {
    // q = g·(p − p_tank) through a laminar orifice draining a 1 L volume: before the fix it was
    // off by 1.3e-7 relative at the first output after t = 0 (rtol 1e-9).
    let m = run(
        "orifice.ron",
        r#"(
            version: 1,
            components: {
                "vol": Volume(volume: "1 l", bulk_modulus: "1 GPa", p0: "10 MPa"),
                "o": LaminarOrifice(g: "1e-12 m^3/(s*Pa)"),
                "tank": PressureSource(p: "1 bar"),
            },
            connections: [["vol.port", "o.a"], ["o.b", "tank.port"]],
            outputs: { "p": "vol.port.p", "q": "o.a.q" },
            simulation: (stop: 5, output_step: 0.1, rtol: 1e-9, atol: 1e-12),
        )"#,
    );
    let (p, q) = (column(&m, "p"), column(&m, "q"));
    for k in 0..m.t.len() {
        let law = 1e-12 * (p[k] - 1e5);
        assert!((q[k] - law).abs() <= ROUNDING * law.abs(), "t = {}: q = {:e}, g·Δp = {law:e}", m.t[k], q[k]);
    }
}

#[test]
fn regression_a_constant_is_constant_and_a_limit_is_the_limit() {
    // A Constant(k: 2) that also feeds a TransferFunction read 1.9999995 and 2.0000041; a
    // saturated limit of 1 read 0.99999975 and 1.0000015 (default tolerances).
    let m = run(
        "constant.ron",
        r#"(
            version: 1,
            components: {
                "k": Constant(k: 2), "tf": TransferFunction(num: [1], den: [0.1, 1]),
                "s": Saturation(max: 1, min: -1), "i": Integrator,
            },
            connections: [["k.y", "tf.u", "s.u"], ["s.y", "i.u"]],
            outputs: { "k": "k.y", "y": "tf.y", "s": "s.y" },
            simulation: (stop: 1, output_step: 0.01),
        )"#,
    );
    assert!(column(&m, "k").iter().all(|&v| v == 2.0), "{:?}", column(&m, "k"));
    assert!(column(&m, "s").iter().all(|&v| v == 1.0), "{:?}", column(&m, "s"));
}

#[test]
fn regression_a_pin_voltage_is_the_capacitor_voltage() {
    // In the RC model `c.p.v` (the node) and `c.v` (the capacitor's state) differed by
    // 2.6e-5 V at default tolerances; with the ground at 0 V they are one value.
    let m = run(
        "rc.ron",
        r#"(
            version: 1,
            components: {
                "source": VoltageSource(v: "10 V", v_before: "0 V", step_time: "0 s"),
                "r": Resistor(r: "1 kOhm"), "c": Capacitor(c: "1 mF", v0: "0 V"), "gnd": Ground,
            },
            connections: [["source.p", "r.p"], ["r.n", "c.p"], ["c.n", "source.n", "gnd.p"]],
            outputs: { "v": "c.v", "vp": "c.p.v", "i": "r.p.i" },
            simulation: (stop: 5, output_step: "10 ms"),
        )"#,
    );
    let (v, vp, i) = (column(&m, "v"), column(&m, "vp"), column(&m, "i"));
    for k in 0..m.t.len() {
        assert!((v[k] - vp[k]).abs() <= ROUNDING * 10.0, "t = {}: {} vs {}", m.t[k], v[k], vp[k]);
        // Ohm's law across the resistor: (10 − v)/R.
        let ohm = (10.0 - vp[k]) / 1e3;
        assert!(
            (i[k] - ohm).abs() <= ROUNDING * 1e-2,
            "t = {}: i = {:e}, (10 − v)/R = {ohm:e}",
            m.t[k],
            i[k]
        );
    }
}

#[test]
fn every_internal_step_output_is_consistent_too() {
    // Without an output step the rows are IDA's steps, which satisfy the equations only to the
    // Newton tolerance: projected as well. An algebraic loop (y = 0.5·y + u) stays in the DAE.
    let m = run(
        "loop.ron",
        r#"(
            version: 1,
            components: {
                "u": LinearTable(times: [0, 1], values: [0, 3]),
                "sum": Sum(signs: [1, 1]), "g": Gain(k: 0.5), "i": Integrator,
            },
            connections: [["u.y", "sum.u1"], ["g.y", "sum.u2"], ["sum.y", "g.u", "i.u"]],
            outputs: { "u": "u.y", "y": "sum.y", "g": "g.y" },
            simulation: (stop: 1),
        )"#,
    );
    let (u, y, g) = (column(&m, "u"), column(&m, "y"), column(&m, "g"));
    assert!(m.t.len() > 3);
    for k in 0..m.t.len() {
        // y = u + 0.5·y, g = 0.5·y: y = 2u.
        assert!((y[k] - (u[k] + g[k])).abs() <= ROUNDING * (1.0 + y[k].abs()), "t = {}", m.t[k]);
        assert!((g[k] - 0.5 * y[k]).abs() <= ROUNDING * (1.0 + y[k].abs()), "t = {}", m.t[k]);
        assert!((y[k] - 2.0 * 3.0 * m.t[k]).abs() <= 1e-9, "t = {}: y = {}", m.t[k], y[k]);
    }
}

#[test]
fn regression_the_last_row_is_at_the_stop_time() {
    // An output step of 3 s over a 5 s run wrote rows at 0 and 3 s only; the stop time's row is
    // v(5) = 10·(1 − e^(−5)) (τ = RC = 1 s).
    let m = run(
        "rc3.ron",
        r#"(
            version: 1,
            components: {
                "source": VoltageSource(v: "10 V", v_before: "0 V", step_time: "0 s"),
                "r": Resistor(r: "1 kOhm"), "c": Capacitor(c: "1 mF", v0: "0 V"), "gnd": Ground,
            },
            connections: [["source.p", "r.p"], ["r.n", "c.p"], ["c.n", "source.n", "gnd.p"]],
            outputs: { "v": "c.v" },
            simulation: (stop: 5, output_step: "3 s", rtol: 1e-10, atol: 1e-12),
        )"#,
    );
    assert_eq!(m.t, vec![0.0, 3.0, 5.0]);
    let v = column(&m, "v");
    assert!((v[2] - 10.0 * (1.0 - (-5.0f64).exp())).abs() < 1e-8, "v(5 s) = {}", v[2]);
}
