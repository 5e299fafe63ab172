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

use std::f64::consts::{PI, TAU};
use std::fmt;

/// Exponents of the SI base dimensions plus a separate angle dimension:
/// kg, m, s, A (`a`), K (`k`), mol, cd and rad.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dimension {
    /// Mass (kg).
    pub kg: i8,
    /// Length (m).
    pub m: i8,
    /// Time (s).
    pub s: i8,
    /// Electric current (A).
    pub a: i8,
    /// Temperature (K).
    pub k: i8,
    /// Amount of substance (mol).
    pub mol: i8,
    /// Luminous intensity (cd).
    pub cd: i8,
    /// Plane angle (rad), kept separate from "dimensionless" on purpose.
    pub rad: i8,
}

const OVERFLOW: &str = "dimension exponent out of i8 range";

impl Dimension {
    /// Dimensionless.
    pub const NONE: Dimension = Dimension::from_exponents([0; 8]);

    /// From exponents in the order kg, m, s, A, K, mol, cd, rad.
    #[rustfmt::skip]
    pub const fn from_exponents([kg, m, s, a, k, mol, cd, rad]: [i8; 8]) -> Dimension {
        Dimension { kg, m, s, a, k, mol, cd, rad }
    }

    /// Exponents in the order kg, m, s, A, K, mol, cd, rad.
    pub const fn exponents(self) -> [i8; 8] {
        [self.kg, self.m, self.s, self.a, self.k, self.mol, self.cd, self.rad]
    }

    /// True when every exponent is zero (angle included: `rad` is not dimensionless).
    pub fn is_dimensionless(&self) -> bool {
        *self == Dimension::NONE
    }

    /// Product. Panics if an exponent leaves the i8 range (see [`Self::checked_mul`]).
    #[allow(clippy::should_implement_trait)] // the method name is part of the agreed API
    pub fn mul(self, o: Dimension) -> Dimension {
        self.checked_mul(o).expect(OVERFLOW)
    }

    /// Quotient. Panics if an exponent leaves the i8 range.
    #[allow(clippy::should_implement_trait)]
    pub fn div(self, o: Dimension) -> Dimension {
        self.checked_div(o).expect(OVERFLOW)
    }

    /// Integer power. Panics if an exponent leaves the i8 range.
    pub fn powi(self, n: i32) -> Dimension {
        self.checked_powi(n).expect(OVERFLOW)
    }

    /// Product, or `None` if an exponent leaves the i8 range.
    pub fn checked_mul(self, o: Dimension) -> Option<Dimension> {
        self.zip(o, i8::checked_add)
    }

    /// Quotient, or `None` if an exponent leaves the i8 range.
    pub fn checked_div(self, o: Dimension) -> Option<Dimension> {
        self.zip(o, i8::checked_sub)
    }

    /// Integer power, or `None` if an exponent leaves the i8 range.
    pub fn checked_powi(self, n: i32) -> Option<Dimension> {
        self.zip(self, |e, _| i8::try_from(i32::from(e).checked_mul(n)?).ok())
    }

    fn zip(self, o: Dimension, f: impl Fn(i8, i8) -> Option<i8>) -> Option<Dimension> {
        let (a, b, mut out) = (self.exponents(), o.exponents(), [0i8; 8]);
        for (r, (x, y)) in out.iter_mut().zip(a.into_iter().zip(b)) {
            *r = f(x, y)?;
        }
        Some(Dimension::from_exponents(out))
    }

    /// A human name for common dimensions ("pressure", "torque or energy", ...).
    pub fn name(&self) -> Option<&'static str> {
        let is_self = |unit: &str| Unit::parse(unit).is_ok_and(|u| u.dim == *self);
        NAMES.iter().find(|(unit, _)| is_self(unit)).map(|p| p.1)
    }
}

/// In SI base units, e.g. `kg*m^2/(s^3*A)`; `1` when dimensionless.
impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        let (mut num, mut den) = (Vec::new(), Vec::new());
        for (sym, e) in BASE.iter().zip(self.exponents()) {
            let side = if e > 0 { &mut num } else { &mut den };
            match i16::from(e).abs() {
                0 => {}
                1 => side.push(sym.to_string()),
                n => side.push(format!("{sym}^{n}")),
            }
        }
        if num.is_empty() {
            num.push("1".to_string());
        }
        let top = num.join("*");
        match den.len() {
            0 => write!(f, "{top}"),
            1 => write!(f, "{top}/{}", den[0]),
            _ => write!(f, "{top}/({})", den.join("*")),
        }
    }
}

