//! `-o fitted.ron`: the model file's own text with the fitted values written in, everything else
//! (comments, layout, the other values and their units) as it was.
//!
//! A value the file gives is replaced in place, in the unit the file gave it
//! (`bulk_modulus: "6.5e8 Pa"` → `bulk_modulus: "8.0000001e8 Pa"` is written as `"800000010 Pa"`,
//! `"10 mm"` stays in mm); a parameter the file leaves at its default is added to the component's
//! arguments. The text is scanned as RON is written — strings with their escapes, line and block
//! comments, nested brackets — from the component's name, whose place the parser recorded.

use crate::model::units::Unit;
use crate::netlist::Netlist;

/// The model's text with `values[k]` (SI) written for `paths[k]` (`component.parameter`).
pub(super) fn fitted_text(nl: &Netlist, paths: &[String], values: &[f64]) -> Result<String, String> {
    let mut text = nl.source.text.to_string();
    // How far the edits so far moved the text after them (each edit is after its component's
    // name, so a name's place moves by the edits before it).
    let mut edits: Vec<(usize, isize)> = Vec::new();
    for (path, &v) in paths.iter().zip(values) {
        let (comp, param) =
            path.rsplit_once('.').ok_or_else(|| format!("`{path}` is not component.parameter"))?;
        let decl = nl.component(comp).ok_or_else(|| format!("no component `{comp}`"))?;
        // The name's place is in the file the component was read from: a component of a
        // sub-model lives in another file.
        let original = &*nl.source.text;
        let at = decl.span.clone();
        let named = original.get(at.clone()).is_some_and(|s| s.trim_matches('"') == comp);
        if !named {
            return Err(format!(
                "`{comp}` is a component of a sub-model, declared in another file than `{}`: -o writes only \
                 this file; fit without -o and set the fitted value (it is in the report) through the \
                 `Submodel` parameter that forwards it, or in the sub-model's file",
                nl.source.name
            ));
        }
        // Earlier edits moved the text after them: the name's old place, shifted by the edits
        // before it, is where the name is now.
        let shift: isize = edits.iter().filter(|(at_old, _)| *at_old < at.start).map(|e| e.1).sum();
        let here = at.start.saturating_add_signed(shift);
        let quoted = format!("\"{comp}\"");
        let start = if text.get(here..).is_some_and(|t| t.starts_with(&quoted)) {
            here + quoted.len()
        } else {
            locate(&text, comp, here).ok_or_else(|| format!("cannot find `{comp}` in the text"))?
        };
        let before = text.len() as isize;
        text = set_value(&text, start, param, v).map_err(|m| format!("`{path}`: {m}"))?;
        edits.push((at.start, text.len() as isize - before));
    }
    Ok(text)
}

/// The byte offset just after the quoted name `"comp"` nearest to `hint`.
fn locate(text: &str, comp: &str, hint: usize) -> Option<usize> {
    let needle = format!("\"{comp}\"");
    text.match_indices(&needle).map(|(k, _)| k).min_by_key(|&k| k.abs_diff(hint)).map(|k| k + needle.len())
}

/// Skips whitespace and comments from `k`.
fn skip_blank(b: &[u8], mut k: usize) -> usize {
    loop {
        while k < b.len() && b[k].is_ascii_whitespace() {
            k += 1;
        }
        if b[k..].starts_with(b"//") {
            while k < b.len() && b[k] != b'\n' {
                k += 1;
            }
        } else if b[k..].starts_with(b"/*") {
            k += 2;
            while k + 1 < b.len() && !b[k..].starts_with(b"*/") {
                k += 1;
            }
            k = (k + 2).min(b.len());
        } else {
            return k;
        }
    }
}

/// The end of the string literal that starts at `k` (its opening quote).
fn string_end(b: &[u8], mut k: usize) -> usize {
    k += 1;
    while k < b.len() && b[k] != b'"' {
        if b[k] == b'\\' {
            k += 1;
        }
        k += 1;
    }
    (k + 1).min(b.len())
}

/// The end of the value that starts at `k`: before the `,` or closing bracket at its level.
fn value_end(b: &[u8], mut k: usize) -> usize {
    let mut depth = 0i32;
    let mut last = k;
    while k < b.len() {
        match b[k] {
            b'"' => {
                k = string_end(b, k);
                last = k;
                continue;
            }
            b'/' if b[k..].starts_with(b"//") || b[k..].starts_with(b"/*") => {
                k = skip_blank(b, k);
                continue;
            }
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' if depth == 0 => return last,
            b')' | b']' | b'}' => depth -= 1,
            b',' if depth == 0 => return last,
            c if c.is_ascii_whitespace() => {
                k += 1;
                continue;
            }
            _ => {}
        }
        k += 1;
        last = k;
    }
    last
}

