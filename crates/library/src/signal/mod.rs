//! Causal signal blocks: each output is written by exactly one block.
//!
//! Blocks are components like any other: each contributes its equations to the one DAE that also
//! holds the physical components, so a block diagram and a physical model can be mixed in one
//! netlist and are solved together by IDA. An [`dynamic::Integrator`] or a
//! [`dynamic::TransferFunction`] adds differential unknowns; every other block adds algebraic ones.
//!
//! **Algebraic loops** (a signal that depends on itself without an integrator in the way, e.g.
//! `y = u − 0.5·y` drawn as a Sum fed back through a Gain) are not an error: the loop's equations
//! are part of the DAE, the structural check matches them like any other algebraic equations, and
//! IDA solves them with its Newton iteration at every step (exactly, with the exact Jacobian). A loop
//! with no solution or infinitely many (`y = y + u`, a loop gain of exactly 1) has a singular
//! Jacobian; the compiler cannot see that from the structure alone, so the run then fails at the
//! consistent initialisation (exit code 3) with IDA's error and the loop's signal named.
//!
//! There is no separate scope block: the netlist's `outputs` map names any signal as a result
//! column (`"x": "integrator.y"`).

mod band;
pub mod control;
pub mod dynamic;
pub mod math;
pub mod nonlinear;
pub mod sources;
pub mod table;
pub mod waveforms;

pub use sources::{Constant, Input, Step, CONSTANT, INPUT, STEP};