/// Dimension names, keyed by a unit of that dimension. No two rows may share a dimension.
#[rustfmt::skip]
const NAMES: &[(&str, &str)] = &[
    ("1", "dimensionless number"), ("kg", "mass"), ("m", "length"), ("s", "time"),
    ("A", "current"), ("K", "temperature"), ("mol", "amount of substance"),
    ("cd", "luminous intensity"), ("rad", "angle"), ("m^2", "area"), ("m^3", "volume"),
    ("m/s", "velocity"), ("m/s^2", "acceleration"), ("Hz", "frequency"),
    ("rad/s", "angular velocity"), ("rad/s^2", "angular acceleration"), ("N", "force"),
    ("J", "torque or energy"), ("W", "power"), ("Pa", "pressure"), ("m^3/s", "volume flow"),
    ("kg/m^3", "density"), ("C", "electric charge"), ("V", "voltage"), ("Ohm", "resistance"),
    ("S", "conductance"), ("H", "inductance"), ("F", "capacitance"),
    ("Wb", "torque per current or magnetic flux"), ("T", "magnetic flux density"),
    ("V/m", "electric field"), ("V*s/rad", "voltage per angular velocity (back-EMF constant)"),
    ("m^3/rad", "volume per angle (displacement)"), ("m^3/(s*Pa)", "hydraulic conductance"),
    ("Pa*s/m^3", "hydraulic resistance"), ("N*m*s/rad", "rotational damping"),
    ("N*s/m", "translational damping or mass flow"), ("N/m", "stiffness"),
    ("N*m/rad", "rotational stiffness"), ("kg*m^2", "moment of inertia"),
    ("Pa*s", "dynamic viscosity"), ("m^2/s", "kinematic viscosity"),
    ("W/K", "thermal conductance"), ("K/W", "thermal resistance"), ("J/K", "heat capacity"),
];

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

