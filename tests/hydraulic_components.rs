//! The hydraulic components of the second library wave against closed forms: each model runs to a
//! steady state and the simulated value is compared with the textbook law it must obey.
//!
//! The orifice law `q = cd·A·sqrt(2·Δp/ρ)` is the sharp-edged orifice equation (Merritt,
//! *Hydraulic Control Systems*, 1967, ch. 3, orifice flow); `cd = 0.61` is
//! the classic sharp-edged discharge coefficient (von Mises' 0.611 for a sharp slit). The
//! components use it with a laminar transition, `(1 + (Δp_t/Δp)²)^(−1/4)` times the square-root
//! law (their documented choice), so each expected value carries that factor, ≈ 1 − 2.5e-7 here.

mod common;

use common::{column, run};

/// Relative difference of `sim` from `exact`.
fn rel(sim: f64, exact: f64) -> f64 {
    ((sim - exact) / exact).abs()
}

/// Last value of column `name`.
fn last(mem: &kirchhoff::solver::Memory, name: &str) -> f64 {
    *column(mem, name).last().expect("a result row")
}

/// Sharp-edged orifice flow [m³/s] with the components' laminar transition at `dp_t` [Pa].
fn orifice_flow(cd: f64, area: f64, rho: f64, dp: f64, dp_t: f64) -> f64 {
    cd * area * (2.0 * dp / rho).sqrt() * (1.0 + (dp_t / dp).powi(2)).powf(-0.25)
}

#[test]
fn orifice_passes_the_square_root_law_at_10_mpa() {
    let text = r#"(
        version: 1,
        components: {
            "supply": PressureSource(p: "10.1 MPa"),
            "o": Orifice(cd: 0.61, area: "1 mm^2", density: "850 kg/m^3"),
            "tank": PressureSource(p: "0.1 MPa"),
        },
        connections: [["supply.port", "o.a"], ["o.b", "tank.port"]],
        outputs: { "q": "o.a.q" },
        simulation: (start: 0, stop: 0.01, output_step: "1 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let q = last(&run("orifice", text), "q");
    // 0.61 · 1e-6 m² · sqrt(2 · 1e7 Pa / 850 kg/m³) = 9.3570e-5 m³/s (5.61 L/min), by hand; the
    // transition factor at Δp = 1000·Δp_t changes it by 2.5e-7.
    let exact = orifice_flow(0.61, 1e-6, 850.0, 1e7, 1e4);
    assert!(rel(exact, 9.3570e-5) < 1e-4, "hand value {exact:e}");
    assert!(rel(q, exact) < 1e-9, "orifice q = {q:e}, expected {exact:e}");
}

#[test]
fn relief_valve_holds_crack_plus_flow_over_gain() {
    // 6 L/min into 10 cm³ behind a relief valve set at 10 MPa with gain 1e-10 m³/(s·Pa): the line
    // rises to the cracking pressure in 0.7 ms, then settles (τ = V/(β·k) = 67 ms) where the valve
    // passes the whole flow, p = p_tank + crack + q/k = 0.1 + 10 + 1 MPa = 11.1 MPa.
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "1e-4 m^3/s"),
            "line": Volume(volume: "10 cm^3", bulk_modulus: "1.5 GPa", p0: "0.1 MPa"),
            "relief": ReliefValve(crack: "10 MPa", k: "1e-10 m^3/(s*Pa)"),
            "tank": PressureSource(p: "0.1 MPa"),
        },
        connections: [["pump.port", "line.port", "relief.a"], ["relief.b", "tank.port"]],
        outputs: { "p": "line.p", "q": "relief.a.q" },
        simulation: (start: 0, stop: 3, output_step: "10 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = run("relief", text);
    let (p, q) = (last(&mem, "p"), last(&mem, "q"));
    assert!(rel(p, 11.1e6) < 1e-7, "relief p = {p:e}, expected 11.1 MPa");
    assert!(rel(q, 1e-4) < 1e-7, "relief q = {q:e}, expected the whole 1e-4 m³/s");
}

