//! The modes of the switching blocks (`Saturation`, `DeadZone`, `Max`, `Min`) are a function of the
//! consistent values: chosen from them at the start, after every event and after every time event,
//! on a boundary in the direction the signal moves, and across several bands at once. Each case of
//! issue 12 (section 1) against its closed form, and random piecewise signals through each block
//! against the block's law evaluated directly on its input column.

mod common;

use common::column;
use kirchhoff::solver::{Memory, Summary};
use proptest::prelude::*;

fn run(name: &str, text: &str) -> (Memory, Summary) {
    kirchhoff::run(name, text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Largest `|sim − exact(t)|` of column `col`.
fn max_error(mem: &Memory, col: &str, exact: impl Fn(f64) -> f64) -> f64 {
    let v = column(mem, col);
    mem.t.iter().zip(&v).map(|(&t, &y)| (y - exact(t)).abs()).fold(0.0, f64::max)
}

fn clamp(u: f64, lo: f64, hi: f64) -> f64 {
    u.max(lo).min(hi)
}

fn dead_zone(u: f64, lo: f64, hi: f64) -> f64 {
    if u > hi {
        u - hi
    } else if u < lo {
        u - lo
    } else {
        0.0
    }
}

#[test]
fn regression_initial_mode_follows_the_initial_state_through_a_sensor() {
    // A 1 F capacitor at 5 V discharging through 1 Ω: v = 5·e^(−t). Saturated at ±1, s = min(v, 1),
    // which leaves the limit at t1 = ln 5; the integral is t up to t1, then
    // ln 5 + ∫ 5·e^(−τ) dτ from t1 = ln 5 + 1 − 5·e^(−t). Before the fix the saturation started
    // inside its band (its input guessed from a zero capacitor current) and passed 5 V through.
    let (mem, sum) = run(
        "sat_init.ron",
        r#"(
            version: 1,
            components: {
                "c": Capacitor(c: 1, v0: 5), "r": Resistor(r: 1), "gnd": Ground,
                "vs": PotentialSensor, "s": Saturation(max: 1, min: -1), "int": Integrator(k: 1),
            },
            connections: [["c.p", "r.p", "vs.port"], ["c.n", "r.n", "gnd.p"], ["vs.y", "s.u"], ["s.y", "int.u"]],
            outputs: { "v": "c.v", "s": "s.y", "i": "int.y" },
            simulation: (stop: 3, output_step: 0.05, rtol: 1e-10, atol: 1e-12),
        )"#,
    );
    let t1 = 5f64.ln();
    assert!(max_error(&mem, "s", |t| clamp(5.0 * (-t).exp(), -1.0, 1.0)) < 1e-8);
    let int = |t: f64| if t < t1 { t } else { t1 + 1.0 - 5.0 * (-t).exp() };
    let e = max_error(&mem, "i", int);
    assert!(e < 1e-8, "integral of the saturated voltage: error {e:e}");
    let leave: Vec<f64> = sum.events.iter().filter(|e| e.event == "leave high").map(|e| e.t).collect();
    assert_eq!(leave.len(), 1, "events: {:?}", sum.events);
    assert!((leave[0] - t1).abs() < 1e-8, "left the limit at {} instead of ln 5", leave[0]);
}

#[test]
fn regression_input_starting_on_a_limit_switches_as_it_moves_off() {
    // u = t from 0: a dead zone [−1, 0] passes u − 0 = t for every t > 0, and max(u, 0) = t.
    // Before the fix both stayed 0 for the whole run (a surface exactly at zero had no side).
    let (mem, _) = run(
        "dz_edge.ron",
        r#"(
            version: 1,
            components: {
                "ramp": LinearTable(times: [0, 2], values: [0, 2]), "dz": DeadZone(min: -1, max: 0),
                "z": Constant(k: 0), "mx": Max, "i1": Integrator, "i2": Integrator,
            },
            connections: [["ramp.y", "dz.u", "mx.u1"], ["z.y", "mx.u2"], ["dz.y", "i1.u"], ["mx.y", "i2.u"]],
            outputs: { "dz": "dz.y", "mx": "mx.y", "i1": "i1.y", "i2": "i2.y" },
            simulation: (stop: 2, output_step: 0.1, rtol: 1e-10, atol: 1e-12),
        )"#,
    );
    assert!(max_error(&mem, "dz", |t| t) < 1e-9);
    assert!(max_error(&mem, "mx", |t| t) < 1e-9);
    // ∫ t dt = t²/2.
    assert!(max_error(&mem, "i1", |t| t * t / 2.0) < 1e-8);
    assert!(max_error(&mem, "i2", |t| t * t / 2.0) < 1e-8);
}

