//! The run's options: the model's [`Settings`] (read from its `simulation` block, overridden by
//! the command line) with what only a running process has, and the choice of linear solver.
//!
//! The settings type lives in the netlist crate, where the `simulation` block is parsed and
//! checked ([`Settings::check`]); the solver depends on it as the compiler does, so the crate
//! graph stays netlist → compiler → solver → CLI with no arrow running back.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

pub use kirchhoff_netlist::{ErrorControl, LinearSolver, Settings};

/// Systems with at least this many unknowns use KLU when the choice is automatic. Measured with
/// callgrind on RC ladders and the EHA against Debian's SUNDIALS 6.4.1 (docs/PERFORMANCE.md):
/// dense and KLU cost the same at 5–7 unknowns, KLU is 12 % cheaper at 13, 33 % at 25, 28 % on the
/// EHA's 30 and 64 % at 81 (Debian's dense LU is unblocked, without BLAS).
pub const KLU_THRESHOLD: usize = 8;

/// Run options: the settings, and the guards of the run loop.
#[derive(Clone, Debug)]
pub struct Options {
    /// Times, tolerances, output and maximal steps, linear solver, error control, negative
    /// pressures.
    pub settings: Settings,
    /// A surface crossing more than this many times within [`Options::chatter_window`] is chattering.
    pub chatter_count: usize,
    /// Time window for chattering detection [s].
    pub chatter_window: f64,
    /// Scan each step for surfaces that cross zero and come back within it (on by default; off
    /// only to measure what it finds).
    pub interior_scan: bool,
    /// Set from outside (a signal handler) to end the run cleanly at the next step.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Account each component's activity, ∫|P| dt of the net power into it
    /// ([`crate::Summary::activity`]).
    pub activity: bool,
    /// Profile the run: where its time went, which unknowns limited its steps, what its events
    /// cost ([`crate::Summary::profile`]). Off by default; it costs nothing when off.
    pub profile: bool,
    /// Rows at exactly these times (ascending, within the run) instead of the output step's grid:
    /// a fit's data times. `None`: the output step decides.
    pub sample_times: Option<std::sync::Arc<[f64]>>,
}

impl Options {
    /// The options of a run with `settings`, the guards at their defaults.
    pub fn new(settings: Settings) -> Self {
        Options {
            settings,
            chatter_count: 50,
            chatter_window: 1e-6,
            interior_scan: true,
            interrupt: None,
            activity: false,
            profile: false,
            sample_times: None,
        }
    }

    /// The linear solver for a system of `n` unknowns: the one asked for, or by size
    /// ([`KLU_THRESHOLD`]).
    pub fn linear_solver_for(&self, n: usize) -> LinearSolver {
        match self.settings.linear_solver {
            LinearSolver::Auto if n >= KLU_THRESHOLD => LinearSolver::Klu,
            LinearSolver::Auto => LinearSolver::Dense,
            chosen => chosen,
        }
    }
}

impl Default for Options {
    fn default() -> Self {
        Options::new(Settings::default())
    }
}

impl From<Settings> for Options {
    fn from(settings: Settings) -> Self {
        Options::new(settings)
    }
}
