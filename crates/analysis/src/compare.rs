//! Two results side by side: A is the reference grid, B is interpolated onto it.
//!
//! The common times are A's times within B's time range; B's signals are interpolated linearly
//! onto them (exactly B's values where the grids agree). For each pair of signals, with
//! `Δ(t) = a(t) − b(t)` over the common times:
//!
//! - `max_abs = max |Δ|`, and `t_max_abs` where it occurs (the first time, on ties);
//! - `max_rel = max |Δ| / max |a|`: the largest difference relative to the scale of the signal
//!   (A's, or B's when A is identically zero; 0 when both are). A pointwise relative difference
//!   would be meaningless where a signal crosses zero;
//! - `rms = √(mean Δ²)` over the common times (samples weighted equally).
//!
//! Signals pair up by name (units in brackets removed), plus the pairs given in
//! [`Options::map`]. A tolerance bounds `max_abs` of the signal it names. Both sides are in SI (a
//! results file's columns are converted with their header units when it is read); two paired
//! signals whose units both are known and have different dimensions are an error
//! ([`Error::DimensionMismatch`]), never a comparison of their numbers.
//!
//! Step metrics ([`crate::step`]) are given for a pair when both responses settle to a new level
//! ([`looks_like_step`]), or for every pair with [`StepSelection::All`]; [`SignalComparison::settles`]
//! then says which of them do.

use kirchhoff_model::units::{Dimension, Unit};

use crate::results::{interpolate, Results, Signal};
use crate::step::{looks_like_step, step_metrics, StepMetrics};
use crate::Error;

/// Which signals get step metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StepSelection {
    /// Those that settle to a new level after the step in A and in B ([`looks_like_step`]).
    #[default]
    Auto,
    /// Every compared signal where the metrics can be measured (`--step`), including those that
    /// do not settle to a new level ([`SignalComparison::settles`] says which).
    All,
}

/// What to compare and how.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Pairs `(name in A, name in B)` compared although their names differ.
    pub map: Vec<(String, String)>,
    /// Tolerances on the maximum absolute difference: `(signal, bound)`; the signal is named as
    /// in A or as in B.
    pub tolerances: Vec<(String, f64)>,
    /// Which signals get step metrics.
    pub step: StepSelection,
    /// Time of the input step [s]; detected from each response when `None`.
    pub step_time: Option<f64>,
}

/// One compared pair.
#[derive(Clone, Debug)]
pub struct SignalComparison {
    /// Name in A.
    pub name_a: String,
    /// Name in B.
    pub name_b: String,
    /// Unit: A's, or B's when A's is unknown; empty when neither knows.
    pub unit: String,
    /// A on the common times.
    pub a: Vec<f64>,
    /// B interpolated onto the common times.
    pub b: Vec<f64>,
    /// `max |a − b|`.
    pub max_abs: f64,
    /// Time of `max_abs` [s].
    pub t_max_abs: f64,
    /// `max |a − b| / max |a|`.
    pub max_rel: f64,
    /// `√(mean (a − b)²)`.
    pub rms: f64,
    /// Step metrics of A and of B, when selected and measurable in both.
    pub step: Option<(StepMetrics, StepMetrics)>,
    /// Whether A and B each settle to a new level after the step ([`looks_like_step`]): only
    /// then do their rise time, overshoot and settling time describe a step response.
    pub settles: (bool, bool),
    /// Tolerance on `max_abs`, if one was given.
    pub tolerance: Option<f64>,
}

impl SignalComparison {
    /// The differences `a − b` on the common times.
    pub fn difference(&self) -> Vec<f64> {
        self.a.iter().zip(&self.b).map(|(a, b)| a - b).collect()
    }
    /// Whether the tolerance (if any) holds.
    pub fn within_tolerance(&self) -> bool {
        match self.tolerance {
            Some(tol) => self.max_abs <= tol,
            None => true,
        }
    }
}

/// The result of [`compare`].
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Common times [s].
    pub t: Vec<f64>,
    /// Compared pairs: mapped pairs first, then same-name pairs in A's column order.
    pub signals: Vec<SignalComparison>,
    /// A's signals with no partner in B.
    pub only_a: Vec<String>,
    /// B's signals with no partner in A.
    pub only_b: Vec<String>,
}

impl Comparison {
    /// Pairs whose tolerance is exceeded.
    pub fn failures(&self) -> Vec<&SignalComparison> {
        self.signals.iter().filter(|s| !s.within_tolerance()).collect()
    }
}

