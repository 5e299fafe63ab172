//! `kirchhoff sweep` and `sweep-merge` run as a user runs them: the real binary on the real model
//! files, its summary read back as CSV (and as Parquet by pyarrow), its numbers set against closed
//! forms of the RC circuit `models/rc.ron` (a 10 V step into R = 1 kΩ, C = 1 mF, 0 to 5 s, every
//! 10 ms): v(t) = 10·(1 − e^(−t/RC)).

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::python::run_python;
use common::{kirchhoff, ok, repo_path, s, scratch};

/// `summary.csv` as rows of `column → text`, and the header in order.
fn summary(dir: &Path) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let mut r = csv::Reader::from_path(dir.join("summary.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect())
        .collect();
    (header, rows)
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row.get(col).unwrap_or_else(|| panic!("no column `{col}` in {row:?}")).parse().unwrap()
}

/// The exact RC response's final value at t = 5 s and its 10–90 % rise time, measured as
/// `step_metrics` does: normalised by the value at 5 s, not by the asymptote 10 V (the
/// responses that get one have settled to within 1.5 % of it).
fn rc_exact(r: f64, c: f64) -> (f64, f64) {
    let tau = r * c;
    let f = 1.0 - (-5.0 / tau).exp();
    let at = |level: f64| -tau * (1.0 - level * f).ln();
    (10.0 * f, at(0.9) - at(0.1))
}

#[test]
fn a_grid_of_r_and_c_gives_the_closed_form_in_every_case() {
    let dir = scratch("sweep", "grid");
    ok(&[
        "sweep",
        "models/rc.ron",
        "--vary",
        "r.r=0.5..2:4 kOhm",
        "--vary",
        "c.c=1,2 mF",
        "-o",
        s(&dir),
        "-q",
    ]);
    let (header, rows) = summary(&dir);
    assert_eq!(rows.len(), 8);
    for col in ["case", "r.r", "c.c", "status", "error", "steps", "wall_s", "v.final", "v.rise_time"] {
        assert!(header.iter().any(|h| h == col), "no `{col}` in {header:?}");
    }
    // The grid: linspace(500, 2000, 4) Ω crossed with [1, 2] mF, the last --vary fastest.
    let want_r = [500.0, 500.0, 1000.0, 1000.0, 1500.0, 1500.0, 2000.0, 2000.0];
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(num(row, "case"), k as f64);
        assert_eq!(num(row, "r.r"), want_r[k]);
        assert_eq!(num(row, "c.c"), [1e-3, 2e-3][k % 2]);
        assert_eq!(row["status"], "ok");
        let (final_value, rise) = rc_exact(want_r[k], [1e-3, 2e-3][k % 2]);
        // rtol 1e-8 in the model; the rise time is interpolated linearly between 10 ms rows,
        // which is off by at most h²/(8τ) ≈ 2.5e-5 s for τ ≥ 0.5 s.
        assert!((num(row, "v.final") - final_value).abs() < 1e-6, "{row:?}: v(5 s) = {final_value}");
        // Step metrics only for a response that has settled (`looks_like_step`, as `compare`
        // decides): over the last 10 % of the run, 4.5–5 s, within 2 % of the step of v(5 s).
        // From the closed form that drift is (e^(−4.5/τ) − e^(−5/τ)) / (1 − e^(−5/τ)): 0.0146 at
        // τ = 1.5 s (a step), 0.0254 at τ = 2 s (still charging: no rise time given).
        let tau = want_r[k] * [1e-3, 2e-3][k % 2];
        let drift = ((-4.5 / tau).exp() - (-5.0 / tau).exp()) / (1.0 - (-5.0 / tau).exp());
        if drift <= 0.02 {
            assert!((num(row, "v.rise_time") - rise).abs() < 1e-4, "{row:?}: rise {rise}");
        } else {
            assert_eq!(row["v.rise_time"], "", "τ = {tau} s has not settled: {row:?}");
        }
        assert_eq!(num(row, "v.max"), num(row, "v.final"), "a charging capacitor peaks at the end");
        assert_eq!(num(row, "v.min"), 0.0);
        assert!(dir.join(format!("cases/{k:05}.parquet")).is_file());
    }
}

