//! One residual, three meanings: the [`Scalar`] trait lets a component write its equations once and
//! get values (`f64`), exact directional derivatives ([`Dual`]) and structural sparsity ([`Pattern`])
//! from the same code.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A number that residual code can compute with. Mixed arithmetic with `f64` constants is written
/// with the constant on the right: `x * 2.0`, not `2.0 * x`.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// A constant (derivative zero, depends on nothing).
    fn cst(v: f64) -> Self;
    /// The value, without derivative information.
    fn value(self) -> f64;
    /// `self^e` for a real exponent (`self > 0` where `e` is not an integer).
    fn powf(self, e: f64) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// `1 / self`.
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
}

impl Scalar for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn powf(self, e: f64) -> Self {
        f64::powf(self, e)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
}

/// Forward-mode dual number `v + d·ε`, ε² = 0: one directional derivative, exact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual {
    /// Value.
    pub v: f64,
    /// Derivative along the seeded direction.
    pub d: f64,
}

impl Dual {
    /// A value with derivative `d`.
    pub fn new(v: f64, d: f64) -> Self {
        Dual { v, d }
    }
    #[inline]
    fn chain(self, f: f64, df: f64) -> Self {
        Dual { v: f, d: df * self.d }
    }
}

macro_rules! dual_ops {
    () => {
        impl Add for Dual {
            type Output = Dual;
            #[inline]
            fn add(self, o: Dual) -> Dual {
                Dual { v: self.v + o.v, d: self.d + o.d }
            }
        }
        impl Sub for Dual {
            type Output = Dual;
            #[inline]
            fn sub(self, o: Dual) -> Dual {
                Dual { v: self.v - o.v, d: self.d - o.d }
            }
        }
        impl Mul for Dual {
            type Output = Dual;
            #[inline]
            fn mul(self, o: Dual) -> Dual {
                Dual { v: self.v * o.v, d: self.d * o.v + self.v * o.d }
            }
        }
        impl Div for Dual {
            type Output = Dual;
            #[inline]
            fn div(self, o: Dual) -> Dual {
                let v = self.v / o.v;
                Dual { v, d: (self.d - v * o.d) / o.v }
            }
        }
        impl Neg for Dual {
            type Output = Dual;
            #[inline]
            fn neg(self) -> Dual {
                Dual { v: -self.v, d: -self.d }
            }
        }
        impl Add<f64> for Dual {
            type Output = Dual;
            #[inline]
            fn add(self, o: f64) -> Dual {
                Dual { v: self.v + o, d: self.d }
            }
        }
        impl Sub<f64> for Dual {
            type Output = Dual;
            #[inline]
            fn sub(self, o: f64) -> Dual {
                Dual { v: self.v - o, d: self.d }
            }
        }
        impl Mul<f64> for Dual {
            type Output = Dual;
            #[inline]
            fn mul(self, o: f64) -> Dual {
                Dual { v: self.v * o, d: self.d * o }
            }
        }
        impl Div<f64> for Dual {
            type Output = Dual;
            #[inline]
            fn div(self, o: f64) -> Dual {
                Dual { v: self.v / o, d: self.d / o }
            }
        }
    };
}
dual_ops!();

impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Dual) {
        *self = *self + o;
    }
}
impl SubAssign for Dual {
    #[inline]
    fn sub_assign(&mut self, o: Dual) {
        *self = *self - o;
    }
}
impl MulAssign for Dual {
    #[inline]
    fn mul_assign(&mut self, o: Dual) {
        *self = *self * o;
    }
}

/// The value and the elementary functions of a forward-mode dual type with a value `v` and a
/// `chain(f, df)` that applies the chain rule to its derivative part.
macro_rules! dual_functions {
    () => {
        #[inline]
        fn value(self) -> f64 {
            self.v
        }
        #[inline]
        fn powf(self, e: f64) -> Self {
            let f = self.v.powf(e);
            let df = if e == 0.0 { 0.0 } else { e * self.v.powf(e - 1.0) };
            self.chain(f, df)
        }
        #[inline]
        fn exp(self) -> Self {
            let f = self.v.exp();
            self.chain(f, f)
        }
        #[inline]
        fn ln(self) -> Self {
            self.chain(self.v.ln(), 1.0 / self.v)
        }
        #[inline]
        fn sqrt(self) -> Self {
            let f = self.v.sqrt();
            self.chain(f, 0.5 / f)
        }
        #[inline]
        fn sin(self) -> Self {
            self.chain(self.v.sin(), self.v.cos())
        }
        #[inline]
        fn cos(self) -> Self {
            self.chain(self.v.cos(), -self.v.sin())
        }
        #[inline]
        fn tanh(self) -> Self {
            let f = self.v.tanh();
            self.chain(f, 1.0 - f * f)
        }
    };
}

impl Scalar for Dual {
    #[inline]
    fn cst(v: f64) -> Self {
        Dual { v, d: 0.0 }
    }
    dual_functions!();
}

