//! What a fit found: the values, their standard errors and correlations from the final
//! Jacobian, whether the data determines them, and the report as a table and as JSON.
//!
//! With `m` residuals, `n` parameters, the Jacobian `J` in the parameters at the result and the
//! cost `½·Σr²`, the residual variance is `s² = Σr² / (m − n)` and the covariance of the values
//! `s²·(JᵀJ)⁻¹` (the Gauss–Newton approximation: residuals independent, of equal variance after
//! the weights). The inverse is taken through the singular values of `J` with its columns scaled
//! to unit length, which is also how a parameter that the data cannot determine shows: a column
//! that is zero (the fitted signals do not depend on it), or a smallest singular value of the
//! scaled `J` below 1e-6 of the largest (a combination of parameters that leaves the residuals
//! unchanged: a flat direction), or a correlation beyond ±0.999.

use nalgebra::DMatrix;
use serde_json::{json, Map, Value};

use super::free::Free;

/// The statistics at the result.
#[derive(Clone, Debug)]
pub(super) struct Statistics {
    pub(super) std_errors: Vec<f64>,
    pub(super) correlation: Vec<Vec<f64>>,
    /// The scaled Jacobian's singular values, largest first.
    pub(super) singular: Vec<f64>,
    /// What the data cannot determine, in words; empty when it determines every parameter.
    pub(super) unidentifiable: Vec<String>,
}

/// The statistics for the Jacobian `j` (rows: residuals) at the values `p` with cost `cost`.
pub(super) fn statistics(j: &DMatrix<f64>, cost: f64, frees: &[Free], p: &[f64]) -> Statistics {
    let (m, n) = j.shape();
    let norms: Vec<f64> = (0..n).map(|k| j.column(k).norm()).collect();
    // Whether a parameter has an effect is judged on its relative sensitivity |p|·‖∂r/∂p‖, which
    // does not depend on its unit (a bulk modulus in Pa beside a leakage in m³/(s·Pa) differ by
    // 1e20 in ‖∂r/∂p‖ alone).
    let relative: Vec<f64> = (0..n).map(|k| norms[k] * frees[k].magnitude(p[k])).collect();
    let biggest = relative.iter().copied().fold(0.0, f64::max);
    let mut unidentifiable = Vec::new();
    if m < n {
        unidentifiable.push(format!("{m} residuals cannot determine {n} parameters"));
    }
    let mut scaled = j.clone();
    for k in 0..n {
        if relative[k] <= 1e-12 * biggest || norms[k] == 0.0 {
            unidentifiable.push(format!("`{}`: the fitted signals do not depend on it", frees[k].path));
            scaled.column_mut(k).fill(0.0);
        } else {
            scaled.column_mut(k).scale_mut(1.0 / norms[k]);
        }
    }
    let svd = scaled.clone().svd(false, true);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let singular: Vec<f64> = order.iter().map(|&k| svd.singular_values[k]).collect();
    let vt = svd.v_t.expect("V was asked for");
    let smax = singular.first().copied().unwrap_or(0.0);
    // (ĴᵀĴ)⁻¹ = V Σ⁻² Vᵀ over the singular values that are not negligible.
    let mut inv = DMatrix::<f64>::zeros(n, n);
    // The correlations from every direction, a flat one included (its singular value floored at
    // 1e-16 of the largest): along a flat direction the estimates move together, and that is
    // what their correlation says (RC's R and C: −1).
    let mut inv_all = DMatrix::<f64>::zeros(n, n);
    for (&k, &s) in order.iter().zip(&singular) {
        let v = vt.row(k).transpose();
        let s = s.max(1e-16 * smax);
        if s > 0.0 {
            inv_all += (&v * v.transpose()) / (s * s);
        }
    }
    // Parameters in a flat direction: their standard error is unbounded.
    let mut flat = vec![m < n; n];
    for (&k, &s) in order.iter().zip(&singular) {
        if s > 1e-6 * smax && s > 0.0 {
            let v = vt.row(k).transpose();
            inv += (&v * v.transpose()) / (s * s);
        } else {
            let v = vt.row(k);
            for (i, f) in flat.iter_mut().enumerate() {
                *f |= v[i].abs() > 0.05;
            }
            let combo: Vec<String> = (0..n)
                .filter(|&i| v[i].abs() > 0.05)
                .map(|i| format!("{:+.3}·{}", v[i], frees[i].path))
                .collect();
            if combo.len() > 1 {
                unidentifiable.push(format!(
                    "a flat direction: {} (relative to each parameter's sensitivity) leaves the residuals \
                     unchanged to {:.1e} of the largest direction",
                    combo.join(" "),
                    s / smax.max(f64::MIN_POSITIVE)
                ));
            }
        }
    }
    let s2 = if m > n { 2.0 * cost / (m - n) as f64 } else { f64::NAN };
    let mut std_errors = vec![f64::NAN; n];
    let mut correlation = vec![vec![f64::NAN; n]; n];
    for a in 0..n {
        if flat[a] {
            std_errors[a] = f64::INFINITY;
        } else if norms[a] > 0.0 && inv[(a, a)] > 0.0 {
            std_errors[a] = (s2 * inv[(a, a)]).sqrt() / norms[a];
        }
        for b in 0..n {
            let d = (inv_all[(a, a)] * inv_all[(b, b)]).sqrt();
            if d > 0.0 && norms[a] > 0.0 && norms[b] > 0.0 {
                correlation[a][b] = inv_all[(a, b)] / d;
            }
        }
    }
    for a in 0..n {
        for b in a + 1..n {
            let r = correlation[a][b];
            if r.abs() > 0.999 && !(flat[a] && flat[b]) {
                unidentifiable.push(format!(
                    "`{}` and `{}` are correlated {r:+.4}: the data determines a combination of them, not each",
                    frees[a].path, frees[b].path
                ));
            }
        }
    }
    Statistics { std_errors, correlation, singular, unidentifiable }
}

