//! Ideal pressure and flow sources.

use kirchhoff_model::{Alias, Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar};

kirchhoff_model::slots! {
    physical PORT;
}

kirchhoff_model::parameters! {
    /// Ideal pressure source (tank, pump with pressure control).
    law: "port.p = p";
    pub struct PressureSource {
        p: "Pa", Check::Finite, "absolute pressure";
    }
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
    doc: PressureSource::LAW,
    params: PressureSource::PARAMS,
    build: |p| Ok(Box::new(PressureSource::from_params(p)) as Box<dyn Model>),
};

kirchhoff_model::parameters! {
    /// Ideal flow source: delivers `q` into the node it is connected to.
    law: "port.q = −q: the source delivers q into its node";
    pub struct FlowSource {
        q: "m^3/s", Check::Finite, "delivered flow";
    }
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
    doc: FlowSource::LAW,
    params: FlowSource::PARAMS,
    build: |p| Ok(Box::new(FlowSource::from_params(p)) as Box<dyn Model>),
};
