//! Closed-form checks through the whole pipeline: RON text → parse → compile → IDA → results.
//!
//! Every model runs at rtol = 1e-8 (asserted from its settings) with an absolute tolerance well
//! below 1e-10 of the scale of its smallest variable. The error measure is
//! `max_t |sim − exact| / max_t |exact|` ([`common::max_rel_error`]): the largest error relative to
//! the scale of the signal over the run. Each must stay below 1e-6.

mod common;

use std::f64::consts::PI;

use common::{assert_output_grid, column, max_rel_error, repo_path, run};

const LIMIT: f64 = 1e-6;

/// Runs `text`, checks its tolerance settings and output grid, and returns the results.
fn simulate(name: &str, text: &str, atol_max: f64) -> kirchhoff::solver::Memory {
    let nl = kirchhoff::parse(name, text).unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(nl.simulation.rtol, 1e-8, "{name}: closed-form tests run at rtol 1e-8");
    assert!(nl.simulation.atol <= atol_max, "{name}: atol {} > {atol_max}", nl.simulation.atol);
    let mem = run(name, text);
    let s = &nl.simulation;
    assert_output_grid(&mem.t, s.start, s.stop, s.output_step.expect("an output step"));
    mem
}

/// Asserts the error of column `col` against `exact` and reports it.
fn check(mem: &kirchhoff::solver::Memory, model: &str, col: &str, exact: impl Fn(f64) -> f64) -> f64 {
    let e = check_quietly(mem, model, col, exact);
    eprintln!("{model}: `{col}` max relative error {e:.3e}");
    e
}

fn check_quietly(mem: &kirchhoff::solver::Memory, model: &str, col: &str, exact: impl Fn(f64) -> f64) -> f64 {
    let e = max_rel_error(&mem.t, &column(mem, col), exact);
    assert!(e < LIMIT, "{model}: `{col}` max relative error {e:.3e} ≥ {LIMIT:e}");
    e
}

#[test]
fn rc_step_model_file_matches_exponential_charge() {
    let path = repo_path("models/rc.ron");
    let text = std::fs::read_to_string(&path).expect("models/rc.ron");
    let mem = simulate("models/rc.ron", &text, 1e-10);
    assert_eq!(mem.names, ["v"]);
    // τ = R·C = 1 kΩ · 1 mF = 1 s, 10 V step at t = 0.
    check(&mem, "rc.ron", "v", |t| 10.0 * (1.0 - (-t).exp()));
}

