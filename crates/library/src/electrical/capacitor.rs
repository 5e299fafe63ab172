//! Ideal capacitor.

use super::two_pin;
use crate::partial::two_port::{self, A as P, B as N};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Scalar, Start, Var};

/// Ideal capacitor: `C·dv/dt = i`, `v = p.v − n.v`.
pub struct Capacitor {
    c: f64,
    v0: f64,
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
    doc: "c·dv/dt = i; v = p.v − n.v; i = p.i = −n.i; v(0) = v0",
    params: &[
        ParamSpec::required("c", "F", Check::Positive, "capacitance"),
        ParamSpec::with_default("v0", "V", 0.0, Check::Finite, "initial voltage"),
    ],
    build: |p| Ok(Box::new(Capacitor { c: p.get("c"), v0: p.get("v0") }) as Box<dyn Model>),
};