/// Writes `param: v` into the arguments of the component whose name ends at `after_name`.
fn set_value(text: &str, after_name: usize, param: &str, v: f64) -> Result<String, String> {
    let b = text.as_bytes();
    let mut k = skip_blank(b, after_name);
    if b.get(k) != Some(&b':') {
        return Err("the component's name is not followed by `:`".into());
    }
    k = skip_blank(b, k + 1);
    let ty_start = k;
    while k < b.len() && (b[k].is_ascii_alphanumeric() || b[k] == b'_') {
        k += 1;
    }
    if k == ty_start {
        return Err("no component type after the name".into());
    }
    let ty_end = k;
    k = skip_blank(b, k);
    if b.get(k) != Some(&b'(') {
        // `PositionSensor` without arguments: it gets one.
        let ty = &text[ty_start..ty_end];
        return Ok(format!("{}{ty}({param}: {}){}", &text[..ty_start], number(v), &text[ty_end..]));
    }
    let open = k;
    k += 1;
    // The arguments `name: value` at depth one.
    loop {
        k = skip_blank(b, k);
        match b.get(k) {
            None => return Err("the component's arguments do not end".into()),
            Some(b')') => break,
            Some(b',') => {
                k += 1;
                continue;
            }
            _ => {}
        }
        let name_start = k;
        while k < b.len() && (b[k].is_ascii_alphanumeric() || b[k] == b'_') {
            k += 1;
        }
        let name = &text[name_start..k];
        k = skip_blank(b, k);
        if b.get(k) != Some(&b':') {
            return Err(format!("expected `:` after `{name}` in the component's arguments"));
        }
        let vstart = skip_blank(b, k + 1);
        let vend = value_end(b, vstart);
        if name == param {
            let written = literal(&text[vstart..vend], v)?;
            return Ok(format!("{}{written}{}", &text[..vstart], &text[vend..]));
        }
        k = vend;
    }
    // Not given: the default was in force; the value goes first among the arguments.
    Ok(format!("{}({param}: {}, {}", &text[..open], number(v), &text[open + 1..]))
}

/// The literal for `v` (SI) in the form of `old`: a quoted value keeps its unit.
fn literal(old: &str, v: f64) -> Result<String, String> {
    let Some(inner) = old.strip_prefix('"').and_then(|s| s.strip_suffix('"')) else {
        return Ok(number(v));
    };
    let inner = inner.trim();
    match inner.split_once(char::is_whitespace) {
        Some((_, unit)) => {
            let unit = unit.trim();
            let u = Unit::parse(unit).map_err(|e| format!("the file's unit `{unit}`: {e}"))?;
            Ok(format!("\"{} {unit}\"", number(v / u.factor)))
        }
        None => Ok(format!("\"{}\"", number(v))),
    }
}

/// A number as short as round-tripping allows, at most 12 significant digits; plain between 1e-3
/// and 1e12, with an exponent otherwise.
fn number(v: f64) -> String {
    let short = format!("{v}");
    let digits = short.trim_start_matches(['-', '0', '.']).chars().filter(char::is_ascii_digit).count();
    let a = v.abs();
    let plain = a == 0.0 || (1e-3..1e12).contains(&a);
    if digits <= 12 && plain {
        return short;
    }
    if plain {
        let decimals = (11 - a.log10().floor() as i32).max(0) as usize;
        let f = format!("{v:.decimals$}");
        return if f.contains('.') { f.trim_end_matches('0').trim_end_matches('.').to_string() } else { f };
    }
    let e = format!("{v:.11e}");
    // Trailing zeros of the mantissa say nothing.
    match e.split_once('e') {
        Some((m, x)) if m.contains('.') => format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.')),
        _ => e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Replaces a quoted value with a unit in its unit, a bare number, and adds a missing one,
    /// leaving comments and the other arguments as they were.
    #[test]
    fn values_written_in_place() {
        let text = "(\n  components: {\n    // the gain\n    \"kp\": Gain(k: \"7400 V/m\"), // V per m\n    \
                    \"c\": Cylinder(area: \"19 cm^2\", /* x */ bulk_modulus: 6.5e8, v1: \"152 cm^3\"),\n    \
                    \"s\": PositionSensor,\n  },\n)";
        let a = text.find("\"kp\"").unwrap() + 4;
        let t = set_value(text, a, "k", 6500.0).unwrap();
        assert!(t.contains("Gain(k: \"6500 V/m\"), // V per m"), "{t}");
        let c = t.find("\"c\"").unwrap() + 3;
        let t = set_value(&t, c, "bulk_modulus", 8e8).unwrap();
        assert!(t.contains("/* x */ bulk_modulus: 800000000, v1: \"152 cm^3\""), "{t}");
        let t = set_value(&t, c, "area", 2e-3).unwrap();
        // 2e-3 m² is 20 cm² (1 cm² = 1e-4 m²).
        assert!(t.contains("area: \"20 cm^2\""), "{t}");
        let t = set_value(&t, c, "k_leak", 2e-13).unwrap();
        assert!(t.contains("Cylinder(k_leak: 2e-13, area"), "{t}");
        let s = t.find("\"s\"").unwrap() + 3;
        let t = set_value(&t, s, "gain", 2.0).unwrap();
        assert!(t.contains("PositionSensor(gain: 2)"), "{t}");
        assert!(t.contains("// the gain"));
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(6500.0), "6500");
        assert_eq!(number(8e8), "800000000");
        assert_eq!(number(1.0 / 3.0), "0.333333333333");
        assert_eq!(number(6500.000000210001), "6500.00000021");
        assert_eq!(number(1.0 / 3.0 * 1e-9), "3.33333333333e-10");
        assert_eq!(number(7.99999779308e-4), "7.99999779308e-4");
        assert_eq!(number(2e-13), "2e-13");
    }
}