#[test]
fn rl_step_current_rises_with_time_constant_l_over_r() {
    let text = r#"(
        version: 1,
        components: {
            "source": VoltageSource(v: "10 V", v_before: "0 V", step_time: "0 s"),
            "r": Resistor(r: "10 Ohm"),
            "l": Inductor(l: "500 mH", i0: "0 A"),
            "gnd": Ground,
        },
        connections: [["source.p", "r.p"], ["r.n", "l.p"], ["l.n", "source.n", "gnd.p"]],
        outputs: { "i": "l.p.i", "vl": "l.p.v" },
        simulation: (start: 0, stop: 0.5, output_step: "1 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = simulate("rl.ron", text, 1e-11);
    // τ = L/R = 0.05 s; i = V/R·(1 − e^(−t/τ)); the inductor voltage is V·e^(−t/τ).
    let tau = 0.5 / 10.0;
    check(&mem, "rl", "i", |t| 1.0 * (1.0 - (-t / tau).exp()));
    check(&mem, "rl", "vl", |t| 10.0 * (-t / tau).exp());
}

#[test]
fn series_rlc_underdamped_step_response() {
    let text = r#"(
        version: 1,
        components: {
            "source": VoltageSource(v: "1 V"),
            "r": Resistor(r: "2 Ohm"),
            "l": Inductor(l: "1 H"),
            "c": Capacitor(c: "10 mF"),
            "gnd": Ground,
        },
        connections: [
            ["source.p", "r.p"],
            ["r.n", "l.p"],
            ["l.n", "c.p"],
            ["c.n", "source.n", "gnd.p"],
        ],
        outputs: { "vc": "c.v", "i": "l.p.i" },
        simulation: (start: 0, stop: 5, output_step: "5 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = simulate("rlc.ron", text, 1e-11);
    // α = R/(2L) = 1 /s, ω0 = 1/√(LC) = 10 rad/s, ω_d = √(ω0² − α²) = √99 rad/s (ζ = 0.1).
    let (v, l, alpha, w0) = (1.0, 1.0, 1.0, 10.0_f64);
    let wd = (w0 * w0 - alpha * alpha).sqrt();
    check(&mem, "rlc", "vc", |t| {
        v * (1.0 - (-alpha * t).exp() * ((wd * t).cos() + alpha / wd * (wd * t).sin()))
    });
    check(&mem, "rlc", "i", |t| v / (l * wd) * (-alpha * t).exp() * (wd * t).sin());
}

#[test]
fn mass_spring_damper_model_file_matches_damped_oscillation() {
    let text = std::fs::read_to_string(repo_path("models/msd.ron")).expect("models/msd.ron");
    let mem = simulate("models/msd.ron", &text, 1e-10);
    assert_eq!(mem.names, ["x", "v"]);
    // m = 1 kg, k = 100 N/m, d = 2 N·s/m: ω_n = 10 rad/s, ζ = 0.1, decay rate 1 /s, ω_d = √99.
    let wd = 99.0_f64.sqrt();
    check(&mem, "msd.ron", "x", |t| 0.1 * (-t).exp() * ((wd * t).cos() + (wd * t).sin() / wd));
    // v = dx/dt = −0.1·e^(−t)·(ω_n²/ω_d)·sin(ω_d t).
    check(&mem, "msd.ron", "v", |t| -0.1 * (-t).exp() * (100.0 / wd) * (wd * t).sin());
}

#[test]
fn inertia_spins_down_on_a_rotational_damper() {
    let text = r#"(
        version: 1,
        components: {
            "wall": RotationalFixed,
            "bearing": RotationalDamper(d: "0.25 N*m*s/rad"),
            "flywheel": Inertia(j: "0.5 kg*m^2", w0: "1000 rpm"),
        },
        connections: [["wall.flange", "bearing.a"], ["bearing.b", "flywheel.flange"]],
        outputs: { "w": "flywheel.w", "phi": "flywheel.phi", "tau": "bearing.b.tau" },
        simulation: (start: 0, stop: 10, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
    )"#;
    let mem = simulate("spin_down.ron", text, 1e-10);
    // ω0 = 1000 rpm = 1000·2π/60 rad/s; ω = ω0·e^(−d t/J), J/d = 2 s; φ = ω0·(J/d)·(1 − e^(−d t/J));
    // the torque into the damper's flange b is d·ω.
    let (w0, j, d) = (1000.0 * 2.0 * PI / 60.0, 0.5, 0.25);
    check(&mem, "spin_down", "w", |t| w0 * (-d * t / j).exp());
    check(&mem, "spin_down", "phi", |t| w0 * j / d * (1.0 - (-d * t / j).exp()));
    check(&mem, "spin_down", "tau", |t| d * w0 * (-d * t / j).exp());
}

/// Regression: `Torque` took a parameter `f` documented as a force. Its parameter and its input
/// are `tau`: a constant torque from the parameter on one inertia, from a signal into `tau` on
/// another, each spinning up as w = tau·t/j, phi = tau·t²/(2j).
#[test]
fn torque_named_tau_spins_up_an_inertia() {
    let text = r#"(
        version: 1,
        components: {
            "motor": Torque(tau: "2 N*m"),
            "rotor": Inertia(j: "0.5 kg*m^2"),
            "level": Constant(k: 3),
            "driven": Torque,
            "wheel": Inertia(j: "1.5 kg*m^2", phi0: "1 rad"),
        },
        connections: [
            ["motor.flange", "rotor.flange"],
            ["level.y", "driven.tau"],
            ["driven.flange", "wheel.flange"],
        ],
        outputs: {
            "w": "rotor.w", "phi": "rotor.phi", "tau": "rotor.flange.tau",
            "w2": "wheel.w", "phi2": "wheel.phi",
        },
        simulation: (start: 0, stop: 2, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
    )"#;
    let mem = simulate("torque.ron", text, 1e-10);
    check(&mem, "torque", "w", |t| 2.0 * t / 0.5);
    check(&mem, "torque", "phi", |t| 2.0 * t * t / (2.0 * 0.5));
    check(&mem, "torque", "tau", |_| 2.0);
    check(&mem, "torque", "w2", |t| 3.0 * t / 1.5);
    check(&mem, "torque", "phi2", |t| 1.0 + 3.0 * t * t / (2.0 * 1.5));
}

#[test]
fn volume_filled_by_constant_flow_rises_linearly() {
    let text = r#"(
        version: 1,
        components: {
            "pump": FlowSource(q: "0.6 l/min"),
            "chamber": Volume(volume: "1 l", bulk_modulus: "15000 bar", p0: "1 bar"),
        },
        connections: [["pump.port", "chamber.port"]],
        outputs: { "p": "chamber.port.p", "q": "chamber.port.q" },
        simulation: (start: 0, stop: 1, output_step: "10 ms", rtol: 1e-8, atol: 1e-16),
    )"#;
    // The smallest variable is the flow, 1e-5 m³/s: atol ≤ 1e-10 of it.
    let mem = simulate("fill.ron", text, 1e-15);
    // q = 0.6 l/min = 1e-5 m³/s, V = 1e-3 m³, β = 1.5e9 Pa: p = p0 + β·q·t/V.
    let (p0, beta, q, v) = (1e5, 1.5e9, 0.6e-3 / 60.0, 1e-3);
    check(&mem, "fill", "p", |t| p0 + beta * q * t / v);
    check(&mem, "fill", "q", |_| q);
}

#[test]
fn volume_drains_through_laminar_orifice_with_time_constant_v_over_beta_g() {
    let text = r#"(
        version: 1,
        components: {
            "chamber": Volume(volume: "1 l", bulk_modulus: 1.5e9, p0: "100 bar"),
            "orifice": LaminarOrifice(g: "1e-12 m^3/(s*Pa)"),
            "tank": PressureSource(p: "1 bar"),
        },
        connections: [["chamber.port", "orifice.a"], ["orifice.b", "tank.port"]],
        outputs: { "p": "chamber.port.p", "q": "orifice.a.q" },
        simulation: (start: 0, stop: 4, output_step: "10 ms", rtol: 1e-8, atol: 1e-18),
    )"#;
    // The flow starts at 1e-5 m³/s and decays to 2e-8 m³/s at the stop: atol ≤ 1e-10 of that.
    let mem = simulate("drain.ron", text, 2e-18);
    // τ = V/(β·G) = 1e-3/(1.5e9·1e-12) = 2/3 s; p − p_tank = (p0 − p_tank)·e^(−t/τ).
    let (p0, pt, g) = (100e5, 1e5, 1e-12);
    let tau = 1e-3 / (1.5e9 * g);
    check(&mem, "drain", "p", |t| pt + (p0 - pt) * (-t / tau).exp());
    // Relative to the excursion p − p_tank alone, not the absolute pressure.
    let excursion: Vec<f64> = column(&mem, "p").iter().map(|p| p - pt).collect();
    let e = max_rel_error(&mem.t, &excursion, |t| (p0 - pt) * (-t / tau).exp());
    eprintln!("drain: `p − p_tank` max relative error {e:.3e}");
    assert!(e < LIMIT, "drain: p − p_tank error {e:.3e}");
    // The orifice flow (a.q, into the orifice from the chamber) is G·(p − p_tank).
    check(&mem, "drain", "q", |t| g * (p0 - pt) * (-t / tau).exp());
}

