//! The Robertson kinetics DAE of SUNDIALS' `idaRoberts_dns.c` /
//! `idaRoberts_klu.c`, shared by the examples, the tests and the benchmark
//! (included with `#[path = ...] mod roberts;`).
//!
//! ```text
//!   dy1/dt = -.04*y1 + 1.e4*y2*y3
//!   dy2/dt = .04*y1 - 1.e4*y2*y3 - 3.e7*y2**2
//!        0 = y1 + y2 + y3 - 1
//! ```
//! on 0 <= t <= 4e10, y(0) = (1, 0, 0), with roots at y1 = 1e-4 and y3 = 0.01.

use sundials_wrapper::{
    Atol, CallbackResult, DenseMatrixMut, Error, Ida, JacArgs, SparseFormat, SparsePattern, StepKind, Task,
};

/// Number of equations.
pub const NEQ: usize = 3;
/// Number of output times (0.4, 4, ..., 4e10).
pub const NOUT: usize = 12;
/// Relative tolerance.
pub const RTOL: f64 = 1.0e-4;
/// Absolute tolerances.
pub const ATOL: [f64; NEQ] = [1.0e-8, 1.0e-6, 1.0e-6];
/// Initial time.
pub const T0: f64 = 0.0;
/// First output time.
pub const TOUT1: f64 = 0.4;
/// Initial y.
pub const Y0: [f64; NEQ] = [1.0, 0.0, 0.0];
/// Initial y'.
pub const YP0: [f64; NEQ] = [-0.04, 0.04, 0.0];

/// `resrob`, with the same operation order as the C code (bitwise equal
/// results).
pub fn resrob(_t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> CallbackResult {
    r[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
    r[1] = -r[0] - 3.0e7 * y[1] * y[1] - yp[1];
    r[0] -= yp[0];
    r[2] = y[0] + y[1] + y[2] - 1.0;
    Ok(())
}

/// `grob`: g0 = y1 - 1e-4, g1 = y3 - 0.01.
pub fn grob(_t: f64, y: &[f64], _yp: &[f64], g: &mut [f64]) -> CallbackResult {
    g[0] = y[0] - 0.0001;
    g[1] = y[2] - 0.01;
    Ok(())
}

/// `jacrob` (dense).
pub fn jacrob(a: &JacArgs, j: &mut DenseMatrixMut) -> CallbackResult {
    let (y, cj) = (a.y, a.cj);
    j.set(0, 0, -0.04 - cj);
    j.set(1, 0, 0.04);
    j.set(2, 0, 1.0);
    j.set(0, 1, 1.0e4 * y[2]);
    j.set(1, 1, -1.0e4 * y[2] - 6.0e7 * y[1] - cj);
    j.set(2, 1, 1.0);
    j.set(0, 2, 1.0e4 * y[1]);
    j.set(1, 2, -1.0e4 * y[1]);
    j.set(2, 2, 1.0);
    Ok(())
}

/// The full 3x3 pattern (the C example stores all 9 entries, nnz = NEQ*NEQ).
pub fn pattern() -> SparsePattern {
    SparsePattern::dense(NEQ)
}

/// `jacrobCSC`: values column by column.
pub fn jacrob_csc(a: &JacArgs, v: &mut [f64]) -> CallbackResult {
    let (y, cj) = (a.y, a.cj);
    v[0] = -0.04 - cj;
    v[1] = 0.04;
    v[2] = 1.0;
    v[3] = 1.0e4 * y[2];
    v[4] = (-1.0e4 * y[2]) - (6.0e7 * y[1]) - cj;
    v[5] = 1.0;
    v[6] = 1.0e4 * y[1];
    v[7] = -1.0e4 * y[1];
    v[8] = 1.0;
    Ok(())
}

/// `jacrobCSR`: values row by row (what `idaRoberts_klu.c` uses).
pub fn jacrob_csr(a: &JacArgs, v: &mut [f64]) -> CallbackResult {
    let (y, cj) = (a.y, a.cj);
    v[0] = -0.04 - cj;
    v[1] = 1.0e4 * y[2];
    v[2] = 1.0e4 * y[1];
    v[3] = 0.04;
    v[4] = (-1.0e4 * y[2]) - (6.0e7 * y[1]) - cj;
    v[5] = -1.0e4 * y[1];
    v[6] = 1.0;
    v[7] = 1.0;
    v[8] = 1.0;
    Ok(())
}

/// Which linear solver to set up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// Dense, user Jacobian (`idaRoberts_dns.c`).
    Dense,
    /// KLU with a CSR matrix (`idaRoberts_klu.c`).
    KluCsr,
    /// KLU with a CSC matrix (`jacrobCSC` of `idaRoberts_klu.c`, unused there).
    KluCsc,
}

/// Set up the problem exactly as the C examples do.
pub fn build(solver: Solver) -> Result<Ida, Error> {
    let mut ida = Ida::new(T0, &Y0, &YP0, resrob)?;
    ida.set_tolerances(RTOL, Atol::Vector(ATOL.to_vec()))?;
    ida.set_roots(2, grob)?;
    match solver {
        Solver::Dense => ida.set_dense_solver(Some(Box::new(jacrob)))?,
        Solver::KluCsr => ida.set_klu_solver_with_format(pattern(), SparseFormat::Csr, jacrob_csr)?,
        Solver::KluCsc => ida.set_klu_solver_with_format(pattern(), SparseFormat::Csc, jacrob_csc)?,
    }
    Ok(ida)
}

/// One printed line of the C program's table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Time returned by IDASolve.
    pub t: f64,
    /// y at `t`.
    pub y: [f64; NEQ],
    /// Steps so far.
    pub nst: i64,
    /// Last order.
    pub k: i32,
    /// Last step size.
    pub h: f64,
    /// `rootsfound[]` when this return was a root.
    pub roots: Option<[i32; 2]>,
}

