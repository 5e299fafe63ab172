//! `kirchhoff compare`: two runs (models simulated now, or results files) signal by signal.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{load_model, model_error, print_warnings, usage_error, RunOverrides};
use super::{EXIT_IO, EXIT_MODEL, EXIT_SOLVER, EXIT_TOLERANCE};
use crate::solver;

/// Arguments of `kirchhoff compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Reference run: a model file (`.ron`, simulated now) or a results CSV (its columns converted
    /// to SI with the units in its header: `x [mm]`, `time [ms]`).
    pub a: PathBuf,
    /// Compared run: a model file (`.ron`) or a results CSV, interpolated onto A's times.
    pub b: PathBuf,
    /// Compare signal NAME_A of A with NAME_B of B (signals with equal names pair up by themselves).
    #[arg(long = "map", value_name = "NAME_A=NAME_B")]
    pub map: Vec<String>,
    /// Fail with exit code 5 when max |A − B| of SIGNAL exceeds VALUE (SI, or with a unit: "10 Pa").
    #[arg(long = "tol", value_name = "SIGNAL=VALUE")]
    pub tol: Vec<String>,
    /// Step metrics for every signal, those that do not settle to a new level marked `*` (by
    /// default only for those that settle to a new level in both runs).
    #[arg(long)]
    pub step: bool,
    /// Time of the input step [s] for the step metrics (default: where each response starts).
    #[arg(long, value_name = "T")]
    pub step_time: Option<f64>,
    /// Relative tolerance for simulating model files, overriding theirs.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance for simulating model files, overriding theirs.
    #[arg(long)]
    pub atol: Option<f64>,
    /// Also simulate each model file at tolerances 100× tighter and report how far each run is
    /// from that run (an estimate of its own numerical error), to tell a difference between the
    /// models from one the solver's tolerance explains.
    #[arg(long)]
    pub solver_error: bool,
    /// Plot each signal of both runs overlaid, with the difference underneath (`.png` or `.svg`).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// One side of a comparison: its results and how they were obtained.
struct Side {
    results: crate::analysis::Results,
    what: String,
    /// For a model file with `--solver-error`: the run at tolerances 100× tighter.
    fine: Option<crate::analysis::Results>,
}

/// Simulates a model file or reads a CSV; `Err` is the exit code after the error was printed.
fn load_side(path: &Path, overrides: RunOverrides, fine: bool) -> Result<Side, ExitCode> {
    let is_model = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if !is_model {
        return match crate::analysis::Results::read_csv(path) {
            Ok(results) => {
                let what = format!("results file, {} rows", results.t.len());
                Ok(Side { results, what, fine: None })
            }
            Err(e @ crate::analysis::Error::Io { .. }) => {
                eprintln!("error: {e}");
                Err(ExitCode::from(EXIT_IO))
            }
            Err(e @ crate::analysis::Error::Unit { .. }) => Err(usage_error(e.to_string())),
            Err(e) => {
                eprintln!("error: {e}");
                Err(ExitCode::from(EXIT_MODEL))
            }
        };
    }
    let mut nl = load_model(path)?;
    overrides.apply(&mut nl.simulation).map_err(|m| usage_error(format!("{}: {m}", path.display())))?;
    let (rt, at) = (nl.simulation.rtol, nl.simulation.atol);
    let dae = crate::compiler::compile(&nl).map_err(|d| model_error(&d))?;
    print_warnings(&dae);
    let (mut results, summary) = simulate_side(dae, &nl.simulation).map_err(|(code, e)| {
        eprintln!("error: {}: {e}", path.display());
        ExitCode::from(code)
    })?;
    results.source = path.display().to_string();
    // The run at tolerances 100× tighter; if it fails, the comparison goes on without it.
    let fine_run = if fine {
        let mut tight = nl.simulation.clone();
        (tight.rtol, tight.atol) = (rt / 100.0, at / 100.0);
        let again = crate::compiler::compile(&nl).map_err(|d| model_error(&d))?;
        match simulate_side(again, &tight) {
            Ok((r, _)) => Some(r),
            Err((_, e)) => {
                eprintln!(
                    "warning: {}: the run at rtol {:e}, atol {:e} for --solver-error failed, so its error is not \
                     estimated: {e}",
                    path.display(),
                    tight.rtol,
                    tight.atol,
                );
                None
            }
        }
    } else {
        None
    };
    let what = format!(
        "simulated at rtol {rt:e}, atol {at:e}: {} rows, {} steps, {} events",
        results.t.len(),
        summary.stats.steps,
        summary.events.len()
    );
    Ok(Side { results, what, fine: fine_run })
}

