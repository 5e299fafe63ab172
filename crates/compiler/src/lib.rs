//! Kirchhoff's compiler: a [`Netlist`](kirchhoff_netlist::Netlist) becomes one [`Dae`] — nodes
//! joined (across equal, through summing to zero), aliases and constants eliminated, the structure
//! checked (balance, matching, index 1) and the exact Jacobian's sparsity fixed. The stages, in
//! order: [`compile`] (the pipeline), `instantiate`, `connect` (with `signals`), `equations`,
//! `check`, `emit` (with `outputs`), then `reduce` (the reduced system, run by `reduced`). The
//! runtime model is a [`Dae`]: its description, the [`Full`] system and one of two forms
//! (`form`), behind the model API [`System`].
#![warn(missing_docs)]

mod check;
mod compile;
mod connect;
pub mod dae;
mod emit;
mod equations;
mod form;
mod full;
mod instantiate;
mod modes;
mod outputs;
mod profile;
mod reduce;
mod reduced;
mod signals;
pub mod structure;
pub mod subsystems;
mod system;
mod union_find;
mod units;

pub use compile::{compile, compile_with, CompileOptions};
pub use dae::{Dae, Origin, SlotRef, StructureStats};
pub use full::Full;
pub use outputs::{component_power, power_slots, variable_paths};
pub use profile::{ResidualCosts, REPEAT};
pub use subsystems::Subsystems;
pub use system::System;

/// A diagnostic of the compiler, in the netlist's file.
pub(crate) fn err(
    code: &'static str,
    message: String,
    netlist: &kirchhoff_netlist::Netlist,
) -> kirchhoff_netlist::Diagnostic {
    kirchhoff_netlist::Diagnostic::new(code, message).in_file(&netlist.source)
}