#[test]
fn regression_a_jump_across_the_whole_band_lands_beyond_it() {
    // u = −2 before t = 1 and 3 after: saturated to −1, then 1 (not 3); the dead zone [−1, 1]
    // gives −2 − (−1) = −1, then 3 − 1 = 2 (not 0). ∫ of the saturation: −t, then −1 + (t − 1).
    let (mem, _) = run(
        "jump.ron",
        r#"(
            version: 1,
            components: {
                "tab": Table(times: [0, 1], values: [-2, 3]),
                "s": Saturation(max: 1, min: -1), "dz": DeadZone(max: 1, min: -1),
                "i1": Integrator, "i2": Integrator,
            },
            connections: [["tab.y", "s.u", "dz.u"], ["s.y", "i1.u"], ["dz.y", "i2.u"]],
            outputs: { "s": "s.y", "dz": "dz.y", "i1": "i1.y", "i2": "i2.y" },
            simulation: (stop: 2, output_step: 0.25, rtol: 1e-10, atol: 1e-12),
        )"#,
    );
    // Rows at t = 1 are written before the breakpoint's switch (the value up to that instant).
    assert!(max_error(&mem, "s", |t| if t <= 1.0 { -1.0 } else { 1.0 }) < 1e-9);
    assert!(max_error(&mem, "dz", |t| if t <= 1.0 { -1.0 } else { 2.0 }) < 1e-9);
    assert!(max_error(&mem, "i1", |t| if t <= 1.0 { -t } else { t - 2.0 }) < 1e-8);
    assert!(max_error(&mem, "i2", |t| if t <= 1.0 { -t } else { -1.0 + 2.0 * (t - 1.0) }) < 1e-8);
}

#[test]
fn regression_a_monitored_saturation_is_limited() {
    // A saturation whose output only goes to the results: min(2, 1) = 1 at every time.
    let (mem, _) = run(
        "sat_out.ron",
        r#"(
            version: 1,
            components: { "k": Constant(k: 2), "s": Saturation(max: 1, min: -1), "int": Integrator },
            connections: [["k.y", "s.u", "int.u"]],
            outputs: { "s": "s.y", "i": "int.y" },
            simulation: (stop: 1),
        )"#,
    );
    assert!(max_error(&mem, "s", |_| 1.0) < 1e-12);
    assert!(max_error(&mem, "i", |t| 2.0 * t) < 1e-9);
}

/// A random piecewise signal: a piecewise-linear ramp plus a piecewise-constant jump table, its
/// breakpoints in (0, 2) s and its values often exactly on the blocks' limits (±1, 0).
#[derive(Clone, Debug)]
struct Piecewise {
    ramp: Vec<(f64, f64)>,
    jumps: Vec<(f64, f64)>,
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![Just(-1.0), Just(1.0), Just(0.0), -3.0..3.0f64]
}

fn table() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((0.01..1.99f64, value()), 1..6).prop_map(|mut v| {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-3);
        v
    })
}

fn piecewise() -> impl Strategy<Value = Piecewise> {
    (table(), table()).prop_map(|(ramp, jumps)| Piecewise { ramp, jumps })
}

fn list(v: &[(f64, f64)], f: impl Fn(&(f64, f64)) -> f64) -> String {
    v.iter().map(|p| format!("{:e}", f(p))).collect::<Vec<_>>().join(", ")
}

