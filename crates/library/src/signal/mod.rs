//! Causal signal blocks: each output is written by exactly one block.

use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Port, Scalar};

use crate::electrical::StepValue;

pub mod math;
pub mod table;

/// Constant output `y = k`.
pub struct Constant {
    k: f64,
}

impl Component for Constant {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the constant")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["constant output"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(0) - self.k;
    }
}

/// Constant.
pub static CONSTANT: ComponentType = ComponentType {
    name: "Constant",
    domain: "signal",
    summary: "constant signal",
    doc: "y = k",
    params: &[ParamSpec::required("k", "any", Check::Finite, "value (SI)")],
    build: |p| Ok(Box::new(Constant { k: p.get("k") }) as Box<dyn Model>),
};

/// Step output: `before` until `time`, `after` from `time` on (a time event, hit exactly).
pub struct Step {
    step: StepValue,
}

impl Component for Step {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the step signal")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["step output"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(0) - self.step.value::<S>(e.mode(0));
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = self.step.mode_at(e.t);
    }
    fn time_events(&self) -> Vec<f64> {
        vec![self.step.time]
    }
    fn on_time_event(&self, _k: usize, modes: &mut [i32]) -> &'static str {
        modes[0] = 1;
        "step"
    }
}

/// Step.
pub static STEP: ComponentType = ComponentType {
    name: "Step",
    domain: "signal",
    summary: "step signal",
    doc: "y = before for t < time, after from time on",
    params: &[
        ParamSpec::required("after", "any", Check::Finite, "value from `time` on (SI)"),
        ParamSpec::with_default("before", "any", 0.0, Check::Finite, "value before `time` (SI)"),
        ParamSpec::with_default("time", "s", 0.0, Check::Finite, "time of the step"),
    ],
    build: |p| {
        Ok(Box::new(Step {
            step: StepValue { before: p.get("before"), after: p.get("after"), time: p.get("time") },
        }) as Box<dyn Model>)
    },
};
