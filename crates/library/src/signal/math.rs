//! Static blocks: gain, sum, product, division, power and saturation.

use super::band::{band_modes, Band, ABOVE, BELOW};
use kirchhoff_model::units::Dimension;
use kirchhoff_model::{
    Check, Component, ComponentType, Direction, Eval, Limit, Model, ParamSpec, Params, Port, Scalar, Start,
    UnitRule,
};

// The single-input blocks (gain, saturation, power): input `u`, output `y`. Sum and product:
// inputs `u1 … un` from `U` on, then the output. Division: `u1`, `u2`, `y`.
kirchhoff_model::slots! {
    signal U, Y;
}
kirchhoff_model::slots! {
    signal NUMERATOR, DENOMINATOR, QUOTIENT;
}

kirchhoff_model::parameters! {
    /// Gain block.
    law: "y = k·u";
    pub struct Gain {
        k: "any", Check::Finite, "gain (SI)";
    }
}

impl Component for Gain {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "k·u")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["gain"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - e.signal(U) * self.k;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::scaled(Y.port(), U.port(), p.factor_dim("k", 0)).into_iter().collect()
    }
}

/// Gain.
pub static GAIN: ComponentType = ComponentType {
    name: "Gain",
    domain: "signal",
    summary: "multiplies its input by a constant",
    doc: Gain::LAW,
    params: Gain::PARAMS,
    build: |p| Ok(Box::new(Gain::from_params(p)) as Box<dyn Model>),
};

/// Input port names of [`Sum`].
const INPUTS: [&str; 8] = ["u1", "u2", "u3", "u4", "u5", "u6", "u7", "u8"];

kirchhoff_model::with_law! {
    /// Weighted sum of the inputs `u1 … un`.
    law: "y = Σ signs[k]·u(k+1)";
    pub struct Sum {
        signs: Vec<f64>,
    }
}

impl Component for Sum {
    fn ports(&self) -> Vec<Port> {
        let mut p: Vec<Port> =
            self.signs.iter().enumerate().map(|(k, _)| Port::input(INPUTS[k], "summand")).collect();
        p.push(Port::output("y", "weighted sum"));
        p
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["sum"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        // The output follows the n inputs.
        let n = self.signs.len();
        let mut s = e.signal(U.offset(n));
        for (k, &g) in self.signs.iter().enumerate() {
            s -= e.signal(U.offset(k)) * g;
        }
        r[0] = s;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        let n = self.signs.len();
        let y = U.offset(n).port();
        (0..n).filter_map(|k| UnitRule::scaled(y, U.offset(k).port(), p.factor_dim("signs", k))).collect()
    }
}

/// Sum.
pub static SUM: ComponentType = ComponentType {
    name: "Sum",
    domain: "signal",
    summary: "weighted sum of up to 8 inputs u1, u2, … (a feedback comparator with signs [1, -1])",
    doc: Sum::LAW,
    params: &[ParamSpec::list(
        "signs",
        "any",
        Some(&[1.0, -1.0]),
        Check::Finite,
        "weight of each input, usually +1 or −1; any gain with a unit (\"1e-13 m^3/(s*Pa)\") is allowed",
    )],
    build: |p| {
        let signs = p.list("signs").to_vec();
        if signs.is_empty() || signs.len() > INPUTS.len() {
            return Err(format!("`signs` needs 1 to {} entries, got {}", INPUTS.len(), signs.len()));
        }
        Ok(Box::new(Sum { signs }) as Box<dyn Model>)
    },
};

kirchhoff_model::with_law! {
    /// Saturation, both kinks located as events. Mode 0 linear, 1 at `max`, 2 at `min`.
    law: "y = min(max(u, min), max)";
    pub struct Saturation {
        band: Band,
    }
}

impl Component for Saturation {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "limited input")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["saturation"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = match e.mode(0) {
            ABOVE => e.signal(Y) - self.band.hi,
            BELOW => e.signal(Y) - self.band.lo,
            _ => e.signal(Y) - e.signal(U),
        };
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        Band::unit_rules(p, U, Y)
    }
    band_modes!(
        U,
        surfaces: ["upper limit", "lower limit"],
        switches: ["saturate high", "leave high", "saturate low", "leave low"]
    );
}

