//! One nominal EHA solve, netlist or hand-written, for instruction counts under callgrind:
//!
//! ```sh
//! cargo build --release --example profile_eha
//! valgrind --tool=callgrind target/release/examples/profile_eha netlist
//! valgrind --tool=callgrind target/release/examples/profile_eha hand
//! ```
//!
//! Both solve 0–2 s with 1 ms outputs kept in memory, as `cargo bench --bench eha` does.
//! `profile_eha ratio N` alternates the two N times and prints the fastest and the median of
//! each and their ratios: on a shared machine the fastest of many alternating runs is the
//! steadiest estimate of the ratio. `profile_eha fleet N [dense|klu]` solves N independent EHAs
//! (`benches/fleet.rs`, 0–0.15 s) once and prints IDA's statistics and the time per step;
//! `profile_eha fleet-hand N` the hand-written fleet of N (`benches/eha_hand/fleet.rs`, KLU) on
//! the same interval.

#[path = "../benches/eha_hand.rs"]
mod eha_hand;
#[path = "../benches/fleet.rs"]
mod fleet;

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
            let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
            let (mem, summary) = kirchhoff::run_netlist(&nl, &opts).unwrap();
            let x = mem.column("x").unwrap();
            println!("netlist: {} steps, x(2 s) = {:.6} mm", summary.stats.steps, x.last().unwrap() * 1e3);
        }
        "ratio" => {
            let n: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(30);
            let text = std::fs::read_to_string("models/eha.ron").expect("run from the repository root");
            let nl = kirchhoff::parse("eha.ron", &text).unwrap();
            let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
            let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for _ in 0..n {
                let t = std::time::Instant::now();
                std::hint::black_box(kirchhoff::run_netlist(&nl, &opts).unwrap());
                a.push(t.elapsed().as_secs_f64());
                let t = std::time::Instant::now();
                std::hint::black_box(eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, 1e-6, 1e-8));
                b.push(t.elapsed().as_secs_f64());
            }
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            let (am, bm) = (a[n / 2], b[n / 2]);
            println!(
                "netlist (parse excluded, compile + solve): fastest {:.2} ms, median {:.2} ms",
                a[0] * 1e3,
                am * 1e3
            );
            println!(
                "hand-written:                               fastest {:.2} ms, median {:.2} ms",
                b[0] * 1e3,
                bm * 1e3
            );
            println!("ratio: fastest {:.3}, median {:.3} ({n} alternating runs each)", a[0] / b[0], am / bm);
        }
        "fleet" => {
            let n: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(10);
            let ls = std::env::args().nth(3).unwrap_or_else(|| "klu".into());
            let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet(n, 0.15, &ls)).unwrap();
            let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
            let t0 = std::time::Instant::now();
            let dae = kirchhoff::compiler::compile(&nl).unwrap();
            let unknowns = dae.n;
            let compiled = t0.elapsed().as_secs_f64();
            let mut mem = kirchhoff::solver::Memory::default();
            let t1 = std::time::Instant::now();
            let s = kirchhoff::solver::simulate(dae, &opts, &mut mem).unwrap();
            let solve = t1.elapsed().as_secs_f64();
            let st = &s.stats;
            println!(
                "fleet N={n} {ls}: {unknowns} unknowns, compile {:.3} s, solve {:.3} s; {} steps, {} residual and {} Jacobian evaluations, {} steps scanned ({} in part); {:.2} µs per step",
                compiled,
                solve,
                st.steps,
                st.residual_evals,
                st.jacobian_evals,
                s.steps_scanned,
                s.steps_scanned_in_part,
                solve / st.steps as f64 * 1e6
            );
        }
        "fleet-hand" => {
            let n: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(10);
            let t = std::time::Instant::now();
            let f =
                eha_hand::fleet::simulate_fleet(eha_hand::Eha::nominal(), n, true, 0.15, 1e-3, 1e-6, 1e-8);
            let solve = t.elapsed().as_secs_f64();
            let r = &f.run;
            println!(
                "hand-written fleet N={n} klu: solve {solve:.3} s; {} steps, {} residual and {} Jacobian evaluations, {} restarts",
                r.steps, r.residual_evals, r.jacobian_evals, f.restarts
            );
        }
        other => {
            eprintln!(
                "usage: profile_eha [netlist|hand|ratio N|fleet N dense|klu|fleet-hand N], not `{other}`"
            );
            std::process::exit(2);
        }
    }
}
