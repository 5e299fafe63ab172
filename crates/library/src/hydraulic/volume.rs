//! Fixed volume of compressible fluid.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Limit, Model, ParamSpec, Port, Scalar, Start, View,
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
