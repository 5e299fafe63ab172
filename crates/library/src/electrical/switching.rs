//! Switching two-pins: a diode that turns on at its forward voltage and a switch driven by a
//! signal. Each is a resistance in one mode and a conductance in the other; the switching is an
//! event located by IDA's root finding.

use super::two_pin;
use crate::partial::two_port::{self, A as P, B as N};
use crate::partial::Toggle;
use kirchhoff_model::{Check, Component, ComponentType, Direction, Eval, Model, Port, Scalar};

/// On (1) above the surface, off (0) below.
const DIODE: Toggle = Toggle::on_off("on", "off");
const ON: i32 = 1;

kirchhoff_model::parameters! {
    /// Piecewise-linear diode, continuous at the knee `v = v_forward`.
    law: "i = p.i = −n.i; blocking (p.v − n.v < v_forward): i = g_off·(p.v − n.v); conducting: i = g_off·v_forward + (p.v − n.v − v_forward)/r_on; conducts when p.v − n.v − v_forward rises through 0, blocks when it falls through 0";
    pub struct Diode {
        r_on: "Ohm", Check::Positive, "resistance when conducting", default 1e-3;
        g_off: "S", Check::NonNegative, "conductance when blocking", default 1e-5;
        v_forward: "V", Check::NonNegative, "forward (knee) voltage", default 0.0;
    }
}

impl Component for Diode {
    two_pin!();
    fn equations(&self) -> Vec<&'static str> {
        vec!["diode law"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let v = two_port::drop(e);
        r[0] = if e.mode(0) == ON {
            // Written as a voltage (times r_on): with r_on small the current form is ill-scaled.
            (e.through(P) - self.g_off * self.v_forward) * self.r_on - (v - self.v_forward)
        } else {
            e.through(P) - v * self.g_off
        };
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
        Some(if value == ON { "conducting" } else { "blocking" }.into())
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = DIODE.mode_of(two_port::drop(e) - self.v_forward);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["knee (v − v_forward)"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = two_port::drop(e) - self.v_forward;
    }
    fn on_surface(
        &self,
        _s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        DIODE.switch(dir, &mut modes[0])
    }
}

/// Diode.
pub static DIODE_TYPE: ComponentType = ComponentType {
    name: "Diode",
    domain: "electrical",
    summary: "piecewise-linear diode: r_on conducting, g_off blocking, knee at v_forward (event-located)",
    doc: Diode::LAW,
    params: Diode::PARAMS,
    build: |p| Ok(Box::new(Diode::from_params(p)) as Box<dyn Model>),
};

kirchhoff_model::slots! {
    after N;
    signal CONTROL;
}

/// Closed (1) when the control rises above the threshold, open (0) when it falls below.
const SWITCH: Toggle = Toggle::on_off("close", "open");
const THRESHOLD: f64 = 0.5;

kirchhoff_model::parameters! {
    /// Switch driven by a signal.
    law: "i = p.i = −n.i; closed (control > 0.5): p.v − n.v = r_on·i; open: i = g_off·(p.v − n.v); closes when control − 0.5 rises through 0, opens when it falls through 0";
    pub struct Switch {
        r_on: "Ohm", Check::Positive, "resistance when closed", default 1e-3;
        g_off: "S", Check::NonNegative, "conductance when open", default 1e-5;
    }
}

impl Component for Switch {
    fn ports(&self) -> Vec<Port> {
        let mut p = super::two_pins();
        p.push(Port::input("control", "closed while > 0.5"));
        p
    }
    fn aliases(&self) -> Vec<kirchhoff_model::Alias> {
        vec![two_port::flow_through()]
    }
    fn views(&self) -> Vec<kirchhoff_model::View> {
        vec![super::current_view()]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["switch law"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let v = two_port::drop(e);
        r[0] = if e.mode(0) == ON { v - e.through(P) * self.r_on } else { e.through(P) - v * self.g_off };
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
        Some(if value == ON { "closed" } else { "open" }.into())
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = SWITCH.mode_of(e.signal(CONTROL) - THRESHOLD);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["control − 0.5"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        g[0] = e.signal(CONTROL) - THRESHOLD;
    }
    fn on_surface(
        &self,
        _s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        SWITCH.switch(dir, &mut modes[0])
    }
}

/// Switch.
pub static SWITCH_TYPE: ComponentType = ComponentType {
    name: "Switch",
    domain: "electrical",
    summary: "switch closed while its control signal is above 0.5 (r_on closed, g_off open; event-located)",
    doc: Switch::LAW,
    params: Switch::PARAMS,
    build: |p| Ok(Box::new(Switch::from_params(p)) as Box<dyn Model>),
};
