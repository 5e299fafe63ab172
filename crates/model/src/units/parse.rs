//! The unit grammar of [`super`]: symbols, prefixes and the parser.

use super::{Dimension, UnitError};
use std::f64::consts::{PI, TAU};

/// A unit while parsing: coef * 10^exp10, kept apart so decimal prefixes stay exact.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scaled {
    pub(super) coef: f64,
    pub(super) exp10: i32,
    pub(super) dim: Dimension,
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
pub(super) fn pow10(e: i32) -> f64 {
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
pub(super) const PREFIXED: &[Symbol] = &[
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
pub(super) const UNPREFIXED: &[Symbol] = &[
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
pub(super) fn quantity(text: &str) -> Result<(f64, Option<Dimension>), UnitError> {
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

pub(super) struct Parser<'a> {
    pub(super) text: &'a str,
    pub(super) pos: usize,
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
    pub(super) fn unit_to_end(&mut self) -> Result<Scaled, UnitError> {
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