#[test]
fn a_csv_case_is_byte_for_byte_simulate_with_the_same_set() {
    let dir = scratch("sweep", "bytes");
    ok(&[
        "sweep",
        "models/eha.ron",
        "--vary",
        "cylinder.bulk_modulus=5e8,6.5e8 Pa",
        "--vary",
        "pump.k_internal=1e-13,3e-13",
        "--format",
        "csv",
        "--stop",
        "0.5",
        "-o",
        s(&dir),
        "-q",
    ]);
    // Case 1: the first bulk modulus with the second leakage coefficient.
    let single = dir.join("single.csv");
    ok(&[
        "simulate",
        "models/eha.ron",
        "--stop",
        "0.5",
        "--set",
        "cylinder.bulk_modulus=5e8 Pa",
        "--set",
        "pump.k_internal=3e-13",
        "-o",
        s(&single),
        "-q",
    ]);
    let case = std::fs::read(dir.join("cases/00001.csv")).unwrap();
    assert!(case == std::fs::read(&single).unwrap(), "case 1 differs from simulate --set");
    let other = std::fs::read(dir.join("cases/00000.csv")).unwrap();
    assert!(case != other, "the parameters changed nothing");
}

#[test]
fn three_shards_merged_are_the_unsharded_study() {
    let root = scratch("sweep", "shards");
    let args = |out: &Path, shard: Option<&str>| {
        let mut a: Vec<String> = [
            "sweep",
            "models/rc.ron",
            "--vary",
            "r.r=uniform(500,2000)",
            "--vary",
            "c.c=normal(1e-3,1e-4)",
            "--method",
            "lhs",
            "--samples",
            "10",
            "--seed",
            "7",
            "--stop",
            "1",
            "-q",
            "-o",
        ]
        .map(String::from)
        .to_vec();
        a.push(s(out).into());
        if let Some(sh) = shard {
            a.extend(["--shard".to_string(), sh.to_string()]);
        }
        a
    };
    let run = |out: &Path, shard: Option<&str>| {
        let a = args(out, shard);
        ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    };
    run(&root.join("all"), None);
    let shards: Vec<PathBuf> = (0..3).map(|k| root.join(format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        run(d, Some(&format!("{k}/3")));
        // Shard k holds the cases i with i mod 3 = k.
        let (_, rows) = summary(d);
        assert!(rows.iter().all(|r| num(r, "case") as usize % 3 == k), "{rows:?}");
    }
    let merged = root.join("merged");
    let mut m = vec!["sweep-merge", "-q", "-o", s(&merged)];
    m.extend(shards.iter().map(|d| s(d)));
    ok(&m);
    let (h1, all) = summary(&root.join("all"));
    let (h2, got) = summary(&merged);
    assert_eq!(h1, h2);
    assert_eq!(all.len(), 10);
    // Every column but the wall times, which are measured anew in every run.
    for (a, b) in all.iter().zip(&got) {
        for c in h1.iter().filter(|c| !c.ends_with("_s")) {
            assert_eq!(a[c], b[c], "column {c}");
        }
    }
    assert!(merged.join("cases/00009.parquet").is_file());
    // A shard of another study is refused, naming what differs.
    let other = root.join("other");
    ok(&["sweep", "models/rc.ron", "--vary", "r.r=1,2", "--stop", "1", "-q", "-o", s(&other)]);
    let out = kirchhoff(&["sweep-merge", "-o", s(&root.join("bad")), s(&shards[0]), s(&other)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not shards of one study"));
}

#[test]
fn lhs_puts_exactly_one_case_in_each_stratum() {
    let dir = scratch("sweep", "lhs");
    ok(&[
        "sweep",
        "models/rc.ron",
        "--vary",
        "r.r=uniform(1,2) kOhm",
        "--method",
        "lhs",
        "--samples",
        "20",
        "--seed",
        "3",
        "--stop",
        "0.1",
        "-q",
        "-o",
        s(&dir),
    ]);
    let (_, rows) = summary(&dir);
    // Strata of [1000, 2000) Ω, 50 Ω wide: each holds one case.
    let mut count = [0; 20];
    for r in &rows {
        count[((num(r, "r.r") - 1000.0) / 50.0) as usize] += 1;
    }
    assert_eq!(count, [1; 20]);
    // The same definition gives the same cases; another seed others.
    let again = scratch("sweep", "lhs-again");
    ok(&[
        "sweep",
        "models/rc.ron",
        "--vary",
        "r.r=uniform(1,2) kOhm",
        "--method",
        "lhs",
        "--samples",
        "20",
        "--seed",
        "3",
        "--stop",
        "0.1",
        "-q",
        "-o",
        s(&again),
    ]);
    let r1: Vec<String> = rows.iter().map(|r| r["r.r"].clone()).collect();
    let r2: Vec<String> = summary(&again).1.iter().map(|r| r["r.r"].clone()).collect();
    assert_eq!(r1, r2);
}

#[test]
fn pyarrow_reads_the_summary_and_a_case() {
    let dir = scratch("sweep", "pyarrow");
    ok(&["sweep", "models/rc.ron", "--vary", "r.r=1,2 kOhm", "--vary", "c.c=1 mF", "-o", s(&dir), "-q"]);
    let script = r#"
import sys, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1] + "/summary.parquet")
print(t.num_rows, ",".join(t.column_names[:4]))
print(t.schema.field("r.r").metadata[b"unit"].decode())
print(repr(t.column("v.final").to_pylist()[1]))
c = pq.read_table(sys.argv[1] + "/cases/00001.parquet")
print(c.num_rows, c.schema.field("v").metadata[b"unit"].decode(), repr(c.column("v").to_pylist()[-1]))
"#;
    let printed = run_python(script, &[s(&dir)]);
    let lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines[0], "2 case,r.r,c.c,status");
    assert_eq!(lines[1], "Ohm");
    // The same number as the CSV summary, to the last digit (both shortest round-trip).
    let (_, rows) = summary(&dir);
    assert_eq!(lines[2].parse::<f64>().unwrap(), num(&rows[1], "v.final"));
    // 0 to 5 s every 10 ms: 501 rows; the last one is v(5 s) = 10·(1 − e^(−5/2)).
    let case: Vec<&str> = lines[3].split(' ').collect();
    assert_eq!(case[..2], ["501", "V"]);
    assert!((case[2].parse::<f64>().unwrap() - 10.0 * (1.0 - (-2.5f64).exp())).abs() < 1e-6);
}

