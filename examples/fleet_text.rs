//! Prints the fleet benchmark's model of N EHAs (`fleet_text N [klu|dense]`).
#[path = "../benches/fleet.rs"]
mod fleet;
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let ls = std::env::args().nth(2).unwrap_or_else(|| "klu".into());
    print!("{}", fleet::eha_fleet(n, 0.15, &ls));
}
