//! The data a fit matches: a results file read as `compare` reads it (units in the headers
//! converted to SI, any column order, any time grid), the signals chosen, the time window, and
//! each signal's weight.
//!
//! A residual is `w·(model − data)` for each chosen signal at each data time in the window. The
//! model is sampled at exactly the data's times (no interpolation of either side). A time that
//! appears twice in the data (a row before and one after an event, as `simulate` writes them
//! without an output step) is left out: the model's value there depends on the side. The
//! default weight of a signal is one over its
//! range in the data within the window, so that metres and pascals weigh alike; `--weight
//! NAME=W` replaces it.

use std::path::Path;

use crate::analysis::Results;

/// One fitted signal.
#[derive(Clone, Debug)]
pub(super) struct FitSignal {
    /// Its name (a model output and a data column).
    pub(super) name: String,
    /// Its SI unit, or empty.
    pub(super) unit: String,
    /// The model output's index.
    pub(super) output: usize,
    /// The weight of its residuals.
    pub(super) weight: f64,
    /// Whether the weight is the default (one over the range).
    pub(super) default_weight: bool,
    /// The data at [`Target::times`] (NaN where missing).
    pub(super) data: Vec<f64>,
}

/// What the fit matches.
#[derive(Clone, Debug)]
pub(super) struct Target {
    /// The data's times in the window, each once, ascending [s].
    pub(super) times: Vec<f64>,
    /// The fitted signals.
    pub(super) signals: Vec<FitSignal>,
    /// The residuals' places: `(signal, time index)`, signal by signal.
    pub(super) points: Vec<(usize, usize)>,
    /// Rows left out because their time appears twice.
    pub(super) repeated: usize,
}

/// What the user asked for.
pub(super) struct Request<'a> {
    pub(super) data: &'a Path,
    pub(super) signals: Option<&'a [String]>,
    /// `OUTPUT=COLUMN`: a model output matched with a data column of another name.
    pub(super) map: &'a [String],
    pub(super) weights: &'a [String],
    pub(super) from: Option<f64>,
    pub(super) to: Option<f64>,
}

/// Whose fault an error is: the command line's, the data file's content, or its reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Fault {
    Usage,
    Data,
    Io,
}

/// Reads the data and matches it with the model's outputs (`names`, `units`) over the run
/// `[start, stop]`. `Err` is whose fault it is and the message.
pub(super) fn target(
    req: &Request,
    names: &[String],
    units: &[String],
    start: f64,
    stop: f64,
) -> Result<Target, (Fault, String)> {
    let usage = |m: String| (Fault::Usage, m);
    let data = Results::read_csv(req.data).map_err(|e| match e {
        crate::analysis::Error::Io { .. } => (Fault::Io, e.to_string()),
        e => (Fault::Data, e.to_string()),
    })?;
    let file = req.data.display().to_string();
    let from = req.from.unwrap_or(start);
    let to = req.to.unwrap_or(f64::INFINITY);
    if from.is_nan() || to.is_nan() || !from.is_finite() || from > to {
        return Err(usage(format!("--from {from} --to {to}: an empty time window")));
    }
    // The data's rows in the window; a repeated time is left out with its twin.
    let mut rows = Vec::new();
    let mut repeated = 0;
    for (k, &t) in data.t.iter().enumerate() {
        if t < from || t > to {
            continue;
        }
        let twin = (k > 0 && data.t[k - 1] == t) || data.t.get(k + 1) == Some(&t);
        if twin {
            repeated += 1;
        } else {
            rows.push(k);
        }
    }
    if rows.is_empty() {
        let why = if repeated > 0 {
            format!(" (its {repeated} rows there are at repeated times, which are left out)")
        } else {
            String::new()
        };
        return Err(usage(format!("`{file}` has no rows between t = {from} s and t = {to} s{why}")));
    }
    let times: Vec<f64> = rows.iter().map(|&k| data.t[k]).collect();
    let (first, last) = (times[0], times[times.len() - 1]);
    if first < start || last > stop {
        return Err(usage(format!(
            "`{file}` runs from t = {first} s to t = {last} s, outside the model's run [{start}, {stop}] s: \
             give --from/--to, or --stop"
        )));
    }
    // Each output's data column: its own name, or the one `--map` gives.
    let mut column: Vec<(String, String)> = Vec::new();
    for m in req.map {
        let (o, c) = m
            .split_once('=')
            .map(|(o, c)| (o.trim().to_string(), c.trim().to_string()))
            .filter(|(o, c)| !o.is_empty() && !c.is_empty())
            .ok_or_else(|| usage(format!("`--map {m}`: expected OUTPUT=COLUMN (e.g. `x=position`)")))?;
        if !names.contains(&o) {
            return Err(usage(format!(
                "`--map {m}`: `{o}` is not an output of the model (its outputs: {})",
                names.join(", ")
            )));
        }
        if data.get(&c).is_none() {
            return Err((
                Fault::Data,
                format!("`--map {m}`: `{file}` has no column `{c}` (it has {})", data.names().join(", ")),
            ));
        }
        if column.iter().any(|(x, _)| *x == o) {
            return Err(usage(format!("--map maps `{o}` twice")));
        }
        column.push((o, c));
    }
    let column_of = |o: &str| column.iter().find(|(x, _)| x == o).map_or(o.to_string(), |(_, c)| c.clone());
    let chosen: Vec<String> = match req.signals {
        Some(s) => s.to_vec(),
        None => names.iter().filter(|n| data.get(&column_of(n)).is_some()).cloned().collect(),
    };
    if chosen.is_empty() {
        return Err(usage(format!(
            "no column of `{file}` ({}) is an output of the model ({}): name the signals with --signals, \
             or add the outputs to the model",
            data.names().join(", "),
            names.join(", ")
        )));
    }
    let mut signals = Vec::new();
    for name in &chosen {
        if signals.iter().any(|s: &FitSignal| &s.name == name) {
            return Err(usage(format!("--signals names `{name}` twice")));
        }
        let output = names.iter().position(|n| n == name).ok_or_else(|| {
            usage(format!("`{name}` is not an output of the model (its outputs: {})", names.join(", ")))
        })?;
        let col = column_of(name);
        let sig = data.get(&col).ok_or_else(|| {
            (
                Fault::Data,
                format!(
                    "`{file}` has no column `{col}` (it has {}); --map {name}=COLUMN names another",
                    data.names().join(", ")
                ),
            )
        })?;
        let unit = known(&units[output]);
        if !unit.is_empty() && !sig.unit.is_empty() && !same_unit(&sig.unit, &unit) {
            return Err((
                Fault::Data,
                format!("`{file}`'s `{name}` is in {} and the model's in {unit}", sig.unit),
            ));
        }
        let values: Vec<f64> = rows.iter().map(|&k| sig.values[k]).collect();
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            return Err((Fault::Data, format!("`{file}`'s `{name}` has no values in the window")));
        }
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // A constant signal weighs by its magnitude (or 1 at zero).
        let range = if hi > lo { hi - lo } else { lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE) };
        let range = if range > f64::MIN_POSITIVE { range } else { 1.0 };
        signals.push(FitSignal {
            name: name.clone(),
            unit: if unit.is_empty() { sig.unit.clone() } else { unit },
            output,
            weight: 1.0 / range,
            default_weight: true,
            data: values,
        });
    }
    for w in req.weights {
        let (name, value) = w
            .split_once('=')
            .ok_or_else(|| usage(format!("`--weight {w}`: expected NAME=WEIGHT (e.g. `P1=1e-6`)")))?;
        let s = signals.iter_mut().find(|s| s.name == name.trim()).ok_or_else(|| {
            usage(format!("`--weight {w}`: `{}` is not one of the fitted signals", name.trim()))
        })?;
        let v: f64 =
            value.trim().parse().map_err(|_| usage(format!("`--weight {w}`: `{value}` is not a number")))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(usage(format!("`--weight {w}`: a weight must be positive and finite")));
        }
        s.weight = v;
        s.default_weight = false;
    }
    let mut points = Vec::new();
    for (s, sig) in signals.iter().enumerate() {
        for (i, v) in sig.data.iter().enumerate() {
            if v.is_finite() {
                points.push((s, i));
            }
        }
    }
    Ok(Target { times, signals, points, repeated })
}

