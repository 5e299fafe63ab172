//! Ideal capacitor.

use super::two_pin;
use crate::partial::two_port::{self, A as P, B as N};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, Scalar, Start, Var};

kirchhoff_model::parameters! {
    /// Ideal capacitor, `v` the voltage across it.
    law: "c·dv/dt = i; v = p.v − n.v; i = p.i = −n.i; v(0) = v0";
    pub struct Capacitor {
        c: "F", Check::Positive, "capacitance";
        v0: "V", Check::Finite, "initial voltage", default 0.0;
    }
}

kirchhoff_model::slots! {
    after N;
    var V;
}

impl Component for Capacitor {
    two_pin!();
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("v", "V", "voltage p.v − n.v")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["voltage across", "charge balance"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(V, self.v0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.var(V) - two_port::drop(e);
        r[1] = e.der(V) * self.c - e.through(P);
    }
}

/// Capacitor.
pub static CAPACITOR: ComponentType = ComponentType {
    name: "Capacitor",
    domain: "electrical",
    summary: "ideal capacitor",
    doc: Capacitor::LAW,
    params: Capacitor::PARAMS,
    build: |p| Ok(Box::new(Capacitor::from_params(p)) as Box<dyn Model>),
};
