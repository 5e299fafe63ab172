//! `kirchhoff simulate`: a model's run streamed to CSV, or written as a MAT file (`-o NAME.mat`),
//! with its event log, a plot and its summary.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use super::sinks::{CsvSink, EventCsv, Fanout, MatSink};
use super::{model_error, prepared_model, print_warnings, usage_error, RunOverrides};
use super::{EXIT_INTERRUPTED, EXIT_IO, EXIT_MODEL, EXIT_SOLVER};
use crate::solver::{self, Sink};

pub(super) struct SimulateArgs {
    pub(super) model: PathBuf,
    pub(super) output: Option<PathBuf>,
    pub(super) overrides: RunOverrides,
    pub(super) set: Vec<String>,
    pub(super) events: Option<PathBuf>,
    pub(super) plot: Option<PathBuf>,
    pub(super) activity: Option<PathBuf>,
    /// Every variable instead of the declared outputs (`--outputs all`).
    pub(super) all_outputs: bool,
    /// The profile on stderr (`--profile`), as JSON (`--profile-json FILE`).
    pub(super) profile: bool,
    pub(super) profile_json: Option<PathBuf>,
    pub(super) quiet: bool,
}

/// A results file named `*.mat` (any case) is a MAT file; anything else is CSV.
fn is_mat(p: &Path) -> bool {
    p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("mat"))
}

fn partial_path(p: &Path) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

pub(super) fn simulate(a: SimulateArgs) -> ExitCode {
    let t0 = Instant::now();
    let mut nl = match prepared_model(&a.model, &a.set, a.overrides) {
        Ok(n) => n,
        Err(code) => return code,
    };
    if a.all_outputs {
        // Without declared outputs the compiler writes every variable of every component.
        nl.outputs.clear();
    }
    if let Some(Err(e)) = a.plot.as_deref().map(crate::analysis::plot::check_path) {
        return usage_error(format!("--plot: {e}"));
    }
    let t_parse = t0.elapsed();
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
    if !a.quiet {
        print_warnings(&dae);
    }
    let t_compile = t0.elapsed() - t_parse;
    let mut opts = solver::Options::new(nl.simulation.clone());
    let out = a.output.clone().unwrap_or_else(|| {
        PathBuf::from(
            a.model.file_stem().map_or("results".into(), |s| s.to_string_lossy().into_owned()) + ".csv",
        )
    });
    let partial = partial_path(&out);
    let create = |p: &Path| -> Result<BufWriter<File>, String> {
        File::create(p).map(BufWriter::new).map_err(|e| format!("cannot write `{}`: {e}", p.display()))
    };
    let (file, events) = match (create(&partial), a.events.as_deref().map(create).transpose()) {
        (Ok(file), Ok(events)) => (file, events),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
    };
    let mut results: Box<dyn Sink> = if is_mat(&out) {
        let what =
            format!("Created by: Kirchhoff {}, simulate {}", env!("CARGO_PKG_VERSION"), a.model.display());
        Box::new(MatSink::new(file, what))
    } else {
        Box::new(CsvSink::new(file))
    };
    let mut events = events.map(EventCsv::new);
    // SIGINT and SIGTERM end the run cleanly at the next step: the partial file is complete up
    // to the last output time and the exit code is 130.
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A handler that cannot be installed (one is already there) only loses the clean stop.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    opts.interrupt = Some(interrupt);
    opts.activity = a.activity.is_some();
    opts.profile = a.profile || a.profile_json.is_some();
    let mut memory = a.plot.as_ref().map(|_| solver::Memory::default());
    let mut bar = super::progress::TimeBar::new(nl.simulation.start, nl.simulation.stop, a.quiet);
    let mut sinks: Vec<&mut dyn Sink> = vec![results.as_mut(), &mut bar];
    sinks.extend(events.as_mut().map(|e| e as &mut dyn Sink));
    sinks.extend(memory.as_mut().map(|m| m as &mut dyn Sink));
    let result = solver::simulate(dae, &opts, &mut Fanout(sinks));
    drop(results);
    drop(events);
    drop(bar);
    match result {
        Ok(s) => {
            if !a.quiet {
                for w in &s.warnings {
                    eprintln!("warning: {}: {w}", a.model.display());
                }
            }
            if let Err(e) = std::fs::rename(&partial, &out) {
                eprintln!("error: cannot move results to `{}`: {e}", out.display());
                return ExitCode::from(EXIT_IO);
            }
            if !a.quiet {
                print_summary(&a.model, &out, &s, t_parse, t_compile, t0.elapsed());
            }
            if let Some(path) = &a.activity {
                if let Err(e) = write_activity(path, &s.activity, a.quiet) {
                    eprintln!("error: {e}");
                    return ExitCode::from(EXIT_IO);
                }
            }
            if let Err(code) = profile_out(&a, &s) {
                return code;
            }
            if let (Some(path), Some(mem)) = (&a.plot, &memory) {
                return plot_outputs(path, &a.model, mem, a.quiet);
            }
            ExitCode::SUCCESS
        }
        Err(f) => {
            eprintln!("error: {}: {}", a.model.display(), f.error);
            if f.summary.rows == 0 {
                eprintln!("  no results rows were written; `{}` holds the header", partial.display());
            } else {
                eprintln!(
                    "  results up to t = {:.9} s ({} rows) are in `{}` (incomplete run)",
                    f.summary.t_last_row,
                    f.summary.rows,
                    partial.display()
                );
            }
            if !a.quiet {
                let s = &f.summary;
                eprintln!(
                    "  {} steps, {} residual and {} Jacobian evaluations, {} events before the failure",
                    s.stats.steps,
                    s.stats.residual_evals,
                    s.stats.jacobian_evals,
                    s.events.len()
                );
            }
            if let Err(code) = profile_out(&a, &f.summary) {
                return code;
            }
            if matches!(f.error, solver::SolveError::Interrupted { .. }) {
                return ExitCode::from(EXIT_INTERRUPTED);
            }
            ExitCode::from(EXIT_SOLVER)
        }
    }
}

