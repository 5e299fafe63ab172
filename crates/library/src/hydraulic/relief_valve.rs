//! Pressure relief valve: the check valve's event-located law, with the cracking pressure as its
//! setting.

use super::check_valve::CheckValve;
use crate::partial::two_port;
use kirchhoff_model::{Alias, Check, Component, ComponentType, Direction, Domain, Eval, Model, Port, Scalar};

kirchhoff_model::parameters! {
    /// Direct-acting relief valve from `a` (the protected line) to `b` (tank): closed below the
    /// cracking pressure drop, `q = k·(Δp − crack)` above it, so that at a flow `q` through it the
    /// line is held at `b.p + crack + q/k`. The kink is a located event (mode 0 closed, 1 open).
    law: "a.q = −b.q = k·max(a.p − b.p − crack, 0); opens when a.p − b.p − crack rises through 0, closes when it falls through 0";
    pub struct ReliefValve {
        crack: "Pa", Check::NonNegative, "cracking pressure drop (the setting)";
        k: "m^3/(s*Pa)", Check::Positive, "flow gain above the cracking pressure (pressure override slope⁻¹)";
    }
}

impl ReliefValve {
    /// The same law as a check valve.
    fn law(&self) -> CheckValve {
        CheckValve { k: self.k, crack: self.crack }
    }
}

impl Component for ReliefValve {
    fn ports(&self) -> Vec<Port> {
        two_port::ports(Domain::Hydraulic, ("a", "protected line (flow a → b when open)"), ("b", "tank"))
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["relief flow law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        self.law().aliases()
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        self.law().residuals(e, r)
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_text(&self, m: usize, value: i32) -> Option<String> {
        self.law().mode_text(m, value)
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        self.law().init_modes(e, modes)
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["cracking"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        self.law().surface_values(e, g)
    }
    fn on_surface(&self, s: usize, dir: Direction, e: &Eval<f64>, modes: &mut [i32]) -> Option<&'static str> {
        self.law().on_surface(s, dir, e, modes)
    }
}

/// Relief valve.
pub static RELIEF_VALVE: ComponentType = ComponentType {
    name: "ReliefValve",
    domain: "hydraulic",
    summary: "pressure relief valve: q = k·max(Δp − crack, 0), event-located opening",
    doc: ReliefValve::LAW,
    params: ReliefValve::PARAMS,
    build: |p| Ok(Box::new(ReliefValve::from_params(p)) as Box<dyn Model>),
};
