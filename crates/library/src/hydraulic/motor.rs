//! Fixed-displacement hydraulic motor: the pump's equations with the energy flowing the other way.

use kirchhoff_model::{Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar, View};

kirchhoff_model::parameters! {
    /// Motor on a shaft, `D` its displacement: draws `D·w` plus the internal leakage in at `a` and
    /// returns it at `b`, spills each port's external leakage into `case`, and drives the shaft with
    /// the torque `D·(a.p − b.p)` less a viscous loss `friction·w`. Without leakage, the steady speed
    /// is `q/D` and the torque `D·Δp`; hydraulic power in = shaft power out.
    law: "a.q = D·w + k_internal·(a.p − b.p) + k_external·(a.p − case.p); b.q = −(D·w + k_internal·(a.p − b.p)) + k_external·(b.p − case.p); case.q = −k_external·(a.p + b.p − 2·case.p); shaft.tau = −D·(a.p − b.p) + friction·w; w = shaft.w";
    pub struct HydraulicMotor {
        displacement: "m^3/rad", Check::Positive, "displacement D (volume per shaft angle)";
        k_internal: "m^3/(s*Pa)", Check::NonNegative, "internal (cross-port) leakage coefficient", default 0.0;
        k_external: "m^3/(s*Pa)", Check::NonNegative, "external leakage coefficient, each port to case", default 0.0;
        friction: "N*m*s/rad", Check::NonNegative, "viscous friction torque per shaft speed", default 0.0;
    }
}

kirchhoff_model::slots! {
    physical A, B, CASE, SHAFT;
}

impl Component for HydraulicMotor {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("a", Domain::Hydraulic, "line 1: inlet for positive speed"),
            Port::physical("b", Domain::Hydraulic, "line 2: outlet for positive speed"),
            Port::physical("case", Domain::Hydraulic, "case drain (external leakage)"),
            Port::physical("shaft", Domain::Rotational, "output shaft"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["intake from line 1", "return into line 2", "case drain", "shaft torque"]
    }
    fn views(&self) -> Vec<View> {
        vec![View::new("w", "rad/s", "shaft speed (= shaft.w)", SHAFT.across())]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (pa, pb, pc, w) = (e.across(A), e.across(B), e.across(CASE), e.across(SHAFT));
        let geo = w * self.displacement + (pa - pb) * self.k_internal;
        let (la, lb) = ((pa - pc) * self.k_external, (pb - pc) * self.k_external);
        // Through variables are positive into the motor: it takes in at `a`, gives out at `b`, and
        // the shaft's torque into the motor is minus the torque it drives the shaft with.
        r[0] = e.through(A) - (geo + la);
        r[1] = e.through(B) + (geo - lb);
        r[2] = e.through(CASE) + la + lb;
        r[3] = e.through(SHAFT) + (pa - pb) * self.displacement - w * self.friction;
    }
}

/// Hydraulic motor.
pub static HYDRAULIC_MOTOR: ComponentType = ComponentType {
    name: "HydraulicMotor",
    domain: "hydraulic",
    summary: "fixed-displacement hydraulic motor with internal and external leakage and viscous friction",
    doc: HydraulicMotor::LAW,
    params: HydraulicMotor::PARAMS,
    build: |p| Ok(Box::new(HydraulicMotor::from_params(p)) as Box<dyn Model>),
};