/// Symbols preferred when a dimension is shown (signal units inferred by the compiler), before the
/// units of [`NAMES`]: torque as `N*m` rather than `J`, a motor constant as `N*m/A` rather than
/// `Wb`, a rate as `1/s` rather than `Hz`, and a few rates and gains of the library's domains.
const PREFERRED: &[&str] = &["N*m", "N*m/A", "1/s", "Pa/s", "Pa/m^3", "m^3/Pa", "A/V", "N/A"];
impl Dimension {
    /// A unit symbol for this dimension: `"Pa"`, `"m^3/s"`, `"N*m"` (torque rather than `J`) for
    /// the common ones ([`PREFERRED`], then [`NAMES`]), otherwise SI base units
    /// (`"kg*m^2/(s^3*A)"`).
    pub fn symbol(&self) -> &'static str {
        use std::collections::HashMap;
        use std::sync::{Mutex, OnceLock};
        static KNOWN: OnceLock<Vec<(Dimension, &'static str)>> = OnceLock::new();
        static OTHER: Mutex<Option<HashMap<Dimension, &'static str>>> = Mutex::new(None);
        let known = KNOWN.get_or_init(|| {
            let mut v: Vec<(Dimension, &'static str)> = Vec::new();
            for sym in PREFERRED.iter().copied().chain(NAMES.iter().map(|n| n.0)) {
                let d = Unit::parse(sym).expect("a listed symbol parses").dim;
                if !v.iter().any(|(e, _)| *e == d) {
                    v.push((d, sym));
                }
            }
            v
        });
        if let Some((_, s)) = known.iter().find(|(d, _)| d == self) {
            return s;
        }
        // Any other dimension is formatted once and kept: there are few in one program.
        let mut other = OTHER.lock().unwrap_or_else(|e| e.into_inner());
        other.get_or_insert_with(HashMap::new).entry(*self).or_insert_with(|| self.to_string().leak())
    }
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

/// A unit while parsing: coef * 10^exp10, kept apart so decimal prefixes stay exact.
#[derive(Clone, Copy, Debug)]
struct Scaled {
    coef: f64,
    exp10: i32,
    dim: Dimension,
}

impl Scaled {
    /// `self * o`, or `self / o` when `divide`; `None` if an exponent overflows.
    fn combine(self, o: Scaled, divide: bool) -> Option<Scaled> {
        let o = if divide { o.pow(-1)? } else { o };
        let (coef, exp10) = (self.coef * o.coef, self.exp10.checked_add(o.exp10)?);
        let dim = self.dim.checked_mul(o.dim)?;
        Some(Scaled { coef, exp10, dim })
    }

    fn pow(self, n: i32) -> Option<Scaled> {
        let (coef, exp10) = (self.coef.powi(n), self.exp10.checked_mul(n)?);
        let dim = self.dim.checked_powi(n)?;
        Some(Scaled { coef, exp10, dim })
    }
}

/// 10^e, correctly rounded (exact for 0 <= e <= 22).
fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().expect("a valid float literal")
}

/// x * 10^e; for small negative e, divide by the exact 10^-e (one rounding, not two).
fn scale10(x: f64, e: i32) -> f64 {
    if (-22..0).contains(&e) {
        x / pow10(-e)
    } else {
        x * pow10(e)
    }
}

/// (symbol, coefficient, power of ten, dimension)
type Symbol = (&'static str, f64, i32, Dimension);

/// Table shorthand: exponents of kg, m, s and A.
const fn d(kg: i8, m: i8, s: i8, a: i8) -> Dimension {
    Dimension::from_exponents([kg, m, s, a, 0, 0, 0, 0])
}
const ANGLE: Dimension = Dimension::from_exponents([0, 0, 0, 0, 0, 0, 0, 1]);

/// Symbols that take SI prefixes.
#[rustfmt::skip]
const PREFIXED: &[Symbol] = &[
    ("m", 1.0, 0, d(0, 1, 0, 0)),    ("g", 1.0, -3, d(1, 0, 0, 0)),  ("s", 1.0, 0, d(0, 0, 1, 0)),
    ("A", 1.0, 0, d(0, 0, 0, 1)),    ("rad", 1.0, 0, ANGLE),
    ("K", 1.0, 0, Dimension::from_exponents([0, 0, 0, 0, 1, 0, 0, 0])),
    ("mol", 1.0, 0, Dimension::from_exponents([0, 0, 0, 0, 0, 1, 0, 0])),
    ("cd", 1.0, 0, Dimension::from_exponents([0, 0, 0, 0, 0, 0, 1, 0])),
    ("V", 1.0, 0, d(1, 2, -3, -1)),  ("Ohm", 1.0, 0, d(1, 2, -3, -2)),
    ("Ω", 1.0, 0, d(1, 2, -3, -2)),  ("\u{2126}", 1.0, 0, d(1, 2, -3, -2)), // omega, ohm sign
    ("H", 1.0, 0, d(1, 2, -2, -2)),  ("F", 1.0, 0, d(-1, -2, 4, 2)), ("N", 1.0, 0, d(1, 1, -2, 0)),
    ("Pa", 1.0, 0, d(1, -1, -2, 0)), ("W", 1.0, 0, d(1, 2, -3, 0)),  ("J", 1.0, 0, d(1, 2, -2, 0)),
    ("Hz", 1.0, 0, d(0, 0, -1, 0)),  ("C", 1.0, 0, d(0, 0, 1, 1)),   ("S", 1.0, 0, d(-1, -2, 3, 2)),
    ("Wb", 1.0, 0, d(1, 2, -2, -1)), ("T", 1.0, 0, d(1, 0, -2, -1)), ("l", 1.0, -3, d(0, 3, 0, 0)),
    ("L", 1.0, -3, d(0, 3, 0, 0)),   ("bar", 1.0, 5, d(1, -1, -2, 0)),
];

/// Symbols that take no prefix.
#[rustfmt::skip]
const UNPREFIXED: &[Symbol] = &[
    ("kg", 1.0, 0, d(1, 0, 0, 0)),   ("min", 60.0, 0, d(0, 0, 1, 0)), ("h", 3600.0, 0, d(0, 0, 1, 0)),
    ("deg", PI / 180.0, 0, ANGLE),   ("rev", TAU, 0, ANGLE),          ("%", 1.0, -2, Dimension::NONE),
    ("rpm", TAU / 60.0, 0, Dimension::from_exponents([0, 0, -1, 0, 0, 0, 0, 1])),
];

/// SI prefixes and their powers of ten; "da" must precede "d".
#[rustfmt::skip]
const PREFIXES: &[(&str, i32)] = &[
    ("Y", 24), ("Z", 21), ("E", 18), ("P", 15), ("T", 12), ("G", 9), ("M", 6), ("k", 3),
    ("h", 2), ("da", 1), ("d", -1), ("c", -2), ("m", -3), ("u", -6), ("µ", -6), ("μ", -6),
    ("n", -9), ("p", -12), ("f", -15), ("a", -18), ("z", -21), ("y", -24),
];

/// Near misses for "did you mean", matched ignoring ASCII case, possibly after a prefix.
#[rustfmt::skip]
const ALIASES: &[(&str, &str)] = &[
    ("Nm", "N*m"), ("Nms", "N*m*s"), ("Ns", "N*s"), ("Pas", "Pa*s"), ("Ws", "W*s"),
    ("Wh", "W*h"), ("Vs", "V*s"), ("As", "A*s"), ("Ah", "A*h"), ("ohm", "Ohm"),
    ("ohms", "Ohm"), ("sec", "s"), ("secs", "s"), ("second", "s"), ("seconds", "s"),
    ("mins", "min"), ("minute", "min"), ("minutes", "min"), ("hr", "h"), ("hrs", "h"),
    ("hour", "h"), ("hours", "h"), ("°", "deg"), ("degree", "deg"), ("degrees", "deg"),
    ("litre", "l"), ("liter", "l"), ("cc", "cm^3"), ("lpm", "l/min"), ("rps", "rev/s"),
];

fn find(table: &[Symbol], name: &str) -> Option<Scaled> {
    let &(_, coef, exp10, dim) = table.iter().find(|s| s.0 == name)?;
    Some(Scaled { coef, exp10, dim })
}

/// Exact symbol first, then prefix + prefixable symbol.
fn lookup(sym: &str) -> Option<Scaled> {
    let exact = find(PREFIXED, sym).or_else(|| find(UNPREFIXED, sym));
    exact.or_else(|| {
        PREFIXES.iter().find_map(|&(p, e)| {
            let mut base = find(PREFIXED, sym.strip_prefix(p)?)?;
            base.exp10 += e;
            Some(base)
        })
    })
}

fn suggest(sym: &str) -> Option<String> {
    // (prefix, spelling, fix): known near misses ("kohm" -> "kOhm", "kNm" -> "kN*m"), then real
    // symbols ("KOhm" -> "kOhm"). Matched ignoring ASCII case; a prefix as written wins
    // ("mOHM" -> "mOhm", not "MOhm").
    let mut rows = Vec::new();
    for p in std::iter::once("").chain(PREFIXES.iter().map(|p| p.0)) {
        for &(bad, good) in ALIASES {
            let fix = format!("{p}{good}");
            if lookup(fix.split(|c| !is_symbol_char(c)).next().unwrap_or("")).is_some() {
                rows.push((p, format!("{p}{bad}"), fix));
            }
        }
        let bases = if p.is_empty() { UNPREFIXED } else { &[] };
        for s in bases.iter().chain(PREFIXED) {
            rows.push((p, format!("{p}{}", s.0), format!("{p}{}", s.0)));
        }
    }
    rows.retain(|(_, spelling, _)| spelling.eq_ignore_ascii_case(sym));
    let best = rows.into_iter().min_by_key(|(p, _, _)| !sym.starts_with(p));
    // Otherwise a plural: "rads" -> "rad".
    let singular = sym.strip_suffix('s').filter(|s| lookup(s).is_some());
    best.map(|row| row.2).or_else(|| singular.map(String::from))
}

fn is_symbol_char(c: char) -> bool {
    c.is_alphabetic() || c == '%' || c == '°'
}

/// A number and an optional unit; the dimension is `None` for a bare number.
fn quantity(text: &str) -> Result<(f64, Option<Dimension>), UnitError> {
    let nan = || UnitError::NotANumber { text: text.into() };
    let mut p = Parser { text, pos: 0 };
    p.skip_ws();
    let start = p.pos;
    p.sign();
    let mut digits = p.take_while(|c| c.is_ascii_digit()).len();
    if p.peek() == Some('.') {
        p.bump();
        digits += p.take_while(|c| c.is_ascii_digit()).len();
    }
    if digits == 0 {
        return Err(nan());
    }
    if matches!(p.peek(), Some('e' | 'E')) {
        let mantissa_end = p.pos;
        p.bump();
        p.sign();
        if p.take_while(|c| c.is_ascii_digit()).is_empty() {
            p.pos = mantissa_end; // not an exponent: "2Em" is 2 exametres
        }
    }
    let number: f64 = text[start..p.pos].parse().map_err(|_| nan())?;
    p.skip_ws();
    let (value, dim) = match p.peek() {
        None => (number, None),
        Some(_) => {
            let u = p.unit_to_end()?;
            (scale10(number * u.coef, u.exp10), Some(u.dim))
        }
    };
    if value.is_finite() {
        Ok((value, dim))
    } else {
        Err(nan())
    }
}

struct Parser<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<char> {
        self.text[self.pos..].chars().next()
    }

    fn bump(&mut self) {
        self.pos += self.peek().map_or(0, char::len_utf8);
    }

    fn take_while(&mut self, f: impl Fn(char) -> bool) -> &'a str {
        let start = self.pos;
        while self.peek().is_some_and(&f) {
            self.bump();
        }
        &self.text[start..self.pos]
    }

