//! Symmetric double-acting cylinder with compressible chambers, cross-piston leakage and elastic
//! end stops.

use crate::partial::Toggle;
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Direction, Domain, Eval, Limit, Model, ParamSpec, Port, Scalar,
    Start, Var,
};

/// Paper eqs. 6–7 with end stops, `Δp = a.p − b.p`:
/// `(V1 + A·x)/β·d(a.p)/dt = a.q − A·v − Kleak·Δp`,
/// `(V2 − A·x)/β·d(b.p)/dt = b.q + A·v + Kleak·Δp`,
/// and the rod pushes its flange towards +x with `A·Δp − F_stop`.
///
/// End stops are elastic and unilateral. At the upper stop, with penetration `d = x − x_max`, the
/// stop force `F = k_s·d + c_s·v` opposes the rod while in contact; contact begins when `d` rises
/// through 0 and ends when `k_s·d + c_s·v` falls through 0 (the stop cannot pull). The lower stop is
/// the mirror image. Each stop is a mode and one surface whose definition follows the mode.
pub struct Cylinder {
    area: f64,
    v1: f64,
    v2: f64,
    beta: f64,
    k_leak: f64,
    x_min: f64,
    x_max: f64,
    ks: f64,
    cs: f64,
    x0: f64,
    p1_0: f64,
    p2_0: f64,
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
            f += (x - self.x_max) * self.ks + v * self.cs;
        }
        if e.mode(LOWER) == 1 {
            f -= (-x + self.x_min) * self.ks - v * self.cs;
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
        r[0] =
            e.der_across(A) * ((x * self.area + self.v1) / self.beta) - (e.through(A) - v * self.area - leak);
        r[1] = e.der_across(B) * ((-x * self.area + self.v2) / self.beta)
            - (e.through(B) + v * self.area + leak);
        // Force into the cylinder at the rod = −(force the rod exerts on its flange).
        r[2] = e.through(ROD) + (p1 - p2) * self.area - self.stop_force(e);
        r[3] = e.der(X) - v;
    }
    fn n_modes(&self) -> usize {
        2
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
        g[UPPER] = if e.mode(UPPER) == 1 { du * self.ks + v * self.cs } else { du };
        let dl = -(x - self.x_min);
        g[LOWER] = if e.mode(LOWER) == 1 { dl * self.ks - v * self.cs } else { dl };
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
    summary: "symmetric double-acting cylinder: compressible chambers, cross-piston leakage, elastic end stops",
    doc: "(v1 + area·x)/bulk_modulus·d(a.p)/dt = a.q − area·v − k_leak·(a.p − b.p); (v2 − area·x)/bulk_modulus·d(b.p)/dt = b.q + area·v + k_leak·(a.p − b.p); the rod pushes its flange with area·(a.p − b.p) − F_stop; dx/dt = v; F_stop = stop_stiffness·(x − x_max) + stop_damping·v in upper contact, mirrored at x_min",
    params: &[
        ParamSpec::required("area", "m^2", Check::Positive, "piston active area"),
        ParamSpec::required("v1", "m^3", Check::Positive, "chamber 1 volume at x = 0"),
        ParamSpec::required("v2", "m^3", Check::Positive, "chamber 2 volume at x = 0"),
        ParamSpec::required("bulk_modulus", "Pa", Check::Positive, "oil bulk modulus"),
        ParamSpec::with_default("k_leak", "m^3/(s*Pa)", 0.0, Check::NonNegative, "cross-piston leakage coefficient"),
        ParamSpec::with_default("x_min", "m", -0.1, Check::Finite, "lower end of stroke"),
        ParamSpec::with_default("x_max", "m", 0.1, Check::Finite, "upper end of stroke"),
        ParamSpec::with_default("stop_stiffness", "N/m", 1e8, Check::Positive, "end-stop stiffness"),
        ParamSpec::with_default("stop_damping", "N*s/m", 1e4, Check::NonNegative, "end-stop damping"),
        ParamSpec::with_default("x0", "m", 0.0, Check::Finite, "initial position"),
        ParamSpec::with_default("p1_0", "Pa", 1e5, Check::Positive, "initial pressure in chamber 1"),
        ParamSpec::with_default("p2_0", "Pa", 1e5, Check::Positive, "initial pressure in chamber 2"),
    ],
    build: |p| {
        let c = Cylinder {
            area: p.get("area"),
            v1: p.get("v1"),
            v2: p.get("v2"),
            beta: p.get("bulk_modulus"),
            k_leak: p.get("k_leak"),
            x_min: p.get("x_min"),
            x_max: p.get("x_max"),
            ks: p.get("stop_stiffness"),
            cs: p.get("stop_damping"),
            x0: p.get("x0"),
            p1_0: p.get("p1_0"),
            p2_0: p.get("p2_0"),
        };
        if c.x_min >= c.x_max {
            return Err(format!("x_min ({}) must be below x_max ({})", c.x_min, c.x_max));
        }
        if c.v1 + c.area * c.x_min <= 0.0 || c.v2 - c.area * c.x_max <= 0.0 {
            return Err("a chamber volume would vanish within the stroke: v1 + area·x_min and v2 − area·x_max must be > 0".into());
        }
        Ok(Box::new(c) as Box<dyn Model>)
    },
};
