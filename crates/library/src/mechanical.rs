//! Translational and rotational mechanics share their equations: a flange carries velocity
//! (or angular velocity) as across and force (or torque) into the component as through.
//! Each component here is written once and registered for both domains.

use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Params, Port, Scalar, Start,
    UnitRule, Var,
};

/// Unit and variable names of one mechanical domain.
#[derive(Clone, Copy, Debug)]
pub struct Mech {
    domain: Domain,
    /// Position variable name and unit (`x` [m] or `phi` [rad]).
    pos: (&'static str, &'static str),
    /// Velocity variable name and unit.
    vel: (&'static str, &'static str),
}

/// Translational: x [m], v [m/s], f [N].
pub const TRANSLATIONAL: Mech = Mech { domain: Domain::Translational, pos: ("x", "m"), vel: ("v", "m/s") };
/// Rotational: phi [rad], w [rad/s], tau [N·m].
pub const ROTATIONAL: Mech = Mech { domain: Domain::Rotational, pos: ("phi", "rad"), vel: ("w", "rad/s") };

// Two-flange slots: a.v, a.f, b.v, b.f, then own variables.
const A: usize = 0;
const B: usize = 1;
const AF: usize = 1;
const BF: usize = 3;

fn two_flanges(m: Mech) -> Vec<Port> {
    vec![Port::physical("a", m.domain, "flange a"), Port::physical("b", m.domain, "flange b")]
}

/// A fixed point: the flange does not move.
pub struct Fixed {
    m: Mech,
}

impl Component for Fixed {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("flange", self.m.domain, "fixed flange")]
    }
    fn equations(&self) -> Vec<&'static str> {
        Vec::new()
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::Const { a: 0, value: 0.0 }]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

/// Rigid body: `m·dv/dt = f` (sum of forces into its flange), `dx/dt = v`.
pub struct Body {
    m: Mech,
    mass: f64,
    x0: f64,
    v0: f64,
}