/// Forward-mode dual number with [`DualV::LANES`] directional derivatives at once: one
/// evaluation gives as many Jacobian columns (or colours of columns) as it has lanes, sharing the
/// value computation between them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualV {
    /// Value.
    pub v: f64,
    /// Derivatives along the seeded directions.
    pub d: [f64; DualV::LANES],
}

impl DualV {
    /// Number of derivative lanes.
    pub const LANES: usize = 8;
    #[inline]
    fn chain(self, f: f64, df: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= df;
        }
        DualV { v: f, d }
    }
    #[inline]
    fn zip(a: [f64; Self::LANES], b: [f64; Self::LANES], f: impl Fn(f64, f64) -> f64) -> [f64; Self::LANES] {
        let mut d = [0.0; Self::LANES];
        for k in 0..Self::LANES {
            d[k] = f(a[k], b[k]);
        }
        d
    }
}

impl Add for DualV {
    type Output = DualV;
    #[inline]
    fn add(self, o: DualV) -> DualV {
        DualV { v: self.v + o.v, d: DualV::zip(self.d, o.d, |a, b| a + b) }
    }
}
impl Sub for DualV {
    type Output = DualV;
    #[inline]
    fn sub(self, o: DualV) -> DualV {
        DualV { v: self.v - o.v, d: DualV::zip(self.d, o.d, |a, b| a - b) }
    }
}
impl Mul for DualV {
    type Output = DualV;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, o: DualV) -> DualV {
        let (a, b) = (self.v, o.v);
        DualV { v: a * b, d: DualV::zip(self.d, o.d, |x, y| x * b + a * y) }
    }
}
impl Div for DualV {
    type Output = DualV;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule
    fn div(self, o: DualV) -> DualV {
        let v = self.v / o.v;
        let b = o.v;
        DualV { v, d: DualV::zip(self.d, o.d, |x, y| (x - v * y) / b) }
    }
}
impl Neg for DualV {
    type Output = DualV;
    #[inline]
    fn neg(self) -> DualV {
        self.chain(-self.v, -1.0)
    }
}
impl Add<f64> for DualV {
    type Output = DualV;
    #[inline]
    fn add(self, o: f64) -> DualV {
        DualV { v: self.v + o, d: self.d }
    }
}
impl Sub<f64> for DualV {
    type Output = DualV;
    #[inline]
    fn sub(self, o: f64) -> DualV {
        DualV { v: self.v - o, d: self.d }
    }
}
impl Mul<f64> for DualV {
    type Output = DualV;
    #[inline]
    fn mul(self, o: f64) -> DualV {
        self.chain(self.v * o, o)
    }
}
impl Div<f64> for DualV {
    type Output = DualV;
    #[inline]
    fn div(self, o: f64) -> DualV {
        let mut d = self.d;
        for x in &mut d {
            *x /= o;
        }
        DualV { v: self.v / o, d }
    }
}
impl AddAssign for DualV {
    #[inline]
    fn add_assign(&mut self, o: DualV) {
        *self = *self + o;
    }
}
impl SubAssign for DualV {
    #[inline]
    fn sub_assign(&mut self, o: DualV) {
        *self = *self - o;
    }
}
impl MulAssign for DualV {
    #[inline]
    fn mul_assign(&mut self, o: DualV) {
        *self = *self * o;
    }
}

impl Scalar for DualV {
    #[inline]
    fn cst(v: f64) -> Self {
        DualV { v, d: [0.0; DualV::LANES] }
    }
    dual_functions!();
}

/// Structural dependence: which local slots a value depends on through `y` and through `ẏ`.
/// Carries the value too, so that code may branch on values like the `f64` path does.
/// Local slot `k` is bit `k`; at most [`Pattern::MAX_SLOTS`] slots per component.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Pattern {
    /// Value (as `f64` bits, to keep `Eq`).
    bits: u64,
    /// Slots whose value enters.
    pub y: u64,
    /// Slots whose time derivative enters.
    pub yd: u64,
}

impl Pattern {
    /// Most local slots a component may have.
    pub const MAX_SLOTS: usize = 64;
    /// Depends on slot `k` through its value.
    pub fn var(v: f64, k: usize) -> Self {
        Pattern { bits: v.to_bits(), y: 1 << k, yd: 0 }
    }
    /// Depends on slot `k` through its derivative.
    pub fn der(v: f64, k: usize) -> Self {
        Pattern { bits: v.to_bits(), y: 0, yd: 1 << k }
    }
    fn v(self) -> f64 {
        f64::from_bits(self.bits)
    }
    fn with(v: f64, y: u64, yd: u64) -> Self {
        Pattern { bits: v.to_bits(), y, yd }
    }
}