/// The run's profile, when asked for: the report on stderr, the JSON file.
fn profile_out(a: &SimulateArgs, s: &solver::Summary) -> Result<(), ExitCode> {
    let Some(p) = &s.profile else { return Ok(()) };
    if a.profile {
        eprint!("{}", super::profile::report(&a.model, s, p));
    }
    if let Some(path) = &a.profile_json {
        if let Err(e) = super::profile::write_json(path, &a.model, s, p) {
            eprintln!("error: {e}");
            return Err(ExitCode::from(EXIT_IO));
        }
    }
    Ok(())
}

fn print_summary(
    model: &Path,
    out: &Path,
    s: &solver::Summary,
    parse: std::time::Duration,
    compile: std::time::Duration,
    total: std::time::Duration,
) {
    let st = &s.stats;
    println!("{}: t = {} s reached; {} rows written to {}", model.display(), s.t_end, s.rows, out.display());
    println!(
        "  {} unknowns, {:?} linear solver; {} steps (last h = {:.3e} s, order {}), {} residual and {} Jacobian evaluations, {} nonlinear iterations ({} failures), {} error-test failures",
        s.n, s.linear_solver, st.steps, st.last_step, st.last_order, st.residual_evals, st.jacobian_evals, st.nonlinear_iters, st.nonlinear_conv_fails, st.error_test_fails
    );
    let mut counts = s.event_counts();
    if counts.len() > 12 {
        // Many components: count by kind of event instead.
        let mut by_kind: std::collections::BTreeMap<String, usize> = Default::default();
        for e in &s.events {
            *by_kind.entry(e.event.clone()).or_default() += 1;
        }
        counts = by_kind.into_iter().collect();
    }
    if counts.is_empty() {
        println!("  no events");
    } else {
        let list: Vec<String> = counts.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
        let in_part = if s.steps_scanned_in_part > 0 {
            format!(
                ", and {} more for the surfaces of the independent subsystems a restart had just touched",
                s.steps_scanned_in_part
            )
        } else {
            String::new()
        };
        println!(
            "  {} events ({} found inside a step by the interior scan, which examined {} of the steps{in_part}): {}",
            s.events.len(),
            s.interior_events,
            s.steps_scanned,
            list.join(", ")
        );
    }
    if s.restarts_by_newton > 0 {
        println!(
            "  {} re-initialisations where IDACalcIC failed were made consistent by Newton's method with the exact Jacobian",
            s.restarts_by_newton
        );
    }
    if s.restarts_local > 0 {
        println!(
            "  {} restarts made consistent without IDACalcIC, in the independent subsystems the switch touched alone",
            s.restarts_local
        );
    }
    if s.restarts_without_ic > 0 {
        println!(
            "  {} restarts kept IDA's values without IDACalcIC (the switch left the equations as well satisfied as before)",
            s.restarts_without_ic
        );
    }
    println!(
        "  wall time {:.1} ms (parse {:.1} ms, compile {:.1} ms, solve {:.1} ms)",
        total.as_secs_f64() * 1e3,
        parse.as_secs_f64() * 1e3,
        compile.as_secs_f64() * 1e3,
        s.wall.as_secs_f64() * 1e3
    );
}

fn plot_outputs(path: &Path, model: &Path, mem: &solver::Memory, quiet: bool) -> ExitCode {
    let results = match crate::results(mem) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", model.display());
            return ExitCode::from(EXIT_MODEL);
        }
    };
    let title = model.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    match crate::analysis::plot::plot_results(path, &results, &title) {
        Ok(()) => {
            if !quiet {
                println!("  plot of {} outputs written to {}", results.signals.len(), path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_IO)
        }
    }
}

/// The activity index as CSV (`component,type,energy [J],share [%]`, largest first) and, unless
/// quiet, the components that exchanged the most.
fn write_activity(path: &Path, activity: &[solver::Activity], quiet: bool) -> Result<(), String> {
    let total: f64 = activity.iter().map(|a| a.energy).sum();
    let mut rows: Vec<&solver::Activity> =
        activity.iter().filter(|a| a.energy > 0.0 || total == 0.0).collect();
    rows.sort_by(|a, b| b.energy.total_cmp(&a.energy).then(a.component.cmp(&b.component)));
    let share = |e: f64| if total > 0.0 { 100.0 * e / total } else { 0.0 };
    let mut text = String::from("component,type,energy [J],share [%]\n");
    for a in &rows {
        text.push_str(&format!("{},{},{:e},{:.6}\n", a.component, a.type_name, a.energy, share(a.energy)));
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    if !quiet {
        println!("  activity (∫|P| dt, {:.6e} J in all) written to {}:", total, path.display());
        for a in rows.iter().take(8) {
            println!(
                "    {:<16} {:<20} {:>12.4e} J {:>7.2} %",
                a.component,
                a.type_name,
                a.energy,
                share(a.energy)
            );
        }
    }
    Ok(())
}