impl Component for Body {
    fn ports(&self) -> Vec<Port> {
        vec![Port::physical("flange", self.m.domain, "the body's flange")]
    }
    fn variables(&self) -> Vec<Var> {
        vec![
            Var::new(self.m.pos.0, self.m.pos.1, "position"),
            Var::new(self.m.vel.0, self.m.vel.1, "velocity (= flange velocity)"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Newton's second law", "kinematics"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::Slots { a: 3, b: 0, sign: 1.0 }]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start { slot: 2, value: self.x0, fixed: true }, Start { slot: 3, value: self.v0, fixed: true }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der(1) * self.mass - e.through(0);
        r[1] = e.der(0) - e.var(1);
    }
}

/// Linear spring between flanges a and b: `f = k·s`, `ds/dt = v_b − v_a`; a stretched spring
/// (s > 0) pulls the flanges together.
pub struct Spring {
    k: f64,
    s0: f64,
    m: Mech,
}

impl Component for Spring {
    fn ports(&self) -> Vec<Port> {
        two_flanges(self.m)
    }
    fn variables(&self) -> Vec<Var> {
        let (_, unit) = self.m.pos;
        vec![Var::new("s", unit, "elongation (position of b minus position of a, from rest)")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Hooke's law", "elongation rate"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::Slots { a: AF, b: BF, sign: -1.0 }]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start { slot: 4, value: self.s0, fixed: true }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - e.var(0) * self.k;
        r[1] = e.der(0) - (e.across(B) - e.across(A));
    }
}

/// Linear damper between flanges a and b: `f = d·(v_b − v_a)`.
pub struct Damper {
    d: f64,
    m: Mech,
}

impl Component for Damper {
    fn ports(&self) -> Vec<Port> {
        two_flanges(self.m)
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["viscous law"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::Slots { a: AF, b: BF, sign: -1.0 }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - (e.across(B) - e.across(A)) * self.d;
    }
}

/// Drives its flange with force (torque) `f`: the input signal, or the parameter when the input is
/// unconnected. Positive `f` pushes the flange towards +x.
pub struct Source {
    m: Mech,
    f: f64,
}

impl Component for Source {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("flange", self.m.domain, "driven flange"),
            Port::input_or("f", self.f, "force (torque); the parameter `f` when unconnected"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["applied force"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(0) + e.signal(1);
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        let through = self.m.domain.through().map_or("1", |t| t.1);
        vec![UnitRule::is(1, UnitRule::dim_of(through))]
    }
}

const fn positive(name: &'static str, unit: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::required(name, unit, Check::Positive, doc)
}

macro_rules! mech_types {
    ($m:expr, $dom:literal, $fixed:ident, $fixed_name:literal, $body:ident, $body_name:literal,
     $mass:literal, $mass_unit:literal, $x0:literal, $x_unit:literal, $v0:literal, $v_unit:literal,
     $spring:ident, $spring_name:literal, $k_unit:literal, $damper:ident, $damper_name:literal,
     $d_unit:literal, $src:ident, $src_name:literal, $f_unit:literal) => {
        /// Fixed point.
        pub static $fixed: ComponentType = ComponentType {
            name: $fixed_name,
            domain: $dom,
            summary: "fixed point (the flange does not move)",
            doc: "flange velocity = 0",
            params: &[],
            build: |_| Ok(Box::new(Fixed { m: $m }) as Box<dyn Model>),
        };
        /// Rigid body.
        pub static $body: ComponentType = ComponentType {
            name: $body_name,
            domain: $dom,
            summary: "rigid body on one flange",
            doc: concat!($mass, "·d(velocity)/dt = force into the flange; d(position)/dt = velocity"),
            params: &[
                ParamSpec::required($mass, $mass_unit, Check::Positive, $body_name),
                ParamSpec::with_default($x0, $x_unit, 0.0, Check::Finite, "initial position"),
                ParamSpec::with_default($v0, $v_unit, 0.0, Check::Finite, "initial velocity"),
            ],
            build: |p| {
                Ok(Box::new(Body { m: $m, mass: p.get($mass), x0: p.get($x0), v0: p.get($v0) })
                    as Box<dyn Model>)
            },
        };
        /// Spring.
        pub static $spring: ComponentType = ComponentType {
            name: $spring_name,
            domain: $dom,
            summary: "linear spring between two flanges",
            doc: "b.f = −a.f = k·s; ds/dt = b.v − a.v; s(0) = s0",
            params: &[
                ParamSpec::required("k", $k_unit, Check::Positive, "stiffness"),
                ParamSpec::with_default("s0", $x_unit, 0.0, Check::Finite, "initial elongation"),
            ],
            build: |p| Ok(Box::new(Spring { m: $m, k: p.get("k"), s0: p.get("s0") }) as Box<dyn Model>),
        };
        /// Damper.
        pub static $damper: ComponentType = ComponentType {
            name: $damper_name,
            domain: $dom,
            summary: "linear viscous damper between two flanges",
            doc: "b.f = −a.f = d·(b.v − a.v)",
            params: &[positive("d", $d_unit, "damping coefficient")],
            build: |p| Ok(Box::new(Damper { m: $m, d: p.get("d") }) as Box<dyn Model>),
        };
        /// Force or torque source.
        pub static $src: ComponentType = ComponentType {
            name: $src_name,
            domain: $dom,
            summary: "applies a force (torque) to a flange, from a parameter or a signal",
            doc: "flange.f = −f: the source pushes the flange with f towards positive position",
            params: &[ParamSpec::with_default(
                "f",
                $f_unit,
                0.0,
                Check::Finite,
                "force when the input is unconnected",
            )],
            build: |p| Ok(Box::new(Source { m: $m, f: p.get("f") }) as Box<dyn Model>),
        };
    };
}

mech_types!(
    TRANSLATIONAL,
    "translational",
    T_FIXED,
    "Fixed",
    MASS,
    "Mass",
    "m",
    "kg",
    "x0",
    "m",
    "v0",
    "m/s",
    T_SPRING,
    "Spring",
    "N/m",
    T_DAMPER,
    "Damper",
    "N*s/m",
    FORCE,
    "Force",
    "N"
);
mech_types!(
    ROTATIONAL,
    "rotational",
    R_FIXED,
    "RotationalFixed",
    INERTIA,
    "Inertia",
    "j",
    "kg*m^2",
    "phi0",
    "rad",
    "w0",
    "rad/s",
    R_SPRING,
    "RotationalSpring",
    "N*m/rad",
    R_DAMPER,
    "RotationalDamper",
    "N*m*s/rad",
    TORQUE,
    "Torque",
    "N*m"
);
