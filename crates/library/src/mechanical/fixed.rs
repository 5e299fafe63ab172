//! A fixed point (translational) or mount (rotational).

use super::Mech;
use kirchhoff_model::{Alias, Component, Eval, Port, Scalar};

kirchhoff_model::slots! {
    physical FLANGE;
}

/// A fixed point (translational) or mount (rotational): the flange neither moves nor turns.
pub struct Fixed {
    pub(super) m: Mech,
}

impl Component for Fixed {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("flange", self.m.domain, "fixed flange")]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(FLANGE.across(), 0.0)]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}
