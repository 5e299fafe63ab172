//! `kirchhoff linearize`: the linear plant at an operating point, its modes, frequency response
//! and loop margins, as JSON or a MATLAB/Octave script.

use std::path::PathBuf;
use std::process::ExitCode;

use kirchhoff_linear::{self as linear, frequency, margins, modal, write, StateSpace};

use super::{model_error, prepared_model, usage_diagnostic, usage_error, RunOverrides};
use super::{EXIT_INTERRUPTED, EXIT_IO, EXIT_MODEL, EXIT_SOLVER};
use crate::linearize::harness::InputPoint;
use crate::linearize::{self, Linearized, Request};
use crate::solver::{self, SolveError};

/// File format of `-o`.
#[derive(Clone, Copy, Debug, clap::ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// JSON: names, A, B, C, D (row-major), eigenvalues, operating point.
    Json,
    /// A MATLAB/Octave script defining A, B, C, D and `sys = ss(...)` with names.
    M,
}

/// The arguments of `kirchhoff linearize`.
#[derive(clap::Args, Debug)]
pub struct LinearizeArgs {
    /// Model file (RON).
    pub model: PathBuf,
    /// Operating point: a time [s] (the model is simulated from its start to it), with or without
    /// a unit ("2", "2 s", "500 ms"), or `steady`: the steady state with the inputs held, found by
    /// Newton from the simulated state at the model's stop time.
    #[arg(long, value_name = "T")]
    pub at: String,
    /// An additive input on a signal (a block output such as `x_cmd.y`, or a source's signal
    /// input such as `external.f`); feedback stays closed. Repeat for several.
    #[arg(long = "input", value_name = "PATH")]
    pub inputs: Vec<String>,
    /// An input that cuts the loop at a signal: its value becomes the input, whatever drove it no
    /// longer does (`--open-input limit.y`). Repeat for several.
    #[arg(long = "open-input", value_name = "PATH")]
    pub open_inputs: Vec<String>,
    /// An output: a name of the model's outputs or a variable path. Repeat for several.
    #[arg(long = "output", value_name = "NAME")]
    pub outputs: Vec<String>,
    /// Write the linear model to this file.
    #[arg(short = 'o', long = "out", value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Format of `-o` [default: by extension, `.m` for MATLAB, else JSON].
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Bode plot of every input → output pair (`.png` or `.svg`).
    #[arg(long, value_name = "FILE")]
    pub bode: Option<PathBuf>,
    /// Open the loop at this signal and report its gain and phase margins.
    #[arg(long = "loop", value_name = "PATH")]
    pub loop_at: Option<String>,
    /// Set a parameter: `component.parameter=value`.
    #[arg(long = "set", value_name = "COMPONENT.PARAMETER=VALUE")]
    pub set: Vec<String>,
    /// Relative tolerance of the run to the operating point, overriding the model's.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance, overriding the model's.
    #[arg(long)]
    pub atol: Option<f64>,
}

/// The operating time from `--at`.
fn operating_time(s: &str) -> Result<f64, String> {
    let t = match s.trim().parse::<f64>() {
        Ok(v) => v,
        Err(_) => crate::model::units::parse_quantity(s, "s").map_err(|e| format!("--at `{s}`: {e}"))?,
    };
    if !(t.is_finite() && t >= 0.0) {
        return Err(format!("--at `{s}`: the operating time must be finite and not negative"));
    }
    Ok(t)
}

pub(super) fn linearize(a: &LinearizeArgs) -> ExitCode {
    let overrides = RunOverrides { stop: None, rtol: a.rtol, atol: a.atol, linear_solver: None };
    let nl = match prepared_model(&a.model, &a.set, overrides) {
        Ok(n) => n,
        Err(code) => return code,
    };
    let at = match operating_time(&a.at) {
        _ if a.at.trim() == "steady" => linearize::At::Steady,
        Ok(t) if t <= nl.simulation.start => {
            return usage_error(format!(
                "--at {t} s: the operating time must be after the model's start ({} s), which the run starts from",
                nl.simulation.start
            ))
        }
        Ok(t) => linearize::At::Time(t),
        Err(m) => return usage_error(format!("{m} (or `steady`)")),
    };
    if let Some(Err(e)) = a.bode.as_deref().map(crate::analysis::plot::check_path) {
        return usage_error(format!("--bode: {e}"));
    }
    if let Some(p) = a.inputs.iter().chain(&a.open_inputs).chain(&a.loop_at).find(|p| p.starts_with("__lin_"))
    {
        return usage_error(format!("input `{p}`: `__lin_` names are the linearizer's own points"));
    }
    if a.bode.is_some() && (a.inputs.is_empty() && a.open_inputs.is_empty() || a.outputs.is_empty()) {
        return usage_error(
            "--bode plots the input → output pairs: it needs --input (or --open-input) and --output".into(),
        );
    }
    if a.format.is_some() && a.out.is_none() {
        return usage_error("--format chooses the format of -o FILE: give -o too".into());
    }
    if a.inputs.is_empty() && a.open_inputs.is_empty() && a.loop_at.is_none() {
        return usage_error("no input: name one with --input or --open-input (or a loop with --loop)".into());
    }
    let mut inputs: Vec<InputPoint> =
        a.inputs.iter().map(|p| InputPoint { path: p.clone(), open: false }).collect();
    inputs.extend(a.open_inputs.iter().map(|p| InputPoint { path: p.clone(), open: true }));
    let req = Request { at, inputs, outputs: a.outputs.clone(), loop_at: a.loop_at.clone() };
    let opts = solver::Options::new(nl.simulation.clone());
    let lins = match linearize::linearize(&nl, &req, &opts) {
        Ok(l) => l,
        Err(linearize::Error::Model(d)) if d.code == "kirchhoff::linearize_input" => {
            return usage_diagnostic(&d)
        }
        Err(linearize::Error::Model(d)) if d.code == "kirchhoff::linearize_output" => {
            return usage_diagnostic(&d)
        }
        // An output named on the command line has no place in the file to point at.
        Err(linearize::Error::Model(d)) if d.code == "kirchhoff::unknown_output" => {
            return usage_error(format!("--output: {}", d.message))
        }
        Err(linearize::Error::Model(d)) => return model_error(&d),
        Err(linearize::Error::Solve(f)) => {
            eprintln!("error: the run to the operating point failed: {}", f.error);
            let code = if matches!(f.error, SolveError::Interrupted { .. }) {
                EXIT_INTERRUPTED
            } else {
                EXIT_SOLVER
            };
            return ExitCode::from(code);
        }
    };
    match report(a, &lins) {
        Ok(()) => ExitCode::SUCCESS,
        Err((code, m)) => {
            eprintln!("error: {m}");
            ExitCode::from(code)
        }
    }
}

