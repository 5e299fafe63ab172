//! Ideal inductor.

use super::two_pin;
use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Scalar, Start};

/// Ideal inductor: `L·di/dt = p.v − n.v`.
pub struct Inductor {
    l: f64,
    i0: f64,
}

impl Component for Inductor {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["flux balance"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(P.through(), self.i0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der_through(P) * self.l - two_port::drop(e);
    }
}

/// Inductor.
pub static INDUCTOR: ComponentType = ComponentType {
    name: "Inductor",
    domain: "electrical",
    summary: "ideal inductor",
    doc: "l·di/dt = p.v − n.v; i = p.i = −n.i; i(0) = i0",
    params: &[
        ParamSpec::required("l", "H", Check::Positive, "inductance"),
        ParamSpec::with_default("i0", "A", 0.0, Check::Finite, "initial current"),
    ],
    build: |p| Ok(Box::new(Inductor { l: p.get("l"), i0: p.get("i0") }) as Box<dyn Model>),
};
