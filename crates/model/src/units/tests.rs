//! Tests of unit parsing, dimensions and messages.

use super::dimension::NAMES;
use super::parse::{PREFIXED, UNPREFIXED};
use super::*;
use std::f64::consts::PI;

fn dim(unit: &str) -> Dimension {
    Unit::parse(unit).unwrap().dim
}

fn assert_close(got: f64, want: f64, what: &str) {
    let relative_error = ((got - want) / want).abs();
    assert!(relative_error <= 1e-15, "{what}: {got} != {want}");
}

fn syntax(text: &str, at: usize, message: &str) -> UnitError {
    let (text, message) = (text.into(), message.into());
    UnitError::Syntax { text, at, message }
}

fn unknown(text: &str, symbol: &str, suggestion: Option<&str>) -> UnitError {
    let (text, symbol, suggestion) = (text.into(), symbol.into(), suggestion.map(Into::into));
    UnitError::UnknownUnit { text, symbol, suggestion }
}

#[test]
fn every_symbol_has_its_si_factor_and_dimension() {
    #[rustfmt::skip]
    let cases: &[(&str, f64, &str)] = &[
        ("m", 1.0, "m"), ("g", 1e-3, "kg"), ("kg", 1.0, "kg"), ("s", 1.0, "s"),
        ("A", 1.0, "A"), ("K", 1.0, "K"), ("mol", 1.0, "mol"), ("cd", 1.0, "cd"),
        ("rad", 1.0, "rad"), ("V", 1.0, "kg*m^2/(s^3*A)"), ("Ohm", 1.0, "kg*m^2/(s^3*A^2)"),
        ("Ω", 1.0, "kg*m^2/(s^3*A^2)"), ("\u{2126}", 1.0, "kg*m^2/(s^3*A^2)"),
        ("H", 1.0, "kg*m^2/(s^2*A^2)"), ("F", 1.0, "s^4*A^2/(kg*m^2)"), ("N", 1.0, "kg*m/s^2"),
        ("Pa", 1.0, "kg/(m*s^2)"), ("W", 1.0, "kg*m^2/s^3"), ("J", 1.0, "kg*m^2/s^2"),
        ("Hz", 1.0, "1/s"), ("C", 1.0, "s*A"), ("S", 1.0, "s^3*A^2/(kg*m^2)"),
        ("Wb", 1.0, "kg*m^2/(s^2*A)"), ("T", 1.0, "kg/(s^2*A)"), ("l", 1e-3, "m^3"),
        ("L", 1e-3, "m^3"), ("bar", 1e5, "kg/(m*s^2)"), ("min", 60.0, "s"), ("h", 3600.0, "s"),
        ("deg", PI / 180.0, "rad"), ("rev", 2.0 * PI, "rad"), ("rpm", 2.0 * PI / 60.0, "rad/s"),
        ("%", 0.01, "1"),
    ];
    for &(sym, factor, shown) in cases {
        let u = Unit::parse(sym).unwrap();
        assert_close(u.factor, factor, sym);
        assert_eq!(u.dim.to_string(), shown, "{sym}");
    }
    for s in PREFIXED.iter().chain(UNPREFIXED) {
        let tested = cases.iter().any(|c| c.0 == s.0);
        assert!(tested, "symbol {} is not tested", s.0);
    }
}

