//! The mechanical, electrical and signal components of the second library wave against closed
//! forms: friction (stick and slip), transmissions, lags, controllers, limiters and sources.

mod common;

use common::column;
use kirchhoff::solver::{Memory, Summary};

/// Runs model text; panics with the error.
fn run(name: &str, text: &str) -> (Memory, Summary) {
    kirchhoff::run(name, text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The value of column `name` at the output row of time `t` (on the output grid).
fn at(mem: &Memory, name: &str, t: f64) -> f64 {
    let k = mem.t.iter().position(|&x| (x - t).abs() < 1e-9).unwrap_or_else(|| panic!("no row at t = {t}"));
    column(mem, name)[k]
}

/// The events of component `c` named `what`, as times.
fn events(s: &Summary, c: &str, what: &str) -> Vec<f64> {
    s.events.iter().filter(|e| e.component == c && e.event == what).map(|e| e.t).collect()
}

/// A 2 kg mass launched at 1 m/s against Coulomb friction 4 N (static 5 N): constant deceleration
/// coulomb/m = 2 m/s², so it stops at t = m·v0/coulomb = 0.5 s after x = v0²·m/(2·coulomb) = 0.25 m
/// (uniform deceleration, by hand) and stays there: one stick event, none after.
#[test]
fn coulomb_friction_stops_a_sliding_mass_and_holds_it() {
    let text = r#"(
        version: 1,
        components: {
            "ground": Fixed, "f": Friction(coulomb: "4 N", static: "5 N"),
            "mass": Mass(m: "2 kg", v0: "1 m/s"),
        },
        connections: [["ground.flange", "f.a"], ["f.b", "mass.flange"]],
        outputs: { "x": "mass.x", "v": "mass.v" },
        simulation: (start: 0, stop: 2, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("coulomb.ron", text);
    let stick = events(&s, "f", "stick");
    assert_eq!(stick.len(), 1, "{:?}", s.events);
    assert!((stick[0] - 0.5).abs() < 1e-8, "stick at {}", stick[0]);
    assert_eq!(s.events.len(), 1, "no chattering at rest: {:?}", s.events);
    for t in [0.1, 0.3, 0.45] {
        assert!((at(&mem, "v", t) - (1.0 - 2.0 * t)).abs() < 1e-8);
        assert!((at(&mem, "x", t) - (t - t * t)).abs() < 1e-8);
    }
    for t in [0.6, 1.0, 2.0] {
        assert!(at(&mem, "v", t).abs() < 1e-8);
        assert!((at(&mem, "x", t) - 0.25).abs() < 1e-8);
    }
}

/// A 1 kg block pushed by a force ramp F = t N (Ramp of 10 N over 10 s) against static 5 N and
/// Coulomb 3 N: stuck until F reaches static at t = 5 s, then a = (F − coulomb)/m, so
/// v(t) = ∫₅ᵗ (τ − 3) dτ = (t² − 25)/2 − 3·(t − 5) (by hand): v(7) = 6 m/s.
#[test]
fn a_block_under_a_force_ramp_sticks_until_static_then_slides() {
    let text = r#"(
        version: 1,
        components: {
            "ground": Fixed, "f": Friction(coulomb: "3 N", static: "5 N"),
            "mass": Mass(m: "1 kg"), "push": Force, "ramp": Ramp(height: 10, duration: "10 s"),
        },
        connections: [["ground.flange", "f.a"], ["f.b", "mass.flange", "push.flange"], ["ramp.y", "push.f"]],
        outputs: { "x": "mass.x", "v": "mass.v" },
        simulation: (start: 0, stop: 8, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("breakaway.ron", text);
    let slip = events(&s, "f", "slip forward");
    assert_eq!(slip.len(), 1, "{:?}", s.events);
    assert!((slip[0] - 5.0).abs() < 1e-7, "slip at {}", slip[0]);
    for t in [1.0, 4.9] {
        assert_eq!((at(&mem, "v", t), at(&mem, "x", t)), (0.0, 0.0));
    }
    let v = |t: f64| (t * t - 25.0) / 2.0 - 3.0 * (t - 5.0);
    for t in [5.5, 6.0, 7.0, 8.0] {
        assert!((at(&mem, "v", t) - v(t)).abs() < 1e-6, "v({t}) = {}", at(&mem, "v", t));
    }
    assert!((at(&mem, "v", 7.0) - 6.0).abs() < 1e-6);
}

/// A 1 kg mass on a 100 N/m spring released at x = 0.1 m against Coulomb 2 N (static 2.5 N):
/// each half-cycle of π/ω (ω = 10 rad/s) shrinks the amplitude by 2·coulomb/k = 0.04 m around an
/// equilibrium shifted by ±coulomb/k (the textbook Coulomb-damped oscillator): 0.1 → −0.06 → 0.02,
/// where the spring's 2 N is below static and the mass stays. The start exercises the mode choice
/// (at rest, but the holding force 10 N is past static: sliding backward from t = 0), the first
/// stop a reversal at once (stick, then slip forward: the holding force 6 N is past static).
#[test]
fn coulomb_damped_oscillator_loses_two_coulomb_over_k_per_half_cycle_and_sticks() {
    let text = r#"(
        version: 1,
        components: {
            "ground": Fixed, "f": Friction(coulomb: "2 N", static: "2.5 N"),
            "spring": Spring(k: "100 N/m", s0: "0.1 m"), "mass": Mass(m: "1 kg", x0: "0.1 m"),
        },
        connections: [["ground.flange", "f.a", "spring.a"], ["f.b", "mass.flange", "spring.b"]],
        outputs: { "x": "mass.x", "v": "mass.v" },
        simulation: (start: 0, stop: 1, output_step: "1 ms", rtol: 1e-10, atol: 1e-13),
    )"#;
    let (mem, s) = run("oscillator.ron", text);
    let half = std::f64::consts::PI / 10.0;
    let stick = events(&s, "f", "stick");
    assert_eq!(stick.len(), 2, "{:?}", s.events);
    assert!((stick[0] - half).abs() < 1e-7 && (stick[1] - 2.0 * half).abs() < 1e-7, "{stick:?}");
    assert_eq!(events(&s, "f", "slip forward").len(), 1, "{:?}", s.events);
    for t in [0.1, 0.3] {
        assert!((at(&mem, "x", t) - (0.02 + 0.08 * (10.0 * t).cos())).abs() < 1e-7);
    }
    for t in [0.4, 0.6] {
        assert!((at(&mem, "x", t) - (-0.02 - 0.04 * (10.0 * (t - half)).cos())).abs() < 1e-7);
    }
    for t in [0.7, 1.0] {
        assert!((at(&mem, "x", t) - 0.02).abs() < 1e-7 && at(&mem, "v", t).abs() < 1e-7);
    }
}

/// The same stop on a shaft: a 0.5 kg·m² inertia at 3 rad/s against 1.5 N·m stops at
/// t = j·w0/coulomb = 1 s (uniform deceleration).
#[test]
fn rotational_friction_stops_a_spinning_inertia() {
    let text = r#"(
        version: 1,
        components: {
            "ground": RotationalFixed, "f": RotationalFriction(coulomb: "1.5 N*m", static: "2 N*m"),
            "rotor": Inertia(j: "0.5 kg*m^2", w0: "3 rad/s"),
        },
        connections: [["ground.flange", "f.a"], ["f.b", "rotor.flange"]],
        outputs: { "w": "rotor.w" },
        simulation: (start: 0, stop: 2, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("spin.ron", text);
    let stick = events(&s, "f", "stick");
    assert!(stick.len() == 1 && (stick[0] - 1.0).abs() < 1e-8, "{:?}", s.events);
    assert!((at(&mem, "w", 0.5) - 1.5).abs() < 1e-8 && at(&mem, "w", 1.5).abs() < 1e-8);
}

/// A gear of ratio 3 and efficiency 0.9 driven by 1 N·m on `a` into a 1 kg·m² inertia on `b`:
/// the inertia sees ratio·η·τ = 2.7 N·m, so w_b = 2.7·t, w_a = 3·w_b, and the power it receives,
/// 2.7·w_b, is η times the power put in, 1·w_a (the law, by hand).
#[test]
fn gear_scales_speed_and_torque_with_its_efficiency() {
    let text = r#"(
        version: 1,
        components: {
            "motor": Torque(tau: "1 N*m"), "gear": Gear(ratio: 3, efficiency: 0.9),
            "load": Inertia(j: "1 kg*m^2"),
        },
        connections: [["motor.flange", "gear.a"], ["gear.b", "load.flange"]],
        outputs: { "wa": "gear.a.w", "wb": "load.w", "tb": "gear.b.tau" },
        simulation: (start: 0, stop: 1, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, _) = run("gear.ron", text);
    for t in [0.25, 1.0] {
        let (wa, wb, tb) = (at(&mem, "wa", t), at(&mem, "wb", t), at(&mem, "tb", t));
        assert!((wb - 2.7 * t).abs() < 1e-9 && (wa - 3.0 * wb).abs() < 1e-9);
        assert!((-tb * wb - 0.9 * wa).abs() < 1e-8, "power out {} vs η·in {}", -tb * wb, 0.9 * wa);
    }
}

/// A 2 N·m torque on a pinion of radius 0.1 m pushing a 4 kg rack load: force τ/r = 20 N, so
/// v = 5·t and w = v/r = 50·t (the law, by hand).
#[test]
fn rack_and_pinion_moves_at_radius_times_speed() {
    let text = r#"(
        version: 1,
        components: {
            "motor": Torque(tau: "2 N*m"), "rack": RackPinion(radius: "0.1 m"), "load": Mass(m: "4 kg"),
        },
        connections: [["motor.flange", "rack.shaft"], ["rack.flange", "load.flange"]],
        outputs: { "w": "rack.shaft.w", "v": "load.v" },
        simulation: (start: 0, stop: 1, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, _) = run("rack.ron", text);
    for t in [0.3, 1.0] {
        assert!((at(&mem, "v", t) - 5.0 * t).abs() < 1e-9);
        assert!((at(&mem, "w", t) - 50.0 * t).abs() < 1e-8);
    }
}

/// A unit step into FirstOrder(k = 2, t = 0.5 s): y = 2·(1 − e^(−t/0.5)).
#[test]
fn first_order_step_response() {
    let text = r#"(
        version: 1,
        components: { "u": Step(after: 1), "lag": FirstOrder(k: 2, t: "0.5 s") },
        connections: [["u.y", "lag.u"]],
        outputs: { "y": "lag.y" },
        simulation: (start: 0, stop: 3, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, _) = run("lag.ron", text);
    let e = common::max_rel_error(&mem.t, &column(&mem, "y"), |t| 2.0 * (1.0 - (-t / 0.5).exp()));
    assert!(e < 1e-7, "{e}");
}

/// A PI controller with ki/kp = 1/T on the plant 2/(0.5·s + 1) cancels the plant's pole: the loop
/// is kp·k/(T·s) closed, a first-order lag of time constant T/(kp·k) = 0.25 s (by hand), so
/// y = 1 − e^(−4t) and the steady error is zero. Limits wide enough not to act.
#[test]
fn pid_on_a_first_order_plant_has_no_steady_error() {
    let text = r#"(
        version: 1,
        components: {
            "r": Step(after: 1), "err": Sum(signs: [1, -1]),
            "pid": PID(kp: 1, ki: 2, min: -100, max: 100), "plant": FirstOrder(k: 2, t: "0.5 s"),
        },
        connections: [["r.y", "err.u1"], ["plant.y", "err.u2"], ["err.y", "pid.u"], ["pid.y", "plant.u"]],
        outputs: { "y": "plant.y", "c": "pid.y" },
        simulation: (start: 0, stop: 5, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, _) = run("pid.ron", text);
    let e = common::max_rel_error(&mem.t, &column(&mem, "y"), |t| 1.0 - (-4.0 * t).exp());
    assert!(e < 1e-7, "{e}");
    assert!((at(&mem, "y", 5.0) - 1.0).abs() < 1e-8);
}

/// The same loop with the output limited to 0.6: the plant can reach only 2·0.6 = 1.2 > 1, so the
/// loop settles at zero error after a saturated start. While saturated (c = 0.6) the plant is
/// y = 1.2·(1 − e^(−2t)); back-calculation keeps the integral near the limit, so the controller
/// leaves the limit and settles without windup overshoot past 1 + 1e-3.
#[test]
fn pid_saturates_then_settles_without_windup() {
    let text = r#"(
        version: 1,
        components: {
            "r": Step(after: 1), "err": Sum(signs: [1, -1]),
            "pid": PID(kp: 1, ki: 2, min: -0.6, max: 0.6), "plant": FirstOrder(k: 2, t: "0.5 s"),
        },
        connections: [["r.y", "err.u1"], ["plant.y", "err.u2"], ["err.y", "pid.u"], ["pid.y", "plant.u"]],
        outputs: { "y": "plant.y", "c": "pid.y" },
        simulation: (start: 0, stop: 10, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("pid_sat.ron", text);
    assert!(!events(&s, "pid", "leave upper").is_empty(), "{:?}", s.events);
    assert!((at(&mem, "c", 0.1) - 0.6).abs() < 1e-12);
    assert!((at(&mem, "y", 0.1) - 1.2 * (1.0 - (-0.2f64).exp())).abs() < 1e-8);
    let peak = column(&mem, "y").into_iter().fold(f64::MIN, f64::max);
    assert!(peak < 1.0 + 1e-3, "overshoot {peak}");
    assert!((at(&mem, "y", 10.0) - 1.0).abs() < 1e-6);
}

/// A pulse 0 → 1 (t = 0) → 0 (t = 1 s) through RateLimiter(rising 2/s, falling 4/s): y = 2·t
/// while limited (y(0.25) = 0.5, y(0.4) = 0.8), then on the falling edge y = 1 − 4·(t − 1)
/// (y(1.1) = 0.6, y(1.2) = 0.2): the slopes of the limits.
#[test]
fn rate_limiter_follows_its_slopes() {
    let text = r#"(
        version: 1,
        components: {
            "u": Pulse(amplitude: 1, period: "2 s", width: "1 s", count: 1),
            "lim": RateLimiter(rising: 2, falling: 4),
        },
        connections: [["u.y", "lim.u"]],
        outputs: { "y": "lim.y" },
        simulation: (start: 0, stop: 2, output_step: "10 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, _) = run("rate.ron", text);
    for (t, y) in [(0.25, 0.5), (0.4, 0.8), (1.1, 0.6), (1.2, 0.2)] {
        assert!((at(&mem, "y", t) - y).abs() < 1e-8, "y({t}) = {}", at(&mem, "y", t));
    }
}

/// Sine, Ramp and Pulse at chosen times against their definitions.
#[test]
fn sources_have_their_values_at_chosen_times() {
    let text = r#"(
        version: 1,
        components: {
            "sine": Sine(amplitude: 2, frequency: "0.5 Hz", phase: 0.3, offset: 1),
            "ramp": Ramp(height: 3, duration: "2 s", start: "1 s", offset: -1),
            "pulse": Pulse(amplitude: 5, period: "1 s", width: "0.3 s", start: "0.2 s"),
        },
        connections: [],
        outputs: { "s": "sine.y", "r": "ramp.y", "p": "pulse.y" },
        simulation: (start: 0, stop: 4, output_step: "50 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("sources.ron", text);
    let sine = |t: f64| 1.0 + 2.0 * (std::f64::consts::PI * t + 0.3).sin();
    for t in [0.0, 0.7, 2.35] {
        assert!((at(&mem, "s", t) - sine(t)).abs() < 1e-12);
    }
    for (t, r) in [(0.5, -1.0), (2.0, 0.5), (2.5, 1.25), (4.0, 2.0)] {
        assert!((at(&mem, "r", t) - r).abs() < 1e-12, "ramp({t})");
    }
    for (t, p) in [(0.1, 0.0), (0.3, 5.0), (0.6, 0.0), (1.25, 5.0), (3.45, 5.0), (3.55, 0.0)] {
        assert_eq!(at(&mem, "p", t), p, "pulse({t})");
    }
    assert_eq!(events(&s, "ramp", "ramp start"), [1.0]);
    assert_eq!(events(&s, "pulse", "rise").len(), 4);
}

/// A 1 kg mass at 1 m/s into an EndStop of 100 N/m at x_max = 0.1 m (no damping): contact at
/// t = 0.1 s, half a period of ω = 10 rad/s in contact, x = 0.1 + 0.1·sin(10·(t − 0.1)) (the
/// mass-spring solution), release at t = 0.1 + π/10 with v = −1 m/s, then free flight back.
#[test]
fn end_stop_bounces_a_mass_elastically() {
    let text = r#"(
        version: 1,
        components: {
            "ground": Fixed, "stop": EndStop(x_min: "-1 m", x_max: "0.1 m", stiffness: "100 N/m", damping: 0),
            "mass": Mass(m: "1 kg", v0: "1 m/s"),
        },
        connections: [["ground.flange", "stop.a"], ["stop.b", "mass.flange"]],
        outputs: { "x": "mass.x", "v": "mass.v" },
        simulation: (start: 0, stop: 0.8, output_step: "1 ms", rtol: 1e-10, atol: 1e-13),
    )"#;
    let (mem, s) = run("bounce.ron", text);
    let release = 0.1 + std::f64::consts::PI / 10.0;
    assert_eq!(events(&s, "stop", "upper contact").len(), 1, "{:?}", s.events);
    let r = events(&s, "stop", "upper release");
    assert!(r.len() == 1 && (r[0] - release).abs() < 1e-7, "{:?}", s.events);
    for t in [0.05f64, 0.2, 0.35] {
        let x = if t < 0.1 { t } else { 0.1 + 0.1 * (10.0 * (t - 0.1)).sin() };
        assert!((at(&mem, "x", t) - x).abs() < 1e-7, "x({t})");
    }
    assert!((at(&mem, "x", 0.8) - (0.1 - (0.8 - release))).abs() < 1e-7);
    assert!((at(&mem, "v", 0.8) + 1.0).abs() < 1e-7);
}

/// A half-wave rectifier: a 10 V, 1 Hz sine through a Diode (r_on 0.1 Ω, g_off 1e-6 S, knee
/// 0.7 V) into 100 Ω. Solving the two linear laws by hand: conducting,
/// i = (V − 0.7 + g_off·0.7·r_on)/(r_on + 100); blocking, i = g_off·V/(1 + 100·g_off). The diode
/// turns on where the blocking drop reaches the knee: V = 0.7·(1 + 100·g_off).
#[test]
fn diode_rectifies_a_sine_into_a_resistor() {
    let text = r#"(
        version: 1,
        components: {
            "sine": Sine(amplitude: 10, frequency: "1 Hz"), "src": SignalVoltageSource,
            "d": Diode(r_on: "0.1 Ohm", g_off: "1e-6 S", v_forward: "0.7 V"), "r": Resistor(r: "100 Ohm"),
            "gnd": Ground,
        },
        connections: [["sine.y", "src.v"], ["src.p", "d.p"], ["d.n", "r.p"], ["r.n", "src.n", "gnd.p"]],
        outputs: { "i": "d.i" },
        // atol 1e-9: a model without states starts with the algebraic unknowns' derivatives at 0,
        // and IDA's first error test at atol 1e-12 cannot pass with d.n.v moving at 6e-3 V/s.
        simulation: (start: 0, stop: 1, output_step: "5 ms", rtol: 1e-9, atol: 1e-9),
    )"#;
    let (mem, s) = run("rectifier.ron", text);
    let (ron, goff, vf) = (0.1, 1e-6, 0.7);
    let v = |t: f64| 10.0 * (std::f64::consts::TAU * t).sin();
    assert!((at(&mem, "i", 0.25) - (10.0 - vf + goff * vf * ron) / (ron + 100.0)).abs() < 1e-9);
    assert!((at(&mem, "i", 0.75) - goff * v(0.75) / (1.0 + 100.0 * goff)).abs() < 1e-12);
    let on = events(&s, "d", "on");
    let t_on = (vf * (1.0 + 100.0 * goff) / 10.0).asin() / std::f64::consts::TAU;
    assert!(on.len() == 1 && (on[0] - t_on).abs() < 1e-8, "{on:?} vs {t_on}");
    assert_eq!(events(&s, "d", "off").len(), 1);
}

/// A switch driven by a pulse (closed on [0, 0.5) s of each second) between 10 V and 10 Ω:
/// closed, i = 10/(10 + r_on); open, i = 10·g_off/(1 + 10·g_off) (the two linear laws, by hand).
#[test]
fn switch_follows_its_control_signal() {
    let text = r#"(
        version: 1,
        components: {
            "ctl": Pulse(amplitude: 1, period: "1 s", width: "0.5 s"), "src": VoltageSource(v: "10 V"),
            "sw": Switch(r_on: "0.01 Ohm", g_off: "1e-6 S"), "r": Resistor(r: "10 Ohm"), "gnd": Ground,
        },
        connections: [["ctl.y", "sw.control"], ["src.p", "sw.p"], ["sw.n", "r.p"], ["r.n", "src.n", "gnd.p"]],
        outputs: { "i": "sw.i" },
        simulation: (start: 0, stop: 2, output_step: "50 ms", rtol: 1e-9, atol: 1e-12),
    )"#;
    let (mem, s) = run("switch.ron", text);
    let (closed, open) = (10.0 / 10.01, 10.0 * 1e-6 / (1.0 + 10.0 * 1e-6));
    for (t, i) in [(0.25, closed), (0.75, open), (1.25, closed), (1.75, open)] {
        assert!((at(&mem, "i", t) - i).abs() < 1e-10, "i({t}) = {}", at(&mem, "i", t));
    }
    assert_eq!(events(&s, "sw", "open").len(), 2, "{:?}", s.events);
}
