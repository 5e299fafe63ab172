//! EHA benchmarks: parse, compile and solve of `models/eha.ron` beside the hand-written model, and
//! the solve's scaling with the number of independent EHAs (dense and KLU; N = 1000 only with
//! `KIRCHHOFF_BENCH_FLEET_1000=1`, it takes about 14 minutes).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

#[path = "eha_hand.rs"]
mod eha_hand;
#[path = "fleet.rs"]
mod fleet;

fn nominal(c: &mut Criterion) {
    let text = std::fs::read_to_string("models/eha.ron").expect("run from the repository root");
    let nl = kirchhoff::parse("eha.ron", &text).unwrap();
    let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    let mut g = c.benchmark_group("eha_nominal");
    g.sample_size(10);
    g.bench_function("parse", |b| b.iter(|| kirchhoff::parse("eha.ron", &text).unwrap()));
    g.bench_function("compile", |b| b.iter(|| kirchhoff::compiler::compile(&nl).unwrap()));
    g.bench_function("solve_netlist", |b| {
        b.iter(|| kirchhoff::run_netlist(&nl, &opts).unwrap());
    });
    let mut blind = opts.clone();
    blind.interior_scan = false;
    g.bench_function("solve_netlist_without_interior_scan", |b| {
        b.iter(|| kirchhoff::run_netlist(&nl, &blind).unwrap());
    });
    g.bench_function("solve_hand_written", |b| {
        b.iter(|| eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, 1e-6, 1e-8));
    });
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("eha_fleet_0.15s");
    g.sample_size(10);
    for n in [1usize, 10, 100] {
        for ls in ["dense", "klu"] {
            if ls == "dense" && n > 10 {
                continue; // 3000² dense LU per Jacobian: minutes per solve
            }
            let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet(n, 0.15, ls)).unwrap();
            let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
            g.bench_with_input(BenchmarkId::new(ls, n), &n, |b, _| {
                b.iter(|| kirchhoff::run_netlist(&nl, &opts).unwrap());
            });
        }
    }
    g.finish();
    // N = 1000 takes about 80 s per solve (14 minutes for criterion's ten samples): opt-in.
    if std::env::var_os("KIRCHHOFF_BENCH_FLEET_1000").is_some() {
        let mut g = c.benchmark_group("eha_fleet_0.15s");
        g.sample_size(10);
        let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet(1000, 0.15, "klu")).unwrap();
        let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
        g.bench_with_input(BenchmarkId::new("klu", 1000), &1000, |b, _| {
            b.iter(|| kirchhoff::run_netlist(&nl, &opts).unwrap());
        });
        g.finish();
    }
}

criterion_group!(benches, nominal, scaling);
criterion_main!(benches);
