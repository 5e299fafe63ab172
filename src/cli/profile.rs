//! `simulate --profile` and `--profile-json FILE`: the run's profile ([`solver::Profile`]) as a
//! report on stderr and as JSON.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::json;

use crate::solver::{self, Profile};

/// Rows of each table in the report.
const TOP: usize = 8;

/// `part / whole` in per cent (0 for an empty whole).
fn pct(part: f64, whole: f64) -> f64 {
    if whole > 0.0 {
        100.0 * part / whole
    } else {
        0.0
    }
}

/// The report printed after the run.
pub(super) fn report(model: &Path, s: &solver::Summary, p: &Profile) -> String {
    let mut o = String::new();
    let st = &s.stats;
    let ms = |x: f64| x * 1e3;
    let _ = writeln!(
        o,
        "profile of {}: {} steps, {} events, solve {:.1} ms",
        model.display(),
        st.steps,
        s.events.len(),
        ms(p.total)
    );
    let _ = writeln!(o, "  where the time went (wall, each part without the parts it calls)  ms      %");
    for (name, secs) in &p.parts {
        let _ = writeln!(o, "    {name:<62} {:>8.1} {:>6.1}", ms(*secs), pct(*secs, p.total));
    }
    let _ = writeln!(o, "    {:<62} {:>8.1} {:>6.1}", "total", ms(p.total), 100.0);
    let _ = writeln!(
        o,
        "  IDA: {} residual and {} Jacobian evaluations, {} linear solver setups and {} solves, {} nonlinear iterations, {} error-test failures, {} convergence failures",
        p.residual_evals, p.jacobian_evals, p.linear_setups, p.linear_solves, st.nonlinear_iters, st.error_test_fails, st.nonlinear_conv_fails
    );
    limiters(&mut o, s, p);
    events(&mut o, p);
    components(&mut o, p);
    o
}

fn limiters(o: &mut String, s: &solver::Summary, p: &Profile) {
    let _ = writeln!(
        o,
        "  what limits the step size: the unknown with the largest weighted local error |w·e| in each step ({} of {} steps had a nonzero estimate; at rest there is none)",
        p.steps, s.stats.steps
    );
    let limiting: Vec<&solver::Limiter> = p.limiters.iter().filter(|l| l.steps > 0).collect();
    for l in limiting.iter().take(TOP) {
        let _ = writeln!(
            o,
            "    {:>6.2} %  {:>7} steps  {}",
            pct(l.steps as f64, p.steps as f64),
            l.steps,
            named(l)
        );
    }
    if limiting.len() > TOP {
        let rest: u64 = limiting[TOP..].iter().map(|l| l.steps).sum();
        let _ = writeln!(
            o,
            "    {:>6.2} %  {rest:>7} steps  {} others",
            pct(rest as f64, p.steps as f64),
            limiting.len() - TOP
        );
    }
    let never: Vec<String> = p.limiters.iter().filter(|l| l.steps == 0).map(named).collect();
    // A large model's list would be thousands of names (the JSON has them all).
    const SHOWN: usize = 12;
    if never.len() > SHOWN {
        let _ = writeln!(
            o,
            "    never: {}, and {} more (all in --profile-json)",
            never[..SHOWN].join(", "),
            never.len() - SHOWN
        );
    } else if !never.is_empty() {
        let _ = writeln!(o, "    never: {}", never.join(", "));
    }
}

/// An unknown's path, with the variables merged into it.
fn named(l: &solver::Limiter) -> String {
    if l.merged_with.is_empty() {
        l.variable.clone()
    } else {
        format!("{} (merged with {})", l.variable, l.merged_with.join(", "))
    }
}