    fn skip_ws(&mut self) {
        self.take_while(char::is_whitespace);
    }

    fn sign(&mut self) {
        if matches!(self.peek(), Some('+' | '-')) {
            self.bump();
        }
    }

    fn syntax<T>(&self, at: usize, message: impl Into<String>) -> Result<T, UnitError> {
        let (text, message) = (self.text.into(), message.into());
        Err(UnitError::Syntax { text, at, message })
    }

    fn checked<T>(&self, at: usize, value: Option<T>) -> Result<T, UnitError> {
        value.map_or_else(|| self.syntax(at, "exponent too large"), Ok)
    }

    /// A whole unit, from the current position to the end of the text.
    fn unit_to_end(&mut self) -> Result<Scaled, UnitError> {
        let start = self.pos;
        let u = self.product()?;
        self.skip_ws();
        match self.peek() {
            None if (u.coef * pow10(u.exp10)).is_normal() => Ok(u),
            None => self.syntax(start, "unit scale factor is out of range"),
            Some(')') => self.syntax(self.pos, "unmatched `)`"),
            Some(c) if is_symbol_char(c) || c.is_ascii_digit() || c == '(' => {
                self.syntax(self.pos, "missing operator: join units with `*` or `/` (e.g. `N*m`)")
            }
            Some(c) => self.syntax(self.pos, format!("unexpected `{c}`")),
        }
    }

    fn product(&mut self) -> Result<Scaled, UnitError> {
        let mut acc = self.power()?;
        loop {
            self.skip_ws();
            let at = self.pos;
            let divide = match self.peek() {
                Some('*' | '·' | '⋅') => false,
                Some('/') => true,
                _ => return Ok(acc),
            };
            self.bump();
            let rhs = self.power()?;
            acc = self.checked(at, acc.combine(rhs, divide))?;
        }
    }

