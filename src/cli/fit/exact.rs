//! Exact gradients: the outputs' forward sensitivities from one run
//! ([`crate::solver::simulate_sensitivities`]: IDAS with the state Jacobians from dual numbers,
//! the event jump rule, and `∂F/∂p` from the model compiled at four nearby values of each free
//! parameter).

use super::problem::{Failed, Model};
use crate::solver::{self, SolveError};

/// The outputs at the data's times and their derivatives with respect to the free parameters,
/// `d[(i·nout + o)·np + k]`, from one run with sensitivities.
pub(super) fn values_and_sensitivities(m: &Model, p: &[f64]) -> Result<(Vec<f64>, Vec<f64>), Failed> {
    let dae = m.compiled(p)?;
    let mut params = Vec::with_capacity(p.len());
    for (k, f) in m.frees.iter().enumerate() {
        let mut h = f.sensitivity_step(p[k]);
        let at = |delta: f64| {
            let mut q = p.to_vec();
            q[k] += delta;
            m.compiled(&q).map_err(|e| match e {
                Failed::Model(msg) => Failed::Model(format!(
                    "`{}` cannot be varied by {delta:e} around {} for its derivative: {msg}",
                    f.path, p[k]
                )),
                other => other,
            })
        };
        // Near a limit of the parameter's check (a value that must stay positive) the stencil
        // shrinks, a hundredfold at a time, until all four values are allowed.
        let mut tries = 0;
        let perturbed = loop {
            match (at(-2.0 * h), at(-h), at(h), at(2.0 * h)) {
                (Ok(a), Ok(b), Ok(c), Ok(d)) => break [a, b, c, d],
                (Err(Failed::Interrupted), ..) => return Err(Failed::Interrupted),
                (a, b, c, d) if tries >= 3 => {
                    let why = [a.err(), b.err(), c.err(), d.err()].into_iter().flatten().next();
                    return Err(why.unwrap_or(Failed::Model("perturbed model".into())));
                }
                _ => {
                    h *= 1e-2;
                    tries += 1;
                }
            }
        };
        params.push(solver::Parameter { name: f.path.clone(), value: p[k], step: h, perturbed });
    }
    let opts = m.options();
    m.simulations.set(m.simulations.get() + 1);
    match solver::simulate_sensitivities(dae, params, &opts) {
        Ok(s) => {
            if s.times.len() != m.target.times.len() {
                return Err(Failed::Model(format!(
                    "the run gave {} rows for {} data times",
                    s.times.len(),
                    m.target.times.len()
                )));
            }
            Ok((s.values, s.sens))
        }
        Err(f) if matches!(f.error, SolveError::Interrupted { .. }) => Err(Failed::Interrupted),
        Err(f) => Err(Failed::Model(f.error.to_string())),
    }
}
