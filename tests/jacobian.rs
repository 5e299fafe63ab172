//! Exact Jacobians against central finite differences.
//!
//! 1. Every component type in the registry (iterated, so new types are covered without touching
//!    this file), at seeded random admissible parameters and points, in every combination of its
//!    mode values: the dual-number columns `∂r/∂x_k` and `∂r/∂ẋ_k` equal central differences of the
//!    `f64` residual, the dual values equal the `f64` residual, and the structural pattern, taken at
//!    another point, covers every nonzero (the compiler takes it once, at the start values).
//! 2. Whole compiled models: `Dae::jacobian_dense` and `Dae::jacobian_sparse` equal central
//!    differences of `Dae::residual` along `(e_k, cj·e_k)`, which also checks the compiler's alias
//!    signs, seeds and sparse positions.
//!
//! Central differences `D(h) = (r(x + h) − r(x − h))/(2h)` are taken at a ladder of steps
//! `h = max(|x|, scale)·10^−m`, m = 1…7, with a physical scale per quantity (1e6 Pa, 1e-4 m³/s,
//! 10 V…) and physically sized parameters (a conductance of 1e-11 m³/(s·Pa), not 1), so that each
//! entry is resolved rather than hidden in rounding. An entry passes when, at some step of the
//! ladder, `|exact − D(h)| ≤ 1e-6·max(|exact|, |D(h)|) + floor(h)`, with `floor(h) =
//! 64·ε·max|r(x ± h)|/h` the rounding a central difference cannot resolve, and, for a nonzero exact
//! entry, `floor(h) ≤ 1e-7·|exact|`: every nonzero entry is checked to 1e-6 relative, and an entry
//! that is exactly zero must have a difference quotient below its rounding floor.

mod common;

use common::{repo_path, Lcg};
use kirchhoff::generate::{hydraulic_line, rc_ladder, Inlet};
use kirchhoff::model::param::Default as ParamDefault;
use kirchhoff::model::{Check, Domain, Dual, Eval, Kind, Model, Params, Pattern, Value};
use kirchhoff_compiler::System;

const RTOL: f64 = 1e-6;
const POINTS: u64 = 8;

/// Typical magnitude of a quantity with SI unit `unit`, and whether it must be positive.
fn scale_of_unit(unit: &str) -> (f64, bool) {
    match unit {
        "Pa" => (1e6, true),
        "m^3/s" => (1e-4, false),
        "m^3" => (1e-4, true),
        "V" => (10.0, false),
        "A" => (1.0, false),
        "m" => (0.01, false),
        "m/s" => (1.0, false),
        "N" => (100.0, false),
        "rad" => (1.0, false),
        "rad/s" => (100.0, false),
        "N*m" => (10.0, false),
        _ => (1.0, false),
    }
}

/// Typical size of a required parameter with SI unit `unit` (the examples of
/// `Params::defaults_or_examples` are all 1, far from physical for a conductance in m³/(s·Pa)).
fn param_scale(unit: &str) -> f64 {
    match unit {
        "Pa" => 1e6,
        "m^3" | "m^2" => 1e-3,
        "m^3/(s*Pa)" => 1e-11,
        "m^3/s" => 1e-4,
        "m^3/rad" => 1e-6,
        "m" => 0.1,
        "N/m" => 1e4,
        "N*m/rad" => 10.0,
        _ => 1.0,
    }
}

/// A value near `start` (or of the typical size when there is none) with magnitude `scale`.
fn sample(rng: &mut Lcg, start: Option<f64>, scale: f64, positive: bool) -> f64 {
    match start {
        Some(s) if positive && s > 0.0 => s * rng.range(0.95, 1.05),
        Some(s) => s + 0.05 * scale.max(s.abs()) * rng.range(-1.0, 1.0),
        None if positive => scale * rng.range(0.5, 1.5),
        None => scale * rng.range(-1.0, 1.0),
    }
}

