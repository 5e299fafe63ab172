//! Forward sensitivities of whole simulations (`kirchhoff_solver::simulate_sensitivities`)
//! against closed forms and against central differences of whole simulations.

use std::sync::Arc;

use kirchhoff::compiler::Dae;
use kirchhoff::netlist::Netlist;
use kirchhoff::solver::{self, Memory, Options, Parameter, Sensitivities};

/// The model `text` with parameters set (SI), compiled.
fn compile_with(name: &str, text: &str, sets: &[(&str, f64)]) -> (Dae, Netlist) {
    let mut nl = kirchhoff::parse(name, text).unwrap_or_else(|d| panic!("{}", d.render()));
    for &(p, v) in sets {
        nl.set_parameter_si(p, v).unwrap_or_else(|d| panic!("{}", d.render()));
    }
    let dae = kirchhoff::compiler::compile(&nl).unwrap_or_else(|d| panic!("{}", d.render()));
    (dae, nl)
}

/// Parameter `path` at `value` (SI) with the difference step `rel·|value|`.
fn parameter(name: &str, text: &str, base: &[(&str, f64)], path: &str, value: f64, rel: f64) -> Parameter {
    let step = rel * value.abs();
    let perturbed = [-2.0, -1.0, 1.0, 2.0].map(|o| {
        let mut sets = base.to_vec();
        sets.retain(|(p, _)| *p != path);
        sets.push((path, value + o * step));
        compile_with(name, text, &sets).0
    });
    Parameter { name: path.to_string(), value, step, perturbed }
}

/// The sensitivity run of `text` (with `base` set) with respect to `params` (path, value), at
/// `times`, with the model's settings and `rtol`, `atol`.
fn sensitivities(
    name: &str,
    text: &str,
    base: &[(&str, f64)],
    params: &[(&str, f64)],
    times: &[f64],
    tol: (f64, f64),
) -> Sensitivities {
    sensitivities_with(name, text, base, params, times, tol, solver::LinearSolver::Auto)
}

/// [`sensitivities`] with the linear solver `ls`.
fn sensitivities_with(
    name: &str,
    text: &str,
    base: &[(&str, f64)],
    params: &[(&str, f64)],
    times: &[f64],
    tol: (f64, f64),
    ls: solver::LinearSolver,
) -> Sensitivities {
    let (dae, nl) = compile_with(name, text, base);
    let mut opts = Options::new(nl.simulation.clone());
    opts.settings.linear_solver = ls;
    opts.settings.rtol = tol.0;
    opts.settings.atol = tol.1;
    opts.sample_times = Some(Arc::from(times));
    let ps = params.iter().map(|&(p, v)| parameter(name, text, base, p, v, 1e-4)).collect();
    solver::simulate_sensitivities(dae, ps, &opts).unwrap_or_else(|f| panic!("{name}: {}", f.error))
}

/// A plain run of `text` with `sets`, its rows at `times`.
fn plain(name: &str, text: &str, sets: &[(&str, f64)], times: &[f64], tol: (f64, f64)) -> Memory {
    plain_run(name, text, sets, times, tol).0
}

/// [`plain`] with the run's summary.
fn plain_run(
    name: &str,
    text: &str,
    sets: &[(&str, f64)],
    times: &[f64],
    tol: (f64, f64),
) -> (Memory, kirchhoff::solver::Summary) {
    let (dae, nl) = compile_with(name, text, sets);
    let mut opts = Options::new(nl.simulation.clone());
    opts.settings.rtol = tol.0;
    opts.settings.atol = tol.1;
    opts.sample_times = Some(Arc::from(times));
    let mut mem = Memory::default();
    let summary = solver::simulate(dae, &opts, &mut mem).unwrap_or_else(|f| panic!("{name}: {}", f.error));
    (mem, summary)
}

/// RC charged from `v0` by a step to V through R: v = V + (v0 − V)·e^{−t/RC}, and the
/// resistor's current i = (V − v0)/R·e^{−t/RC} (an algebraic unknown).
const RC: &str = r#"(
    version: 1,
    components: {
        "source": VoltageSource(v: "10 V", v_before: "0 V", step_time: "0 s"),
        "r":      Resistor(r: "1 kOhm"),
        "c":      Capacitor(c: "1 mF", v0: "0 V"),
        "gnd":    Ground,
    },
    connections: [["source.p", "r.p"], ["r.n", "c.p"], ["c.n", "source.n", "gnd.p"]],
    outputs: { "v": "c.v", "i": "r.i" },
    simulation: (start: 0, stop: 5, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
)"#;

