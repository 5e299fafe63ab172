//! What a finished case leaves behind besides its outputs: `cases/NNNNN.json`, its parameters,
//! status, error, cost, the metrics of every output and the event counts. It is written (atomically)
//! after the case's outputs, so its presence is what makes a case done for `--resume` and
//! `sweep-merge`; the study's summary is built from these records alone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::analysis::step::{looks_like_step, step_metrics};
use crate::solver::Memory;

/// A case's end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum Status {
    /// Reached the stop time.
    Ok,
    /// Refused a parameter value, did not compile, or the solver failed: `error` says which.
    Failed,
}

impl Status {
    pub(super) fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
    }
}

/// The metrics of one output over the run (`None` where there is nothing to measure: no rows, or
/// for the step metrics a response whose final value equals its initial one).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct OutputMetrics {
    pub(super) name: String,
    pub(super) unit: String,
    pub(super) final_value: Option<f64>,
    pub(super) min: Option<f64>,
    pub(super) max: Option<f64>,
    /// 10–90 % rise time [s] of the response as a step response ([`step_metrics`], step time
    /// detected where the response starts), for a response that settles to a new level
    /// ([`looks_like_step`], as `compare` decides it).
    pub(super) rise_time: Option<f64>,
    /// Overshoot [% of the step].
    pub(super) overshoot: Option<f64>,
    /// 2 % settling time [s] from the detected step time.
    pub(super) settling_time: Option<f64>,
}

/// The metric names, in the summary's column order (`<output>.<metric>`).
pub(super) const METRICS: [&str; 6] = ["final", "min", "max", "rise_time", "overshoot", "settling_time"];

impl OutputMetrics {
    /// The values in the order of [`METRICS`].
    pub(super) fn values(&self) -> [Option<f64>; 6] {
        [self.final_value, self.min, self.max, self.rise_time, self.overshoot, self.settling_time]
    }

    /// The metrics' units, in the order of [`METRICS`].
    pub(super) fn units(&self) -> [String; 6] {
        let u = self.unit.clone();
        [u.clone(), u.clone(), u, "s".into(), "%".into(), "s".into()]
    }
}

/// One finished case.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct CaseRecord {
    pub(super) case: usize,
    /// The values of the `--vary` parameters, SI, in their order.
    pub(super) params: Vec<f64>,
    pub(super) status: Status,
    pub(super) error: Option<String>,
    /// IDA's steps (up to the failure for a failed run).
    pub(super) steps: u64,
    /// The whole case [s]: netlist, compile, solve, metrics, files.
    pub(super) wall_s: f64,
    /// The solve alone [s].
    pub(super) solve_s: f64,
    pub(super) outputs: Vec<OutputMetrics>,
    /// Events by `component.event`.
    pub(super) events: BTreeMap<String, u64>,
}

/// The metrics of every output in `mem`.
pub(super) fn metrics(mem: &Memory) -> Vec<OutputMetrics> {
    (0..mem.names.len())
        .map(|k| {
            let y: Vec<f64> = mem.rows.iter().map(|r| r[k]).collect();
            // As `compare` does by default: only a response that settles to a new level is
            // measured as a step (a velocity that returns to rest would get a rise time and an
            // overshoot of its last few micrometres per second).
            let step = looks_like_step(&mem.t, &y, None).then(|| step_metrics(&mem.t, &y, None)).flatten();
            let (min, max) = if y.is_empty() {
                (None, None)
            } else {
                (
                    Some(y.iter().copied().fold(f64::INFINITY, f64::min)),
                    Some(y.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
                )
            };
            OutputMetrics {
                name: mem.names[k].clone(),
                unit: mem.units[k].clone(),
                final_value: y.last().copied(),
                min,
                max,
                rise_time: step.map(|s| s.rise_time),
                overshoot: step.map(|s| s.overshoot),
                settling_time: step.map(|s| s.settling_time),
            }
        })
        .collect()
}

/// `cases/NNNNN.ext`: the case number zero-padded to `width` digits.
pub(super) fn case_path(dir: &Path, width: usize, case: usize, ext: &str) -> PathBuf {
    dir.join("cases").join(format!("{case:0width$}.{ext}"))
}

/// Digits of case numbers in file names: five, more for a study of over 10⁵ cases.
pub(super) fn width(cases: usize) -> usize {
    cases.saturating_sub(1).to_string().len().max(5)
}

/// Writes `bytes` to `path` through a temporary file and a rename, so that a reader (a later
/// `--resume`) sees the whole file or none.
pub(super) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = tmp_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| format!("cannot write `{}`: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .map_err(|e| format!("cannot move `{}` to `{}`: {e}", tmp.display(), path.display()))
}

/// `path` with `.tmp` added: where a file is written before it is renamed into place.
pub(super) fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Writes the record of a finished case.
pub(super) fn save(dir: &Path, width: usize, r: &CaseRecord) -> Result<(), String> {
    let json = serde_json::to_vec(r).map_err(|e| e.to_string())?;
    write_atomic(&case_path(dir, width, r.case, "json"), &json)
}

/// The record of `case` in `dir`, if it is done.
pub(super) fn load(dir: &Path, width: usize, case: usize) -> Result<Option<CaseRecord>, String> {
    let path = case_path(dir, width, case, "json");
    match std::fs::read(&path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| format!("`{}` is not a case record: {e}", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read `{}`: {e}", path.display())),
    }
}
