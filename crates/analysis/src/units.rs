//! The unit of a results file's column, and its conversion to SI.
//!
//! A column's header may carry a unit, `x [mm]` or `Time (ms)` (see
//! [`Results::parse_csv`](crate::Results::parse_csv)). It is parsed by the project's own unit parser
//! ([`kirchhoff_model::units`]), and every value of the column is converted to SI with its factor,
//! so that a file exported in mm, bar, L/min and rpm (Amesim's defaults) or in ms and deg compares
//! with a model's SI results: `SI value = factor × value as written`.
//!
//! A unit is a factor only. A temperature in °C or °F is a factor *and an offset* from kelvin, which
//! the unit parser does not represent, so such a column is refused with a message that says so
//! rather than converted wrongly. `[]`, `[-]` and `[null]` (Amesim's "no unit") mean no unit: the
//! values are taken as they are and their dimension is not checked.

use kirchhoff_model::units::{Dimension, Unit};

/// How one column of a results file is read.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnUnit {
    /// The header as written (`x [mm]`).
    pub header: String,
    /// The column's name without its unit (`x`).
    pub name: String,
    /// The unit as written (`mm`); `None` when the header gives none.
    pub written: Option<String>,
    /// The unit's dimension; `None` when the header gives no unit.
    pub dim: Option<Dimension>,
    /// SI value = `factor` × value as written (1 without a unit).
    pub factor: f64,
    /// `1/factor` when that is an integer (mm, ms, mV: 1000): values are divided by it, which is
    /// correctly rounded (10 ms is exactly the double 0.01 s), where multiplying by the inexact
    /// 0.001 is not always.
    divisor: Option<f64>,
}

/// Spellings of temperatures with an offset from kelvin, refused rather than converted.
const OFFSET_TEMPERATURES: &[&str] = &["degC", "°C", "℃", "degF", "°F", "℉", "Celsius", "Fahrenheit"];

/// Whether `unit` is a temperature with an offset (°C, °F), compared ignoring ASCII case.
pub fn is_offset_temperature(unit: &str) -> bool {
    let u = unit.trim();
    OFFSET_TEMPERATURES.iter().any(|t| t.eq_ignore_ascii_case(u))
}

/// Units as written that mean "no unit": the values are taken as they are.
fn means_no_unit(unit: &str) -> bool {
    matches!(unit.trim(), "" | "-" | "null")
}

impl ColumnUnit {
    /// A column whose header gives no unit: its values are read as they are.
    pub fn none(header: &str, name: &str) -> Self {
        ColumnUnit {
            header: header.trim().to_string(),
            name: name.to_string(),
            written: None,
            dim: None,
            factor: 1.0,
            divisor: None,
        }
    }

    /// The column `header` (named `name`) with the unit `written` from its header. `Err` says why
    /// the unit cannot be used: it does not parse, or it is a temperature with an offset.
    pub fn parse(header: &str, name: &str, written: &str) -> Result<Self, String> {
        let written = written.trim();
        if means_no_unit(written) {
            return Ok(ColumnUnit::none(header, name));
        }
        if is_offset_temperature(written) {
            return Err(format!(
                "`{written}` is a temperature with an offset from kelvin, which a unit factor cannot \
                 convert; write the column in K"
            ));
        }
        let unit = Unit::parse(written).map_err(|e| e.to_string())?;
        if !(unit.factor.is_finite() && unit.factor > 0.0) {
            return Err(format!("`{written}` has no usable factor to SI ({})", unit.factor));
        }
        let inverse = (1.0 / unit.factor).round();
        let divisor = (unit.factor < 1.0 && (2.0..=9.007_199_254_740_992e15).contains(&inverse))
            .then_some(inverse)
            .filter(|&d| 1.0 / d == unit.factor);
        Ok(ColumnUnit {
            header: header.trim().to_string(),
            name: name.to_string(),
            written: Some(written.to_string()),
            dim: Some(unit.dim),
            factor: unit.factor,
            divisor,
        })
    }

    /// A value as written, in SI.
    pub fn to_si(&self, v: f64) -> f64 {
        match self.divisor {
            Some(d) => v / d,
            None => v * self.factor,
        }
    }

    /// The SI unit of the converted values (`m`, `Pa`, `rad/s`; `1` when dimensionless), or empty
    /// when the header gives no unit.
    pub fn si(&self) -> &'static str {
        self.dim.map_or("", |d| d.symbol())
    }

    /// Whether reading the column changes its numbers (a unit with a factor other than 1).
    pub fn converts(&self) -> bool {
        self.factor != 1.0
    }

    /// The conversion in words: `x [mm] → m (×0.001)`.
    pub fn describe(&self) -> String {
        format!("{} → {} (×{})", self.header, self.si(), short_number(self.factor))
    }
}