/// The C main loop: solve to 0.4, 4, ..., 4e10, recording each return.
pub fn run(ida: &mut Ida) -> Result<Vec<Row>, Error> {
    let mut rows = Vec::with_capacity(NOUT + 2);
    let mut iout = 0;
    let mut tout = TOUT1;
    loop {
        let step = ida.solve(tout, Task::Normal)?;
        let s = ida.stats()?;
        let y = ida.y();
        let mut row = Row {
            t: step.t,
            y: [y[0], y[1], y[2]],
            nst: s.steps,
            k: s.last_order,
            h: s.last_step,
            roots: None,
        };
        if step.kind == StepKind::Root {
            let mut r = [0i32; 2];
            ida.roots_found(&mut r)?;
            row.roots = Some(r);
        }
        rows.push(row);
        if step.kind == StepKind::Reached {
            iout += 1;
            tout *= 10.0;
        }
        if iout == NOUT {
            break;
        }
    }
    Ok(rows)
}

/// Fast path for the benchmark: same loop, no bookkeeping; returns the final
/// y1 so the work cannot be optimised away.
pub fn run_quiet(ida: &mut Ida) -> Result<f64, Error> {
    let mut iout = 0;
    let mut tout = TOUT1;
    while iout < NOUT {
        if ida.solve(tout, Task::Normal)?.kind == StepKind::Reached {
            iout += 1;
            tout *= 10.0;
        }
    }
    Ok(ida.y()[0])
}

/// `check_ans` of `idaRoberts_dns.c`: WRMS error at 4e10 against a reference
/// computed with rtol 1e-8, atol 1e-14, weights rtol*|ref| + 10*atol. Returns
/// the error (the C program passes when it is < 1).
pub fn check_ans(y: &[f64]) -> f64 {
    // Digits exactly as in the C source.
    #[allow(clippy::excessive_precision)]
    const REF: [f64; NEQ] = [5.2083474251394888e-08, 2.0833390772616859e-13, 9.9999994791631752e-01];
    let mut sum = 0.0;
    for i in 0..NEQ {
        let ewt = 1.0 / (RTOL * REF[i].abs() + 10.0 * ATOL[i]);
        let d = (y[i] - REF[i]) * ewt;
        sum += d * d;
    }
    (sum / NEQ as f64).sqrt()
}

// ---------------------------------------------------------------------------
// C printf emulation, to print exactly what the C program prints.
// ---------------------------------------------------------------------------

/// C's `%.{prec}e` (exponent with sign and at least two digits).
pub fn c_exp(v: f64, prec: usize) -> String {
    let s = format!("{v:.prec$e}");
    let (mant, exp) = s.split_once('e').expect("exponent");
    let e: i32 = exp.parse().expect("exponent digits");
    let sign = if e < 0 { '-' } else { '+' };
    format!("{mant}e{sign}{:02}", e.abs())
}

/// C's `%{width}.{prec}e`.
pub fn c_exp_w(v: f64, width: usize, prec: usize) -> String {
    format!("{:>width$}", c_exp(v, prec))
}

/// C's `%.{p}g` (no `#` flag: trailing zeros removed).
pub fn c_g(v: f64, p: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let p = p.max(1);
    let e_form = c_exp(v, p - 1);
    let x: i32 = e_form[e_form.find('e').unwrap() + 1..].parse().unwrap();
    let strip = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (p as i32) > x && x >= -4 {
        let prec = (p as i32 - 1 - x) as usize;
        strip(format!("{v:.prec$}"))
    } else {
        let (mant, exp) = e_form.split_once('e').unwrap();
        format!("{}e{exp}", strip(mant.to_string()))
    }
}