#[test]
fn hydraulic_motor_turns_at_flow_over_displacement_less_leakage() {
    // 1e-4 m³/s into a motor of D = 1e-6 m³/rad driving a viscous load d = 0.01 N·m·s/rad. Steady:
    // D·w + k_i·Δp = q and D·Δp = d·w, so w = q/(D + k_i·d/D): 100 rad/s without leakage, and
    // with k_i = 1e-12 m³/(s·Pa) w = 1e-4/1.01e-6 = 99.0099 rad/s, Δp = d·w/D = 0.990099 MPa. The
    // 1 L line makes the line–rotor oscillation overdamped (ζ = (d/D²)/2·sqrt((V/β)/(j/D²)) = 1.3),
    // so the pressure never nears zero on the way.
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "1e-4 m^3/s"),
            "line": Volume(volume: "1e-3 m^3", bulk_modulus: "1.5 GPa", p0: "0.1 MPa"),
            "motor": HydraulicMotor(displacement: "1e-6 m^3/rad", k_internal: "1e-12 m^3/(s*Pa)"),
            "tank": PressureSource(p: "0.1 MPa"),
            "rotor": Inertia(j: "1e-5 kg*m^2"),
            "load": RotationalDamper(d: "0.01 N*m*s/rad"),
            "ground": RotationalFixed,
        },
        connections: [
            ["pump.port", "line.port", "motor.a"],
            ["motor.b", "motor.case", "tank.port"],
            ["motor.shaft", "rotor.flange", "load.a"],
            ["load.b", "ground.flange"],
        ],
        outputs: { "w": "motor.w", "p": "line.p" },
        simulation: (start: 0, stop: 5, output_step: "10 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = run("motor", text);
    let (w, p) = (last(&mem, "w"), last(&mem, "p"));
    let w_exact = 1e-4 / 1.01e-6;
    assert!(rel(w, w_exact) < 1e-7, "motor w = {w}, expected {w_exact}");
    assert!(rel(p - 0.1e6, 0.01 * w_exact / 1e-6) < 1e-7, "motor Δp = {}", p - 0.1e6);
}

/// A valve between fixed pressures (P 10.1 MPa, T 0.1 MPa, A 5.1 MPa, B 2.1 MPa) with spool
/// command `u`: the port flows at `stop`, and the spool's largest position.
fn valve_flows(u: f64, zeta: f64) -> (f64, f64, f64, f64) {
    let text = format!(
        r#"(
        version: 1,
        components: {{
            "cmd": Constant(k: {u}),
            "valve": ProportionalValve4x3(area_max: "2 mm^2", cd: 0.61, density: "850 kg/m^3", zeta: {zeta}),
            "supply": PressureSource(p: "10.1 MPa"),
            "tank": PressureSource(p: "0.1 MPa"),
            "la": PressureSource(p: "5.1 MPa"),
            "lb": PressureSource(p: "2.1 MPa"),
        }},
        connections: [
            ["cmd.y", "valve.u"], ["supply.port", "valve.P"], ["tank.port", "valve.T"],
            ["la.port", "valve.A"], ["lb.port", "valve.B"],
        ],
        outputs: {{ "qp": "valve.P.q", "qa": "valve.A.q", "qb": "valve.B.q", "x": "valve.x" }},
        simulation: (start: 0, stop: 0.2, output_step: "0.1 ms", rtol: 1e-8, atol: 1e-12),
    )"#
    );
    let mem = run("valve", &text);
    let xmax = column(&mem, "x").into_iter().fold(f64::MIN, f64::max);
    (last(&mem, "qp"), last(&mem, "qa"), last(&mem, "qb"), xmax)
}

