//! What Co-Simulation through the C interface costs against `simulate`: the EHA
//! (`models/eha.ron`, controller inside, no inputs) over 0–2 s,
//!
//! - (a) `kirchhoff_solver::simulate` in this process, as `kirchhoff simulate` runs it (the
//!   netlist compiled by kirchhoff-compiler, the 1 ms rows into a `Memory` sink);
//! - (b) the exported CS FMU's shared object, dlopened, through its `fmi2…` functions: 2000
//!   communication steps of 1 ms, each `fmi2DoStep` and `fmi2GetReal` of every output;
//!
//! - (c) what the FMU runs inside `fmi2DoStep`, `kirchhoff_solver::Session` advanced by 1 ms in
//!   this process: (b) − (c) is the C boundary's share, (c) − (a) the session's;
//!
//! back to back, `KIRCHHOFF_BENCH_REPS` times (default 15), and prints the medians and the ratio.
//! The target: a CS step costs no more than 1.2× the same stretch of `simulate`, i.e.
//! (b)'s 2000 steps ≤ 1.2 × (a)'s solve. Also the runtime's size (target < 10 MB).
//!
//! `cargo bench -p kirchhoff-fmi --bench cs_cost`

#[path = "../tests/harness/mod.rs"]
mod harness;

use std::time::{Duration, Instant};

use harness::{CS, OK};

/// One repetition's times.
#[derive(Clone, Copy, Default)]
struct Times {
    /// (a): compiling the parsed netlist, and `simulate` 0–2 s.
    compile: Duration,
    solve: Duration,
    /// (b): fmi2Instantiate to fmi2ExitInitializationMode, the 2000 steps, terminate and free.
    init: Duration,
    steps: Duration,
    end: Duration,
    /// (c): `kirchhoff_solver::Session` in this process, the 2000 advances the FMU makes.
    session: Duration,
    /// IDA's steps in (a) and (c).
    ida_steps: (i64, i64),
}

fn simulate(nl: &kirchhoff_netlist::Netlist, t: &mut Times) -> f64 {
    let t0 = Instant::now();
    let dae = kirchhoff_compiler::compile(nl).expect("eha.ron compiles");
    t.compile = t0.elapsed();
    let opts = kirchhoff_solver::Options::new(nl.simulation.clone());
    let mut memory = kirchhoff_solver::Memory::default();
    let t0 = Instant::now();
    let summary = kirchhoff_solver::simulate(dae, &opts, &mut memory).expect("eha.ron runs");
    t.solve = t0.elapsed();
    t.ida_steps.0 = summary.stats.steps;
    let x = memory.names.iter().position(|n| n == "x").expect("an output x");
    assert_eq!(memory.t.len(), 2001, "rows at every ms");
    memory.rows.last().expect("rows")[x]
}

/// What the FMU does inside `fmi2DoStep`, without the C boundary: the session advanced by 1 ms
/// from the time it reached, 2000 times, its outputs read after each.
fn session(nl: &kirchhoff_netlist::Netlist, t: &mut Times) -> f64 {
    let dae = kirchhoff_compiler::compile(nl).expect("eha.ron compiles");
    let opts = kirchhoff_solver::Options::new(nl.simulation.clone());
    let mut s = kirchhoff_solver::Session::start(dae, opts, false).expect("a session");
    let x = s.dae().outputs.iter().position(|o| o.name == "x").expect("an output x");
    let mut sum = 0.0;
    let t0 = Instant::now();
    for _ in 0..2000 {
        s.advance(s.time() + 1e-3).expect("advance");
        sum += s.outputs()[x];
    }
    t.session = t0.elapsed();
    t.ida_steps.1 = s.stats().steps;
    std::hint::black_box(sum);
    s.outputs()[x]
}