#[test]
fn a_failing_case_is_recorded_and_the_others_run() {
    let dir = scratch("sweep", "failing");
    // A normal C of 1 ± 2 mF is negative in about 31 % of the cases: those are refused by the
    // capacitor's own check (C > 0), the others solved.
    ok(&[
        "sweep",
        "models/rc.ron",
        "--vary",
        "c.c=normal(1,2) mF",
        "--method",
        "random",
        "--samples",
        "12",
        "--stop",
        "0.1",
        "-q",
        "-o",
        s(&dir),
    ]);
    let (_, rows) = summary(&dir);
    assert_eq!(rows.len(), 12);
    let mut failed = 0;
    for r in &rows {
        if num(r, "c.c") > 0.0 {
            assert_eq!(r["status"], "ok", "{r:?}");
            assert_eq!(r["error"], "");
        } else {
            failed += 1;
            assert_eq!(r["status"], "failed", "{r:?}");
            assert!(r["error"].contains("`c`"), "the error names the parameter: {r:?}");
            assert_eq!(r["v.final"], "", "no outputs: {r:?}");
        }
    }
    assert!(failed > 0 && failed < 12, "seed 0 gives both kinds of case: {failed} failed");
}

#[test]
fn resume_runs_only_the_missing_cases_and_refuses_another_study() {
    let dir = scratch("sweep", "resume");
    let args = ["sweep", "models/rc.ron", "--vary", "r.r=1..2:6 kOhm", "--stop", "0.2", "-o", s(&dir)];
    ok(&args);
    let before = summary(&dir).1;
    for k in [1, 4] {
        std::fs::remove_file(dir.join(format!("cases/{k:05}.json"))).unwrap();
    }
    let out = kirchhoff(&args);
    assert_eq!(out.status.code(), Some(2), "a folder with a study needs --resume");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
    let mut resume = args.to_vec();
    resume.push("--resume");
    let out = ok(&resume);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("6 of 6 cases done, 0 failed; 2 run now"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let after = summary(&dir).1;
    for (a, b) in before.iter().zip(&after) {
        assert_eq!(a["v.final"], b["v.final"]);
    }
    let mut other = resume.clone();
    other[3] = "r.r=1..2:7 kOhm";
    let out = kirchhoff(&other);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("holds another study") && err.contains("vary"), "{err}");
}