#[test]
fn proportional_valve_meters_p_to_a_and_b_to_t_for_positive_spool() {
    // Spool settles at u = 0.5: each open edge has 0.5 · 2 mm² = 1 mm², P→A across 5 MPa and
    // B→T across 2 MPa; P→B and A→T are shut (critically centred).
    let (qp, qa, qb, _) = valve_flows(0.5, 0.8);
    let q_pa = orifice_flow(0.61, 1e-6, 850.0, 5e6, 1e4);
    let q_bt = orifice_flow(0.61, 1e-6, 850.0, 2e6, 1e4);
    // Hand values: 0.61e-6 · sqrt(2·5e6/850) = 6.6164e-5, · sqrt(2·2e6/850) = 4.1845e-5 m³/s.
    assert!(rel(q_pa, 6.6164e-5) < 1e-4 && rel(q_bt, 4.1845e-5) < 1e-4, "{q_pa:e} {q_bt:e}");
    assert!(rel(qp, q_pa) < 1e-7, "P.q = {qp:e}, expected {q_pa:e}");
    assert!(rel(-qa, q_pa) < 1e-7, "A.q = {qa:e}, expected −{q_pa:e}");
    assert!(rel(qb, q_bt) < 1e-7, "B.q = {qb:e}, expected {q_bt:e}");
}

#[test]
fn proportional_valve_meters_p_to_b_and_a_to_t_for_negative_spool() {
    // u = −0.5: P→B across 8 MPa, A→T across 5 MPa, each through 1 mm².
    let (qp, qa, qb, _) = valve_flows(-0.5, 0.8);
    let q_pb = orifice_flow(0.61, 1e-6, 850.0, 8e6, 1e4);
    let q_at = orifice_flow(0.61, 1e-6, 850.0, 5e6, 1e4);
    assert!(rel(qp, q_pb) < 1e-7, "P.q = {qp:e}, expected {q_pb:e}");
    assert!(rel(-qb, q_pb) < 1e-7, "B.q = {qb:e}, expected −{q_pb:e}");
    assert!(rel(qa, q_at) < 1e-7, "A.q = {qa:e}, expected {q_at:e}");
}

#[test]
fn proportional_valve_opening_is_limited_at_the_stroke_end() {
    // ζ = 0.5 overshoots a step by exp(−π·ζ/sqrt(1 − ζ²)) = 16.3 %: from 0 to u = 0.9 the spool
    // passes 1.047, the opening is held at the full stroke meanwhile, and it settles at 0.9.
    let (qp, _, _, xmax) = valve_flows(0.9, 0.5);
    let overshoot = (-std::f64::consts::PI * 0.5 / 0.75f64.sqrt()).exp();
    assert!(rel(xmax, 0.9 * (1.0 + overshoot)) < 1e-3, "x max = {xmax}");
    let q_pa = 0.9 * orifice_flow(0.61, 2e-6, 850.0, 5e6, 1e4);
    assert!(rel(qp, q_pa) < 1e-7, "P.q = {qp:e}, expected {q_pa:e}");
}

#[test]
fn line_steady_drop_is_hagen_poiseuille() {
    // 6 L/min through 2 m of 10 mm bore, ν = 4.6e-5 m²/s, ρ = 850 kg/m³ (μ = 0.0391 Pa·s): Re =
    // (q/A)·d/ν = 277, laminar. Hagen–Poiseuille (White, *Fluid Mechanics*, eq. 6.12):
    // Δp = 128·μ·L·q/(π·d⁴) = 31 870 Pa. Everything starts at 10 MPa so that the line's weakly
    // damped water hammer (±1.4 MPa, decaying with R/(2I) = 7.3 /s) stays far from zero pressure.
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "1e-4 m^3/s"),
            "inlet": Volume(volume: "10 cm^3", bulk_modulus: "1.5 GPa", p0: "10 MPa"),
            "line": Line(length: "2 m", diameter: "10 mm", density: "850 kg/m^3", viscosity: "4.6e-5 m^2/s",
                         bulk_modulus: "1.5 GPa", segments: 8, p0: "10 MPa"),
            "tank": PressureSource(p: "10 MPa"),
        },
        connections: [["pump.port", "inlet.port", "line.a"], ["line.b", "tank.port"]],
        outputs: { "p": "inlet.p", "q": "line.b.q" },
        simulation: (start: 0, stop: 5, output_step: "10 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = run("line", text);
    let mu = 850.0 * 4.6e-5;
    let dp = 128.0 * mu * 2.0 * 1e-4 / (std::f64::consts::PI * 0.01f64.powi(4));
    assert!(rel(dp, 31_870.0) < 1e-3, "hand value {dp}");
    let sim = last(&mem, "p") - 10e6;
    assert!(rel(sim, dp) < 1e-5, "line Δp = {sim}, expected {dp}");
    assert!(rel(-last(&mem, "q"), 1e-4) < 1e-6, "line outflow {}", last(&mem, "q"));
}

