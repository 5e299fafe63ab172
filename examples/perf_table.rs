//! The fleet table of docs/PERFORMANCE.md (issue 17): N independent EHAs over 0–2 s, KLU,
//! rtol 1e-6, atol 1e-8, outputs every 1 ms, hand-written (`benches/eha_hand/fleet.rs`) against
//! Kirchhoff (compile + solve of `benches/fleet.rs`'s netlist, in process), with the command steps
//! spread over 0.1–0.11 s or all at 0.1 s. The two are run alternately; times are medians.
//!
//! ```sh
//! cargo run --release --example perf_table -- [--max-n 1000] [--runs 3] [--runs-1000 1] [--stop 2]
//! ```
//!
//! Prints the markdown table with the load average before and after.

#[path = "../benches/eha_hand.rs"]
mod eha_hand;
#[path = "../benches/fleet.rs"]
mod fleet;

use std::time::Instant;

struct Counts {
    steps: i64,
    res: i64,
    jac: i64,
    restarts: usize,
    secs: Vec<f64>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map_or_else(|_| "?".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    let max_n: usize = arg("--max-n").and_then(|s| s.parse().ok()).unwrap_or(1000);
    let runs: usize = arg("--runs").and_then(|s| s.parse().ok()).unwrap_or(3);
    let runs_1000: usize = arg("--runs-1000").and_then(|s| s.parse().ok()).unwrap_or(1);
    let stop: f64 = arg("--stop").and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let (rtol, atol, dt) = (1e-6, 1e-8, 1e-3);
    let load_before = load();
    let mut rows = Vec::new();
    for n in [1usize, 10, 100, 1000].into_iter().filter(|&n| n <= max_n) {
        for spread in [true, false] {
            if n == 1 && !spread {
                continue; // one copy: the same run
            }
            let reps = if n >= 1000 { runs_1000 } else { runs };
            let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet_steps(n, stop, "klu", spread)).unwrap();
            let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
            let mut hand = Counts { steps: 0, res: 0, jac: 0, restarts: 0, secs: Vec::new() };
            let mut kir = Counts { steps: 0, res: 0, jac: 0, restarts: 0, secs: Vec::new() };
            for _ in 0..reps {
                let t = Instant::now();
                let h = eha_hand::fleet::simulate_fleet(
                    eha_hand::Eha::nominal(),
                    n,
                    spread,
                    stop,
                    dt,
                    rtol,
                    atol,
                );
                hand.secs.push(t.elapsed().as_secs_f64());
                (hand.steps, hand.res, hand.jac, hand.restarts) =
                    (h.run.steps, h.run.residual_evals, h.run.jacobian_evals, h.restarts);
                let t = Instant::now();
                let (_, s) = kirchhoff::run_netlist(&nl, &opts).unwrap();
                kir.secs.push(t.elapsed().as_secs_f64());
                let restarts =
                    s.events.iter().map(|e| e.t.to_bits()).collect::<std::collections::BTreeSet<_>>().len();
                (kir.steps, kir.res, kir.jac, kir.restarts) =
                    (s.stats.steps, s.stats.residual_evals, s.stats.jacobian_evals, restarts);
            }
            let (th, tk) = (median(&mut hand.secs), median(&mut kir.secs));
            eprintln!(
                "N = {n} {}: hand {th:.3} s, kirchhoff {tk:.3} s (load {})",
                if spread { "spread" } else { "identical" },
                load()
            );
            rows.push(format!(
                "| {n} | {} | {} / {} | {} / {} / {} | {} | {} / {} / {} | {} | {:.2} |",
                if spread { "spread" } else { "identical" },
                hand.restarts,
                kir.restarts,
                hand.steps,
                hand.res,
                hand.jac,
                secs(th),
                kir.steps,
                kir.res,
                kir.jac,
                secs(tk),
                tk / th
            ));
        }
    }
    println!("Load average (1, 5, 15 min) before: {load_before}; after: {}. Medians of {runs} alternating runs ({runs_1000} at N = 1000).\n", load());
    println!("| N | command steps | restarts (hand / Kirchhoff) | hand-written: steps / residuals / Jacobians | time | Kirchhoff: steps / residuals / Jacobians | time | ratio |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
}

fn secs(s: f64) -> String {
    if s < 1.0 {
        format!("{:.1} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}
