//! Independent machines in one model (a fleet): an event in one of them is made consistent in
//! that machine alone and its surfaces alone start a new history, the others going on as they
//! were. The reference is each machine simulated on its own: its events and its trajectory do not
//! depend on the machines beside it. (The fleet against the hand-written fleet of
//! `benches/eha_hand/fleet.rs` is in tests/eha_hand.rs.)

mod common;

use std::path::PathBuf;

use common::repo_path;

/// A fresh directory holding `files` (name, text).
fn dir_with(test: &str, files: &[(&str, String)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kirchhoff-fleet-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

fn run(path: &std::path::Path) -> (kirchhoff::solver::Memory, kirchhoff::solver::Summary) {
    let nl = kirchhoff::load(path).unwrap_or_else(|d| panic!("{}", d.render()));
    let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    kirchhoff::run_netlist(&nl, &opts).unwrap_or_else(|e| panic!("{e}"))
}

/// The duty-cycle machine (`models/eha_duty.ron`) as a sub-model whose oil stiffness an
/// including file sets, and a model of `copies` of it, `m0`, `m1`, …, with the stiffnesses `betas`.
fn machine_and_fleet(betas: &[f64], rtol: f64) -> (String, String) {
    let duty = std::fs::read_to_string(repo_path("models/eha_duty.ron")).unwrap();
    let at = duty.rfind("simulation:").unwrap();
    let machine = format!(
        "{}parameters: {{ \"bulk_modulus\": [\"cylinder.bulk_modulus\"] }},\n    {}",
        &duty[..at],
        &duty[at..]
    );
    let mut comps = String::new();
    let mut outs = String::new();
    for (k, b) in betas.iter().enumerate() {
        comps.push_str(&format!(
            "        \"m{k}\": Submodel(file: \"machine.ron\", bulk_modulus: \"{b} Pa\"),\n"
        ));
        for o in ["x", "P1", "P2"] {
            outs.push_str(&format!("        \"m{k}_{o}\": \"m{k}.{o}\",\n"));
        }
    }
    let fleet = format!(
        "(\n    version: 1,\n    components: {{\n{comps}    }},\n    connections: [],\n    outputs: {{\n{outs}    }},\n    \
         simulation: (start: 0, stop: 2.5, output_step: \"1 ms\", rtol: {rtol}, atol: 1e-8, error_control: \"states\"),\n)\n"
    );
    (machine, fleet)
}

/// Three duty-cycle machines whose oils differ (6.5e8, 7.5e8, 8.5e8 Pa: their pressures ring at
/// different frequencies, so their 240-odd valve openings and closings fall at different times):
/// each machine's events in the fleet are the events of that machine simulated alone — the same
/// ones, in the same order, at the same times to within the solver's own error — and so are its
/// position and pressures. Each valve event of one machine restarts the fleet there, and is made
/// consistent in that machine alone, its neighbours' surfaces keeping their history.
#[test]
fn each_machine_of_a_fleet_has_the_events_and_trajectory_it_has_alone() {
    let betas = [6.5e8, 7.5e8, 8.5e8];
    let rtol = 1e-9;
    let (machine, fleet) = machine_and_fleet(&betas, rtol);
    let mut files = vec![("machine.ron", machine.clone()), ("fleet.ron", fleet)];
    let names = ["one0.ron", "one1.ron", "one2.ron", "ref0.ron", "ref1.ron", "ref2.ron"];
    for (k, &b) in betas.iter().enumerate() {
        files.push((names[k], machine_and_fleet(&[b], rtol).1));
        files.push((names[3 + k], machine_and_fleet(&[b], 1e-12).1.replace("atol: 1e-8", "atol: 1e-12")));
    }
    let dir = dir_with("duty", &files);
    let (fm, fs) = run(&dir.join("fleet.ron"));
    assert!(fs.restarts_local > 0, "no restart was made consistent machine by machine");
    // The yardstick: each machine alone at rtol 1e-9 against the same machine at rtol 1e-12
    // (its error, the solver's: for `eha_duty.ron` about 3e-9 m in x, 36 Pa in P1, 1.1 µs in
    // the event times). The fleet's machine may differ from the machine alone by the errors
    // of both runs, no more: twice that.
    for k in 0..betas.len() {
        let (om, os) = run(&dir.join(format!("one{k}.ron")));
        let (rm, rs) = run(&dir.join(format!("ref{k}.ron")));
        let prefix = format!("m{k}.");
        let mine: Vec<&kirchhoff::solver::Event> =
            fs.events.iter().filter(|e| e.component.starts_with(&prefix)).collect();
        let theirs: Vec<&kirchhoff::solver::Event> = os.events.iter().collect();
        assert!(theirs.len() > 200, "machine {k}: {} events alone", theirs.len());
        assert_eq!(mine.len(), theirs.len(), "machine {k}: events in the fleet and alone");
        assert_eq!(rs.events.len(), theirs.len(), "machine {k}: events alone and in the reference");
        let (mut apart, mut error) = (0.0f64, 0.0f64);
        for ((a, b), r) in mine.iter().zip(&theirs).zip(&rs.events) {
            // Alone, the machine is `m0`.
            let (ca, cb) = (&a.component[prefix.len()..], &b.component["m0.".len()..]);
            assert_eq!((ca, &a.event, a.direction), (cb, &b.event, b.direction));
            apart = apart.max((a.t - b.t).abs());
            error = error.max((b.t - r.t).abs());
        }
        eprintln!("machine {k}: event times in the fleet and alone {apart:e} s apart, alone {error:e} s off");
        assert!(apart <= 2.0 * error, "machine {k}: event times {apart:e} s apart (error {error:e} s)");
        for o in ["x", "P1", "P2"] {
            let a = common::column(&fm, &format!("m{k}_{o}"));
            let b = common::column(&om, &format!("m0_{o}"));
            let r = common::column(&rm, &format!("m0_{o}"));
            assert_eq!(a.len(), b.len(), "machine {k}: rows of {o}");
            let apart = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            let error = b.iter().zip(&r).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            eprintln!("machine {k}: {o} in the fleet and alone {apart:e} apart, alone {error:e} off");
            assert!(apart <= 2.0 * error, "machine {k}: {o} {apart:e} apart (error {error:e})");
        }
    }
}

#[path = "../benches/fleet.rs"]
mod fleet_text;

/// The compiled fleet's independent subsystems: three EHAs are three subsystems of 7 unknowns
/// and 7 rows each, every unknown, row and surface in exactly one; and one subsystem evaluated
/// alone gives what the whole model's evaluation gives in its rows, columns and surfaces — the
/// residual and the surfaces to the last bit (the same operations on the same values), the
/// block of a consistent initialisation (∂F/∂ẏ in a state's column, ∂F/∂y in an algebraic
/// unknown's) equal to the whole model's exact `jacobian_parts` there.
#[test]
fn a_subsystem_evaluated_alone_is_its_part_of_the_whole() {
    use kirchhoff_compiler::System;
    let nl = kirchhoff::parse("fleet.ron", &fleet_text::eha_fleet(3, 0.3, "klu")).unwrap();
    let mut dae = kirchhoff::compiler::compile(&nl).unwrap_or_else(|d| panic!("{}", d.render()));
    let subs = dae.subsystems().expect("the reduced form has subsystems").clone();
    let n = dae.n;
    let nsurf = dae.surfaces.len();
    let mut seen = (vec![0; n], vec![0; n], vec![0; nsurf]);
    // Besides the machines, each ground's current is a subsystem of its own (no row reads it)
    // with nothing for IDA: no unknown, no row, no surface.
    let machines: Vec<usize> = (0..subs.count).filter(|&s| !subs.unknowns(s).is_empty()).collect();
    assert_eq!(machines.len(), 3);
    for s in 0..subs.count {
        if !machines.contains(&s) {
            assert!(subs.rows(s).is_empty() && subs.surfaces(s).is_empty());
            continue;
        }
        assert_eq!(subs.unknowns(s).len(), 7);
        assert_eq!(subs.rows(s).len(), 7);
        assert_eq!(subs.surfaces(s).len(), nsurf / 3);
        subs.unknowns(s).iter().for_each(|&i| seen.0[i as usize] += 1);
        subs.rows(s).iter().for_each(|&i| seen.1[i as usize] += 1);
        subs.surfaces(s).iter().for_each(|&i| seen.2[i as usize] += 1);
    }
    assert!(seen.0.iter().chain(&seen.1).chain(&seen.2).all(|&c| c == 1));
    // A point away from the start (every unknown and rate perturbed).
    let mut rng = common::Lcg::new(17);
    let y: Vec<f64> = dae.y0.iter().map(|&v| v + rng.range(-1.0, 1.0) * (1e-6 + 0.01 * v.abs())).collect();
    let yp: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let t = 0.2;
    let mut r = vec![0.0; n];
    dae.residual(t, &y, &yp, &mut r);
    assert!(r.iter().all(|v| v.is_finite()), "a point where the equations are defined");
    let mut g = vec![0.0; nsurf];
    dae.surface_values(t, &y, &yp, &mut g);
    let (mut dy, mut dyp) = (vec![vec![0.0; n]; n], vec![vec![0.0; n]; n]);
    dae.jacobian_parts(t, &y, &yp, |i, j, v| dy[i][j] += v, |i, j, v| dyp[i][j] += v);
    let differential = dae.differential.clone();
    for s in 0..subs.count {
        let mut rs = vec![f64::NAN; n];
        dae.residual_of(s, t, &y, &yp, &mut rs);
        for &i in subs.rows(s) {
            assert_eq!(rs[i as usize].to_bits(), r[i as usize].to_bits(), "row {i}");
        }
        let mut gs = vec![f64::NAN; nsurf];
        dae.surface_values_of(s, t, &y, &yp, &mut gs);
        for &k in subs.surfaces(s) {
            assert_eq!(gs[k as usize].to_bits(), g[k as usize].to_bits(), "surface {k}");
        }
        let mut block = vec![vec![0.0; n]; n];
        dae.consistency_block(s, t, &y, &yp, |i, j, v| block[i][j] += v);
        for &i in subs.rows(s) {
            for &j in subs.unknowns(s) {
                let (i, j) = (i as usize, j as usize);
                let want = if differential[j] { dyp[i][j] } else { dy[i][j] };
                let got = block[i][j];
                assert!((got - want).abs() <= 1e-12 * want.abs(), "({i}, {j}): {got} against {want}");
            }
        }
        // Nothing outside the subsystem.
        for (i, row) in block.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    assert!(subs.of_row[i] == s as u32 && subs.of_unknown[j] == s as u32);
                }
            }
        }
    }
}