fn co_simulate(fmu: &harness::Fmu, vrs: &[u32], x_vr: u32, t: &mut Times) -> f64 {
    let h = 1e-3;
    let mut out = vec![0.0; vrs.len()];
    let t0 = Instant::now();
    let inst = fmu.instantiate("eha", CS).expect("fmi2Instantiate");
    inst.initialise(2.0);
    t.init = t0.elapsed();
    let t0 = Instant::now();
    for k in 0..2000 {
        assert_eq!(inst.do_step(k as f64 * h, h), OK, "fmi2DoStep {k}");
        assert_eq!(inst.get_real(vrs, &mut out), OK, "fmi2GetReal {k}");
    }
    t.steps = t0.elapsed();
    let x = inst.real(x_vr);
    let t0 = Instant::now();
    assert_eq!(inst.terminate(), OK);
    drop(inst);
    t.end = t0.elapsed();
    x
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    // `cargo test --benches` runs this with `--test`: no measurement then (the tests cover it).
    if std::env::args().any(|a| a == "--test") {
        return;
    }
    let reps: usize = std::env::var("KIRCHHOFF_BENCH_REPS").ok().and_then(|v| v.parse().ok()).unwrap_or(15);
    let fmu = harness::export("models/eha.ron", "cs").open();
    let so = fmu.root.join("binaries/linux64/eha.so");
    let size = std::fs::metadata(&so).expect("the FMU's binary").len();
    let path = harness::workspace().join("models/eha.ron");
    let text = std::fs::read_to_string(&path).expect("models/eha.ron");
    let nl = kirchhoff_netlist::parse("eha.ron", &text, kirchhoff_library::REGISTRY).expect("eha.ron parses");
    let outputs = fmu.outputs();
    let vrs: Vec<u32> = outputs.iter().map(|o| o.1).collect();
    let x_vr = fmu.vr("x");

    // One of each first (page faults, lazy initialisation), then the repetitions, alternating.
    let mut warm = Times::default();
    let (xa, xb) = (simulate(&nl, &mut warm), co_simulate(&fmu, &vrs, x_vr, &mut warm));
    let xc = session(&nl, &mut warm);
    let runs: Vec<Times> = (0..reps)
        .map(|_| {
            let mut t = Times::default();
            simulate(&nl, &mut t);
            co_simulate(&fmu, &vrs, x_vr, &mut t);
            session(&nl, &mut t);
            t
        })
        .collect();
    let m = |f: fn(&Times) -> Duration| median(runs.iter().map(f).collect());
    let (compile, solve, init, steps, end) =
        (m(|t| t.compile), m(|t| t.solve), m(|t| t.init), m(|t| t.steps), m(|t| t.end));
    let session_time = m(|t| t.session);
    let (steps_a, steps_c) = warm.ida_steps;
    let ratio = steps.as_secs_f64() / solve.as_secs_f64();
    let whole = (init + steps + end).as_secs_f64() / (compile + solve).as_secs_f64();

    println!("EHA (models/eha.ron), 0–2 s, {} outputs; medians of {reps} repetitions", outputs.len());
    println!("  x(2 s): simulate {xa:.12e} m, CS FMU {xb:.12e} m (difference {:.1e} m)", (xa - xb).abs());
    assert_eq!(xb, xc, "the FMU is the session behind the C boundary");
    println!("  {:<58} {:>9}", "", "ms");
    println!("  {:<58} {:>9.2}", "(a) compile", ms(compile));
    println!("  {:<58} {:>9.2}", "(a) simulate 0–2 s (1 ms rows, Memory sink)", ms(solve));
    println!("  {:<58} {:>9.2}", "(b) fmi2Instantiate … fmi2ExitInitializationMode", ms(init));
    println!("  {:<58} {:>9.2}", "(b) 2000 × (fmi2DoStep 1 ms + fmi2GetReal of all outputs)", ms(steps));
    println!("  {:<58} {:>9.2}", "(b) fmi2Terminate + fmi2FreeInstance", ms(end));
    println!("  {:<58} {:>9.2}", "(c) Session in-process: 2000 × (advance 1 ms + outputs)", ms(session_time));
    println!("  IDA steps: simulate {steps_a}, session {steps_c}");
    println!("  per 1 ms step: simulate {:.2} µs, CS {:.2} µs", ms(solve) / 2.0, ms(steps) / 2.0);
    println!("  ratio CS steps / simulate: {ratio:.3} (target ≤ 1.2)");
    println!("  ratio CS whole lifecycle / (compile + simulate): {whole:.3}");
    println!("  FMU binary {}: {:.2} MB (target < 10 MB)", so.display(), size as f64 / 1e6);
}
