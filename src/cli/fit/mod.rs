//! `kirchhoff fit`: the model's free parameters adjusted so that its outputs match a results
//! file, by Levenberg–Marquardt least squares with exact gradients.
//!
//! | module | what it holds |
//! |---|---|
//! | `free` | `--free COMP.PARAM[=LO..HI]`, the bounds and the optimiser's unbounded variables |
//! | `data` | the data, the fitted signals, their weights and the residuals |
//! | `problem` | the model run at given values: residuals and Jacobian; the optimiser's problem |
//! | `exact` | the Jacobian from the run's forward sensitivities |
//! | `report` | standard errors, correlations, what the data cannot determine; table and JSON |
//! | `write` | `-o`: the model file's text with the fitted values written in |

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use clap::Args;
use levenberg_marquardt::{LevenbergMarquardt, TerminationReason};

use super::{model_error, prepared_model, print_warnings, usage_error, RunOverrides};
use super::{EXIT_INTERRUPTED, EXIT_IO, EXIT_MODEL, EXIT_SOLVER};
use crate::solver;

mod data;
mod exact;
mod free;
mod problem;
mod report;
mod write;

pub use problem::Gradient;

/// How much of the data each stage of the fit matches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Horizon {
    /// A growing horizon: first the data shortly after the signals start to move, then windows
    /// twice as long, each fit starting from the last, then all the data. A parameter that sets
    /// a frequency (a bulk modulus, a stiffness) shifts an oscillation's phase more the longer
    /// the run, so that the cost over a long window has a local minimum every period; over a
    /// short one it has one.
    Grow,
    /// All the data from the start.
    Full,
}

