//! Permanent-magnet DC motor: an electrical two-pin and a rotational shaft.

use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar, Start, Var,
};

kirchhoff_model::parameters! {
    /// Permanent-magnet DC motor (paper eq. 1): an armature winding and a rotor on one shaft, where
    /// `shaft.tau` is the torque the load applies to the shaft (into the motor).
    law: "l·di/dt = (p.v − n.v) − r·i − ke·w; j·dw/dt = kt·i − friction·w + shaft.tau; i = p.i = −n.i; w = shaft.w";
    pub struct DcMotor {
        r: "Ohm", Check::Positive, "winding resistance";
        l: "H", Check::Positive, "winding inductance";
        kt: "N*m/A", Check::Positive, "torque constant";
        ke: "V*s/rad", Check::Positive, "back-EMF constant";
        j: "kg*m^2", Check::Positive, "inertia of rotor and everything rigidly on the shaft";
        friction: "N*m*s/rad", Check::NonNegative, "viscous friction coefficient", default 0.0;
        i0: "A", Check::Finite, "initial current", default 0.0;
        w0: "rad/s", Check::Finite, "initial speed", default 0.0;
    }
}

use crate::partial::two_port::{self, A as P, B as N};

kirchhoff_model::slots! {
    after N;
    physical SHAFT;
    var I, W;
}

impl Component for DcMotor {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("p", Domain::Electrical, "positive terminal"),
            Port::physical("n", Domain::Electrical, "negative terminal"),
            Port::physical("shaft", Domain::Rotational, "output shaft"),
        ]
    }
    fn variables(&self) -> Vec<Var> {
        vec![
            Var::new("i", "A", "armature current, p → n through the winding"),
            Var::new("w", "rad/s", "shaft speed"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["armature voltage balance", "shaft torque balance"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![two_port::flow_through(), Alias::equal(I, P.through()), Alias::equal(W, SHAFT.across())]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(I, self.i0), Start::fixed(W, self.w0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (i, w) = (e.var(I), e.var(W));
        let u = two_port::drop(e);
        r[0] = e.der(I) * self.l - (u - i * self.r - w * self.ke);
        r[1] = e.der(W) * self.j - (i * self.kt - w * self.friction + e.through(SHAFT));
    }
}

/// DC motor.
pub static DC_MOTOR: ComponentType = ComponentType {
    name: "DcMotor",
    domain: "electrical",
    summary: "permanent-magnet DC motor with winding R, L, rotor inertia and viscous friction",
    doc: DcMotor::LAW,
    params: DcMotor::PARAMS,
    build: |p| Ok(Box::new(DcMotor::from_params(p)) as Box<dyn Model>),
};
