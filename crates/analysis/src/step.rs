//! Step-response metrics: rise time, overshoot, settling time, final value.
//!
//! For a response `y(t)` to a step at `t_step`, with `y0 = y(t_step)` and the final value `yf` (the
//! last sample), the normalised response is `s = (y − y0)/(yf − y0)`, going from 0 to 1:
//!
//! - **rise time** (10–90 %): from the first time `s` reaches 0.1 to the first time it reaches 0.9;
//! - **overshoot**: `max(s) − 1` after `t_step`, in percent of the step, 0 if `s` never exceeds 1;
//! - **settling time** (2 %): from `t_step` to the time after which `|s − 1| ≤ 0.02` for good;
//! - crossing times are interpolated linearly between samples.
//!
//! Without a given step time, `t_step` is taken where the response starts: the last time before
//! it first leaves the band `|s| ≤ 0.001` (the first sample if it never stays in it). That is the
//! input's step time for a response without dead time, and later by the dead time otherwise: give
//! the input's step time for settling times measured from the command.

/// Band around the initial value that a response leaves when it starts (fraction of the step).
const START_BAND: f64 = 1e-3;
/// Settling band (fraction of the step).
pub const SETTLING_BAND: f64 = 0.02;

/// Metrics of one step response (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// Step time [s], given or detected.
    pub t_step: f64,
    /// Value at the step time.
    pub initial: f64,
    /// Final value (last sample).
    pub final_value: f64,
    /// First time at 10 % of the step [s].
    pub t10: f64,
    /// First time at 90 % of the step [s].
    pub t90: f64,
    /// `t90 − t10` [s].
    pub rise_time: f64,
    /// Overshoot [% of the step].
    pub overshoot: f64,
    /// Time of the largest normalised value [s].
    pub t_peak: f64,
    /// Time from `t_step` until the response stays within 2 % of the step around the final value [s].
    pub settling_time: f64,
}

/// First time after index `from` at which `s` reaches `level` (from below), interpolated.
fn first_reach(t: &[f64], s: &[f64], from: usize, level: f64) -> Option<f64> {
    let k = (from..s.len()).find(|&k| s[k] >= level)?;
    if k == from || s[k - 1] >= level {
        return Some(t[k]);
    }
    let f = (level - s[k - 1]) / (s[k] - s[k - 1]);
    Some(t[k - 1] + f * (t[k] - t[k - 1]))
}

/// Metrics of the step response `y(t)`, or `None` when there is no step to measure: fewer than
/// two samples, or a final value equal to the initial one.
pub fn step_metrics(t: &[f64], y: &[f64], t_step: Option<f64>) -> Option<StepMetrics> {
    let n = t.len().min(y.len());
    if n < 2 {
        return None;
    }
    let (t, y) = (&t[..n], &y[..n]);
    // Index of the step: the last sample at or before a given step time.
    let given = t_step.map(|ts| t.partition_point(|&x| x <= ts).saturating_sub(1));
    let k0 = given.unwrap_or(0);
    let (y0, yf) = (y[k0], y[n - 1]);
    let delta = yf - y0;
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if delta == 0.0 || delta.abs() <= 1e-12 * scale {
        return None;
    }
    let s: Vec<f64> = y.iter().map(|v| (v - y0) / delta).collect();
    let k_step = match given {
        Some(k) => k,
        None => {
            let leave = (0..n).find(|&k| s[k].abs() > START_BAND).unwrap_or(0);
            leave.saturating_sub(1)
        }
    };
    let t_step = t_step.unwrap_or(t[k_step]);
    let t10 = first_reach(t, &s, k_step, 0.1)?;
    let t90 = first_reach(t, &s, k_step, 0.9)?;
    let (k_peak, s_peak) =
        (k_step..n)
            .map(|k| (k, s[k]))
            .fold((k_step, f64::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b });
    // The last sample outside the band; the response settles where it re-enters it.
    let t_settle = match (k_step..n).rev().find(|&k| (s[k] - 1.0).abs() > SETTLING_BAND) {
        None => t_step,
        Some(k) => {
            // s[k] is outside, s[k + 1] inside (the last sample, s = 1, is inside).
            let (a, b) = ((s[k] - 1.0).abs(), (s[k + 1] - 1.0).abs());
            let f = (a - SETTLING_BAND) / (a - b);
            t[k] + f * (t[k + 1] - t[k])
        }
    };
    Some(StepMetrics {
        t_step,
        initial: y0,
        final_value: yf,
        t10,
        t90,
        rise_time: t90 - t10,
        overshoot: 100.0 * (s_peak - 1.0).max(0.0),
        t_peak: t[k_peak],
        settling_time: t_settle - t_step,
    })
}

