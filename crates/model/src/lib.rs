//! The component contract of Kirchhoff: domains, ports, variables, parameters with units, and the
//! residual equations written once over a [`Scalar`] so that values, exact derivatives and
//! sparsity come from the same code.
#![warn(missing_docs)]

pub mod component;
pub mod handle;
pub mod param;
pub mod registry;
pub mod scalar;
pub mod units;

pub use component::{
    Alias, Causality, Component, Direction, Domain, Eval, Limit, Model, Port, Residuals, Start, UnitRule,
    Var, View,
};
pub use handle::{OwnVar, PhysicalPort, SignalPort, Slot};
pub use param::{Check, Kind, ParamSpec, Params, Value};
pub use registry::{ComponentType, Registry};
pub use scalar::{Dual, DualV, Pattern, Scalar};
