//! The command line: arguments parsed into a validated configuration in one place, each command a
//! function, errors printed once with their location and a non-zero exit code.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::model::{param, Causality};
use crate::netlist::Diagnostic;
use crate::solver::{self, Event, Sink};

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
    /// Simulate a model and write its outputs as CSV.
    Simulate {
        /// Model file (RON).
        model: PathBuf,
        /// Results file [default: the model's name with `.csv`, in the current directory].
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
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Compare two runs signal by signal; each is a model (simulated now) or a results CSV.
    Compare(CompareArgs),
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
        Command::Simulate { model, output, stop, rtol, atol, set, linear_solver, events, plot, quiet } => {
            simulate(SimulateArgs {
                model,
                output,
                overrides: RunOverrides { stop, rtol, atol, linear_solver },
                set,
                events,
                plot,
                quiet,
            })
        }
        Command::Compare(args) => compare(&args),
        Command::Check { model } => check(&model),
        Command::Components { name } => components(name.as_deref()),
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

/// Run settings given on the command line, over the model file's: the one place where the
/// command line changes a run's [`crate::netlist::Settings`].
#[derive(Clone, Copy, Debug, Default)]
struct RunOverrides {
    stop: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    linear_solver: Option<solver::LinearSolver>,
}

impl RunOverrides {
    /// Applies the options to `settings` and checks the result with the validator the parser
    /// applies to the file ([`crate::netlist::Settings::check`]). The file's settings passed it,
    /// so a failure is the command line's: the message names the options involved (`--stop nan`,
    /// or `--stop` for an `output_step` too small for the longer run).
    fn apply(&self, settings: &mut crate::netlist::Settings) -> Result<(), String> {
        let options =
            [("stop", "--stop", self.stop), ("rtol", "--rtol", self.rtol), ("atol", "--atol", self.atol)];
        let mut s = settings.clone();
        s.stop = self.stop.unwrap_or(s.stop);
        s.rtol = self.rtol.unwrap_or(s.rtol);
        s.atol = self.atol.unwrap_or(s.atol);
        s.linear_solver = self.linear_solver.unwrap_or(s.linear_solver);
        s.check().map_err(|b| {
            let named: Vec<String> = options
                .iter()
                .filter_map(|&(key, flag, v)| {
                    v.filter(|_| key == b.key || b.with.contains(&key)).map(|v| format!("{flag} {v}"))
                })
                .collect();
            if named.is_empty() {
                format!("setting {}", b.message)
            } else {
                format!("{}: {}", named.join(", "), b.message)
            }
        })?;
        *settings = s;
        Ok(())
    }
}

struct SimulateArgs {
    model: PathBuf,
    output: Option<PathBuf>,
    overrides: RunOverrides,
    set: Vec<String>,
    events: Option<PathBuf>,
    plot: Option<PathBuf>,
    quiet: bool,
}

/// Streams rows to a CSV file and events to another.
struct CsvSink {
    out: csv::Writer<BufWriter<File>>,
    events: Option<csv::Writer<BufWriter<File>>>,
    row: Vec<String>,
    /// Rows are flushed to the file at least once a second, so that what was computed survives a
    /// crash or a kill.
    last_flush: Instant,
}

impl CsvSink {
    fn new(out: csv::Writer<BufWriter<File>>, events: Option<csv::Writer<BufWriter<File>>>) -> Self {
        CsvSink { out, events, row: Vec::new(), last_flush: Instant::now() }
    }
    fn flush_now(&mut self) -> std::io::Result<()> {
        self.out.flush()?;
        if let Some(e) = &mut self.events {
            e.flush()?;
        }
        self.last_flush = Instant::now();
        Ok(())
    }
}

impl Sink for CsvSink {
    fn header(&mut self, names: &[String], _units: &[String]) -> std::io::Result<()> {
        let mut h = vec!["t".to_string()];
        h.extend(names.iter().cloned());
        self.out.write_record(&h)?;
        if let Some(e) = &mut self.events {
            e.write_record(["t", "component", "event", "direction"])?;
        }
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.row.clear();
        self.row.push(format!("{t:.9}"));
        self.row.extend(values.iter().map(|v| format!("{v:.12e}")));
        self.out.write_record(&self.row)?;
        if self.last_flush.elapsed() >= std::time::Duration::from_secs(1) {
            self.flush_now()?;
        }
        Ok(())
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        if let Some(w) = &mut self.events {
            let dir = match e.direction {
                1 => "rising",
                -1 => "falling",
                _ => "time",
            };
            w.write_record([format!("{:.12}", e.t), e.component.clone(), e.event.clone(), dir.to_string()])?;
        }
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.flush_now()
    }
}

fn partial_path(p: &Path) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn simulate(a: SimulateArgs) -> ExitCode {
    let t0 = Instant::now();
    let mut nl = match load_model(&a.model) {
        Ok(n) => n,
        Err(code) => return code,
    };
    for s in &a.set {
        if let Err(d) = nl.set_parameter(s) {
            return usage_diagnostic(&d);
        }
    }
    if let Err(m) = a.overrides.apply(&mut nl.simulation) {
        return usage_error(m);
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
    let open = |p: &Path| -> Result<csv::Writer<BufWriter<File>>, String> {
        File::create(p)
            .map(|f| csv::Writer::from_writer(BufWriter::new(f)))
            .map_err(|e| format!("cannot write `{}`: {e}", p.display()))
    };
    let mut sink = match (open(&partial), a.events.as_deref().map(open).transpose()) {
        (Ok(out), Ok(events)) => CsvSink::new(out, events),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
    };
    // SIGINT and SIGTERM end the run cleanly at the next step: the partial file is complete up
    // to the last output time and the exit code is 130.
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A handler that cannot be installed (one is already there) only loses the clean stop.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    opts.interrupt = Some(interrupt);
    let mut memory = a.plot.as_ref().map(|_| solver::Memory::default());
    let result = match memory.as_mut() {
        Some(mem) => solver::simulate(dae, &opts, &mut Tee { first: &mut sink, second: mem }),
        None => solver::simulate(dae, &opts, &mut sink),
    };
    drop(sink);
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
                let s = f.summary;
                eprintln!(
                    "  {} steps, {} residual and {} Jacobian evaluations, {} events before the failure",
                    s.stats.steps,
                    s.stats.residual_evals,
                    s.stats.jacobian_evals,
                    s.events.len()
                );
            }
            if matches!(f.error, solver::SolveError::Interrupted { .. }) {
                return ExitCode::from(EXIT_INTERRUPTED);
            }
            ExitCode::from(EXIT_SOLVER)
        }
    }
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
        println!(
            "  {} events ({} found inside a step by the interior scan, which examined {} of the steps): {}",
            s.events.len(),
            s.interior_events,
            s.steps_scanned,
            list.join(", ")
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

fn check(model: &Path) -> ExitCode {
    let t0 = Instant::now();
    let nl = match load_model(model) {
        Ok(n) => n,
        Err(code) => return code,
    };
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
    print_warnings(&dae);
    let s = &dae.stats;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}: ok ({:.1} ms)", model.display(), t0.elapsed().as_secs_f64() * 1e3);
    let _ = writeln!(out, "  components  {}", s.components);
    let _ = writeln!(out, "  nodes       {}", s.nodes);
    let _ = writeln!(
        out,
        "  before alias elimination: {} unknowns, {} equations",
        s.raw_unknowns, s.raw_equations
    );
    let after_alias = s.raw_unknowns - s.eliminated;
    let _ = writeln!(
        out,
        "  after alias elimination:  {after_alias} unknowns, {after_alias} equations ({} eliminated)",
        s.eliminated
    );
    let _ = writeln!(
        out,
        "  after substitution:       {} unknowns for IDA ({} algebraic unknowns computed from explicit equations)",
        dae.n, s.substituted
    );
    if s.merged > 0 {
        let _ = writeln!(
            out,
            "  merged states:            {} (integrals of a rate another state already integrates, kept as offsets)",
            s.merged
        );
    }
    if s.substituted > 0 {
        let _ = writeln!(
            out,
            "  residual evaluation:      {} component evaluations in causal order",
            s.evaluations
        );
    }
    let _ = writeln!(out, "  IDA sees: differential {}, algebraic {}", s.differential, s.algebraic);
    let _ =
        writeln!(out, "  Jacobian nonzeros {} ({:.1} per row)", s.nnz, s.nnz as f64 / dae.n.max(1) as f64);
    let _ = writeln!(out, "  surfaces {}, modes {}, time events {}", s.surfaces, s.modes, s.time_events);
    if dae.comps.len() <= 50 {
        let _ = writeln!(out, "  components (in file order):");
        let in_file_order = nl.components.iter().filter_map(|d| dae.comps.iter().find(|c| c.name == d.name));
        for c in in_file_order {
            let surf: Vec<&str> = dae.surfaces[c.surf0..c.surf0 + c.nsurf].iter().map(|x| x.name).collect();
            let _ = writeln!(
                out,
                "    {:<16} {:<18} {} equations{}",
                c.name,
                c.type_name,
                c.neq,
                if surf.is_empty() { String::new() } else { format!(", surfaces: {}", surf.join(", ")) }
            );
        }
    }
    if !nl.outputs.is_empty() && dae.outputs.len() <= 50 {
        let cols: Vec<String> = dae
            .outputs
            .iter()
            .map(|o| if o.unit == "1" { o.name.clone() } else { format!("{} [{}]", o.name, o.unit) })
            .collect();
        let _ = writeln!(out, "  outputs: {}", cols.join(", "));
    }
    // The process ends here: freeing hundreds of thousands of small allocations one by one
    // would only delay the exit (about 3 % of `check`'s instructions for a 10^5-component model).
    std::mem::forget(dae);
    std::mem::forget(nl);
    ExitCode::SUCCESS
}

