//! `--vary COMP.PARAM=SPEC`: what a sweep varies, parsed and checked against the model once.
//!
//! | SPEC | values |
//! |---|---|
//! | `a..b:n` | `n` evenly spaced values from `a` to `b`, both included (`n = 1`: `a`) |
//! | `v1,v2,v3` | the list, in its order |
//! | `normal(mean,sd)` | sampled (`--method random` or `lhs`) |
//! | `uniform(a,b)` | sampled, `a ≤ x < b` |
//!
//! A unit may follow the whole spec after a space (`5e8,6.5e8 Pa`, `1..2:3 kOhm`,
//! `normal(6.5e8,3e7) Pa`); it applies to every number and must have the parameter's dimension.
//! Without one the numbers are SI. Units are multiplicative (Kirchhoff has no offset units), so
//! a standard deviation converts like a value.

use crate::model::units::Unit;
use crate::netlist::Netlist;

/// One `--vary`, in SI.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Vary {
    /// `component.parameter`.
    pub(super) path: String,
    /// The spec as the user wrote it (recorded in `study.json`).
    pub(super) text: String,
    /// The parameter's SI unit (for the summary's column metadata).
    pub(super) unit: &'static str,
    pub(super) spec: Spec,
}

/// The values of one varied parameter, SI.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Spec {
    /// Fixed values (a range or a list): crossed in a grid, chosen uniformly when sampled.
    Values(Vec<f64>),
    /// A normal distribution.
    Normal { mean: f64, sd: f64 },
    /// A uniform distribution on `[a, b)`.
    Uniform { a: f64, b: f64 },
}

/// Parses `COMP.PARAM=SPEC` and checks it against `nl`: the parameter exists and is a scalar, the
/// unit has its dimension, every fixed value passes the parameter's own check. The error names
/// what is wrong in the words of the command line.
pub(super) fn parse_vary(arg: &str, nl: &Netlist) -> Result<Vary, String> {
    let what = format!("`--vary {arg}`");
    let (path, text) = arg
        .split_once('=')
        .ok_or_else(|| format!("{what}: expected COMPONENT.PARAMETER=SPEC (e.g. `r.r=1..2:5 kOhm`)"))?;
    let (path, text) = (path.trim(), text.trim());
    let param = scalar_param(path, nl, &what)?;
    let (body, unit_text) = split_unit(text);
    let factor = match unit_text {
        None => 1.0,
        Some(u) => unit_factor(u, param, &what)?,
    };
    let spec = parse_spec(body, factor).map_err(|m| format!("{what}: {m}"))?;
    if let Spec::Values(values) = &spec {
        for &v in values {
            param.check.check(v).map_err(|m| format!("{what}: the value {v} (SI): `{}` {m}", param.name))?;
        }
    }
    Ok(Vary { path: path.to_string(), text: text.to_string(), unit: param.unit, spec })
}

/// The spec of scalar parameter `path`, or the netlist's own diagnostic for an unknown component
/// or parameter (with its "did you mean").
pub(in crate::cli) fn scalar_param(
    path: &str,
    nl: &Netlist,
    what: &str,
) -> Result<&'static crate::model::ParamSpec, String> {
    let found = path.rsplit_once('.').and_then(|(c, p)| {
        let decl = nl.component(c)?;
        decl.ty.params.iter().find(|s| s.name == p)
    });
    match found {
        Some(s) if s.kind == crate::model::param::Kind::Scalar => Ok(s),
        Some(_) => Err(format!("{what}: `{path}` is a list parameter; a sweep varies scalars")),
        None => {
            // The netlist says why (no such component or parameter, with a suggestion).
            let mut probe = nl.clone();
            let d = probe.set_parameter_si(path, 0.0).expect_err("an unknown parameter is refused");
            let help = d.help.map(|h| format!(" ({h})")).unwrap_or_default();
            let reason = d.message.split_once(": ").map_or(d.message.as_str(), |(_, r)| r).to_string();
            Err(format!("{what}: {reason}{help}"))
        }
    }
}

/// Splits `"5e8,6.5e8 Pa"` into the spec and its unit. The unit starts at the first space outside
/// parentheses (so `normal(1, 2) Pa` works too).
pub(in crate::cli) fn split_unit(text: &str) -> (&str, Option<&str>) {
    let mut depth = 0i32;
    for (k, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ' ' if depth == 0 => {
                let (body, rest) = (text[..k].trim(), text[k..].trim());
                // A space before a comma or after one is part of a list, not a unit.
                if body.ends_with(',') || rest.starts_with(',') || rest.is_empty() {
                    continue;
                }
                return (body, Some(rest));
            }
            _ => {}
        }
    }
    (text.trim(), None)
}

