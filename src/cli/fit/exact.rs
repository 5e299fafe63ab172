//! Exact gradients: the outputs' forward sensitivities from one run (see
//! `kirchhoff_solver::simulate_sensitivities`).

use crate::compiler::Dae;
use crate::solver::{self, Parameter, SolveError};

use super::problem::{Failed, Model};

/// The outputs at the data's times and their derivatives with respect to the free parameters,
/// `d[(i·nout + o)·np + k]`, from one run with sensitivities. The model is compiled at `p` and,
/// for each free parameter, at `p_k ± h`, `p_k ± 2h` (`Free::sensitivity_step`): the residual's
/// derivative in `p_k` is their fourth-order difference.
pub(super) fn values_and_sensitivities(m: &Model, p: &[f64]) -> Result<(Vec<f64>, Vec<f64>), Failed> {
    let dae = m.compiled(p)?;
    let mut params = Vec::with_capacity(p.len());
    for (k, f) in m.frees.iter().enumerate() {
        let step = f.sensitivity_step(p[k]);
        let mut perturbed: Vec<Dae> = Vec::with_capacity(4);
        for o in [-2.0, -1.0, 1.0, 2.0] {
            let mut q = p.to_vec();
            q[k] += o * step;
            perturbed.push(m.compiled(&q)?);
        }
        let perturbed: [Dae; 4] =
            perturbed.try_into().map_err(|_| Failed::Model("four perturbed models expected".into()))?;
        params.push(Parameter { name: f.path.clone(), value: p[k], step, perturbed });
    }
    m.simulations.set(m.simulations.get() + 1);
    let s = match solver::simulate_sensitivities(dae, params, &m.options()) {
        Ok(s) => s,
        Err(f) if matches!(f.error, SolveError::Interrupted { .. }) => return Err(Failed::Interrupted),
        Err(f) => return Err(Failed::Model(f.error.to_string())),
    };
    if s.times.len() != m.target.times.len() {
        return Err(Failed::Model(format!(
            "the run gave {} rows for {} data times",
            s.times.len(),
            m.target.times.len()
        )));
    }
    Ok((s.values, s.sens))
}
