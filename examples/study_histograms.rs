//! Histograms of a study's metrics, one panel each, from its `summary.csv` (`kirchhoff sweep`).
//!
//! ```text
//! cargo run --release --example study_histograms -- DIR OUT.png COLUMN[|COLUMN…][:UNIT]…
//! ```
//!
//! A `|` between columns takes each case's largest of them (`P1.max|P2.max:Pa` is the peak
//! pressure in either chamber); `:UNIT` labels the axis. Failed cases and empty values are left out.
//! `docs/studies.md` draws the EHA tolerance study with it.

use std::path::Path;
use std::process::ExitCode;

use kirchhoff::analysis::plot::{plot_histograms, Sample};

fn sample(rows: &[csv::StringRecord], header: &csv::StringRecord, spec: &str) -> Result<Sample, String> {
    let (cols, unit) = spec.split_once(':').unwrap_or((spec, ""));
    let index: Vec<usize> = cols
        .split('|')
        .map(|c| header.iter().position(|h| h == c).ok_or_else(|| format!("no column `{c}` in the summary")))
        .collect::<Result<_, _>>()?;
    let status = header.iter().position(|h| h == "status").ok_or("no `status` column")?;
    let values = rows
        .iter()
        .filter(|r| &r[status] == "ok")
        .filter_map(|r| {
            let v: Option<Vec<f64>> = index.iter().map(|&k| r[k].parse().ok()).collect();
            v.map(|v| v.into_iter().fold(f64::NEG_INFINITY, f64::max))
        })
        .collect();
    let name = cols.replace('|', " or ");
    Ok(Sample { name, unit: unit.to_string(), values })
}

fn run(args: &[String]) -> Result<(), String> {
    let [dir, out, specs @ ..] = args else {
        return Err("usage: study_histograms DIR OUT.png COLUMN[|COLUMN…][:UNIT]…".into());
    };
    let path = Path::new(dir).join("summary.csv");
    let mut r = csv::Reader::from_path(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header = r.headers().map_err(|e| e.to_string())?.clone();
    let rows: Vec<csv::StringRecord> = r.records().collect::<Result<_, _>>().map_err(|e| e.to_string())?;
    let samples: Vec<Sample> = specs.iter().map(|s| sample(&rows, &header, s)).collect::<Result<_, _>>()?;
    let name = Path::new(dir).file_name().map_or(dir.clone(), |n| n.to_string_lossy().into_owned());
    let title = format!("{name} ({} cases)", rows.len());
    plot_histograms(Path::new(out), &samples, 30, &title).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
