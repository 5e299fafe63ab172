//! The Robertson problem of SUNDIALS' `idaRoberts_dns.c` / `idaRoberts_klu.c`
//! through the wrapper, checked against the figures SUNDIALS publishes in
//! `idaRoberts_dns.out` / `idaRoberts_klu.out` (embedded below, and also
//! parsed from Debian's doc folder when it is installed).

#[allow(dead_code)]
#[path = "../shared/roberts.rs"]
mod roberts;

use roberts::{Published, Row, Solver};

/// Compare the wrapper's table with a published one: same number of lines,
/// t and y at the printed precision (5 significant digits), same root flags,
/// same step count and order, h within 1.5 units of its last printed digit.
fn compare(rows: &[Row], published: &[Published], what: &str) {
    assert_eq!(rows.len(), published.len(), "{what}: number of lines");
    for (i, (r, p)) in rows.iter().zip(published).enumerate() {
        assert!(roberts::matches_printed(r.t, p.t), "{what} line {i}: t = {:e}, published {:e}", r.t, p.t);
        for c in 0..3 {
            assert!(
                roberts::matches_printed(r.y[c], p.y[c]),
                "{what} line {i} (t = {:e}): y{} = {:e}, published {:e}",
                r.t,
                c + 1,
                r.y[c],
                p.y[c]
            );
        }
        assert_eq!(r.roots, p.roots, "{what} line {i}: rootsfound");
        assert_eq!(r.nst, p.nst, "{what} line {i}: nst");
        assert_eq!(r.k, p.k, "{what} line {i}: k");
        let unit = {
            let sci = format!("{:e}", p.h);
            let e: i32 = sci[sci.find('e').unwrap() + 1..].parse().unwrap();
            10f64.powi(e - 4)
        };
        assert!((r.h - p.h).abs() <= 1.5 * unit, "{what} line {i}: h = {:e}, published {:e}", r.h, p.h);
    }
}

fn read_out(name: &str) -> Option<String> {
    std::fs::read_to_string(format!("{}/{name}", roberts::DOC_DIR)).ok()
}

#[test]
fn embedded_tables_equal_debian_out_files_when_installed() {
    // Guards the embedded copies against typos; skipped (nothing to compare
    // with) only when the doc files are absent.
    for (file, embedded) in
        [("idaRoberts_dns.out", roberts::published_dns()), ("idaRoberts_klu.out", roberts::published_klu())]
    {
        if let Some(text) = read_out(file) {
            assert_eq!(roberts::parse_out(&text), embedded, "{file}");
        }
    }
}

#[test]
fn dense_matches_published_idaroberts_dns_out() {
    let mut ida = roberts::build(Solver::Dense).unwrap();
    let rows = roberts::run(&mut ida).unwrap();
    compare(&rows, &roberts::published_dns(), "embedded dns table");
    if let Some(text) = read_out("idaRoberts_dns.out") {
        compare(&rows, &roberts::parse_out(&text), "idaRoberts_dns.out");
    }
    // The two roots: y3 = 0.01 at t = 0.26402 (g1 rising), y1 = 1e-4 at
    // t = 2.0788e7 (g0 falling).
    let roots: Vec<(f64, [i32; 2])> = rows.iter().filter_map(|r| r.roots.map(|g| (r.t, g))).collect();
    assert_eq!(roots.len(), 2);
    assert!(roberts::matches_printed(roots[0].0, 2.6402e-01));
    assert_eq!(roots[0].1, [0, 1]);
    assert!(roberts::matches_printed(roots[1].0, 2.0788e+07));
    assert_eq!(roots[1].1, [-1, 0]);
    // At a root the root function is zero to within IDA's root tolerance.
    let r0 = rows.iter().find(|r| r.roots == Some([0, 1])).unwrap();
    assert!((r0.y[2] - 0.01).abs() < 1e-9, "y3 at root = {}", r0.y[2]);
    // check_ans of the C program: WRMS error against the published reference
    // solution at 4e10 below 1.
    let err = roberts::check_ans(ida.y());
    assert!(err < 1.0, "check_ans error {err}");
}

#[test]
fn dense_final_counters_match_published_statistics() {
    // "Final Statistics" block of idaRoberts_dns.out.
    let mut ida = roberts::build(Solver::Dense).unwrap();
    roberts::run(&mut ida).unwrap();
    let s = ida.stats().unwrap();
    assert_eq!(s.steps, 362);
    assert_eq!(s.error_test_fails, 15);
    assert_eq!(s.step_solve_fails, 0);
    assert_eq!(s.residual_evals, 537);
    assert_eq!(s.nonlinear_iters, 537);
    assert_eq!(s.nonlinear_conv_fails, 5);
    assert_eq!(s.linear_setups, 60);
    assert_eq!(s.jacobian_evals, 60);
    assert_eq!(s.residual_evals_for_fd_jacobian, 0);
    assert_eq!(s.root_evals, 404);
    assert_eq!(s.last_order, 2);
    assert_eq!(s.current_order, 2);
    assert!((s.current_time / 41226212070.53522 - 1.0).abs() < 1e-12);
    assert!((s.last_step / 7548045540.281308 - 1.0).abs() < 1e-12);
    assert!((s.current_step / 7548045540.281308 - 1.0).abs() < 1e-12);
    // The whole table printed by IDAPrintAllStats is the published one.
    let table = ida.print_all_stats(sundials_wrapper::StatsFormat::Table).unwrap();
    assert!(table.contains("Steps                        = 362\n"), "{table}");
    assert!(table.contains("Root fn evals                = 404"), "{table}");
    if let Some(text) = read_out("idaRoberts_dns.out") {
        let published = text.split("Final Statistics:\n").nth(1).unwrap();
        assert_eq!(table.trim_end(), published.trim_end());
    }
}