/// Exact solution of a chain of `n` equal sections with one fixed end and one free end,
/// `u̇_m = rate·(u_{m−1} − 2·u_m + u_{m+1})`, `u_0 = 0` (fixed), `u_{n+1} = u_n` (free), from
/// `u(0) = u0`: the sine series `u_m(t) = Σ_j a_j·e^(−rate·(2 − 2·cos θ_j)·t)·sin(m·θ_j)` with
/// θ_j = (2j − 1)·π/(2n + 1); the sines are orthogonal, so `a_j` is a projection. Index `m` runs
/// from the fixed end.
fn fixed_free_chain(u0: &[f64], rate: f64) -> impl Fn(f64, usize) -> f64 {
    let n = u0.len();
    let modes: Vec<(f64, f64)> = (1..=n)
        .map(|j| {
            let theta = (2 * j - 1) as f64 * PI / (2 * n + 1) as f64;
            let phi = |m: usize| (m as f64 * theta).sin();
            let num: f64 = (1..=n).map(|m| u0[m - 1] * phi(m)).sum();
            let den: f64 = (1..=n).map(|m| phi(m) * phi(m)).sum();
            (theta, num / den)
        })
        .collect();
    move |t, m| {
        modes
            .iter()
            .map(|&(th, a)| a * (-rate * (2.0 - 2.0 * th.cos()) * t).exp() * (m as f64 * th).sin())
            .sum()
    }
}

