//! Control blocks: a first-order lag, a PID controller with output limits and anti-windup, and a
//! rate limiter. The limits are [`Band`] edges: event-located kinks, smooth within each mode.

use super::band::{Band, ABOVE, BELOW};
use kirchhoff_model::{
    Check, Component, ComponentType, Direction, Eval, Model, ParamSpec, Params, Port, Scalar, Start,
    UnitRule, Var,
};

kirchhoff_model::slots! {
    signal U, Y;
    var V1, V2, V3;
}

kirchhoff_model::parameters! {
    /// First-order lag; the output is the state.
    law: "t·dy/dt + y = k·u; y(0) = y0";
    pub struct FirstOrder {
        k: "any", Check::Finite, "static gain (SI)", default 1.0;
        t: "s", Check::Positive, "time constant";
        y0: "any", Check::Finite, "initial output (SI)", default 0.0;
    }
}

impl Component for FirstOrder {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "lagged output")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["first-order lag"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(Y, self.y0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.dsignal(Y) * self.t + e.signal(Y) - e.signal(U) * self.k;
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        let mut r: Vec<UnitRule> =
            UnitRule::scaled(Y.port(), U.port(), p.factor_dim("k", 0)).into_iter().collect();
        r.extend(p.dim("y0", 0).map(|d| UnitRule::is(Y.port(), d)));
        r
    }
}

/// FirstOrder.
pub static FIRST_ORDER: ComponentType = ComponentType {
    name: "FirstOrder",
    domain: "signal",
    summary: "first-order lag: t·dy/dt + y = k·u",
    doc: FirstOrder::LAW,
    params: FirstOrder::PARAMS,
    build: |p| Ok(Box::new(FirstOrder::from_params(p)) as Box<dyn Model>),
};

/// The mode plumbing of a block whose one mode is where its own variable `$v` is in `self.band`.
macro_rules! var_band_modes {
    ($v:expr, $texts:expr) => {
        fn n_modes(&self) -> usize {
            1
        }
        fn mode_values(&self, _m: usize) -> Vec<i32> {
            Band::mode_values()
        }
        fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
            let t: [&str; 3] = $texts;
            Some(t[value.clamp(0, 2) as usize].into())
        }
        fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
            modes[0] = self.band.mode_of(e.var($v));
        }
        fn surfaces(&self) -> Vec<&'static str> {
            vec!["upper limit", "lower limit"]
        }
        fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
            self.band.surfaces(e.var($v), g);
        }
        fn on_surface(
            &self,
            s: usize,
            dir: Direction,
            _e: &Eval<f64>,
            modes: &mut [i32],
        ) -> Option<&'static str> {
            let (new, k) = Band::switch(s, dir, modes[0])?;
            modes[0] = new;
            Some(["limit upper", "leave upper", "limit lower", "leave lower"][k])
        }
    };
}

/// The law of [`Pid`], shown by `components PID`.
pub const PID_LAW: &str = "u: the control error; dz/dt = (u − z)/td, z(0) = 0 (derivative filter); \
v = kp·u + i + kd·(u − z)/td (unlimited output); y = min(max(v, min), max), the limits event-located; \
di/dt = ki·u + (y − v)/tt, i(0) = 0: anti-windup through back-calculation, inactive between the limits; \
tt = 0 chooses sqrt(Ti·Td) with Ti = kp/ki, Td = kd/kp when kp, ki, kd > 0, else Ti when kp, ki > 0, else 1 second. \
Variables: i (integral part), z (filter state), v (unlimited output).";

/// PID controller on the error `u` with a filtered derivative, output limits and back-calculation
/// anti-windup (see [`PID_LAW`]).
#[derive(Debug)]
pub struct Pid {
    kp: f64,
    ki: f64,
    kd: f64,
    td: f64,
    tt: f64,
    band: Band,
}