fn components(name: Option<&str>) -> ExitCode {
    let reg = crate::library::REGISTRY;
    let mut out = std::io::stdout().lock();
    let Some(name) = name else {
        let mut domain = "";
        for t in reg {
            if t.domain != domain {
                domain = t.domain;
                let _ = writeln!(out, "{domain}:");
            }
            let _ = writeln!(out, "  {:<18} {}", t.name, t.summary);
        }
        let _ =
            writeln!(out, "\n`kirchhoff components NAME` shows ports, parameters, variables and equations.");
        return ExitCode::SUCCESS;
    };
    let Some(t) = reg.iter().find(|t| t.name == name) else {
        let mut d =
            Diagnostic::new("kirchhoff::unknown_component_type", format!("no component type `{name}`"));
        if let Some(s) = crate::netlist::did_you_mean(name, reg.iter().map(|t| t.name)) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        return usage_diagnostic(&d);
    };
    let _ = writeln!(out, "{} ({}): {}\n", t.name, t.domain, t.summary);
    let _ = writeln!(out, "Equations:\n  {}\n", t.doc);
    match t.example() {
        Ok(m) => {
            let _ = writeln!(out, "Ports:");
            for p in m.ports() {
                let kind = match p.causality {
                    Causality::Acausal => {
                        let (a, au) = p.domain.across();
                        let th = p.domain.through().map_or(String::new(), |(n, u)| {
                            format!(", {n} [{u}] positive into the component")
                        });
                        format!("{}: {a} [{au}]{th}", p.domain.name())
                    }
                    Causality::Input { default: None } => "signal input".into(),
                    Causality::Input { default: Some(d) } => format!("signal input (unconnected: {d})"),
                    Causality::Output => "signal output".into(),
                };
                let _ = writeln!(out, "  {:<10} {kind} — {}", p.name, p.doc);
            }
            // Own variables, then the other names of port slots: all are output paths.
            let vars: Vec<_> = m.variables().into_iter().map(|v| (v.name, v.unit, v.doc)).collect();
            let views = m.views().into_iter().map(|v| (v.name, v.unit, v.doc));
            let vars: Vec<_> = vars.into_iter().chain(views).collect();
            if !vars.is_empty() {
                let _ = writeln!(out, "Variables:");
                for (name, unit, doc) in vars {
                    let _ = writeln!(out, "  {name:<10} [{unit}] {doc}");
                }
            }
        }
        Err(e) => {
            let _ = writeln!(out, "(ports depend on parameters: {e})");
        }
    }
    if !t.params.is_empty() {
        let _ = writeln!(out, "Parameters:");
        for p in t.params {
            let def = match p.default {
                param::Default::Required => "required".to_string(),
                param::Default::Scalar(v) => format!("default {v}"),
                param::Default::List(l) => format!("default {l:?}"),
            };
            let check = p.check.describe();
            let _ = writeln!(
                out,
                "  {:<12} [{}] {def}{} — {}",
                p.name,
                p.unit,
                if check.is_empty() { String::new() } else { format!(", {check}") },
                p.doc
            );
        }
        if t.params.iter().any(|p| p.unit == "any") {
            let _ = writeln!(
                out,
                "  [any]: a number (SI) or a quantity with a unit (\"7400 V/m\", \"30 mm\"); a unit given here \
                 sets the units the compiler infers for the signals (a bare number's unit is unknown; \
                 a factor of exactly ±1 is a sign)"
            );
        }
    }
    ExitCode::SUCCESS
}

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

/// Sends the run to two sinks: the CSV file and memory (for the plot).
struct Tee<'a> {
    first: &'a mut dyn Sink,
    second: &'a mut dyn Sink,
}

impl Sink for Tee<'_> {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        self.first.header(names, units)?;
        self.second.header(names, units)
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.first.row(t, values)?;
        self.second.row(t, values)
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        self.first.event(e)?;
        self.second.event(e)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.first.finish()?;
        self.second.finish()
    }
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

fn usage_error(message: String) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(EXIT_USAGE)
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

fn compare(args: &CompareArgs) -> ExitCode {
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
