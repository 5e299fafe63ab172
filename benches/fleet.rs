//! Generator of a model with `n` independent copies of the EHA (bench helper): copy `k` gets its
//! own command step at `0.1 + 0.01·k/n` s, so the copies never switch at the same time (or, with
//! [`eha_fleet_steps`] and `spread = false`, every copy at 0.1 s).
#![allow(dead_code)]

/// RON text of `n` independent EHAs (`models/eha.ron`'s physics), simulated to `stop`.
pub fn eha_fleet(n: usize, stop: f64, linear_solver: &str) -> String {
    eha_fleet_steps(n, stop, linear_solver, true)
}

/// As [`eha_fleet`], with the command steps spread over 0.1–0.11 s or all at 0.1 s.
pub fn eha_fleet_steps(n: usize, stop: f64, linear_solver: &str, spread: bool) -> String {
    let mut comps = String::new();
    let mut conns = String::new();
    for k in 0..n {
        let t = if spread { 0.1 + 0.01 * k as f64 / n as f64 } else { 0.1 };
        let p = format!("e{k}_");
        comps.push_str(&format!(
            r#"
        "{p}x_cmd": Table(times: [{t}], values: ["10 mm"]),
        "{p}x_sensor": PositionSensor,
        "{p}error": Sum(signs: [1, -1]),
        "{p}kp": Gain(k: "7400 V/m"),
        "{p}limit": Saturation(max: "270 V", min: "-270 V"),
        "{p}drive": SignalVoltageSource,
        "{p}gnd": Ground,
        "{p}motor": DcMotor(r: "1.5 Ohm", l: "2.5 mH", kt: "0.2 N*m/A", ke: "0.2 V*s/rad", j: "1.2e-3 kg*m^2", friction: "4e-4 N*m*s/rad"),
        "{p}pump": Pump(displacement: "1.2 ml/rev", k_internal: 1e-13, k_external: 1e-13),
        "{p}acc": GasAccumulator(p0: "2.5 MPa", v_gas: "150 ml", k: 1.4),
        "{p}cv1": CheckValve(k: 1e-9, crack: 1e4),
        "{p}cv2": CheckValve(k: 1e-9, crack: 1e4),
        "{p}cylinder": Cylinder(area: "19 cm^2", v1: "152 cm^3", v2: "152 cm^3", bulk_modulus: 6.5e8, k_leak: 1e-13, x_min: -0.04, x_max: 0.04, p1_0: 2.5e6, p2_0: 2.5e6),
        "{p}load": Mass(m: 20),"#
        ));
        conns.push_str(&format!(
            r#"
        ["{p}x_cmd.y", "{p}error.u1"], ["{p}x_sensor.y", "{p}error.u2"], ["{p}error.y", "{p}kp.u"],
        ["{p}kp.y", "{p}limit.u"], ["{p}limit.y", "{p}drive.v"], ["{p}drive.p", "{p}motor.p"],
        ["{p}drive.n", "{p}motor.n", "{p}gnd.p"], ["{p}motor.shaft", "{p}pump.shaft"],
        ["{p}pump.a", "{p}cylinder.a", "{p}cv1.b"], ["{p}pump.b", "{p}cylinder.b", "{p}cv2.b"],
        ["{p}pump.case", "{p}acc.port", "{p}cv1.a", "{p}cv2.a"],
        ["{p}cylinder.rod", "{p}load.flange", "{p}x_sensor.flange"],"#
        ));
    }
    format!(
        r#"(
    version: 1,
    components: {{{comps}
    }},
    connections: [{conns}
    ],
    outputs: {{ "x": "e0_load.x" }},
    simulation: (stop: {stop}, output_step: "1 ms", rtol: 1e-6, atol: 1e-8, linear_solver: "{linear_solver}"),
)"#
    )
}
