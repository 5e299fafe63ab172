//! Translational and rotational mechanics share their equations: a flange carries velocity
//! (or angular velocity) as across and force (or torque) into the component as through.
//! Each component here is written once and registered for both domains.

use crate::partial::two_port::{self, A, B};
use kirchhoff_model::{
    Alias, Check, Component, ComponentType, Domain, Eval, Model, ParamSpec, Params, Port, Scalar, Start,
    UnitRule, Var,
};

/// Unit, variable names and words of one mechanical domain.
#[derive(Clone, Copy, Debug)]
pub struct Mech {
    domain: Domain,
    /// Position variable name and unit (`x` [m] or `phi` [rad]).
    pos: (&'static str, &'static str),
    /// Velocity variable name and unit.
    vel: (&'static str, &'static str),
    /// Name of the through variable and of a source's drive (`f` or `tau`).
    effort: &'static str,
    /// Words for the documentation: position, velocity, the through quantity.
    words: Words,
}

/// What a domain calls its position, velocity and effort in the documentation.
#[derive(Clone, Copy, Debug)]
struct Words {
    position: &'static str,
    velocity: &'static str,
    /// A source's input port.
    drive: &'static str,
}

/// Translational: x [m], v [m/s], f [N].
pub const TRANSLATIONAL: Mech = Mech {
    domain: Domain::Translational,
    pos: ("x", "m"),
    vel: ("v", "m/s"),
    effort: "f",
    words: Words {
        position: "position",
        velocity: "velocity (= flange.v)",
        drive: "force; the parameter `f` when unconnected",
    },
};
/// Rotational: phi [rad], w [rad/s], tau [N·m].
pub const ROTATIONAL: Mech = Mech {
    domain: Domain::Rotational,
    pos: ("phi", "rad"),
    vel: ("w", "rad/s"),
    effort: "tau",
    words: Words {
        position: "angle",
        velocity: "angular velocity (= flange.w)",
        drive: "torque; the parameter `tau` when unconnected",
    },
};

/// Flanges `a` and `b` of a two-flange element ([`two_port`], MSL's `PartialTwoFlange`).
fn two_flanges(m: Mech) -> Vec<Port> {
    two_port::ports(m.domain, ("a", "flange a"), ("b", "flange b"))
}

/// `a.f = −b.f` (rotational: `a.tau = −b.tau`): what pushes on `b` pushes back on `a`.
fn force_through() -> Alias {
    Alias::opposite(A.through(), B.through())
}

kirchhoff_model::slots! {
    physical FLANGE;
    var POS, VEL;
}
kirchhoff_model::slots! {
    after B;
    var S;
}
kirchhoff_model::slots! {
    after FLANGE;
    signal DRIVE;
}

/// A fixed point (translational) or mount (rotational): the flange neither moves nor turns.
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
        vec![Alias::constant(FLANGE.across(), 0.0)]
    }
    fn residuals<S: Scalar>(&self, _e: &Eval<S>, _r: &mut [S]) {}
}

/// Rigid body: `m·dv/dt = f` (sum of forces into its flange), `dx/dt = v`; rotational:
/// `j·dw/dt = tau`, `dphi/dt = w`.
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
            Var::new(self.m.pos.0, self.m.pos.1, self.m.words.position),
            Var::new(self.m.vel.0, self.m.vel.1, self.m.words.velocity),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Newton's second law", "kinematics"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![Alias::equal(VEL, FLANGE.across())]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(POS, self.x0), Start::fixed(VEL, self.v0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.der(VEL) * self.mass - e.through(FLANGE);
        r[1] = e.der(POS) - e.var(VEL);
    }
}

/// Linear spring between flanges a and b: `f = k·s`, `ds/dt = v_b − v_a` (rotational: `tau = k·s`,
/// `ds/dt = w_b − w_a`, `s` the twist angle); a stretched (twisted) spring, s > 0, pulls the
/// flanges together.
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
        let doc = match self.m.domain {
            Domain::Rotational => "twist (angle of b minus angle of a, from rest)",
            _ => "elongation (position of b minus position of a, from rest)",
        };
        vec![Var::new("s", unit, doc)]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["Hooke's law", "elongation rate"]
    }
    fn aliases(&self) -> Vec<Alias> {
        vec![force_through()]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(S, self.s0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - e.var(S) * self.k;
        r[1] = e.der(S) - (e.across(B) - e.across(A));
    }
}

/// Linear damper between flanges a and b: `f = d·(v_b − v_a)` (rotational: `tau = d·(w_b − w_a)`).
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
        vec![force_through()]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(B) - (e.across(B) - e.across(A)) * self.d;
    }
}

/// Drives its flange with force `f` (rotational: torque `tau`): the input signal, or the parameter
/// when the input is unconnected. A positive drive pushes the flange towards +x (turns it towards
/// +phi).
pub struct Source {
    m: Mech,
    drive: f64,
}

impl Component for Source {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("flange", self.m.domain, "driven flange"),
            Port::input_or(self.m.effort, self.drive, self.m.words.drive),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec![match self.m.domain {
            Domain::Rotational => "applied torque",
            _ => "applied force",
        }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(FLANGE) + e.signal(DRIVE);
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        let through = self.m.domain.through().map_or("1", |t| t.1);
        vec![UnitRule::is(DRIVE.port(), UnitRule::dim_of(through))]
    }
}

