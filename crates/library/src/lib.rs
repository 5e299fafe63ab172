//! Kirchhoff's standard component library. The module tree is the domain tree; [`REGISTRY`]
//! lists every type a model file may name.
#![warn(missing_docs)]

pub mod electrical;
pub mod hydraulic;
pub mod mechanical;
pub mod signal;

use kirchhoff_model::{ComponentType, Registry};

/// Every component type, by domain.
pub static REGISTRY: Registry = &[
    &electrical::GROUND,
    &electrical::RESISTOR,
    &electrical::CAPACITOR,
    &electrical::INDUCTOR,
    &electrical::VOLTAGE_SOURCE,
    &electrical::CURRENT_SOURCE,
    &mechanical::T_FIXED,
    &mechanical::MASS,
    &mechanical::T_SPRING,
    &mechanical::T_DAMPER,
    &mechanical::FORCE,
    &mechanical::R_FIXED,
    &mechanical::INERTIA,
    &mechanical::R_SPRING,
    &mechanical::R_DAMPER,
    &mechanical::TORQUE,
    &hydraulic::VOLUME,
    &hydraulic::LAMINAR_ORIFICE,
    &hydraulic::PRESSURE_SOURCE,
    &hydraulic::FLOW_SOURCE,
    &signal::CONSTANT,
    &signal::STEP,
];

/// The component type called `name`.
pub fn find(name: &str) -> Option<&'static ComponentType> {
    REGISTRY.iter().copied().find(|t| t.name == name)
}
