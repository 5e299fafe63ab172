//! Ideal resistor.

use super::two_pin;
use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, Scalar};

kirchhoff_model::parameters! {
    /// Ideal resistor.
    law: "p.v − n.v = r·i; i = p.i = −n.i";
    pub struct Resistor {
        r: "Ohm", Check::Positive, "resistance";
    }
}

impl Component for Resistor {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["Ohm's law"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = two_port::drop(e) - e.through(P) * self.r;
    }
}

/// Resistor.
pub static RESISTOR: ComponentType = ComponentType {
    name: "Resistor",
    domain: "electrical",
    summary: "ideal linear resistor",
    doc: Resistor::LAW,
    params: Resistor::PARAMS,
    build: |p| Ok(Box::new(Resistor::from_params(p)) as Box<dyn Model>),
};
