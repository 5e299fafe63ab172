//! Blocks with memory: the integrator and the transfer function. Their states are differential
//! unknowns of the same DAE as the physical components, integrated by IDA like any other.

use kirchhoff_model::{
    Check, Component, ComponentType, Eval, Model, ParamSpec, Params, Port, Scalar, Start, UnitRule, Var,
};

kirchhoff_model::parameters! {
    /// Integrator. The output slot itself is the state (its derivative is [`Eval::dsignal`]), so an
    /// integrator adds one differential unknown and one equation.
    law: "dy/dt = k·u; y(0) = y0";
    pub struct Integrator {
        k: "any", Check::Finite, "gain (SI)", default 1.0;
        y0: "any", Check::Finite, "initial output (SI)", default 0.0;
    }
}

// Input and output; a transfer function's states `x1 … xn` follow from `X1` on.
kirchhoff_model::slots! {
    signal U, Y;
    var X1;
}

impl Component for Integrator {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "integrand"), Port::output("y", "integral: dy/dt = k·u")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["integration dy/dt = k·u"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(Y, self.y0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.dsignal(Y) - e.signal(U) * self.k;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        // dim(y) = dim(k)·dim(u)·s; y0 has y's unit.
        let per_time = p.factor_dim("k", 0).and_then(|k| k.checked_mul(UnitRule::dim_of("s")));
        let mut r: Vec<UnitRule> = UnitRule::scaled(Y.port(), U.port(), per_time).into_iter().collect();
        r.extend(p.dim("y0", 0).map(|d| UnitRule::is(Y.port(), d)));
        r
    }
}

/// Integrator.
pub static INTEGRATOR: ComponentType = ComponentType {
    name: "Integrator",
    domain: "signal",
    summary: "integrates its input: dy/dt = k·u, y(0) = y0",
    doc: Integrator::LAW,
    params: Integrator::PARAMS,
    build: |p| Ok(Box::new(Integrator::from_params(p)) as Box<dyn Model>),
};

/// Highest order of a [`TransferFunction`]: its states are own variables, and a component has at
/// most 64 local slots (two for the ports).
pub const MAX_ORDER: usize = 60;

const STATE_NAMES: [&str; MAX_ORDER] = [
    "x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12", "x13", "x14", "x15", "x16",
    "x17", "x18", "x19", "x20", "x21", "x22", "x23", "x24", "x25", "x26", "x27", "x28", "x29", "x30", "x31",
    "x32", "x33", "x34", "x35", "x36", "x37", "x38", "x39", "x40", "x41", "x42", "x43", "x44", "x45", "x46",
    "x47", "x48", "x49", "x50", "x51", "x52", "x53", "x54", "x55", "x56", "x57", "x58", "x59", "x60",
];

kirchhoff_model::with_law! {
    /// `Y(s)/U(s) = (b0·s^n + … + bn)/(a0·s^n + … + an)`, coefficients highest power first, proper
    /// (numerator degree ≤ denominator degree), zero initial state. Leading zero coefficients are
    /// ignored.
    ///
    /// Realised in controllable canonical form with the denominator made monic (`a_k ← a_k/a0`,
    /// `b_k ← b_k/a0`, numerator padded to `n + 1` coefficients): states `x1 … xn` with
    /// `x_k' = x_{k+1}` for `k < n`, `x_n' = u − a_n·x1 − … − a_1·x_n`, and output
    /// `y = (b_n − a_n·b0)·x1 + … + (b_1 − a_1·b0)·x_n + b0·u`. A zero-order function (`den` of one
    /// coefficient) is a static gain `y = (b0/a0)·u`.
    #[derive(Debug)]
    law: "Y(s)/U(s) = (num[0]·s^m + … + num[m])/(den[0]·s^n + … + den[n]), m ≤ n ≤ 60, zero initial state; controllable canonical form with states x1 … xn";
    pub struct TransferFunction {
        /// Monic denominator `a1 … an` (without the leading 1).
        a: Vec<f64>,
        /// Output weights of `x1 … xn`.
        c: Vec<f64>,
        /// Direct feedthrough.
        d: f64,
    }
}

impl TransferFunction {
    /// Builds the realisation; `Err` explains an improper or degenerate function.
    pub fn new(num: &[f64], den: &[f64]) -> Result<Self, String> {
        let lead = den.iter().position(|&v| v != 0.0).ok_or("`den` must have a non-zero coefficient")?;
        let den = &den[lead..];
        let num: Vec<f64> = num.iter().copied().skip_while(|&v| v == 0.0).collect();
        let n = den.len() - 1;
        if num.len() > den.len() {
            return Err(format!(
                "improper transfer function: numerator degree {} exceeds denominator degree {n}",
                num.len() - 1
            ));
        }
        if n > MAX_ORDER {
            return Err(format!("order {n} exceeds the largest supported order {MAX_ORDER}"));
        }
        let a0 = den[0];
        let a: Vec<f64> = den[1..].iter().map(|&v| v / a0).collect();
        let mut b = vec![0.0; n + 1 - num.len()];
        b.extend(num.iter().map(|&v| v / a0));
        let d = b[0];
        // Weight of x_{j+1} (j = 0 … n−1) is c_{n−j} = b_{n−j} − a_{n−j}·b0.
        let c: Vec<f64> = (0..n).map(|j| b[n - j] - a[n - j - 1] * d).collect();
        Ok(TransferFunction { a, c, d })
    }