/// One stage of the growing horizon.
#[derive(Clone, Debug)]
pub(super) struct Stage {
    /// The data up to this time [s].
    pub(super) to: f64,
    pub(super) points: usize,
    pub(super) runs: usize,
    /// The stage's best cost, and its values.
    pub(super) cost: f64,
    pub(super) parameters: Vec<f64>,
    pub(super) termination: String,
}

/// Everything the report says.
pub(super) struct Outcome<'a> {
    pub(super) frees: &'a [Free],
    pub(super) fitted: &'a [f64],
    pub(super) stats: &'a Statistics,
    pub(super) cost_initial: f64,
    pub(super) cost_final: f64,
    pub(super) points: usize,
    pub(super) iterations: usize,
    pub(super) simulations: usize,
    pub(super) gradient: &'static str,
    pub(super) termination: String,
    pub(super) converged: bool,
    pub(super) signals: Vec<(String, String, f64, bool)>,
    pub(super) left_out: usize,
    pub(super) wall_s: f64,
    pub(super) interrupted: bool,
    /// Every run the optimiser asked for, in order.
    pub(super) trials: &'a [super::problem::Trial],
    pub(super) stages: &'a [Stage],
}

fn rms(cost: f64, m: usize) -> f64 {
    (2.0 * cost / m.max(1) as f64).sqrt()
}