/// Whether two unit texts are the same unit (`N/m^2` and `Pa`), or the same text.
fn same_unit(a: &str, b: &str) -> bool {
    use crate::model::units::Unit;
    match (Unit::parse(a), Unit::parse(b)) {
        (Ok(x), Ok(y)) => x.dim == y.dim && (x.factor - y.factor).abs() <= 1e-12 * y.factor.abs(),
        _ => a == b,
    }
}

/// A solver unit as a results file would give it: `1` (a signal) is unknown.
fn known(u: &str) -> String {
    if u == "1" {
        String::new()
    } else {
        u.to_string()
    }
}

impl Target {
    /// The data up to time `end` only.
    pub(super) fn truncated(&self, end: f64) -> Target {
        let nt = self.times.partition_point(|&t| t <= end);
        let mut signals = self.signals.clone();
        for s in &mut signals {
            s.data.truncate(nt);
        }
        let points = self.points.iter().copied().filter(|&(_, i)| i < nt).collect();
        Target { times: self.times[..nt].to_vec(), signals, points, repeated: self.repeated }
    }

    /// The ends of the growing horizon's windows before the whole one: from the onset (the first
    /// time a fitted signal has moved by a thousandth of its range from its first value), a 256th
    /// of what follows, doubled until the whole window; each with at least `min_points` points.
    pub(super) fn horizon(&self, min_points: usize) -> Vec<f64> {
        let last = self.times[self.times.len() - 1];
        let mut onset = last;
        for s in &self.signals {
            let finite: Vec<(usize, f64)> =
                s.data.iter().copied().enumerate().filter(|(_, v)| v.is_finite()).collect();
            let Some(&(_, first)) = finite.first() else { continue };
            let lo = finite.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = finite.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            if let Some(&(i, _)) =
                finite.iter().find(|(_, v)| (v - first).abs() >= 1e-3 * (hi - lo) && hi > lo)
            {
                onset = onset.min(self.times[i]);
            }
        }
        let step = (last - onset) / 256.0;
        let mut ends = Vec::new();
        let mut w = step;
        while step > 0.0 && onset + w < last - 1e-12 * last.abs().max(1.0) {
            let end = onset + w;
            let n = self.points.iter().filter(|&&(_, i)| self.times[i] <= end).count();
            if n >= min_points {
                ends.push(end);
            }
            w *= 2.0;
        }
        ends
    }

    /// The weighted residuals for the model's values at the times, `values[i * nout + o]`.
    pub(super) fn residuals(&self, values: &[f64], nout: usize) -> Vec<f64> {
        self.points
            .iter()
            .map(|&(s, i)| {
                let sig = &self.signals[s];
                sig.weight * (values[i * nout + sig.output] - sig.data[i])
            })
            .collect()
    }
}