#[test]
fn prefixes_are_exact_and_exact_symbols_win() {
    #[rustfmt::skip]
    let cases: &[(&str, f64, &str)] = &[
        ("Ym", 1e24, "m"), ("Zm", 1e21, "m"), ("Em", 1e18, "m"), ("Pm", 1e15, "m"),
        ("Tm", 1e12, "m"), ("Gm", 1e9, "m"), ("Mm", 1e6, "m"), ("km", 1e3, "m"),
        ("hm", 1e2, "m"), ("dam", 1e1, "m"), ("dm", 1e-1, "m"), ("cm", 1e-2, "m"),
        ("mm", 1e-3, "m"), ("um", 1e-6, "m"), ("µm", 1e-6, "m"), ("μm", 1e-6, "m"),
        ("nm", 1e-9, "m"), ("pm", 1e-12, "m"), ("fm", 1e-15, "m"), ("am", 1e-18, "m"),
        ("zm", 1e-21, "m"), ("ym", 1e-24, "m"), ("mg", 1e-6, "kg"), ("ms", 1e-3, "s"),
        ("µs", 1e-6, "s"), ("mH", 1e-3, "H"), ("ml", 1e-6, "m^3"), ("mL", 1e-6, "m^3"),
        ("mbar", 100.0, "Pa"), ("hPa", 100.0, "Pa"), ("MPa", 1e6, "Pa"), ("kOhm", 1e3, "Ohm"),
        ("kΩ", 1e3, "Ohm"), ("MOhm", 1e6, "Ohm"), ("pF", 1e-12, "F"), ("µF", 1e-6, "F"),
        ("mA", 1e-3, "A"), ("kV", 1e3, "V"), ("MW", 1e6, "W"), ("kJ", 1e3, "J"),
        ("kN", 1e3, "N"), ("kHz", 1e3, "Hz"), ("mT", 1e-3, "T"), ("µWb", 1e-6, "Wb"),
        ("mK", 1e-3, "K"), ("mmol", 1e-3, "mol"), ("mcd", 1e-3, "cd"), ("mrad", 1e-3, "rad"),
        ("mS", 1e-3, "S"), ("nC", 1e-9, "C"), ("kg", 1.0, "kg"), ("min", 60.0, "s"),
        ("h", 3600.0, "s"), ("cd", 1.0, "cd"), ("Pa", 1.0, "N/m^2"),
        ("km/h", 1000.0 / 3600.0, "m/s"),
    ];
    for &(text, factor, base) in cases {
        let u = Unit::parse(text).unwrap();
        assert_eq!((u.factor, u.dim), (factor, dim(base)), "{text}");
    }
}

#[test]
fn quantity_examples() {
    #[rustfmt::skip]
    let exact = [
        ("152 cm^3", "m^3", 1.52e-4), ("19 cm^2", "m^2", 1.9e-3), ("2.5 mH", "H", 2.5e-3),
        ("150 ml", "m^3", 1.5e-4), ("2.5 MPa", "Pa", 2.5e6), ("2.5MPa", "Pa", 2.5e6),
        ("  2.5   MPa  ", "Pa", 2.5e6), ("1 kOhm", "Ohm", 1000.0), ("1 mF", "F", 1e-3),
        ("-3.5e-2 N*m/A", "N*m/A", -3.5e-2), ("-3.5e-2 N*m/A", "J/A", -3.5e-2),
        ("7400 V/m", "V/m", 7400.0), ("0.2 V/(rad/s)", "V*s/rad", 0.2),
        ("1e-13 m^3/(s*Pa)", "m^3/(s*Pa)", 1e-13), ("-1e-3 m", "m", -1e-3),
        ("3", "m^3/rad", 3.0), ("5 %", "1", 0.05), ("2 1/s", "Hz", 2.0), ("2Em", "m", 2e18),
        ("3 N * m / A", "N*m/A", 3.0), ("3 kg·m^2", "kg*m^2", 3.0), ("+4 m ^ ( -2 )", "m^-2", 4.0),
    ];
    for (text, expected, value) in exact {
        assert_eq!(parse_quantity(text, expected), Ok(value), "{text}");
    }
    #[rustfmt::skip]
    let close = [
        ("1.2 ml/rev", "m^3/rad", 1.2e-6 / (2.0 * PI)), ("12000 rpm", "rad/s", 1256.6370614359173),
        ("1 l/min", "m^3/s", 1e-3 / 60.0), ("90 deg", "rad", PI / 2.0),
    ];
    for (text, expected, value) in close {
        assert_close(parse_quantity(text, expected).unwrap(), value, text);
    }
    assert_eq!(parse_quantity_any("3"), Ok((3.0, Dimension::NONE)));
    assert_eq!(parse_quantity_any("3 m/ms"), Ok((3000.0, dim("m/s"))));
}

