//! The least-squares problem: the model run at a set of parameter values, its outputs at the
//! data's times, the weighted residuals and their Jacobian.
//!
//! Each evaluation clones the parsed model, sets the free parameters with the netlist's own
//! checks and compiles it (the compiler folds parameter values into the system, as in a sweep).
//! The Jacobian comes either from the forward sensitivities of the run itself
//! ([`Gradient::Exact`]: one simulation gives the residuals and their derivatives) or from
//! central differences of whole simulations ([`Gradient::Fd`], two more simulations per free
//! parameter, the baseline that Amesim and Simulink Design Optimization use).

use std::cell::Cell;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::ValueEnum;
use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use super::data::Target;
use super::free::Free;
use crate::netlist::Netlist;
use crate::solver::{self, SolveError};

/// Where the Jacobian comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Gradient {
    /// Forward sensitivities of the DAE integrated with the run (IDAS), with the event jump rule.
    Exact,
    /// Central differences of whole simulations, two per free parameter.
    Fd,
}

/// Why an evaluation has no result.
#[derive(Clone, Debug)]
pub(super) enum Failed {
    /// The run was interrupted (SIGINT, SIGTERM): the fit stops.
    Interrupted,
    /// The parameters were refused or the run failed: a rejected step.
    Model(String),
}

/// The model at one set of parameter values.
#[derive(Clone, Debug)]
pub(super) struct Evaluation {
    /// The parameter values, SI.
    pub(super) p: Vec<f64>,
    /// The model's outputs at the data's times, `values[i * nout + o]`.
    pub(super) values: Vec<f64>,
    /// The weighted residuals.
    pub(super) residuals: Vec<f64>,
    /// Their derivatives with respect to `p` (rows: residuals), when computed.
    pub(super) jacobian: Option<DMatrix<f64>>,
}

impl Evaluation {
    /// `½·Σ r²`, the least-squares cost.
    pub(super) fn cost(&self) -> f64 {
        0.5 * self.residuals.iter().map(|r| r * r).sum::<f64>()
    }
}

/// Runs the model for the fit.
pub(super) struct Model<'a> {
    pub(super) netlist: &'a Netlist,
    pub(super) frees: &'a [Free],
    pub(super) target: &'a Target,
    pub(super) gradient: Gradient,
    pub(super) interrupt: Arc<AtomicBool>,
    /// Number of model outputs.
    pub(super) nout: usize,
    /// Simulations run so far (a run with sensitivities counts once).
    pub(super) simulations: Cell<usize>,
    /// Jacobians given to the optimiser: its iterations.
    pub(super) jacobians: Cell<usize>,
}

