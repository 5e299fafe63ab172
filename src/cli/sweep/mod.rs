//! `kirchhoff sweep`: a parameter study of one model, its cases run in parallel, each case's
//! outputs and one summary row per case in a study folder; `kirchhoff sweep-merge`: shards'
//! folders merged into one.
//!
//! | module | what it holds |
//! |---|---|
//! | `spec` | `--vary COMP.PARAM=SPEC` parsed and checked against the model |
//! | `cases` | the cases' parameter values: grid, random, Latin hypercube |
//! | `shard` | `--shard K/N` and the schedulers' variables |
//! | `run` | one case (netlist clone, parameters set, compiled, solved) and the worker pool |
//! | `record` | a finished case's record (`cases/NNNNN.json`) and the metrics of its outputs |
//! | `study` | `study.json`, the definition that `--resume` and `sweep-merge` check; the summary |
//! | `table` | columns written as Parquet and CSV |
//! | `merge` | `sweep-merge` |

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::{Args, ValueEnum};

use super::{model_error, prepared_model, print_warnings, usage_error, OutputSet, RunOverrides};
use super::{EXIT_INTERRUPTED, EXIT_IO, EXIT_USAGE};
use crate::solver;

mod cases;
mod merge;
mod record;
mod run;
mod shard;
pub(super) mod spec;
mod study;
mod table;

pub use cases::Method;
pub use merge::{merge, SweepMergeArgs};
use study::{RunDef, Study, VaryDef};

/// The format of each case's outputs.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// `cases/NNNNN.parquet`.
    Parquet,
    /// `cases/NNNNN.csv`, as `simulate -o NAME.csv` writes it.
    Csv,
}

/// `sweep`'s arguments.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Model file (RON).
    pub model: PathBuf,
    /// A varied parameter: `COMP.PARAM=SPEC`, SPEC one of `a..b:n` (n evenly spaced values),
    /// `v1,v2,…` (a list), `normal(mean,sd)`, `uniform(a,b)`; a unit may follow after a space
    /// (`"5e8,6.5e8 Pa"`). Repeat for more parameters.
    #[arg(long = "vary", value_name = "COMP.PARAM=SPEC", required = true)]
    pub vary: Vec<String>,
    /// How cases are made: `grid` crosses the values; `lhs` and `random` draw `--samples` cases.
    #[arg(long, value_enum, default_value = "grid")]
    pub method: Method,
    /// Number of cases for `--method lhs` or `random`.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Seed of the sampled cases.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads [default: the number of cores].
    #[arg(long, short = 'j', value_name = "J")]
    pub jobs: Option<usize>,
    /// Run only shard K of N (K from 0): the cases i with i mod N = K [default: from
    /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX with --shards].
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The number of shards of a Kubernetes Indexed Job (its `completions`), whose index is read
    /// from JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Finish the study in the folder: run only the cases that have no record there.
    #[arg(long)]
    pub resume: bool,
    /// The study folder.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Format of each case's outputs.
    #[arg(long, value_enum, default_value = "parquet")]
    pub format: Format,
    /// Which variables each case writes (as `simulate --outputs`).
    #[arg(long, value_enum, default_value = "declared")]
    pub outputs: OutputSet,
    /// Set a parameter for every case: `component.parameter=value`.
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
    /// Print nothing but errors (and no progress bar).
    #[arg(short, long)]
    pub quiet: bool,
}

/// The model as every case starts from it, and the study it defines.
struct Prepared {
    netlist: crate::netlist::Netlist,
    study: Study,
    cases: Vec<Vec<f64>>,
}

/// Parses and checks everything before any case runs: `Err` is the exit code, the error printed.
fn prepare(a: &SweepArgs) -> Result<Prepared, ExitCode> {
    let overrides = RunOverrides { stop: a.stop, rtol: a.rtol, atol: a.atol, linear_solver: a.linear_solver };
    let mut nl = prepared_model(&a.model, &a.set, overrides)?;
    if a.outputs == OutputSet::All {
        nl.outputs.clear();
    }
    let vary: Vec<spec::Vary> =
        a.vary.iter().map(|v| spec::parse_vary(v, &nl)).collect::<Result<_, _>>().map_err(usage_error)?;
    if let Some(p) = vary
        .iter()
        .enumerate()
        .find_map(|(k, v)| vary[..k].iter().any(|w| w.path == v.path).then_some(&v.path))
    {
        return Err(usage_error(format!("--vary {p} is given twice")));
    }
    if a.jobs == Some(0) {
        return Err(usage_error("--jobs must be at least 1".into()));
    }
    let cases = cases::cases(&vary, a.method, a.samples, a.seed).map_err(usage_error)?;
    let shard =
        shard::choose(a.shard.as_deref(), a.shards, |k| std::env::var(k).ok()).map_err(usage_error)?;
    // The model as it is compiles, or no case would: its errors are the model's.
    let dae = crate::compiler::compile(&nl).map_err(|d| model_error(&d))?;
    if !a.quiet {
        print_warnings(&dae);
    }
    let mut texts: Vec<String> = vec![nl.source.text.to_string()];
    collect_submodels(&nl.submodels, &mut texts);
    let s = &nl.simulation;
    let study = Study {
        kirchhoff: env!("CARGO_PKG_VERSION").into(),
        model: a.model.display().to_string(),
        model_hash: study::hash(&texts.iter().map(String::as_str).collect::<Vec<_>>()),
        run: RunDef {
            start: s.start,
            stop: s.stop,
            rtol: s.rtol,
            atol: s.atol,
            output_step: s.output_step,
            linear_solver: format!("{:?}", s.linear_solver),
            set: a.set.clone(),
        },
        method: a.method,
        samples: a.samples,
        seed: a.seed,
        vary: vary
            .iter()
            .map(|v| VaryDef { path: v.path.clone(), spec: v.text.clone(), unit: v.unit.to_string() })
            .collect(),
        outputs: if a.outputs == OutputSet::All { "all" } else { "declared" }.into(),
        format: if a.format == Format::Csv { "csv" } else { "parquet" }.into(),
        cases: cases.len(),
        shard,
    };
    Ok(Prepared { netlist: nl, study, cases })
}