/// Admissible parameters: defaults and examples, each perturbed within its check. When that
/// breaks a cross-parameter condition of `build` (`x_min < x_max` with both examples at 1), the
/// required scalars are drawn afresh from a wider range until `build` accepts them.
fn build_admissible(ty: &'static kirchhoff::model::ComponentType, rng: &mut Lcg) -> Box<dyn Model> {
    let base = Params::defaults_or_examples(ty.params);
    let mut last_err = String::new();
    for attempt in 0..500 {
        let values = ty
            .params
            .iter()
            .map(|s| match s.kind {
                Kind::List => Value::List(base.list(s.name).to_vec()),
                Kind::Scalar => {
                    let required = s.default == ParamDefault::Required;
                    // A line's bore is millimetres where its length is metres (its resistance ∝ 1/d⁴).
                    let scale = if s.name == "diameter" { 0.01 } else { param_scale(s.unit) };
                    // Required examples are 1: give them a physical size. Defaults already have one.
                    let v = if required { base.get(s.name) * scale } else { base.get(s.name) };
                    let p = match s.check {
                        Check::Finite if attempt > 0 && required => scale * rng.range(-2.0, 2.0),
                        Check::Positive if attempt > 0 && required => scale * rng.range(0.1, 10.0),
                        _ if v != 0.0 => v * rng.range(0.8, 1.25),
                        Check::Finite => scale * rng.range(-0.1, 0.1),
                        _ => scale * rng.range(0.0, 0.1),
                    };
                    let p = match s.check {
                        // A structural count (a line's cells) must be an integer.
                        Check::Range(lo, hi) if s.name == "segments" => p.round().clamp(lo, hi),
                        Check::Range(lo, hi) => p.clamp(lo, hi),
                        _ => p,
                    };
                    Value::Scalar(if s.check.check(p).is_ok() { p } else { v })
                }
            })
            .collect();
        match (ty.build)(&Params::new(ty.params, values)) {
            Ok(m) => return m,
            Err(e) => last_err = e,
        }
    }
    panic!("{}: no admissible parameters in 500 draws: {last_err}", ty.name)
}

/// Every combination of mode values of `m`.
fn mode_combinations(m: &dyn Model) -> Vec<Vec<i32>> {
    let mut out = vec![Vec::new()];
    for k in 0..m.n_modes() {
        let vals = m.mode_values(k);
        assert!(!vals.is_empty(), "mode {k} has no values");
        out = out
            .into_iter()
            .flat_map(|prefix| {
                vals.iter().map(move |&v| {
                    let mut c = prefix.clone();
                    c.push(v);
                    c
                })
            })
            .collect();
    }
    out
}

/// Central differences of a residual vector along one direction, at the ladder of steps
/// `size·10^−m`, m = 1…7: for each step, `(h, r(+h), r(−h))`.
fn ladder(size: f64, mut r: impl FnMut(f64) -> Vec<f64>) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    (1..=7).map(|m| size * 10f64.powi(-m)).map(|h| (h, r(h), r(-h))).collect()
}

/// Checks entry `j` of the column against the ladder (see the module documentation); `Err` gives
/// the closest difference quotient and its step.
fn check_entry(exact: f64, ladder: &[(f64, Vec<f64>, Vec<f64>)], j: usize) -> Result<(), (f64, f64)> {
    let mut best = (f64::INFINITY, f64::NAN, f64::NAN);
    for (h, rp, rm) in ladder {
        let fd = (rp[j] - rm[j]) / (2.0 * h);
        let floor = 64.0 * f64::EPSILON * rp[j].abs().max(rm[j].abs()) / h;
        let resolved = exact == 0.0 || floor <= 0.1 * RTOL * exact.abs();
        if resolved && (exact - fd).abs() <= RTOL * exact.abs().max(fd.abs()) + floor {
            return Ok(());
        }
        if (exact - fd).abs() < best.0 {
            best = ((exact - fd).abs(), fd, *h);
        }
    }
    Err((best.1, best.2))
}

/// Local slot layout of a component: first slot of each port, variable base, and the typical
/// scale and sign constraint of every slot.
struct Layout {
    port_slot: Vec<u16>,
    var_base: usize,
    scale: Vec<(f64, bool)>,
}

