//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kirchhoff::solver::Memory;

pub mod python;

/// Path of a file in the repository.
pub fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Runs model text through the whole pipeline (parse, compile, solve) into memory; panics with the
/// rendered diagnostic or the solver error.
pub fn run(name: &str, text: &str) -> Memory {
    match kirchhoff::run(name, text) {
        Ok((mem, _)) => mem,
        Err(e) => panic!("{name}: {e}"),
    }
}

/// The column `name` of `mem`, or a panic naming the columns there are.
pub fn column(mem: &Memory, name: &str) -> Vec<f64> {
    mem.column(name).unwrap_or_else(|| panic!("no column `{name}` in {:?}", mem.names))
}

/// Largest error of `sim` against `exact(t)` over the run, relative to the largest magnitude of
/// the exact solution over the run: `max_t |sim(t) − exact(t)| / max_t |exact(t)|`.
///
/// This is the error relative to the signal's scale, not pointwise: a pointwise relative error
/// is meaningless where the solution passes through zero (an RC charge at t = 0, an oscillation).
pub fn max_rel_error(t: &[f64], sim: &[f64], exact: impl Fn(f64) -> f64) -> f64 {
    assert_eq!(t.len(), sim.len());
    assert!(!t.is_empty(), "no output rows");
    let scale = t.iter().map(|&t| exact(t).abs()).fold(0.0, f64::max);
    assert!(scale > 0.0, "the exact solution is zero over the whole run");
    t.iter().zip(sim).map(|(&t, &s)| (s - exact(t)).abs()).fold(0.0, f64::max) / scale
}

/// Checks the output times: `start, start + step, …, stop`.
pub fn assert_output_grid(t: &[f64], start: f64, stop: f64, step: f64) {
    let n = ((stop - start) / step).round() as usize + 1;
    assert_eq!(t.len(), n, "expected {n} output rows from {start} to {stop} every {step}");
    for (k, &tk) in t.iter().enumerate() {
        let want = (start + k as f64 * step).min(stop);
        assert!((tk - want).abs() <= 1e-12 * stop.abs().max(1.0), "row {k}: t = {tk}, expected {want}");
    }
}

/// A small deterministic generator (64-bit LCG, Knuth's MMIX constants) so that "random" test
/// points are the same on every run.
pub struct Lcg(u64);

impl Lcg {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Lcg(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407))
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The `kirchhoff` binary run with `args` from the repository root.
pub fn kirchhoff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args(args)
        .current_dir(repo_path(""))
        .output()
        .expect("run kirchhoff")
}

/// [`kirchhoff`], which must succeed (else a panic with its output).
pub fn ok(args: &[&str]) -> Output {
    let out = kirchhoff(args);
    assert!(
        out.status.success(),
        "{args:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A new, empty scratch folder for one test (`tag`: the test file's, `name`: the test's).
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kirchhoff-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as the `&str` a command line takes.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