/// The factor from the unit to SI, checked against the parameter's dimension.
pub(in crate::cli) fn unit_factor(
    unit: &str,
    param: &crate::model::ParamSpec,
    what: &str,
) -> Result<f64, String> {
    let u = Unit::parse(unit).map_err(|e| format!("{what}: unit `{unit}`: {e}"))?;
    if param.unit != "any" {
        let want = Unit::parse(param.unit).map_err(|e| format!("{what}: `{}`'s unit: {e}", param.name))?;
        if u.dim != want.dim {
            return Err(format!(
                "{what}: unit `{unit}` is not a unit of `{}`, which is in {}",
                param.name, param.unit
            ));
        }
    }
    Ok(u.factor)
}

pub(in crate::cli) fn number(s: &str) -> Result<f64, String> {
    let s = s.trim();
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// The spec body without its unit; numbers multiplied by `factor`.
fn parse_spec(body: &str, factor: f64) -> Result<Spec, String> {
    if body.is_empty() {
        return Err("empty SPEC: expected `a..b:n`, `v1,v2,…`, `normal(mean,sd)` or `uniform(a,b)`".into());
    }
    if let Some(args) = call(body, "normal") {
        let [mean, sd] = two(args, "normal(mean,sd)")?;
        if sd < 0.0 {
            return Err(format!("normal(mean,sd): the standard deviation {sd} is negative"));
        }
        return Ok(Spec::Normal { mean: mean * factor, sd: sd * factor });
    }
    if let Some(args) = call(body, "uniform") {
        let [a, b] = two(args, "uniform(a,b)")?;
        if b <= a {
            return Err(format!("uniform(a,b): b = {b} must be greater than a = {a}"));
        }
        return Ok(Spec::Uniform { a: a * factor, b: b * factor });
    }
    if let Some((range, n)) = body.split_once(':') {
        let (a, b) = range.split_once("..").ok_or_else(|| format!("`{body}`: expected `a..b:n`"))?;
        let (a, b) = (number(a)?, number(b)?);
        let n: usize =
            n.trim().parse().map_err(|_| format!("`{body}`: n = `{}` is not a count", n.trim()))?;
        if n == 0 {
            return Err(format!("`{body}`: n must be at least 1"));
        }
        return Ok(Spec::Values(linspace(a, b, n).into_iter().map(|v| v * factor).collect()));
    }
    if body.contains("..") {
        return Err(format!("`{body}`: a range needs its count, `a..b:n`"));
    }
    let values: Result<Vec<f64>, String> = body.split(',').map(|v| number(v).map(|v| v * factor)).collect();
    Ok(Spec::Values(values?))
}

/// The arguments of `name(…)` if `body` is that call.
fn call<'a>(body: &'a str, name: &str) -> Option<&'a str> {
    body.strip_prefix(name)?.trim_start().strip_prefix('(')?.strip_suffix(')')
}

fn two(args: &str, form: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = args.split(',').collect();
    match parts[..] {
        [a, b] => Ok([number(a)?, number(b)?]),
        _ => Err(format!("expected {form}, two numbers, got `{args}`")),
    }
}

/// `n` evenly spaced values from `a` to `b`: `a + k·(b − a)/(n − 1)`, the last one `b` exactly.
pub(super) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let h = (b - a) / (n - 1) as f64;
    (0..n).map(|k| if k == n - 1 { b } else { a + k as f64 * h }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_with_and_without_units() {
        assert_eq!(parse_spec("1..2:3", 1.0), Ok(Spec::Values(vec![1.0, 1.5, 2.0])));
        assert_eq!(parse_spec("5e8, 6.5e8", 1.0), Ok(Spec::Values(vec![5e8, 6.5e8])));
        assert_eq!(parse_spec("normal(1,0.5)", 2.0), Ok(Spec::Normal { mean: 2.0, sd: 1.0 }));
        assert_eq!(parse_spec("uniform(0, 1)", 1.0), Ok(Spec::Uniform { a: 0.0, b: 1.0 }));
        assert_eq!(split_unit("5e8,6.5e8 Pa"), ("5e8,6.5e8", Some("Pa")));
        assert_eq!(split_unit("5e8, 6.5e8"), ("5e8, 6.5e8", None));
        assert_eq!(split_unit("normal(1, 2) MPa"), ("normal(1, 2)", Some("MPa")));
        assert!(parse_spec("1..2:0", 1.0).unwrap_err().contains("at least 1"));
        assert!(parse_spec("1..2", 1.0).unwrap_err().contains("count"));
        assert!(parse_spec("uniform(2,1)", 1.0).is_err());
        assert!(parse_spec("1,x", 1.0).unwrap_err().contains("`x`"));
    }
}