/// `fit`'s arguments.
#[derive(Args, Debug)]
pub struct FitArgs {
    /// Model file (RON).
    pub model: PathBuf,
    /// The results to match: a CSV file read as `compare` reads one (units in the headers, any
    /// column order, any time grid).
    #[arg(long, value_name = "RESULTS.csv")]
    pub data: PathBuf,
    /// A parameter to fit, `COMP.PARAM`, with bounds `COMP.PARAM=LO..HI` (a unit may follow:
    /// `cylinder.bulk_modulus=3e8..2e9 Pa`). Its starting value is the model's. Repeat for more.
    #[arg(long = "free", value_name = "COMP.PARAM[=LO..HI]", required = true)]
    pub free: Vec<String>,
    /// The signals to match, comma-separated [default: every model output the data has].
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub signals: Option<Vec<String>>,
    /// A model output matched with a data column of another name: `OUTPUT=COLUMN`
    /// (`--map x=position`). Repeat for more.
    #[arg(long = "map", value_name = "OUTPUT=COLUMN")]
    pub map: Vec<String>,
    /// A signal's weight, `NAME=W`: its residuals are W·(model − data) [default: one over its
    /// range in the data].
    #[arg(long = "weight", value_name = "NAME=W")]
    pub weight: Vec<String>,
    /// Match the data from this time [s].
    #[arg(long, value_name = "T0")]
    pub from: Option<f64>,
    /// Match the data up to this time [s].
    #[arg(long, value_name = "T1")]
    pub to: Option<f64>,
    /// Write the model file with the fitted values (and the `--set` values) in it, in the file's
    /// units, comments and layout kept.
    #[arg(short, long, value_name = "FITTED.ron")]
    pub output: Option<PathBuf>,
    /// Write the report as JSON.
    #[arg(long, value_name = "FIT.json")]
    pub report: Option<PathBuf>,
    /// Plot data, initial and fitted model for each signal (`.png` or `.svg`).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Where the gradients come from: the run's forward sensitivities, or central differences
    /// of whole runs (two more runs per parameter and iteration).
    #[arg(long, value_enum, default_value = "exact")]
    pub gradient: Gradient,
    /// How much of the data the fit matches at first: a growing horizon, or all of it.
    #[arg(long, value_enum, default_value = "grow")]
    pub horizon: Horizon,
    /// The optimiser's budget per stage: at most N·(parameters + 1) evaluations before it gives
    /// up (the runs of a finite-difference Jacobian are not counted).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub patience: usize,
    /// Set a parameter (not fitted): `component.parameter=value`.
    #[arg(long = "set", value_name = "COMPONENT.PARAMETER=VALUE")]
    pub set: Vec<String>,
    /// Stop time [s], overriding the model's.
    #[arg(long)]
    pub stop: Option<f64>,
    /// Relative tolerance, overriding the model's.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance, overriding the model's.
    #[arg(long)]
    pub atol: Option<f64>,
    /// Linear solver.
    #[arg(long, value_enum)]
    pub linear_solver: Option<solver::LinearSolver>,
    /// Print nothing but errors and warnings.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `kirchhoff fit`.
pub fn fit(a: &FitArgs) -> ExitCode {
    let t0 = Instant::now();
    let overrides = RunOverrides { stop: a.stop, rtol: a.rtol, atol: a.atol, linear_solver: a.linear_solver };
    let nl = match prepared_model(&a.model, &a.set, overrides) {
        Ok(nl) => nl,
        Err(code) => return code,
    };
    let mut frees = Vec::new();
    for f in &a.free {
        match free::parse_free(f, &nl) {
            Ok(p) if frees.iter().any(|q: &free::Free| q.path == p.path) => {
                return usage_error(format!("--free {} is given twice", p.path))
            }
            Ok(p) => frees.push(p),
            Err(m) => return usage_error(m),
        }
    }
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
    if !a.quiet {
        print_warnings(&dae);
    }
    let names: Vec<String> = dae.outputs.iter().map(|o| o.name.clone()).collect();
    let units: Vec<String> = dae.outputs.iter().map(|o| o.unit.to_string()).collect();
    drop(dae);
    let req = data::Request {
        data: &a.data,
        signals: a.signals.as_deref(),
        map: &a.map,
        weights: &a.weight,
        from: a.from,
        to: a.to,
    };
    let target = match data::target(&req, &names, &units, nl.simulation.start, nl.simulation.stop) {
        Ok(t) => t,
        Err((data::Fault::Data, m)) => {
            eprintln!("error: {m}");
            return ExitCode::from(EXIT_MODEL);
        }
        Err((data::Fault::Io, m)) => {
            eprintln!("error: {m}");
            return ExitCode::from(EXIT_IO);
        }
        Err((data::Fault::Usage, m)) => return usage_error(m),
    };
    let paths: Vec<String> = frees.iter().map(|f| f.path.clone()).collect();
    // What would stop the writing after the fit stops it now.
    if a.output.is_some() {
        let initial: Vec<f64> = frees.iter().map(|f| f.initial).collect();
        let (wpaths, wvalues) = written(&nl, &paths, &initial, &a.set);
        if let Err(m) = write::fitted_text(&nl, &wpaths, &wvalues) {
            return usage_error(format!("-o: {m}"));
        }
    }
    if let Some(p) = &a.plot {
        if let Err(e) = crate::analysis::plot::check_path(p) {
            return usage_error(e.to_string());
        }
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A handler that cannot be installed only loses the clean stop.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    let model = problem::Model {
        netlist: &nl,
        frees: &frees,
        target: &target,
        gradient: a.gradient,
        interrupt: interrupt.clone(),
        nout: names.len(),
        simulations: Default::default(),
        jacobians: Default::default(),
    };
    if !a.quiet {
        let sigs: Vec<&str> = target.signals.iter().map(|s| s.name.as_str()).collect();
        eprintln!(
            "fitting {} of {} to {} ({}; {} points{}), {} gradients",
            paths.join(", "),
            a.model.display(),
            a.data.display(),
            sigs.join(", "),
            target.points.len(),
            if target.repeated > 0 {
                format!(", {} rows at repeated times left out", target.repeated)
            } else {
                String::new()
            },
            if a.gradient == Gradient::Exact { "exact" } else { "finite-difference" },
        );
    }
    let p0: Vec<f64> = frees.iter().map(|f| f.initial).collect();
    let initial = match model.evaluate(&p0, false) {
        Ok(e) => e,
        Err(problem::Failed::Interrupted) => {
            eprintln!("interrupted before the first run ended");
            return ExitCode::from(EXIT_INTERRUPTED);
        }
        Err(problem::Failed::Model(m)) => {
            eprintln!("error: the model does not run with its initial values: {m}");
            return ExitCode::from(EXIT_SOLVER);
        }
    };
    let mut theta = nalgebra::DVector::from_iterator(frees.len(), frees.iter().map(free::Free::start));
    let mut trials = Vec::new();
    let (mut simulations, mut iterations) = (1, 0);
    let mut stages = Vec::new();
    let mut interrupted = false;
    // The growing horizon: the early windows first, each from where the last one ended.
    let ends = if a.horizon == Horizon::Grow { target.horizon(10 * frees.len()) } else { Vec::new() };
    for (k, &end) in ends.iter().enumerate() {
        let t_k = target.truncated(end);
        let mut nl_k = nl.clone();
        nl_k.simulation.stop = end;
        let m_k = problem::Model {
            netlist: &nl_k,
            target: &t_k,
            simulations: Default::default(),
            jacobians: Default::default(),
            ..model.clone_settings()
        };
        if !a.quiet {
            eprintln!(
                "stage {} of {}: the data up to t = {end:.6} s ({} points)",
                k + 1,
                ends.len() + 1,
                t_k.points.len()
            );
        }
        let lm = LevenbergMarquardt::new().with_patience(a.patience.max(1)).with_xtol(1e-8).with_ftol(1e-12);
        let (done, rep) = lm.minimize(problem::Problem::new(&m_k, !a.quiet, theta.clone()));
        simulations += m_k.simulations.get();
        iterations += m_k.jacobians.get();
        if let Some(b) = &done.best {
            theta = nalgebra::DVector::from_iterator(
                frees.len(),
                frees.iter().zip(&b.p).map(|(f, &p)| f.theta_of(p)),
            );
        }
        stages.push(report::Stage {
            to: end,
            points: t_k.points.len(),
            runs: m_k.simulations.get(),
            cost: done.best.as_ref().map_or(f64::NAN, |b| b.cost()),
            parameters: done.best.as_ref().map_or_else(|| p0.clone(), |b| b.p.clone()),
            termination: format!("{:?}", rep.termination),
        });
        trials.extend(done.trials);
        // An interrupt inside a finite-difference Jacobian ends the optimiser as a failed
        // Jacobian: the flag says what happened.
        if done.interrupted || interrupt.load(std::sync::atomic::Ordering::Relaxed) {
            interrupted = true;
            break;
        }
    }
    if !a.quiet && !ends.is_empty() && !interrupted {
        eprintln!("stage {} of {}: all the data", ends.len() + 1, ends.len() + 1);
    }
    let lm = LevenbergMarquardt::new().with_patience(a.patience.max(1)).with_xtol(1e-10).with_ftol(1e-14);
    let (best, lm_report) = if interrupted {
        (None, None)
    } else {
        let (done, rep) = lm.minimize(problem::Problem::new(&model, !a.quiet, theta.clone()));
        interrupted = done.interrupted || interrupt.load(std::sync::atomic::Ordering::Relaxed);
        trials.extend(done.trials);
        (done.best, Some(rep))
    };
    simulations += model.simulations.get();
    iterations += model.jacobians.get();
    // Interrupted in a stage: the stage's best values, whose cost over all the data is not known
    // (no run is started after an interrupt).
    let partial = best.is_none().then(|| stages.last().map_or_else(|| p0.clone(), |s| s.parameters.clone()));
    let best = match (best, &partial) {
        (Some(b), _) => b,
        (None, Some(p)) if *p == p0 => initial.clone(),
        (None, Some(p)) => problem::Evaluation {
            p: p.clone(),
            values: Vec::new(),
            residuals: vec![f64::NAN],
            jacobian: None,
        },
        (None, None) => initial.clone(),
    };
    // The statistics need the Jacobian at the result (a finite-difference fit may end on a point
    // whose Jacobian was not needed).
    let jac = match &best.jacobian {
        Some(j) => Some(j.clone()),
        None if !interrupted => {
            let before = model.simulations.get();
            let j = model.evaluate(&best.p, true).ok().and_then(|e| e.jacobian);
            simulations += model.simulations.get() - before;
            j
        }
        None => None,
    };
    let stats = match &jac {
        Some(j) => report::statistics(j, best.cost(), &frees, &best.p),
        None => report::Statistics {
            std_errors: vec![f64::NAN; frees.len()],
            correlation: vec![vec![f64::NAN; frees.len()]; frees.len()],
            singular: Vec::new(),
            unidentifiable: Vec::new(),
        },
    };
    let converged = lm_report.as_ref().is_some_and(|r| r.termination.was_successful()) && !interrupted;
    let termination = match lm_report.as_ref().map(|r| &r.termination) {
        _ if interrupted => "interrupted".to_string(),
        None => "interrupted".to_string(),
        Some(TerminationReason::Converged { ftol, xtol }) => {
            format!(
                "converged ({})",
                if *xtol {
                    "parameters settled"
                } else if *ftol {
                    "cost settled"
                } else {
                    ""
                }
            )
        }
        Some(TerminationReason::ResidualsZero) => "converged (residuals zero)".into(),
        Some(TerminationReason::Orthogonal) => "converged (gradient zero)".into(),
        Some(TerminationReason::LostPatience) => format!(
            "not converged: the optimiser's budget of {} evaluations per parameter in the last stage ran out (--patience)",
            a.patience
        ),
        Some(r) => format!("not converged: {r:?}"),
    };
    let outcome = report::Outcome {
        frees: &frees,
        fitted: &best.p,
        stats: &stats,
        cost_initial: initial.cost(),
        cost_final: best.cost(),
        points: target.points.len(),
        iterations,
        simulations,
        gradient: if a.gradient == Gradient::Exact { "exact" } else { "fd" },
        termination,
        converged,
        signals: target
            .signals
            .iter()
            .map(|s| (s.name.clone(), s.unit.clone(), s.weight, s.default_weight))
            .collect(),
        left_out: target.repeated,
        wall_s: t0.elapsed().as_secs_f64(),
        interrupted,
        trials: &trials,
        stages: &stages,
    };
    if !a.quiet {
        print!("{}", report::table(&outcome));
    }
    for w in &stats.unidentifiable {
        eprintln!("warning: not identifiable from this data: {w}");
    }
    let mut code = ExitCode::SUCCESS;
    if let Some(path) = &a.report {
        let text = serde_json::to_string_pretty(&report::json(&outcome)).expect("the report is JSON") + "\n";
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            code = ExitCode::from(EXIT_IO);
        }
    }
    if let Some(path) = &a.output {
        let (wpaths, wvalues) = written(&nl, &paths, &best.p, &a.set);
        match write::fitted_text(&nl, &wpaths, &wvalues) {
            Ok(text) => {
                if let Err(e) = std::fs::write(path, text) {
                    eprintln!("error: cannot write `{}`: {e}", path.display());
                    code = ExitCode::from(EXIT_IO);
                }
            }
            Err(m) => {
                eprintln!("error: -o: {m}");
                code = ExitCode::from(EXIT_IO);
            }
        }
    }
    if let (Some(path), true) = (&a.plot, best.values.is_empty()) {
        eprintln!(
            "the plot `{}` is not drawn: the fit was interrupted before its values were run on all the data",
            path.display()
        );
    } else if let Some(path) = &a.plot {
        let nout = names.len();
        let panels: Vec<_> = target
            .signals
            .iter()
            .map(|s| crate::analysis::plot::FitPanel {
                name: s.name.clone(),
                unit: s.unit.clone(),
                data: s.data.clone(),
                initial: (0..target.times.len()).map(|i| initial.values[i * nout + s.output]).collect(),
                fitted: (0..target.times.len()).map(|i| best.values[i * nout + s.output]).collect(),
            })
            .collect();
        let title = format!("fit of {} to {}", a.model.display(), a.data.display());
        if let Err(e) = crate::analysis::plot::plot_fit(path, &target.times, &panels, &title) {
            eprintln!("error: {e}");
            code = ExitCode::from(EXIT_IO);
        }
    }
    if interrupted {
        eprintln!("interrupted: the report and -o hold the best values found so far");
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    if !converged {
        eprintln!(
            "error: the fit did not converge ({}); the report holds the best values found",
            outcome.termination
        );
        return ExitCode::from(EXIT_SOLVER);
    }
    code
}

/// What `-o` writes: the free parameters' values, and the `--set` values the fit ran with, so
/// that the file reproduces the fit (the run settings of the command line are the report's).
fn written(
    nl: &crate::netlist::Netlist,
    paths: &[String],
    values: &[f64],
    set: &[String],
) -> (Vec<String>, Vec<f64>) {
    let (mut wpaths, mut wvalues) = (paths.to_vec(), values.to_vec());
    for s in set {
        if let Some((path, _)) = s.split_once('=') {
            let path = path.trim().to_string();
            if !wpaths.contains(&path) {
                if let Ok(v) = nl.parameter_si(&path) {
                    wpaths.push(path);
                    wvalues.push(v);
                }
            }
        }
    }
    (wpaths, wvalues)
}