const fn positive(name: &'static str, unit: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::required(name, unit, Check::Positive, doc)
}

/// The five component types of one mechanical domain. `fixed`, `body`, `spring`, `damper` and
/// `source` each give the static's identifier, the type name, the documentation and the names,
/// SI units and documentation of the parameters.
macro_rules! mech_types {
    ($m:expr, $dom:literal,
     fixed: $fixed:ident, $fixed_name:literal, $fixed_summary:literal, $fixed_doc:literal;
     body: $body:ident, $body_name:literal, $body_doc:literal,
         $mass:literal, $mass_unit:literal, $mass_doc:literal,
         $x0:literal, $x_unit:literal, $x0_doc:literal, $v0:literal, $v_unit:literal, $v0_doc:literal;
     spring: $spring:ident, $spring_name:literal, $spring_doc:literal, $k_unit:literal, $s0_doc:literal;
     damper: $damper:ident, $damper_name:literal, $damper_doc:literal, $d_unit:literal;
     source: $src:ident, $src_name:literal, $src_summary:literal, $src_doc:literal,
         $drive:literal, $drive_unit:literal, $drive_doc:literal) => {
        #[doc = $fixed_summary]
        pub static $fixed: ComponentType = ComponentType {
            name: $fixed_name,
            domain: $dom,
            summary: $fixed_summary,
            doc: $fixed_doc,
            params: &[],
            build: |_| Ok(Box::new(Fixed { m: $m }) as Box<dyn Model>),
        };
        /// Rigid body.
        pub static $body: ComponentType = ComponentType {
            name: $body_name,
            domain: $dom,
            summary: "rigid body on one flange",
            doc: $body_doc,
            params: &[
                ParamSpec::required($mass, $mass_unit, Check::Positive, $mass_doc),
                ParamSpec::with_default($x0, $x_unit, 0.0, Check::Finite, $x0_doc),
                ParamSpec::with_default($v0, $v_unit, 0.0, Check::Finite, $v0_doc),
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
            doc: $spring_doc,
            params: &[
                ParamSpec::required("k", $k_unit, Check::Positive, "stiffness"),
                ParamSpec::with_default("s0", $x_unit, 0.0, Check::Finite, $s0_doc),
            ],
            build: |p| Ok(Box::new(Spring { m: $m, k: p.get("k"), s0: p.get("s0") }) as Box<dyn Model>),
        };
        /// Damper.
        pub static $damper: ComponentType = ComponentType {
            name: $damper_name,
            domain: $dom,
            summary: "linear viscous damper between two flanges",
            doc: $damper_doc,
            params: &[positive("d", $d_unit, "damping coefficient")],
            build: |p| Ok(Box::new(Damper { m: $m, d: p.get("d") }) as Box<dyn Model>),
        };
        #[doc = $src_summary]
        pub static $src: ComponentType = ComponentType {
            name: $src_name,
            domain: $dom,
            summary: $src_summary,
            doc: $src_doc,
            params: &[ParamSpec::with_default($drive, $drive_unit, 0.0, Check::Finite, $drive_doc)],
            build: |p| Ok(Box::new(Source { m: $m, drive: p.get($drive) }) as Box<dyn Model>),
        };
    };
}

mech_types!(
    TRANSLATIONAL, "translational",
    fixed: T_FIXED, "Fixed", "fixed point (the flange does not move)", "flange.v = 0";
    body: MASS, "Mass",
        "m·dv/dt = flange.f (the force into the flange); dx/dt = v; x(0) = x0, v(0) = v0",
        "m", "kg", "mass",
        "x0", "m", "initial position", "v0", "m/s", "initial velocity";
    spring: T_SPRING, "Spring",
        "b.f = −a.f = k·s; ds/dt = b.v − a.v; s(0) = s0", "N/m", "initial elongation";
    damper: T_DAMPER, "Damper", "b.f = −a.f = d·(b.v − a.v)", "N*s/m";
    source: FORCE, "Force", "applies a force to a flange, from a parameter or a signal",
        "flange.f = −f: the source pushes the flange with f towards positive position",
        "f", "N", "force when the input `f` is unconnected"
);
mech_types!(
    ROTATIONAL, "rotational",
    fixed: R_FIXED, "RotationalFixed", "fixed mount (the flange does not rotate)", "flange.w = 0";
    body: INERTIA, "Inertia",
        "j·dw/dt = flange.tau (the torque into the flange); dphi/dt = w; phi(0) = phi0, w(0) = w0",
        "j", "kg*m^2", "moment of inertia",
        "phi0", "rad", "initial angle", "w0", "rad/s", "initial angular velocity";
    spring: R_SPRING, "RotationalSpring",
        "b.tau = −a.tau = k·s; ds/dt = b.w − a.w (s: twist angle); s(0) = s0", "N*m/rad", "initial twist";
    damper: R_DAMPER, "RotationalDamper", "b.tau = −a.tau = d·(b.w − a.w)", "N*m*s/rad";
    source: TORQUE, "Torque", "applies a torque to a flange, from a parameter or a signal",
        "flange.tau = −tau: the source turns the flange with tau towards positive angle",
        "tau", "N*m", "torque when the input `tau` is unconnected"
);
