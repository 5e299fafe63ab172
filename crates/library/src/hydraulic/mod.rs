//! Hydraulic components. Ports carry absolute pressure `p` [Pa] and volume flow `q` [m³/s],
//! positive into the component.

pub mod accumulator;
pub mod check_valve;
pub mod cylinder;
pub mod line;
pub mod motor;
pub mod orifice;
pub mod proportional_valve;
pub mod pump;
pub mod relief_valve;
pub mod sources;
pub mod volume;

pub use orifice::{LaminarOrifice, Orifice, LAMINAR_ORIFICE, ORIFICE};
pub use sources::{FlowSource, PressureSource, FLOW_SOURCE, PRESSURE_SOURCE};
pub use volume::{Volume, VOLUME};
