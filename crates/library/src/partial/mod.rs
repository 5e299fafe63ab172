//! Partial models: what many components repeat, written once, the way the Modelica Standard
//! Library's `OnePort` and `PartialTwoFlange` serve every two-pin and two-flange element. A
//! component then adds only its law.

pub mod step;
pub mod toggle;
pub mod two_port;

pub use toggle::Toggle;
