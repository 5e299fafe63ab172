//! Sources of time-shaped signals: a sine, a ramp and a pulse train. Their corners are time
//! events, hit exactly, so the solver never steps across a kink.

use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, Params, Port, Scalar, Start, UnitRule};
use std::f64::consts::TAU;

kirchhoff_model::slots! {
    signal Y;
}

kirchhoff_model::parameters! {
    /// Sine wave.
    law: "y = offset + amplitude·sin(2π·frequency·t + phase)";
    pub struct Sine {
        amplitude: "any", Check::Finite, "amplitude (SI)", default 1.0;
        frequency: "Hz", Check::NonNegative, "frequency", default 1.0;
        phase: "rad", Check::Finite, "phase at t = 0", default 0.0;
        offset: "any", Check::Finite, "offset (SI)", default 0.0;
    }
}

impl Sine {
    fn value(&self, t: f64) -> f64 {
        self.offset + self.amplitude * (TAU * self.frequency * t + self.phase).sin()
    }
}

impl Component for Sine {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the sine")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["sine output"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::guess(Y, self.value(0.0))]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - self.value(e.t);
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["amplitude", "offset"])
    }
}

/// Sine.
pub static SINE: ComponentType = ComponentType {
    name: "Sine",
    domain: "signal",
    summary: "sine wave source",
    doc: Sine::LAW,
    params: Sine::PARAMS,
    build: |p| Ok(Box::new(Sine::from_params(p)) as Box<dyn Model>),
};

kirchhoff_model::parameters! {
    /// Ramp: mode 0 before `start`, 1 while rising, 2 after `start + duration` (time events).
    law: "y = offset for t < start; offset + height·(t − start)/duration for start ≤ t < start + duration; offset + height after";
    pub struct Ramp {
        height: "any", Check::Finite, "total rise (SI)", default 1.0;
        duration: "s", Check::Positive, "duration of the rise", default 1.0;
        start: "s", Check::Finite, "start of the rise", default 0.0;
        offset: "any", Check::Finite, "value before the rise (SI)", default 0.0;
    }
}

impl Ramp {
    fn value<S: Scalar>(&self, mode: i32, t: f64) -> S {
        S::cst(match mode {
            0 => self.offset,
            1 => self.offset + self.height * (t - self.start) / self.duration,
            _ => self.offset + self.height,
        })
    }
}

impl Component for Ramp {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the ramp")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["ramp output"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::guess(Y, self.offset)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - self.value::<S>(e.mode(0), e.t);
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["height", "offset"])
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_values(&self, _m: usize) -> Vec<i32> {
        vec![0, 1, 2]
    }
    fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
        Some(["before the ramp", "rising", "after the ramp"][value.clamp(0, 2) as usize].into())
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = i32::from(e.t >= self.start) + i32::from(e.t >= self.start + self.duration);
    }
    fn time_events(&self) -> Vec<f64> {
        vec![self.start, self.start + self.duration]
    }
    fn on_time_event(&self, k: usize, modes: &mut [i32]) -> &'static str {
        modes[0] = k as i32 + 1;
        ["ramp start", "ramp end"][k.min(1)]
    }
}

/// Ramp.
pub static RAMP: ComponentType = ComponentType {
    name: "Ramp",
    domain: "signal",
    summary: "ramp source (time events at its corners)",
    doc: Ramp::LAW,
    params: Ramp::PARAMS,
    build: |p| Ok(Box::new(Ramp::from_params(p)) as Box<dyn Model>),
};

kirchhoff_model::parameters! {
    /// Pulse train: `count` pulses, every edge a time event (mode 1 while high).
    law: "y = amplitude for start + k·period ≤ t < start + k·period + width (k = 0 … count − 1), 0 otherwise";
    pub struct Pulse {
        amplitude: "any", Check::Finite, "value while high (SI)", default 1.0;
        period: "s", Check::Positive, "period", default 1.0;
        width: "s", Check::Positive, "time high in each period (< period)", default 0.5;
        start: "s", Check::Finite, "rising edge of the first pulse", default 0.0;
        count: "1", Check::Range(1.0, 1e5), "number of pulses (its whole part)", default 1000.0;
    }
}

impl Component for Pulse {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "the pulse train")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["pulse output"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::guess(Y, 0.0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(Y) - if e.mode(0) == 1 { self.amplitude } else { 0.0 };
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        UnitRule::values_of(Y.port(), p, &["amplitude"])
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
        Some(if value == 1 { "high" } else { "low" }.into())
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        // Edges at or before t already passed: high after an odd number of them.
        let passed = self.time_events().partition_point(|&te| te <= e.t);
        modes[0] = (passed % 2) as i32;
    }
    fn time_events(&self) -> Vec<f64> {
        (0..self.count as usize)
            .flat_map(|k| {
                let rise = self.start + k as f64 * self.period;
                [rise, rise + self.width]
            })
            .collect()
    }
    fn on_time_event(&self, k: usize, modes: &mut [i32]) -> &'static str {
        modes[0] = i32::from(k % 2 == 0);
        if k % 2 == 0 {
            "rise"
        } else {
            "fall"
        }
    }
}

/// Pulse.
pub static PULSE: ComponentType = ComponentType {
    name: "Pulse",
    domain: "signal",
    summary: "rectangular pulse train (time events at every edge)",
    doc: Pulse::LAW,
    params: Pulse::PARAMS,
    build: |p| {
        let q = Pulse::from_params(p);
        if q.width >= q.period {
            return Err(format!("width ({}) must be below period ({})", q.width, q.period));
        }
        Ok(Box::new(q) as Box<dyn Model>)
    },
};