/// The texts of the sub-models' files (by the names the parser read them under).
fn collect_submodels(subs: &[crate::netlist::SubmodelInfo], texts: &mut Vec<String>) {
    for s in subs {
        texts.push(std::fs::read_to_string(&s.file).unwrap_or_else(|_| s.file.clone()));
        collect_submodels(&s.children, texts);
    }
}

/// Makes the folder ready: a new study in a new or empty folder, or `--resume` of the same one.
/// `Err` is (exit code, message).
fn open_folder(dir: &Path, study: &Study, resume: bool) -> Result<(), (u8, String)> {
    let usage = |m: String| (EXIT_USAGE, m);
    match Study::load(dir).map_err(|e| (EXIT_IO, e))? {
        Some(old) if resume => {
            let diff = study.differences(&old, true);
            if !diff.is_empty() {
                return Err(usage(format!(
                    "--resume: `{}` holds another study ({}); run it with the same model, settings, \
                     --vary, --method, --samples, --seed, --outputs, --format and shard",
                    dir.display(),
                    diff.join("; ")
                )));
            }
        }
        Some(_) => {
            return Err(usage(format!(
                "`{}` already holds a study: --resume finishes it, or give another -o",
                dir.display()
            )))
        }
        None => {
            let busy = std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(false);
            if busy && !resume {
                return Err(usage(format!(
                    "`{}` is not empty and holds no study: give a new folder",
                    dir.display()
                )));
            }
        }
    }
    let cases = dir.join("cases");
    std::fs::create_dir_all(&cases)
        .map_err(|e| (EXIT_IO, format!("cannot create `{}`: {e}", cases.display())))?;
    study.save(dir).map_err(|e| (EXIT_IO, e))
}

/// Runs `kirchhoff sweep`.
pub fn sweep(a: &SweepArgs) -> ExitCode {
    let p = match prepare(a) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let dir = a.output.as_path();
    if let Err((code, e)) = open_folder(dir, &p.study, a.resume) {
        eprintln!("error: {e}");
        return ExitCode::from(code);
    }
    let width = record::width(p.study.cases);
    let shard = p.study.shard;
    let mine = |i: usize| shard.is_none_or(|s| s.has(i));
    let mut todo = Vec::new();
    for (i, params) in p.cases.iter().enumerate().filter(|(i, _)| mine(*i)) {
        if !record::case_path(dir, width, i, "json").exists() {
            todo.push((i, params.clone()));
        }
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A handler that cannot be installed only loses the clean stop.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    let paths: Vec<String> = p.study.vary.iter().map(|v| v.path.clone()).collect();
    let plan = run::Plan {
        netlist: &p.netlist,
        paths: &paths,
        dir,
        width,
        csv: a.format == Format::Csv,
        interrupt: interrupt.clone(),
    };
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let t0 = std::time::Instant::now();
    let tally = run::run_all(&plan, &todo, jobs, a.quiet);
    let wall = t0.elapsed();
    let records = match study::done_records(dir, &p.study, mine) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_IO);
        }
    };
    if let Err(e) = study::write_summary(dir, &p.study, &records) {
        eprintln!("error: {e}");
        return ExitCode::from(EXIT_IO);
    }
    for e in &tally.io_errors {
        eprintln!("error: {e}");
    }
    let interrupted = interrupt.load(std::sync::atomic::Ordering::Relaxed);
    let total = p.cases.iter().enumerate().filter(|(i, _)| mine(*i)).count();
    let failed = records.iter().filter(|r| r.status == record::Status::Failed).count();
    if !a.quiet {
        let slice = shard.map_or(String::new(), |s| format!(" (shard {}/{})", s.index, s.count));
        println!(
            "{}: {} of {} cases done{slice}, {failed} failed; {} run now on {jobs} threads in {:.2} s ({:.1} cases/s)",
            dir.display(),
            records.len(),
            total,
            tally.done,
            wall.as_secs_f64(),
            tally.done as f64 / wall.as_secs_f64().max(1e-9),
        );
        println!(
            "  summary: {} and {}",
            dir.join("summary.parquet").display(),
            dir.join("summary.csv").display()
        );
        if failed > 0 {
            println!("  the failures' errors are in the summary's `error` column");
        }
    }
    if interrupted {
        eprintln!(
            "interrupted: {} cases are missing; `kirchhoff sweep … --resume -o {}` runs them",
            total - records.len(),
            dir.display()
        );
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    if !tally.io_errors.is_empty() {
        return ExitCode::from(EXIT_IO);
    }
    ExitCode::SUCCESS
}
