//! Elastic end stop between two flanges: free inside `[x_min, x_max]`, a spring and damper in
//! contact beyond either edge; contact and release are events located by IDA's root finding.

use super::{force_through, two_flanges, TRANSLATIONAL};
use crate::partial::two_port::{A, B};
use crate::partial::Toggle;
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Direction, Eval, Model, Port, Scalar, Start, Var,
};

kirchhoff_model::slots! {
    after B;
    var GAP;
}

const UPPER: usize = 0;
const LOWER: usize = 1;
const UPPER_STOP: Toggle = Toggle::on_off("upper contact", "upper release");
const LOWER_STOP: Toggle = Toggle::on_off("lower contact", "lower release");

kirchhoff_model::parameters! {
    /// Elastic end stop on the relative position `s` of flange `b` to flange `a`.
    law: "ds/dt = b.v − a.v, s(0) = s0; b.f = −a.f = stiffness·(s − x_max) + damping·(b.v − a.v) in upper contact, stiffness·(s − x_min) + damping·(b.v − a.v) in lower contact, 0 when free. Contact begins when the penetration (s − x_max; x_min − s) rises through 0, ends when the compressive contact force falls through 0: the stop never pulls";
    pub struct EndStop {
        x_max: "m", Check::Finite, "upper edge of the free travel";
        x_min: "m", Check::Finite, "lower edge of the free travel";
        stiffness: "N/m", Check::Positive, "contact stiffness";
        damping: "N*s/m", Check::NonNegative, "contact damping";
        s0: "m", Check::Finite, "initial relative position", default 0.0;
    }
}

impl EndStop {
    /// The compressive contact force of each stop (positive while pushing).
    fn contact<S: Scalar>(&self, e: &Eval<S>) -> (S, S) {
        let (s, v) = (e.var(GAP), e.across(B) - e.across(A));
        let upper = (s - self.x_max) * self.stiffness + v * self.damping;
        let lower = -((s - self.x_min) * self.stiffness + v * self.damping);
        (upper, lower)
    }
}

impl Component for EndStop {
    fn ports(&self) -> Vec<Port> {
        two_flanges(TRANSLATIONAL)
    }
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("s", "m", "relative position b − a")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["contact force", "relative kinematics"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![force_through()]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(GAP, self.s0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (upper, lower) = self.contact(e);
        let mut f = e.through(B);
        if e.mode(UPPER) == 1 {
            f -= upper;
        }
        if e.mode(LOWER) == 1 {
            f += lower;
        }
        r[0] = f;
        r[1] = e.der(GAP) - (e.across(B) - e.across(A));
    }
    fn n_modes(&self) -> usize {
        2
    }
    fn mode_text(&self, m: usize, value: i32) -> Option<String> {
        let stop = if m == UPPER { "upper stop" } else { "lower stop" };
        Some(format!("{} the {stop}", if value == 1 { "on" } else { "off" }))
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        let s = e.var(GAP);
        modes[UPPER] = i32::from(s > self.x_max);
        modes[LOWER] = i32::from(s < self.x_min);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["upper stop", "lower stop"]
    }
    fn modes_follow_sides(&self) -> bool {
        // In contact the surface is the force, free it is the penetration: right after a release
        // the penetration is still positive, which is no reason to touch again.
        false
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        let (upper, lower) = self.contact(e);
        let s = e.var(GAP);
        g[UPPER] = if e.mode(UPPER) == 1 { upper } else { s - self.x_max };
        g[LOWER] = if e.mode(LOWER) == 1 { lower } else { -(s - self.x_min) };
    }
    fn on_surface(
        &self,
        s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        match s {
            UPPER => UPPER_STOP.switch(dir, &mut modes[s]),
            _ => LOWER_STOP.switch(dir, &mut modes[s]),
        }
    }
}

/// EndStop.
pub static END_STOP: ComponentType = ComponentType {
    name: "EndStop",
    domain: "translational",
    summary: "elastic end stop between two flanges (contact and release event-located)",
    doc: EndStop::LAW,
    params: EndStop::PARAMS,
    build: |p| {
        let s = EndStop::from_params(p);
        if s.x_min >= s.x_max {
            return Err(format!("x_min ({}) must be below x_max ({})", s.x_min, s.x_max));
        }
        Ok(Box::new(s) as Box<dyn Model>)
    },
};
