//! Gas-charged accumulator with a polytropic gas law.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Limit, Model, ParamSpec, Port, Scalar, Start, Var,
};

/// Paper eq. 5: `p = p0·(V_gas/(V_gas − V))^k`, `dV/dt = q`, with `V` the liquid volume taken in
/// since precharge conditions (`V = 0` at `p = p0`).
pub struct GasAccumulator {
    p0: f64,
    v_gas: f64,
    k: f64,
    v0: f64,
}

kirchhoff_model::slots! {
    physical PORT;
    var V;
}

impl Component for GasAccumulator {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("port", Domain::Hydraulic, "liquid port")]
    }
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("v", "m^3", "liquid volume taken in")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["liquid volume balance", "polytropic gas law"]
    }
    fn starts(&self) -> Vec<Start> {
        let p = self.p0 * (self.v_gas / (self.v_gas - self.v0)).powf(self.k);
        vec![Start::fixed(V, self.v0), Start::guess(PORT.across(), p)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let v = e.var(V);
        r[0] = e.der(V) - e.through(PORT);
        // p·(V_gas − V)^k = p0·V_gas^k, written as a ratio so that Dual and f64 agree exactly.
        r[1] = e.across(PORT) - ((-v + self.v_gas).recip() * self.v_gas).powf(self.k) * self.p0;
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["gas volume (v_gas − v)"]
    }
    fn limit(&self, _s: usize) -> Option<Limit> {
        // The gas law has no meaning once the liquid fills the whole gas volume (overfilled).
        Some(Limit::Hard)
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = -e.var(V) + self.v_gas;
    }
}

/// Gas accumulator.
pub static GAS_ACCUMULATOR: ComponentType =
    ComponentType {
        name: "GasAccumulator",
        domain: "hydraulic",
        summary: "gas-charged accumulator, polytropic gas",
        doc: "dv/dt = port.q; port.p = p0·(v_gas/(v_gas − v))^k",
        params: &[
            ParamSpec::required("p0", "Pa", Check::Positive, "gas pressure at v = 0 (initial pressure)"),
            ParamSpec::required("v_gas", "m^3", Check::Positive, "gas volume at v = 0"),
            ParamSpec::with_default("k", "1", 1.4, Check::Range(1.0, 1.67), "polytropic exponent"),
            ParamSpec::with_default("v0", "m^3", 0.0, Check::Finite, "initial liquid volume"),
        ],
        build: |p| {
            if p.get("v0") >= p.get("v_gas") {
                return Err("initial liquid volume v0 must be below the gas volume v_gas".into());
            }
            Ok(Box::new(GasAccumulator {
                p0: p.get("p0"),
                v_gas: p.get("v_gas"),
                k: p.get("k"),
                v0: p.get("v0"),
            }) as Box<dyn Model>)
        },
    };
