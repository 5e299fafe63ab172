//! Sources of signals: a constant and a step (the time tables are in [`super::table`]).

use crate::partial::step::{step_modes, StepValue};
use kirchhoff_model::{
    Check, Component, ComponentType, Eval, Model, ParamSpec, Params, Port, Scalar, Start, UnitRule,
};

kirchhoff_model::slots! {
    signal Y;
}

kirchhoff_model::parameters! {
    /// Constant signal.
    law: "y = k";
    pub struct Constant {
        k: "any", Check::Finite, "value (SI)";
    }
}

impl Component for Constant {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the constant")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["constant output"]
    }
    fn starts(&self) -> Vec<Start> {
        // A guess, not an initial condition: blocks that choose their mode from their inputs'
        // values before the consistent initialisation (Max, Min, DeadZone) then see the constant.
        vec![Start::guess(Y, self.k)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - self.k;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["k"])
    }
}

/// Constant.
pub static CONSTANT: ComponentType = ComponentType {
    name: "Constant",
    domain: "signal",
    summary: "constant signal",
    doc: Constant::LAW,
    params: Constant::PARAMS,
    build: |p| Ok(Box::new(Constant::from_params(p)) as Box<dyn Model>),
};

kirchhoff_model::with_law! {
    /// Step signal: the step is a time event, hit exactly.
    law: "y = before for t < time, after from time on";
    pub struct Step {
        step: StepValue,
    }
}

impl Component for Step {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the step signal")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["step output"]
    }
    fn starts(&self) -> Vec<Start> {
        // A guess, as for `Constant`.
        vec![Start::guess(Y, self.step.before)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - self.step.value::<S>(e.mode(0));
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["before", "after"])
    }
    step_modes!();
}

/// Step.
pub static STEP: ComponentType = ComponentType {
    name: "Step",
    domain: "signal",
    summary: "step signal",
    doc: Step::LAW,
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
