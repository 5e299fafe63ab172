//! Full Robertson solve of `idaRoberts_dns.c` (dense solver, user Jacobian,
//! two root functions, outputs at 0.4 ... 4e10) through the wrapper: set-up,
//! integration to 4e10 and tear-down, per iteration.

#[allow(dead_code)]
#[path = "../shared/roberts.rs"]
mod roberts;

use criterion::{black_box, criterion_main, Criterion};

fn full_solve(c: &mut Criterion) {
    let mut g = c.benchmark_group("robertson");
    g.bench_function("dense_full_solve", |b| {
        b.iter(|| {
            let mut ida = roberts::build(roberts::Solver::Dense).unwrap();
            black_box(roberts::run_quiet(&mut ida).unwrap())
        })
    });
    g.bench_function("klu_csr_full_solve", |b| {
        b.iter(|| {
            let mut ida = roberts::build(roberts::Solver::KluCsr).unwrap();
            black_box(roberts::run_quiet(&mut ida).unwrap())
        })
    });
    g.finish();
}

/// The group lives in a private module so the macro's undocumented `pub fn`
/// is not part of the bench crate's public surface.
mod groups {
    use criterion::criterion_group;
    criterion_group!(benches, super::full_solve);
}

criterion_main!(groups::benches);
