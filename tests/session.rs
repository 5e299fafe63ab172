//! The solver's `Session` (what an FMU's Co-Simulation runs) against `simulate` on the same
//! model: the reference is `simulate`'s own rows, an independent use of the run loop.

mod common;

use common::repo_path;
use kirchhoff::solver::{self, Memory, Options, Session};

fn compile(model: &str) -> (kirchhoff::compiler::Dae, Options) {
    let nl = kirchhoff::load(&repo_path(model)).expect("the model parses");
    let dae = kirchhoff::compiler::compile(&nl).expect("the model compiles");
    (dae, Options::new(nl.simulation.clone()))
}

/// A master whose communication step alternates 0.7 ms and 1.3 ms (every second point lands on
/// simulate's 2 ms grid) through the duty cycle, whose check valve opens and closes about 240
/// times: points fall inside stretches where a switch beyond the previous point restarted IDA,
/// so the session serves the points it expected (the last spacing repeated) from IDA's
/// interpolant and the others by Hermite interpolation between the emitted points. Every
/// event of `simulate` happens, and x agrees with simulate's rows to the solution's error
/// (rtol 1e-7 on a 40 mm stroke: 1e-7 m; 7e-15 m was seen, 45 of the points by Hermite).
#[test]
fn irregular_communication_steps_through_the_duty_cycle() {
    let (dae, opts) = compile("models/eha_duty.ron");
    let mut mem = Memory::default();
    let summary = solver::simulate(dae, &opts, &mut mem).expect("simulate runs");
    let (dae, opts) = compile("models/eha_duty.ron");
    let stop = opts.settings.stop;
    let mut s = Session::start(dae, opts, false).expect("the session starts");
    let kx = s.dae().outputs.iter().position(|o| o.name == "x").unwrap();
    let (mut t, mut k, mut worst, mut compared) = (0.0f64, 0usize, 0.0f64, 0usize);
    while t < stop - 1e-12 {
        let h = if k % 2 == 0 { 0.7e-3 } else { 1.3e-3 };
        t = (t + h).min(stop);
        k += 1;
        s.advance(t).expect("the session advances");
        // simulate's row at the same time (its grid is 1 ms).
        let j = mem.t.partition_point(|&tm| tm < t - 1e-9);
        if let Some(&tm) = mem.t.get(j) {
            if (tm - t).abs() < 1e-9 {
                worst = worst.max((mem.rows[j][kx] - s.outputs()[kx]).abs());
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "{compared} common points");
    assert!(worst < 1e-7, "max |Δx| = {worst:e} m");
    assert_eq!(s.events().len(), summary.events.len(), "events: session vs simulate");
}