impl<'a> Model<'a> {
    /// The same model, gradient and interrupt, with empty counts, to be given another netlist
    /// and target (a stage of the growing horizon).
    pub(super) fn clone_settings(&self) -> Model<'a> {
        Model {
            netlist: self.netlist,
            frees: self.frees,
            target: self.target,
            gradient: self.gradient,
            interrupt: self.interrupt.clone(),
            nout: self.nout,
            simulations: Cell::new(0),
            jacobians: Cell::new(0),
        }
    }

    /// The run's options: the model's settings, rows at the data's times.
    pub(super) fn options(&self) -> solver::Options {
        let mut opts = solver::Options::new(self.netlist.simulation.clone());
        opts.sample_times = Some(Arc::from(self.target.times.as_slice()));
        opts.interrupt = Some(self.interrupt.clone());
        opts
    }

    /// The model compiled with the free parameters at `p`.
    pub(super) fn compiled(&self, p: &[f64]) -> Result<crate::compiler::Dae, Failed> {
        let mut nl = self.netlist.clone();
        for (f, &v) in self.frees.iter().zip(p) {
            nl.set_parameter_si(&f.path, v).map_err(|d| Failed::Model(d.message))?;
        }
        crate::compiler::compile(&nl)
            .map_err(|d| Failed::Model(format!("the model does not compile: {}", d.message)))
    }

    /// The outputs at the data's times for the parameters `p`, by a plain run.
    fn values(&self, p: &[f64]) -> Result<Vec<f64>, Failed> {
        let dae = self.compiled(p)?;
        let mut mem = solver::Memory::default();
        self.simulations.set(self.simulations.get() + 1);
        match solver::simulate(dae, &self.options(), &mut mem) {
            Ok(_) => {}
            Err(f) if matches!(f.error, SolveError::Interrupted { .. }) => return Err(Failed::Interrupted),
            Err(f) => return Err(Failed::Model(f.error.to_string())),
        }
        if mem.t.len() != self.target.times.len() {
            return Err(Failed::Model(format!(
                "the run gave {} rows for {} data times",
                mem.t.len(),
                self.target.times.len()
            )));
        }
        Ok(mem.rows.concat())
    }

    /// The residuals' Jacobian in p from the derivatives of the values, `d[(i·nout + o)·np + k]`.
    fn jacobian_from(&self, d: &[f64]) -> DMatrix<f64> {
        let np = self.frees.len();
        DMatrix::from_fn(self.target.points.len(), np, |r, k| {
            let (s, i) = self.target.points[r];
            let sig = &self.target.signals[s];
            sig.weight * d[(i * self.nout + sig.output) * np + k]
        })
    }

    /// The model at `p`, with the residuals' Jacobian when `jacobian` (by the chosen gradient).
    pub(super) fn evaluate(&self, p: &[f64], jacobian: bool) -> Result<Evaluation, Failed> {
        if jacobian && self.gradient == Gradient::Exact {
            let (values, d) = super::exact::values_and_sensitivities(self, p)?;
            let residuals = self.target.residuals(&values, self.nout);
            let jacobian = Some(self.jacobian_from(&d));
            return Ok(Evaluation { p: p.to_vec(), values, residuals, jacobian });
        }
        let values = self.values(p)?;
        let residuals = self.target.residuals(&values, self.nout);
        let mut e = Evaluation { p: p.to_vec(), values, residuals, jacobian: None };
        if jacobian {
            e.jacobian = Some(self.fd_jacobian(p, &e.values)?);
        }
        Ok(e)
    }

    /// The Jacobian by central differences of whole runs: step `|p|·rtol^(1/3)` (the step that
    /// balances the difference's truncation error against the runs' own error at their
    /// tolerance). Where one side's run fails (a value the model refuses, a run that does not
    /// start), the one-sided difference with the other side and `base` (the values at `p`).
    pub(super) fn fd_jacobian(&self, p: &[f64], base: &[f64]) -> Result<DMatrix<f64>, Failed> {
        let np = p.len();
        let rel = self.netlist.simulation.rtol.cbrt();
        let mut d = vec![0.0; self.target.times.len() * self.nout * np];
        for k in 0..np {
            let h = rel * if p[k] != 0.0 { p[k].abs() } else { self.frees[k].sensitivity_step(0.0) * 1e3 };
            let at = |delta: f64| {
                let mut q = p.to_vec();
                q[k] += delta;
                self.values(&q)
            };
            let (up, down) = (at(h), at(-h));
            let (a, b, span) = match (&up, &down) {
                (Ok(u), Ok(v)) => (u.as_slice(), v.as_slice(), 2.0 * h),
                (Ok(u), Err(Failed::Model(_))) => (u.as_slice(), base, h),
                (Err(Failed::Model(_)), Ok(v)) => (base, v.as_slice(), h),
                (Err(e), _) | (_, Err(e)) => return Err(e.clone()),
            };
            for (j, (x, y)) in a.iter().zip(b).enumerate() {
                d[j * np + k] = (x - y) / span;
            }
        }
        Ok(self.jacobian_from(&d))
    }
}

/// One evaluation the optimiser asked for, for the log.
#[derive(Clone, Debug)]
pub(super) struct Trial {
    pub(super) p: Vec<f64>,
    /// Its cost, or why it has none.
    pub(super) cost: Result<f64, String>,
}