macro_rules! pattern_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Pattern {
            type Output = Pattern;
            #[inline]
            fn $f(self, o: Pattern) -> Pattern {
                Pattern::with(self.v() $op o.v(), self.y | o.y, self.yd | o.yd)
            }
        }
        impl $tr<f64> for Pattern {
            type Output = Pattern;
            #[inline]
            fn $f(self, o: f64) -> Pattern {
                Pattern::with(self.v() $op o, self.y, self.yd)
            }
        }
    };
}
pattern_binop!(Add, add, +);
pattern_binop!(Sub, sub, -);
pattern_binop!(Div, div, /);

// Multiplication by an exact zero constant removes the dependence in value but not in structure:
// the pattern must hold for every value, so `Mul` always unions.
pattern_binop!(Mul, mul, *);

impl Neg for Pattern {
    type Output = Pattern;
    fn neg(self) -> Pattern {
        Pattern::with(-self.v(), self.y, self.yd)
    }
}
impl AddAssign for Pattern {
    fn add_assign(&mut self, o: Pattern) {
        *self = *self + o;
    }
}
impl SubAssign for Pattern {
    fn sub_assign(&mut self, o: Pattern) {
        *self = *self - o;
    }
}
impl MulAssign for Pattern {
    fn mul_assign(&mut self, o: Pattern) {
        *self = *self * o;
    }
}

impl Scalar for Pattern {
    fn cst(v: f64) -> Self {
        Pattern::with(v, 0, 0)
    }
    fn value(self) -> f64 {
        self.v()
    }
    fn powf(self, e: f64) -> Self {
        Pattern::with(self.v().powf(e), self.y, self.yd)
    }
    fn exp(self) -> Self {
        Pattern::with(self.v().exp(), self.y, self.yd)
    }
    fn ln(self) -> Self {
        Pattern::with(self.v().ln(), self.y, self.yd)
    }
    fn sqrt(self) -> Self {
        Pattern::with(self.v().sqrt(), self.y, self.yd)
    }
    fn sin(self) -> Self {
        Pattern::with(self.v().sin(), self.y, self.yd)
    }
    fn cos(self) -> Self {
        Pattern::with(self.v().cos(), self.y, self.yd)
    }
    fn tanh(self) -> Self {
        Pattern::with(self.v().tanh(), self.y, self.yd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<S: Scalar>(x: S) -> S {
        (x * x * 3.0 + x.sin() * x.exp() - x.sqrt() / (x + 1.0)).powf(1.5) + x.ln() * x.tanh()
            - x.cos().recip()
    }

    #[test]
    fn dual_derivative_matches_central_difference() {
        for &x in &[0.3, 0.9, 1.7, 2.4] {
            let d = f(Dual::new(x, 1.0)).d;
            let h = 1e-6;
            let fd = (f(x + h) - f(x - h)) / (2.0 * h);
            assert!((d - fd).abs() <= 1e-7 * fd.abs().max(1.0), "x={x}: {d} vs {fd}");
            assert_eq!(f(Dual::new(x, 1.0)).v, f(x));
        }
    }

    /// Each lane of a multi-lane dual carries the derivative along its own seed: lane k of
    /// g(x, y) with seeds (k, −k/2) against central differences of g along that direction.
    #[test]
    fn dualv_lanes_match_central_differences() {
        fn g<S: Scalar>(x: S, y: S) -> S {
            (x * y + x / y - y.powf(1.5)).exp() * 0.1 + (x - y).sin() * x.sqrt() - -y / (x + 2.0)
        }
        let (x0, y0) = (0.7, 1.3);
        let mut x = DualV::cst(x0);
        let mut y = DualV::cst(y0);
        for k in 0..DualV::LANES {
            x.d[k] = k as f64;
            y.d[k] = -(k as f64) / 2.0;
        }
        let r = g(x, y);
        assert_eq!(r.v, g(x0, y0));
        for k in 0..DualV::LANES {
            let (dx, dy) = (k as f64, -(k as f64) / 2.0);
            let h = 1e-6;
            let fd = (g(x0 + h * dx, y0 + h * dy) - g(x0 - h * dx, y0 - h * dy)) / (2.0 * h);
            assert!((r.d[k] - fd).abs() <= 1e-7 * fd.abs().max(1.0), "lane {k}: {} vs {fd}", r.d[k]);
            // The single-direction dual agrees to rounding.
            let one = g(Dual::new(x0, dx), Dual::new(y0, dy)).d;
            assert!((r.d[k] - one).abs() <= 1e-14 * one.abs().max(1.0), "lane {k}: {} vs {one}", r.d[k]);
        }
    }

    #[test]
    fn pattern_unions_dependencies() {
        let a = Pattern::var(2.0, 0);
        let b = Pattern::der(3.0, 5);
        let c = Pattern::var(1.0, 9);
        let r = a * b + c.exp() - 4.0;
        assert_eq!(r.y, (1 << 0) | (1 << 9));
        assert_eq!(r.yd, 1 << 5);
        assert_eq!(r.value(), 2.0 * 3.0 + 1f64.exp() - 4.0);
    }
}