/// Irregular sample times within the RC's run.
const TIMES: [f64; 7] = [0.0, 0.0137, 0.25, 0.5, 1.0, 2.2, 4.75];

/// Largest relative error over the samples, relative to the largest magnitude of the exact
/// values (a pointwise relative error is meaningless where a sensitivity is zero, as at t = 0).
fn rel_error(got: &[f64], exact: &[f64]) -> f64 {
    let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    got.iter().zip(exact).map(|(g, e)| (g - e).abs()).fold(0.0, f64::max) / scale
}

#[test]
fn sample_times_give_rows_at_exactly_those_times_on_the_closed_form() {
    // Closed form: v = 10·(1 − e^{−t/1 s}) (R = 1 kΩ, C = 1 mF).
    let mem = plain("rc", RC, &[], &TIMES, (1e-10, 1e-12));
    assert_eq!(mem.t, TIMES);
    let v = mem.column("v").unwrap();
    let exact: Vec<f64> = TIMES.iter().map(|&t| 10.0 * (1.0 - (-t).exp())).collect();
    let err = rel_error(&v, &exact);
    assert!(err < 1e-8, "v at the sample times: relative error {err:e}");
}

#[test]
fn sample_times_out_of_order_or_outside_the_run_are_an_error() {
    let (dae, nl) = compile_with("rc", RC, &[]);
    let mut opts = Options::new(nl.simulation.clone());
    opts.sample_times = Some(Arc::from(&[0.5, 0.25][..]));
    let e = solver::simulate(dae, &opts, &mut Memory::default()).unwrap_err();
    assert!(e.error.to_string().contains("increase strictly"), "{}", e.error);
    let (dae, _) = compile_with("rc", RC, &[]);
    opts.sample_times = Some(Arc::from(&[0.5, 6.0][..]));
    let e = solver::simulate(dae, &opts, &mut Memory::default()).unwrap_err();
    assert!(e.error.to_string().contains("outside the run"), "{}", e.error);
}

#[test]
fn rc_sensitivities_to_r_c_and_the_source_match_the_closed_form() {
    for ls in [solver::LinearSolver::Dense, solver::LinearSolver::Klu] {
        rc_sensitivities_with(ls);
    }
}

fn rc_sensitivities_with(ls: solver::LinearSolver) {
    let (r, c, v) = (1e3, 1e-3, 10.0);
    let params = [("r.r", r), ("c.c", c), ("source.v", v)];
    let s = sensitivities_with("rc", RC, &[], &params, &TIMES, (1e-10, 1e-12), ls);
    assert_eq!(s.outputs, ["v", "i"]);
    assert_eq!(s.times, TIMES);
    let tau = r * c;
    // Differentiating v = V(1 − e^{−t/RC}) and i = V/R·e^{−t/RC}.
    let e = |t: f64| (-t / tau).exp();
    let exact_v: [Box<dyn Fn(f64) -> f64>; 3] = [
        Box::new(|t| -v * t / (r * r * c) * e(t)),
        Box::new(|t| -v * t / (r * c * c) * e(t)),
        Box::new(|t| 1.0 - e(t)),
    ];
    let exact_i: [Box<dyn Fn(f64) -> f64>; 3] = [
        Box::new(|t| -v / (r * r) * e(t) + v / r * e(t) * t / (r * r * c)),
        Box::new(|t| v / r * e(t) * t / (r * c * c)),
        Box::new(|t| e(t) / r),
    ];
    for k in 0..3 {
        let got: Vec<f64> = (0..TIMES.len()).map(|i| s.get(i, 0, k)).collect();
        let want: Vec<f64> = TIMES.iter().map(|&t| exact_v[k](t)).collect();
        let err = rel_error(&got, &want);
        eprintln!("{ls:?}: dv/dp{k}: relative error {err:e}");
        assert!(err < 1e-6, "dv/dp{k}: relative error {err:e}: {got:?} vs {want:?}");
        // The current right after the step's time event at t = 0 (the first sample is its left
        // value, before the source switched, and is skipped).
        let got: Vec<f64> = (1..TIMES.len()).map(|i| s.get(i, 1, k)).collect();
        let want: Vec<f64> = TIMES[1..].iter().map(|&t| exact_i[k](t)).collect();
        let err = rel_error(&got, &want);
        eprintln!("{ls:?}: di/dp{k}: relative error {err:e}");
        assert!(err < 1e-6, "di/dp{k}: relative error {err:e}: {got:?} vs {want:?}");
    }
}