#[test]
fn dimension_algebra() {
    assert_eq!(dim("V").mul(dim("A")), dim("W"));
    assert_eq!(dim("V").div(dim("A")), dim("Ohm"));
    assert_eq!(dim("H").div(dim("Ohm")), dim("s"));
    assert_eq!(dim("F").mul(dim("Ohm")), dim("s"));
    assert_eq!(dim("Pa").mul(dim("m").powi(3)), dim("J"));
    assert_eq!(dim("N").div(dim("m").powi(2)), dim("Pa"));
    assert_eq!(dim("W").mul(dim("s")), dim("J"));
    #[rustfmt::skip]
    let same = [
        ("V*A", "W"), ("F*Ohm", "s"), ("Pa*m^3", "J"), ("N*m/A", "J/A"), ("m/s/s", "m/s^2"),
        ("m/s*s", "m"), ("m^3/s*Pa", "m^3*Pa/s"), ("s^-1", "Hz"), ("1/s", "Hz"),
        ("m^(-2)", "1/m^2"), ("rpm", "rad/s"), ("rad/rad", "1"),
    ];
    for (a, b) in same {
        assert_eq!(dim(a), dim(b), "{a} vs {b}");
    }
    assert_ne!(dim("Hz"), dim("rad/s"));
    assert_ne!(dim("ml/rev"), dim("m^3"));
    let inverse_square_second = Dimension::from_exponents([0, 0, -2, 0, 0, 0, 0, 0]);
    assert_eq!(dim("s").powi(-2), inverse_square_second);
    assert_eq!(dim("V").exponents(), [1, 2, -3, -1, 0, 0, 0, 0]);
    assert!(dim("rad/rad").is_dimensionless() && dim("1").is_dimensionless());
    assert!(!dim("rad").is_dimensionless());
    assert_eq!(Dimension::default(), Dimension::NONE);
    assert_eq!(dim("m").checked_powi(128), None);
    assert_eq!(dim("m").checked_powi(127).map(|d| d.m), Some(127));
    assert_eq!(dim("m^100").checked_mul(dim("m^100")), None);
}

#[test]
fn dimension_display() {
    #[rustfmt::skip]
    let cases = [
        ("1", "1"), ("%", "1"), ("V", "kg*m^2/(s^3*A)"), ("rad/s", "rad/s"), ("Hz", "1/s"),
        ("m^3/rad", "m^3/rad"), ("m^3/(s*Pa)", "m^4*s/kg"), ("N*m*s/rad", "kg*m^2/(s*rad)"),
        ("1/(m^2*K)", "1/(m^2*K)"), ("mol/l", "mol/m^3"), ("cd*mol", "mol*cd"),
    ];
    for (unit, shown) in cases {
        assert_eq!(dim(unit).to_string(), shown, "{unit}");
    }
}

#[test]
fn dimension_names() {
    #[rustfmt::skip]
    let cases = [
        ("Pa", "pressure"), ("mm", "length"), ("ml", "volume"), ("l/min", "volume flow"),
        ("N", "force"), ("N*m", "torque or energy"), ("J", "torque or energy"),
        ("V", "voltage"), ("A", "current"), ("Ohm", "resistance"), ("H", "inductance"),
        ("F", "capacitance"), ("g", "mass"), ("min", "time"), ("rpm", "angular velocity"),
        ("deg", "angle"), ("km/h", "velocity"), ("Hz", "frequency"), ("W", "power"),
        ("cm^3/rev", "volume per angle (displacement)"), ("m^3/(s*Pa)", "hydraulic conductance"),
        ("N*m*s/rad", "rotational damping"), ("N*s/m", "translational damping or mass flow"),
        ("N/m", "stiffness"), ("kg*m^2", "moment of inertia"), ("V/m", "electric field"),
        ("N*m/A", "torque per current or magnetic flux"),
        ("V*s/rad", "voltage per angular velocity (back-EMF constant)"),
        ("1", "dimensionless number"),
    ];
    for (unit, name) in cases {
        assert_eq!(dim(unit).name(), Some(name), "{unit}");
    }
    assert_eq!(dim("m*A").name(), None);
    let dims: Vec<Dimension> = NAMES.iter().map(|(unit, _)| dim(unit)).collect();
    for (i, a) in dims.iter().enumerate() {
        assert!(!dims[i + 1..].contains(a), "{a} is named twice");
    }
}

