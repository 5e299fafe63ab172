//! Named time series with units, and the CSV reader.

use std::path::Path;

use kirchhoff_model::units::Dimension;

use crate::units::{is_offset_temperature, quantity, ColumnUnit};
use crate::Error;

/// The dimension of time.
const TIME: Dimension = Dimension::from_exponents([0, 0, 1, 0, 0, 0, 0, 0]);

/// One result column.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Name, without any unit (`x`, `P1`).
    pub name: String,
    /// SI unit as known (`m`, `Pa`); empty when unknown.
    pub unit: String,
    /// One value per time of [`Results::t`].
    pub values: Vec<f64>,
}

/// A table of signals over time, in SI. Times are non-decreasing; a time may repeat (a row before
/// and one after an event), and the later row is then the value from that time on.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// Times [s].
    pub t: Vec<f64>,
    /// Signals, in column order.
    pub signals: Vec<Signal>,
    /// Where the results come from (a file name), for messages; empty when not known.
    pub source: String,
    /// For results read from a file: how each column was read (its header unit and the factor to
    /// SI), the time column first; empty otherwise.
    pub columns: Vec<ColumnUnit>,
}

/// Splits `"x [m]"` into `("x", Some("m"))`; a name without brackets has no unit. Surrounding
/// whitespace is removed from both.
pub fn split_unit(header: &str) -> (String, Option<String>) {
    let h = header.trim();
    if let (Some(open), true) = (h.rfind('['), h.ends_with(']')) {
        let name = h[..open].trim();
        if !name.is_empty() {
            return (name.to_string(), Some(h[open + 1..h.len() - 1].trim().to_string()));
        }
    }
    (h.to_string(), None)
}

/// A results file's column header: as [`split_unit`], and also `"Time (s)"` → `("Time", "s")`, a
/// unit in parentheses after a space, as some tools export it (`"q (m^3/(s*Pa))"`). Only text that
/// is a unit counts: `"P (gauge)"` and `"flow (in)"` keep their names; a temperature with an offset
/// (`"T (degC)"`) counts, so that it is refused rather than read as part of the name.
fn split_column(header: &str) -> (String, Option<String>) {
    let (name, unit) = split_unit(header);
    if unit.is_some() {
        return (name, unit);
    }
    let h = name.as_str();
    if let (Some(open), true) = (h.find(" ("), h.ends_with(')')) {
        let (n, u) = (h[..open].trim(), &h[open + 2..h.len() - 1]);
        let is_unit = kirchhoff_model::units::Unit::parse(u).is_ok() || is_offset_temperature(u);
        if !n.is_empty() && !u.contains(char::is_whitespace) && is_unit {
            return (n.to_string(), Some(u.to_string()));
        }
    }
    (name, None)
}

/// The unit shown for a solver unit: signals and dimensionless quantities have unit `1`, which says
/// nothing on an axis, so it becomes "unknown" (empty).
fn known_unit(u: &str) -> String {
    let u = u.trim();
    if u == "1" {
        String::new()
    } else {
        u.to_string()
    }
}