    fn power(&mut self) -> Result<Scaled, UnitError> {
        let base = self.atom()?;
        self.skip_ws();
        if self.peek() != Some('^') {
            return Ok(base);
        }
        let at = self.pos;
        self.bump();
        self.skip_ws();
        let paren = self.peek() == Some('(');
        if paren {
            self.bump();
            self.skip_ws();
        }
        let start = self.pos;
        self.sign();
        if self.take_while(|c| c.is_ascii_digit()).is_empty() {
            return self.syntax(start, "expected an integer power after `^`");
        }
        if self.peek() == Some('.') {
            return self.syntax(self.pos, "powers must be integers");
        }
        let Ok(n) = self.text[start..self.pos].parse::<i32>() else {
            return self.syntax(start, "exponent too large");
        };
        if paren {
            self.skip_ws();
            if self.peek() != Some(')') {
                return self.syntax(self.pos, "expected `)` after the power");
            }
            self.bump();
        }
        self.checked(at, base.pow(n))
    }

    fn atom(&mut self) -> Result<Scaled, UnitError> {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            None => self.syntax(start, "expected a unit"),
            Some('(') => {
                self.bump();
                let inner = self.product()?;
                self.skip_ws();
                match self.peek() {
                    Some(')') => {
                        self.bump();
                        Ok(inner)
                    }
                    None => self.syntax(start, "unclosed `(`"),
                    Some(c) => self.syntax(self.pos, format!("expected `)`, found `{c}`")),
                }
            }
            Some(c) if c.is_ascii_digit() => {
                if self.take_while(|c| c.is_ascii_digit() || c == '.') == "1" {
                    let (coef, exp10, dim) = (1.0, 0, Dimension::NONE);
                    Ok(Scaled { coef, exp10, dim })
                } else {
                    self.syntax(start, "a number inside a unit must be `1` (as in `1/s`)")
                }
            }
            Some(c) if is_symbol_char(c) => {
                let sym = self.take_while(is_symbol_char);
                let at = self.pos;
                let digits = self.take_while(|c| c.is_ascii_digit());
                if !digits.is_empty() {
                    let msg = format!("digits directly after `{sym}` are not allowed; ");
                    return self.syntax(at, msg + &format!("write a power as `{sym}^{digits}`"));
                }
                lookup(sym).ok_or_else(|| {
                    let (text, symbol, suggestion) = (self.text.into(), sym.into(), suggest(sym));
                    UnitError::UnknownUnit { text, symbol, suggestion }
                })
            }
            Some(c) => self.syntax(start, format!("expected a unit, found `{c}`")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dim(unit: &str) -> Dimension {
        Unit::parse(unit).unwrap().dim
    }

    fn assert_close(got: f64, want: f64, what: &str) {
        let relative_error = ((got - want) / want).abs();
        assert!(relative_error <= 1e-15, "{what}: {got} != {want}");
    }

    fn syntax(text: &str, at: usize, message: &str) -> UnitError {
        let (text, message) = (text.into(), message.into());
        UnitError::Syntax { text, at, message }
    }

    fn unknown(text: &str, symbol: &str, suggestion: Option<&str>) -> UnitError {
        let (text, symbol, suggestion) = (text.into(), symbol.into(), suggestion.map(Into::into));
        UnitError::UnknownUnit { text, symbol, suggestion }
    }

    #[test]
    fn every_symbol_has_its_si_factor_and_dimension() {
        #[rustfmt::skip]
        let cases: &[(&str, f64, &str)] = &[
            ("m", 1.0, "m"), ("g", 1e-3, "kg"), ("kg", 1.0, "kg"), ("s", 1.0, "s"),
            ("A", 1.0, "A"), ("K", 1.0, "K"), ("mol", 1.0, "mol"), ("cd", 1.0, "cd"),
            ("rad", 1.0, "rad"), ("V", 1.0, "kg*m^2/(s^3*A)"), ("Ohm", 1.0, "kg*m^2/(s^3*A^2)"),
            ("Ω", 1.0, "kg*m^2/(s^3*A^2)"), ("\u{2126}", 1.0, "kg*m^2/(s^3*A^2)"),
            ("H", 1.0, "kg*m^2/(s^2*A^2)"), ("F", 1.0, "s^4*A^2/(kg*m^2)"), ("N", 1.0, "kg*m/s^2"),
            ("Pa", 1.0, "kg/(m*s^2)"), ("W", 1.0, "kg*m^2/s^3"), ("J", 1.0, "kg*m^2/s^2"),
            ("Hz", 1.0, "1/s"), ("C", 1.0, "s*A"), ("S", 1.0, "s^3*A^2/(kg*m^2)"),
            ("Wb", 1.0, "kg*m^2/(s^2*A)"), ("T", 1.0, "kg/(s^2*A)"), ("l", 1e-3, "m^3"),
            ("L", 1e-3, "m^3"), ("bar", 1e5, "kg/(m*s^2)"), ("min", 60.0, "s"), ("h", 3600.0, "s"),
            ("deg", PI / 180.0, "rad"), ("rev", 2.0 * PI, "rad"), ("rpm", 2.0 * PI / 60.0, "rad/s"),
            ("%", 0.01, "1"),
        ];
        for &(sym, factor, shown) in cases {
            let u = Unit::parse(sym).unwrap();
            assert_close(u.factor, factor, sym);
            assert_eq!(u.dim.to_string(), shown, "{sym}");
        }
        for s in PREFIXED.iter().chain(UNPREFIXED) {
            let tested = cases.iter().any(|c| c.0 == s.0);
            assert!(tested, "symbol {} is not tested", s.0);
        }
    }

    #[test]
    fn prefixes_are_exact_and_exact_symbols_win() {
        #[rustfmt::skip]
        let cases: &[(&str, f64, &str)] = &[
            ("Ym", 1e24, "m"), ("Zm", 1e21, "m"), ("Em", 1e18, "m"), ("Pm", 1e15, "m"),
            ("Tm", 1e12, "m"), ("Gm", 1e9, "m"), ("Mm", 1e6, "m"), ("km", 1e3, "m"),
            ("hm", 1e2, "m"), ("dam", 1e1, "m"), ("dm", 1e-1, "m"), ("cm", 1e-2, "m"),
            ("mm", 1e-3, "m"), ("um", 1e-6, "m"), ("µm", 1e-6, "m"), ("μm", 1e-6, "m"),
            ("nm", 1e-9, "m"), ("pm", 1e-12, "m"), ("fm", 1e-15, "m"), ("am", 1e-18, "m"),
            ("zm", 1e-21, "m"), ("ym", 1e-24, "m"), ("mg", 1e-6, "kg"), ("ms", 1e-3, "s"),
            ("µs", 1e-6, "s"), ("mH", 1e-3, "H"), ("ml", 1e-6, "m^3"), ("mL", 1e-6, "m^3"),
            ("mbar", 100.0, "Pa"), ("hPa", 100.0, "Pa"), ("MPa", 1e6, "Pa"), ("kOhm", 1e3, "Ohm"),
            ("kΩ", 1e3, "Ohm"), ("MOhm", 1e6, "Ohm"), ("pF", 1e-12, "F"), ("µF", 1e-6, "F"),
            ("mA", 1e-3, "A"), ("kV", 1e3, "V"), ("MW", 1e6, "W"), ("kJ", 1e3, "J"),
            ("kN", 1e3, "N"), ("kHz", 1e3, "Hz"), ("mT", 1e-3, "T"), ("µWb", 1e-6, "Wb"),
            ("mK", 1e-3, "K"), ("mmol", 1e-3, "mol"), ("mcd", 1e-3, "cd"), ("mrad", 1e-3, "rad"),
            ("mS", 1e-3, "S"), ("nC", 1e-9, "C"), ("kg", 1.0, "kg"), ("min", 60.0, "s"),
            ("h", 3600.0, "s"), ("cd", 1.0, "cd"), ("Pa", 1.0, "N/m^2"),
            ("km/h", 1000.0 / 3600.0, "m/s"),
        ];
        for &(text, factor, base) in cases {
            let u = Unit::parse(text).unwrap();
            assert_eq!((u.factor, u.dim), (factor, dim(base)), "{text}");
        }
    }

    #[test]
    fn quantity_examples() {
        #[rustfmt::skip]
        let exact = [
            ("152 cm^3", "m^3", 1.52e-4), ("19 cm^2", "m^2", 1.9e-3), ("2.5 mH", "H", 2.5e-3),
            ("150 ml", "m^3", 1.5e-4), ("2.5 MPa", "Pa", 2.5e6), ("2.5MPa", "Pa", 2.5e6),
            ("  2.5   MPa  ", "Pa", 2.5e6), ("1 kOhm", "Ohm", 1000.0), ("1 mF", "F", 1e-3),
            ("-3.5e-2 N*m/A", "N*m/A", -3.5e-2), ("-3.5e-2 N*m/A", "J/A", -3.5e-2),
            ("7400 V/m", "V/m", 7400.0), ("0.2 V/(rad/s)", "V*s/rad", 0.2),
            ("1e-13 m^3/(s*Pa)", "m^3/(s*Pa)", 1e-13), ("-1e-3 m", "m", -1e-3),
            ("3", "m^3/rad", 3.0), ("5 %", "1", 0.05), ("2 1/s", "Hz", 2.0), ("2Em", "m", 2e18),
            ("3 N * m / A", "N*m/A", 3.0), ("3 kg·m^2", "kg*m^2", 3.0), ("+4 m ^ ( -2 )", "m^-2", 4.0),
        ];
        for (text, expected, value) in exact {
            assert_eq!(parse_quantity(text, expected), Ok(value), "{text}");
        }
        #[rustfmt::skip]
        let close = [
            ("1.2 ml/rev", "m^3/rad", 1.2e-6 / (2.0 * PI)), ("12000 rpm", "rad/s", 1256.6370614359173),
            ("1 l/min", "m^3/s", 1e-3 / 60.0), ("90 deg", "rad", PI / 2.0),
        ];
        for (text, expected, value) in close {
            assert_close(parse_quantity(text, expected).unwrap(), value, text);
        }
        assert_eq!(parse_quantity_any("3"), Ok((3.0, Dimension::NONE)));
        assert_eq!(parse_quantity_any("3 m/ms"), Ok((3000.0, dim("m/s"))));
    }

    #[test]
    fn dimension_algebra() {
        assert_eq!(dim("V").mul(dim("A")), dim("W"));
        assert_eq!(dim("V").div(dim("A")), dim("Ohm"));
        assert_eq!(dim("H").div(dim("Ohm")), dim("s"));
        assert_eq!(dim("F").mul(dim("Ohm")), dim("s"));
        assert_eq!(dim("Pa").mul(dim("m").powi(3)), dim("J"));
        assert_eq!(dim("N").div(dim("m").powi(2)), dim("Pa"));
        assert_eq!(dim("W").mul(dim("s")), dim("J"));
        #[rustfmt::skip]
        let same = [
            ("V*A", "W"), ("F*Ohm", "s"), ("Pa*m^3", "J"), ("N*m/A", "J/A"), ("m/s/s", "m/s^2"),
            ("m/s*s", "m"), ("m^3/s*Pa", "m^3*Pa/s"), ("s^-1", "Hz"), ("1/s", "Hz"),
            ("m^(-2)", "1/m^2"), ("rpm", "rad/s"), ("rad/rad", "1"),
        ];
        for (a, b) in same {
            assert_eq!(dim(a), dim(b), "{a} vs {b}");
        }
        assert_ne!(dim("Hz"), dim("rad/s"));
        assert_ne!(dim("ml/rev"), dim("m^3"));
        let inverse_square_second = Dimension::from_exponents([0, 0, -2, 0, 0, 0, 0, 0]);
        assert_eq!(dim("s").powi(-2), inverse_square_second);
        assert_eq!(dim("V").exponents(), [1, 2, -3, -1, 0, 0, 0, 0]);
        assert!(dim("rad/rad").is_dimensionless() && dim("1").is_dimensionless());
        assert!(!dim("rad").is_dimensionless());
        assert_eq!(Dimension::default(), Dimension::NONE);
        assert_eq!(dim("m").checked_powi(128), None);
        assert_eq!(dim("m").checked_powi(127).map(|d| d.m), Some(127));
        assert_eq!(dim("m^100").checked_mul(dim("m^100")), None);
    }

    #[test]
    fn dimension_display() {
        #[rustfmt::skip]
        let cases = [
            ("1", "1"), ("%", "1"), ("V", "kg*m^2/(s^3*A)"), ("rad/s", "rad/s"), ("Hz", "1/s"),
            ("m^3/rad", "m^3/rad"), ("m^3/(s*Pa)", "m^4*s/kg"), ("N*m*s/rad", "kg*m^2/(s*rad)"),
            ("1/(m^2*K)", "1/(m^2*K)"), ("mol/l", "mol/m^3"), ("cd*mol", "mol*cd"),
        ];
        for (unit, shown) in cases {
            assert_eq!(dim(unit).to_string(), shown, "{unit}");
        }
    }

    #[test]
    fn dimension_names() {
        #[rustfmt::skip]
        let cases = [
            ("Pa", "pressure"), ("mm", "length"), ("ml", "volume"), ("l/min", "volume flow"),
            ("N", "force"), ("N*m", "torque or energy"), ("J", "torque or energy"),
            ("V", "voltage"), ("A", "current"), ("Ohm", "resistance"), ("H", "inductance"),
            ("F", "capacitance"), ("g", "mass"), ("min", "time"), ("rpm", "angular velocity"),
            ("deg", "angle"), ("km/h", "velocity"), ("Hz", "frequency"), ("W", "power"),
            ("cm^3/rev", "volume per angle (displacement)"), ("m^3/(s*Pa)", "hydraulic conductance"),
            ("N*m*s/rad", "rotational damping"), ("N*s/m", "translational damping or mass flow"),
            ("N/m", "stiffness"), ("kg*m^2", "moment of inertia"), ("V/m", "electric field"),
            ("N*m/A", "torque per current or magnetic flux"),
            ("V*s/rad", "voltage per angular velocity (back-EMF constant)"),
            ("1", "dimensionless number"),
        ];
        for (unit, name) in cases {
            assert_eq!(dim(unit).name(), Some(name), "{unit}");
        }
        assert_eq!(dim("m*A").name(), None);
        let dims: Vec<Dimension> = NAMES.iter().map(|(unit, _)| dim(unit)).collect();
        for (i, a) in dims.iter().enumerate() {
            assert!(!dims[i + 1..].contains(a), "{a} is named twice");
        }
    }

    #[test]
    fn syntax_errors_report_the_offset() {
        let power = "expected an integer power after `^`";
        #[rustfmt::skip]
        let cases = [
            ("m^", 2, power), ("m^x", 2, power), ("(m/s", 0, "unclosed `(`"),
            ("m/s)", 3, "unmatched `)`"), ("(m s)", 3, "expected `)`, found `s`"),
            ("N m", 2, "missing operator: join units with `*` or `/` (e.g. `N*m`)"),
            ("m/", 2, "expected a unit"), ("", 0, "expected a unit"),
            ("m*#", 2, "expected a unit, found `#`"), ("m & s", 2, "unexpected `&`"),
            ("m^2.5", 3, "powers must be integers"), ("m^(2", 4, "expected `)` after the power"),
            ("2/s", 0, "a number inside a unit must be `1` (as in `1/s`)"),
            ("m^99999999999", 2, "exponent too large"), ("(m^100)^2", 7, "exponent too large"),
            ("m^100*m^100", 5, "exponent too large"), ("(Ym)^100", 0, "unit scale factor is out of range"),
            ("m/h^127", 0, "unit scale factor is out of range"),
            ("m2", 1, "digits directly after `m` are not allowed; write a power as `m^2`"),
            ("µm2", 3, "digits directly after `µm` are not allowed; write a power as `µm^2`"), // µ is 2 bytes
        ];
        for (text, at, message) in cases {
            assert_eq!(Unit::parse(text), Err(syntax(text, at, message)), "{text}");
        }
        let glued = "digits directly after `cm` are not allowed; write a power as `cm^3`";
        assert_eq!(parse_quantity_any("5 cm3"), Err(syntax("5 cm3", 4, glued)));
        let shown = parse_quantity_any("5 cm3").unwrap_err().to_string();
        assert_eq!(shown, format!("invalid unit in `5 cm3` at byte 4: {glued}"));
        assert_eq!(parse_quantity("5 m", "m^"), Err(syntax("m^", 2, power)));
    }

    #[test]
    fn unknown_units_suggest_a_fix() {
        #[rustfmt::skip]
        let cases = [
            ("Nm", Some("N*m")), ("kNm", Some("kN*m")), ("Ns", Some("N*s")), ("ohm", Some("Ohm")),
            ("kohm", Some("kOhm")), ("KOhm", Some("kOhm")), ("mOHM", Some("mOhm")),
            ("MPA", Some("MPa")), ("sec", Some("s")), ("msec", Some("ms")), ("RPM", Some("rpm")),
            ("Kg", Some("kg")), ("rads", Some("rad")), ("°", Some("deg")), ("hr", Some("h")),
            ("cc", Some("cm^3")), ("krpm", None), ("khr", None), ("psi", None), ("xyz", None),
        ];
        for (sym, suggestion) in cases {
            assert_eq!(Unit::parse(sym), Err(unknown(sym, sym, suggestion)), "{sym}");
        }
        let e = Unit::parse("rad/sec").unwrap_err();
        assert_eq!(e, unknown("rad/sec", "sec", Some("s")));
        assert_eq!(e.to_string(), "unknown unit `sec` in `rad/sec`; did you mean `s`?");
        assert_eq!(parse_quantity("3 Nm", "N*m"), Err(unknown("3 Nm", "Nm", Some("N*m"))));
        assert_eq!(unknown("1 psi", "psi", None).to_string(), "unknown unit `psi` in `1 psi`");
    }

    #[test]
    fn wrong_dimension_names_both_sides() {
        #[rustfmt::skip]
        let cases = [
            ("5 mm", "Pa", "`5 mm` is a length [m], but this parameter expects a pressure [Pa]"),
            ("1.2 ml/rev", "m^3", "`1.2 ml/rev` is a volume per angle (displacement) [m^3/rad], \
                                   but this parameter expects a volume [m^3]"),
            ("50 Hz", "rad/s", "`50 Hz` is a frequency [1/s], \
                                but this parameter expects an angular velocity [rad/s]"),
            ("2 m*A", "kg*A", "`2 m*A` has dimension [m*A], \
                               but this parameter expects a quantity in [kg*A]"),
            ("5 %", " m ", "`5 %` is a dimensionless number [1], \
                            but this parameter expects a length [m]"),
        ];
        for (text, expected, message) in cases {
            let err = parse_quantity(text, expected).unwrap_err();
            let found = parse_quantity_any(text).unwrap().1;
            let (expected_unit, expected) = (expected.trim().to_string(), dim(expected));
            let text = text.to_string();
            let want = UnitError::WrongDimension { text, found, expected, expected_unit };
            assert_eq!(err, want);
            assert_eq!(err.to_string(), message);
        }
    }

    #[test]
    fn not_a_number() {
        let bad = ["", "  ", "abc", "mm", "-", ".", "e5 m", "nan", "inf", "1e999", "1e300 Ym^3"];
        for text in bad {
            let want = UnitError::NotANumber { text: text.into() };
            assert_eq!(parse_quantity_any(text), Err(want), "{text}");
        }
        assert_eq!(
            parse_quantity("abc", "m").unwrap_err().to_string(),
            "`abc` is not a number (expected a finite number, optionally followed by a unit, \
             e.g. `2.5 MPa`)"
        );
    }
}
