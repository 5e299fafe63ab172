//! Kirchhoff's compiler: a [`Netlist`](kirchhoff_netlist::Netlist) becomes one [`Dae`] — nodes
//! joined (across equal, through summing to zero), aliases and constants eliminated, the structure
//! checked (balance, matching, index 1) and the exact Jacobian's sparsity fixed.
#![warn(missing_docs)]

mod compile;
pub mod dae;
mod reduce;
pub mod structure;
mod units;

pub use compile::{compile, compile_with, variable_paths, CompileOptions};
pub use dae::{Dae, Origin, SlotRef, StructureStats};
