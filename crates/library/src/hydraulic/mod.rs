//! Hydraulic components. Ports carry absolute pressure `p` [Pa] and volume flow `q` [m³/s],
//! positive into the component.

pub mod accumulator;
pub mod check_valve;
pub mod cylinder;
pub mod pump;

use crate::partial::two_port::{self, A};
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Limit, Model, ParamSpec, Port, Scalar, Start, View,
};

/// Fixed compressible volume: `(V/β)·dp/dt = q`, `p` and `q` the pressure and the flow in at its
/// port.
pub struct Volume {
    volume: f64,
    beta: f64,
    p0: f64,
}

kirchhoff_model::slots! {
    physical PORT;
}

impl Component for Volume {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("port", Domain::Hydraulic, "flow enters the volume")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["mass balance of the compressible volume"]
    }
    fn views(&self) -> Vec<View> {
        vec![
            View::new("p", "Pa", "pressure in the volume (= port.p)", PORT.across()),
            View::new("q", "m^3/s", "flow into the volume (= port.q)", PORT.through()),
        ]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(PORT.across(), self.p0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der_across(PORT) * (self.volume / self.beta) - e.through(PORT);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["pressure (absolute)"]
    }
    fn limit(&self, _s: usize) -> Option<Limit> {
        Some(Limit::Pressure)
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = e.across(PORT);
    }
}

/// Volume.
pub static VOLUME: ComponentType = ComponentType {
    name: "Volume",
    domain: "hydraulic",
    summary: "fixed volume of compressible fluid",
    doc: "(volume/bulk_modulus)·dp/dt = q; p = port.p, q = port.q; p(0) = p0",
    params: &[
        ParamSpec::required("volume", "m^3", Check::Positive, "volume"),
        ParamSpec::with_default("bulk_modulus", "Pa", 1.5e9, Check::Positive, "fluid bulk modulus"),
        ParamSpec::with_default("p0", "Pa", 1e5, Check::Finite, "initial pressure (absolute)"),
    ],
    build: |p| {
        Ok(Box::new(Volume { volume: p.get("volume"), beta: p.get("bulk_modulus"), p0: p.get("p0") })
            as Box<dyn Model>)
    },
};

/// Laminar orifice (linear resistance): `q = G·(p_a − p_b)`, from a to b.
pub struct LaminarOrifice {
    g: f64,
}

impl Component for LaminarOrifice {
    fn ports(&self) -> Vec<Port> {
        two_port::ports(Domain::Hydraulic, ("a", "inlet"), ("b", "outlet"))
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["laminar flow law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![two_port::flow_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(A) - two_port::drop(e) * self.g;
    }
}

/// Laminar orifice.
pub static LAMINAR_ORIFICE: ComponentType = ComponentType {
    name: "LaminarOrifice",
    domain: "hydraulic",
    summary: "linear hydraulic conductance",
    doc: "a.q = −b.q = g·(a.p − b.p)",
    params: &[ParamSpec::required("g", "m^3/(s*Pa)", Check::Positive, "conductance")],
    build: |p| Ok(Box::new(LaminarOrifice { g: p.get("g") }) as Box<dyn Model>),
};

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
