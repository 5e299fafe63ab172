//! `fmi2FreeInstance` frees everything: the heap does not grow over repeated lifecycles
//! (glibc's allocator statistics), and valgrind finds no definite leak in three of them.
//!
//! A test binary of its own, its two tests run one after the other (`SERIAL`): the heap
//! statistics are the process's, and nothing else may allocate while they are read.

mod harness;

use std::process::Command;
use std::sync::Mutex;

use harness::*;

static SERIAL: Mutex<()> = Mutex::new(());

/// Bytes the program holds from glibc's allocator: small chunks in all arenas and mmapped ones.
fn in_use() -> usize {
    // SAFETY: mallinfo2 (glibc ≥ 2.33) only reads the allocator's counters.
    let m = unsafe { libc::mallinfo2() };
    m.uordblks + m.hblkhd
}

/// glibc's per-thread cache (tcache) keeps freed small chunks and counts them as in use, up to
/// seven per size class: the in-use bytes then grow over the first few dozen cycles without any
/// leak (by 2 kB a cycle here, and valgrind sees nothing). The count is exact without it.
const NO_TCACHE: &str = "glibc.malloc.tcache_count=0";

/// 30 lifecycles of the EHA plant (200 CS steps each): after the 30th the heap holds no more
/// than after the 5th, but for a margin far below what one leaked instance would leave. Runs in
/// a child process of this test binary with glibc's tcache off (`NO_TCACHE`).
#[test]
fn thirty_lifecycles_leave_the_heap_as_it_was() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !std::env::var("GLIBC_TUNABLES").is_ok_and(|t| t.contains(NO_TCACHE)) {
        let out = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "thirty_lifecycles_leave_the_heap_as_it_was", "--nocapture"])
            .env("GLIBC_TUNABLES", NO_TCACHE)
            .output()
            .expect("the test binary runs");
        eprintln!("{}", String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "the leak check (in a child process) failed");
        return;
    }
    let fmu = export("models/eha_plant.ron", "cs").open();
    // What one initialised instance holds: the model twice (the description's and the one it
    // runs), IDA's memory, its vectors and Jacobian.
    let before = in_use();
    let inst = fmu.instantiate("size", CS).unwrap();
    inst.initialise(0.2);
    let footprint = in_use().saturating_sub(before);
    drop(inst);

    let after: Vec<usize> = (0..30)
        .map(|_| {
            eha_cycle(&fmu, 200);
            in_use()
        })
        .collect();
    eprintln!("one initialised instance holds {footprint} B; in use after cycles 1..30: {after:?}");
    // The margin, 1 KiB: for what a library may grow lazily once and keep (a buffer's or a
    // table's capacity) after the fifth cycle; a leak of 41 B a cycle exceeds it over the 25
    // cycles compared, one leaked instance (the footprint) by far.
    let margin = 1024;
    assert!(footprint > 40 * margin, "an instance ({footprint} B) is far larger than the margin");
    assert!(
        after[29] <= after[4] + margin,
        "in use after cycle 30: {} B, after cycle 5: {} B (+{} B)",
        after[29],
        after[4],
        after[29] as i64 - after[4] as i64
    );
}

/// Three lifecycles (the `lifecycle` example) under valgrind's memcheck: no definite leak, no
/// memory error. Skipped, with a note, where valgrind is not installed. The example keeps the
/// library loaded to the end: the runtime's process-wide caches (a `OnceLock` table of unit
/// symbols, 1.5 kB) live in its static memory, and a dlclose before valgrind's report would
/// show them as lost.
#[test]
fn valgrind_finds_no_definite_leak() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if Command::new("valgrind").arg("--version").output().is_err() {
        eprintln!("note: valgrind is not installed: the valgrind part of the leak check is skipped");
        return;
    }
    build();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "--workspace", "--tests", "--examples"])
        .current_dir(workspace())
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the lifecycle example");
    let fmu = export("models/eha_plant.ron", "cs");
    let out = Command::new("valgrind")
        .args(["--leak-check=full", "--errors-for-leak-kinds=definite", "--error-exitcode=9"])
        .arg(release_dir().join("examples/lifecycle"))
        .arg(fmu.root())
        .arg(&fmu.name)
        .output()
        .expect("valgrind runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let summary: Vec<&str> = stderr
        .lines()
        .filter(|l| {
            ["definitely lost", "indirectly lost", "possibly lost", "still reachable", "ERROR SUMMARY"]
                .iter()
                .any(|k| l.contains(k))
        })
        .collect();
    eprintln!("{}\nvalgrind:\n{}", String::from_utf8_lossy(&out.stdout), summary.join("\n"));
    assert_eq!(out.status.code(), Some(0), "valgrind's report:\n{stderr}");
}