    fn order(&self) -> usize {
        self.a.len()
    }
}

impl Component for TransferFunction {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "output")]
    }
    fn variables(&self) -> Vec<Var> {
        STATE_NAMES[..self.order()]
            .iter()
            .map(|&name| Var::new(name, "1", "controllable-canonical state (x1 is the lowest derivative)"))
            .collect()
    }
    fn equations(&self) -> Vec<&'static str> {
        let n = self.order();
        let mut eqs = vec!["state chain x_k' = x_(k+1)"; n.saturating_sub(1)];
        if n > 0 {
            eqs.push("last state x_n' = u − a_n·x1 − … − a_1·x_n");
        }
        eqs.push("output y = Σ c_k·x_k + d·u");
        eqs
    }
    fn starts(&self) -> Vec<Start> {
        (0..self.order()).map(|j| Start::fixed(X1.offset(j), 0.0)).collect()
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let n = self.order();
        let x = |j: usize| X1.offset(j);
        let u = e.signal(U);
        for (j, rj) in r.iter_mut().enumerate().take(n.saturating_sub(1)) {
            *rj = e.der(x(j)) - e.var(x(j + 1));
        }
        if n > 0 {
            let mut acc = u;
            for j in 0..n {
                acc -= e.var(x(j)) * self.a[n - j - 1];
            }
            r[n - 1] = e.der(x(n - 1)) - acc;
        }
        let mut y = u * self.d;
        for j in 0..n {
            y += e.var(x(j)) * self.c[j];
        }
        r[n] = e.signal(Y) - y;
    }
}

/// Transfer function.
pub static TRANSFER_FUNCTION: ComponentType = ComponentType {
    name: "TransferFunction",
    domain: "signal",
    summary: "linear transfer function num(s)/den(s), coefficients highest power first",
    doc: TransferFunction::LAW,
    params: &[
        ParamSpec::list("num", "1", None, Check::Finite, "numerator coefficients, highest power of s first"),
        ParamSpec::list(
            "den",
            "1",
            None,
            Check::Finite,
            "denominator coefficients, highest power of s first",
        ),
    ],
    build: |p| TransferFunction::new(p.list("num"), p.list("den")).map(|tf| Box::new(tf) as Box<dyn Model>),
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_lag_realisation() {
        // 1/(0.5 s + 1): x' = u − 2·x, y = 2·x.
        let tf = TransferFunction::new(&[1.0], &[0.5, 1.0]).unwrap();
        assert_eq!(tf.a, vec![2.0]);
        assert_eq!(tf.c, vec![2.0]);
        assert_eq!(tf.d, 0.0);
    }

    #[test]
    fn biproper_function_has_feedthrough() {
        // (s + 3)/(s + 1) = 1 + 2/(s + 1): d = 1, c = 3 − 1·1 = 2.
        let tf = TransferFunction::new(&[1.0, 3.0], &[1.0, 1.0]).unwrap();
        assert_eq!((tf.a.clone(), tf.c.clone(), tf.d), (vec![1.0], vec![2.0], 1.0));
    }

    #[test]
    fn second_order_weights_follow_the_numerator() {
        // (2s + 6)/(s² + 3s + 2): a = [3, 2]; x1 weight b2 = 6, x2 weight b1 = 2.
        let tf = TransferFunction::new(&[2.0, 6.0], &[1.0, 3.0, 2.0]).unwrap();
        assert_eq!((tf.a.clone(), tf.c.clone(), tf.d), (vec![3.0, 2.0], vec![6.0, 2.0], 0.0));
    }

    #[test]
    fn rejects_improper_and_degenerate_functions() {
        assert!(TransferFunction::new(&[1.0, 0.0, 0.0], &[1.0, 1.0]).unwrap_err().contains("improper"));
        assert!(TransferFunction::new(&[1.0, 1.0], &[0.0, 1.0]).unwrap_err().contains("improper"));
        assert!(TransferFunction::new(&[1.0], &[0.0]).is_err());
        assert!(TransferFunction::new(&[1.0], &vec![1.0; MAX_ORDER + 2]).unwrap_err().contains("order"));
    }

    #[test]
    fn leading_zeros_are_ignored() {
        let tf = TransferFunction::new(&[0.0, 0.0, 4.0], &[0.0, 2.0, 1.0]).unwrap();
        assert_eq!((tf.a.clone(), tf.c.clone(), tf.d), (vec![0.5], vec![2.0], 0.0));
    }

    #[test]
    fn zero_order_is_a_static_gain() {
        let tf = TransferFunction::new(&[3.0], &[2.0]).unwrap();
        assert_eq!((tf.order(), tf.d), (0, 1.5));
        assert_eq!(tf.equations().len(), 1);
    }
}