#[test]
fn a_perturbed_model_with_another_structure_is_an_error_naming_the_parameter() {
    let (dae, nl) = compile_with("rc", RC, &[]);
    let mut opts = Options::new(nl.simulation.clone());
    opts.sample_times = Some(Arc::from(&TIMES[..]));
    let mut p = parameter("rc", RC, &[], "r.r", 1e3, 1e-4);
    p.perturbed[3] = compile_with("ramp_switch", RAMP_SWITCH, &[]).0;
    let e = solver::simulate_sensitivities(dae, vec![p], &opts).unwrap_err();
    let text = e.error.to_string();
    assert!(text.contains("`r.r`") && text.contains("changes the model's structure"), "{text}");
}

#[test]
fn sensitivity_values_are_the_plain_runs_rows() {
    // The sensitivities stay out of IDAS's error test, so the states take the plain run's steps:
    // the values are the rows `simulate` writes at the same sample times.
    let s = sensitivities("rc", RC, &[], &[("r.r", 1e3), ("c.c", 1e-3)], &TIMES, (1e-10, 1e-12));
    let mem = plain("rc", RC, &[], &TIMES, (1e-10, 1e-12));
    let rows: Vec<f64> = mem.rows.concat();
    let worst = s.values.iter().zip(&rows).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert_eq!(s.values, rows, "largest difference {worst:e}");
}

#[test]
fn capacitor_initial_voltage_sensitivity_matches_the_closed_form() {
    // v = V + (v0 − V)·e^{−t/RC} from v0 = 2 V: ∂v/∂v0 = e^{−t/RC} (1 at the start: the state's
    // start value is the parameter), ∂v/∂R = (v0 − V)·t/(R²C)·e^{−t/RC}.
    let (r, c, v, v0) = (1e3, 1e-3, 10.0, 2.0);
    let base = [("c.v0", v0)];
    let s = sensitivities("rc", RC, &base, &[("c.v0", v0), ("r.r", r)], &TIMES, (1e-10, 1e-12));
    let e = |t: f64| (-t / (r * c)).exp();
    let got: Vec<f64> = (0..TIMES.len()).map(|i| s.get(i, 0, 0)).collect();
    let want: Vec<f64> = TIMES.iter().map(|&t| e(t)).collect();
    let err = rel_error(&got, &want);
    eprintln!("dv/dv0: relative error {err:e}");
    assert!(err < 1e-6, "dv/dv0: relative error {err:e}: {got:?} vs {want:?}");
    let got: Vec<f64> = (0..TIMES.len()).map(|i| s.get(i, 0, 1)).collect();
    let want: Vec<f64> = TIMES.iter().map(|&t| (v0 - v) * t / (r * r * c) * e(t)).collect();
    let err = rel_error(&got, &want);
    eprintln!("dv/dR from v0 = 2 V: relative error {err:e}");
    assert!(err < 1e-6, "dv/dR: relative error {err:e}: {got:?} vs {want:?}");
}

/// A switch closed by a state event whose time depends on the parameter: an integrator ramps
/// the control as y = k·t and the switch closes at y = 0.5, τ = 0.5/k, connecting 10 V through
/// R + r_on = 1000.001 Ω to 1 mF. Before τ no current flows (g_off = 0), so v = 0; after it
/// v = V·(1 − e^{−(t − τ)/T}), T = (R + r_on)·C.
const RAMP_SWITCH: &str = r#"(
    version: 1,
    components: {
        "one":  Constant(k: 1),
        "ramp": Integrator(k: 2),
        "src":  VoltageSource(v: "10 V"),
        "sw":   Switch(r_on: "1e-3 Ohm", g_off: "0 S"),
        "r":    Resistor(r: "1 kOhm"),
        "c":    Capacitor(c: "1 mF", v0: "0 V"),
        "gnd":  Ground,
    },
    connections: [
        ["one.y", "ramp.u"], ["ramp.y", "sw.control"],
        ["src.p", "sw.p"], ["sw.n", "r.p"], ["r.n", "c.p"], ["c.n", "src.n", "gnd.p"],
    ],
    outputs: { "v": "c.v" },
    simulation: (start: 0, stop: 3, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
)"#;