/// The header lines of the C programs. `name` is `dns` or `klu`.
pub fn header(name: &str) -> String {
    let mut s = String::new();
    if name == "dns" {
        s.push_str("\nidaRoberts_dns: Robertson kinetics DAE serial example problem for IDA\n");
        s.push_str("         Three equation chemical kinetics problem.\n\n");
        s.push_str("Linear solver: DENSE, with user-supplied Jacobian.\n");
    } else {
        s.push_str("\nidaRoberts_klu: Robertson kinetics DAE serial example problem for IDA.\n");
        s.push_str("               Three equation chemical kinetics problem.\n\n");
        s.push_str("Linear solver: KLU, with user-supplied Jacobian.\n");
    }
    s.push_str(&format!(
        "Tolerance parameters:  rtol = {}   atol = {} {} {} \n",
        c_g(RTOL, 6),
        c_g(ATOL[0], 6),
        c_g(ATOL[1], 6),
        c_g(ATOL[2], 6)
    ));
    s.push_str(&format!("Initial conditions y0 = ({} {} {})\n", c_g(Y0[0], 6), c_g(Y0[1], 6), c_g(Y0[2], 6)));
    s.push_str("Constraints and id not used.\n\n");
    s.push_str("-----------------------------------------------------------------------\n");
    s.push_str("  t             y1           y2           y3");
    s.push_str("      | nst  k      h\n");
    s.push_str("-----------------------------------------------------------------------\n");
    s
}

/// One table line (plus the `rootsfound[]` line after a root), as printed by
/// `PrintOutput` / `PrintRootInfo`.
pub fn format_row(r: &Row) -> String {
    let mut s = format!(
        "{} {} {} {} | {:>3}  {} {}\n",
        c_exp_w(r.t, 10, 4),
        c_exp_w(r.y[0], 12, 4),
        c_exp_w(r.y[1], 12, 4),
        c_exp_w(r.y[2], 12, 4),
        r.nst,
        r.k,
        c_exp_w(r.h, 12, 4)
    );
    if let Some([a, b]) = r.roots {
        s.push_str(&format!("    rootsfound[] = {a:>3} {b:>3}\n"));
    }
    s
}

// ---------------------------------------------------------------------------
// Published output (`idaRoberts_dns.out` / `idaRoberts_klu.out` of Debian's
// libsundials-dev 6.4.1), embedded so that the tests also run without them.
// ---------------------------------------------------------------------------

/// One published line: t, y1, y2, y3, nst, k, h, and the `rootsfound[]` that
/// follows it, if any.
#[derive(Clone, Debug, PartialEq)]
pub struct Published {
    /// t.
    pub t: f64,
    /// y1, y2, y3.
    pub y: [f64; NEQ],
    /// nst.
    pub nst: i64,
    /// k.
    pub k: i32,
    /// h.
    pub h: f64,
    /// `rootsfound[]` printed after the line.
    pub roots: Option<[i32; 2]>,
}

type Line = (f64, f64, f64, f64, i64, i32, f64, Option<[i32; 2]>);

fn published(lines: &[Line]) -> Vec<Published> {
    lines
        .iter()
        .map(|&(t, y1, y2, y3, nst, k, h, roots)| Published { t, y: [y1, y2, y3], nst, k, h, roots })
        .collect()
}

/// The table of `idaRoberts_dns.out`.
pub fn published_dns() -> Vec<Published> {
    published(&[
        (2.6402e-01, 9.8997e-01, 3.4706e-05, 1.0000e-02, 27, 2, 4.4012e-02, Some([0, 1])),
        (4.0000e-01, 9.8517e-01, 3.3864e-05, 1.4794e-02, 29, 3, 8.8024e-02, None),
        (4.0000e+00, 9.0553e-01, 2.2406e-05, 9.4452e-02, 43, 4, 6.3377e-01, None),
        (4.0000e+01, 7.1579e-01, 9.1838e-06, 2.8420e-01, 68, 4, 3.1932e+00, None),
        (4.0000e+02, 4.5044e-01, 3.2218e-06, 5.4956e-01, 95, 4, 3.3201e+01, None),
        (4.0000e+03, 1.8320e-01, 8.9444e-07, 8.1680e-01, 126, 3, 3.1458e+02, None),
        (4.0000e+04, 3.8992e-02, 1.6221e-07, 9.6101e-01, 161, 5, 2.5058e+03, None),
        (4.0000e+05, 4.9369e-03, 1.9842e-08, 9.9506e-01, 202, 3, 2.6371e+04, None),
        (4.0000e+06, 5.1674e-04, 2.0684e-09, 9.9948e-01, 250, 3, 1.7187e+05, None),
        (2.0788e+07, 1.0000e-04, 4.0004e-10, 9.9990e-01, 280, 5, 1.0513e+06, Some([-1, 0])),
        (4.0000e+07, 5.2009e-05, 2.0805e-10, 9.9995e-01, 293, 4, 2.3655e+06, None),
        (4.0000e+08, 5.2012e-06, 2.0805e-11, 9.9999e-01, 325, 4, 2.6808e+07, None),
        (4.0000e+09, 5.1850e-07, 2.0740e-12, 1.0000e+00, 348, 3, 7.4305e+08, None),
        (4.0000e+10, 4.8641e-08, 1.9456e-13, 1.0000e+00, 362, 2, 7.5480e+09, None),
    ])
}