impl Results {
    /// Checks and assembles results: every signal has one value per time, times are finite and
    /// non-decreasing, names are unique.
    pub fn new(t: Vec<f64>, signals: Vec<Signal>) -> Result<Self, String> {
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(format!("time {} (row {}) is not finite", t[k], k + 1));
        }
        if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!("times decrease at data row {}: {} after {}", k + 2, t[k + 1], t[k]));
        }
        for (i, s) in signals.iter().enumerate() {
            if s.values.len() != t.len() {
                return Err(format!("`{}` has {} values for {} times", s.name, s.values.len(), t.len()));
            }
            if signals[..i].iter().any(|o| o.name == s.name) {
                return Err(format!("two columns are called `{}`", s.name));
            }
        }
        Ok(Results { t, signals, source: String::new(), columns: Vec::new() })
    }

    /// Results from a solver's column-wise names and units and its rows (`rows[k][j]` is signal
    /// `j` at time `t[k]`). A name may carry its unit in brackets (`"U [V]"`), which then takes the
    /// place of an unknown (`1`) unit.
    pub fn from_rows(
        names: &[String],
        units: &[String],
        t: Vec<f64>,
        rows: &[Vec<f64>],
    ) -> Result<Self, String> {
        let signals = names
            .iter()
            .enumerate()
            .map(|(j, n)| {
                let (name, bracket) = split_unit(n);
                let unit = known_unit(units.get(j).map_or("", String::as_str));
                let unit = if unit.is_empty() { bracket.unwrap_or_default() } else { unit };
                Signal { name, unit, values: rows.iter().map(|r| r[j]).collect() }
            })
            .collect();
        Results::new(t, signals)
    }

    /// Reads a CSV file (see [`Results::parse_csv`]).
    pub fn read_csv(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| Error::Io { path: path.display().to_string(), source })?;
        Results::parse_csv(&path.display().to_string(), &text)
    }

    /// Parses CSV text: a header row, then one row per time. The time column is the one called
    /// `t` or `time` (any case, a unit allowed: `time [ms]`), wherever it stands; every other
    /// column is a signal, its unit taken from brackets after its name (`x [mm]`) or from
    /// parentheses after a space (`x (mm)`). Every column is converted to SI with its unit
    /// ([`ColumnUnit`]); a bracketed unit that does not parse, a temperature in °C or °F, and a
    /// time column whose unit is not a time are errors ([`Error::Unit`]). Fields are separated by
    /// commas, or by semicolons or tabs when the header has no comma; then a decimal comma is read
    /// as a decimal point (`2,5e6`). `path` names the text in errors.
    pub fn parse_csv(path: &str, text: &str) -> Result<Self, Error> {
        let bad = |message: String| Error::Format { path: path.to_string(), message };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let first = text.lines().next().unwrap_or("");
        let delimiter = if first.contains(',') {
            b','
        } else if first.contains(';') {
            b';'
        } else if first.contains('\t') {
            b'\t'
        } else {
            b','
        };
        let mut rdr = csv::ReaderBuilder::new()
            .delimiter(delimiter)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header = rdr.headers().map_err(|e| bad(format!("cannot read the header: {e}")))?.clone();
        if header.is_empty() || header.iter().all(str::is_empty) {
            return Err(bad("the file is empty: expected a header row naming the columns".into()));
        }
        let cols: Vec<(String, Option<String>)> = header.iter().map(split_column).collect();
        let is_time = |n: &str| n.eq_ignore_ascii_case("t") || n.eq_ignore_ascii_case("time");
        let times: Vec<usize> = (0..cols.len()).filter(|&j| is_time(&cols[j].0)).collect();
        let tcol = match times.as_slice() {
            [k] => *k,
            [] => {
                return Err(bad(format!(
                    "no time column: expected one called `t` or `time`; the columns are {}",
                    cols.iter().map(|c| format!("`{}`", c.0)).collect::<Vec<_>>().join(", ")
                )))
            }
            _ => return Err(bad("more than one time column (`t`, `time`)".into())),
        };
        let mut units = Vec::with_capacity(cols.len());
        for (j, (name, unit)) in cols.iter().enumerate() {
            let unit_error = |message: String| Error::Unit {
                path: path.to_string(),
                column: header[j].trim().to_string(),
                message,
            };
            let u = match unit {
                Some(u) => ColumnUnit::parse(&header[j], name, u).map_err(unit_error)?,
                None => ColumnUnit::none(&header[j], name),
            };
            if let (true, Some(d), Some(w)) = (j == tcol, u.dim, &u.written) {
                if d != TIME {
                    return Err(unit_error(format!(
                        "the time column's unit `{w}` is {}, not a time (write s, ms, min, ...)",
                        quantity(d)
                    )));
                }
            }
            units.push(u);
        }
        let mut t = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
        for (k, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| bad(format!("row {}: {e}", k + 2)))?;
            if rec.iter().all(str::is_empty) {
                continue;
            }
            let line = rec.position().map_or(k as u64 + 2, |p| p.line());
            if rec.len() != cols.len() {
                return Err(bad(format!("line {line}: {} fields, the header has {}", rec.len(), cols.len())));
            }
            for (j, field) in rec.iter().enumerate() {
                // With `;` or tab between fields, a decimal comma (`2,5e6`, a European export) is
                // a decimal point.
                let parsed = field.parse::<f64>().or_else(|e| match delimiter {
                    b';' | b'\t' if field.matches(',').count() == 1 => field.replace(',', ".").parse(),
                    _ => Err(e),
                });
                let v: f64 = parsed.map_err(|_| {
                    bad(format!("line {line}, column `{}`: `{field}` is not a number", cols[j].0))
                })?;
                if !v.is_finite() {
                    return Err(bad(format!("line {line}, column `{}`: {v} is not finite", cols[j].0)));
                }
                let v = units[j].to_si(v);
                if j == tcol {
                    t.push(v);
                } else {
                    values[j].push(v);
                }
            }
        }
        if t.is_empty() {
            return Err(bad("no data rows after the header".into()));
        }
        let signals = cols
            .into_iter()
            .zip(values)
            .zip(&units)
            .enumerate()
            .filter(|&(j, _)| j != tcol)
            .map(|(_, (((name, _), values), u))| Signal { name, unit: known_unit(u.si()), values })
            .collect();
        let mut r = Results::new(t, signals).map_err(bad)?;
        r.source = path.to_string();
        let time = units.remove(tcol);
        units.insert(0, time);
        r.columns = units;
        Ok(r)
    }

    /// How the column of signal `name` was read from its file, if the results come from one.
    pub fn column(&self, name: &str) -> Option<&ColumnUnit> {
        self.columns.iter().skip(1).find(|c| c.name == name)
    }

    /// The signal called `name` (without unit).
    pub fn get(&self, name: &str) -> Option<&Signal> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// Names of all signals, in column order.
    pub fn names(&self) -> Vec<&str> {
        self.signals.iter().map(|s| s.name.as_str()).collect()
    }

    /// Value of `values` (one per [`Results::t`]) at time `t`, interpolated linearly; `None`
    /// outside the time range. At a repeated time the later row counts.
    pub fn interpolate(&self, values: &[f64], t: f64) -> Option<f64> {
        interpolate(&self.t, values, t)
    }
}

