//! The command line: arguments parsed into a validated configuration in one place, each command a
//! function, errors printed once with their location and a non-zero exit code.
//!
//! Each command has its module (`simulate`, `compare`, `check`, `components`, `sweep` with
//! `sweep-merge`; `generate` is here); `progress` holds the progress bars; `overrides` is where the command line's run settings are laid over a model file's and
//! checked with the same validator as the file's.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crate::netlist::Diagnostic;
use crate::solver;

mod check;
mod compare;
mod components;
mod export_fmu;
mod fit;
mod linearize;
mod overrides;
mod profile;
mod progress;
mod simulate;
mod sinks;
mod sweep;

pub use compare::CompareArgs;
pub use export_fmu::ExportFmuArgs;
pub use fit::{FitArgs, Gradient};
pub use linearize::LinearizeArgs;
use overrides::RunOverrides;
use simulate::SimulateArgs;
pub use sweep::{Format, Method, SweepArgs, SweepMergeArgs};

// The exit codes, as the README's table lists them.
/// Exit code for a model (or a results file) that does not parse or compile, including a bad
/// value in its `simulation` block.
pub const EXIT_MODEL: u8 = 1;
/// Exit code for command-line arguments that cannot be used, in every command: a bad `--stop`,
/// `--rtol`, `--atol`, `--set`, `--map` or `--tol`, a `--plot` name that is neither `.png` nor
/// `.svg`, an unknown component type, an unknown signal.
pub const EXIT_USAGE: u8 = 2;
/// Exit code for a solver failure (results up to the failure are kept in a `.partial` file).
pub const EXIT_SOLVER: u8 = 3;
/// Exit code for a run ended by SIGINT or SIGTERM (results up to then kept in the `.partial` file).
pub const EXIT_INTERRUPTED: u8 = 130;
/// Exit code for a file that cannot be read or written (a model, a results CSV, `-o`, `--events`,
/// a plot).
pub const EXIT_IO: u8 = 4;
/// Exit code of `compare` when a `--tol` is exceeded.
pub const EXIT_TOLERANCE: u8 = 5;

/// Acausal multi-domain physical modelling, solved with SUNDIALS IDA.
#[derive(Parser, Debug)]
#[command(name = "kirchhoff", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a model and write its outputs as CSV (or a MATLAB MAT file).
    Simulate {
        /// Model file (RON).
        model: PathBuf,
        /// Results file: CSV, or a MATLAB Level 5 MAT file when it ends in `.mat` [default: the
        /// model's name with `.csv`, in the current directory].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Stop time [s], overriding the model's.
        #[arg(long)]
        stop: Option<f64>,
        /// Relative tolerance, overriding the model's.
        #[arg(long)]
        rtol: Option<f64>,
        /// Absolute tolerance, overriding the model's.
        #[arg(long)]
        atol: Option<f64>,
        /// Set a parameter: `component.parameter=value`, value in SI or with a unit ("2 kOhm").
        #[arg(long = "set", value_name = "COMPONENT.PARAMETER=VALUE")]
        set: Vec<String>,
        /// Linear solver.
        #[arg(long, value_enum)]
        linear_solver: Option<solver::LinearSolver>,
        /// Write the event log as CSV (`t,component,event,direction`).
        #[arg(long)]
        events: Option<PathBuf>,
        /// Plot the outputs, one panel per output (`.png` or `.svg`).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Write each component's activity (energy exchanged, ∫|P| dt, and its share of the
        /// total: Amesim's activity index) as CSV.
        #[arg(long, value_name = "FILE")]
        activity: Option<PathBuf>,
        /// Which variables to write: the model's declared `outputs`, or `all` — every variable
        /// of every component (ports' across and through variables, own variables) by its path,
        /// with its unit.
        #[arg(long, value_enum, default_value = "declared")]
        outputs: OutputSet,
        /// Print the run's profile to stderr: where the time went (residual, Jacobian, IDA,
        /// event location, restarts, output), which unknowns limit the step size, what each
        /// kind of event costs, and each component's share of the residual.
        #[arg(long)]
        profile: bool,
        /// Write the run's profile as JSON.
        #[arg(long, value_name = "FILE")]
        profile_json: Option<PathBuf>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Compare two runs signal by signal; each is a model (simulated now) or a results CSV.
    Compare(CompareArgs),
    /// Linearize a model at an operating point: A, B, C, D, its modes, frequency response and
    /// loop margins.
    Linearize(LinearizeArgs),
    /// Export a model as an FMI 2.0 FMU (Model Exchange and/or Co-Simulation) for Simulink,
    /// OpenModelica, FMPy and other importers.
    ExportFmu(ExportFmuArgs),
    /// Run a parameter study: many cases of one model in parallel, each case's outputs and a
    /// summary (one row per case) in a study folder.
    Sweep(SweepArgs),
    /// Merge the folders of a study's shards into one study folder.
    SweepMerge(SweepMergeArgs),
    /// Fit a model's parameters to a results file: least squares with exact gradients from the
    /// run's forward sensitivities; standard errors, correlations and the fitted model file.
    Fit(FitArgs),
    /// Compile a model without solving and print its structure.
    Check {
        /// Model file (RON).
        model: PathBuf,
    },
    /// Document the component library (all types, or one in detail).
    Components {
        /// A component type name.
        name: Option<String>,
    },
    /// Write a generated model (for scaling tests): an RC ladder or a hydraulic line.
    Generate {
        /// Which model.
        #[arg(value_enum)]
        kind: GenerateKind,
        /// Number of ladder sections or line segments (about half the component count).
        n: usize,
        /// Output file [default: standard output].
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

/// Which variables `simulate` writes.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum OutputSet {
    /// The model's `outputs`.
    Declared,
    /// Every variable of every component.
    All,
}

/// A generated model (see [`crate::generate`]).
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum GenerateKind {
    /// RC ladder: a voltage source, N resistors in series, a capacitor to ground after each.
    Ladder,
    /// N volumes and orifices in series, from a flow source to a tank.
    HydraulicLine,
}

/// Runs the parsed command line.
pub fn main(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Simulate {
            model,
            output,
            stop,
            rtol,
            atol,
            set,
            linear_solver,
            events,
            plot,
            activity,
            outputs,
            profile,
            profile_json,
            quiet,
        } => simulate::simulate(SimulateArgs {
            model,
            output,
            overrides: RunOverrides { stop, rtol, atol, linear_solver },
            set,
            events,
            plot,
            activity,
            all_outputs: outputs == OutputSet::All,
            profile,
            profile_json,
            quiet,
        }),
        Command::Compare(args) => compare::compare(&args),
        Command::Linearize(args) => linearize::linearize(&args),
        Command::ExportFmu(args) => export_fmu::export_fmu(&args),
        Command::Sweep(args) => sweep::sweep(&args),
        Command::SweepMerge(args) => sweep::merge(&args),
        Command::Fit(args) => fit::fit(&args),
        Command::Check { model } => check::check(&model),
        Command::Components { name } => components::components(name.as_deref()),
        Command::Generate { kind, n, output } => generate(kind, n, output.as_deref()),
    }
}

