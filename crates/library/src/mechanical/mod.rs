//! Translational and rotational mechanics share their equations: a flange carries velocity
//! (or angular velocity) as across and force (or torque) into the component as through.
//! Each component here is written once and registered for both domains.
//!
//! The components are in [`fixed`], [`body`] (the mass and the inertia), [`spring`], [`damper`] and
//! [`source`] (force and torque); [`translational`] and [`rotational`] register them as the types
//! of each domain.

pub mod body;
pub mod damper;
pub mod end_stop;
pub mod fixed;
pub mod friction;
pub mod rotational;
pub mod source;
pub mod spring;
pub mod translational;
pub mod transmission;

pub use rotational::{INERTIA, R_DAMPER, R_FIXED, R_SPRING, TORQUE};
pub use translational::{FORCE, MASS, T_DAMPER, T_FIXED, T_SPRING};

use crate::partial::two_port::{self, A, B};
use kirchhoff_model::{Alias, Check, Domain, ParamSpec, Port};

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

/// A required parameter `> 0`.
pub(crate) const fn positive(name: &'static str, unit: &'static str, doc: &'static str) -> ParamSpec {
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
        pub static $fixed: kirchhoff_model::ComponentType = kirchhoff_model::ComponentType {
            name: $fixed_name,
            domain: $dom,
            summary: $fixed_summary,
            doc: $fixed_doc,
            params: &[],
            build: |_| {
                Ok(Box::new($crate::mechanical::fixed::Fixed { m: $m }) as Box<dyn kirchhoff_model::Model>)
            },
        };
        /// Rigid body.
        pub static $body: kirchhoff_model::ComponentType = kirchhoff_model::ComponentType {
            name: $body_name,
            domain: $dom,
            summary: "rigid body on one flange",
            doc: $body_doc,
            params: &[
                kirchhoff_model::ParamSpec::required(
                    $mass,
                    $mass_unit,
                    kirchhoff_model::Check::Positive,
                    $mass_doc,
                ),
                kirchhoff_model::ParamSpec::with_default(
                    $x0,
                    $x_unit,
                    0.0,
                    kirchhoff_model::Check::Finite,
                    $x0_doc,
                ),
                kirchhoff_model::ParamSpec::with_default(
                    $v0,
                    $v_unit,
                    0.0,
                    kirchhoff_model::Check::Finite,
                    $v0_doc,
                ),
            ],
            build: |p| {
                Ok(Box::new($crate::mechanical::body::Body {
                    m: $m,
                    mass: p.get($mass),
                    x0: p.get($x0),
                    v0: p.get($v0),
                }) as Box<dyn kirchhoff_model::Model>)
            },
        };
        /// Spring.
        pub static $spring: kirchhoff_model::ComponentType = kirchhoff_model::ComponentType {
            name: $spring_name,
            domain: $dom,
            summary: "linear spring between two flanges",
            doc: $spring_doc,
            params: &[
                kirchhoff_model::ParamSpec::required(
                    "k",
                    $k_unit,
                    kirchhoff_model::Check::Positive,
                    "stiffness",
                ),
                kirchhoff_model::ParamSpec::with_default(
                    "s0",
                    $x_unit,
                    0.0,
                    kirchhoff_model::Check::Finite,
                    $s0_doc,
                ),
            ],
            build: |p| {
                Ok(Box::new($crate::mechanical::spring::Spring { m: $m, k: p.get("k"), s0: p.get("s0") })
                    as Box<dyn kirchhoff_model::Model>)
            },
        };
        /// Damper.
        pub static $damper: kirchhoff_model::ComponentType = kirchhoff_model::ComponentType {
            name: $damper_name,
            domain: $dom,
            summary: "linear viscous damper between two flanges",
            doc: $damper_doc,
            params: &[$crate::mechanical::positive("d", $d_unit, "damping coefficient")],
            build: |p| {
                Ok(Box::new($crate::mechanical::damper::Damper { m: $m, d: p.get("d") })
                    as Box<dyn kirchhoff_model::Model>)
            },
        };
        #[doc = $src_summary]
        pub static $src: kirchhoff_model::ComponentType = kirchhoff_model::ComponentType {
            name: $src_name,
            domain: $dom,
            summary: $src_summary,
            doc: $src_doc,
            params: &[kirchhoff_model::ParamSpec::with_default(
                $drive,
                $drive_unit,
                0.0,
                kirchhoff_model::Check::Finite,
                $drive_doc,
            )],
            build: |p| {
                Ok(Box::new($crate::mechanical::source::Source { m: $m, drive: p.get($drive) })
                    as Box<dyn kirchhoff_model::Model>)
            },
        };
    };
}
pub(crate) use mech_types;