fn layout(m: &dyn Model) -> Layout {
    let mut port_slot = Vec::new();
    let mut scale = Vec::new();
    for p in m.ports() {
        port_slot.push(scale.len() as u16);
        if p.domain == Domain::Signal {
            scale.push((1.0, false));
        } else {
            scale.push(scale_of_unit(p.domain.across().1));
            scale.push(scale_of_unit(p.domain.through().expect("physical port").1));
        }
    }
    let var_base = scale.len();
    for v in m.variables() {
        scale.push(scale_of_unit(v.unit));
    }
    Layout { port_slot, var_base, scale }
}

fn eval_f64(m: &dyn Model, l: &Layout, t: f64, x: &[f64], dx: &[f64], modes: &[i32]) -> Vec<f64> {
    let mut r = vec![f64::NAN; m.equations().len()];
    m.residuals_f64(&Eval::new(t, x, dx, &l.port_slot, l.var_base, modes), &mut r);
    r
}

#[test]
fn every_component_jacobian_matches_central_differences() {
    let reg = kirchhoff::library::REGISTRY;
    assert!(reg.len() >= 22, "the registry lists {} types", reg.len());
    let mut checked = 0usize;
    for (ti, ty) in reg.iter().enumerate() {
        let mut rng = Lcg::new(0x5eed_0000 + ti as u64);
        for point in 0..POINTS {
            let m = build_admissible(ty, &mut rng);
            let m = m.as_ref();
            let l = layout(m);
            let ns = l.scale.len();
            let neq = m.equations().len();
            let mut start: Vec<Option<f64>> = vec![None; ns];
            for s in m.starts() {
                assert!(s.slot < ns, "{}: start for slot {} of {ns}", ty.name, s.slot);
                start[s.slot] = Some(s.value);
            }
            let x: Vec<f64> =
                (0..ns).map(|k| sample(&mut rng, start[k], l.scale[k].0, l.scale[k].1)).collect();
            let dx: Vec<f64> = (0..ns).map(|k| sample(&mut rng, None, l.scale[k].0, false)).collect();
            let t = rng.range(0.0, 2.0);
            // The compiler evaluates the structure once, at the start values: it must not depend
            // on the point. Take it at a second, independent point.
            let xq: Vec<f64> =
                (0..ns).map(|k| sample(&mut rng, start[k], l.scale[k].0, l.scale[k].1)).collect();
            let dxq: Vec<f64> = (0..ns).map(|k| sample(&mut rng, None, l.scale[k].0, false)).collect();
            for modes in mode_combinations(m) {
                let ctx = format!("{} (point {point}, modes {modes:?})", ty.name);
                let r0 = eval_f64(m, &l, t, &x, &dx, &modes);
                assert!(r0.iter().all(|v| v.is_finite()), "{ctx}: residual {r0:?} at x = {x:?}");

                // Structure, at the other point.
                let xp: Vec<Pattern> = (0..ns).map(|k| Pattern::var(xq[k], k)).collect();
                let dxp: Vec<Pattern> = (0..ns).map(|k| Pattern::der(dxq[k], k)).collect();
                let mut rp = vec![Pattern::default(); neq];
                m.residuals_pattern(&Eval::new(t, &xp, &dxp, &l.port_slot, l.var_base, &modes), &mut rp);

                for wrt_der in [false, true] {
                    for k in 0..ns {
                        let (mut xd, mut dxd): (Vec<Dual>, Vec<Dual>) = (
                            x.iter().map(|&v| Dual::new(v, 0.0)).collect(),
                            dx.iter().map(|&v| Dual::new(v, 0.0)).collect(),
                        );
                        if wrt_der {
                            dxd[k].d = 1.0;
                        } else {
                            xd[k].d = 1.0;
                        }
                        let mut rd = vec![Dual::default(); neq];
                        m.residuals_dual(&Eval::new(t, &xd, &dxd, &l.port_slot, l.var_base, &modes), &mut rd);

                        let base = if wrt_der { dx[k] } else { x[k] };
                        let fds = ladder(base.abs().max(l.scale[k].0), |delta| {
                            let (mut xs, mut dxs) = (x.clone(), dx.clone());
                            if wrt_der {
                                dxs[k] += delta;
                            } else {
                                xs[k] += delta;
                            }
                            eval_f64(m, &l, t, &xs, &dxs, &modes)
                        });
                        let what = if wrt_der { "ẋ" } else { "x" };
                        for j in 0..neq {
                            assert_eq!(rd[j].v, r0[j], "{ctx}: dual value of residual {j} differs from f64");
                            let ex = rd[j].d;
                            if let Err((fd, h)) = check_entry(ex, &fds, j) {
                                panic!(
                                    "{ctx}: ∂r{j}/∂{what}{k}: exact {ex:e}, closest central difference \
                                     {fd:e} (h = {h:e}) at x = {x:?}, ẋ = {dx:?}"
                                );
                            }
                            let bits = if wrt_der { rp[j].yd } else { rp[j].y };
                            if ex != 0.0 {
                                assert!(
                                    bits >> k & 1 == 1,
                                    "{ctx}: ∂r{j}/∂{what}{k} = {ex:e} but the pattern says structurally zero"
                                );
                            }
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    eprintln!("{checked} Jacobian entries checked over {} component types", reg.len());
    assert!(checked > 1000);
}

/// A model using every type of the first library at least once, across all domains.
const ALL_DOMAINS: &str = r#"(
    version: 1,
    components: {
        "vs": VoltageSource(v: "12 V", v_before: "0 V", step_time: "0.1 s"),
        "is": CurrentSource(i: "0.5 A", i_before: "0.1 A", step_time: "0.2 s"),
        "r1": Resistor(r: "10 Ohm"),
        "r2": Resistor(r: "22 Ohm"),
        "c1": Capacitor(c: "1 mF", v0: "1 V"),
        "l1": Inductor(l: "10 mH", i0: "0.2 A"),
        "gnd": Ground,
        "wall": Fixed,
        "k": Spring(k: "1000 N/m", s0: "0.01 m"),
        "d": Damper(d: "20 N*s/m"),
        "m": Mass(m: "2 kg", x0: "0.01 m", v0: "0.5 m/s"),
        "push": Force(f: "5 N"),
        "cmd": Step(after: 10, before: 0, time: "0.3 s"),
        "frame": RotationalFixed,
        "shaft": RotationalSpring(k: "50 N*m/rad"),
        "bearing": RotationalDamper(d: "0.1 N*m*s/rad"),
        "rotor": Inertia(j: "0.01 kg*m^2", w0: "100 rad/s"),
        "motor": Torque(tau: "1 N*m"),
        "load": Constant(k: 2),
        "pump": FlowSource(q: "1 l/min"),
        "v1": Volume(volume: "0.5 l", p0: "20 bar"),
        "o1": LaminarOrifice(g: "1e-11 m^3/(s*Pa)"),
        "v2": Volume(volume: "0.2 l", p0: "10 bar"),
        "o2": LaminarOrifice(g: "2e-11 m^3/(s*Pa)"),
        "tank": PressureSource(p: "1 bar"),
    },
    connections: [
        ["vs.p", "r1.p"],
        ["r1.n", "c1.p", "l1.p", "is.n"],
        ["l1.n", "r2.p"],
        ["r2.n", "c1.n", "vs.n", "is.p", "gnd.p"],
        ["wall.flange", "k.a", "d.a"],
        ["k.b", "d.b", "m.flange", "push.flange"],
        ["cmd.y", "push.f"],
        ["frame.flange", "shaft.a", "bearing.a"],
        ["shaft.b", "rotor.flange", "bearing.b", "motor.flange"],
        ["load.y", "motor.tau"],
        ["pump.port", "v1.port", "o1.a"],
        ["o1.b", "v2.port", "o2.a"],
        ["o2.b", "tank.port"],
    ],
    simulation: (stop: 1),
)"#;

fn dae_models() -> Vec<(String, String)> {
    let file = |p: &str| (p.to_string(), std::fs::read_to_string(repo_path(p)).expect(p));
    vec![
        file("models/rc.ron"),
        file("models/msd.ron"),
        file("models/eha.ron"),
        file("models/eha_duty.ron"),
        ("all_domains".to_string(), ALL_DOMAINS.to_string()),
        ("ladder(20)".to_string(), rc_ladder(20)),
        ("hydraulic_line(10, flow)".to_string(), hydraulic_line(10, Inlet::Flow(1e-5))),
        ("hydraulic_line(10, pressure)".to_string(), hydraulic_line(10, Inlet::Pressure(1e7))),
    ]
}

#[test]
fn compiled_dae_jacobians_match_central_differences() {
    for (name, text) in dae_models() {
        let checked = check_dae(&name, &text);
        eprintln!("{name}: {checked} DAE Jacobian entries checked");
    }
}

/// Checks the compiled Jacobian of one model; returns the number of entries checked.
fn check_dae(name: &str, text: &str) -> usize {
    let mut checked = 0;
    let nl = kirchhoff::parse(name, text).unwrap_or_else(|d| panic!("{}", d.render()));
    let mut dae = kirchhoff::compiler::compile(&nl).unwrap_or_else(|d| panic!("{}", d.render()));
    let n = dae.n;
    let mut rng = Lcg::new(n as u64 * 7919);
    let scales: Vec<(f64, bool)> = dae.units.iter().map(|u| scale_of_unit(u)).collect();
    for point in 0..POINTS {
        let y: Vec<f64> = (0..n)
            .map(|i| {
                let start = (dae.fixed[i] || dae.y0[i] != 0.0).then_some(dae.y0[i]);
                sample(&mut rng, start, scales[i].0, scales[i].1)
            })
            .collect();
        let yp: Vec<f64> = (0..n).map(|i| sample(&mut rng, None, scales[i].0, false)).collect();
        let t = rng.range(0.0, 1.0);
        let cj = 10f64.powf(rng.range(-1.0, 4.0));
        // Random admissible modes.
        let mut modes = dae.modes().to_vec();
        for c in dae.components() {
            for k in 0..c.nmodes {
                let vals = c.model.mode_values(k);
                modes[c.mode0 + k] = vals[(rng.next_f64() * vals.len() as f64) as usize % vals.len()];
            }
        }
        dae.set_modes(&modes);

        let mut dense = vec![0.0; n * n];
        dae.jacobian_dense(t, cj, &y, &yp, |r, c, v| dense[c * n + r] += v);
        let mut values = vec![0.0; dae.nnz()];
        dae.jacobian_sparse(t, cj, &y, &yp, &mut values);
        let mut from_sparse = vec![0.0; n * n];
        for c in 0..n {
            for p in dae.pattern.col_ptr[c]..dae.pattern.col_ptr[c + 1] {
                from_sparse[c * n + dae.pattern.row_idx[p]] = values[p];
            }
        }
        assert_eq!(dense, from_sparse, "{name}: dense and sparse Jacobians differ");

        for c in 0..n {
            let fds = ladder(y[c].abs().max(scales[c].0), |delta| {
                let (mut ys, mut yps) = (y.clone(), yp.clone());
                ys[c] += delta;
                yps[c] += cj * delta;
                let mut r = vec![0.0; n];
                dae.residual(t, &ys, &yps, &mut r);
                r
            });
            for r in 0..n {
                let ex = dense[c * n + r];
                if let Err((fd, h)) = check_entry(ex, &fds, r) {
                    panic!(
                        "{name} point {point}: ∂F[{r}] ({})/∂y[{c}] (`{}`), cj = {cj:e}: exact {ex:e}, \
                         closest central difference {fd:e} (h = {h:e})",
                        dae.describe_row(r),
                        dae.names[c]
                    );
                }
                checked += 1;
            }
        }
    }
    checked
}
