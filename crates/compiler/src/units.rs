//! Units of signals: inferred from the relations each block declares ([`UnitRule`]), so that a
//! block diagram's outputs are written, compared and plotted with their units, and signals whose
//! units contradict each other (a Sum of a position and a voltage) are reported.
//!
//! Each signal node is one unknown dimension. A rule `Σ power·dim(port) = dim` with one unknown
//! left fixes it; rules are applied until nothing changes. Known dimensions come from sensors,
//! from the signal inputs of physical components (a voltage source's `v` is in volts) and from
//! parameters written with a unit (`Gain(k: "7400 V/m")`, `Table(values: ["30 mm"])`); a bare
//! number's unit is unknown (except a factor of ±1, a sign), so it never causes a conflict.
//!
//! Angle is a dimension of its own at the parameters (see `kirchhoff_model::units`), but the
//! library writes torque in N·m and speed in rad/s, so `τ·ω` is a power only with rad = 1. Signal
//! relations are therefore checked with the angle exponent ignored, and rules whose constant
//! carries an angle are applied only after all the others, so that a pressure reached both through
//! `Dr·ΔP` (N·m/rad) and through a conductance is inferred as Pa, not Pa·rad.

use kirchhoff_model::units::Dimension;
use kirchhoff_model::UnitRule;

/// A rule over signal unknowns: `(unknown, power)` terms, combined per unknown. Arithmetic is in
/// `i32` and a known dimension stays within `i8` exponents, so nothing can overflow: a dimension
/// that would leave that range is left unknown.
struct Rule {
    terms: Vec<(usize, i32)>,
    dim: [i32; 8],
    /// Component index and its local rule, for messages.
    owner: (usize, UnitRule),
}

/// A rule whose known terms contradict each other.
pub(crate) struct Conflict {
    /// Component index.
    pub component: usize,
    /// The rule, in the component's port indices.
    pub rule: UnitRule,
    /// The inferred dimension of every signal unknown when the conflict was found.
    pub dims: Vec<Option<Dimension>>,
    /// The component whose rule fixed each unknown's dimension (`None`: unknown).
    pub set_by: Vec<Option<usize>>,
}

fn exps(d: Dimension) -> [i32; 8] {
    d.exponents().map(i32::from)
}

fn dim_of(e: [i32; 8]) -> Option<Dimension> {
    let mut out = [0i8; 8];
    for (o, x) in out.iter_mut().zip(e) {
        *o = i8::try_from(x).ok()?;
    }
    Some(Dimension::from_exponents(out))
}

/// What rule `r` leaves once the known dimensions are put in: the remaining exponents, the number
/// of unknown terms and the last of them.
fn remainder(r: &Rule, known: &[Option<[i32; 8]>]) -> ([i32; 8], usize, Option<(usize, i32)>) {
    let (mut rest, mut n_unknown, mut unknown) = (r.dim, 0, None);
    for &(u, p) in &r.terms {
        match known[u] {
            Some(d) => rest.iter_mut().zip(d).for_each(|(x, e)| *x -= p * e),
            None => {
                n_unknown += 1;
                unknown = Some((u, p));
            }
        }
    }
    (rest, n_unknown, unknown)
}

/// The dimension `d` with `p·d = rest`, if it is a whole one within `i8` exponents.
fn solve(rest: [i32; 8], p: i32) -> Option<[i32; 8]> {
    let d = rest.map(|x| x / p);
    (rest.iter().all(|x| x % p == 0) && d.iter().all(|x| i8::try_from(*x).is_ok())).then_some(d)
}