/// The problem as the Levenberg–Marquardt implementation sees it, in the unbounded variables θ.
pub(super) struct Problem<'a, 'm> {
    pub(super) model: &'a Model<'m>,
    theta: DVector<f64>,
    current: Result<Evaluation, Failed>,
    /// The lowest-cost evaluation so far (the optimiser may end on a rejected trial).
    pub(super) best: Option<Evaluation>,
    pub(super) trials: Vec<Trial>,
    pub(super) interrupted: bool,
    /// Printed as it goes.
    verbose: bool,
}

impl<'a, 'm> Problem<'a, 'm> {
    /// The problem starting from the optimiser's variables `theta`.
    pub(super) fn new(model: &'a Model<'m>, verbose: bool, theta: DVector<f64>) -> Self {
        let mut p = Problem {
            model,
            theta: theta.clone(),
            current: Err(Failed::Model(String::new())),
            best: None,
            trials: Vec::new(),
            interrupted: false,
            verbose,
        };
        p.set_params(&theta);
        p
    }

    /// The parameter values for θ.
    pub(super) fn values_of(&self, theta: &DVector<f64>) -> Vec<f64> {
        self.model.frees.iter().zip(theta.iter()).map(|(f, &t)| f.value(t)).collect()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, theta: &DVector<f64>) {
        self.theta.copy_from(theta);
        let p = self.values_of(theta);
        // With exact gradients the run that gives the residuals gives their Jacobian too.
        let exact = self.model.gradient == Gradient::Exact;
        self.current =
            if self.interrupted { Err(Failed::Interrupted) } else { self.model.evaluate(&p, exact) };
        let cost = match &self.current {
            Ok(e) => Ok(e.cost()),
            Err(Failed::Interrupted) => {
                self.interrupted = true;
                Err("interrupted".to_string())
            }
            Err(Failed::Model(m)) => Err(m.clone()),
        };
        if self.verbose {
            let shown: Vec<String> =
                self.model.frees.iter().zip(&p).map(|(f, v)| format!("{} = {v:.10e}", f.path)).collect();
            match &cost {
                Ok(c) => eprintln!(
                    "  run {:>3}: cost {c:.6e}  ({})",
                    self.model.simulations.get(),
                    shown.join(", ")
                ),
                Err(m) => {
                    eprintln!("  run {:>3}: failed ({}): {m}", self.model.simulations.get(), shown.join(", "))
                }
            }
        }
        if let Ok(e) = &self.current {
            if self.best.as_ref().is_none_or(|b| e.cost() < b.cost()) {
                self.best = Some(e.clone());
            }
        }
        self.trials.push(Trial { p, cost });
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        match &self.current {
            Ok(e) => Some(DVector::from_column_slice(&e.residuals)),
            // A failed run is a step to reject: a residual far above the best one (ten times its
            // norm is the implementation's rejection, whatever the predicted reduction).
            Err(Failed::Model(_)) => {
                let m = self.model.target.points.len();
                let norm = self.best.as_ref().map_or(1.0, |b| (2.0 * b.cost()).sqrt().max(1e-300));
                Some(DVector::from_element(m, 1e3 * norm / (m as f64).sqrt()))
            }
            Err(Failed::Interrupted) => None,
        }
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let e = self.current.as_ref().ok()?;
        let jp = match &e.jacobian {
            Some(j) => j.clone(),
            None => match self.model.fd_jacobian(&e.p, &e.values) {
                Ok(j) => j,
                // An interrupt is already in the flag, which `fit` reads after the optimiser.
                Err(_) => return None,
            },
        };
        let slopes: Vec<f64> =
            self.model.frees.iter().zip(self.theta.iter()).map(|(f, &t)| f.slope(t)).collect();
        let mut j = jp;
        for (k, s) in slopes.iter().enumerate() {
            j.column_mut(k).scale_mut(*s);
        }
        // `jacobian` takes `&self`: the count is kept in a cell.
        self.model.jacobians.set(self.model.jacobians.get() + 1);
        Some(j)
    }
}
