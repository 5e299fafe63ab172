//! Linear spring between two flanges.

use super::{force_through, two_flanges, Mech};
use crate::partial::two_port::{A, B};
use kirchhoff_model::{Alias, Component, Domain, Eval, Port, Scalar, Start, Var};

kirchhoff_model::slots! {
    after B;
    var ELONGATION;
}

/// Linear spring between flanges a and b: `f = k·s`, `ds/dt = v_b − v_a` (rotational: `tau = k·s`,
/// `ds/dt = w_b − w_a`, `s` the twist angle); a stretched (twisted) spring, s > 0, pulls the
/// flanges together.
pub struct Spring {
    pub(super) k: f64,
    pub(super) s0: f64,
    pub(super) m: Mech,
}

impl Component for Spring {
    fn ports(&self) -> Vec<Port> {
        two_flanges(self.m)
    }
    fn variables(&self) -> Vec<Var> {
        let (_, unit) = self.m.pos;
        let doc = match self.m.domain {
            Domain::Rotational => "twist (angle of b minus angle of a, from rest)",
            _ => "elongation (position of b minus position of a, from rest)",
        };
        vec![Var::new("s", unit, doc)]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Hooke's law", "elongation rate"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![force_through()]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(ELONGATION, self.s0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - e.var(ELONGATION) * self.k;
        r[1] = e.der(ELONGATION) - (e.across(B) - e.across(A));
    }
}
