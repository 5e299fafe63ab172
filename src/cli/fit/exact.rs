//! Exact gradients: the outputs' forward sensitivities from one run (see
//! `kirchhoff_solver::simulate_sensitivities`).

use super::problem::{Failed, Model};

/// The outputs at the data's times and their derivatives with respect to the free parameters,
/// `d[(i·nout + o)·np + k]`, from one run with sensitivities.
pub(super) fn values_and_sensitivities(_m: &Model, _p: &[f64]) -> Result<(Vec<f64>, Vec<f64>), Failed> {
    Err(Failed::Model("exact gradients are not built yet".into()))
}