/// Linear interpolation of `(ts, ys)` at `t`; `None` outside `[ts[0], ts[last]]`. At a repeated
/// time the last row with that time counts.
pub fn interpolate(ts: &[f64], ys: &[f64], t: f64) -> Option<f64> {
    let (&first, &last) = (ts.first()?, ts.last()?);
    if !(first..=last).contains(&t) {
        return None;
    }
    // First index with ts[k] > t; the segment is [k − 1, k].
    let k = ts.partition_point(|&x| x <= t);
    if k == ts.len() {
        return Some(ys[ts.len() - 1]);
    }
    let (t0, t1) = (ts[k - 1], ts[k]);
    let (y0, y1) = (ys[k - 1], ys[k]);
    if t == t0 {
        return Some(y0);
    }
    Some(y0 + (y1 - y0) * ((t - t0) / (t1 - t0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_in_parentheses_after_a_space() {
        assert_eq!(split_column("Time (s)"), ("Time".into(), Some("s".into())));
        assert_eq!(split_column("flow (l/min)"), ("flow".into(), Some("l/min".into())));
        assert_eq!(split_column("q (m^3/(s*Pa))"), ("q".into(), Some("m^3/(s*Pa)".into())));
        assert_eq!(split_column("x [m]"), ("x".into(), Some("m".into())));
        // Not a unit: no space before the parenthesis, a space inside.
        assert_eq!(split_column("f(x)"), ("f(x)".into(), None));
        assert_eq!(split_column("load (left side)"), ("load (left side)".into(), None));
        // Text in parentheses that is no unit is part of the name: a model's output `P (gauge)`
        // reads back as itself, and two columns `flow (in)`, `flow (out)` stay two.
        assert_eq!(split_column("P (gauge)"), ("P (gauge)".into(), None));
        let r = Results::parse_csv("g.csv", "t,flow (in),flow (out)\n0,1,2\n").unwrap();
        assert_eq!(r.names(), vec!["flow (in)", "flow (out)"]);
        let r = Results::parse_csv("s.csv", "Time (s),x (m)\n0,1\n1,2\n").unwrap();
        assert_eq!((r.t.clone(), r.get("x").map(|s| s.unit.as_str())), (vec![0.0, 1.0], Some("m")));
    }

    #[test]
    fn header_units_convert_every_column_to_si() {
        // As Amesim exports: ms, mm, bar, rpm, L/min; one column without a unit, one in SI.
        let text = "time [ms],x [mm],P1 (bar),w [rpm],q [L/min],n,v [m/s]\n\
                    0,0,1,0,0,7,0\n\
                    10,1500,25,60,60,8,0.5\n";
        let r = Results::parse_csv("amesim.csv", text).unwrap();
        // 10 ms = 0.01 s exactly (divided by 1000); 1500 mm = 1.5 m; 25 bar = 2.5e6 Pa.
        assert_eq!(r.t, vec![0.0, 0.01]);
        assert_eq!(r.get("x").unwrap().values, vec![0.0, 1.5]);
        assert_eq!(r.get("P1").unwrap().values, vec![1e5, 2.5e6]);
        // 60 rpm = one revolution per second = 2π rad/s; 60 L/min = 1 L/s = 1e-3 m³/s.
        let w = r.get("w").unwrap().values[1];
        assert!((w - std::f64::consts::TAU).abs() < 1e-15, "{w}");
        let q = r.get("q").unwrap().values[1];
        assert!((q - 1e-3).abs() < 1e-18, "{q}");
        assert_eq!(
            (r.get("n").unwrap().values.clone(), r.get("v").unwrap().values[1]),
            (vec![7.0, 8.0], 0.5)
        );
        let units: Vec<&str> = r.signals.iter().map(|s| s.unit.as_str()).collect();
        assert_eq!(units, vec!["m", "Pa", "rad/s", "m^3/s", "", "m/s"]);
        // How each column was read, the time column first.
        let read: Vec<(&str, Option<&str>)> =
            r.columns.iter().map(|c| (c.header.as_str(), c.written.as_deref())).collect();
        assert_eq!(read[0], ("time [ms]", Some("ms")));
        assert_eq!(read[3], ("w [rpm]", Some("rpm")));
        assert_eq!(read[5], ("n", None));
        assert_eq!(r.column("P1").map(|c| c.factor), Some(1e5));
        assert_eq!(r.source, "amesim.csv");
        // Amesim's `[null]` and an empty `[]` mean no unit.
        let r = Results::parse_csv("n.csv", "t [s],k [null],m []\n0,2,3\n").unwrap();
        assert_eq!((r.names(), r.get("k").unwrap().values.clone()), (vec!["k", "m"], vec![2.0]));
    }

    #[test]
    fn unusable_header_units_are_errors_naming_file_and_column() {
        let unit_error = |text: &str| match Results::parse_csv("f.csv", text) {
            Err(e @ Error::Unit { .. }) => e.to_string(),
            other => panic!("expected a unit error, got {other:?}"),
        };
        assert_eq!(unit_error("t,P1 [psi]\n0,1\n"), "f.csv: column `P1 [psi]`: unknown unit `psi` in `psi`");
        let e = unit_error("t,w [RPM]\n0,1\n");
        assert!(e.contains("column `w [RPM]`") && e.contains("did you mean `rpm`"), "{e}");
        // Temperatures with an offset, in brackets or parentheses.
        for h in ["temp [degC]", "temp (°C)", "temp (degF)"] {
            let e = unit_error(&format!("t,{h}\n0,20\n"));
            assert!(e.contains(&format!("column `{h}`")) && e.contains("offset from kelvin"), "{e}");
        }
        // A time column in a unit that is not a time.
        let e = unit_error("time [mm],x\n0,1\n");
        assert!(e.contains("column `time [mm]`") && e.contains("is a length [m], not a time"), "{e}");
        // Parenthesised text that is no unit stays part of the name.
        let r = Results::parse_csv("g.csv", "t,P (gauge)\n0,1\n").unwrap();
        assert_eq!((r.names(), r.columns[1].written.clone()), (vec!["P (gauge)"], None));
    }

    #[test]
    fn decimal_commas_with_semicolons() {
        let r = Results::parse_csv("eu.csv", "Zeit;time [s];p [MPa]\n1,5;0,25;-2,5e0\n2;1;3,0\n").unwrap();
        assert_eq!(r.t, vec![0.25, 1.0]);
        assert_eq!(r.get("Zeit").unwrap().values, vec![1.5, 2.0]);
        // MPa to Pa: ×10⁶.
        assert_eq!(r.get("p").unwrap().values, vec![-2.5e6, 3e6]);
        // With commas between fields there is no decimal comma; a doubled comma is no number.
        assert!(Results::parse_csv("x.csv", "t;x\n0;1,2,3\n").is_err());
    }

    #[test]
    fn units_in_brackets_are_split_off() {
        assert_eq!(split_unit(" x [m] "), ("x".into(), Some("m".into())));
        assert_eq!(split_unit("P1[Pa]"), ("P1".into(), Some("Pa".into())));
        assert_eq!(split_unit("omega"), ("omega".into(), None));
        assert_eq!(split_unit("[m]"), ("[m]".into(), None));
    }

    #[test]
    fn csv_with_time_column_anywhere_units_and_semicolons() {
        let r = Results::parse_csv("a.csv", "x [m];Time [s];v\n1;0;5\n2;0.5;6\n4;1;7\n").unwrap();
        assert_eq!(r.t, vec![0.0, 0.5, 1.0]);
        assert_eq!(r.names(), vec!["x", "v"]);
        assert_eq!(r.get("x").unwrap().unit, "m");
        assert_eq!(r.get("v").unwrap().values, vec![5.0, 6.0, 7.0]);
    }

    #[test]
    fn csv_errors_name_the_line_and_column() {
        let e = Results::parse_csv("a.csv", "t,x\n0,1\n1,oops\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("`x`") && e.contains("oops"), "{e}");
        let e = Results::parse_csv("a.csv", "s,x\n0,1\n").unwrap_err().to_string();
        assert!(e.contains("no time column"), "{e}");
        let e = Results::parse_csv("a.csv", "t,x\n1,1\n0,1\n").unwrap_err().to_string();
        assert!(e.contains("times decrease at data row 2"), "{e}");
        let e = Results::parse_csv("a.csv", "t,x\n0,1,2\n").unwrap_err().to_string();
        assert!(e.contains("3 fields"), "{e}");
    }

    #[test]
    fn interpolation_is_linear_and_right_continuous_at_repeated_times() {
        let ts = [0.0, 1.0, 1.0, 3.0];
        let ys = [0.0, 2.0, 10.0, 20.0];
        assert_eq!(interpolate(&ts, &ys, 0.25), Some(0.5));
        assert_eq!(interpolate(&ts, &ys, 1.0), Some(10.0));
        assert_eq!(interpolate(&ts, &ys, 2.0), Some(15.0));
        assert_eq!(interpolate(&ts, &ys, 3.0), Some(20.0));
        assert_eq!(interpolate(&ts, &ys, 3.5), None);
        assert_eq!(interpolate(&ts, &ys, -0.1), None);
    }

    #[test]
    fn solver_unit_one_yields_to_a_bracketed_unit() {
        let r = Results::from_rows(
            &["U [V]".into(), "x".into(), "s".into()],
            &["1".into(), "m".into(), "1".into()],
            vec![0.0],
            &[vec![1.0, 2.0, 3.0]],
        )
        .unwrap();
        let units: Vec<&str> = r.signals.iter().map(|s| s.unit.as_str()).collect();
        assert_eq!(r.names(), vec!["U", "x", "s"]);
        assert_eq!(units, vec!["V", "m", ""]);
    }
}
