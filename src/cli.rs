//! The command line: arguments parsed into a validated configuration in one place, each command a
//! function, errors printed once with their location and a non-zero exit code.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::model::{param, Causality, Params};
use crate::netlist::Diagnostic;
use crate::solver::{self, Event, Sink};

/// Exit code for a model that does not parse or compile.
pub const EXIT_MODEL: u8 = 1;
/// Exit code for a solver failure (results up to the failure are kept in a `.partial` file).
pub const EXIT_SOLVER: u8 = 3;
/// Exit code for an I/O problem writing results.
pub const EXIT_IO: u8 = 4;

/// Acausal multi-domain physical modelling, solved with SUNDIALS IDA.
#[derive(Parser, Debug)]
#[command(name = "kirchhoff", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Linear solver choice on the command line.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum LinearSolverArg {
    /// By size.
    Auto,
    /// Dense LU.
    Dense,
    /// Sparse KLU.
    Klu,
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
        linear_solver: Option<LinearSolverArg>,
        /// Write the event log as CSV (`t,component,event,direction`).
        #[arg(long)]
        events: Option<PathBuf>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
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
        Command::Simulate { model, output, stop, rtol, atol, set, linear_solver, events, quiet } => {
            simulate(SimulateArgs { model, output, stop, rtol, atol, set, linear_solver, events, quiet })
        }
        Command::Check { model } => check(&model),
        Command::Components { name } => components(name.as_deref()),
        Command::Generate { kind, n, output } => generate(kind, n, output.as_deref()),
    }
}

fn generate(kind: GenerateKind, n: usize, output: Option<&Path>) -> ExitCode {
    if n == 0 {
        eprintln!("error: N must be at least 1");
        return ExitCode::from(EXIT_MODEL);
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

fn model_error(d: &Diagnostic) -> ExitCode {
    eprint!("{}", d.render());
    ExitCode::from(EXIT_MODEL)
}

struct SimulateArgs {
    model: PathBuf,
    output: Option<PathBuf>,
    stop: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    set: Vec<String>,
    linear_solver: Option<LinearSolverArg>,
    events: Option<PathBuf>,
    quiet: bool,
}

/// Streams rows to a CSV file and events to another.
struct CsvSink {
    out: csv::Writer<BufWriter<File>>,
    events: Option<csv::Writer<BufWriter<File>>>,
    row: Vec<String>,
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
        self.out.flush()?;
        if let Some(e) = &mut self.events {
            e.flush()?;
        }
        Ok(())
    }
}

fn partial_path(p: &Path) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn simulate(a: SimulateArgs) -> ExitCode {
    let t0 = Instant::now();
    let mut nl = match crate::load(&a.model) {
        Ok(n) => n,
        Err(d) => return model_error(&d),
    };
    for s in &a.set {
        if let Err(d) = nl.set_parameter(s) {
            return model_error(&d);
        }
    }
    if let Some(s) = a.stop {
        if s <= nl.simulation.start {
            return model_error(&Diagnostic::new(
                "kirchhoff::bad_setting",
                format!("--stop {s} is not after the start time {}", nl.simulation.start),
            ));
        }
        nl.simulation.stop = s;
    }
    for (flag, v) in [("--rtol", a.rtol), ("--atol", a.atol)] {
        if let Some(v) = v {
            if !(v > 0.0 && v.is_finite()) {
                return model_error(&Diagnostic::new(
                    "kirchhoff::bad_setting",
                    format!("{flag} must be a positive number, got {v}"),
                ));
            }
        }
    }
    if let Some(r) = a.rtol {
        nl.simulation.rtol = r;
    }
    if let Some(x) = a.atol {
        nl.simulation.atol = x;
    }
    let t_parse = t0.elapsed();
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
    let t_compile = t0.elapsed() - t_parse;
    let mut opts = crate::options(&nl.simulation);
    match a.linear_solver {
        Some(LinearSolverArg::Dense) => opts.linear_solver = Some(solver::LinearSolver::Dense),
        Some(LinearSolverArg::Klu) => opts.linear_solver = Some(solver::LinearSolver::Klu),
        Some(LinearSolverArg::Auto) => opts.linear_solver = None,
        None => {}
    }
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
        (Ok(out), Ok(events)) => CsvSink { out, events, row: Vec::new() },
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
    };
    let result = solver::simulate(dae, &opts, &mut sink);
    drop(sink);
    match result {
        Ok(s) => {
            if let Err(e) = std::fs::rename(&partial, &out) {
                eprintln!("error: cannot move results to `{}`: {e}", out.display());
                return ExitCode::from(EXIT_IO);
            }
            if !a.quiet {
                print_summary(&a.model, &out, &s, t_parse, t_compile, t0.elapsed());
            }
            ExitCode::SUCCESS
        }
        Err(f) => {
            eprintln!("error: {}: {}", a.model.display(), f.error);
            eprintln!(
                "  results up to t = {:.9} s ({} rows) are in `{}` (incomplete run)",
                f.summary.t_end,
                f.summary.rows,
                partial.display()
            );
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
    let counts = s.event_counts();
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
    let nl = match crate::load(model) {
        Ok(n) => n,
        Err(d) => return model_error(&d),
    };
    let dae = match crate::compiler::compile(&nl) {
        Ok(d) => d,
        Err(d) => return model_error(&d),
    };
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
    let _ = writeln!(
        out,
        "  after:                    {} unknowns, {} equations ({} eliminated)",
        dae.n, dae.n, s.eliminated
    );
    let _ = writeln!(out, "  differential {}, algebraic {}", s.differential, s.algebraic);
    let _ =
        writeln!(out, "  Jacobian nonzeros {} ({:.1} per row)", s.nnz, s.nnz as f64 / dae.n.max(1) as f64);
    let _ = writeln!(out, "  surfaces {}, modes {}, time events {}", s.surfaces, s.modes, s.time_events);
    if dae.comps.len() <= 50 {
        let _ = writeln!(out, "  components:");
        for c in &dae.comps {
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
        return model_error(&d);
    };
    let _ = writeln!(out, "{} ({}): {}\n", t.name, t.domain, t.summary);
    let _ = writeln!(out, "Equations:\n  {}\n", t.doc);
    match (t.build)(&Params::defaults_or_examples(t.params)) {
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
            let vars = m.variables();
            if !vars.is_empty() {
                let _ = writeln!(out, "Variables:");
                for v in vars {
                    let _ = writeln!(out, "  {:<10} [{}] {}", v.name, v.unit, v.doc);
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
    }
    ExitCode::SUCCESS
}