/// `u = ramp + jumps` through `block` (with a second input `w` for `Max`/`Min`), results every
/// 10 ms: columns `u`, `w` and `y`.
fn through(block: &str, u: &Piecewise, w: &Piecewise) -> Memory {
    let two = block == "Max" || block == "Min";
    let decl = match block {
        "Saturation" | "DeadZone" => format!("{block}(max: 1, min: -1)"),
        _ => block.to_string(),
    };
    let source = |name: &str, p: &Piecewise| {
        format!(
            r#""{name}_r": LinearTable(times: [{}], values: [{}]),
                "{name}_j": Table(times: [{}], values: [{}], before: 0),
                "{name}": Sum(signs: [1, 1]),"#,
            list(&p.ramp, |p| p.0),
            list(&p.ramp, |p| p.1),
            list(&p.jumps, |p| p.0),
            list(&p.jumps, |p| p.1),
        )
    };
    let text = format!(
        r#"(
            version: 1,
            components: {{
                {}
                {}
                "b": {decl},
                "int": Integrator,
            }},
            connections: [
                ["u_r.y", "u.u1"], ["u_j.y", "u.u2"], ["w_r.y", "w.u1"], ["w_j.y", "w.u2"],
                ["u.y", "b.{}"], {} ["b.y", "int.u"],
            ],
            outputs: {{ "u": "u.y", "w": "w.y", "y": "b.y" }},
            simulation: (stop: 2, output_step: "10 ms", rtol: 1e-9, atol: 1e-12, error_control: "states"),
        )"#,
        source("u", u),
        source("w", w),
        if two { "u1" } else { "u" },
        if two { r#"["w.y", "b.u2"],"# } else { "" },
    );
    let (mem, _) = kirchhoff::run("piecewise.ron", &text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    mem
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn switching_blocks_follow_their_law_on_random_piecewise_signals(u in piecewise(), w in piecewise()) {
        for block in ["Saturation", "DeadZone", "Max", "Min"] {
            let mem = through(block, &u, &w);
            let (uc, wc, yc) = (column(&mem, "u"), column(&mem, "w"), column(&mem, "y"));
            for k in 0..mem.t.len() {
                let law = match block {
                    "Saturation" => clamp(uc[k], -1.0, 1.0),
                    "DeadZone" => dead_zone(uc[k], -1.0, 1.0),
                    "Max" => uc[k].max(wc[k]),
                    _ => uc[k].min(wc[k]),
                };
                prop_assert!(
                    (yc[k] - law).abs() <= 1e-9 * (1.0 + law.abs()),
                    "{block}: y = {} but the law gives {law} for u = {}, w = {} at t = {}",
                    yc[k], uc[k], wc[k], mem.t[k]
                );
            }
        }
    }
}

#[test]
fn regression_a_relay_with_hysteresis_is_an_error_not_a_wrong_result() {
    // x' = −y, y = sat(x + 1.5·y) with limits ±1: an algebraic loop through the saturation with
    // three branches (y = −2x inside the band, ±1 outside). From x = 0.3 the inside branch
    // reaches y = −1 at x = 0.5, t = ln(5/3)/2 = 0.2554 s; beyond it neither the inside nor the
    // lower branch holds (only a jump to y = +1 would). Before, the run went on with y = −2x
    // below the lower limit (−1.09 at 0.3 s) and exited 0. Now it stops there with an error.
    let text = r#"(
        version: 1,
        components: { "x": Integrator(k: -1, y0: 0.3), "sum": Sum(signs: [1, 1.5]), "relay": Saturation(max: 1, min: -1) },
        connections: [["x.y", "sum.u1"], ["relay.y", "sum.u2", "x.u"], ["sum.y", "relay.u"]],
        outputs: { "y": "relay.y" },
        simulation: (stop: 2, output_step: 0.05),
    )"#;
    let Err(kirchhoff::RunError::Solve(f)) = kirchhoff::run("relay.ron", text) else {
        panic!("the relay ran to the end")
    };
    let msg = f.error.to_string();
    assert!(msg.contains("Saturation `relay`") && msg.contains("does not settle"), "{msg}");
    let t1 = (5.0f64 / 3.0).ln() / 2.0;
    assert!(
        (f.summary.t_end - t1).abs() < 1e-4,
        "stopped at {} s, the branch ends at {t1} s",
        f.summary.t_end
    );
}
