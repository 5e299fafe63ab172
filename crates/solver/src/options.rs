//! The run's settings and the choice of linear solver.

/// Which linear solver IDA uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearSolver {
    /// Dense LU with the exact dense Jacobian.
    Dense,
    /// KLU sparse LU with the exact sparse Jacobian.
    Klu,
}

/// Systems with at least this many unknowns use KLU when the choice is automatic. Measured with
/// callgrind on RC ladders and the EHA against Debian's SUNDIALS 6.4.1 (docs/PERFORMANCE.md):
/// dense and KLU cost the same at 5–7 unknowns, KLU is 12 % cheaper at 13, 33 % at 25, 28 % on the
/// EHA's 30 and 64 % at 81 (Debian's dense LU is unblocked, without BLAS).
pub const KLU_THRESHOLD: usize = 8;

/// Run settings.
#[derive(Clone, Debug)]
pub struct Options {
    /// Start time [s].
    pub start: f64,
    /// Stop time [s].
    pub stop: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Output interval [s]; `None` outputs every internal step.
    pub output_step: Option<f64>,
    /// Largest step [s].
    pub max_step: Option<f64>,
    /// `None` chooses by size ([`KLU_THRESHOLD`]).
    pub linear_solver: Option<LinearSolver>,
    /// A surface crossing more than this many times within [`Options::chatter_window`] is chattering.
    pub chatter_count: usize,
    /// Time window for chattering detection [s].
    pub chatter_window: f64,
    /// Scan each step for surfaces that cross zero and come back within it (on by default; off
    /// only to measure what it finds).
    pub interior_scan: bool,
    /// Leave algebraic unknowns out of IDA's local error test (`IDASetSuppressAlg`). Faster when the
    /// algebraic unknowns are smooth functions of the states, but their interpolated outputs between
    /// steps are then not error-controlled; off by default.
    pub suppress_alg: bool,
    /// A negative absolute pressure is a warning (once per surface) instead of an error.
    pub allow_negative_pressure: bool,
    /// Set from outside (a signal handler) to end the run cleanly at the next step.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            start: 0.0,
            stop: 1.0,
            rtol: 1e-6,
            atol: 1e-8,
            output_step: None,
            max_step: None,
            linear_solver: None,
            chatter_count: 50,
            chatter_window: 1e-6,
            interior_scan: true,
            suppress_alg: false,
            allow_negative_pressure: false,
            interrupt: None,
        }
    }
}
