//! What a run did: its events and its [`Summary`].

use std::time::Duration;

use sundials_wrapper::Stats;

use crate::LinearSolver;

/// A logged event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time [s].
    pub t: f64,
    /// Component name.
    pub component: String,
    /// What happened (`open`, `close`, `step`, `saturate_high`...).
    pub event: String,
    /// Surface direction (+1 rising, −1 falling), 0 for time events.
    pub direction: i32,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Summary {
    /// IDA's counters, summed over the run's restarts (IDAReInit resets IDA's own).
    pub stats: Stats,
    /// Events in order.
    pub events: Vec<Event>,
    /// Wall time of the solve.
    pub wall: Duration,
    /// Linear solver used (`Dense` or `Klu`).
    pub linear_solver: LinearSolver,
    /// Number of unknowns.
    pub n: usize,
    /// Last time reached.
    pub t_end: f64,
    /// Time of the last output row written (`-inf` before the first).
    pub t_last_row: f64,
    /// Output rows written.
    pub rows: usize,
    /// Crossings found inside a step (both ends on the same side) rather than by IDA.
    pub interior_events: usize,
    /// Reversals of a surface within nanoseconds of its last switch, ignored as round-off.
    pub flickers_ignored: usize,
    /// Restarts (passes of a re-initialisation) that kept IDA's values without `IDACalcIC`: the
    /// switch left the equations as well satisfied as IDA's own solution was.
    pub restarts_without_ic: usize,
    /// Restarts (passes of a re-initialisation) whose switch left some equations inconsistent
    /// and that were made consistent without `IDACalcIC`: the new derivatives and algebraic
    /// values of the independent subsystems those equations belong to alone, by Newton's method
    /// on their block of the equations (a command step into one machine of a fleet), the rest
    /// kept as IDA had them.
    pub restarts_local: usize,
    /// Re-initialisations whose `IDACalcIC` failed with and without its line search, made
    /// consistent by Newton's method with the exact Jacobian instead.
    pub restarts_by_newton: usize,
    /// Steps whose cubic screen sent them to the full interior scan.
    pub steps_scanned: usize,
    /// Steps scanned for the surfaces of the independent subsystems a restart had just touched
    /// only (their history starts again there; the others' goes on).
    pub steps_scanned_in_part: usize,
    /// Warnings (a negative pressure that the run allows), in order.
    pub warnings: Vec<String>,
    /// Each component's activity when asked for ([`crate::Options::activity`]), in the
    /// model's component order: Amesim's activity index.
    pub activity: Vec<Activity>,
    /// The state where the run ended (at the stop time when it completed), for an operating
    /// point: IDA's unknowns, their derivatives and the modes in force.
    pub final_state: Option<FinalState>,
    /// The run's profile when asked for ([`crate::Options::profile`]), up to where the run ended.
    pub profile: Option<crate::Profile>,
}

/// A component's activity: the energy it exchanged over the run, ∫|P| dt of the net power
/// into it (the sum over its physical ports of across × through: what a resistor dissipates,
/// what a capacitor stores and gives back, what a source delivers).
#[derive(Clone, Debug, PartialEq)]
pub struct Activity {
    /// Component name.
    pub component: String,
    /// Its type.
    pub type_name: &'static str,
    /// ∫|P| dt [J].
    pub energy: f64,
}

/// The state of a run at its end ([`Summary::final_state`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FinalState {
    /// Time.
    pub t: f64,
    /// IDA's unknowns.
    pub y: Vec<f64>,
    /// Their derivatives.
    pub yp: Vec<f64>,
    /// The modes.
    pub modes: Vec<i32>,
}

impl Summary {
    /// Events counted by `component.event`, sorted by name.
    pub fn event_counts(&self) -> Vec<(String, usize)> {
        let mut m: std::collections::BTreeMap<String, usize> = Default::default();
        for e in &self.events {
            *m.entry(format!("{}.{}", e.component, e.event)).or_default() += 1;
        }
        m.into_iter().collect()
    }
}

/// Counters of two IDA runs added; step information from the later one.
pub(crate) fn add_stats(a: Stats, b: Stats) -> Stats {
    Stats {
        steps: a.steps + b.steps,
        residual_evals: a.residual_evals + b.residual_evals,
        jacobian_evals: a.jacobian_evals + b.jacobian_evals,
        residual_evals_for_fd_jacobian: a.residual_evals_for_fd_jacobian + b.residual_evals_for_fd_jacobian,
        linear_setups: a.linear_setups + b.linear_setups,
        nonlinear_iters: a.nonlinear_iters + b.nonlinear_iters,
        nonlinear_conv_fails: a.nonlinear_conv_fails + b.nonlinear_conv_fails,
        error_test_fails: a.error_test_fails + b.error_test_fails,
        root_evals: a.root_evals + b.root_evals,
        step_solve_fails: a.step_solve_fails + b.step_solve_fails,
        ..b
    }
}