/// Largest error [s] of `t(p) = V/(q·β)·(F(p) − F(p0))` over the run, with 1 % air at 0.1 MPa,
/// q = 1e-5 m³/s, V = 1e-4 m³, β = 1.5 GPa (see the test below for the law).
fn air_charge_time_error(mem: &kirchhoff::solver::Memory) -> f64 {
    let (vol, q, beta, b) = (1e-4, 1e-5, 1.5e9, 0.01 * 1e5);
    let f = |p: f64| p + beta * p.ln() - (beta + b) * (p + b).ln();
    let p = column(mem, "p");
    mem.t.iter().zip(&p).map(|(&t, &p)| (vol / (q * beta) * (f(p) - f(1e5)) - t).abs()).fold(0.0, f64::max)
}

#[test]
fn cylinder_chamber_with_entrained_air_charges_like_the_volume() {
    // The rod held fixed: chamber 1 (v1 = 1e-4 m³) is a closed volume with the same air.
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "1e-5 m^3/s"),
            "cyl": Cylinder(area: "1e-4 m^2", v1: "1e-4 m^3", v2: "1e-4 m^3", bulk_modulus: "1.5 GPa",
                            air_fraction: 0.01, polytropic: 1, p_atm: "0.1 MPa", p1_0: "0.1 MPa"),
            "tank": PressureSource(p: "0.1 MPa"),
            "wall": Fixed,
        },
        connections: [["pump.port", "cyl.a"], ["cyl.b", "tank.port"], ["cyl.rod", "wall.flange"]],
        outputs: { "p": "cyl.a.p" },
        simulation: (start: 0, stop: 0.1, output_step: "1 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let worst = air_charge_time_error(&run("cylinder air", text));
    // 1e-6 of the run: the cylinder adds the rod and stop states to the error test (2.5e-7 seen).
    assert!(worst < 1e-6 * 0.1, "largest time error {worst:e} s");
}

#[test]
fn volume_with_entrained_air_charges_as_the_isothermal_closed_form() {
    // Entrained air: β_e = β·(1 + a·pa/p)/(1 + a·pa·β/p²) for n = 1 (the usual free-air model,
    // Gholizadeh, Burton & Schoenau, "Fluid bulk modulus: a literature survey", Int. J. Fluid Power
    // 12(3), 2011). A constant inflow q then gives, by partial fractions of ∫ dp/β_e,
    // t(p) = V/(q·β)·(F(p) − F(p0)), F(p) = p + β·ln p − (β + a·pa)·ln(p + a·pa).
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "1e-5 m^3/s"),
            "v": Volume(volume: "1e-4 m^3", bulk_modulus: "1.5 GPa", p0: "0.1 MPa", air_fraction: 0.01,
                        polytropic: 1, p_atm: "0.1 MPa"),
        },
        connections: [["pump.port", "v.port"]],
        outputs: { "p": "v.p" },
        simulation: (start: 0, stop: 0.1, output_step: "1 ms", rtol: 1e-8, atol: 1e-6),
    )"#;
    let worst = air_charge_time_error(&run("air", text));
    assert!(worst < 1e-7 * 0.1, "largest time error {worst:e} s");
}