#[test]
fn an_interrupted_study_keeps_its_finished_cases_and_resumes() {
    let dir = scratch("sweep", "interrupt");
    let args = [
        "sweep",
        "models/eha.ron",
        "--vary",
        "cylinder.bulk_modulus=4e8..9e8:40",
        "--jobs",
        "1",
        "-q",
        "-o",
        s(&dir),
    ];
    let mut child =
        Command::new(env!("CARGO_BIN_EXE_kirchhoff")).args(args).current_dir(repo_path("")).spawn().unwrap();
    // Wait for the first finished case, then SIGINT.
    let first = dir.join("cases/00000.json");
    let t0 = std::time::Instant::now();
    while !first.exists() && t0.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let st = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let (_, rows) = summary(&dir);
    assert!(!rows.is_empty() && rows.len() < 40, "{} cases done", rows.len());
    let done = std::fs::read_dir(dir.join("cases")).unwrap().filter(|e| {
        let n = e.as_ref().unwrap().file_name();
        n.to_string_lossy().ends_with(".json")
    });
    assert_eq!(done.count(), rows.len(), "every recorded case is in the summary");
    let mut resume = args.to_vec();
    resume.push("--resume");
    ok(&resume);
    assert_eq!(summary(&dir).1.len(), 40);
}

#[test]
fn the_scheduler_chooses_the_shard_and_outputs_all_works() {
    let dir = scratch("sweep", "slurm");
    let out = Command::new(env!("CARGO_BIN_EXE_kirchhoff"))
        .args([
            "sweep",
            "models/rc.ron",
            "--vary",
            "r.r=1..4:4 kOhm",
            "--stop",
            "0.1",
            "--outputs",
            "all",
            "-q",
            "-o",
            s(&dir),
        ])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .current_dir(repo_path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, rows) = summary(&dir);
    // Task 2 of an array 1–2 is shard 1 of 2: cases 1 and 3.
    assert_eq!(rows.iter().map(|r| r["case"].as_str()).collect::<Vec<_>>(), ["1", "3"]);
    // Every variable: the capacitor's voltage by its path.
    assert!(header.iter().any(|h| h == "c.v.final"), "{header:?}");
    let study = std::fs::read_to_string(dir.join("study.json")).unwrap();
    assert!(study.contains("\"index\": 1") && study.contains("\"count\": 2"), "{study}");
}

/// Bad input: a clear error naming what is wrong, exit code 2, never a panic.
#[test]
fn bad_input_is_refused_with_a_reason() {
    let dir = scratch("sweep", "bad");
    let out = s(&dir);
    let cases: &[(&[&str], &str)] = &[
        (&["--vary", "r.r=1..2"], "a..b:n"),
        (&["--vary", "r.r=1..2:0"], "at least 1"),
        (&["--vary", "r.r=1,abc"], "`abc` is not a finite number"),
        (&["--vary", "r.rr=1,2"], "no parameter `rr`"),
        (&["--vary", "rr.r=1,2"], "no component `rr`"),
        (&["--vary", "r.r=1,2 mF"], "unit `mF` is not a unit of `r`"),
        (&["--vary", "r.r=1,-2"], "-2"),
        (&["--vary", "r.r=normal(1,2)"], "--method random or lhs"),
        (&["--vary", "r.r=normal(1,2)", "--method", "lhs"], "--samples N"),
        (&["--vary", "r.r=1,2", "--samples", "3"], "--samples is for"),
        (&["--vary", "r.r=1,2", "--shard", "2/2"], "below N"),
        (&["--vary", "r.r=1,2", "--shard", "x"], "expected K/N"),
        (&["--vary", "r.r=1,2", "--shards", "3"], "JOB_COMPLETION_INDEX"),
        (&["--vary", "r.r=1,2", "--vary", "r.r=3"], "twice"),
        (&["--vary", "r.r=uniform(2,1)"], "greater than"),
        (&["--vary", "r.r"], "COMPONENT.PARAMETER=SPEC"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["sweep", "models/rc.ron", "-o", out];
        args.extend_from_slice(extra);
        let o = kirchhoff(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: expected `{want}` in: {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
    }
    // A non-empty folder without a study is not taken over.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let o = kirchhoff(&["sweep", "models/rc.ron", "--vary", "r.r=1,2", "-o", out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not empty"));
}