#[test]
fn a_switching_time_that_depends_on_the_parameter_makes_the_states_sensitivity_jump() {
    // Differentiating v = V·(1 − e^{−(t − τ)/T}) with τ = 0.5/k: ∂v/∂k = −(V/T)·e^{−(t−τ)/T}·dτ/dk
    // = (V/T)·e^{−(t−τ)/T}·0.5/k² after τ, 0 before. v itself does not depend on k: without the
    // jump s⁺ = s⁻ + (v̇⁻ − v̇⁺)·dτ/dk at the switch, the sensitivity would stay 0 throughout.
    let (k, v, t_c) = (2.0, 10.0, 1000.001 * 1e-3);
    let tau = 0.5 / k;
    let times = [0.1, 0.2, 0.2501, 0.3, 0.5, 1.0, 2.0, 3.0];
    let s = sensitivities("ramp_switch", RAMP_SWITCH, &[], &[("ramp.k", k)], &times, (1e-10, 1e-12));
    let exact = |t: f64| if t < tau { 0.0 } else { v / t_c * (-(t - tau) / t_c).exp() * 0.5 / (k * k) };
    let got: Vec<f64> = (0..times.len()).map(|i| s.get(i, 0, 0)).collect();
    let want: Vec<f64> = times.iter().map(|&t| exact(t)).collect();
    let err = rel_error(&got, &want);
    eprintln!("dv/dk through the switch: relative error {err:e}; {got:?}");
    assert!(err < 1e-6, "dv/dk: relative error {err:e}: {got:?} vs {want:?}");
    // Right after the switch the whole sensitivity is the jump's (1.25 V per unit of k there):
    // without it the error would be 100 %.
    assert!((got[2] - want[2]).abs() < 1e-6 * want[2], "dv/dk at 0.2501 s: {} vs {}", got[2], want[2]);
}

/// The sensitivities of `outputs` of the model file `file` with respect to `params` (path,
/// value in the file, relative difference step) at every 10 ms, at `rtol` (atol 1e-2·rtol),
/// against fourth-order central differences of whole simulations at p ± h, p ± 2h run at rtol
/// 1e-12: per parameter and output, the largest difference relative to the largest magnitude of
/// the differenced sensitivity over the run. The steps were chosen where the differences
/// converge: smaller ones drown in the runs' step-sequence noise (at rtol 1e-10 two runs of
/// nearby parameters differ by ~3e-7 of an output's range), larger ones in truncation (the
/// bulk modulus sets a lightly damped oscillation's frequency, whose phase is strongly
/// nonlinear in it). The values are checked against a plain run's rows too (printed).
fn against_differences(
    file: &str,
    params: &[(&str, f64, f64)],
    outputs: &[&str],
    stop: f64,
    rtol: f64,
) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(common::repo_path(file)).unwrap();
    let times: Vec<f64> = (0..=(stop / 0.01).round() as usize).map(|i| i as f64 * 0.01).collect();
    let tol = (rtol, 1e-2 * rtol);
    let values: Vec<(&str, f64)> = params.iter().map(|&(p, v, _)| (p, v)).collect();
    let s = sensitivities(file, &text, &[], &values, &times, tol);
    // The sensitivities are corrected exactly, outside IDA's iteration and error test: the
    // states take the plain run's steps, and the values are its rows to the bit.
    let (plain_rows, plain_summary) = plain_run(file, &text, &[], &times, tol);
    assert_eq!(s.summary.stats.steps, plain_summary.stats.steps, "{file}: steps differ from the plain run's");
    assert!(s.values == plain_rows.rows.concat(), "{file}: the values are not the plain run's rows");
    let fd_tol = (1e-12, 1e-14);
    let mut report = Vec::new();
    for (k, &(p, v, rel)) in params.iter().enumerate() {
        let h = rel * v;
        let runs: Vec<Memory> = [-2.0, -1.0, 1.0, 2.0]
            .iter()
            .map(|o| plain(file, &text, &[(p, v + o * h)], &times, fd_tol))
            .collect();
        for name in outputs {
            let o = s.outputs.iter().position(|n| n == name).unwrap();
            let c: Vec<Vec<f64>> = runs.iter().map(|m| m.column(name).unwrap()).collect();
            let fd: Vec<f64> = (0..times.len())
                .map(|i| (8.0 * (c[2][i] - c[1][i]) - (c[3][i] - c[0][i])) / (12.0 * h))
                .collect();
            let got: Vec<f64> = (0..times.len()).map(|i| s.get(i, o, k)).collect();
            let err = rel_error(&got, &fd);
            eprintln!(
                "{file} at rtol {rtol:e}: d{name}/d{p}: largest difference {err:e} of the range {:e}",
                fd.iter().fold(0.0f64, |m, v| m.max(v.abs()))
            );
            report.push((format!("d{name}/d{p}"), err));
        }
    }
    report
}

