//! Dimensions: exponents of the base dimensions, their names and their preferred symbols.

use super::Unit;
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
pub(super) const NAMES: &[(&str, &str)] = &[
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
