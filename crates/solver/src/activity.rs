//! Amesim's activity index: each component's energy exchanged over the run, ∫|P| dt of the net
//! power into it (the sum over its physical ports of across × through).
//!
//! Between consecutive points where the rows are emitted (every step's end, every located
//! switch) the powers are integrated by two-point Gauss–Legendre quadrature on IDA's
//! interpolant (exact for cubics: its error is far below the solution's); a switch starts a new
//! interval (the jump takes no time). The closed-form test is an RC charge.

use kirchhoff_compiler::dae::CompiledComponent;
use kirchhoff_compiler::{component_power, System};

use crate::error::Fail;
use crate::run::Run;
use crate::{Activity, SolveError};

/// The running integrals.
pub(crate) struct Accounts {
    energy: Vec<f64>,
    /// The start of the interval being integrated.
    last: Option<f64>,
    p: Vec<f64>,
}

/// Two-point Gauss–Legendre nodes on [0, 1] (weights 1/2 each).
const GAUSS: [f64; 2] = [0.5 - 0.288_675_134_594_812_9, 0.5 + 0.288_675_134_594_812_9];

impl Accounts {
    pub(crate) fn new(ncomps: usize) -> Self {
        Accounts { energy: vec![0.0; ncomps], last: None, p: vec![0.0; ncomps] }
    }

    /// The accounts, by component.
    pub(crate) fn into_activity(self, comps: &[CompiledComponent]) -> Vec<Activity> {
        comps
            .iter()
            .zip(self.energy)
            .map(|(c, energy)| Activity { component: c.name.clone(), type_name: c.type_name, energy })
            .collect()
    }
}

impl Run<'_> {
    /// Integrates every component's |P| from the last point to `t` (within IDA's current step,
    /// so its interpolant covers the interval); `fresh`: a new interval starts at `t`.
    pub(crate) fn account_activity(&mut self, t: f64, _at_solution: bool, fresh: bool) -> Result<(), Fail> {
        let Some(mut acc) = self.activity.take() else { return Ok(()) };
        if let (Some(t0), false) = (acc.last, fresh) {
            let dt = t - t0;
            if dt > 0.0 {
                let n = self.ida.n();
                let (mut y, mut yp) = (vec![0.0; n], vec![0.0; n]);
                for g in GAUSS {
                    let tg = t0 + g * dt;
                    let bad = |e| (SolveError::Ida { t: tg, source: e, hint: None }, None);
                    self.ida.dky(tg, 0, &mut y).map_err(bad)?;
                    self.ida.dky(tg, 1, &mut yp).map_err(bad)?;
                    let dae = &mut self.ida.problem_mut().dae;
                    let z = dae.full_values(tg, &y, &yp).0.to_vec();
                    for ((e, p), c) in acc.energy.iter_mut().zip(acc.p.iter_mut()).zip(dae.components()) {
                        *p = component_power(c, &z);
                        *e += 0.5 * p.abs() * dt;
                    }
                }
            }
        }
        acc.last = Some(t);
        self.activity = Some(acc);
        Ok(())
    }
}
