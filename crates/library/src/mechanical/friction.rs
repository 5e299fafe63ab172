//! Dry friction between two flanges with stiction: stuck and sliding are modes, every transition
//! an event located by IDA's root finding, so the friction law never chatters at rest.

use super::{force_through, two_flanges, Mech};
use crate::partial::two_port::{A, B};
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Direction, Eval, Model, ParamSpec, Params, Port, Scalar,
};

/// Relative velocity held: the friction force is whatever keeps the flanges together.
const STUCK: i32 = 0;
/// Sliding with `v_b − v_a > 0`.
const FORWARD: i32 = 1;
/// Sliding with `v_b − v_a < 0`.
const BACKWARD: i32 = 2;

/// The law shown by `components Friction`.
pub const LAW: &str = "b.f = −a.f; stuck: d(b.v − a.v)/dt = 0, b.f unknown (held); sliding forward: b.f = coulomb + viscous·(b.v − a.v); sliding backward: b.f = −coulomb + viscous·(b.v − a.v). Stuck → forward when b.f rises through static, → backward when b.f falls through −static; forward → stuck when b.v − a.v falls through 0, backward → stuck when it rises through 0; after sticking, a holding force beyond ±static slips again at once in that direction. Start: stuck at rest unless the holding force exceeds ±static. Each flange needs inertia (Mass, Inertia) unless Fixed: stuck holds the velocity difference through its derivative: a massless flange cannot jump to its sliding velocity";
/// The same for `RotationalFriction`, with torques and angular velocities.
pub const R_LAW: &str = "b.tau = −a.tau; stuck: d(b.w − a.w)/dt = 0, b.tau unknown (held); sliding forward: b.tau = coulomb + viscous·(b.w − a.w); sliding backward: b.tau = −coulomb + viscous·(b.w − a.w). Stuck → forward when b.tau rises through static, → backward when b.tau falls through −static; forward → stuck when b.w − a.w falls through 0, backward → stuck when it rises through 0; after sticking, a holding force beyond ±static slips again at once in that direction. Start: stuck at rest unless the holding force exceeds ±static. Each flange needs inertia (Mass, Inertia) unless Fixed: stuck holds the velocity difference through its derivative: a massless flange cannot jump to its sliding velocity";

/// Coulomb and viscous friction with a static (breakaway) force between flanges `a` and `b`.
pub struct Friction {
    pub(super) m: Mech,
    /// Sliding (Coulomb) force [N] or torque [N·m].
    pub(super) coulomb: f64,
    /// Largest force held while stuck (≥ `coulomb`).
    pub(super) stat: f64,
    /// Viscous coefficient while sliding.
    pub(super) viscous: f64,
}

impl Friction {
    fn rel_v<S: Scalar>(e: &Eval<S>) -> S {
        e.across(B) - e.across(A)
    }
}

impl Component for Friction {
    fn ports(&self) -> Vec<Port> {
        two_flanges(self.m)
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["friction law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![force_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let v = Self::rel_v(e);
        r[0] = match e.mode(0) {
            FORWARD => e.through(B) - v * self.viscous - self.coulomb,
            BACKWARD => e.through(B) - v * self.viscous + self.coulomb,
            _ => e.der_across(B) - e.der_across(A),
        };
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_values(&self, _m: usize) -> Vec<i32> {
        vec![STUCK, FORWARD, BACKWARD]
    }
    fn mode_text(&self, _m: usize, value: i32) -> Option<String> {
        Some(
            match value {
                FORWARD => "sliding forward",
                BACKWARD => "sliding backward",
                _ => "stuck",
            }
            .into(),
        )
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        let v = Self::rel_v(e);
        let accel = e.der_across(B) - e.der_across(A);
        let f = e.through(B);
        modes[0] = if v > 0.0 || (v == 0.0 && accel > 0.0) {
            FORWARD
        } else if v < 0.0 || (v == 0.0 && accel < 0.0) {
            BACKWARD
        } else if f > self.stat {
            FORWARD
        } else if f < -self.stat {
            BACKWARD
        } else {
            STUCK
        };
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["breakaway forward / stop from forward", "breakaway backward / stop from backward"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        let v = Self::rel_v(e);
        let f = e.through(B);
        // Each sliding direction stops on its own surface, so that right after sticking the other
        // surface (the breakaway the other way) is offered to the mode choice.
        match e.mode(0) {
            FORWARD => {
                g[0] = v;
                g[1] = S::cst(1.0);
            }
            BACKWARD => {
                g[0] = S::cst(-1.0);
                g[1] = v;
            }
            _ => {
                g[0] = f - self.stat;
                g[1] = f + self.stat;
            }
        }
    }
    fn on_surface(
        &self,
        s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        let (to, name) = match (modes[0], s, dir) {
            (STUCK, 0, Direction::Rising) => (FORWARD, "slip forward"),
            (STUCK, 1, Direction::Falling) => (BACKWARD, "slip backward"),
            (FORWARD, 0, Direction::Falling) => (STUCK, "stick"),
            (BACKWARD, 1, Direction::Rising) => (STUCK, "stick"),
            _ => return None,
        };
        modes[0] = to;
        Some(name)
    }
}

/// The parameters of one domain's friction: units of the force (or torque) and of the viscous
/// coefficient.
macro_rules! friction_type {
    ($id:ident, $name:literal, $dom:literal, $m:expr, $law:expr, $f:literal, $d:literal, $summary:literal) => {
        #[doc = $summary]
        pub static $id: ComponentType = ComponentType {
            name: $name,
            domain: $dom,
            summary: $summary,
            doc: $law,
            params: &[
                ParamSpec::required("coulomb", $f, Check::NonNegative, "sliding (Coulomb) friction"),
                ParamSpec::required("static", $f, Check::NonNegative, "breakaway friction, ≥ coulomb"),
                ParamSpec::with_default(
                    "viscous",
                    $d,
                    0.0,
                    Check::NonNegative,
                    "viscous coefficient while sliding",
                ),
            ],
            build: |p| build(p, $m),
        };
    };
}

fn build(p: &Params, m: Mech) -> Result<Box<dyn Model>, String> {
    let f = Friction { m, coulomb: p.get("coulomb"), stat: p.get("static"), viscous: p.get("viscous") };
    if f.stat < f.coulomb {
        return Err(format!("static ({}) must be at least coulomb ({})", f.stat, f.coulomb));
    }
    Ok(Box::new(f))
}

friction_type!(
    T_FRICTION,
    "Friction",
    "translational",
    super::TRANSLATIONAL,
    LAW,
    "N",
    "N*s/m",
    "dry friction with stiction between two flanges (stick/slip event-located)"
);
friction_type!(
    R_FRICTION,
    "RotationalFriction",
    "rotational",
    super::ROTATIONAL,
    R_LAW,
    "N*m",
    "N*m*s/rad",
    "dry friction with stiction between two shafts (stick/slip event-located)"
);
