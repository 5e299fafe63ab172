//! Orifices: hydraulic resistances between two ports.

use crate::partial::two_port::{self, A};
use kirchhoff_model::{Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Port, Scalar};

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