/// Simulates a compiled model for `compare`; `Err` is the exit code and the message.
fn simulate_side(
    dae: crate::compiler::Dae,
    settings: &crate::netlist::Settings,
) -> Result<(crate::analysis::Results, solver::Summary), (u8, String)> {
    let mut mem = solver::Memory::default();
    let summary = solver::simulate(dae, &solver::Options::new(settings.clone()), &mut mem)
        .map_err(|f| (EXIT_SOLVER, f.error.to_string()))?;
    let results = crate::results(&mem).map_err(|e| (EXIT_MODEL, e))?;
    Ok((results, summary))
}

/// `NAME=VALUE` split at the first `=`, both sides trimmed and non-empty.
fn split_assignment<'a>(flag: &str, s: &'a str) -> Result<(&'a str, &'a str), String> {
    match s.split_once('=') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => Ok((a.trim(), b.trim())),
        _ => Err(format!("{flag} {s}: expected NAME=VALUE")),
    }
}

fn compare_options(a: &CompareArgs) -> Result<crate::analysis::Options, String> {
    let mut opts = crate::analysis::Options {
        step: if a.step { crate::analysis::StepSelection::All } else { crate::analysis::StepSelection::Auto },
        step_time: a.step_time,
        ..Default::default()
    };
    for m in &a.map {
        let (x, y) = split_assignment("--map", m)?;
        opts.map.push((x.to_string(), y.to_string()));
    }
    for t in &a.tol {
        let (name, value) = split_assignment("--tol", t)?;
        let v = crate::model::units::parse_quantity_any(value)
            .map(|(v, _)| v)
            .map_err(|e| format!("--tol {t}: {e}"))?;
        if !(v >= 0.0 && v.is_finite()) {
            return Err(format!("--tol {t}: a tolerance must be a finite number ≥ 0"));
        }
        opts.tolerances.push((name.to_string(), v));
    }
    // The tolerances apply to model files only, but are refused even when both sides are CSV.
    RunOverrides { rtol: a.rtol, atol: a.atol, ..Default::default() }.apply(&mut Default::default())?;
    if let Some(Err(e)) = a.plot.as_deref().map(crate::analysis::plot::check_path) {
        return Err(format!("--plot: {e}"));
    }
    Ok(opts)
}

pub(super) fn compare(args: &CompareArgs) -> ExitCode {
    let opts = match compare_options(args) {
        Ok(o) => o,
        Err(m) => return usage_error(m),
    };
    let overrides = RunOverrides { rtol: args.rtol, atol: args.atol, ..Default::default() };
    let a = match load_side(&args.a, overrides, args.solver_error) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let b = match load_side(&args.b, overrides, args.solver_error) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let c = match crate::analysis::compare(&a.results, &b.results, &opts) {
        Ok(c) => c,
        Err(e) => return usage_error(e.to_string()),
    };
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "A: {} ({})", args.a.display(), a.what);
    let _ = writeln!(out, "B: {} ({})", args.b.display(), b.what);
    print_units(&mut out, "A", &a.results);
    print_units(&mut out, "B", &b.results);
    let (t0, t1) = (c.t[0], c.t[c.t.len() - 1]);
    let _ = writeln!(out, "{} common times from {t0} s to {t1} s (A's times within B's range)\n", c.t.len());
    print_comparison(&mut out, &c);
    if args.solver_error {
        if let Err(m) = print_solver_error(&mut out, &c, &a, &b) {
            return usage_error(m);
        }
    }
    if let Some(path) = &args.plot {
        let name = |p: &Path| p.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let (la, lb) = (format!("A: {}", name(&args.a)), format!("B: {}", name(&args.b)));
        let title = format!("{} vs {}", name(&args.a), name(&args.b));
        if let Err(e) = crate::analysis::plot::plot_comparison(path, &c, &la, &lb, &title) {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
        let _ = writeln!(out, "\nplot written to {}", path.display());
    }
    let failures = c.failures();
    if failures.is_empty() {
        return ExitCode::SUCCESS;
    }
    for s in &failures {
        eprintln!(
            "error: `{}` differs by up to {:.3e} {} (at t = {} s), more than its tolerance {:e}",
            s.name_a,
            s.max_abs,
            s.unit,
            s.t_max_abs,
            s.tolerance.unwrap_or(0.0)
        );
    }
    ExitCode::from(EXIT_TOLERANCE)
}

