//! Analysis of simulation results: the last stage of the data flow, after the solver.
//!
//! - [`Results`]: named time series in SI, from a solver run or read from a CSV file (Kirchhoff's
//!   own, or one exported from Simulink or Amesim: time column `t` or `time`, any column order,
//!   units in brackets or parentheses after a name, `x [mm]`, converted to SI by [`units`]).
//! - [`compare()`]: two results side by side on common times, signal by signal: maximum absolute and
//!   relative difference, RMS difference, time of the largest difference, tolerances; signals whose
//!   units have different dimensions are refused.
//! - [`step`]: rise time, overshoot, settling time and final value of step responses.
//! - [`mat`]: results written as a MATLAB Level 5 MAT-file.
//! - [`plot`]: PNG or SVG plots of results and of comparisons (plotters).
//!
//! This crate knows nothing of models or solvers: it works on numbers, names and units.
#![warn(missing_docs)]

pub mod compare;
pub mod mat;
pub mod plot;
pub mod results;
pub mod step;
pub mod units;

pub use compare::{compare, Comparison, Options, SignalComparison, StepSelection};
pub use results::{split_unit, Results, Signal};
pub use step::StepMetrics;
pub use units::ColumnUnit;

/// What can go wrong reading, comparing or plotting results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A results file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A results file is not a valid table.
    #[error("{path}: {message}")]
    Format {
        /// File (or the name given for the text).
        path: String,
        /// What is wrong, with the line where it helps.
        message: String,
    },
    /// A results file's column whose unit cannot be used: it does not parse (`x [psi]`), it is a
    /// temperature with an offset (`T [degC]`), or the time column's unit is not a time.
    #[error("{path}: column `{column}`: {message}")]
    Unit {
        /// File.
        path: String,
        /// The column's header as written (`x [psi]`).
        column: String,
        /// What is wrong with its unit.
        message: String,
    },
    /// Two signals paired for comparison whose units have different dimensions (a column
    /// `P1 [mm]` against a pressure): comparing their numbers would be meaningless.
    #[error(
        "units do not agree: {a} is {}, but {b} is {}; the two cannot be compared (fix the unit in \
         the file's header, or pair other signals with --map)",
        units::quantity(*dim_a),
        units::quantity(*dim_b)
    )]
    DimensionMismatch {
        /// A's signal as the message names it: "column `P1 [bar]` of a.csv", "`P1` of eha.ron".
        a: String,
        /// Its dimension.
        dim_a: kirchhoff_model::units::Dimension,
        /// B's signal, named the same way.
        b: String,
        /// Its dimension.
        dim_b: kirchhoff_model::units::Dimension,
    },
    /// Results that cannot be compared as asked (no overlap, unknown signal in a map or tolerance).
    #[error("{0}")]
    Compare(String),
    /// Writing a plot failed.
    #[error("cannot plot to `{path}`: {message}")]
    Plot {
        /// Output file.
        path: String,
        /// Cause.
        message: String,
    },
}