/// The dimension of a signal's unit and how to name the signal in a message, when its unit is
/// known: from the file's header for a column read from a file, else from the signal's SI unit.
fn known_dimension(r: &Results, s: &Signal, side: &str) -> Option<(Dimension, String)> {
    let of = if r.source.is_empty() { side.to_string() } else { format!("{side} ({})", r.source) };
    match r.column(&s.name) {
        Some(c) => c.dim.map(|d| (d, format!("column `{}` of {of}", c.header))),
        None if s.unit.is_empty() => None,
        None => Unit::parse(&s.unit).ok().map(|u| (u.dim, format!("`{}` of {of}", s.name))),
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Compares `b` against `a` (see the module documentation).
pub fn compare(a: &Results, b: &Results, opts: &Options) -> Result<Comparison, Error> {
    let fail = |m: String| Error::Compare(m);
    let (Some(&b0), Some(&b1)) = (b.t.first(), b.t.last()) else {
        return Err(fail("B has no rows".into()));
    };
    // A time a rounding error outside B's range (a stop time written with fewer digits) is in.
    let slack = 1e-9 * b0.abs().max(b1.abs()).max(1e-3);
    let idx: Vec<usize> = (0..a.t.len()).filter(|&k| a.t[k] >= b0 - slack && a.t[k] <= b1 + slack).collect();
    if idx.is_empty() {
        let a_range = match (a.t.first(), a.t.last()) {
            (Some(x), Some(y)) => format!("{x} … {y} s"),
            _ => "no rows".to_string(),
        };
        return Err(fail(format!("no common times: A covers {a_range}, B covers {b0} … {b1} s")));
    }
    let t: Vec<f64> = idx.iter().map(|&k| a.t[k].clamp(b0, b1)).collect();

    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (na, nb) in &opts.map {
        let ia = a.signals.iter().position(|s| &s.name == na).ok_or_else(|| {
            fail(format!("--map {na}={nb}: A has no signal `{na}`; A has: {}", a.names().join(", ")))
        })?;
        let ib = b.signals.iter().position(|s| &s.name == nb).ok_or_else(|| {
            fail(format!("--map {na}={nb}: B has no signal `{nb}`; B has: {}", b.names().join(", ")))
        })?;
        pairs.push((ia, ib));
    }
    for (ia, s) in a.signals.iter().enumerate() {
        if pairs.iter().any(|&(x, _)| x == ia) {
            continue;
        }
        if let Some(ib) = b.signals.iter().position(|o| o.name == s.name) {
            if !pairs.iter().any(|&(_, y)| y == ib) {
                pairs.push((ia, ib));
            }
        }
    }
    for (name, _) in &opts.tolerances {
        let known = pairs.iter().any(|&(ia, ib)| &a.signals[ia].name == name || &b.signals[ib].name == name);
        if !known {
            let names: Vec<&str> = pairs.iter().map(|&(ia, _)| a.signals[ia].name.as_str()).collect();
            return Err(fail(format!(
                "--tol {name}=…: no compared signal `{name}`; compared: {}",
                if names.is_empty() { "none".to_string() } else { names.join(", ") }
            )));
        }
    }

    for &(ia, ib) in &pairs {
        let da = known_dimension(a, &a.signals[ia], "A");
        let db = known_dimension(b, &b.signals[ib], "B");
        if let (Some((dim_a, a)), Some((dim_b, b))) = (da, db) {
            if dim_a != dim_b {
                return Err(Error::DimensionMismatch { a, dim_a, b, dim_b });
            }
        }
    }

    let mut signals = Vec::with_capacity(pairs.len());
    for &(ia, ib) in &pairs {
        let (sa, sb) = (&a.signals[ia], &b.signals[ib]);
        let va: Vec<f64> = idx.iter().map(|&k| sa.values[k]).collect();
        let vb: Vec<f64> = t
            .iter()
            .map(|&tk| interpolate(&b.t, &sb.values, tk).expect("common times lie in B's range"))
            .collect();
        let (mut m, mut tm, mut sq) = (0.0f64, t[0], 0.0);
        for (k, (x, y)) in va.iter().zip(&vb).enumerate() {
            let d = (x - y).abs();
            if d > m {
                m = d;
                tm = t[k];
            }
            sq += d * d;
        }
        let scale = if max_abs(&va) > 0.0 { max_abs(&va) } else { max_abs(&vb) };
        let settles = (looks_like_step(&t, &va, opts.step_time), looks_like_step(&t, &vb, opts.step_time));
        let step = match opts.step {
            StepSelection::All => true,
            StepSelection::Auto => settles.0 && settles.1,
        };
        let step = if step {
            step_metrics(&t, &va, opts.step_time).zip(step_metrics(&t, &vb, opts.step_time))
        } else {
            None
        };
        let tolerance =
            opts.tolerances.iter().rev().find(|(n, _)| *n == sa.name || *n == sb.name).map(|&(_, tol)| tol);
        signals.push(SignalComparison {
            name_a: sa.name.clone(),
            name_b: sb.name.clone(),
            unit: if sa.unit.is_empty() { sb.unit.clone() } else { sa.unit.clone() },
            max_abs: m,
            t_max_abs: tm,
            max_rel: if scale > 0.0 { m / scale } else { 0.0 },
            rms: (sq / va.len() as f64).sqrt(),
            a: va,
            b: vb,
            step,
            settles,
            tolerance,
        });
    }
    let only_a = (0..a.signals.len())
        .filter(|i| !pairs.iter().any(|&(x, _)| x == *i))
        .map(|i| a.signals[i].name.clone())
        .collect();
    let only_b = (0..b.signals.len())
        .filter(|i| !pairs.iter().any(|&(_, y)| y == *i))
        .map(|i| b.signals[i].name.clone())
        .collect();
    Ok(Comparison { t, signals, only_a, only_b })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::Signal;

    fn results(t: Vec<f64>, cols: &[(&str, &str, Vec<f64>)]) -> Results {
        Results::new(
            t,
            cols.iter()
                .map(|(n, u, v)| Signal { name: n.to_string(), unit: u.to_string(), values: v.clone() })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn differences_on_a_finer_b_grid() {
        // A: y = t² sampled every 0.5 s; B: y = t² + 0.1·t every 0.25 s (linear between its
        // samples, so at A's times B is exact): Δ = −0.1·t, largest at t = 2.
        let ta = vec![0.0, 0.5, 1.0, 1.5, 2.0];
        let tb: Vec<f64> = (0..=8).map(|k| k as f64 * 0.25).collect();
        let a = results(ta.clone(), &[("y", "m", ta.iter().map(|t| t * t).collect())]);
        let b = results(tb.clone(), &[("y", "", tb.iter().map(|t| t * t + 0.1 * t).collect())]);
        let c = compare(&a, &b, &Options::default()).unwrap();
        let s = &c.signals[0];
        assert_eq!(c.t, ta);
        assert!((s.max_abs - 0.2).abs() < 1e-15 && s.t_max_abs == 2.0, "{s:?}");
        assert!((s.max_rel - 0.05).abs() < 1e-15);
        // RMS of 0.1·t over t = 0, 0.5, …, 2: 0.1·√(mean t²) = 0.1·√(7.5/5).
        assert!((s.rms - 0.1 * 1.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(s.unit, "m");
    }

    #[test]
    fn common_times_are_a_times_within_b_range_and_interpolated() {
        let a = results(vec![0.0, 1.0, 2.0, 3.0], &[("x", "", vec![0.0, 1.0, 2.0, 3.0])]);
        let b = results(vec![0.5, 2.5], &[("x", "", vec![0.0, 4.0])]);
        let c = compare(&a, &b, &Options::default()).unwrap();
        assert_eq!(c.t, vec![1.0, 2.0]);
        // B at 1 and 2: 1 and 3.
        assert_eq!(c.signals[0].b, vec![1.0, 3.0]);
        assert_eq!(c.signals[0].max_abs, 1.0);
        assert_eq!(c.signals[0].t_max_abs, 2.0);
    }

    #[test]
    fn map_pairs_unmatched_names_and_tolerances_gate() {
        let t = vec![0.0, 1.0];
        let a = results(
            t.clone(),
            &[("x", "", vec![0.0, 1.0]), ("p", "", vec![1.0, 1.0]), ("q", "", vec![0.0, 0.0])],
        );
        let b =
            results(t, &[("pos", "", vec![0.0, 1.5]), ("p", "", vec![1.0, 1.0]), ("r", "", vec![0.0, 0.0])]);
        let opts = Options {
            map: vec![("x".into(), "pos".into())],
            tolerances: vec![("x".into(), 0.4), ("p".into(), 0.0)],
            ..Options::default()
        };
        let c = compare(&a, &b, &opts).unwrap();
        let names: Vec<(&str, &str)> =
            c.signals.iter().map(|s| (s.name_a.as_str(), s.name_b.as_str())).collect();
        assert_eq!(names, vec![("x", "pos"), ("p", "p")]);
        assert_eq!((c.only_a.clone(), c.only_b.clone()), (vec!["q".to_string()], vec!["r".to_string()]));
        let failed: Vec<&str> = c.failures().iter().map(|s| s.name_a.as_str()).collect();
        assert_eq!(failed, vec!["x"]);
        let e = compare(&a, &b, &Options { tolerances: vec![("zz".into(), 1.0)], ..Options::default() });
        assert!(e.unwrap_err().to_string().contains("no compared signal `zz`"));
        let e = compare(&a, &b, &Options { map: vec![("x".into(), "nope".into())], ..Options::default() });
        assert!(e.unwrap_err().to_string().contains("B has no signal `nope`"));
    }

    #[test]
    fn header_units_are_applied_and_contradicting_dimensions_refused() {
        // A model's SI results: x in m, P1 in Pa.
        let mut model =
            results(vec![0.0, 1.0], &[("x", "m", vec![0.0, 0.002]), ("P1", "Pa", vec![1e5, 2e5])]);
        model.source = "eha.ron".into();
        // The same in mm and bar, times in ms: no difference once converted.
        let file = Results::parse_csv("mm.csv", "t [ms],x [mm],P1 [bar]\n0,0,1\n1000,2,2\n").unwrap();
        let c = compare(&model, &file, &Options::default()).unwrap();
        assert_eq!(c.t, vec![0.0, 1.0]);
        assert!(c.signals.iter().all(|s| s.max_abs == 0.0), "{c:?}");
        // P1 in mm against a pressure: an error naming both sides and both units.
        let bad = Results::parse_csv("bad.csv", "t,x [mm],P1 [mm]\n0,0,1\n1,2,2\n").unwrap();
        let e = compare(&model, &bad, &Options::default()).unwrap_err();
        assert!(matches!(e, Error::DimensionMismatch { .. }));
        assert_eq!(
            e.to_string(),
            "units do not agree: `P1` of A (eha.ron) is a pressure [Pa], but column `P1 [mm]` of B \
             (bad.csv) is a length [m]; the two cannot be compared (fix the unit in the file's header, \
             or pair other signals with --map)"
        );
        // Two files: the columns' own units are named.
        let e = compare(&file, &bad, &Options::default()).unwrap_err().to_string();
        assert!(e.contains("column `P1 [bar]` of A (mm.csv) is a pressure [Pa]"), "{e}");
        // A side whose unit is unknown (no unit in the header, or a model's unit `1`) is not checked.
        let bare = Results::parse_csv("bare.csv", "t,x,P1\n0,0,1e5\n1,0.002,2e5\n").unwrap();
        assert!(compare(&bare, &bad, &Options::default()).is_ok());
    }

    #[test]
    fn step_metrics_only_for_signals_settling_to_a_new_level() {
        // x: a critically damped step, 1 − (1 + t/τ)·e^(−t/τ); v = its derivative (t/τ²)·e^(−t/τ),
        // up from 0 and back to 0, as a piston's velocity while its position steps.
        let tau = 0.2;
        let t: Vec<f64> = (0..=500).map(|k| k as f64 * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|&t| 1.0 - (1.0 + t / tau) * (-t / tau).exp()).collect();
        let v: Vec<f64> = t.iter().map(|&t| t / (tau * tau) * (-t / tau).exp()).collect();
        let r = results(t, &[("x", "m", x), ("v", "m/s", v)]);
        let c = compare(&r, &r, &Options::default()).unwrap();
        assert_eq!((c.signals[0].settles, c.signals[1].settles), ((true, true), (false, false)));
        assert!(c.signals[0].step.is_some() && c.signals[1].step.is_none());
        // With --step every measurable signal gets them, flagged by `settles`.
        let c = compare(&r, &r, &Options { step: StepSelection::All, ..Options::default() }).unwrap();
        assert!(c.signals[1].step.is_some() && c.signals[1].settles == (false, false));
    }

    #[test]
    fn disjoint_time_ranges_are_an_error() {
        let a = results(vec![0.0, 1.0], &[("x", "", vec![0.0, 1.0])]);
        let b = results(vec![2.0, 3.0], &[("x", "", vec![0.0, 1.0])]);
        assert!(compare(&a, &b, &Options::default()).unwrap_err().to_string().contains("no common times"));
    }
}
