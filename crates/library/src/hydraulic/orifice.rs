//! Orifices: hydraulic resistances between two ports.

use crate::partial::two_port::{self, A};
use kirchhoff_model::{Alias, Check, Component, ComponentType, Domain, Eval, Model, Port, Scalar};

kirchhoff_model::parameters! {
    /// Laminar orifice (linear resistance), flow from `a` to `b`.
    law: "a.q = −b.q = g·(a.p − b.p)";
    pub struct LaminarOrifice {
        g: "m^3/(s*Pa)", Check::Positive, "conductance";
    }
}

impl Component for LaminarOrifice {
    fn ports(&self) -> Vec<Port> {
        two_port::ports(Domain::Hydraulic, ("a", "inlet"), ("b", "outlet"))
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["laminar flow law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![two_port::flow_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(A) - two_port::drop(e) * self.g;
    }
}

/// Laminar orifice.
pub static LAMINAR_ORIFICE: ComponentType = ComponentType {
    name: "LaminarOrifice",
    domain: "hydraulic",
    summary: "linear hydraulic conductance",
    doc: LaminarOrifice::LAW,
    params: LaminarOrifice::PARAMS,
    build: |p| Ok(Box::new(LaminarOrifice::from_params(p)) as Box<dyn Model>),
};

/// Turbulent orifice law with a laminar transition, per unit of area: `cd·sqrt(2/ρ)·Δp/(Δp² +
/// Δp_t²)^(1/4)`. Above the transition it is the square-root law within
/// `1 − (1 + (Δp_t/Δp)²)^(−1/4)` (2.4 % at `Δp = 3·Δp_t`, 0.25 % at `10·Δp_t`, 0.0025 % at
/// `100·Δp_t`); near `Δp = 0` it is linear, `cd·sqrt(2/ρ)·Δp/sqrt(Δp_t)`, so the Jacobian stays
/// finite without an event.
pub fn turbulent_flow<S: Scalar>(dp: S, cd: f64, density: f64, dp_transition: f64) -> S {
    let gain = cd * (2.0 / density).sqrt();
    dp * gain / (dp * dp + dp_transition * dp_transition).powf(0.25)
}

kirchhoff_model::parameters! {
    /// Sharp-edged (turbulent) orifice, flow from `a` to `b`: `q = cd·area·sqrt(2|Δp|/density)·sign(Δp)`
    /// with a smooth laminar transition below `dp_transition`: the law used is
    /// `q = cd·area·sqrt(2/density)·Δp/(Δp² + dp_transition²)^(1/4)`, linear near `Δp = 0` and within
    /// `1 − (1 + (dp_transition/Δp)²)^(−1/4)` of the square-root law above it (0.25 % at
    /// `Δp = 10·dp_transition`, 2.4 % at 3×). No event: the Jacobian is finite everywhere.
    law: "a.q = −b.q = cd·area·sqrt(2/density)·Δp/(Δp² + dp_transition²)^(1/4), Δp = a.p − b.p (≈ cd·area·sqrt(2|Δp|/density)·sign(Δp) for |Δp| ≫ dp_transition)";
    pub struct Orifice {
        cd: "1", Check::Positive, "discharge coefficient (0.6–0.7 for a sharp edge)", default 0.7;
        area: "m^2", Check::Positive, "flow area";
        density: "kg/m^3", Check::Positive, "fluid density", default 850.0;
        dp_transition: "Pa", Check::Positive, "pressure drop of the laminar–turbulent transition", default 1e4;
    }
}

impl Component for Orifice {
    fn ports(&self) -> Vec<Port> {
        two_port::ports(Domain::Hydraulic, ("a", "inlet (positive flow a → b)"), ("b", "outlet"))
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["turbulent orifice law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![two_port::flow_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let q = turbulent_flow(two_port::drop(e), self.cd, self.density, self.dp_transition) * self.area;
        r[0] = e.through(A) - q;
    }
}

/// Sharp-edged orifice.
pub static ORIFICE: ComponentType = ComponentType {
    name: "Orifice",
    domain: "hydraulic",
    summary: "sharp-edged turbulent orifice (square-root law, smooth laminar transition near Δp = 0)",
    doc: Orifice::LAW,
    params: Orifice::PARAMS,
    build: |p| Ok(Box::new(Orifice::from_params(p)) as Box<dyn Model>),
};
