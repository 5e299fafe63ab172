//! Symmetric double-acting cylinder with compressible chambers, cross-piston leakage and elastic
//! end stops.

use super::volume::inverse_bulk_modulus;
use crate::partial::Toggle;
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Direction, Domain, Eval, Limit, Model, Port, Scalar, Start, Var,
};

kirchhoff_model::parameters! {
    /// Paper eqs. 6–7 with end stops: two compressible chambers on either side of the piston, a
    /// leakage across it, and the rod pushing its flange towards +x.
    ///
    /// End stops are elastic and unilateral. At the upper stop, with penetration `d = x − x_max`, the
    /// stop force `F = k_s·d + c_s·v` opposes the rod while in contact; contact begins when `d` rises
    /// through 0 and ends when `k_s·d + c_s·v` falls through 0 (the stop cannot pull). The lower stop is
    /// the mirror image. Each stop is a mode and one surface whose definition follows the mode.
    ///
    /// With entrained air (`air_fraction` > 0) each chamber's `bulk_modulus` is the effective one of
    /// `Volume`, falling at low pressure.
    law: "(v1 + area·x)/bulk_modulus·d(a.p)/dt = a.q − area·v − k_leak·(a.p − b.p); (v2 − area·x)/bulk_modulus·d(b.p)/dt = b.q + area·v + k_leak·(a.p − b.p); the rod pushes its flange with area·(a.p − b.p) − F_stop; dx/dt = v; F_stop = stop_stiffness·(x − x_max) + stop_damping·v in upper contact, mirrored at x_min";
    pub struct Cylinder {
        area: "m^2", Check::Positive, "piston active area";
        v1: "m^3", Check::Positive, "chamber 1 volume at x = 0";
        v2: "m^3", Check::Positive, "chamber 2 volume at x = 0";
        bulk_modulus: "Pa", Check::Positive, "oil bulk modulus";
        k_leak: "m^3/(s*Pa)", Check::NonNegative, "cross-piston leakage coefficient", default 0.0;
        x_min: "m", Check::Finite, "lower end of stroke", default -0.1;
        x_max: "m", Check::Finite, "upper end of stroke", default 0.1;
        stop_stiffness: "N/m", Check::Positive, "end-stop stiffness", default 1e8;
        stop_damping: "N*s/m", Check::NonNegative, "end-stop damping", default 1e4;
        x0: "m", Check::Finite, "initial position", default 0.0;
        p1_0: "Pa", Check::Positive, "initial pressure in chamber 1", default 1e5;
        p2_0: "Pa", Check::Positive, "initial pressure in chamber 2", default 1e5;
        air_fraction: "1", Check::Range(0.0, 0.5), "entrained free-air volume fraction at p_atm (0: none; see Volume)", default 0.0;
        polytropic: "1", Check::Range(1.0, 1.4), "polytropic exponent of the air", default 1.0;
        p_atm: "Pa", Check::Positive, "pressure at which air_fraction is given", default 1e5;
    }
}

kirchhoff_model::slots! {
    physical A, B, ROD;
    var X, V;
}
/// Mode and surface of the upper stop.
const UPPER: usize = 0;
/// Mode and surface of the lower stop.
const LOWER: usize = 1;
const UPPER_STOP: Toggle = Toggle::on_off("upper stop contact", "upper stop release");
const LOWER_STOP: Toggle = Toggle::on_off("lower stop contact", "lower stop release");

impl Cylinder {
    /// Stop force pushing the rod towards −x (upper stop) or +x (lower stop), as in the current modes.
    fn stop_force<S: Scalar>(&self, e: &Eval<S>) -> S {
        let (x, v) = (e.var(X), e.var(V));
        let mut f = S::cst(0.0);
        if e.mode(UPPER) == 1 {
            f += (x - self.x_max) * self.stop_stiffness + v * self.stop_damping;
        }
        if e.mode(LOWER) == 1 {
            f -= (-x + self.x_min) * self.stop_stiffness - v * self.stop_damping;
        }
        f
    }
}