#[test]
fn sine_series_of_the_chain_starts_at_its_initial_value() {
    // Checks the reference itself: at t = 0 the series reproduces an arbitrary u0.
    let u0 = [0.3, -1.0, 2.5, 0.0, 7.0];
    let u = fixed_free_chain(&u0, 1.0);
    for (m, &want) in u0.iter().enumerate() {
        assert!((u(0.0, m + 1) - want).abs() < 1e-12, "m = {}: {} vs {want}", m + 1, u(0.0, m + 1));
    }
}

#[test]
fn generated_rc_ladder_matches_the_sine_series() {
    use kirchhoff::generate::{rc_ladder, LADDER_C, LADDER_R, LADDER_V};
    // 50 sections: 102 components, 253 unknowns, so the automatic choice is KLU.
    let n = 50;
    let text = rc_ladder(n);
    let mem = simulate("ladder", &text, 1e-12);
    let (_, summary) = kirchhoff::run("ladder", &text).map_err(|e| e.to_string()).unwrap();
    assert_eq!(summary.linear_solver, kirchhoff::solver::LinearSolver::Klu, "{} unknowns", summary.n);
    // u_k = v_k − V, u_k(0) = −V, fixed at the source (k = 0), free after the last capacitor.
    let u = fixed_free_chain(&vec![-LADDER_V; n], 1.0 / (LADDER_R * LADDER_C));
    let worst =
        (1..=n).map(|k| check(&mem, "ladder", &format!("v{k}"), |t| LADDER_V + u(t, k))).fold(0.0, f64::max);
    eprintln!("ladder: worst over {n} capacitor voltages {worst:.3e}");
}

#[test]
fn generated_hydraulic_line_matches_the_sine_series() {
    use kirchhoff::generate::{
        hydraulic_line, Inlet, LINE_BULK_MODULUS, LINE_CONDUCTANCE, LINE_OUTLET_PRESSURE, LINE_VOLUME,
    };
    let (n, q) = (50, 1e-5);
    let text = hydraulic_line(n, Inlet::Flow(q));
    let mem = simulate("line", &text, 1e-15);
    // Steady state: q crosses the N − k + 1 orifices after volume k. u = p − p_ss starts at
    // p_out − p_ss; the outlet end (k = N) is the fixed one, the flow inlet (k = 1) the free one.
    let g = LINE_CONDUCTANCE;
    let p_ss = |k: usize| LINE_OUTLET_PRESSURE + q * (n - k + 1) as f64 / g;
    let u0: Vec<f64> = (1..=n).map(|m| LINE_OUTLET_PRESSURE - p_ss(n + 1 - m)).collect();
    let u = fixed_free_chain(&u0, g * LINE_BULK_MODULUS / LINE_VOLUME);
    let worst = (1..=n)
        .map(|k| check_quietly(&mem, "line", &format!("p{k}"), |t| p_ss(k) + u(t, n + 1 - k)))
        .fold(0.0, f64::max);
    eprintln!("line: worst over {n} volume pressures {worst:.3e}");
}

