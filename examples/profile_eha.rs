//! One nominal EHA solve, netlist or hand-written, for instruction counts under callgrind:
//!
//! ```sh
//! cargo build --release --example profile_eha
//! valgrind --tool=callgrind target/release/examples/profile_eha netlist
//! valgrind --tool=callgrind target/release/examples/profile_eha hand
//! ```
//!
//! Both solve 0–2 s with 1 ms outputs kept in memory, as `cargo bench --bench eha` does.

#[path = "../benches/eha_hand.rs"]
mod eha_hand;

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "netlist".into());
    match which.as_str() {
        "hand" => {
            let run = eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, 1e-6, 1e-8);
            println!("hand-written: {} steps, x(2 s) = {:.6} mm", run.steps, run.x.last().unwrap() * 1e3);
        }
        "netlist" => {
            let text = std::fs::read_to_string("models/eha.ron").expect("run from the repository root");
            let nl = kirchhoff::parse("eha.ron", &text).unwrap();
            let opts = kirchhoff::options(&nl.simulation);
            let (mem, summary) = kirchhoff::run_netlist(&nl, &opts).unwrap();
            let x = mem.column("x").unwrap();
            println!("netlist: {} steps, x(2 s) = {:.6} mm", summary.stats.steps, x.last().unwrap() * 1e3);
        }
        other => {
            eprintln!("usage: profile_eha [netlist|hand], not `{other}`");
            std::process::exit(2);
        }
    }
}
