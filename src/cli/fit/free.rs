//! `--free COMP.PARAM[=LO..HI]`: the parameters a fit adjusts, their bounds, and the map between
//! a parameter and the unbounded variable the least-squares method moves.
//!
//! The optimiser has no bounds of its own, so a bounded parameter is moved through
//! `p = lo + (hi − lo)·(1 + sin θ)/2` (the transformation MINUIT uses): every θ gives a value in
//! `[lo, hi]`, and the Jacobian in θ is the one in p times `dp/dθ`. A parameter without bounds is
//! moved as `p = p₀ + s·θ` with `s = |p₀|` (1 when p₀ = 0), so that every θ is of order one
//! whatever the parameter's unit. Standard errors and correlations are computed in p, from the
//! Jacobian in p, never in θ.

use crate::cli::sweep::spec::{number, scalar_param, split_unit, unit_factor};
use crate::netlist::Netlist;

/// One free parameter.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Free {
    /// `component.parameter`.
    pub(super) path: String,
    /// Its SI unit, as the component declares it.
    pub(super) unit: &'static str,
    /// Its value in the model file (with `--set`), SI.
    pub(super) initial: f64,
    /// Bounds, SI.
    pub(super) bounds: Option<(f64, f64)>,
    /// The scale of an unbounded parameter's θ.
    scale: f64,
}

impl Free {
    /// The parameter's value for the optimiser's variable `theta`.
    pub(super) fn value(&self, theta: f64) -> f64 {
        match self.bounds {
            Some((lo, hi)) => lo + (hi - lo) * 0.5 * (1.0 + theta.sin()),
            None => self.initial + self.scale * theta,
        }
    }

    /// `dp/dθ` at `theta`.
    pub(super) fn slope(&self, theta: f64) -> f64 {
        match self.bounds {
            Some((lo, hi)) => (hi - lo) * 0.5 * theta.cos(),
            None => self.scale,
        }
    }

    /// The optimiser's starting variable: the one that gives the initial value.
    pub(super) fn start(&self) -> f64 {
        self.theta_of(self.initial)
    }

    /// The optimiser's variable that gives `p` (within the bounds).
    pub(super) fn theta_of(&self, p: f64) -> f64 {
        match self.bounds {
            Some((lo, hi)) => (2.0 * (p - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0).asin(),
            None => (p - self.initial) / self.scale,
        }
    }

    /// Whether `p` is at one of the bounds, to within a millionth of the range.
    pub(super) fn at_bound(&self, p: f64) -> bool {
        self.bounds
            .is_some_and(|(lo, hi)| (p - lo).abs() <= 1e-6 * (hi - lo) || (hi - p).abs() <= 1e-6 * (hi - lo))
    }

    /// The magnitude that makes a derivative with respect to this parameter unit-free: the
    /// value, or the initial value's scale where the value is zero.
    pub(super) fn magnitude(&self, p: f64) -> f64 {
        if p != 0.0 {
            p.abs()
        } else {
            self.scale
        }
    }

    /// The step of the residual's difference quotient in this parameter (exact gradients), a
    /// thousandth of its magnitude: the residual is smooth in a parameter within a mode, and a
    /// fourth-order difference with this step is accurate to about 1e-12 of it.
    pub(super) fn sensitivity_step(&self, p: f64) -> f64 {
        if p != 0.0 {
            1e-3 * p.abs()
        } else if let Some((lo, hi)) = self.bounds {
            1e-3 * (hi - lo)
        } else {
            1e-6
        }
    }
}

/// Parses `--free COMP.PARAM[=LO..HI [UNIT]]` against `nl`: the parameter exists and is a scalar,
/// the bounds are finite, ordered, in the parameter's dimension, and hold the initial value.
pub(super) fn parse_free(arg: &str, nl: &Netlist) -> Result<Free, String> {
    let what = format!("`--free {arg}`");
    let (path, range) = match arg.split_once('=') {
        Some((p, r)) => (p.trim(), Some(r.trim())),
        None => (arg.trim(), None),
    };
    let spec = scalar_param(path, nl, &what)?;
    let initial = nl.parameter_si(path).map_err(|d| format!("{what}: {}", d.message))?;
    let bounds = match range {
        None => None,
        Some(text) => {
            let (body, unit) = split_unit(text);
            let factor = match unit {
                Some(u) => unit_factor(u, spec, &what)?,
                None => 1.0,
            };
            let (lo, hi) = body.split_once("..").ok_or_else(|| {
                format!("{what}: expected bounds LO..HI (e.g. `=3e8..2e9 Pa`), got `{text}`")
            })?;
            let lo = number(lo).map_err(|m| format!("{what}: lower bound: {m}"))? * factor;
            let hi = number(hi).map_err(|m| format!("{what}: upper bound: {m}"))? * factor;
            if lo >= hi {
                return Err(format!("{what}: the lower bound {lo} is not below the upper bound {hi} (SI)"));
            }
            for v in [lo, hi] {
                spec.check
                    .check(v)
                    .map_err(|m| format!("{what}: the bound {v} (SI): `{}` {m}", spec.name))?;
            }
            if !(lo..=hi).contains(&initial) {
                return Err(format!(
                    "{what}: the model's value {initial} {} is outside the bounds [{lo}, {hi}]",
                    spec.unit
                ));
            }
            // On a bound the sine map's slope is zero: the optimiser could not move it.
            if initial == lo || initial == hi {
                return Err(format!(
                    "{what}: the model's value {initial} {} is on a bound; give bounds that hold it strictly                      (or start from another value with --set)",
                    spec.unit
                ));
            }
            Some((lo, hi))
        }
    };
    let scale = if initial != 0.0 { initial.abs() } else { 1.0 };
    Ok(Free { path: path.to_string(), unit: spec.unit, initial, bounds, scale })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(bounds: Option<(f64, f64)>, initial: f64) -> Free {
        Free { path: "a.b".into(), unit: "Pa", initial, bounds, scale: initial.abs() }
    }

    /// The transformation gives the initial value at the start, stays within the bounds, and its
    /// slope is the derivative of the value (central difference of the closed form).
    #[test]
    fn transformation_is_consistent() {
        for f in [free(Some((3e8, 2e9)), 6.5e8), free(None, 7400.0)] {
            let t0 = f.start();
            assert!((f.value(t0) - f.initial).abs() <= 1e-9 * f.initial);
            for k in -20..=20 {
                let t = t0 + 0.37 * k as f64;
                let p = f.value(t);
                if let Some((lo, hi)) = f.bounds {
                    assert!((lo..=hi).contains(&p));
                }
                let h = 1e-6;
                let fd = (f.value(t + h) - f.value(t - h)) / (2.0 * h);
                assert!((fd - f.slope(t)).abs() <= 1e-6 * f.slope(t0).abs(), "{fd} vs {}", f.slope(t));
            }
        }
    }
}
