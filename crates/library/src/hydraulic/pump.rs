//! Bi-directional fixed-displacement pump with internal and external leakage.

use kirchhoff_model::{Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Port, Scalar, View};

/// Pump on a shaft (paper eqs. 2 and 3), with `Δp = a.p − b.p`:
/// delivers `Q1 = D·ω − Kil·Δp − Kel·(a.p − case.p)` out of `a`, draws
/// `Q2 = D·ω − Kil·Δp + Kel·(b.p − case.p)` in at `b`, spills the external leakage
/// `Kel·(a.p − case.p) + Kel·(b.p − case.p)` into `case`, and absorbs `τ = D·Δp` from the shaft.
pub struct Pump {
    d: f64,
    kil: f64,
    kel: f64,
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
        let geo = w * self.d - (pa - pb) * self.kil;
        let (la, lb) = ((pa - pc) * self.kel, (pb - pc) * self.kel);
        // Through variables are positive into the pump.
        r[0] = e.through(A) + (geo - la);
        r[1] = e.through(B) - (geo + lb);
        r[2] = e.through(CASE) + la + lb;
        r[3] = e.through(SHAFT) - (pa - pb) * self.d;
    }
}

/// Pump.
pub static PUMP: ComponentType = ComponentType {
    name: "Pump",
    domain: "hydraulic",
    summary: "bi-directional fixed-displacement pump with internal and external leakage",
    doc: "a.q = −(D·w − k_internal·(a.p − b.p) − k_external·(a.p − case.p)); b.q = D·w − k_internal·(a.p − b.p) + k_external·(b.p − case.p); case.q = −k_external·(a.p + b.p − 2·case.p); shaft.tau = D·(a.p − b.p); w = shaft.w",
    params: &[
        ParamSpec::required("displacement", "m^3/rad", Check::Positive, "displacement D (volume per shaft angle)"),
        ParamSpec::with_default("k_internal", "m^3/(s*Pa)", 0.0, Check::NonNegative, "internal (cross-port) leakage coefficient"),
        ParamSpec::with_default("k_external", "m^3/(s*Pa)", 0.0, Check::NonNegative, "external leakage coefficient, each port to case"),
    ],
    build: |p| {
        Ok(Box::new(Pump { d: p.get("displacement"), kil: p.get("k_internal"), kel: p.get("k_external") })
            as Box<dyn Model>)
    },
};
