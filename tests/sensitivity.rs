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
    let (dae, nl) = compile_with(name, text, base);
    let mut opts = Options::new(nl.simulation.clone());
    opts.settings.rtol = tol.0;
    opts.settings.atol = tol.1;
    opts.sample_times = Some(Arc::from(times));
    let ps = params.iter().map(|&(p, v)| parameter(name, text, base, p, v, 1e-4)).collect();
    solver::simulate_sensitivities(dae, ps, &opts).unwrap_or_else(|f| panic!("{name}: {}", f.error))
}

/// A plain run of `text` with `sets`, its rows at `times`.
fn plain(name: &str, text: &str, sets: &[(&str, f64)], times: &[f64], tol: (f64, f64)) -> Memory {
    let (dae, nl) = compile_with(name, text, sets);
    let mut opts = Options::new(nl.simulation.clone());
    opts.settings.rtol = tol.0;
    opts.settings.atol = tol.1;
    opts.sample_times = Some(Arc::from(times));
    let mut mem = Memory::default();
    solver::simulate(dae, &opts, &mut mem).unwrap_or_else(|f| panic!("{name}: {}", f.error));
    mem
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
    let (r, c, v) = (1e3, 1e-3, 10.0);
    let s = sensitivities("rc", RC, &[], &[("r.r", r), ("c.c", c), ("source.v", v)], &TIMES, (1e-10, 1e-12));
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
        eprintln!("dv/dp{k}: relative error {err:e}");
        assert!(err < 1e-6, "dv/dp{k}: relative error {err:e}: {got:?} vs {want:?}");
        // The current right after the step's time event at t = 0 (the first sample is its left
        // value, before the source switched, and is skipped).
        let got: Vec<f64> = (1..TIMES.len()).map(|i| s.get(i, 1, k)).collect();
        let want: Vec<f64> = TIMES[1..].iter().map(|&t| exact_i[k](t)).collect();
        let err = rel_error(&got, &want);
        eprintln!("di/dp{k}: relative error {err:e}");
        assert!(err < 1e-6, "di/dp{k}: relative error {err:e}: {got:?} vs {want:?}");
    }
}