#[test]
fn syntax_errors_report_the_offset() {
    let power = "expected an integer power after `^`";
    #[rustfmt::skip]
    let cases = [
        ("m^", 2, power), ("m^x", 2, power), ("(m/s", 0, "unclosed `(`"),
        ("m/s)", 3, "unmatched `)`"), ("(m s)", 3, "expected `)`, found `s`"),
        ("N m", 2, "missing operator: join units with `*` or `/` (e.g. `N*m`)"),
        ("m/", 2, "expected a unit"), ("", 0, "expected a unit"),
        ("m*#", 2, "expected a unit, found `#`"), ("m & s", 2, "unexpected `&`"),
        ("m^2.5", 3, "powers must be integers"), ("m^(2", 4, "expected `)` after the power"),
        ("2/s", 0, "a number inside a unit must be `1` (as in `1/s`)"),
        ("m^99999999999", 2, "exponent too large"), ("(m^100)^2", 7, "exponent too large"),
        ("m^100*m^100", 5, "exponent too large"), ("(Ym)^100", 0, "unit scale factor is out of range"),
        ("m/h^127", 0, "unit scale factor is out of range"),
        ("m2", 1, "digits directly after `m` are not allowed; write a power as `m^2`"),
        ("µm2", 3, "digits directly after `µm` are not allowed; write a power as `µm^2`"), // µ is 2 bytes
    ];
    for (text, at, message) in cases {
        assert_eq!(Unit::parse(text), Err(syntax(text, at, message)), "{text}");
    }
    let glued = "digits directly after `cm` are not allowed; write a power as `cm^3`";
    assert_eq!(parse_quantity_any("5 cm3"), Err(syntax("5 cm3", 4, glued)));
    let shown = parse_quantity_any("5 cm3").unwrap_err().to_string();
    assert_eq!(shown, format!("invalid unit in `5 cm3` at byte 4: {glued}"));
    assert_eq!(parse_quantity("5 m", "m^"), Err(syntax("m^", 2, power)));
}

#[test]
fn unknown_units_suggest_a_fix() {
    #[rustfmt::skip]
    let cases = [
        ("Nm", Some("N*m")), ("kNm", Some("kN*m")), ("Ns", Some("N*s")), ("ohm", Some("Ohm")),
        ("kohm", Some("kOhm")), ("KOhm", Some("kOhm")), ("mOHM", Some("mOhm")),
        ("MPA", Some("MPa")), ("sec", Some("s")), ("msec", Some("ms")), ("RPM", Some("rpm")),
        ("Kg", Some("kg")), ("rads", Some("rad")), ("°", Some("deg")), ("hr", Some("h")),
        ("cc", Some("cm^3")), ("krpm", None), ("khr", None), ("psi", None), ("xyz", None),
    ];
    for (sym, suggestion) in cases {
        assert_eq!(Unit::parse(sym), Err(unknown(sym, sym, suggestion)), "{sym}");
    }
    let e = Unit::parse("rad/sec").unwrap_err();
    assert_eq!(e, unknown("rad/sec", "sec", Some("s")));
    assert_eq!(e.to_string(), "unknown unit `sec` in `rad/sec`; did you mean `s`?");
    assert_eq!(parse_quantity("3 Nm", "N*m"), Err(unknown("3 Nm", "Nm", Some("N*m"))));
    assert_eq!(unknown("1 psi", "psi", None).to_string(), "unknown unit `psi` in `1 psi`");
}

#[test]
fn wrong_dimension_names_both_sides() {
    #[rustfmt::skip]
    let cases = [
        ("5 mm", "Pa", "`5 mm` is a length [m], but this parameter expects a pressure [Pa]"),
        ("1.2 ml/rev", "m^3", "`1.2 ml/rev` is a volume per angle (displacement) [m^3/rad], \
                               but this parameter expects a volume [m^3]"),
        ("50 Hz", "rad/s", "`50 Hz` is a frequency [1/s], \
                            but this parameter expects an angular velocity [rad/s]"),
        ("2 m*A", "kg*A", "`2 m*A` has dimension [m*A], \
                           but this parameter expects a quantity in [kg*A]"),
        ("5 %", " m ", "`5 %` is a dimensionless number [1], \
                        but this parameter expects a length [m]"),
    ];
    for (text, expected, message) in cases {
        let err = parse_quantity(text, expected).unwrap_err();
        let found = parse_quantity_any(text).unwrap().1;
        let (expected_unit, expected) = (expected.trim().to_string(), dim(expected));
        let text = text.to_string();
        let want = UnitError::WrongDimension { text, found, expected, expected_unit };
        assert_eq!(err, want);
        assert_eq!(err.to_string(), message);
    }
}

#[test]
fn not_a_number() {
    let bad = ["", "  ", "abc", "mm", "-", ".", "e5 m", "nan", "inf", "1e999", "1e300 Ym^3"];
    for text in bad {
        let want = UnitError::NotANumber { text: text.into() };
        assert_eq!(parse_quantity_any(text), Err(want), "{text}");
    }
    assert_eq!(
        parse_quantity("abc", "m").unwrap_err().to_string(),
        "`abc` is not a number (expected a finite number, optionally followed by a unit, \
         e.g. `2.5 MPa`)"
    );
}
