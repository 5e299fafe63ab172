//! One case, and the pool that runs a study's cases.
//!
//! A case: the parsed netlist (parsed and checked once for the study) is cloned, the case's
//! parameters are set in it with the netlist's own checks, and it is compiled and solved. The
//! compiler folds parameter values into the system it emits (affine rows, merged states,
//! constants), so a compiled system has no parameter to set afterwards; compiling the clone is what
//! makes a case right whatever its parameters do to the structure (a different state count, a
//! different reduction), at about a tenth of a millisecond for the EHA.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;

use super::record::{self, CaseRecord, Status};
use super::table;
use crate::netlist::Netlist;
use crate::solver::{self, SolveError};

/// What every case shares.
pub(super) struct Plan<'a> {
    /// The model with `--set` and the run settings applied.
    pub(super) netlist: &'a Netlist,
    /// The varied parameters' paths, in the order of the values.
    pub(super) paths: &'a [String],
    pub(super) dir: &'a Path,
    pub(super) width: usize,
    /// Case outputs as CSV (else Parquet).
    pub(super) csv: bool,
    /// Set by SIGINT/SIGTERM: no new case starts, running ones stop and are not recorded.
    pub(super) interrupt: Arc<AtomicBool>,
}

/// How a case ended.
pub(super) enum Outcome {
    /// Finished (solved, or failed for a reason that would fail again): recorded.
    Done(CaseRecord),
    /// Stopped by the interrupt: not done, `--resume` runs it again.
    Interrupted,
}

/// Runs case `case` with the parameter values `params` and writes its outputs and its record.
/// `Err` is a file that could not be written.
pub(super) fn run_case(plan: &Plan, case: usize, params: &[f64]) -> Result<Outcome, String> {
    let t0 = Instant::now();
    // A case refused before its solve: a parameter value its check rejects, or no system.
    let refused = |error: String| CaseRecord {
        case,
        params: params.to_vec(),
        status: Status::Failed,
        error: Some(error),
        steps: 0,
        wall_s: 0.0,
        solve_s: 0.0,
        outputs: Vec::new(),
        events: Default::default(),
    };
    let mut nl = plan.netlist.clone();
    let mut record = None;
    for (path, &v) in plan.paths.iter().zip(params) {
        if let Err(d) = nl.set_parameter_si(path, v) {
            record = Some(refused(d.message));
            break;
        }
    }
    let mut record = match record {
        Some(r) => r,
        None => match crate::compiler::compile(&nl) {
            Err(d) => refused(format!("the model does not compile: {}", d.message)),
            Ok(dae) => match solve(plan, case, &nl, dae)? {
                Some(r) => r,
                None => return Ok(Outcome::Interrupted),
            },
        },
    };
    record.params = params.to_vec();
    record.wall_s = t0.elapsed().as_secs_f64();
    record::save(plan.dir, plan.width, &record)?;
    Ok(Outcome::Done(record))
}

/// Solves the compiled case into memory (and, for CSV, straight into its file), writes its
/// outputs and returns its record; `None` when the interrupt stopped it.
fn solve(
    plan: &Plan,
    case: usize,
    nl: &Netlist,
    dae: crate::compiler::Dae,
) -> Result<Option<CaseRecord>, String> {
    let mut opts = solver::Options::new(nl.simulation.clone());
    opts.interrupt = Some(plan.interrupt.clone());
    let ext = if plan.csv { "csv" } else { "parquet" };
    let path = record::case_path(plan.dir, plan.width, case, ext);
    let tmp = record::tmp_path(&path);
    let mut mem = solver::Memory::default();
    let result = if plan.csv {
        // The same writer as `simulate -o x.csv`, so that the files are byte for byte the same.
        let file =
            std::fs::File::create(&tmp).map_err(|e| format!("cannot write `{}`: {e}", tmp.display()))?;
        let mut csv = super::super::sinks::CsvSink::new(std::io::BufWriter::new(file));
        let mut sinks = super::super::sinks::Fanout(vec![&mut csv as &mut dyn solver::Sink, &mut mem]);
        solver::simulate(dae, &opts, &mut sinks)
    } else {
        solver::simulate(dae, &opts, &mut mem)
    };
    let (summary, error) = match result {
        Ok(s) => (s, None),
        Err(f) if matches!(f.error, SolveError::Interrupted { .. }) => {
            let _ = std::fs::remove_file(&tmp);
            return Ok(None);
        }
        Err(f) => (f.summary, Some(f.error.to_string())),
    };
    if !plan.csv && !mem.t.is_empty() {
        table::write_parquet(&tmp, table::outputs(&mem))?;
    }
    if tmp.exists() {
        std::fs::rename(&tmp, &path)
            .map_err(|e| format!("cannot move `{}` to `{}`: {e}", tmp.display(), path.display()))?;
    }
    Ok(Some(CaseRecord {
        case,
        params: Vec::new(),
        status: if error.is_some() { Status::Failed } else { Status::Ok },
        error,
        steps: u64::try_from(summary.stats.steps).unwrap_or(0),
        wall_s: 0.0,
        solve_s: summary.wall.as_secs_f64(),
        outputs: record::metrics(&mem),
        events: summary.event_counts().into_iter().map(|(k, n)| (k, n as u64)).collect(),
    }))
}

/// What a pool run did.
#[derive(Debug, Default)]
pub(super) struct Tally {
    pub(super) done: usize,
    /// Files that could not be written, with the case.
    pub(super) io_errors: Vec<String>,
}

/// Runs `todo` (case numbers with their parameters) on `jobs` threads, with a bar.
pub(super) fn run_all(plan: &Plan, todo: &[(usize, Vec<f64>)], jobs: usize, quiet: bool) -> Tally {
    let bar = super::super::progress::cases_bar(todo.len() as u64, quiet);
    let failed = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let io_errors = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build();
    let work = || {
        todo.par_iter().with_max_len(1).for_each(|(case, params)| {
            if plan.interrupt.load(Ordering::Relaxed) {
                return;
            }
            match run_case(plan, *case, params) {
                Ok(Outcome::Done(r)) => {
                    done.fetch_add(1, Ordering::Relaxed);
                    if r.status == Status::Failed {
                        let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
                        bar.set_message(n.to_string());
                    }
                    bar.inc(1);
                }
                Ok(Outcome::Interrupted) => {}
                Err(e) => {
                    io_errors.lock().unwrap_or_else(|p| p.into_inner()).push(format!("case {case}: {e}"))
                }
            }
        })
    };
    match pool {
        Ok(p) => p.install(work),
        // No pool (threads refused): the cases run on this thread.
        Err(_) => work(),
    }
    bar.finish_and_clear();
    Tally { done: done.into_inner(), io_errors: io_errors.into_inner().unwrap_or_else(|p| p.into_inner()) }
}