fn generate(kind: GenerateKind, n: usize, output: Option<&Path>) -> ExitCode {
    if n == 0 {
        return usage_error("N must be at least 1".into());
    }
    let text = match kind {
        GenerateKind::Ladder => crate::generate::rc_ladder(n),
        GenerateKind::HydraulicLine => crate::generate::hydraulic_line(n, Default::default()),
    };
    let written = match output {
        Some(p) => std::fs::write(p, text).map_err(|e| format!("cannot write `{}`: {e}", p.display())),
        None => std::io::stdout().lock().write_all(text.as_bytes()).map_err(|e| e.to_string()),
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_IO)
        }
    }
}

/// The compiler's warnings, on standard error.
fn print_warnings(dae: &crate::compiler::Dae) {
    for w in &dae.warnings {
        eprint!("{}", w.render());
    }
}

fn model_error(d: &Diagnostic) -> ExitCode {
    eprint!("{}", d.render());
    ExitCode::from(EXIT_MODEL)
}

/// A command-line argument that cannot be used, reported as a diagnostic (a `--set`).
fn usage_diagnostic(d: &Diagnostic) -> ExitCode {
    eprint!("{}", d.render());
    ExitCode::from(EXIT_USAGE)
}

/// Reads and parses a model file: `Err` is the exit code after the error was printed (I/O for a
/// file that cannot be read, model otherwise).
fn load_model(path: &Path) -> Result<crate::netlist::Netlist, ExitCode> {
    crate::load(path).map_err(|d| {
        eprint!("{}", d.render());
        ExitCode::from(if d.code == crate::IO_ERROR { EXIT_IO } else { EXIT_MODEL })
    })
}

/// [`load_model`], then the command line's `--set` values and run settings applied to it, in
/// that order: `Err` is the exit code after the error was printed (usage for a `--set` or a
/// setting that cannot be used).
fn prepared_model(
    path: &Path,
    sets: &[String],
    overrides: RunOverrides,
) -> Result<crate::netlist::Netlist, ExitCode> {
    let mut nl = load_model(path)?;
    for s in sets {
        nl.set_parameter(s).map_err(|d| usage_diagnostic(&d))?;
    }
    overrides.apply(&mut nl.simulation).map_err(usage_error)?;
    Ok(nl)
}

fn usage_error(message: String) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(EXIT_USAGE)
}
