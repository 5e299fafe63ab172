//! Physical units at the edges of Kirchhoff.
//!
//! Everything inside the tool is SI; units appear only where numbers enter it.
//! A model-file parameter is a bare number (already SI) or a string such as
//! `"152 cm^3"`, `"2.5MPa"` or `"12000 rpm"`, and each parameter declares the
//! unit it expects (`"m^3/rad"`, `"Pa"`, `"1"`). [`parse_quantity`] converts
//! the text to SI and checks its dimension against that unit.
//!
//! # Grammar
//!
//! ```text
//! quantity := number [unit]                     "-3.5e-2 N*m/A", "2.5MPa", "3"
//! unit     := power (("*" | "·" | "/") power)*  left-associative: m/s/s = m/s^2
//! power    := atom ["^" int | "^(" int ")"]     int may be negative: s^-1, m^(-2)
//! atom     := symbol | "1" | "(" unit ")"       "1" is dimensionless: 1/s
//! symbol   := [prefix] name | unprefixed-name   kOhm, µm, um, MPa, mbar, rpm, %
//! ```
//!
//! Whitespace is allowed around operators but never replaces one (`N m` is an
//! error; write `N*m`), and digits glued to a symbol (`m2`) are rejected rather
//! than guessed. A symbol is looked up exactly first, then as prefix + symbol,
//! so `min` is a minute, `mm` a millimetre, `h` an hour, `cd` a candela, `Pa`
//! a pascal and `hPa` a hectopascal.
//!
//! # Why angle is a dimension
//!
//! In strict SI the radian is 1, so `ml/rev`, `ml/rad` and `ml` would all have
//! the same dimension and a displacement given per revolution where one per
//! radian is expected would silently be 2π off. Here angle is a ninth base
//! dimension: `rad`, `deg` and `rev` are angles and `rpm` is angle/time (it
//! fits `rad/s`, while `Hz` is 1/s and does not); `1.2 ml/rev` fits `m^3/rad`
//! but not `m^3`.
//!
//! # Exactness
//!
//! A unit is a coefficient built from exact constants (60, 3600, π) times a
//! power of ten. The power of ten is applied last, by dividing by an exactly
//! representable 10^k, so `152 cm^3` is exactly the double `1.52e-4`.

use std::fmt;

mod dimension;
mod parse;
#[cfg(test)]
mod tests;

pub use dimension::Dimension;
use parse::{pow10, quantity, Parser};

/// A unit: SI value = number * factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Multiplier from a number in this unit to SI.
    pub factor: f64,
    /// The unit's dimension.
    pub dim: Dimension,
}

impl Unit {
    /// Parses a unit expression such as `"m^3/(s*Pa)"`, `"kOhm"` or `"1"`.
    pub fn parse(s: &str) -> Result<Unit, UnitError> {
        let u = Parser { text: s, pos: 0 }.unit_to_end()?;
        let (factor, dim) = (u.coef * pow10(u.exp10), u.dim);
        Ok(Unit { factor, dim })
    }
}

/// Parses "152 cm^3", "2.5MPa", "-1e-3 m" or "3" (a bare number is already SI)
/// into SI, checking the dimension against `expected` (a unit string such as
/// "m^3/rad"; only its dimension matters).
pub fn parse_quantity(text: &str, expected: &str) -> Result<f64, UnitError> {
    let want = Unit::parse(expected)?;
    match quantity(text)? {
        (_, Some(found)) if found != want.dim => Err(UnitError::WrongDimension {
            text: text.to_string(),
            found,
            expected: want.dim,
            expected_unit: expected.trim().to_string(),
        }),
        (value, _) => Ok(value),
    }
}

/// Same as [`parse_quantity`], returning the SI value and the dimension found
/// (dimensionless for a bare number), without checking.
pub fn parse_quantity_any(text: &str) -> Result<(f64, Dimension), UnitError> {
    let (value, dim) = quantity(text)?;
    Ok((value, dim.unwrap_or(Dimension::NONE)))
}

/// Same as [`parse_quantity_any`], with `None` as the dimension of a bare number (whose unit is
/// not known: it is SI in whatever unit the value has).
pub fn parse_quantity_dim(text: &str) -> Result<(f64, Option<Dimension>), UnitError> {
    quantity(text)
}

/// Why a unit or quantity was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum UnitError {
    /// Malformed unit text.
    Syntax {
        /// The whole text given (quantity, or unit string for [`Unit::parse`]).
        text: String,
        /// Byte offset of the problem in `text`.
        at: usize,
        /// What is wrong.
        message: String,
    },
    /// A symbol that is not a known unit.
    UnknownUnit {
        /// The whole text given.
        text: String,
        /// The unknown symbol.
        symbol: String,
        /// A "did you mean" replacement for `symbol`, for near misses.
        suggestion: Option<String>,
    },
    /// A valid quantity of the wrong dimension for the parameter.
    WrongDimension {
        /// The quantity text.
        text: String,
        /// Its dimension.
        found: Dimension,
        /// The dimension of `expected_unit`.
        expected: Dimension,
        /// The unit the parameter declares.
        expected_unit: String,
    },
    /// The text does not start with a finite number.
    NotANumber {
        /// The quantity text.
        text: String,
    },
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnitError::Syntax { text, at, message } => {
                write!(f, "invalid unit in `{text}` at byte {at}: {message}")
            }
            UnitError::UnknownUnit { text, symbol, suggestion } => {
                write!(f, "unknown unit `{symbol}` in `{text}`")?;
                match suggestion {
                    Some(s) => write!(f, "; did you mean `{s}`?"),
                    None => Ok(()),
                }
            }
            UnitError::WrongDimension { text, found, expected, expected_unit } => {
                match found.name() {
                    Some(n) => write!(f, "`{text}` is {} [{found}]", with_article(n))?,
                    None => write!(f, "`{text}` has dimension [{found}]")?,
                }
                let what = expected.name().map(with_article);
                let what = what.as_deref().unwrap_or("a quantity in");
                write!(f, ", but this parameter expects {what} [{expected_unit}]")
            }
            UnitError::NotANumber { text } => write!(
                f,
                "`{text}` is not a number (expected a finite number, \
                 optionally followed by a unit, e.g. `2.5 MPa`)"
            ),
        }
    }
}

impl std::error::Error for UnitError {}

fn with_article(name: &str) -> String {
    let an = name.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {name}", if an { "an" } else { "a" })
}
