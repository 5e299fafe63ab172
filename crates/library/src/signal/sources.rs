//! Sources of signals: a constant, a step and an input set from outside (the time tables are in
//! [`super::table`]).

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

/// A signal driven from outside the model: the netlist's `inputs` (an FMU's input, a caller's
/// setpoint). It holds its value, `start` until [`Component::set_input`] changes it between
/// steps. Its row is opaque to the compiler ([`Component::opaque`]): `y` stays one of IDA's
/// unknowns and `y − value = 0` one of its rows, so that a new value is seen at the next
/// evaluation, without recompiling.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The value it holds now (SI).
    pub value: f64,
}

impl Input {
    /// The equation in words.
    pub const LAW: &'static str = "y = start, until changed from outside";
}

impl Component for Input {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the input's value")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["input value"]
    }
    fn starts(&self) -> Vec<Start> {
        // A guess, as for `Constant`.
        vec![Start::guess(Y, self.value)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - self.value;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["start"])
    }
    fn opaque(&self) -> bool {
        true
    }
    fn set_input(&mut self, value: f64) -> bool {
        self.value = value;
        true
    }
}

/// Input.
pub static INPUT: ComponentType = ComponentType {
    name: "Input",
    domain: "signal",
    summary: "signal set from outside (the netlist's `inputs`; an FMU input)",
    doc: Input::LAW,
    params: &[ParamSpec::with_default(
        "start",
        "any",
        0.0,
        Check::Finite,
        "value held until set from outside (SI); its unit, if given, is the signal's",
    )],
    build: |p| Ok(Box::new(Input { value: p.get("start") }) as Box<dyn Model>),
};