fn events(o: &mut String, p: &Profile) {
    if p.events.is_empty() {
        let _ = writeln!(o, "  no events");
        return;
    }
    let n: u64 = p.events.iter().map(|e| e.events).sum();
    let _ = writeln!(
        o,
        "  events: {n} events, {} restarts; the cost of a restart is the work from its start until a step is as long as the last one before it",
        p.restarts
    );
    let _ = writeln!(
        o,
        "    {:>6} {:>8} {:>9} {:>7} {:>9} {:>9} {:>8}  what",
        "events", "restarts", "recovered", "steps", "residuals", "Jacobians", "ms"
    );
    for e in p.events.iter().take(TOP) {
        let _ = writeln!(
            o,
            "    {:>6} {:>8} {:>9} {:>7} {:>9} {:>9} {:>8.1}  {}",
            e.events,
            e.restarts,
            e.recovered,
            e.steps,
            e.residual_evals,
            e.jacobian_evals,
            e.seconds * 1e3,
            e.what
        );
    }
    if p.events.len() > TOP {
        let _ = writeln!(o, "    … {} more kinds (all in --profile-json)", p.events.len() - TOP);
    }
}

fn components(o: &mut String, p: &Profile) {
    let total: f64 = p.components.iter().map(|c| c.seconds).sum();
    let _ = writeln!(
        o,
        "  residual by part: {} of {} evaluations timed part by part (every {}th, each component {} times in a row; {} dropped: the first and the interrupted) and scaled to all; the other parts share the rest of its {:.1} ms",
        p.samples + p.samples_dropped,
        p.residual_evals,
        solver::SAMPLE_EVERY,
        crate::compiler::REPEAT,
        p.samples_dropped,
        total * 1e3
    );
    for c in p.components.iter().take(TOP) {
        let _ = writeln!(
            o,
            "    {:<24} {:<20} {:>8.2} ms {:>6.1} %",
            c.name,
            c.type_name,
            c.seconds * 1e3,
            pct(c.seconds, total)
        );
    }
}

/// The profile as JSON: times in seconds, counts, names.
pub(super) fn to_json(model: &Path, s: &solver::Summary, p: &Profile) -> serde_json::Value {
    json!({
        "model": model.display().to_string(),
        "steps": s.stats.steps,
        "events_logged": s.events.len(),
        "error_test_failures": s.stats.error_test_fails,
        "convergence_failures": s.stats.nonlinear_conv_fails,
        "total_s": p.total,
        "parts": p.parts.iter().map(|(name, secs)| json!({"part": name, "s": secs})).collect::<Vec<_>>(),
        "residual_evals": p.residual_evals,
        "jacobian_evals": p.jacobian_evals,
        "linear_setups": p.linear_setups,
        "linear_solves": p.linear_solves,
        "ida_residual_evals": s.stats.residual_evals,
        "ida_jacobian_evals": s.stats.jacobian_evals,
        "ida_linear_setups": s.stats.linear_setups,
        "ida_nonlinear_iterations": s.stats.nonlinear_iters,
        "limiter_steps": p.steps,
        "limiters": p.limiters.iter().map(|l| json!({
            "variable": l.variable,
            "merged_with": l.merged_with,
            "steps": l.steps,
            "share": pct(l.steps as f64, p.steps as f64) / 100.0,
        })).collect::<Vec<_>>(),
        "restarts": p.restarts,
        "events": p.events.iter().map(|e| json!({
            "what": e.what,
            "events": e.events,
            "restarts": e.restarts,
            "recovered": e.recovered,
            "steps": e.steps,
            "residual_evals": e.residual_evals,
            "jacobian_evals": e.jacobian_evals,
            "s": e.seconds,
        })).collect::<Vec<_>>(),
        "residual_samples": p.samples,
        "residual_samples_dropped": p.samples_dropped,
        "sample_every": solver::SAMPLE_EVERY,
        "components": p.components.iter().map(|c| json!({
            "name": c.name,
            "type": c.type_name,
            "s": c.seconds,
        })).collect::<Vec<_>>(),
    })
}

/// Writes [`to_json`] to `path`.
pub(super) fn write_json(path: &Path, model: &Path, s: &solver::Summary, p: &Profile) -> Result<(), String> {
    let text = serde_json::to_string_pretty(&to_json(model, s, p)).map_err(|e| e.to_string())?;
    std::fs::write(path, text + "\n").map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}