/// Saturation.
pub static SATURATION: ComponentType = ComponentType {
    name: "Saturation",
    domain: "signal",
    summary: "limits a signal to [min, max]; the kinks are located as events",
    doc: Saturation::LAW,
    params: &[
        ParamSpec::required("max", "any", Check::Finite, "upper limit (SI)"),
        ParamSpec::required("min", "any", Check::Finite, "lower limit (SI)"),
    ],
    build: |p| Ok(Box::new(Saturation { band: Band::from_params(p)? }) as Box<dyn Model>),
};

kirchhoff_model::with_law! {
    /// Product of `n` inputs (2 by default, at most 8).
    law: "y = u1·u2·…·un";
    pub struct Product {
        n: usize,
    }
}

impl Component for Product {
    fn ports(&self) -> Vec<Port> {
        let mut p: Vec<Port> = INPUTS[..self.n].iter().map(|&name| Port::input(name, "factor")).collect();
        p.push(Port::output("y", "product of the inputs"));
        p
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["product"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        // The output follows the n inputs.
        let mut y = e.signal(U);
        for k in 1..self.n {
            y *= e.signal(U.offset(k));
        }
        r[0] = e.signal(U.offset(self.n)) - y;
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        let mut terms: Vec<(usize, i8)> = (0..self.n).map(|k| (U.offset(k).port(), -1)).collect();
        terms.push((U.offset(self.n).port(), 1));
        vec![UnitRule { terms, dim: Dimension::NONE }]
    }
}

/// Product.
pub static PRODUCT: ComponentType = ComponentType {
    name: "Product",
    domain: "signal",
    summary: "product of 2 to 8 inputs u1, u2, …",
    doc: Product::LAW,
    params: &[ParamSpec::with_default("n", "1", 2.0, Check::Range(2.0, 8.0), "number of inputs")],
    build: |p| {
        let n = p.get("n");
        if n.fract() != 0.0 {
            return Err(format!("`n` must be a whole number of inputs, got {n}"));
        }
        Ok(Box::new(Product { n: n as usize }) as Box<dyn Model>)
    },
};

kirchhoff_model::with_law! {
    /// Division, in the quotient form `y − u1/u2 = 0`.
    ///
    /// The quotient form is explicit in `y`, so the compiler computes `y` in causal order instead of
    /// leaving it (and what depends on it) to IDA's Newton iteration: a block diagram then compiles to
    /// the same states as the physical model it describes. Before the consistent initialisation the
    /// block guesses 1 for its denominator if nothing else initialises it (a guess only: a state's
    /// initial value always wins), which keeps the quotient finite there.
    ///
    /// Near zero: no regularisation, because a regularised quotient would be a different model. The
    /// denominator is a zero-crossing surface; when it reaches zero the block's residual becomes not
    /// finite and the run stops there with an error naming this block's equation, the results up to
    /// that time kept. A quotient that grows without bound before that (`u1` not going to zero with
    /// `u2`) makes IDA shrink its steps until it gives up, naming the largest local error. A model
    /// whose denominator may reach zero needs its own limit in front of the division (a
    /// [`Saturation`] or a `Max` with a floor).
    law: "y = u1/u2; the run stops with an error where u2 reaches 0 (no regularisation)";
    pub struct Division;
}

/// Dividing with a positive denominator.
const DIVIDING: i32 = 0;
const ZERO_DENOMINATOR: i32 = 1;
/// Dividing with a negative denominator (the mode records the side, so that a surface offered
/// with the side it is on switches only when it has reached zero).
const DIVIDING_NEGATIVE: i32 = 2;

impl Component for Division {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::input("u1", "numerator"),
            Port::input("u2", "denominator (must stay away from zero)"),
            Port::output("y", "u1/u2"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["quotient y = u1/u2 (the run stops where u2 reaches 0)"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::guess(DENOMINATOR, 1.0)]
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        // dim(y) = dim(u1)/dim(u2)
        vec![UnitRule {
            terms: vec![(QUOTIENT.port(), 1), (NUMERATOR.port(), -1), (DENOMINATOR.port(), 1)],
            dim: Dimension::NONE,
        }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = if e.mode(0) == ZERO_DENOMINATOR {
            S::cst(f64::NAN)
        } else {
            e.signal(QUOTIENT) - e.signal(NUMERATOR) / e.signal(DENOMINATOR)
        };
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_values(&self, _m: usize) -> Vec<i32> {
        // The stopped mode has no equation structure to add to the pattern.
        vec![DIVIDING, DIVIDING_NEGATIVE]
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = if e.signal(DENOMINATOR) < 0.0 { DIVIDING_NEGATIVE } else { DIVIDING };
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["denominator"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = e.signal(DENOMINATOR);
    }
    fn on_surface(
        &self,
        _s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        let reached = matches!(
            (dir, modes[0]),
            (Direction::Falling, DIVIDING) | (Direction::Rising, DIVIDING_NEGATIVE)
        );
        reached.then(|| {
            modes[0] = ZERO_DENOMINATOR;
            "denominator reached zero"
        })
    }
}

/// Division.
pub static DIVISION: ComponentType = ComponentType {
    name: "Division",
    domain: "signal",
    summary:
        "quotient of two inputs; a denominator reaching zero stops the run with an error naming the block",
    doc: Division::LAW,
    params: &[],
    build: |_| Ok(Box::new(Division) as Box<dyn Model>),
};

kirchhoff_model::parameters! {
    /// Power block. For a non-integer exponent the input must stay positive: a negative input makes
    /// the residual not finite and the run stops with an error naming this block. Like [`Division`],
    /// the block guesses 1 for its input before the consistent initialisation (0 would be singular for
    /// a negative or fractional exponent).
    law: "y = u^exponent";
    pub struct Power {
        exponent: "1", Check::Finite, "exponent";
    }
}

impl Component for Power {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "base (> 0 for a non-integer exponent)"), Port::output("y", "u^exponent")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["power y = u^exponent"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::guess(U, 1.0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - e.signal(U).powf(self.exponent);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        if self.exponent.fract() == 0.0 {
            Vec::new()
        } else {
            vec!["base (must stay ≥ 0 for a non-integer exponent)"]
        }
    }
    fn limit(&self, _s: usize) -> Option<Limit> {
        Some(Limit::Hard)
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        if self.exponent.fract() != 0.0 {
            g[0] = e.signal(U);
        }
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        // exponent = a/b (b ≤ 16): dim(y)^b = dim(u)^a. A whole exponent gives dim(y) = dim(u)^n;
        // √ of a pressure difference leaves y unknown (Pa^½ is no unit) but does not conflict.
        // An exponent that is no such fraction, or too large, says nothing.
        let fraction = (1..=16i64).find_map(|b| {
            let a = self.exponent * b as f64;
            ((a - a.round()).abs() <= 1e-12 * a.abs().max(1.0)).then_some((a.round() as i64, b))
        });
        match fraction.and_then(|(a, b)| Some((i8::try_from(-a).ok()?, i8::try_from(b).ok()?))) {
            Some((minus_a, b)) => {
                vec![UnitRule { terms: vec![(Y.port(), b), (U.port(), minus_a)], dim: Dimension::NONE }]
            }
            None => Vec::new(),
        }
    }
}

/// Power.
pub static POWER: ComponentType = ComponentType {
    name: "Power",
    domain: "signal",
    summary: "raises its input to a constant exponent (input > 0 unless the exponent is whole)",
    doc: Power::LAW,
    params: Power::PARAMS,
    build: |p| Ok(Box::new(Power::from_params(p)) as Box<dyn Model>),
};