impl Component for Cylinder {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("a", Domain::Hydraulic, "chamber 1 (pressure pushes towards +x)"),
            Port::physical("b", Domain::Hydraulic, "chamber 2 (pressure pushes towards −x)"),
            Port::physical("rod", Domain::Translational, "rod flange"),
        ]
    }
    fn variables(&self) -> Vec<Var> {
        vec![Var::new("x", "m", "piston position"), Var::new("v", "m/s", "piston velocity")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["chamber 1 volume balance", "chamber 2 volume balance", "rod force", "kinematics"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::equal(V, ROD.across())]
    }
    fn starts(&self) -> Vec<Start> {
        vec![
            Start::fixed(A.across(), self.p1_0),
            Start::fixed(B.across(), self.p2_0),
            Start::fixed(X, self.x0),
        ]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let (x, v) = (e.var(X), e.var(V));
        let (p1, p2) = (e.across(A), e.across(B));
        let leak = (p1 - p2) * self.k_leak;
        if self.air_fraction == 0.0 {
            r[0] = e.der_across(A) * ((x * self.area + self.v1) / self.bulk_modulus)
                - (e.through(A) - v * self.area - leak);
            r[1] = e.der_across(B) * ((-x * self.area + self.v2) / self.bulk_modulus)
                - (e.through(B) + v * self.area + leak);
        } else {
            let inv = |p: S| {
                inverse_bulk_modulus(p, self.bulk_modulus, self.air_fraction, self.polytropic, self.p_atm)
            };
            r[0] = e.der_across(A) * ((x * self.area + self.v1) * inv(p1))
                - (e.through(A) - v * self.area - leak);
            r[1] = e.der_across(B) * ((-x * self.area + self.v2) * inv(p2))
                - (e.through(B) + v * self.area + leak);
        }
        // Force into the cylinder at the rod = −(force the rod exerts on its flange).
        r[2] = e.through(ROD) + (p1 - p2) * self.area - self.stop_force(e);
        r[3] = e.der(X) - v;
    }
    fn n_modes(&self) -> usize {
        2
    }
    fn mode_text(&self, m: usize, value: i32) -> Option<String> {
        let stop = if m == UPPER { "upper stop" } else { "lower stop" };
        Some(format!("{} the {stop}", if value == 1 { "on" } else { "off" }))
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        let x = e.var(X);
        modes[UPPER] = i32::from(x > self.x_max);
        modes[LOWER] = i32::from(x < self.x_min);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec![
            "upper stop",
            "lower stop",
            "chamber 1 volume (v1 + area·x)",
            "chamber 2 volume (v2 − area·x)",
            "chamber 1 pressure (a.p)",
            "chamber 2 pressure (b.p)",
        ]
    }
    fn modes_follow_sides(&self) -> bool {
        // In contact the stop's surface is its force, free it is the penetration: right after a
        // release the penetration is still positive, which is no reason to touch again.
        false
    }
    fn limit(&self, s: usize) -> Option<Limit> {
        match s {
            2 | 3 => Some(Limit::Hard),
            4 | 5 => Some(Limit::Pressure),
            _ => None,
        }
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        let (x, v) = (e.var(X), e.var(V));
        // Free: penetration (contact when it rises through 0). In contact: the compressive force
        // (contact ends when it falls through 0).
        let du = x - self.x_max;
        g[UPPER] = if e.mode(UPPER) == 1 { du * self.stop_stiffness + v * self.stop_damping } else { du };
        let dl = -(x - self.x_min);
        g[LOWER] = if e.mode(LOWER) == 1 { dl * self.stop_stiffness - v * self.stop_damping } else { dl };
        // Limits of the chambers' physics: a volume reaching zero (the piston pushed through a stop
        // that is too soft), an absolute pressure going negative.
        g[2] = x * self.area + self.v1;
        g[3] = -x * self.area + self.v2;
        g[4] = e.across(A);
        g[5] = e.across(B);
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
            LOWER => LOWER_STOP.switch(dir, &mut modes[s]),
            _ => None,
        }
    }
}

/// Cylinder.
pub static CYLINDER: ComponentType = ComponentType {
    name: "Cylinder",
    domain: "hydraulic",
    summary:
        "symmetric double-acting cylinder: compressible chambers, cross-piston leakage, elastic end stops",
    doc: Cylinder::LAW,
    params: Cylinder::PARAMS,
    build: |p| {
        let c = Cylinder::from_params(p);
        if c.x_min >= c.x_max {
            return Err(format!("x_min ({}) must be below x_max ({})", c.x_min, c.x_max));
        }
        if c.v1 + c.area * c.x_min <= 0.0 || c.v2 - c.area * c.x_max <= 0.0 {
            return Err("a chamber volume would vanish within the stroke: v1 + area·x_min and v2 − area·x_max must be > 0".into());
        }
        Ok(Box::new(c) as Box<dyn Model>)
    },
};