/// The README says a `LinearTable` ramp needs no special error control. The ramp is 0 until 1 s, up
/// to 2 at 2 s, down to −1 at 4 s, held after; its integral is piecewise quadratic: (t − 1)² on
/// 1–2 s, 1 + 2(t − 2) − 0.75(t − 2)² on 2–4 s, 2 − (t − 4) after; the current it drives through a
/// 0.5 Ω resistor is u/R. With the default error control (`"all"`: IDA's error test on every
/// unknown) the ramp is exact at every output (it is an explicit function of time) and its integral
/// follows the closed form, at the default tolerances and at tight ones; so does the resistor's
/// current at the default tolerances. What is not true: with an `atol` of 1e-10 or below, the
/// current (an algebraic unknown whose rate jumps from 0 to 4 A/s at the first breakpoint) fails
/// IDA's error test at t = 1 s with h at its minimum (IDA_ERR_FAIL, exit 3); the README now says
/// to use `error_control: "states"` there, which the last case checks.
#[test]
fn linear_table_with_the_default_error_control_follows_its_integral() {
    let ramp = |t: f64| match t {
        t if t < 1.0 => 0.0,
        t if t < 2.0 => 2.0 * (t - 1.0),
        t if t < 4.0 => 2.0 - 1.5 * (t - 2.0),
        _ => -1.0,
    };
    let area = |t: f64| match t {
        t if t < 1.0 => 0.0,
        t if t < 2.0 => (t - 1.0).powi(2),
        t if t < 4.0 => 1.0 + 2.0 * (t - 2.0) - 0.75 * (t - 2.0).powi(2),
        _ => 2.0 - (t - 4.0),
    };
    let tight = ", rtol: 1e-10, atol: 1e-12";
    let states = r#", rtol: 1e-10, atol: 1e-12, error_control: "states""#;
    // (drives a resistor, settings, bound on the integral's error: the tolerances' size)
    for (resistor, settings, bound) in
        [(false, "", 5e-8), (false, tight, 1e-10), (true, "", 5e-8), (true, states, 1e-10)]
    {
        let (extra, node, out) = if resistor {
            (
                r#""drive": SignalVoltageSource, "r": Resistor(r: "0.5 Ohm"), "gnd": Ground,"#,
                r#", "drive.v"], ["drive.p", "r.p"], ["r.n", "drive.n", "gnd.p"]"#,
                r#", "i": "r.p.i""#,
            )
        } else {
            ("", "]", "")
        };
        let text = format!(
            r#"(version: 1,
            components: {{ "tab": LinearTable(times: [1, 2, 4], values: [0, 2, -1]), "int": Integrator, {extra} }},
            connections: [["tab.y", "int.u"{node}],
            outputs: {{ "y": "tab.y", "area": "int.y"{out} }},
            simulation: (stop: 5, output_step: "5 ms"{settings}),
        )"#
        );
        let mem = run("ramp.ron", &text);
        assert_output_grid(&mem.t, 0.0, 5.0, 0.005);
        let err = |col: &str, f: &dyn Fn(f64) -> f64| {
            mem.t.iter().zip(column(&mem, col)).map(|(&t, v)| (v - f(t)).abs()).fold(0.0, f64::max)
        };
        let (ey, ea) = (err("y", &ramp), err("area", &area));
        eprintln!("ramp (resistor: {resistor}){settings}: |Δy| {ey:.1e}, |Δarea| {ea:.1e}");
        assert!(ey < 1e-12, "the ramp is exact: {ey:e}");
        assert!(ea < bound, "integral off by {ea:e} (bound {bound:e})");
        if resistor {
            let ei = err("i", &|t| ramp(t) / 0.5);
            assert!(ei < 1e-11, "i = u/R is exact: {ei:e}");
        }
    }
}

