//! `kirchhoff sweep-merge DIR… -o DIR`: the shards of one study (their folders) merged into one
//! study folder. Every folder's `study.json` must define the same study (the shard aside); the
//! cases' records and outputs are hard-linked into the new folder (copied where a link cannot be
//! made, across file systems), and the summary is built from the records, as `sweep` builds it. A
//! case in two folders is refused; cases in none are missing, and `sweep --resume -o DIR` on the
//! merged folder runs just those.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::super::{EXIT_IO, EXIT_USAGE};
use super::record;
use super::study::{self, Study};

/// `sweep-merge`'s arguments.
#[derive(Args, Debug)]
pub struct SweepMergeArgs {
    /// The shards' study folders.
    #[arg(required = true, value_name = "DIR")]
    pub inputs: Vec<PathBuf>,
    /// The merged study folder (new or empty).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Hard-links `from` to `to`, or copies it.
fn link_or_copy(from: &Path, to: &Path) -> Result<(), String> {
    if std::fs::hard_link(from, to).is_ok() {
        return Ok(());
    }
    std::fs::copy(from, to)
        .map(|_| ())
        .map_err(|e| format!("cannot copy `{}` to `{}`: {e}", from.display(), to.display()))
}

/// The inputs' definitions, checked to be one study; `Err` is (exit code, message).
fn definitions(inputs: &[PathBuf]) -> Result<Vec<Study>, (u8, String)> {
    let mut studies = Vec::new();
    for d in inputs {
        match Study::load(d) {
            Ok(Some(s)) => studies.push(s),
            Ok(None) => {
                return Err((
                    EXIT_USAGE,
                    format!("`{}` holds no study ({} is missing)", d.display(), study::STUDY_JSON),
                ))
            }
            Err(e) => return Err((EXIT_IO, e)),
        }
    }
    let first = &studies[0];
    for (s, d) in studies.iter().zip(inputs).skip(1) {
        let diff = first.differences(s, false);
        if !diff.is_empty() {
            return Err((
                EXIT_USAGE,
                format!(
                    "`{}` and `{}` are not shards of one study ({})",
                    inputs[0].display(),
                    d.display(),
                    diff.join("; ")
                ),
            ));
        }
    }
    Ok(studies)
}

fn run_merge(a: &SweepMergeArgs) -> Result<(usize, usize), (u8, String)> {
    let studies = definitions(&a.inputs)?;
    let io = |e: String| (EXIT_IO, e);
    let out = a.output.as_path();
    if a.inputs.iter().any(|d| d.canonicalize().ok() == out.canonicalize().ok() && out.exists()) {
        return Err((
            EXIT_USAGE,
            format!("-o {}: the merged folder must not be one of the inputs", out.display()),
        ));
    }
    let busy = std::fs::read_dir(out).map(|mut d| d.next().is_some()).unwrap_or(false);
    if busy {
        return Err((EXIT_USAGE, format!("-o {}: the merged folder must be new or empty", out.display())));
    }
    let mut merged = studies[0].clone();
    merged.shard = None;
    let cases_dir = out.join("cases");
    std::fs::create_dir_all(&cases_dir)
        .map_err(|e| io(format!("cannot create `{}`: {e}", cases_dir.display())))?;
    let width = record::width(merged.cases);
    let ext = if merged.format == "csv" { "csv" } else { "parquet" };
    let mut from: Vec<Option<usize>> = vec![None; merged.cases];
    for (k, (s, dir)) in studies.iter().zip(&a.inputs).enumerate() {
        for i in (0..s.cases).filter(|&i| s.shard.is_none_or(|sh| sh.has(i))) {
            let rec = record::case_path(dir, width, i, "json");
            if !rec.exists() {
                continue;
            }
            if let Some(j) = from[i] {
                return Err((
                    EXIT_USAGE,
                    format!("case {i} is in both `{}` and `{}`", a.inputs[j].display(), dir.display()),
                ));
            }
            from[i] = Some(k);
            let outputs = record::case_path(dir, width, i, ext);
            if outputs.exists() {
                link_or_copy(&outputs, &record::case_path(out, width, i, ext)).map_err(io)?;
            }
            link_or_copy(&rec, &record::case_path(out, width, i, "json")).map_err(io)?;
        }
    }
    merged.save(out).map_err(io)?;
    let records = study::done_records(out, &merged, |_| true).map_err(io)?;
    study::write_summary(out, &merged, &records).map_err(io)?;
    Ok((records.len(), merged.cases))
}

/// Runs `kirchhoff sweep-merge`.
pub fn merge(a: &SweepMergeArgs) -> ExitCode {
    match run_merge(a) {
        Ok((done, total)) => {
            if !a.quiet {
                println!(
                    "{}: {done} of {total} cases merged from {} folders{}",
                    a.output.display(),
                    a.inputs.len(),
                    if done < total {
                        format!(
                            "; {} missing (`sweep … --resume -o {}` runs them)",
                            total - done,
                            a.output.display()
                        )
                    } else {
                        String::new()
                    }
                );
            }
            ExitCode::SUCCESS
        }
        Err((code, e)) => {
            eprintln!("error: {e}");
            ExitCode::from(code)
        }
    }
}