/// Share of the signal's range by which the final value must differ from the initial one for the
/// signal to have settled to a *new* level (see [`looks_like_step`]).
pub const NEW_LEVEL: f64 = 0.5;
/// Closing share of the time after the step over which a step response must stay in the settling
/// band (see [`looks_like_step`]).
pub const SETTLED_SPAN: f64 = 0.1;

/// Whether `y(t)` settles to a new level after the step, so that rise time, overshoot and settling
/// time describe it. From the step (the sample at or before `t_step`, or the first sample) to the
/// end, with `y0` the value at the step, `yf` the last value and `range = max y − min y`:
///
/// - **a new level**: `|yf − y0| ≥ 0.5·range` ([`NEW_LEVEL`]). Overshoots up to 100 % pass, while a
///   signal that goes up and comes back (a velocity while a position steps, a pressure pulse) has
///   a net change that is a small part of its range, and its "overshoot" relative to that change
///   would be meaningless (275 005 % for the EHA's piston velocity). So does a signal that goes
///   through several levels;
/// - **settled**: over the last 10 % of the time after the step ([`SETTLED_SPAN`]) it stays
///   within the 2 % settling band around `yf`, so that `yf` is the final value and not a sample of
///   a signal still moving (a ramp, an oscillation, a run stopped too early);
/// - at least 10 samples, and a change larger than rounding (10⁻⁹ of the signal's size).
///
/// Time, not sample count, measures the closing span: a variable-step export has many samples
/// where the signal moves and few where it rests.
pub fn looks_like_step(t: &[f64], y: &[f64], t_step: Option<f64>) -> bool {
    let n = t.len().min(y.len());
    let k0 = t_step.map_or(0, |ts| t[..n].partition_point(|&x| x <= ts).saturating_sub(1));
    if n < 10 || n - k0 < 10 {
        return false;
    }
    let (t, y) = (&t[k0..n], &y[k0..n]);
    let (y0, yf) = (y[0], y[y.len() - 1]);
    let delta = yf - y0;
    let (lo, hi) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let scale = lo.abs().max(hi.abs());
    if delta == 0.0 || delta.abs() <= 1e-9 * scale || delta.abs() < NEW_LEVEL * (hi - lo) {
        return false;
    }
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let from = t1 - SETTLED_SPAN * (t1 - t0);
    t.iter().zip(y).filter(|&(&tk, _)| tk >= from).all(|(_, v)| ((v - yf) / delta).abs() <= SETTLING_BAND)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit step response of `ωn²/(s² + 2ζωn·s + ωn²)`, underdamped.
    fn second_order(zeta: f64, wn: f64, t: f64) -> f64 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let phi = (1.0 - zeta * zeta).sqrt().atan2(zeta);
        1.0 - (-zeta * wn * t).exp() * (wd * t + phi).sin() / (1.0 - zeta * zeta).sqrt()
    }

    /// Bisection for the first time in `[a, b]` where `f` reaches `level` (f increasing there).
    fn solve(f: impl Fn(f64) -> f64, level: f64, mut a: f64, mut b: f64) -> f64 {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if f(m) < level {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    #[test]
    fn second_order_overshoot_rise_and_peak_match_the_closed_form() {
        // ζ·ωn = 15 /s: by t = 2 s the response is within e^(−30) of its final value, so the last
        // sample is the final value to rounding.
        let (zeta, wn) = (0.3, 50.0);
        let t: Vec<f64> = (0..=200_000).map(|k| k as f64 * 1e-5).collect(); // 0–2 s
        let y: Vec<f64> = t.iter().map(|&t| 3.0 + 2.0 * second_order(zeta, wn, t)).collect();
        let m = step_metrics(&t, &y, Some(0.0)).unwrap();
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        // Peak at π/ωd with overshoot exp(−πζ/√(1−ζ²)).
        let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        // The sampled peak lies within half a sample of the true one: ≈ ωn²·(5e-6 s)²/2 low.
        assert!((m.overshoot - os).abs() < 1e-4, "overshoot {} vs {os}", m.overshoot);
        assert!((m.t_peak - std::f64::consts::PI / wd).abs() <= 1e-5, "peak at {}", m.t_peak);
        // 10 % and 90 % times: the first crossings of the closed form, found by bisection before
        // the peak (where the response is increasing).
        let tp = std::f64::consts::PI / wd;
        let t10 = solve(|t| second_order(zeta, wn, t), 0.1, 0.0, tp);
        let t90 = solve(|t| second_order(zeta, wn, t), 0.9, 0.0, tp);
        assert!((m.t10 - t10).abs() < 1e-8 && (m.t90 - t90).abs() < 1e-8, "{m:?} vs {t10} {t90}");
        assert!((m.rise_time - (t90 - t10)).abs() < 1e-8);
        assert_eq!((m.initial, m.t_step), (3.0, 0.0));
        // 2 % settling: the last time |y − 1| = 0.02, found on a fine grid of the closed form
        // (the envelope bound e^(−ζωn·t)/√(1−ζ²) = 0.02 gives an upper limit).
        let envelope = -(0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
        let last_out = (0..=2_000_000)
            .map(|k| k as f64 * 1e-6)
            .filter(|&t| (second_order(zeta, wn, t) - 1.0).abs() > 0.02)
            .fold(0.0, f64::max);
        assert!(last_out < envelope);
        assert!((m.settling_time - last_out).abs() < 2e-5, "settling {} vs {last_out}", m.settling_time);
    }

    #[test]
    fn first_order_step_from_detected_start() {
        // y = 1 − e^(−(t − 1)/τ) from t = 1: rise τ·ln 9, no overshoot, settling τ·ln 50.
        let tau = 0.2;
        // 0–6 s: the last sample is within e^(−25) of the final value.
        let t: Vec<f64> = (0..=60_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> =
            t.iter().map(|&t| if t < 1.0 { 0.0 } else { 1.0 - (-(t - 1.0) / tau).exp() }).collect();
        let m = step_metrics(&t, &y, None).unwrap();
        assert!((m.t_step - 1.0).abs() < 1e-3, "{m:?}");
        assert!((m.rise_time - tau * 9f64.ln()).abs() < 1e-6, "{m:?}");
        assert_eq!(m.overshoot, 0.0);
        // Settling is measured from the detected start, within a sample of t = 1.
        assert!((m.t_step + m.settling_time - (1.0 + tau * 50f64.ln())).abs() < 1e-6, "{m:?}");
        assert!(looks_like_step(&t, &y, None) && looks_like_step(&t, &y, Some(1.0)));
    }

    #[test]
    fn not_a_step() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-3).collect();
        let pulse: Vec<f64> = t.iter().map(|&t| if (0.2..0.4).contains(&t) { 1.0 } else { 0.0 }).collect();
        assert!(!looks_like_step(&t, &pulse, None));
        assert!(step_metrics(&t, &pulse, None).is_none());
        let ringing: Vec<f64> = t.iter().map(|&t| (t * 100.0).sin() + t).collect();
        assert!(!looks_like_step(&t, &ringing, None));
        let two_steps: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.3 {
                    0.0
                } else if t < 0.6 {
                    3.0
                } else {
                    -1.0
                }
            })
            .collect();
        assert!(!looks_like_step(&t, &two_steps, None));
        // A ramp, and a first-order response stopped at one time constant, are still moving.
        let ramp: Vec<f64> = t.to_vec();
        assert!(!looks_like_step(&t, &ramp, None));
        let early: Vec<f64> = t.iter().map(|&t| 1.0 - (-t).exp()).collect();
        assert!(!looks_like_step(&t, &early, None));
        // A 60 % overshoot that has died out by the end is a step.
        let ringing_step: Vec<f64> = t.iter().map(|&t| 1.0 - (-20.0 * t).exp() * (50.0 * t).cos()).collect();
        assert!(looks_like_step(&t, &ringing_step, None));
        // The closing 10 % is measured in time: 900 samples crowded in the first 0.1 s of a 1 s
        // run, 100 in the rest, and a response that moves during the last 0.1 s is no step.
        let crowded: Vec<f64> = (0..1000)
            .map(|k| if k < 900 { k as f64 * 1e-4 } else { 0.09 + (k - 899) as f64 * 0.0091 })
            .collect();
        let late: Vec<f64> = crowded.iter().map(|&t| if t < 0.95 { 1.0 } else { 1.5 }).collect();
        assert!(late.iter().filter(|&&v| v == 1.5).count() < 10);
        assert!(!looks_like_step(&crowded, &late, None));
    }
}
