//! Ideal inductor.

use super::two_pin;
use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, Scalar, Start};

kirchhoff_model::parameters! {
    /// Ideal inductor, `i` the current through it.
    law: "l·di/dt = p.v − n.v; i = p.i = −n.i; i(0) = i0";
    pub struct Inductor {
        l: "H", Check::Positive, "inductance";
        i0: "A", Check::Finite, "initial current", default 0.0;
    }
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
    doc: Inductor::LAW,
    params: Inductor::PARAMS,
    build: |p| Ok(Box::new(Inductor::from_params(p)) as Box<dyn Model>),
};
