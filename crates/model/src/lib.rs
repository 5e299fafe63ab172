//! The component contract of Kirchhoff: domains, ports, variables, parameters with units, and the
//! residual equations written once over a [`Scalar`] so that values, exact derivatives and
//! sparsity come from the same code.
#![warn(missing_docs)]

pub mod component;
pub mod param;
pub mod scalar;
pub mod units;

pub use component::{
    Alias, Causality, Component, Direction, Domain, Eval, Limit, Model, Port, Residuals, Start, UnitRule,
    Var, View,
};
pub use param::{Check, ComponentType, Kind, ParamSpec, Params, Registry, Value};
pub use scalar::{Dual, DualV, Pattern, Scalar};