impl Component for Pid {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "control error (setpoint − measurement)"), Port::output("y", "limited output")]
    }
    fn variables(&self) -> Vec<Var> {
        vec![
            Var::new("i", "any", "integral part"),
            Var::new("z", "any", "derivative filter state"),
            Var::new("v", "any", "unlimited output"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["integral with back-calculation", "derivative filter", "unlimited output", "output limits"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(V1, 0.0), Start::fixed(V2, 0.0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (u, y, v) = (e.signal(U), e.signal(Y), e.var(V3));
        r[0] = e.der(V1) - u * self.ki - (y - v) * (1.0 / self.tt);
        r[1] = e.der(V2) * self.td - u + e.var(V2);
        r[2] = v - u * self.kp - e.var(V1) - (u - e.var(V2)) * (self.kd / self.td);
        r[3] = match e.mode(0) {
            ABOVE => y - self.band.hi,
            BELOW => y - self.band.lo,
            _ => y - v,
        };
    }
    var_band_modes!(V3, ["between the limits", "at max", "at min"]);
}

fn build_pid(p: &Params) -> Result<Box<dyn Model>, String> {
    let (kp, ki, kd, td, tt) = (p.get("kp"), p.get("ki"), p.get("kd"), p.get("td"), p.get("tt"));
    let tt = match tt {
        t if t > 0.0 => t,
        _ if kp > 0.0 && ki > 0.0 && kd > 0.0 => (kp / ki * kd / kp).sqrt(),
        _ if kp > 0.0 && ki > 0.0 => kp / ki,
        _ => 1.0,
    };
    Ok(Box::new(Pid { kp, ki, kd, td, tt, band: Band::from_params(p)? }))
}

/// PID.
pub static PID: ComponentType = ComponentType {
    name: "PID",
    domain: "signal",
    summary: "PID controller: filtered derivative, output limits, back-calculation anti-windup",
    doc: PID_LAW,
    params: &[
        ParamSpec::with_default("kp", "any", 1.0, Check::Finite, "proportional gain (SI)"),
        ParamSpec::with_default("ki", "any", 0.0, Check::NonNegative, "integral gain [1/s] (SI)"),
        ParamSpec::with_default("kd", "any", 0.0, Check::NonNegative, "derivative gain [s] (SI)"),
        ParamSpec::with_default("td", "s", 0.01, Check::Positive, "derivative filter time constant"),
        ParamSpec::required("max", "any", Check::Finite, "upper output limit (SI)"),
        ParamSpec::required("min", "any", Check::Finite, "lower output limit (SI)"),
        ParamSpec::with_default(
            "tt",
            "s",
            0.0,
            Check::NonNegative,
            "anti-windup tracking time (0: automatic)",
        ),
    ],
    build: build_pid,
};

/// The law of [`RateLimiter`], shown by `components RateLimiter`.
pub const RATE_LAW: &str = "dy/dt = min(max(r, −falling), rising), r = (u − y)/td (the unlimited rate), y(0) = y0: \
between the limits y follows u with time constant td, at the limits it moves with the limiting slope; the limits event-located.";

/// Rate limiter: y follows u with slope limits (see [`RATE_LAW`]).
#[derive(Debug)]
pub struct RateLimiter {
    td: f64,
    y0: f64,
    band: Band,
}

impl Component for RateLimiter {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "rate-limited output")]
    }
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("r", "any", "unlimited rate (u − y)/td")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["unlimited rate", "limited rate"]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(Y, self.y0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let rate = e.var(V1);
        r[0] = rate * self.td - e.signal(U) + e.signal(Y);
        r[1] = e.dsignal(Y)
            - match e.mode(0) {
                ABOVE => S::cst(self.band.hi),
                BELOW => S::cst(self.band.lo),
                _ => rate,
            };
    }
    fn unit_rules(&self, p: &Params) -> Vec<UnitRule> {
        let mut r = vec![UnitRule::same(Y.port(), U.port())];
        r.extend(p.dim("y0", 0).map(|d| UnitRule::is(Y.port(), d)));
        r
    }
    var_band_modes!(V1, ["following", "rising at the limit", "falling at the limit"]);
}

/// RateLimiter.
pub static RATE_LIMITER: ComponentType = ComponentType {
    name: "RateLimiter",
    domain: "signal",
    summary: "slew-rate limiter (event-located limits)",
    doc: RATE_LAW,
    params: &[
        ParamSpec::required("rising", "any", Check::Positive, "largest rising slope [unit/s] (SI)"),
        ParamSpec::required(
            "falling",
            "any",
            Check::Positive,
            "largest falling slope, a magnitude [unit/s] (SI)",
        ),
        ParamSpec::with_default("td", "s", 1e-3, Check::Positive, "tracking lag between the limits"),
        ParamSpec::with_default("y0", "any", 0.0, Check::Finite, "initial output (SI)"),
    ],
    build: |p| {
        Ok(Box::new(RateLimiter {
            td: p.get("td"),
            y0: p.get("y0"),
            band: Band { lo: -p.get("falling"), hi: p.get("rising") },
        }) as Box<dyn Model>)
    },
};
