//! The cost of forward sensitivities: `models/eha.ron` with its own settings, a plain run and a
//! run with the sensitivities to `cylinder.bulk_modulus` and `kp.k`, both with rows every 1 ms.
//!
//! ```sh
//! cargo run --release --example sensitivity_timing [repeats]
//! ```
//!
//! Prints the fastest wall time of each over the repeats (default 5; the fastest is the steadiest
//! estimate on a shared machine), the steps, and how far the sensitivity run's values are from
//! the plain run's rows.

use std::sync::Arc;
use std::time::{Duration, Instant};

use kirchhoff::solver::{self, Memory, Options, Parameter};

fn compile(nl: &kirchhoff::netlist::Netlist, sets: &[(&str, f64)]) -> kirchhoff::compiler::Dae {
    let mut nl = nl.clone();
    for &(p, v) in sets {
        nl.set_parameter_si(p, v).expect("parameter");
    }
    kirchhoff::compiler::compile(&nl).expect("compiles")
}

fn main() {
    let repeats: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let nl = kirchhoff::load(std::path::Path::new("models/eha.ron")).expect("run from the repository root");
    let mut opts = Options::new(nl.simulation.clone());
    let times: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
    opts.sample_times = Some(Arc::from(times));
    let params = [("cylinder.bulk_modulus", 6.5e8), ("kp.k", 7400.0)];
    let (mut plain, mut sens) = (Duration::MAX, Duration::MAX);
    let (mut plain_steps, mut sens_steps) = (0, 0);
    let mut differ = 0.0f64;
    for _ in 0..repeats {
        let dae = compile(&nl, &[]);
        let t0 = Instant::now();
        let mut mem = Memory::default();
        let s = solver::simulate(dae, &opts, &mut mem).expect("plain run");
        plain = plain.min(t0.elapsed());
        plain_steps = s.stats.steps;
        let dae = compile(&nl, &[]);
        let ps: Vec<Parameter> = params
            .iter()
            .map(|&(p, v)| {
                let step = 1e-4 * v;
                let perturbed = [-2.0, -1.0, 1.0, 2.0].map(|o| compile(&nl, &[(p, v + o * step)]));
                Parameter { name: p.into(), value: v, step, perturbed }
            })
            .collect();
        let t0 = Instant::now();
        let r = solver::simulate_sensitivities(dae, ps, &opts).expect("sensitivity run");
        sens = sens.min(t0.elapsed());
        sens_steps = r.summary.stats.steps;
        // The values against the plain run's rows, relative to each output's range.
        let nout = r.outputs.len();
        for o in 0..nout {
            let col: Vec<f64> = mem.rows.iter().map(|row| row[o]).collect();
            let range = col.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
            for (i, v) in col.iter().enumerate() {
                differ = differ.max((r.values[i * nout + o] - v).abs() / range);
            }
        }
    }
    println!("plain run:       {:8.1} ms, {plain_steps} steps", plain.as_secs_f64() * 1e3);
    println!(
        "2 sensitivities: {:8.1} ms, {sens_steps} steps ({:.2}× the plain run)",
        sens.as_secs_f64() * 1e3,
        sens.as_secs_f64() / plain.as_secs_f64()
    );
    println!("values against the plain run's rows: largest difference {differ:e} of an output's range");
}
