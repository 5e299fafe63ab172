//! The cases of a study, numbered deterministically: case `i`'s parameters depend only on the
//! specs, the method, the sample count, the seed and `i`.
//!
//! - **grid**: the cartesian product of the fixed values, in the order of `--vary`, the last one
//!   varying fastest (case 0 is every first value).
//! - **random**: case `i` draws from its own ChaCha8 stream (`seed`, stream `i`), one number per
//!   `--vary` in order: `uniform(a,b)` is `a + (b − a)·u`, `normal` is rand_distr's, and a list is
//!   one of its values, each equally likely.
//! - **lhs** (Latin hypercube): each parameter's probability range is cut into `samples` strata
//!   of equal probability; a permutation per parameter (from stream `2⁶³ + j` of the seed) gives
//!   case `i` its stratum, and a uniform number from case `i`'s stream its place inside it. So each
//!   stratum of each parameter holds exactly one case. The place is mapped through the inverse
//!   CDF (a list: the value at that quantile).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;

use super::spec::{Spec, Vary};

/// How cases are made from the specs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The cartesian product of fixed values (`a..b:n`, lists).
    Grid,
    /// Latin hypercube sampling: one case in each of `--samples` strata of every parameter.
    Lhs,
    /// Independent random samples.
    Random,
}

/// The parameter values of every case, in SI: `cases[i][j]` is case `i`'s value of `vary[j]`.
pub(super) fn cases(
    vary: &[Vary],
    method: Method,
    samples: Option<usize>,
    seed: u64,
) -> Result<Vec<Vec<f64>>, String> {
    match method {
        Method::Grid => {
            if samples.is_some() {
                return Err(
                    "--samples is for --method random or lhs; a grid has one case per combination".into()
                );
            }
            grid(vary)
        }
        Method::Random | Method::Lhs => {
            let n = samples
                .ok_or_else(|| format!("--method {} needs --samples N, the number of cases", name(method)))?;
            if n == 0 {
                return Err("--samples must be at least 1".into());
            }
            Ok(if method == Method::Lhs { lhs(vary, n, seed) } else { random(vary, n, seed) })
        }
    }
}

fn name(m: Method) -> &'static str {
    match m {
        Method::Grid => "grid",
        Method::Lhs => "lhs",
        Method::Random => "random",
    }
}

/// Most cases one study may have (a guard against a grid that would never end).
const MAX_CASES: usize = 100_000_000;

fn grid(vary: &[Vary]) -> Result<Vec<Vec<f64>>, String> {
    let mut lists = Vec::new();
    for v in vary {
        match &v.spec {
            Spec::Values(values) => lists.push(values),
            _ => {
                return Err(format!(
                    "`--vary {}={}` is a distribution: it needs --method random or lhs with --samples N",
                    v.path, v.text
                ))
            }
        }
    }
    let total = lists.iter().try_fold(1usize, |n, l| n.checked_mul(l.len()).filter(|&n| n <= MAX_CASES));
    let total = total.ok_or_else(|| format!("the grid has more than {MAX_CASES} cases"))?;
    Ok((0..total)
        .map(|i| {
            let mut rest = i;
            let mut row = vec![0.0; lists.len()];
            for (j, l) in lists.iter().enumerate().rev() {
                row[j] = l[rest % l.len()];
                rest /= l.len();
            }
            row
        })
        .collect())
}

/// Case `i`'s generator.
fn case_rng(seed: u64, i: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(i as u64);
    rng
}

fn random(vary: &[Vary], n: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            let mut rng = case_rng(seed, i);
            vary.iter()
                .map(|v| match &v.spec {
                    Spec::Values(values) => values[rng.random_range(0..values.len())],
                    Spec::Uniform { a, b } => a + (b - a) * rng.random::<f64>(),
                    Spec::Normal { mean, sd } => {
                        rand_distr::Normal::new(*mean, *sd).expect("sd ≥ 0 checked").sample(&mut rng)
                    }
                })
                .collect()
        })
        .collect()
}

fn lhs(vary: &[Vary], n: usize, seed: u64) -> Vec<Vec<f64>> {
    let strata: Vec<Vec<usize>> = (0..vary.len())
        .map(|j| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream((1u64 << 63) + j as u64);
            let mut p: Vec<usize> = (0..n).collect();
            p.shuffle(&mut rng);
            p
        })
        .collect();
    (0..n)
        .map(|i| {
            let mut rng = case_rng(seed, i);
            vary.iter()
                .zip(&strata)
                .map(|(v, perm)| {
                    let u = (perm[i] as f64 + rng.random::<f64>()) / n as f64;
                    quantile(&v.spec, u)
                })
                .collect()
        })
        .collect()
}

/// The value of `spec` at probability `u` in `[0, 1)`.
fn quantile(spec: &Spec, u: f64) -> f64 {
    match spec {
        Spec::Values(values) => values[((u * values.len() as f64) as usize).min(values.len() - 1)],
        Spec::Uniform { a, b } => a + (b - a) * u,
        Spec::Normal { mean, sd } => mean + sd * inverse_normal_cdf(u),
    }
}

/// Φ⁻¹(p), the standard normal quantile: Acklam's rational approximation (relative error below
/// 1.2e-9) refined by one step of Halley's method on `Φ(x) − p` with libm's `erfc`, which brings
/// it to rounding. `p = 0` gives −∞ (a uniform number is never 1).
pub(super) fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e = Φ(x) − p, u = e·√(2π)·exp(x²/2).
    let e = 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vary(spec: Spec) -> Vary {
        Vary { path: "r.r".into(), text: String::new(), unit: "Ohm", spec }
    }

    /// Φ⁻¹ at quantiles as scipy 1.17.1's `scipy.stats.norm.ppf` gives them (its `ndtri`, Cephes).
    #[test]
    fn inverse_normal_cdf_matches_the_table() {
        for (p, x) in
            [(0.5, 0.0), (0.975, 1.959963984540054), (0.9, 1.2815515655446004), (0.001, -3.090232306167813)]
        {
            assert!((inverse_normal_cdf(p) - x).abs() < 1e-14, "p = {p}: {}", inverse_normal_cdf(p));
        }
    }

    #[test]
    fn grid_is_the_product_in_order() {
        let v = [vary(Spec::Values(vec![1.0, 2.0])), vary(Spec::Values(vec![10.0, 20.0, 30.0]))];
        let c = cases(&v, Method::Grid, None, 0).unwrap();
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], [1.0, 10.0]);
        assert_eq!(c[1], [1.0, 20.0]);
        assert_eq!(c[5], [2.0, 30.0]);
    }

    #[test]
    fn lhs_puts_one_case_in_each_stratum() {
        let v = [vary(Spec::Uniform { a: 0.0, b: 10.0 }), vary(Spec::Normal { mean: 0.0, sd: 1.0 })];
        let c = cases(&v, Method::Lhs, Some(50), 3).unwrap();
        let mut seen = [vec![0; 50], vec![0; 50]];
        for row in &c {
            seen[0][(row[0] / 10.0 * 50.0) as usize] += 1;
            let p = 0.5 * libm::erfc(-row[1] / std::f64::consts::SQRT_2);
            seen[1][(p * 50.0) as usize] += 1;
        }
        assert!(seen.iter().all(|s| s.iter().all(|&k| k == 1)), "{seen:?}");
    }
}
