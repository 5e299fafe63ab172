//! Solver behaviour against closed forms: moves, dense vs KLU, interpolated
//! output, stop times, consistent initial conditions, argument checks.

use sundials_wrapper::{Atol, DenseMatrixMut, Error, IcMode, Ida, JacArgs, SparsePattern, StepKind, Task};

fn rel_err(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// y' = -k y, y(0) = 1: y = exp(-k t). Built in a function and returned by
/// value, i.e. moved out of the frame that created it.
fn decay(k: f64, rtol: f64) -> Ida {
    let mut ida = Ida::new(0.0, &[1.0], &[-k], move |_t, y, yp, r| {
        r[0] = yp[0] + k * y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(rtol, Atol::Scalar(rtol * 1e-2)).unwrap();
    ida.set_dense_solver(Some(Box::new(move |a: &JacArgs, j: &mut DenseMatrixMut| {
        j.set(0, 0, k + a.cj);
        Ok(())
    })))
    .unwrap();
    ida
}

#[test]
fn solver_moved_between_calls_still_correct() {
    let mut a = decay(1.0, 1e-9);
    let mut b = decay(2.0, 1e-9);
    a.solve(1.0, Task::Normal).unwrap();
    b.solve(1.0, Task::Normal).unwrap();

    // Move both into a Vec, swap them around, then into Boxes.
    let mut v = vec![a, b];
    v.swap(0, 1);
    let (b, a) = (v.remove(0), v.remove(0));
    let mut a = Box::new(a);
    let mut b = Box::new(b);
    std::mem::swap(&mut a, &mut b);
    std::mem::swap(&mut a, &mut b);
    a.solve(2.0, Task::Normal).unwrap();
    b.solve(2.0, Task::Normal).unwrap();
    assert!(rel_err(a.y()[0], (-2.0f64).exp()) < 1e-6, "a = {}", a.y()[0]);
    assert!(rel_err(b.y()[0], (-4.0f64).exp()) < 1e-6, "b = {}", b.y()[0]);

    // And out of the Box again, through a function boundary.
    fn finish(mut ida: Ida, t: f64) -> Ida {
        ida.solve(t, Task::Normal).unwrap();
        ida
    }
    let a = finish(*a, 3.0);
    assert!(rel_err(a.y()[0], (-3.0f64).exp()) < 1e-6);
}

/// Linear index-1 DAE: y1' = -y1, y2' = -2 y2, 0 = y3 - y1 - y2, so
/// y1 = e^-t, y2 = e^-2t, y3 = e^-t + e^-2t.
fn linear_dae() -> Ida {
    let mut ida = Ida::new(0.0, &[1.0, 1.0, 2.0], &[-1.0, -2.0, -3.0], |_t, y, yp, r| {
        r[0] = yp[0] + y[0];
        r[1] = yp[1] + 2.0 * y[1];
        r[2] = y[2] - y[0] - y[1];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-12, Atol::Scalar(1e-14)).unwrap();
    ida.set_max_num_steps(100_000).unwrap();
    ida
}

fn exact(t: f64) -> [f64; 3] {
    let (a, b) = ((-t).exp(), (-2.0 * t).exp());
    [a, b, a + b]
}

#[test]
fn dense_and_klu_agree_on_linear_dae() {
    let mut dense = linear_dae();
    dense
        .set_dense_solver(Some(Box::new(|a: &JacArgs, j: &mut DenseMatrixMut| {
            j.set(0, 0, 1.0 + a.cj);
            j.set(1, 1, 2.0 + a.cj);
            j.set(2, 0, -1.0);
            j.set(2, 1, -1.0);
            j.set(2, 2, 1.0);
            Ok(())
        })))
        .unwrap();
    let mut klu = linear_dae();
    // CSC: column 0 rows {0, 2}, column 1 rows {1, 2}, column 2 row {2}.
    let pattern = SparsePattern { n: 3, col_ptr: vec![0, 2, 4, 5], row_idx: vec![0, 2, 1, 2, 2] };
    assert_eq!(pattern.nnz(), 5);
    klu.set_klu_solver(pattern, |a, v| {
        v[0] = 1.0 + a.cj;
        v[1] = -1.0;
        v[2] = 2.0 + a.cj;
        v[3] = -1.0;
        v[4] = 1.0;
        Ok(())
    })
    .unwrap();
    for tout in [0.25, 0.5, 1.0, 2.0] {
        dense.solve(tout, Task::Normal).unwrap();
        klu.solve(tout, Task::Normal).unwrap();
        let ex = exact(tout);
        for (i, &e) in ex.iter().enumerate() {
            let (d, k) = (dense.y()[i], klu.y()[i]);
            assert!(rel_err(k, d) < 1e-10, "t = {tout}, y{i}: dense {d:e}, klu {k:e}");
            assert!(rel_err(d, e) < 1e-9, "t = {tout}, y{i}: dense {d:e} vs exact {e:e}");
        }
    }
    let (sd, sk) = (dense.stats().unwrap(), klu.stats().unwrap());
    assert!(sd.jacobian_evals > 0 && sk.jacobian_evals > 0);
    assert_eq!(sd.residual_evals_for_fd_jacobian, 0);
    assert_eq!(sk.residual_evals_for_fd_jacobian, 0);
}

/// IDAReInit from the last output point.
fn restart(ida: &mut Ida, t: f64) {
    let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
    ida.reinit(t, &y, &yp).unwrap();
}

#[test]
fn replacing_the_linear_solver_keeps_solving() {
    // Dense DQ -> dense user Jacobian -> KLU -> dense DQ on the same solver;
    // every switch frees the previous solver and the answer stays right.
    let mut ida = linear_dae();
    ida.set_dense_solver(None).unwrap();
    ida.solve(0.5, Task::Normal).unwrap();
    let fd = ida.stats().unwrap().residual_evals_for_fd_jacobian;
    assert!(fd > 0, "difference-quotient Jacobian used residual calls");
    ida.set_dense_solver_with(|a: &JacArgs, j: &mut DenseMatrixMut| {
        j.set(0, 0, 1.0 + a.cj);
        j.set(1, 1, 2.0 + a.cj);
        j.set(2, 0, -1.0);
        j.set(2, 1, -1.0);
        j.set(2, 2, 1.0);
        Ok(())
    })
    .unwrap();
    // IDA sets a linear solver up only before its first step: a solver
    // switched mid-run needs a restart, which the wrapper enforces.
    assert!(matches!(ida.solve(1.0, Task::Normal), Err(Error::Invalid(_))));
    restart(&mut ida, 0.5);
    ida.solve(1.0, Task::Normal).unwrap();
    ida.set_klu_solver(SparsePattern::dense(3), |a, v| {
        // Full pattern, column-major.
        v.copy_from_slice(&[1.0 + a.cj, 0.0, -1.0, 0.0, 2.0 + a.cj, -1.0, 0.0, 0.0, 1.0]);
        Ok(())
    })
    .unwrap();
    restart(&mut ida, 1.0);
    ida.solve(2.0, Task::Normal).unwrap();
    ida.set_dense_solver(None).unwrap();
    restart(&mut ida, 2.0);
    ida.solve(3.0, Task::Normal).unwrap();
    let ex = exact(3.0);
    for (i, (&y, &e)) in ida.y().iter().zip(&ex).enumerate() {
        assert!(rel_err(y, e) < 1e-8, "y{i} = {y:e} vs {e:e}");
    }
}

#[test]
fn dky_interpolates_the_exponential() {
    let mut ida = decay(1.0, 1e-10);
    // Step until past t = 1, then interpolate inside the last step.
    let mut t = 0.0;
    while t <= 1.0 {
        let step = ida.solve(10.0, Task::OneStep).unwrap();
        assert_eq!(step.kind, StepKind::Reached);
        t = step.t;
    }
    let s = ida.stats().unwrap();
    assert_eq!(s.current_time, t);
    assert!(s.last_order >= 2, "order {}", s.last_order);
    let tm = t - 0.5 * s.last_step;
    let mut d = [0.0];
    ida.dky(tm, 0, &mut d).unwrap();
    assert!(rel_err(d[0], (-tm).exp()) < 1e-8, "y({tm}) = {} vs {}", d[0], (-tm).exp());
    ida.dky(tm, 1, &mut d).unwrap();
    assert!(rel_err(d[0], -(-tm).exp()) < 1e-6, "y'({tm}) = {} vs {}", d[0], -(-tm).exp());
    // k = 0 at the step end is the solution itself.
    ida.dky(t, 0, &mut d).unwrap();
    assert!(rel_err(d[0], ida.y()[0]) < 1e-14);
    // Outside the last step IDA refuses.
    match ida.dky(0.0, 0, &mut d) {
        Err(Error::Ida { function, flag_name, message, .. }) => {
            assert_eq!(function, "IDAGetDky");
            assert_eq!(flag_name, "IDA_BAD_T");
            assert!(message.contains("Illegal value for t"), "{message}");
        }
        other => panic!("expected IDA_BAD_T, got {other:?}"),
    }
    // The local error estimate of the last step passed the error test
    // (WRMS norm of ele * w below 1; here n = 1).
    let mut w = [0.0];
    ida.err_weights(&mut w).unwrap();
    let mut ele = [0.0];
    ida.estimated_local_errors(&mut ele).unwrap();
    assert!(ele[0] != 0.0 && ele[0].abs() * w[0] < 1.0, "ele {} w {}", ele[0], w[0]);
}

#[test]
fn error_weights_follow_the_tolerances() {
    // During the first step IDA weighs with y0: w = 1 / (rtol |y0| + atol).
    for (y0, rtol, atol) in [(1.0, 1e-6, 1e-8), (3.0, 1e-4, 1e-2)] {
        let mut ida = Ida::new(0.0, &[y0], &[-y0], |_t, y, yp, r| {
            r[0] = yp[0] + y[0];
            Ok(())
        })
        .unwrap();
        ida.set_tolerances(rtol, Atol::Scalar(atol)).unwrap();
        ida.set_dense_solver(None).unwrap();
        ida.solve(1.0, Task::OneStep).unwrap();
        let mut w = [0.0];
        ida.err_weights(&mut w).unwrap();
        let expected = 1.0 / (rtol * y0 + atol);
        assert!(rel_err(w[0], expected) < 1e-14, "w = {} expected {expected}", w[0]);
    }
}

#[test]
fn stop_time_is_hit_exactly_and_can_be_cleared() {
    let mut ida = decay(1.0, 1e-9);
    ida.set_stop_time(0.5).unwrap();
    let step = ida.solve(1.0, Task::Normal).unwrap();
    assert_eq!(step.kind, StepKind::StopTime);
    assert_eq!(step.t, 0.5);
    assert!(rel_err(ida.y()[0], (-0.5f64).exp()) < 1e-7);
    // IDA forgot it: the next call reaches tout.
    let step = ida.solve(1.0, Task::Normal).unwrap();
    assert_eq!((step.kind, step.t), (StepKind::Reached, 1.0));

    // A cleared stop time does not stop the integration.
    ida.set_stop_time(1.5).unwrap();
    ida.clear_stop_time().unwrap();
    let step = ida.solve(2.0, Task::Normal).unwrap();
    assert_eq!((step.kind, step.t), (StepKind::Reached, 2.0));
    assert!(rel_err(ida.y()[0], (-2.0f64).exp()) < 1e-7);
    // ...also after a restart, and when integrating backwards.
    ida.reinit(2.0, &[(-2.0f64).exp()], &[-(-2.0f64).exp()]).unwrap();
    let step = ida.solve(1.0, Task::Normal).unwrap();
    assert_eq!((step.kind, step.t), (StepKind::Reached, 1.0));
    assert!(rel_err(ida.y()[0], (-1.0f64).exp()) < 1e-6);
    // Setting a new one after clearing works again.
    ida.set_stop_time(0.75).unwrap();
    let step = ida.solve(0.0, Task::Normal).unwrap();
    assert_eq!((step.kind, step.t), (StepKind::StopTime, 0.75));
    assert!(rel_err(ida.y()[0], (-0.75f64).exp()) < 1e-6);
}

#[test]
fn calc_ic_finds_consistent_initial_values() {
    // y1' = -y1, 0 = y2 - 2 y1, with a wrong y2(0) and y1'(0).
    let residual = |_t: f64, y: &[f64], yp: &[f64], r: &mut [f64]| {
        r[0] = yp[0] + y[0];
        r[1] = y[1] - 2.0 * y[0];
        Ok(())
    };
    let mut ida = Ida::new(0.0, &[1.0, 0.0], &[0.0, 0.0], residual).unwrap();
    ida.set_tolerances(1e-10, Atol::Vector(vec![1e-12, 1e-12])).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida.set_id(&[true, false]).unwrap();
    ida.set_suppress_alg(true).unwrap();
    ida.calc_ic(IcMode::YaYdp, 0.1).unwrap();
    assert_eq!(ida.y()[0], 1.0, "differential y kept");
    assert!((ida.y()[1] - 2.0).abs() < 1e-9, "y2 = {}", ida.y()[1]);
    assert!((ida.yp()[0] + 1.0).abs() < 1e-9, "y1' = {}", ida.yp()[0]);
    ida.solve(1.0, Task::Normal).unwrap();
    let e1 = (-1.0f64).exp();
    assert!(rel_err(ida.y()[0], e1) < 1e-7);
    assert!(rel_err(ida.y()[1], 2.0 * e1) < 1e-7);

    // IDA_Y_INIT: y from y'. For y' = -y with y'(0) = -2: y(0) = 2.
    let mut ida = Ida::new(0.0, &[0.0], &[-2.0], |_t, y, yp, r| {
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-10, Atol::Scalar(1e-12)).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida.calc_ic(IcMode::Y, 0.1).unwrap();
    assert!((ida.y()[0] - 2.0).abs() < 1e-9, "y0 = {}", ida.y()[0]);
    assert_eq!(ida.yp()[0], -2.0);
}

#[test]
fn bad_arguments_are_rejected() {
    let res = |_t: f64, _y: &[f64], _yp: &[f64], _r: &mut [f64]| Ok(());
    assert!(matches!(Ida::new(0.0, &[1.0, 2.0], &[0.0], res), Err(Error::Invalid(_))));
    assert!(matches!(Ida::new(0.0, &[], &[], res), Err(Error::Invalid(_))));

    let mut ida = Ida::new(0.0, &[1.0, 2.0], &[0.0, 0.0], res).unwrap();
    assert_eq!(ida.n(), 2);
    assert!(matches!(ida.set_tolerances(1e-6, Atol::Vector(vec![1.0])), Err(Error::Invalid(_))));
    assert!(matches!(ida.set_id(&[true]), Err(Error::Invalid(_))));
    ida.set_tolerances(1e-6, Atol::Scalar(1e-8)).unwrap();
    // No linear solver yet.
    assert!(matches!(ida.solve(1.0, Task::Normal), Err(Error::Invalid(_))));
    // No roots set.
    assert!(matches!(ida.roots_found(&mut [0]), Err(Error::Invalid(_))));
    assert!(matches!(ida.set_root_directions(&[1]), Err(Error::Invalid(_))));
    assert!(matches!(ida.reinit(0.0, &[1.0], &[0.0, 0.0]), Err(Error::Invalid(_))));
    assert!(matches!(ida.dky(0.0, 0, &mut [0.0]), Err(Error::Invalid(_))));

    let jac = |_a: &JacArgs, _v: &mut [f64]| Ok(());
    let bad = [
        // wrong n
        SparsePattern { n: 3, col_ptr: vec![0, 1, 2, 3], row_idx: vec![0, 1, 2] },
        // col_ptr too short
        SparsePattern { n: 2, col_ptr: vec![0, 1], row_idx: vec![0] },
        // col_ptr[0] != 0
        SparsePattern { n: 2, col_ptr: vec![1, 1, 2], row_idx: vec![0, 1] },
        // decreasing
        SparsePattern { n: 2, col_ptr: vec![0, 2, 1], row_idx: vec![0, 1] },
        // last pointer != nnz
        SparsePattern { n: 2, col_ptr: vec![0, 1, 3], row_idx: vec![0, 1] },
        // row out of range
        SparsePattern { n: 2, col_ptr: vec![0, 1, 2], row_idx: vec![0, 2] },
        // rows not strictly increasing
        SparsePattern { n: 2, col_ptr: vec![0, 2, 3], row_idx: vec![1, 1, 1] },
        // empty
        SparsePattern { n: 2, col_ptr: vec![0, 0, 0], row_idx: vec![] },
    ];
    for p in bad {
        let r = ida.set_klu_solver(p.clone(), jac);
        assert!(matches!(r, Err(Error::Invalid(_))), "{p:?} accepted: {r:?}");
    }
    let good = SparsePattern { n: 2, col_ptr: vec![0, 1, 2], row_idx: vec![0, 1] };
    assert!(good.validate().is_ok());
    ida.set_klu_solver(good, jac).unwrap();
}

#[test]
fn root_functions_changed_mid_run_need_reinit() {
    let mut ida = decay(1.0, 1e-10);
    ida.solve(0.5, Task::Normal).unwrap();
    // exp(-t) = 0.3 at t = ln(1/0.3).
    ida.set_roots(1, |_t, y, _yp, g| {
        g[0] = y[0] - 0.3;
        Ok(())
    })
    .unwrap();
    match ida.solve(2.0, Task::Normal) {
        Err(Error::Invalid(m)) => assert!(m.contains("call reinit"), "{m}"),
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
    restart(&mut ida, 0.5);
    let step = ida.solve(2.0, Task::Normal).unwrap();
    assert_eq!(step.kind, StepKind::Root);
    let exact = (1.0f64 / 0.3).ln();
    assert!((step.t - exact).abs() < 1e-7, "root at {} vs {exact}", step.t);
    assert!((ida.y()[0] - 0.3).abs() < 1e-8);
    let mut found = [0];
    ida.roots_found(&mut found).unwrap();
    assert_eq!(found, [-1]);
}

#[test]
fn linked_sundials_is_the_one_the_headers_came_from() {
    // Debian ships static SUNDIALS 6 archives too; a vendored build that
    // picked those up would report 6.x here while binding 7.x headers.
    let v = sundials_wrapper::sundials_version();
    let major = if cfg!(feature = "vendored") { "7." } else { "6." };
    assert!(v.starts_with(major), "linked SUNDIALS {v}, expected {major}x");
}

/// The integrator owns its problem: the callbacks and the owner (between calls) share it without
/// `Rc<RefCell>`. y' = -k y with `k` read from the problem, which the owner changes halfway, and
/// the calls counted in it; dense and KLU.
#[test]
fn owned_problem_is_shared_by_callbacks_and_owner() {
    struct Decay {
        k: f64,
        residuals: usize,
        jacobians: usize,
    }
    for klu in [false, true] {
        let problem = Decay { k: 1.0, residuals: 0, jacobians: 0 };
        let mut ida = Ida::with_problem(0.0, &[1.0], &[-1.0], problem, |p: &mut Decay, _t, y, yp, r| {
            p.residuals += 1;
            r[0] = yp[0] + p.k * y[0];
            Ok(())
        })
        .unwrap();
        ida.set_tolerances(1e-10, Atol::Scalar(1e-12)).unwrap();
        if klu {
            let jac = |p: &mut Decay, a: &JacArgs, v: &mut [f64]| {
                p.jacobians += 1;
                v[0] = p.k + a.cj;
                Ok(())
            };
            ida.set_problem_klu_solver(SparsePattern::dense(1), sundials_wrapper::SparseFormat::Csc, jac)
                .unwrap();
        } else {
            ida.set_problem_dense_solver(|p: &mut Decay, a: &JacArgs, m: &mut DenseMatrixMut| {
                p.jacobians += 1;
                m.set(0, 0, p.k + a.cj);
                Ok(())
            })
            .unwrap();
        }
        ida.solve(1.0, Task::Normal).unwrap();
        let y1 = ida.y()[0];
        assert!(rel_err(y1, (-1.0f64).exp()) < 1e-7, "y(1) = {y1}");
        let st = ida.stats().unwrap();
        assert_eq!(ida.problem().residuals as i64, st.residual_evals);
        assert_eq!(ida.problem().jacobians as i64, st.jacobian_evals);
        // The owner changes the rate between calls; the callbacks see it.
        ida.problem_mut().k = 2.0;
        let (p, y, _) = ida.solution_mut();
        assert_eq!((p.k, y[0]), (2.0, y1));
        ida.reinit(1.0, &[y1], &[-2.0 * y1]).unwrap();
        ida.solve(2.0, Task::Normal).unwrap();
        let exact = (-1.0f64 - 2.0).exp();
        assert!(rel_err(ida.y()[0], exact) < 1e-6, "y(2) = {} vs {exact}", ida.y()[0]);
    }
}
