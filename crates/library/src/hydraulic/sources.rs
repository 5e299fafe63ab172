//! Ideal pressure and flow sources.

use kirchhoff_model::{Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Port, Scalar};

kirchhoff_model::slots! {
    physical PORT;
}

/// Ideal pressure source (tank, pump with pressure control): `p = P`.
pub struct PressureSource {
    p: f64,
}

impl Component for PressureSource {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("port", Domain::Hydraulic, "port held at the pressure")]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(PORT.across(), self.p)]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

/// Pressure source.
pub static PRESSURE_SOURCE: ComponentType = ComponentType {
    name: "PressureSource",
    domain: "hydraulic",
    summary: "ideal pressure source (absorbs or delivers any flow)",
    doc: "port.p = p",
    params: &[ParamSpec::required("p", "Pa", Check::Finite, "absolute pressure")],
    build: |p| Ok(Box::new(PressureSource { p: p.get("p") }) as Box<dyn Model>),
};

/// Ideal flow source: delivers `Q` into the node it is connected to.
pub struct FlowSource {
    q: f64,
}

impl Component for FlowSource {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("port", Domain::Hydraulic, "the flow leaves the source here")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["imposed flow"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(PORT) + self.q;
    }
}

/// Flow source.
pub static FLOW_SOURCE: ComponentType = ComponentType {
    name: "FlowSource",
    domain: "hydraulic",
    summary: "ideal volume-flow source",
    doc: "port.q = −q: the source delivers q into its node",
    params: &[ParamSpec::required("q", "m^3/s", Check::Finite, "delivered flow")],
    build: |p| Ok(Box::new(FlowSource { q: p.get("q") }) as Box<dyn Model>),
};
