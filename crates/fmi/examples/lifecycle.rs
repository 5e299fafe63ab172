//! The FMU's whole lifecycle, three times, for a run under valgrind (`tests/leak.rs` starts it):
//! instantiate, initialise, 200 Co-Simulation steps of 1 ms of the EHA plant with U = 10 V
//! (every output read after each), terminate, free.
//!
//! `cargo run --release -p kirchhoff-fmi --example lifecycle -- DIR NAME`, where DIR is an
//! unpacked FMU of `models/eha_plant.ron` (`kirchhoff export-fmu … -o NAME.fmu`, unzipped).

#[path = "../tests/harness/mod.rs"]
mod harness;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(dir), Some(name)) = (args.next(), args.next()) else {
        eprintln!("usage: lifecycle DIR NAME (an unpacked FMU of models/eha_plant.ron)");
        std::process::exit(2);
    };
    let fmu = harness::Fmu::open(std::path::Path::new(&dir), &name);
    for cycle in 0..3 {
        let x = harness::eha_cycle(&fmu, 200);
        println!("cycle {cycle}: x(0.2 s) = {x:.9e} m");
    }
    // The library stays loaded (no dlclose): valgrind's leak report, made at exit, can then name
    // the frames inside it. Every instance is freed by now.
    fmu.keep_loaded();
}
