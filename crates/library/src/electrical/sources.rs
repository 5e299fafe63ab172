//! Ideal voltage and current sources, constant or stepped.

use super::two_pin;
use crate::partial::step::{step_modes, StepValue};
use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Params, Scalar};

kirchhoff_model::with_law! {
    /// Voltage source, constant or stepped.
    law: "p.v − n.v = v_before for t < step_time, v from step_time on; i = p.i = −n.i";
    pub struct VoltageSource {
        step: StepValue,
    }
}

impl Component for VoltageSource {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["source voltage"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = two_port::drop(e) - self.step.value::<S>(e.mode(0));
    }
    step_modes!();
}

fn step_params(p: &Params, unit_name: &str) -> StepValue {
    StepValue {
        after: p.get(unit_name),
        before: p.get(&format!("{unit_name}_before")),
        time: p.get("step_time"),
    }
}

/// Voltage source.
pub static VOLTAGE_SOURCE: ComponentType = ComponentType {
    name: "VoltageSource",
    domain: "electrical",
    summary: "constant or step voltage source",
    doc: VoltageSource::LAW,
    params: &[
        ParamSpec::required("v", "V", Check::Finite, "voltage (from step_time on)"),
        ParamSpec::with_default("v_before", "V", 0.0, Check::Finite, "voltage before step_time"),
        ParamSpec::with_default("step_time", "s", 0.0, Check::Finite, "time of the step"),
    ],
    build: |p| Ok(Box::new(VoltageSource { step: step_params(p, "v") }) as Box<dyn Model>),
};

kirchhoff_model::with_law! {
    /// Current source, constant or stepped.
    law: "p.i = i(t) (flowing from p to n through the source): i_before for t < step_time, i from step_time on";
    pub struct CurrentSource {
        step: StepValue,
    }
}

impl Component for CurrentSource {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["source current"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(P) - self.step.value::<S>(e.mode(0));
    }
    step_modes!();
}

/// Current source.
pub static CURRENT_SOURCE: ComponentType = ComponentType {
    name: "CurrentSource",
    domain: "electrical",
    summary: "constant or step current source",
    doc: CurrentSource::LAW,
    params: &[
        ParamSpec::required("i", "A", Check::Finite, "current (from step_time on)"),
        ParamSpec::with_default("i_before", "A", 0.0, Check::Finite, "current before step_time"),
        ParamSpec::with_default("step_time", "s", 0.0, Check::Finite, "time of the step"),
    ],
    build: |p| Ok(Box::new(CurrentSource { step: step_params(p, "i") }) as Box<dyn Model>),
};
