//! Ideal transmissions: a gear pair between two shafts and a rack and pinion between a shaft and
//! a flange. Neither stores energy; the gear may lose a constant fraction of it.

use crate::partial::two_port::{A, B};
use kirchhoff_model::Domain;
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, Port, Scalar};

kirchhoff_model::parameters! {
    /// Gear pair between shafts `a` and `b`.
    law: "a.w = ratio·b.w; b.tau = −ratio·efficiency·a.tau; efficiency = 1: ideal, a.w·a.tau + b.w·b.tau = 0; below 1 the transmitted torque shrinks with that factor in both power directions";
    pub struct Gear {
        ratio: "1", Check::Finite, "speed ratio w_a/w_b (≠ 0)";
        efficiency: "1", Check::Range(0.0, 1.0), "fraction of the torque transmitted", default 1.0;
    }
}

impl Component for Gear {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("a", Domain::Rotational, "shaft a (w_a = ratio·w_b)"),
            Port::physical("b", Domain::Rotational, "shaft b"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["speed ratio", "torque balance"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.across(A) - e.across(B) * self.ratio;
        r[1] = e.through(B) + e.through(A) * (self.ratio * self.efficiency);
    }
}

/// Gear.
pub static GEAR: ComponentType = ComponentType {
    name: "Gear",
    domain: "rotational",
    summary: "gear pair with speed ratio w_a/w_b and optional torque efficiency",
    doc: Gear::LAW,
    params: Gear::PARAMS,
    build: |p| {
        let g = Gear::from_params(p);
        if g.ratio == 0.0 {
            return Err("ratio must not be 0".into());
        }
        Ok(Box::new(g) as Box<dyn Model>)
    },
};

kirchhoff_model::parameters! {
    /// Rack and pinion: shaft `shaft` (rotational) drives flange `flange` (translational).
    law: "flange.v = radius·shaft.w; shaft.tau = −radius·flange.f (power shaft.w·shaft.tau + flange.v·flange.f = 0)";
    pub struct RackPinion {
        radius: "m", Check::Positive, "pinion pitch radius";
    }
}

impl Component for RackPinion {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("shaft", Domain::Rotational, "the pinion's shaft"),
            Port::physical("flange", Domain::Translational, "the rack (v = radius·w)"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["rolling without slip", "torque–force balance"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.across(B) - e.across(A) * self.radius;
        r[1] = e.through(A) + e.through(B) * self.radius;
    }
}

/// Rack and pinion.
pub static RACK_PINION: ComponentType = ComponentType {
    name: "RackPinion",
    domain: "rotational",
    summary: "rack and pinion: shaft rotation ↔ flange translation, v = radius·w",
    doc: RackPinion::LAW,
    params: RackPinion::PARAMS,
    build: |p| Ok(Box::new(RackPinion::from_params(p)) as Box<dyn Model>),
};