/// A dimension in words, with its SI unit: `a length [m]`, `an angle [rad]`, `a quantity in
/// [m*A]` for one without a name.
pub fn quantity(d: Dimension) -> String {
    match d.name() {
        Some(n) if n.starts_with(['a', 'e', 'i', 'o', 'u']) => format!("an {n} [{}]", d.symbol()),
        Some(n) => format!("a {n} [{}]", d.symbol()),
        None => format!("a quantity in [{}]", d.symbol()),
    }
}

/// A factor as a short decimal: exact ones as they are (`0.001`, `100000`), others to 6
/// significant digits (`0.10472`, `1.66667e-5`).
pub fn short_number(x: f64) -> String {
    let plain = x.to_string();
    if plain.trim_start_matches(['-', '0', '.']).len() <= 7 {
        return plain;
    }
    let magnitude = x.abs().log10().floor();
    if (-3.0..6.0).contains(&magnitude) {
        let decimals = (5.0 - magnitude) as usize;
        let s = format!("{x:.decimals$}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{x:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exponent}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn column(unit: &str) -> ColumnUnit {
        ColumnUnit::parse(&format!("y [{unit}]"), "y", unit).unwrap()
    }

    #[test]
    fn factors_to_si_are_the_closed_form_ones() {
        // Each factor from its definition: 1 kV = 10³ V, 1 ms = 10⁻³ s, 1 L/min = 10⁻³ m³ per
        // 60 s, 1 rpm = 2π rad per 60 s, 1 bar = 10⁵ Pa.
        let cases = [
            ("kV", 1e3, "V"),
            ("ms", 1e-3, "s"),
            ("L/min", 1e-3 / 60.0, "m^3/s"),
            ("rpm", 2.0 * PI / 60.0, "rad/s"),
            ("bar", 1e5, "Pa"),
            ("mm", 1e-3, "m"),
            ("mV", 1e-3, "V"),
            ("deg", PI / 180.0, "rad"),
        ];
        for (unit, factor, si) in cases {
            let c = column(unit);
            assert!((c.factor - factor).abs() <= 1e-15 * factor, "{unit}: {} vs {factor}", c.factor);
            assert_eq!(c.si(), si, "{unit}");
            for v in [1.0, -2.5, 1234.5678] {
                let got = c.to_si(v);
                assert!((got - v * factor).abs() <= 2e-16 * (v * factor).abs(), "{v} {unit}: {got}");
            }
        }
        // A decimal submultiple divides by the exact integer: 10 ms is the double 0.01 s and
        // 1500 mm the double 1.5 m, as written in SI (multiplying by 0.001 gives 0.010000000000000002
        // for 10 ms).
        assert_eq!(column("ms").to_si(10.0), 0.01);
        assert_eq!(column("mm").to_si(1500.0), 1.5);
        assert_eq!(column("kV").to_si(0.25), 250.0);
        assert_eq!(column("bar").to_si(25.0), 2.5e6);
        // SI units and "no unit" leave the numbers alone.
        assert!(!column("m/s").converts() && column("m/s").si() == "m/s");
        for none in ["", "-", "null"] {
            let c = column(none);
            assert_eq!((c.written.clone(), c.dim, c.to_si(3.5)), (None, None, 3.5), "`{none}`");
        }
    }

    #[test]
    fn unknown_and_offset_units_are_refused() {
        let e = ColumnUnit::parse("p [psi]", "p", "psi").unwrap_err();
        assert_eq!(e, "unknown unit `psi` in `psi`");
        let e = ColumnUnit::parse("w [RPM]", "w", "RPM").unwrap_err();
        assert!(e.contains("did you mean `rpm`"), "{e}");
        for t in ["degC", "°C", "degF", "celsius"] {
            let e = ColumnUnit::parse("T", "T", t).unwrap_err();
            assert!(e.contains("offset from kelvin") && e.contains(t), "{e}");
        }
        // Kelvin is a factor only.
        assert_eq!(column("mK").to_si(300.0), 0.3);
    }

    #[test]
    fn conversions_read_as_short_lines() {
        assert_eq!(column("mm").describe(), "y [mm] → m (×0.001)");
        assert_eq!(column("bar").describe(), "y [bar] → Pa (×100000)");
        assert_eq!(column("rpm").describe(), "y [rpm] → rad/s (×0.10472)");
        assert_eq!(column("L/min").describe(), "y [L/min] → m^3/s (×1.66667e-5)");
        assert_eq!(column("%").describe(), "y [%] → 1 (×0.01)");
        assert_eq!(short_number(60.0), "60");
    }
}