#[test]
fn klu_csr_matches_published_idaroberts_klu_out() {
    let mut ida = roberts::build(Solver::KluCsr).unwrap();
    let rows = roberts::run(&mut ida).unwrap();
    compare(&rows, &roberts::published_klu(), "embedded klu table");
    if let Some(text) = read_out("idaRoberts_klu.out") {
        compare(&rows, &roberts::parse_out(&text), "idaRoberts_klu.out");
    }
    let roots: Vec<f64> = rows.iter().filter(|r| r.roots.is_some()).map(|r| r.t).collect();
    assert_eq!(roots.len(), 2);
    assert!(roberts::matches_printed(roots[0], 2.6402e-01));
    assert!(roberts::matches_printed(roots[1], 2.0801e+07));
    // "Final Run Statistics" of idaRoberts_klu.out. Its "root fn.
    // evaluations = 417" is not asserted: that file predates SUNDIALS 6.4.1,
    // whose C example itself prints 409 here (so does the wrapper).
    let s = ida.stats().unwrap();
    assert_eq!(s.steps, 375);
    assert_eq!(s.residual_evals, 529);
    assert_eq!(s.jacobian_evals, 54);
    assert_eq!(s.nonlinear_iters, 529);
    assert_eq!(s.error_test_fails, 10);
    assert_eq!(s.nonlinear_conv_fails, 4);
    assert_eq!(s.step_solve_fails, 0);
}

#[test]
fn klu_csc_agrees_with_published_values() {
    // The same Jacobian in CSC storage (the example's unused `jacrobCSC`):
    // values agree with the published klu table to its printed precision.
    let mut ida = roberts::build(Solver::KluCsc).unwrap();
    let rows = roberts::run(&mut ida).unwrap();
    let published = roberts::published_klu();
    assert_eq!(rows.len(), published.len());
    for (r, p) in rows.iter().zip(&published) {
        assert!(roberts::matches_printed(r.t, p.t), "t {:e} vs {:e}", r.t, p.t);
        for c in 0..3 {
            assert!(
                roberts::matches_printed(r.y[c], p.y[c]),
                "t = {:e}: y{} = {:e} vs {:e}",
                r.t,
                c + 1,
                r.y[c],
                p.y[c]
            );
        }
    }
}

#[test]
fn printf_emulation_matches_c() {
    // Known outputs of glibc's printf for these inputs.
    assert_eq!(roberts::c_exp_w(0.26402, 10, 4), "2.6402e-01");
    assert_eq!(roberts::c_exp_w(4.0e10, 10, 4), "4.0000e+10");
    assert_eq!(roberts::c_exp_w(1.9456e-13, 12, 4), "  1.9456e-13");
    assert_eq!(roberts::c_g(1e-4, 6), "0.0001");
    assert_eq!(roberts::c_g(1e-8, 6), "1e-08");
    assert_eq!(roberts::c_g(1e-6, 6), "1e-06");
    assert_eq!(roberts::c_g(1.0, 6), "1");
    assert_eq!(roberts::c_g(0.0, 6), "0");
    assert_eq!(roberts::c_g(123456789.0, 6), "1.23457e+08");
}

/// A timed linear solver gives the same solution (its operations are SUNDIALS' own, wrapped)
/// and counts as many setups as IDA's own counter, for dense and KLU; an untimed one counts
/// nothing.
#[test]
fn timed_linear_solver_counts_what_ida_counts() {
    let mut plain = roberts::build(Solver::Dense).unwrap();
    let before = sundials_wrapper::linear_solver_time();
    let y_plain = roberts::run_quiet(&mut plain).unwrap();
    assert_eq!(sundials_wrapper::linear_solver_time(), before, "an untimed solver is not timed");
    for solver in [Solver::Dense, Solver::KluCsc] {
        let mut ida = roberts::build(solver).unwrap();
        ida.time_linear_solver().unwrap();
        let before = sundials_wrapper::linear_solver_time();
        let y = roberts::run_quiet(&mut ida).unwrap();
        let after = sundials_wrapper::linear_solver_time();
        let stats = ida.stats().unwrap();
        assert_eq!((after.setups - before.setups) as i64, stats.linear_setups, "{solver:?}");
        assert!((after.solves - before.solves) as i64 >= stats.nonlinear_iters, "{solver:?}");
        if solver == Solver::Dense {
            assert_eq!(y.to_bits(), y_plain.to_bits(), "timing changed the solution");
        }
    }
}