/// The state space of a linearization (an index problem is the model's).
fn state_space(l: &Linearized) -> Result<StateSpace, (u8, String)> {
    linear::state_space(&linearize::descriptor(l)).map_err(|e| (EXIT_MODEL, e.to_string()))
}

/// Prints the results and writes the files.
fn report(a: &LinearizeArgs, lins: &linearize::Linearizations) -> Result<(), (u8, String)> {
    let l = &lins.main;
    let ss = state_space(l)?;
    let modal = modal::modal_analysis(&ss).map_err(|e| (EXIT_MODEL, e.to_string()))?;
    println!(
        "{}: linearized at t = {} s ({} steps to it): {} states, {} inputs, {} outputs",
        a.model.display(),
        l.t,
        lins.summary.stats.steps,
        ss.states.len(),
        ss.inputs.len(),
        ss.outputs.len()
    );
    if !l.modes.is_empty() {
        let modes: Vec<String> = l.modes.iter().map(|(c, m)| format!("{c} {m}")).collect();
        println!("  modes in force: {}", modes.join("; "));
    }
    for n in &l.notes {
        println!("  note: {n}");
    }
    print!("{}", write::modal_table(&ss, &modal));
    let op = linearize::operating_point(l, &ss);
    if let Some(path) = &a.out {
        let m = a.format.unwrap_or(if path.extension().is_some_and(|e| e == "m") {
            Format::M
        } else {
            Format::Json
        });
        let written = match m {
            Format::Json => write::write_json(path, &ss, Some(&modal), &op),
            Format::M => write::write_matlab(path, &ss, Some(&op)),
        };
        written.map_err(|e| (EXIT_IO, e.to_string()))?;
        println!("  written to {}", path.display());
    }
    if let Some(path) = &a.bode {
        if !ss.inputs.is_empty() && !ss.outputs.is_empty() {
            let f = frequency::default_frequencies(&modal);
            let fr = frequency::frequency_response(&ss, &f).map_err(|e| (EXIT_MODEL, e.to_string()))?;
            let title = format!("{} at t = {} s", a.model.display(), l.t);
            write::plot_bode(path, &fr, &title).map_err(|e| (EXIT_IO, e.to_string()))?;
            println!("  Bode plot: {}", path.display());
        }
    }
    if let (Some(lg), Some(at)) = (&lins.loop_gain, &a.loop_at) {
        let ls = state_space(lg)?;
        let lm = modal::modal_analysis(&ls).map_err(|e| (EXIT_MODEL, e.to_string()))?;
        // Crossovers may lie outside the modes' decades: two more on each side.
        let modes = frequency::default_frequencies(&lm);
        let f = frequency::log_grid(modes[0] / 100.0, modes[modes.len() - 1] * 100.0, frequency::PER_DECADE);
        let mut ev = frequency::Evaluator::new(&ls);
        // The loop gain in the 1 + L = 0 convention: the signal returned to the cut is −L times
        // the signal injected.
        let m =
            margins::margins_of(|hz| -ev.pair(hz, 0, 0).unwrap_or(linear::c64::new(f64::NAN, f64::NAN)), &f);
        let show = |v: Option<f64>, unit: &str| v.map_or("none".to_string(), |v| format!("{v:.4} {unit}"));
        println!(
            "  loop at {at}: gain margin {} at {}, phase margin {} at {}",
            show(m.gain_margin_db, "dB"),
            show(m.phase_crossover_hz, "Hz"),
            show(m.phase_margin_deg, "deg"),
            show(m.gain_crossover_hz, "Hz")
        );
    }
    Ok(())
}
