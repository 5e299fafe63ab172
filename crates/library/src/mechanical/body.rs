//! Rigid body on one flange: the mass (translational) and the inertia (rotational).

use super::Mech;
use kirchhoff_model::{Alias, Component, Eval, Port, Scalar, Start, Var};

kirchhoff_model::slots! {
    physical FLANGE;
    var POS, VEL;
}

/// Rigid body: `m·dv/dt = f` (sum of forces into its flange), `dx/dt = v`; rotational:
/// `j·dw/dt = tau`, `dphi/dt = w`.
pub struct Body {
    pub(super) m: Mech,
    pub(super) mass: f64,
    pub(super) x0: f64,
    pub(super) v0: f64,
}

impl Component for Body {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("flange", self.m.domain, "the body's flange")]
    }
    fn variables(&self) -> Vec<Var> {
        vec![
            Var::new(self.m.pos.0, self.m.pos.1, self.m.words.position),
            Var::new(self.m.vel.0, self.m.vel.1, self.m.words.velocity),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Newton's second law", "kinematics"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::equal(VEL, FLANGE.across())]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(POS, self.x0), Start::fixed(VEL, self.v0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der(VEL) * self.mass - e.through(FLANGE);
        r[1] = e.der(POS) - e.var(VEL);
    }
}
