//! Ideal resistor.

use super::two_pin;
use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Scalar};

/// Ideal resistor: `p.v − n.v = R·i`.
pub struct Resistor {
    r: f64,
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
    doc: "p.v − n.v = r·i; i = p.i = −n.i",
    params: &[ParamSpec::required("r", "Ohm", Check::Positive, "resistance")],
    build: |p| Ok(Box::new(Resistor { r: p.get("r") }) as Box<dyn Model>),
};