mod common;

/// The EHA's parameters: the bulk modulus (difference step 1e-4 of it) and the position
/// gain (1e-3: at 1e-4 the differences of P1 drown in the runs' noise, 1.2e-3 of the range
/// against 1.2e-4).
const EHA_PARAMS: [(&str, f64, f64); 2] = [("cylinder.bulk_modulus", 6.5e8, 1e-4), ("kp.k", 7400.0, 1e-3)];

#[test]
fn eha_sensitivities_agree_with_differences_of_whole_simulations() {
    // Seen: at rtol 1e-10 1.6e-4 (x and P1, bulk modulus), 8.5e-9 (x, gain), 8.6e-5 (P1, gain);
    // at rtol 1e-12 2.1e-6, 1.5e-9, 1.3e-5: the sensitivities' own integration error, which
    // shrinks with the tolerance (they take the states' steps, outside the error test). The
    // bulk modulus sets the frequency of a lightly damped oscillation, whose phase error grows
    // over the run.
    for (rtol, bound) in [(1e-10, 5e-4), (1e-12, 5e-5)] {
        let report = against_differences("models/eha.ron", &EHA_PARAMS, &["x", "P1"], 2.0, rtol);
        for (what, err) in report {
            assert!(err < bound, "models/eha.ron at rtol {rtol:e}: {what} differs by {err:e} of its range");
        }
    }
}

#[test]
fn eha_duty_cycle_sensitivities_agree_with_differences_through_the_valve_events() {
    // 247 events (check valves opening and closing, the controller saturating, time events).
    // Seen: 3.5e-7, 3.2e-7 (x, P1 to the bulk modulus), 2.5e-7, 6.0e-6 (to the gain).
    let report = against_differences("models/eha_duty.ron", &EHA_PARAMS, &["x", "P1"], 2.5, 1e-10);
    for (what, err) in report {
        assert!(err < 5e-5, "models/eha_duty.ron: {what} differs by {err:e} of its range");
    }
}

#[test]
fn a_time_event_whose_time_is_the_parameter_makes_the_states_sensitivity_jump() {
    // The source steps 0 → V at t_s = 0.5 s: v = V·(1 − e^{−(t − t_s)/RC}) after it, 0 before, so
    // ∂v/∂t_s = −(V/RC)·e^{−(t − t_s)/RC} after t_s (the time event's time differs between the
    // perturbed models: dτ/dp = 1) and 0 before.
    let (ts, v, tau) = (0.5, 10.0, 1.0);
    let base = [("source.step_time", ts)];
    let times = [0.25, 0.5, 0.5001, 0.75, 1.5, 3.0];
    let s = sensitivities("rc", RC, &base, &[("source.step_time", ts)], &times, (1e-10, 1e-12));
    let exact = |t: f64| if t <= ts { 0.0 } else { -v / tau * (-(t - ts) / tau).exp() };
    let got: Vec<f64> = (0..times.len()).map(|i| s.get(i, 0, 0)).collect();
    let want: Vec<f64> = times.iter().map(|&t| exact(t)).collect();
    let err = rel_error(&got, &want);
    eprintln!("dv/dt_s: relative error {err:e}; {got:?}");
    assert!(err < 1e-6, "dv/dt_s: relative error {err:e}: {got:?} vs {want:?}");
}

#[test]
fn an_interrupted_or_ungridded_sensitivity_run_is_an_error() {
    let (dae, nl) = compile_with("rc", RC, &[]);
    let mut opts = Options::new(nl.simulation.clone());
    let p = parameter("rc", RC, &[], "r.r", 1e3, 1e-4);
    let e = solver::simulate_sensitivities(dae, vec![p], &opts).unwrap_err();
    assert!(e.error.to_string().contains("needs the sample times"), "{}", e.error);
    // A run whose interrupt flag is already up ends at its first step, as `simulate` does.
    let (dae, _) = compile_with("rc", RC, &[]);
    opts.sample_times = Some(Arc::from(&TIMES[..]));
    opts.interrupt = Some(Arc::new(std::sync::atomic::AtomicBool::new(true)));
    let p = parameter("rc", RC, &[], "r.r", 1e3, 1e-4);
    let e = solver::simulate_sensitivities(dae, vec![p], &opts).unwrap_err();
    assert!(matches!(e.error, solver::SolveError::Interrupted { .. }), "{}", e.error);
}