/// Infers the dimension of each of `n` signal unknowns. `rules` lists, per component, its rules
/// with its ports mapped to unknowns by `unknown_of(component, port)` (`None` for a port that is
/// not a signal). Returns the dimensions, or the first conflict in component order.
pub(crate) fn infer(
    n: usize,
    rules: Vec<(usize, Vec<UnitRule>)>,
    unknown_of: impl Fn(usize, usize) -> Option<usize>,
) -> Result<Vec<Option<Dimension>>, Conflict> {
    let mut all: Vec<Rule> = Vec::new();
    for (ci, rs) in rules {
        'rule: for r in rs {
            let mut terms: Vec<(usize, i32)> = Vec::with_capacity(r.terms.len());
            for &(port, power) in &r.terms {
                let Some(u) = unknown_of(ci, port) else { continue 'rule };
                match terms.iter_mut().find(|t| t.0 == u) {
                    Some(t) => t.1 += i32::from(power),
                    None => terms.push((u, i32::from(power))),
                }
            }
            terms.retain(|t| t.1 != 0);
            all.push(Rule { terms, dim: exps(r.dim), owner: (ci, r) });
        }
    }
    let mut rules_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (k, r) in all.iter().enumerate() {
        for &(u, _) in &r.terms {
            rules_of[u].push(k as u32);
        }
    }
    let mut known: Vec<Option<[i32; 8]>> = vec![None; n];
    let mut set_by: Vec<Option<usize>> = vec![None; n];
    // Phase 0: rules whose constant has no angle; phase 1: all of them.
    for phase in 0..2 {
        let active = |r: &Rule| phase == 1 || r.dim[7] == 0;
        // The rules that fix one signal outright are applied first, so that a conflict is found
        // where two chains of inference meet, not at one of their sources.
        for r in all.iter().filter(|r| active(r)) {
            if let [(u, p)] = r.terms[..] {
                if let (None, Some(d)) = (known[u], solve(r.dim, p)) {
                    known[u] = Some(d);
                    set_by[u] = Some(r.owner.0);
                }
            }
        }
        let mut work: Vec<u32> = (0..all.len() as u32).rev().filter(|&k| active(&all[k as usize])).collect();
        while let Some(k) = work.pop() {
            let r = &all[k as usize];
            let (rest, 1, Some((u, p))) = remainder(r, &known) else { continue };
            // No unit (a fractional or huge power): left unknown, and checked if ever known.
            let Some(d) = solve(rest, p) else { continue };
            known[u] = Some(d);
            set_by[u] = Some(r.owner.0);
            work.extend(rules_of[u].iter().rev().filter(|&&j| active(&all[j as usize])));
        }
    }
    // Check every rule whose unknowns are all known, angle aside.
    for r in &all {
        let (rest, n_unknown, _) = remainder(r, &known);
        if n_unknown == 0 && rest[..7].iter().any(|&x| x != 0) {
            let dims = known.iter().map(|d| d.and_then(dim_of)).collect();
            return Err(Conflict { component: r.owner.0, rule: r.owner.1.clone(), dims, set_by });
        }
    }
    Ok(known.into_iter().map(|d| d.and_then(dim_of)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(u: &str) -> Dimension {
        UnitRule::dim_of(u)
    }

    #[test]
    fn a_chain_is_inferred_forwards_and_backwards() {
        // 0 = sensor (m); 1 = 7400 V/m · 0; 2 = 2 · 1 (bare factor: unknown); 2 drives a V input.
        let rules = vec![
            (0, vec![UnitRule::is(0, d("m"))]),
            (1, vec![UnitRule::scaled(1, 0, Some(d("V/m"))).unwrap()]),
            (2, UnitRule::scaled(1, 0, None).into_iter().collect()),
            (3, vec![UnitRule::is(0, d("A"))]),
            (4, vec![UnitRule::scaled(1, 0, Some(d("Ohm"))).unwrap()]),
        ];
        // Component ports → unknowns: c0.0 = s0; c1.0 = s0, c1.1 = s1; c2.0 = s1, c2.1 = s2;
        // c3.0 = s3 (a current); c4.0 = s3, c4.1 = s4.
        let map = |c: usize, p: usize| Some([[0, 0], [0, 1], [1, 2], [3, 3], [3, 4]][c][p]);
        let got = infer(5, rules, map).ok().expect("no conflict");
        assert_eq!(got, vec![Some(d("m")), Some(d("V")), None, Some(d("A")), Some(d("V"))]);
    }

    #[test]
    fn a_sum_of_metres_and_volts_is_a_conflict() {
        // c0: sensor → s0 (m); c1: source input s1 (V); c2: Sum s2 = s0 − s1.
        let rules = vec![
            (0, vec![UnitRule::is(0, d("m"))]),
            (1, vec![UnitRule::is(0, d("V"))]),
            (2, vec![UnitRule::same(2, 0), UnitRule::same(2, 1)]),
        ];
        let map = |c: usize, p: usize| Some([vec![0], vec![1], vec![0, 1, 2]][c][p]);
        let Err(c) = infer(3, rules, map) else { panic!("expected a conflict") };
        assert_eq!(c.component, 2);
        // Found where the two meet: the Sum's output takes one unit, the other input disagrees.
        assert_eq!(c.rule, UnitRule::same(2, 1));
        assert_eq!(c.dims, vec![Some(d("m")), Some(d("V")), Some(d("m"))]);
    }

    #[test]
    fn angle_is_ignored_in_checks_and_inferred_last() {
        // s0 (P) reached as Pa through a conductance and as Pa·rad through a displacement.
        // c0: s1 = q (m^3/s) fixed; c1: s1 = (m^3/(s*Pa))·s0; c2: s2 = (m^3/rad)·s0; c3: s2 = N*m.
        let rules = vec![
            (0, vec![UnitRule::is(0, d("m^3/s"))]),
            (1, vec![UnitRule::scaled(0, 1, Some(d("m^3/(s*Pa)"))).unwrap()]),
            (2, vec![UnitRule::scaled(0, 1, Some(d("m^3/rad"))).unwrap()]),
            (3, vec![UnitRule::is(0, d("N*m"))]),
        ];
        let map = |c: usize, p: usize| Some([vec![1], vec![1, 0], vec![2, 0], vec![2]][c][p]);
        let got = infer(3, rules, map).ok().expect("angle alone is no conflict");
        assert_eq!(got[0], Some(d("Pa")));
    }

    #[test]
    fn powers_divide_the_exponents() {
        // s1 = s0^2 with s1 in m^2: s0 in m; s2 = s3^2 with s2 in m^3: s3 stays unknown.
        let sq = |y, u| UnitRule { terms: vec![(y, 1), (u, -2)], dim: Dimension::NONE };
        let cube = |y, u| UnitRule { terms: vec![(y, 1), (u, -3)], dim: Dimension::NONE };
        // s4 in m^100, s5 = s4^3 and s6 = s5^3 have no unit within the exponents' range: unknown,
        // without overflow.
        let rules = vec![
            (0, vec![UnitRule::is(0, d("m^2"))]),
            (1, vec![sq(0, 1)]),
            (2, vec![UnitRule::is(0, d("m^3"))]),
            (3, vec![sq(0, 1)]),
            (4, vec![UnitRule::is(0, d("m^100"))]),
            (5, vec![cube(0, 1)]),
            (6, vec![cube(0, 1)]),
        ];
        let map = |c: usize, p: usize| {
            Some([vec![1], vec![1, 0], vec![2], vec![2, 3], vec![4], vec![5, 4], vec![6, 5]][c][p])
        };
        let got = infer(7, rules, map).ok().expect("no conflict");
        assert_eq!((got[0], got[3]), (Some(d("m")), None));
        assert_eq!((got[4], got[5], got[6]), (Some(d("m^100")), None, None));
    }
}
