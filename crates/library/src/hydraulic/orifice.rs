//! Orifices: hydraulic resistances between two ports.

use crate::partial::two_port::{self, A};
use kirchhoff_model::{Alias, Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar};

kirchhoff_model::parameters! {
    /// Laminar orifice (linear resistance), flow from `a` to `b`.
    law: "a.q = −b.q = g·(a.p − b.p)";
    pub struct LaminarOrifice {
        g: "m^3/(s*Pa)", Check::Positive, "conductance";
    }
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
    doc: LaminarOrifice::LAW,
    params: LaminarOrifice::PARAMS,
    build: |p| Ok(Box::new(LaminarOrifice::from_params(p)) as Box<dyn Model>),
};
