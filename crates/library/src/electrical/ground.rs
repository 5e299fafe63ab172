//! Ground: the zero potential reference.

use crate::partial::two_port::A as P;
use kirchhoff_model::{Alias, Component, ComponentType, Domain, Eval, Model, Port, Scalar};

kirchhoff_model::with_law! {
    /// Ground: the zero potential. Every circuit needs one.
    law: "p.v = 0";
    pub struct Ground;
}

impl Component for Ground {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("p", Domain::Electrical, "ground pin")]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(P.across(), 0.0)]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

/// Ground reference.
pub static GROUND: ComponentType = ComponentType {
    name: "Ground",
    domain: "electrical",
    summary: "zero potential reference",
    doc: Ground::LAW,
    params: &[],
    build: |_| Ok(Box::new(Ground) as Box<dyn Model>),
};
