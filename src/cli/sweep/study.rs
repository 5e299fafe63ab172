//! A study's folder: its definition (`study.json`), its cases (`cases/`) and its summary
//! (`summary.parquet`, `summary.csv`).
//!
//! The definition is everything the cases' results depend on: the model file's hash, the run
//! settings after the command line's, the specs, method, sample count and seed, the outputs and
//! the format. `--resume` and `sweep-merge` refuse a folder whose definition differs, naming the
//! entries that do.

use std::collections::BTreeMap;
use std::path::Path;

use super::cases::Method;
use super::record::{CaseRecord, OutputMetrics, METRICS};
use super::shard::Shard;
use super::table::{Column, Values};

/// One `--vary` as recorded.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct VaryDef {
    pub(super) path: String,
    pub(super) spec: String,
    /// The parameter's SI unit: the unit of its column in the summary.
    pub(super) unit: String,
}

/// The run settings a case uses (the model's, after `--stop`, `--rtol`, `--atol`, `--set`…).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct RunDef {
    pub(super) start: f64,
    pub(super) stop: f64,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    pub(super) output_step: Option<f64>,
    pub(super) linear_solver: String,
    /// The `--set` assignments, as written.
    pub(super) set: Vec<String>,
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Study {
    /// The version of Kirchhoff that ran it.
    pub(super) kirchhoff: String,
    /// The model file as given (not compared: the hash is).
    pub(super) model: String,
    /// FNV-1a (64 bits) of the model file's text and its sub-models' files.
    pub(super) model_hash: String,
    pub(super) run: RunDef,
    pub(super) method: Method,
    pub(super) samples: Option<usize>,
    pub(super) seed: u64,
    pub(super) vary: Vec<VaryDef>,
    /// `declared` or `all`.
    pub(super) outputs: String,
    /// `parquet` or `csv`: the cases' output files.
    pub(super) format: String,
    /// Cases in the whole study (all shards).
    pub(super) cases: usize,
    /// The slice this folder holds; `None`: all of them.
    pub(super) shard: Option<Shard>,
}

/// The name of the definition file.
pub(super) const STUDY_JSON: &str = "study.json";

impl Study {
    /// The entries in which `other` is another study (the model's path aside, and the shard unless
    /// `same_shard`), as `name: here vs there`.
    pub(super) fn differences(&self, other: &Study, same_shard: bool) -> Vec<String> {
        let (a, b) = (to_map(self), to_map(other));
        a.iter()
            .filter(|(k, v)| {
                k.as_str() != "model" && (same_shard || k.as_str() != "shard") && b.get(*k) != Some(v)
            })
            .map(|(k, v)| {
                let there = b.get(k).map_or("nothing".to_string(), |w| w.to_string());
                format!("{k}: {v} here, {there} there")
            })
            .collect()
    }

    /// Reads `dir/study.json`; `Ok(None)` if there is none.
    pub(super) fn load(dir: &Path) -> Result<Option<Study>, String> {
        let path = dir.join(STUDY_JSON);
        match std::fs::read(&path) {
            Ok(b) => serde_json::from_slice(&b)
                .map(Some)
                .map_err(|e| format!("`{}` is not a study definition: {e}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("cannot read `{}`: {e}", path.display())),
        }
    }

    /// Writes `dir/study.json`.
    pub(super) fn save(&self, dir: &Path) -> Result<(), String> {
        let json = serde_json::to_vec_pretty(self).map_err(|e| e.to_string())?;
        super::record::write_atomic(&dir.join(STUDY_JSON), &json)
    }
}

fn to_map(s: &Study) -> BTreeMap<String, serde_json::Value> {
    match serde_json::to_value(s) {
        Ok(serde_json::Value::Object(m)) => m.into_iter().collect(),
        _ => BTreeMap::new(),
    }
}

/// FNV-1a, 64 bits, over `texts` in order (each followed by a zero byte, so that moving text
/// from one file to the next changes the hash).
pub(super) fn hash(texts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for t in texts {
        for &b in t.as_bytes().iter().chain(&[0u8]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The summary's columns for `records` (sorted by case): `case`, the varied parameters, `status`,
/// `error`, `steps`, `wall_s`, `solve_s`, then `<output>.<metric>` for every output (in the order
/// they first appear) and `events.<component>.<event>` for every kind of event seen (sorted).
pub(super) fn summary_columns(study: &Study, records: &[CaseRecord]) -> Vec<Column> {
    let mut cols =
        vec![Column::new("case", "", Values::U64(records.iter().map(|r| r.case as u64).collect()))];
    for (j, v) in study.vary.iter().enumerate() {
        let values = records.iter().map(|r| r.params.get(j).copied()).collect();
        cols.push(Column::new(v.path.clone(), v.unit.clone(), Values::F64(values)));
    }
    cols.push(Column::new(
        "status",
        "",
        Values::Str(records.iter().map(|r| Some(r.status.name().into())).collect()),
    ));
    cols.push(Column::new("error", "", Values::Str(records.iter().map(|r| r.error.clone()).collect())));
    cols.push(Column::new("steps", "", Values::U64(records.iter().map(|r| r.steps).collect())));
    cols.push(Column::new("wall_s", "s", Values::F64(records.iter().map(|r| Some(r.wall_s)).collect())));
    cols.push(Column::new("solve_s", "s", Values::F64(records.iter().map(|r| Some(r.solve_s)).collect())));
    // Outputs in order of first appearance: a failed case may have none.
    let mut outputs: Vec<&OutputMetrics> = Vec::new();
    for r in records {
        for o in &r.outputs {
            if !outputs.iter().any(|p| p.name == o.name) {
                outputs.push(o);
            }
        }
    }
    for o in outputs {
        let units = o.units();
        for (m, metric) in METRICS.iter().enumerate() {
            let values = records
                .iter()
                .map(|r| r.outputs.iter().find(|p| p.name == o.name).and_then(|p| p.values()[m]))
                .collect();
            cols.push(Column::new(format!("{}.{metric}", o.name), units[m].clone(), Values::F64(values)));
        }
    }
    let kinds: std::collections::BTreeSet<&String> = records.iter().flat_map(|r| r.events.keys()).collect();
    for k in kinds {
        let counts = records.iter().map(|r| r.events.get(k).copied().unwrap_or(0)).collect();
        cols.push(Column::new(format!("events.{k}"), "", Values::U64(counts)));
    }
    cols
}

/// Writes `summary.parquet` and `summary.csv` of `records` into `dir`.
pub(super) fn write_summary(dir: &Path, study: &Study, records: &[CaseRecord]) -> Result<(), String> {
    let cols = summary_columns(study, records);
    super::table::write_csv(&dir.join("summary.csv"), &cols)?;
    super::table::write_parquet(&dir.join("summary.parquet"), cols)
}

/// The records of the cases `which` selects that are done in `dir`, sorted by case.
pub(super) fn done_records(
    dir: &Path,
    study: &Study,
    which: impl Fn(usize) -> bool,
) -> Result<Vec<CaseRecord>, String> {
    let width = super::record::width(study.cases);
    let mut out = Vec::new();
    for i in (0..study.cases).filter(|&i| which(i)) {
        if let Some(r) = super::record::load(dir, width, i)? {
            out.push(r);
        }
    }
    Ok(out)
}
