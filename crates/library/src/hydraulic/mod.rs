//! Hydraulic components. Ports carry absolute pressure `p` [Pa] and volume flow `q` [m³/s],
//! positive into the component.

pub mod accumulator;
pub mod check_valve;
pub mod cylinder;
pub mod orifice;
pub mod pump;
pub mod sources;
pub mod volume;

pub use orifice::{LaminarOrifice, LAMINAR_ORIFICE};
pub use sources::{FlowSource, PressureSource, FLOW_SOURCE, PRESSURE_SOURCE};
pub use volume::{Volume, VOLUME};
