//! Linear viscous damper between two flanges.

use super::{force_through, two_flanges, Mech};
use crate::partial::two_port::{A, B};
use kirchhoff_model::{Alias, Component, Eval, Port, Scalar};

/// Linear damper between flanges a and b: `f = d·(v_b − v_a)` (rotational: `tau = d·(w_b − w_a)`).
pub struct Damper {
    pub(super) d: f64,
    pub(super) m: Mech,
}

impl Component for Damper {
    fn ports(&self) -> Vec<Port> {
        two_flanges(self.m)
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["viscous law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![force_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - (e.across(B) - e.across(A)) * self.d;
    }
}