/// Two independent loops, each an algebraic loop through a product (y = u − ½·y², left to IDA as
/// an algebraic unknown: the product is not explicit in y) feeding an integrator through a cube
/// (ẋ = y³), with steps of u at different times: each step is made consistent in its own loop
/// alone — the algebraic y by Newton's method on the quadratic, the derivative of x with it —
/// and the results are the closed forms y = √(1 + 2u) − 1, x = ∫ y³ dt.
#[test]
fn a_nonlinear_algebraic_loop_is_made_consistent_in_its_subsystem_alone() {
    let text = r#"(
        version: 1,
        components: {
            "ua": Step(after: 3, before: 1, time: "0.5 s"),
            "sa": Sum(signs: [1, -0.5]), "pa": Product, "wa": Power(exponent: 3), "ia": Integrator(k: 1),
            "ub": Step(after: 2, before: 1, time: "0.7 s"),
            "sb": Sum(signs: [1, -0.5]), "pb": Product, "wb": Power(exponent: 3), "ib": Integrator(k: 1),
        },
        connections: [
            ["ua.y", "sa.u1"], ["sa.y", "pa.u1", "pa.u2", "wa.u"], ["pa.y", "sa.u2"], ["wa.y", "ia.u"],
            ["ub.y", "sb.u1"], ["sb.y", "pb.u1", "pb.u2", "wb.u"], ["pb.y", "sb.u2"], ["wb.y", "ib.u"],
        ],
        outputs: { "ya": "sa.y", "xa": "ia.y", "yb": "sb.y", "xb": "ib.y" },
        simulation: (stop: 1, output_step: "10 ms", rtol: 1e-8, atol: 1e-10),
    )"#;
    let nl = kirchhoff::parse("loops.ron", text).unwrap_or_else(|d| panic!("{}", d.render()));
    let dae = kirchhoff::compiler::compile(&nl).unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!((dae.stats.differential, dae.stats.algebraic), (2, 2), "y and x of each loop for IDA");
    let (mem, s) = kirchhoff::run("loops.ron", text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.restarts_local, 2, "each step made consistent in its own loop");
    let y = |u: f64| (1.0 + 2.0 * u).sqrt() - 1.0;
    let x = |t: f64, t_step: f64, u_after: f64| {
        y(1.0).powi(3) * t.min(t_step) + y(u_after).powi(3) * (t - t_step).max(0.0)
    };
    let t = &mem.t;
    for (name, exact) in [
        ("ya", &(|t: f64| y(if t <= 0.5 { 1.0 } else { 3.0 })) as &dyn Fn(f64) -> f64),
        ("yb", &|t: f64| y(if t <= 0.7 { 1.0 } else { 2.0 })),
        ("xa", &|t: f64| x(t, 0.5, 3.0)),
        ("xb", &|t: f64| x(t, 0.7, 2.0)),
    ] {
        let v = common::column(&mem, name);
        // The row at a step time holds the values just before it; the rows after, the new loop's.
        let err = t
            .iter()
            .zip(&v)
            .filter(|(&t, _)| (t - 0.5).abs() > 1e-9 && (t - 0.7).abs() > 1e-9)
            .map(|(&t, &v)| (v - exact(t)).abs());
        let err = err.fold(0.0, f64::max);
        eprintln!("{name}: max error {err:e}");
        assert!(err < 1e-7, "{name}: max error {err:e}");
    }
}