/// The table of `idaRoberts_klu.out`.
pub fn published_klu() -> Vec<Published> {
    published(&[
        (2.6402e-01, 9.8997e-01, 3.4706e-05, 1.0000e-02, 27, 2, 4.4012e-02, Some([0, 1])),
        (4.0000e-01, 9.8517e-01, 3.3864e-05, 1.4794e-02, 29, 3, 8.8024e-02, None),
        (4.0000e+00, 9.0553e-01, 2.2406e-05, 9.4452e-02, 43, 4, 6.3377e-01, None),
        (4.0000e+01, 7.1579e-01, 9.1838e-06, 2.8420e-01, 68, 4, 3.1932e+00, None),
        (4.0000e+02, 4.5044e-01, 3.2218e-06, 5.4956e-01, 95, 4, 3.3201e+01, None),
        (4.0000e+03, 1.8320e-01, 8.9444e-07, 8.1680e-01, 126, 3, 3.1458e+02, None),
        (4.0000e+04, 3.8992e-02, 1.6221e-07, 9.6101e-01, 161, 5, 2.5058e+03, None),
        (4.0000e+05, 4.9369e-03, 1.9842e-08, 9.9506e-01, 202, 3, 2.6371e+04, None),
        (4.0000e+06, 5.1693e-04, 2.0688e-09, 9.9948e-01, 252, 5, 2.5583e+05, None),
        (2.0801e+07, 1.0000e-04, 4.0004e-10, 9.9990e-01, 291, 4, 1.1781e+06, Some([-1, 0])),
        (4.0000e+07, 5.2043e-05, 2.0818e-10, 9.9995e-01, 303, 5, 2.3562e+06, None),
        (4.0000e+08, 5.2113e-06, 2.0845e-11, 9.9999e-01, 336, 4, 3.7885e+07, None),
        (4.0000e+09, 5.2515e-07, 2.1006e-12, 1.0000e+00, 359, 3, 5.4083e+08, None),
        (4.0000e+10, 5.1251e-08, 2.0500e-13, 1.0000e+00, 375, 3, 8.6533e+09, None),
    ])
}

/// Directory of Debian's copies of the C examples and their `.out` files.
pub const DOC_DIR: &str = "/usr/share/doc/libsundials-dev/examples/ida/serial";

/// Parse the table of an `idaRoberts_*.out` file.
pub fn parse_out(text: &str) -> Vec<Published> {
    let mut rows: Vec<Published> = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("rootsfound[] =") {
            let v: Vec<i32> = rest.split_whitespace().map(|x| x.parse().expect("rootsfound value")).collect();
            if let Some(last) = rows.last_mut() {
                last.roots = Some([v[0], v[1]]);
            }
            continue;
        }
        let Some((left, right)) = line.split_once('|') else {
            continue;
        };
        let l: Vec<f64> = match left.split_whitespace().map(str::parse::<f64>).collect::<Result<Vec<_>, _>>()
        {
            Ok(v) if v.len() == 4 => v,
            _ => continue, // the column titles
        };
        let r: Vec<&str> = right.split_whitespace().collect();
        if r.len() != 3 {
            continue;
        }
        rows.push(Published {
            t: l[0],
            y: [l[1], l[2], l[3]],
            nst: r[0].parse().expect("nst"),
            k: r[1].parse().expect("k"),
            h: r[2].parse().expect("h"),
            roots: None,
        });
    }
    rows
}

/// Whether `value` prints as `printed` with `%.4e` (five significant digits),
/// i.e. lies within half a unit of the last printed digit (plus a relative
/// 1e-12 slack for the decimal-binary round trip).
pub fn matches_printed(value: f64, printed: f64) -> bool {
    if printed == 0.0 {
        return value.abs() < 5e-5;
    }
    let sci = format!("{printed:e}");
    let exp: i32 = sci[sci.find('e').expect("exponent") + 1..].parse().expect("exponent");
    let half_ulp = 0.5 * 10f64.powi(exp - 4);
    (value - printed).abs() <= half_ulp * (1.0 + 1e-9) + 1e-12 * printed.abs()
}
