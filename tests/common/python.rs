//! The tests' Python: the virtual environment `scripts/setup` creates at `<repo>/.venv` with FMPy,
//! scipy, numpy and pyarrow at pinned versions.
//!
//! A test that needs it fails when it is missing instead of skipping: CI always runs
//! `scripts/setup`, so a missing environment is a broken setup, not an optional feature.

use std::path::PathBuf;
use std::process::Command;

/// `<repo>/.venv/bin/python`, or a panic saying how to create it.
pub fn python() -> PathBuf {
    let p = super::repo_path(".venv/bin/python");
    assert!(
        p.exists(),
        "{} is missing: run scripts/setup: it creates .venv with FMPy and scipy",
        p.display()
    );
    p
}

/// Runs `script` with the environment's Python (`python -c script args…`) and returns its
/// standard output; panics with its standard error when it fails.
pub fn run_python(script: &str, args: &[&str]) -> String {
    let out = Command::new(python()).arg("-c").arg(script).args(args).output().expect("start python");
    assert!(
        out.status.success(),
        "python failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("python printed UTF-8")
}
