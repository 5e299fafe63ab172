//! Electrical components. Pins carry voltage `v` [V] and current `i` [A], positive into the pin.

pub mod motor;
pub mod signal_voltage;

use crate::partial::two_port::{self, A as P, B as N};
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Params, Port, Scalar, Start, Var,
    View,
};

/// The two pins `p` and `n` of a two-pin component ([`two_port`]).
fn two_pins() -> Vec<Port> {
    two_port::ports(Domain::Electrical, ("p", "positive pin"), ("n", "negative pin"))
}

/// `i`, the current from `p` to `n` through a two-pin component: another name for `p.i`.
fn current_view() -> View {
    View::new("i", "A", "current from p to n through the component (= p.i = −n.i)", P.through())
}

/// The two-pin plumbing (the electrical `OnePort`): pins `p` and `n`, the current entering `p`
/// leaves through `n`, and `i` names it.
macro_rules! two_pin {
    () => {
        fn ports(&self) -> Vec<Port> {
            two_pins()
        }
        fn aliases(&self) -> Vec<Alias> {
            vec![two_port::flow_through()]
        }
        fn views(&self) -> Vec<View> {
            vec![current_view()]
        }
    };
}

/// Ground: `p.v = 0`. Every circuit needs one.
pub struct Ground;

impl Component for Ground {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("p", Domain::Electrical, "ground pin")]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::constant(P.across(), 0.0)]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

/// Ground reference.
pub static GROUND: ComponentType = ComponentType {
    name: "Ground",
    domain: "electrical",
    summary: "zero potential reference",
    doc: "p.v = 0",
    params: &[],
    build: |_| Ok(Box::new(Ground) as Box<dyn Model>),
};

/// Ideal resistor: `p.v − n.v = R·i`.
pub struct Resistor {
    r: f64,
}

impl Component for Resistor {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["Ohm's law"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = two_port::drop(e) - e.through(P) * self.r;
    }
}

/// Resistor.
pub static RESISTOR: ComponentType = ComponentType {
    name: "Resistor",
    domain: "electrical",
    summary: "ideal linear resistor",
    doc: "p.v − n.v = r·i; i = p.i = −n.i",
    params: &[ParamSpec::required("r", "Ohm", Check::Positive, "resistance")],
    build: |p| Ok(Box::new(Resistor { r: p.get("r") }) as Box<dyn Model>),
};

/// Ideal capacitor: `C·dv/dt = i`, `v = p.v − n.v`.
pub struct Capacitor {
    c: f64,
    v0: f64,
}

kirchhoff_model::slots! {
    after N;
    var V;
}

impl Component for Capacitor {
    two_pin!();
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("v", "V", "voltage p.v − n.v")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["voltage across", "charge balance"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(V, self.v0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.var(V) - two_port::drop(e);
        r[1] = e.der(V) * self.c - e.through(P);
    }
}

/// Capacitor.
pub static CAPACITOR: ComponentType = ComponentType {
    name: "Capacitor",
    domain: "electrical",
    summary: "ideal capacitor",
    doc: "c·dv/dt = i; v = p.v − n.v; i = p.i = −n.i; v(0) = v0",
    params: &[
        ParamSpec::required("c", "F", Check::Positive, "capacitance"),
        ParamSpec::with_default("v0", "V", 0.0, Check::Finite, "initial voltage"),
    ],
    build: |p| Ok(Box::new(Capacitor { c: p.get("c"), v0: p.get("v0") }) as Box<dyn Model>),
};

/// Ideal inductor: `L·di/dt = p.v − n.v`.
pub struct Inductor {
    l: f64,
    i0: f64,
}

impl Component for Inductor {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["flux balance"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(P.through(), self.i0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der_through(P) * self.l - two_port::drop(e);
    }
}

/// Inductor.
pub static INDUCTOR: ComponentType = ComponentType {
    name: "Inductor",
    domain: "electrical",
    summary: "ideal inductor",
    doc: "l·di/dt = p.v − n.v; i = p.i = −n.i; i(0) = i0",
    params: &[
        ParamSpec::required("l", "H", Check::Positive, "inductance"),
        ParamSpec::with_default("i0", "A", 0.0, Check::Finite, "initial current"),
    ],
    build: |p| Ok(Box::new(Inductor { l: p.get("l"), i0: p.get("i0") }) as Box<dyn Model>),
};

/// The mode plumbing of a component whose one mode is the [`StepValue`] in `self.step`: mode 0
/// before the step, 1 from it on, switched by the step's time event.
macro_rules! step_modes {
    () => {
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
    };
}
pub(crate) use step_modes;

/// A source value that steps from `before` to `after` at `step_time` (a time event, hit exactly).
#[derive(Clone, Copy, Debug)]
pub struct StepValue {
    /// Value before the step.
    pub before: f64,
    /// Value from the step on.
    pub after: f64,
    /// Time of the step [s].
    pub time: f64,
}

impl StepValue {
    /// From parameters `name`, `name_before`... given as (after, before, time).
    pub fn value<S: Scalar>(&self, mode: i32) -> S {
        S::cst(if mode == 0 { self.before } else { self.after })
    }
    /// Mode at time `t`.
    pub fn mode_at(&self, t: f64) -> i32 {
        i32::from(t >= self.time)
    }
}

/// Voltage source, constant or stepped: `p.v − n.v = v(t)`.
pub struct VoltageSource {
    step: StepValue,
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
    doc: "p.v − n.v = v_before for t < step_time, v from step_time on; i = p.i = −n.i",
    params: &[
        ParamSpec::required("v", "V", Check::Finite, "voltage (from step_time on)"),
        ParamSpec::with_default("v_before", "V", 0.0, Check::Finite, "voltage before step_time"),
        ParamSpec::with_default("step_time", "s", 0.0, Check::Finite, "time of the step"),
    ],
    build: |p| Ok(Box::new(VoltageSource { step: step_params(p, "v") }) as Box<dyn Model>),
};

/// Current source, constant or stepped: the current `i(t)` flows from `p` to `n` through the source.
pub struct CurrentSource {
    step: StepValue,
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
    doc:
        "p.i = i(t) (flowing from p to n through the source): i_before for t < step_time, i from step_time on",
    params: &[
        ParamSpec::required("i", "A", Check::Finite, "current (from step_time on)"),
        ParamSpec::with_default("i_before", "A", 0.0, Check::Finite, "current before step_time"),
        ParamSpec::with_default("step_time", "s", 0.0, Check::Finite, "time of the step"),
    ],
    build: |p| Ok(Box::new(CurrentSource { step: step_params(p, "i") }) as Box<dyn Model>),
};
