//! Gas-charged accumulator with a polytropic gas law.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Limit, Model, Port, Scalar, Start, Var,
};

kirchhoff_model::parameters! {
    /// Gas-charged accumulator with a polytropic gas law (paper eq. 5); `v` is the liquid volume
    /// taken in since precharge conditions (`v = 0` at `port.p = p0`).
    law: "dv/dt = port.q; port.p = p0·(v_gas/(v_gas − v))^k";
    pub struct GasAccumulator {
        p0: "Pa", Check::Positive, "gas pressure at v = 0 (initial pressure)";
        v_gas: "m^3", Check::Positive, "gas volume at v = 0";
        k: "1", Check::Range(1.0, 1.67), "polytropic exponent", default 1.4;
        v0: "m^3", Check::Finite, "initial liquid volume", default 0.0;
    }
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
pub static GAS_ACCUMULATOR: ComponentType = ComponentType {
    name: "GasAccumulator",
    domain: "hydraulic",
    summary: "gas-charged accumulator, polytropic gas",
    doc: GasAccumulator::LAW,
    params: GasAccumulator::PARAMS,
    build: |p| {
        if p.get("v0") >= p.get("v_gas") {
            return Err("initial liquid volume v0 must be below the gas volume v_gas".into());
        }
        Ok(Box::new(GasAccumulator::from_params(p)) as Box<dyn Model>)
    },
};