/// For results read from a file: how its columns' header units were converted to SI, one line per
/// converted column (`B: x [mm] → m (×0.001)`), then the columns already in SI and those without
/// a unit (whose numbers are taken as SI).
fn print_units(out: &mut impl Write, side: &str, r: &crate::analysis::Results) {
    for c in r.columns.iter().filter(|c| c.converts()) {
        let _ = writeln!(out, "{side}: {}", c.describe());
    }
    let list = |keep: fn(&crate::analysis::ColumnUnit) -> bool| {
        r.columns.iter().filter(|c| keep(c)).map(|c| c.header.as_str()).collect::<Vec<_>>().join(", ")
    };
    let si = list(|c| c.written.is_some() && !c.converts());
    if !si.is_empty() {
        let _ = writeln!(out, "{side}: in SI already: {si}");
    }
    let none = list(|c| c.written.is_none());
    if !none.is_empty() {
        let _ = writeln!(out, "{side}: no unit in the header, read as SI: {none}");
    }
}

/// A compared pair as the tables name it: `x`, or `x=pos` when mapped.
fn pair_name(s: &crate::analysis::SignalComparison) -> String {
    if s.name_a == s.name_b {
        s.name_a.clone()
    } else {
        format!("{}={}", s.name_a, s.name_b)
    }
}

/// With `--solver-error`: each model run's distance from its run at tolerances 100× tighter, per
/// signal, and whether the difference between A and B is within the sum of the two (as it must be
/// if both solve the same equations: |A − B| ≤ |A − exact| + |B − exact|).
fn print_solver_error(
    out: &mut impl Write,
    c: &crate::analysis::Comparison,
    a: &Side,
    b: &Side,
) -> Result<(), String> {
    let own = |side: &Side, pick: fn(&crate::analysis::SignalComparison) -> &String| {
        let Some(fine) = &side.fine else { return Ok(None) };
        let e = crate::analysis::compare(&side.results, fine, &crate::analysis::Options::default())
            .map_err(|e| e.to_string())?;
        Ok::<_, String>(Some(
            c.signals
                .iter()
                .map(|s| e.signals.iter().find(|x| x.name_a == *pick(s)).map(|x| x.max_abs))
                .collect::<Vec<_>>(),
        ))
    };
    let (ea, eb) = (own(a, |s| &s.name_a)?, own(b, |s| &s.name_b)?);
    if ea.is_none() && eb.is_none() {
        let _ = writeln!(out, "\n--solver-error: neither side is a model file; nothing to estimate");
        return Ok(());
    }
    let _ = writeln!(
        out,
        "\nsolver error: each model run against its run at tolerances 100× tighter (a results file: -):"
    );
    let mut rows =
        vec![["signal", "max |A−B|", "own error A", "own error B", "A−B is"].map(String::from).to_vec()];
    for (k, s) in c.signals.iter().enumerate() {
        let get = |e: &Option<Vec<Option<f64>>>| e.as_ref().and_then(|v| v[k]);
        let (x, y) = (get(&ea), get(&eb));
        let cell = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3e}"));
        let verdict = match (ea.is_some(), eb.is_some(), x, y) {
            (true, true, Some(x), Some(y)) if s.max_abs <= x + y => "within the solver's error",
            (true, true, Some(_), Some(_)) => "LARGER than the solver's error",
            // One side a results file: only the model run's own error is known.
            (true, false, Some(x), _) | (false, true, _, Some(x)) if s.max_abs <= x => {
                "within the model run's error"
            }
            (true, false, Some(_), _) | (false, true, _, Some(_)) => "larger than the model run's error",
            _ => "unknown (not in the finer run)",
        };
        rows.push(vec![pair_name(s), format!("{:.3e}", s.max_abs), cell(x), cell(y), verdict.to_string()]);
    }
    print_table(out, &rows);
    Ok(())
}

