//! `kirchhoff export-fmu`: the model as an FMI 2.0 FMU (Model Exchange, Co-Simulation or both).
//!
//! The FMU carries the model file in `resources/` and the runtime shared object
//! (`libkirchhoff_fmi.so`, the crate `kirchhoff-fmi`, with SUNDIALS and KLU linked in) as
//! `binaries/linux64/NAME.so`. The runtime is found next to the `kirchhoff` executable (where
//! `cargo build --release --workspace` puts both), or where `--runtime` or the environment
//! variable `KIRCHHOFF_FMI_RUNTIME` says.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use kirchhoff_fmu::Kinds;

use super::{load_model, EXIT_IO, EXIT_MODEL, EXIT_USAGE};

/// The runtime's file name.
const RUNTIME: &str = "libkirchhoff_fmi.so";

/// Which FMI interfaces the FMU offers.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Kind {
    /// Model Exchange: the importer integrates the states.
    Me,
    /// Co-Simulation: IDA inside, `fmi2DoStep`.
    Cs,
    /// Both.
    Both,
}

/// `export-fmu`'s arguments.
#[derive(Args, Debug)]
pub struct ExportFmuArgs {
    /// Model file (RON).
    pub model: PathBuf,
    /// The FMU to write (`NAME.fmu`; NAME becomes the model identifier).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Interfaces offered.
    #[arg(long, value_enum, default_value = "both")]
    pub kind: Kind,
    /// The runtime shared object [default: `libkirchhoff_fmi.so` next to this executable, or
    /// $KIRCHHOFF_FMI_RUNTIME].
    #[arg(long, value_name = "FILE")]
    pub runtime: Option<PathBuf>,
}

/// Where the runtime is: the option, the environment, or next to the executable.
fn find_runtime(given: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = given {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(format!("--runtime {}: no such file", p.display()))
        };
    }
    if let Some(p) = std::env::var_os("KIRCHHOFF_FMI_RUNTIME") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("KIRCHHOFF_FMI_RUNTIME={}: no such file", p.display()))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the kirchhoff executable: {e}"))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    // `cargo build` puts it beside the executable; a test build leaves it in `deps/`.
    for here in [dir.join(RUNTIME), dir.join("deps").join(RUNTIME)] {
        if here.is_file() {
            return Ok(here);
        }
    }
    Err(format!(
        "the FMU runtime {RUNTIME} is not next to {} : build it with `cargo build --release -p kirchhoff-fmi` \
         (or `cargo build --release --workspace`), or name it with --runtime",
        exe.display()
    ))
}

/// Runs `export-fmu`.
pub fn export_fmu(args: &ExportFmuArgs) -> ExitCode {
    if args.output.extension().and_then(|e| e.to_str()) != Some("fmu") {
        eprintln!("error: -o {}: an FMU's file name ends in .fmu", args.output.display());
        return ExitCode::from(EXIT_USAGE);
    }
    let runtime = match find_runtime(args.runtime.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
    };
    let netlist = match load_model(&args.model) {
        Ok(n) => n,
        Err(code) => return code,
    };
    let text = match std::fs::read_to_string(&args.model) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", args.model.display());
            return ExitCode::from(EXIT_IO);
        }
    };
    let kinds = match args.kind {
        Kind::Me => Kinds::ModelExchange,
        Kind::Cs => Kinds::CoSimulation,
        Kind::Both => Kinds::Both,
    };
    match kirchhoff_fmu::export(&netlist, &text, &runtime, &args.output, kinds) {
        Ok(e) => {
            let count =
                |f: fn(&kirchhoff_fmu::Role) -> bool| e.vars.all.iter().filter(|v| f(&v.role)).count();
            println!(
                "{}: {} ({:?}), {} inputs, {} outputs, {} parameters, {} continuous states, {} event indicators; {:.1} MB (binary {:.1} MB)",
                args.output.display(),
                e.model_identifier,
                kinds,
                count(|r| matches!(r, kirchhoff_fmu::Role::Input { .. })),
                count(|r| matches!(r, kirchhoff_fmu::Role::Output(_))),
                count(|r| matches!(r, kirchhoff_fmu::Role::Parameter(_))),
                e.vars.states.len(),
                e.event_indicators,
                e.bytes as f64 / 1e6,
                e.binary_bytes as f64 / 1e6,
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}: {e}", args.model.display());
            let _ = std::fs::remove_file(&args.output);
            ExitCode::from(if e.starts_with("writing") || e.starts_with("cannot") {
                EXIT_IO
            } else {
                EXIT_MODEL
            })
        }
    }
}