/// The report as JSON (see the command's documentation for its fields).
pub(super) fn json(o: &Outcome) -> Value {
    let by_path = |vals: &dyn Fn(usize) -> Value| {
        let mut m = Map::new();
        for (k, f) in o.frees.iter().enumerate() {
            m.insert(f.path.clone(), vals(k));
        }
        Value::Object(m)
    };
    let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    json!({
        "parameters": by_path(&|k| num(o.fitted[k])),
        "std_errors": by_path(&|k| num(o.stats.std_errors[k])),
        "correlation": o.stats.correlation.iter().map(|r| r.iter().map(|&v| num(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "order": o.frees.iter().map(|f| f.path.clone()).collect::<Vec<_>>(),
        "initial": by_path(&|k| num(o.frees[k].initial)),
        "units": by_path(&|k| json!(o.frees[k].unit)),
        "bounds": by_path(&|k| o.frees[k].bounds.map_or(Value::Null, |(lo, hi)| json!([lo, hi]))),
        "at_bound": by_path(&|k| json!(o.frees[k].at_bound(o.fitted[k]))),
        "cost_initial": num(o.cost_initial),
        "cost_final": num(o.cost_final),
        "rms_initial": num(rms(o.cost_initial, o.points)),
        "rms_final": num(rms(o.cost_final, o.points)),
        "iterations": o.iterations,
        "simulations": o.simulations,
        "gradient": o.gradient,
        "termination": o.termination,
        "converged": o.converged,
        "interrupted": o.interrupted,
        "identifiable": o.stats.unidentifiable.is_empty(),
        "unidentifiable": o.stats.unidentifiable,
        "singular_values": o.stats.singular.iter().map(|&v| num(v)).collect::<Vec<_>>(),
        "points": o.points,
        "rows_left_out": o.left_out,
        "signals": o.signals.iter().map(|(n, u, w, d)| json!({"name": n, "unit": u, "weight": w, "default_weight": d})).collect::<Vec<_>>(),
        "wall_s": o.wall_s,
        "stages": o.stages.iter().map(|st| {
            let mut p = Map::new();
            for (f, v) in o.frees.iter().zip(&st.parameters) {
                p.insert(f.path.clone(), num(*v));
            }
            json!({"to": st.to, "points": st.points, "runs": st.runs, "cost": num(st.cost), "parameters": p, "termination": st.termination})
        }).collect::<Vec<_>>(),
        "runs": o.trials.iter().map(|t| {
            let mut p = Map::new();
            for (f, v) in o.frees.iter().zip(&t.p) {
                p.insert(f.path.clone(), num(*v));
            }
            match &t.cost {
                Ok(c) => json!({"parameters": p, "cost": num(*c)}),
                Err(e) => json!({"parameters": p, "error": e}),
            }
        }).collect::<Vec<_>>(),
    })
}

/// The report as a table, for the terminal.
pub(super) fn table(o: &Outcome) -> String {
    let mut s = String::new();
    let w = o.frees.iter().map(|f| f.path.len()).max().unwrap_or(9).max(9);
    s.push_str(&format!(
        "{:w$}  {:>16}  {:>16}  {:>11}  {}\n",
        "parameter", "initial", "fitted", "std error", "unit"
    ));
    for (k, f) in o.frees.iter().enumerate() {
        let flag = if f.at_bound(o.fitted[k]) { "  (at its bound)" } else { "" };
        s.push_str(&format!(
            "{:w$}  {:>16.9e}  {:>16.9e}  {:>11.3e}  {}{flag}\n",
            f.path, f.initial, o.fitted[k], o.stats.std_errors[k], f.unit
        ));
    }
    s.push_str(&format!(
        "cost ½Σr² {:.6e} → {:.6e}; rms residual {:.3e} → {:.3e} (of each signal's range, with the default weights)\n",
        o.cost_initial,
        o.cost_final,
        rms(o.cost_initial, o.points),
        rms(o.cost_final, o.points)
    ));
    s.push_str(&format!(
        "{} iterations, {} simulations ({} gradients), {} points, {:.2} s; {}\n",
        o.iterations, o.simulations, o.gradient, o.points, o.wall_s, o.termination
    ));
    if o.frees.len() > 1 {
        s.push_str("correlation:\n");
        for (k, row) in o.stats.correlation.iter().enumerate() {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:+.4}")).collect();
            s.push_str(&format!("  {:w$}  {}\n", o.frees[k].path, cells.join("  ")));
        }
    }
    s
}