/// Prints rows as columns: the first left-aligned, the others right-aligned, each as wide as its
/// widest cell.
fn print_table(out: &mut impl Write, rows: &[Vec<String>]) {
    let ncol = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..ncol)
        .map(|j| rows.iter().filter_map(|r| r.get(j)).map(|c| c.chars().count()).max().unwrap_or(0))
        .collect();
    for r in rows {
        let mut line = String::new();
        for (j, c) in r.iter().enumerate() {
            let pad = width[j] - c.chars().count();
            if j == 0 {
                line.push_str(c);
                line.push_str(&" ".repeat(pad));
            } else {
                line.push_str("   ");
                line.push_str(&" ".repeat(pad));
                line.push_str(c);
            }
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
}

fn print_comparison(out: &mut impl Write, c: &crate::analysis::Comparison) {
    let name = pair_name;
    let mut rows = vec![["signal", "unit", "max |A−B|", "at t [s]", "max rel", "RMS A−B", "tolerance"]
        .map(String::from)
        .to_vec()];
    for s in &c.signals {
        let tol = match s.tolerance {
            Some(t) if s.within_tolerance() => format!("{t:.1e} ok"),
            Some(t) => format!("{t:.1e} EXCEEDED"),
            None => "-".into(),
        };
        rows.push(vec![
            name(s),
            if s.unit.is_empty() { "-".into() } else { s.unit.clone() },
            format!("{:.3e}", s.max_abs),
            format!("{:.6}", s.t_max_abs),
            format!("{:.2e}", s.max_rel),
            format!("{:.3e}", s.rms),
            tol,
        ]);
    }
    print_table(out, &rows);
    if !c.only_a.is_empty() {
        let _ = writeln!(out, "only in A (not compared): {}", c.only_a.join(", "));
    }
    if !c.only_b.is_empty() {
        let _ = writeln!(out, "only in B (not compared): {}", c.only_b.join(", "));
    }
    let steps: Vec<_> = c.signals.iter().filter_map(|s| s.step.map(|m| (s, m))).collect();
    if steps.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nstep responses, A | B (rise 10–90 %, settling to 2 % from the step time):");
    let mut rows =
        vec![["signal", "step at [s]", "rise time [s]", "overshoot [%]", "settling time [s]", "final value"]
            .map(String::from)
            .to_vec()];
    let mut not_steps = Vec::new();
    for (s, (a, b)) in steps {
        let settles = s.settles.0 && s.settles.1;
        if !settles {
            not_steps.push(name(s));
        }
        rows.push(vec![
            if settles { name(s) } else { format!("{}*", name(s)) },
            format!("{:.4} | {:.4}", a.t_step, b.t_step),
            format!("{:.5} | {:.5}", a.rise_time, b.rise_time),
            format!("{:.3} | {:.3}", a.overshoot, b.overshoot),
            format!("{:.5} | {:.5}", a.settling_time, b.settling_time),
            format!("{:.6e} | {:.6e}", a.final_value, b.final_value),
        ]);
    }
    print_table(out, &rows);
    if !not_steps.is_empty() {
        let _ = writeln!(
            out,
            "* {}: no step response in A or B (it does not settle to a new level: its net change is under \
             half its range, or it still moves in the last 10 % of the run); the metrics describe no step",
            not_steps.join(", ")
        );
    }
}
