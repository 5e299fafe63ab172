//! Bi-directional fixed-displacement pump with internal and external leakage.

use kirchhoff_model::{Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar, View};

kirchhoff_model::parameters! {
    /// Pump on a shaft (paper eqs. 2 and 3), `D` its displacement: delivers out of `a` what it
    /// draws in at `b` (`D·w` less the internal leakage), spills each port's external leakage into
    /// `case`, and absorbs the torque `D·(a.p − b.p)` from the shaft.
    law: "a.q = −(D·w − k_internal·(a.p − b.p) − k_external·(a.p − case.p)); b.q = D·w − k_internal·(a.p − b.p) + k_external·(b.p − case.p); case.q = −k_external·(a.p + b.p − 2·case.p); shaft.tau = D·(a.p − b.p); w = shaft.w";
    pub struct Pump {
        displacement: "m^3/rad", Check::Positive, "displacement D (volume per shaft angle)";
        k_internal: "m^3/(s*Pa)", Check::NonNegative, "internal (cross-port) leakage coefficient", default 0.0;
        k_external: "m^3/(s*Pa)", Check::NonNegative, "external leakage coefficient, each port to case", default 0.0;
    }
}

kirchhoff_model::slots! {
    physical A, B, CASE, SHAFT;
}

impl Component for Pump {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("a", Domain::Hydraulic, "line 1: delivery for positive speed"),
            Port::physical("b", Domain::Hydraulic, "line 2: suction for positive speed"),
            Port::physical("case", Domain::Hydraulic, "case drain (external leakage)"),
            Port::physical("shaft", Domain::Rotational, "drive shaft"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["delivery into line 1", "suction from line 2", "case drain", "shaft torque"]
    }
    fn views(&self) -> Vec<View> {
        vec![View::new("w", "rad/s", "shaft speed (= shaft.w)", SHAFT.across())]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (pa, pb, pc, w) = (e.across(A), e.across(B), e.across(CASE), e.across(SHAFT));
        let geo = w * self.displacement - (pa - pb) * self.k_internal;
        let (la, lb) = ((pa - pc) * self.k_external, (pb - pc) * self.k_external);
        // Through variables are positive into the pump.
        r[0] = e.through(A) + (geo - la);
        r[1] = e.through(B) - (geo + lb);
        r[2] = e.through(CASE) + la + lb;
        r[3] = e.through(SHAFT) - (pa - pb) * self.displacement;
    }
}

/// Pump.
pub static PUMP: ComponentType = ComponentType {
    name: "Pump",
    domain: "hydraulic",
    summary: "bi-directional fixed-displacement pump with internal and external leakage",
    doc: Pump::LAW,
    params: Pump::PARAMS,
    build: |p| Ok(Box::new(Pump::from_params(p)) as Box<dyn Model>),
};
