//! Voltage source driven by a signal (a power amplifier, an ideal drive).

use crate::partial::two_port::{self, A as P, B as N};
use kirchhoff_model::{
    Alias, Component, ComponentType, Domain, Eval, Model, Params, Port, Scalar, UnitRule, View,
};

kirchhoff_model::with_law! {
    /// Voltage source following the input signal `v`.
    law: "p.v − n.v = v (input); i = p.i = −n.i";
    pub struct SignalVoltageSource;
}

kirchhoff_model::slots! {
    after N;
    signal V;
}

impl Component for SignalVoltageSource {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("p", Domain::Electrical, "positive pin"),
            Port::physical("n", Domain::Electrical, "negative pin"),
            Port::input("v", "commanded voltage [V]"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["commanded voltage"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![two_port::flow_through()]
    }
    fn views(&self) -> Vec<View> {
        vec![View::new("i", "A", "current from p to n through the source (= p.i = −n.i)", P.through())]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = two_port::drop(e) - e.signal(V);
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        vec![UnitRule::is(V.port(), UnitRule::dim_of("V"))]
    }
}

/// Signal-controlled voltage source.
pub static SIGNAL_VOLTAGE_SOURCE: ComponentType = ComponentType {
    name: "SignalVoltageSource",
    domain: "electrical",
    summary: "ideal voltage source following an input signal",
    doc: SignalVoltageSource::LAW,
    params: &[],
    build: |_| Ok(Box::new(SignalVoltageSource) as Box<dyn Model>),
};
