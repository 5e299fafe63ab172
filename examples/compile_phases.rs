//! Times and memory of the two phases of `kirchhoff check` on one model file: parse (RON to
//! netlist) and compile (netlist to DAE). `cargo run --release --example compile_phases FILE`.
use std::time::Instant;

/// The binary's allocator, so that the phases cost what they cost in `kirchhoff check`.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn rss() -> String {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .filter(|l| l.starts_with("VmRSS") || l.starts_with("VmHWM"))
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() {
    let path = std::env::args().nth(1).expect("usage: compile_phases FILE");
    let t0 = Instant::now();
    let nl = kirchhoff::load(std::path::Path::new(&path)).expect("parse");
    let t1 = Instant::now();
    println!("parse   {:8.1} ms  {}", (t1 - t0).as_secs_f64() * 1e3, rss());
    let dae = kirchhoff::compiler::compile(&nl).expect("compile");
    let t2 = Instant::now();
    println!("compile {:8.1} ms  {}  (n = {})", (t2 - t1).as_secs_f64() * 1e3, rss(), dae.n);
}
