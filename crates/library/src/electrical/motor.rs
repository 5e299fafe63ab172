//! Permanent-magnet DC motor: an electrical two-pin and a rotational shaft.

use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Port, Scalar, Start, Var,
};

/// DC motor (paper eq. 1):
/// `L·di/dt = (p.v − n.v) − R·i − Ke·ω`, `J·dω/dt = Kt·i − Kfric·ω + shaft.tau`,
/// where `shaft.tau` is the torque the load applies to the shaft (into the motor).
pub struct DcMotor {
    r: f64,
    l: f64,
    kt: f64,
    ke: f64,
    j: f64,
    friction: f64,
    i0: f64,
    w0: f64,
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
    doc: "l·di/dt = (p.v − n.v) − r·i − ke·w; j·dw/dt = kt·i − friction·w + shaft.tau; i = p.i = −n.i; w = shaft.w",
    params: &[
        ParamSpec::required("r", "Ohm", Check::Positive, "winding resistance"),
        ParamSpec::required("l", "H", Check::Positive, "winding inductance"),
        ParamSpec::required("kt", "N*m/A", Check::Positive, "torque constant"),
        ParamSpec::required("ke", "V*s/rad", Check::Positive, "back-EMF constant"),
        ParamSpec::required("j", "kg*m^2", Check::Positive, "inertia of rotor and everything rigidly on the shaft"),
        ParamSpec::with_default("friction", "N*m*s/rad", 0.0, Check::NonNegative, "viscous friction coefficient"),
        ParamSpec::with_default("i0", "A", 0.0, Check::Finite, "initial current"),
        ParamSpec::with_default("w0", "rad/s", 0.0, Check::Finite, "initial speed"),
    ],
    build: |p| {
        Ok(Box::new(DcMotor {
            r: p.get("r"),
            l: p.get("l"),
            kt: p.get("kt"),
            ke: p.get("ke"),
            j: p.get("j"),
            friction: p.get("friction"),
            i0: p.get("i0"),
            w0: p.get("w0"),
        }) as Box<dyn Model>)
    },
};
