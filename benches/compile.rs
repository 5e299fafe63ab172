//! Scaling of the compiler: `kirchhoff check` (parse + compile) of a generated hydraulic line of N
//! segments (a volume and a laminar orifice per segment, N = 10³, 10⁴, 10⁵) and of an RC ladder,
//! with the peak memory of each size measured in a fresh process.
//!
//! `cargo bench --bench compile`. The peak-memory table is printed first: for each size the bench
//! runs itself again (`KIRCHHOFF_BENCH_CHECK=line:N`), does one check and reports its `VmHWM`.

use std::process::Command;

use criterion::{BenchmarkId, Criterion};

/// The binary's allocator, so that the bench measures what `kirchhoff check` costs.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const LINES: [usize; 3] = [1_000, 10_000, 100_000];
const LADDERS: [usize; 2] = [10_000, 100_000];

fn model(kind: &str, n: usize) -> String {
    match kind {
        "line" => kirchhoff::generate::hydraulic_line(n, Default::default()),
        "ladder" => kirchhoff::generate::rc_ladder(n),
        _ => panic!("unknown model kind `{kind}`"),
    }
}

/// What `kirchhoff check` does: parse, compile. Returns the number of unknowns for IDA.
fn check(text: &str) -> usize {
    let nl = kirchhoff::parse("generated.ron", text).expect("generated models parse");
    kirchhoff::compiler::compile(&nl).expect("generated models compile").n
}

/// `VmHWM` of this process in kB.
fn peak_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn peak_memory_table() {
    let exe = std::env::current_exe().expect("the bench knows its own path");
    println!("peak memory of one check in a fresh process (VmHWM; the model text is included):");
    for (kind, ns) in [("line", &LINES[..]), ("ladder", &LADDERS[..])] {
        for &n in ns {
            let out = Command::new(&exe).env("KIRCHHOFF_BENCH_CHECK", format!("{kind}:{n}")).output();
            match out {
                Ok(o) if o.status.success() => print!("{}", String::from_utf8_lossy(&o.stdout)),
                Ok(o) => println!("  {kind} {n}: failed: {}", String::from_utf8_lossy(&o.stderr)),
                Err(e) => println!("  {kind} {n}: cannot run the bench again: {e}"),
            }
        }
    }
}

fn timings(c: &mut Criterion) {
    let mut g = c.benchmark_group("check");
    g.sample_size(10);
    for (kind, ns) in [("line", &LINES[..]), ("ladder", &LADDERS[..])] {
        for &n in ns {
            let text = model(kind, n);
            g.bench_with_input(BenchmarkId::new(kind, n), &text, |b, t| b.iter(|| check(t)));
        }
    }
    g.finish();
}

fn main() {
    if let Ok(job) = std::env::var("KIRCHHOFF_BENCH_CHECK") {
        let (kind, n) = job.split_once(':').expect("KIND:N");
        let n: usize = n.parse().expect("N is a number");
        let text = model(kind, n);
        let before = peak_kb();
        let unknowns = check(&text);
        println!(
            "  {kind} {n:>7}: {unknowns:>7} unknowns for IDA, peak {:>7} kB (text {} kB, peak before the check {before} kB)",
            peak_kb(),
            text.len() / 1024
        );
        return;
    }
    // Only when benchmarking (`cargo bench`), not when `cargo test --benches` runs the bench once.
    if std::env::args().any(|a| a == "--bench") {
        peak_memory_table();
    }
    let mut c = Criterion::default().configure_from_args();
    timings(&mut c);
    c.final_summary();
}
