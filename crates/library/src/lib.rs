//! Kirchhoff's standard component library. The module tree is the domain tree; [`REGISTRY`]
//! lists every type a model file may name.
#![warn(missing_docs)]

pub mod electrical;
pub mod hydraulic;
pub mod mechanical;
pub mod partial;
pub mod sensors;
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
    &electrical::signal_voltage::SIGNAL_VOLTAGE_SOURCE,
    &electrical::motor::DC_MOTOR,
    &electrical::switching::DIODE_TYPE,
    &electrical::switching::SWITCH_TYPE,
    &mechanical::T_FIXED,
    &mechanical::MASS,
    &mechanical::T_SPRING,
    &mechanical::T_DAMPER,
    &mechanical::FORCE,
    &mechanical::friction::T_FRICTION,
    &mechanical::end_stop::END_STOP,
    &mechanical::R_FIXED,
    &mechanical::INERTIA,
    &mechanical::R_SPRING,
    &mechanical::R_DAMPER,
    &mechanical::TORQUE,
    &mechanical::friction::R_FRICTION,
    &mechanical::transmission::GEAR,
    &mechanical::transmission::RACK_PINION,
    &hydraulic::VOLUME,
    &hydraulic::LAMINAR_ORIFICE,
    &hydraulic::PRESSURE_SOURCE,
    &hydraulic::FLOW_SOURCE,
    &hydraulic::pump::PUMP,
    &hydraulic::check_valve::CHECK_VALVE,
    &hydraulic::accumulator::GAS_ACCUMULATOR,
    &hydraulic::cylinder::CYLINDER,
    &hydraulic::ORIFICE,
    &hydraulic::relief_valve::RELIEF_VALVE,
    &hydraulic::proportional_valve::PROPORTIONAL_VALVE_4X3,
    &hydraulic::motor::HYDRAULIC_MOTOR,
    &hydraulic::line::LINE,
    &sensors::POSITION_SENSOR,
    &sensors::VELOCITY_SENSOR,
    &sensors::SPEED_SENSOR,
    &sensors::PRESSURE_SENSOR,
    &sensors::VOLTAGE_SENSOR,
    &sensors::CURRENT_SENSOR,
    &signal::CONSTANT,
    &signal::INPUT,
    &signal::STEP,
    &signal::table::TABLE,
    &signal::math::GAIN,
    &signal::math::SUM,
    &signal::math::SATURATION,
    &signal::math::PRODUCT,
    &signal::math::DIVISION,
    &signal::math::POWER,
    &signal::nonlinear::DEAD_ZONE,
    &signal::nonlinear::MAX,
    &signal::nonlinear::MIN,
    &signal::table::LINEAR_TABLE,
    &signal::dynamic::INTEGRATOR,
    &signal::dynamic::TRANSFER_FUNCTION,
    &signal::control::FIRST_ORDER,
    &signal::control::PID,
    &signal::control::RATE_LIMITER,
    &signal::waveforms::SINE,
    &signal::waveforms::RAMP,
    &signal::waveforms::PULSE,
];

/// The component type called `name`.
pub fn find(name: &str) -> Option<&'static ComponentType> {
    REGISTRY.iter().copied().find(|t| t.name == name)
}
