//! Fixed volume of compressible fluid.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Limit, Model, Port, Scalar, Start, View,
};

kirchhoff_model::parameters! {
    /// Fixed volume of compressible fluid; `p` and `q` name the pressure and the flow in at its port.
    law: "(volume/bulk_modulus)·dp/dt = q; p = port.p, q = port.q; p(0) = p0";
    pub struct Volume {
        volume: "m^3", Check::Positive, "volume";
        bulk_modulus: "Pa", Check::Positive, "fluid bulk modulus", default 1.5e9;
        p0: "Pa", Check::Finite, "initial pressure (absolute)", default 1e5;
    }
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
        r[0] = e.der_across(PORT) * (self.volume / self.bulk_modulus) - e.through(PORT);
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
    doc: Volume::LAW,
    params: Volume::PARAMS,
    build: |p| Ok(Box::new(Volume::from_params(p)) as Box<dyn Model>),
};