/// An inertia on a rotational spring to a wall, released at rest from φ0: J·φ'' = −k·φ, so
/// φ = φ0·cos(ωn·t) with ωn = √(k/J) = √(8/0.02) = 20 rad/s, ω = −φ0·ωn·sin(ωn·t), and the spring's
/// torque into its flange b is k·s = k·φ. A `SpeedSensor` on the flange reads ω and draws no torque
/// (else the frequency would move).
#[test]
fn inertia_on_a_rotational_spring_oscillates_at_sqrt_k_over_j() {
    let text = r#"(
        version: 1,
        components: {
            "wall": RotationalFixed,
            "spring": RotationalSpring(k: "8 N*m/rad", s0: "0.1 rad"),
            "body": Inertia(j: "0.02 kg*m^2", phi0: "0.1 rad"),
            "speed": SpeedSensor,
        },
        connections: [["wall.flange", "spring.a"], ["spring.b", "body.flange", "speed.port"]],
        outputs: { "phi": "body.phi", "s": "spring.s", "w": "body.w", "sensed": "speed.y", "tau": "spring.b.tau" },
        simulation: (start: 0, stop: 1, output_step: "5 ms", rtol: 1e-8, atol: 1e-12),
    )"#;
    let mem = simulate("rotational_spring.ron", text, 1e-10);
    let (phi0, k, j): (f64, f64, f64) = (0.1, 8.0, 0.02);
    let wn = (k / j).sqrt();
    check(&mem, "rotational_spring", "phi", |t| phi0 * (wn * t).cos());
    check(&mem, "rotational_spring", "s", |t| phi0 * (wn * t).cos());
    check(&mem, "rotational_spring", "w", |t| -phi0 * wn * (wn * t).sin());
    check(&mem, "rotational_spring", "sensed", |t| -phi0 * wn * (wn * t).sin());
    check(&mem, "rotational_spring", "tau", |t| k * phi0 * (wn * t).cos());
}

/// Each sensor against the quantity it reads, computed from the circuit's closed form, with the
/// sensors attached (they draw nothing, or the closed forms would not hold):
/// - a 2 kg mass at x0 = 0.1 m, v0 = 0.5 m/s pushed by 3 N: x = x0 + v0·t + F·t²/(2m) (the
///   `PositionSensor`, started at the same x0), v = v0 + F·t/m (the `VelocitySensor`);
/// - a 1 L volume (β = 1 GPa, p0 = 1 bar) filled at 1e-6 m³/s: p = p0 + β·q·t/V (the
///   `PressureSensor`);
/// - the RC charge of models/rc.ron, τ = 1 s: the capacitor's pin at 10·(1 − e^(−t)) V (the
///   `PotentialSensor`), the current from the resistor into it 10 mA·e^(−t) (the `CurrentSensor`
///   in series, p to n, with no voltage drop).
#[test]
fn sensors_read_the_quantities_they_measure() {
    let text = r#"(
        version: 1,
        components: {
            "push": Force(f: "3 N"), "mass": Mass(m: "2 kg", x0: "0.1 m", v0: "0.5 m/s"),
            "pos": PositionSensor(x0: "0.1 m"), "vel": VelocitySensor,
            "fill": FlowSource(q: "1e-6 m^3/s"), "vol": Volume(volume: "1 l", bulk_modulus: "1 GPa", p0: "1 bar"),
            "pres": PressureSensor,
            "source": VoltageSource(v: "10 V", v_before: "0 V", step_time: "0 s"),
            "r": Resistor(r: "1 kOhm"), "c": Capacitor(c: "1 mF"), "gnd": Ground,
            "amps": CurrentSensor, "volts": PotentialSensor,
        },
        connections: [
            ["push.flange", "mass.flange", "pos.flange", "vel.port"],
            ["fill.port", "vol.port", "pres.port"],
            ["source.p", "r.p"], ["r.n", "amps.p"], ["amps.n", "c.p", "volts.port"], ["c.n", "source.n", "gnd.p"],
        ],
        outputs: { "x": "pos.y", "v": "vel.y", "p": "pres.y", "vc": "volts.y", "i": "amps.y" },
        simulation: (start: 0, stop: 3, output_step: "10 ms", rtol: 1e-8, atol: 1e-11),
    )"#;
    let mem = simulate("sensors.ron", text, 1e-10);
    let (x0, v0, f, m) = (0.1, 0.5, 3.0, 2.0);
    check(&mem, "sensors", "x", |t| x0 + v0 * t + f * t * t / (2.0 * m));
    check(&mem, "sensors", "v", |t| v0 + f * t / m);
    let (p0, beta, q, vol) = (1e5, 1e9, 1e-6, 1e-3);
    check(&mem, "sensors", "p", |t| p0 + beta * q * t / vol);
    check(&mem, "sensors", "vc", |t| 10.0 * (1.0 - (-t).exp()));
    check(&mem, "sensors", "i", |t| 10e-3 * (-t).exp());
}
