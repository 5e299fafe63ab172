//! Callback failures: recoverable errors IDA survives, fatal errors and
//! panics that come back as typed errors without aborting the process.

use std::cell::Cell;
use std::rc::Rc;

use sundials_wrapper::{Atol, CallbackError, Error, Ida, StepKind, Task};

/// y' = -y, y(0) = 1: y = exp(-t).
fn decay(rtol: f64) -> Ida {
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], |_t, y, yp, r| {
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(rtol, Atol::Scalar(rtol * 1e-2)).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida
}

fn rel_err(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn recoverable_residual_error_makes_ida_cut_the_step() {
    // The residual refuses (Recoverable) the first three times it is asked to
    // evaluate beyond t = 1; IDA must shrink the step, retry, and still give
    // exp(-t).
    let refusals = Rc::new(Cell::new(0u32));
    let r2 = refusals.clone();
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], move |t, y, yp, r| {
        if t > 1.0 && r2.get() < 3 {
            r2.set(r2.get() + 1);
            return Err(CallbackError::Recoverable);
        }
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-8, Atol::Scalar(1e-10)).unwrap();
    ida.set_dense_solver(None).unwrap();
    for tout in [0.5, 1.0, 2.0, 3.0] {
        let step = ida.solve(tout, Task::Normal).unwrap();
        assert_eq!(step.kind, StepKind::Reached);
        assert_eq!(step.t, tout);
        let e = rel_err(ida.y()[0], (-tout).exp());
        assert!(e < 1e-6, "t = {tout}: relative error {e:e}");
    }
    assert_eq!(refusals.get(), 3, "the refusals were exercised");
    // Each refusal is one rejected step attempt ("NLS step fails").
    let s = ida.stats().unwrap();
    assert_eq!(s.step_solve_fails, 3, "{s:?}");
}

#[test]
fn fatal_residual_error_comes_back_as_callback_error() {
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], |t, y, yp, r| {
        if t > 0.5 {
            return Err(CallbackError::Fatal(format!("model undefined beyond 0.5 (asked {t:.3})")));
        }
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-6, Atol::Scalar(1e-8)).unwrap();
    ida.set_dense_solver(None).unwrap();
    match ida.solve(1.0, Task::Normal) {
        Err(Error::Callback { callback, message, t }) => {
            assert_eq!(callback, "residual");
            assert!(t > 0.5 && t <= 1.0 + 1e-9, "t = {t}");
            assert_eq!(message, format!("model undefined beyond 0.5 (asked {t:.3})"));
        }
        other => panic!("expected Error::Callback, got {other:?}"),
    }
    // IDA stopped at its last good step, before 0.5.
    let s = ida.stats().unwrap();
    assert!(s.current_time <= 0.5, "{s:?}");
}

#[test]
fn panic_in_residual_is_caught_and_process_keeps_working() {
    let calls = Rc::new(Cell::new(0u32));
    let c2 = calls.clone();
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], move |t, y, yp, r| {
        c2.set(c2.get() + 1);
        if t > 0.5 && c2.get() < 1000 {
            panic!("kaboom at t = {t}");
        }
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-6, Atol::Scalar(1e-8)).unwrap();
    ida.set_dense_solver(None).unwrap();
    match ida.solve(1.0, Task::Normal) {
        Err(Error::Panic { callback, message }) => {
            assert_eq!(callback, "residual");
            assert!(message.starts_with("kaboom at t = "), "{message}");
        }
        other => panic!("expected Error::Panic, got {other:?}"),
    }

    // A second solver in the same process still solves.
    let mut other = decay(1e-8);
    other.solve(2.0, Task::Normal).unwrap();
    assert!(rel_err(other.y()[0], (-2.0f64).exp()) < 1e-6);

    // And the first one can be restarted and used again once its closure
    // stops panicking.
    calls.set(1000);
    ida.reinit(0.0, &[1.0], &[-1.0]).unwrap();
    let step = ida.solve(1.0, Task::Normal).unwrap();
    assert_eq!(step.t, 1.0);
    assert!(rel_err(ida.y()[0], (-1.0f64).exp()) < 1e-5);
}

#[test]
fn panic_in_jacobian_is_caught() {
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], |_t, y, yp, r| {
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-6, Atol::Scalar(1e-8)).unwrap();
    ida.set_dense_solver(Some(Box::new(|_a, j| {
        // Out-of-range index: DenseMatrixMut panics, the wrapper catches it.
        j.set(5, 0, 1.0);
        Ok(())
    })))
    .unwrap();
    match ida.solve(1.0, Task::Normal) {
        Err(Error::Panic { callback, message }) => {
            assert_eq!(callback, "jacobian");
            assert!(message.contains("out of range"), "{message}");
        }
        other => panic!("expected Error::Panic, got {other:?}"),
    }
}

#[test]
fn root_function_failures_stop_with_callback_error() {
    for (recoverable, expected) in [
        (false, "root trouble"),
        (true, "returned CallbackError::Recoverable, which IDA cannot recover from here"),
    ] {
        let mut ida = decay(1e-6);
        ida.set_roots(1, move |t, y, _yp, g| {
            if t > 0.25 {
                return Err(if recoverable {
                    CallbackError::Recoverable
                } else {
                    CallbackError::Fatal("root trouble".into())
                });
            }
            g[0] = y[0] - 0.1;
            Ok(())
        })
        .unwrap();
        match ida.solve(1.0, Task::Normal) {
            Err(Error::Callback { callback, message, t }) => {
                assert_eq!(callback, "roots");
                assert_eq!(message, expected);
                assert!(t > 0.25, "t = {t}");
            }
            other => panic!("expected Error::Callback, got {other:?}"),
        }
    }
}

#[test]
fn ida_failure_flag_carries_name_and_captured_message() {
    let mut ida = decay(1e-8);
    ida.set_max_num_steps(5).unwrap();
    match ida.solve(100.0, Task::Normal) {
        Err(Error::Ida { function, flag, flag_name, message }) => {
            assert_eq!(function, "IDASolve");
            assert_eq!(flag, -1);
            assert_eq!(flag_name, "IDA_TOO_MUCH_WORK");
            assert!(message.contains("mxstep steps taken before reaching tout"), "{message}");
            assert!(message.contains("IDA current time t = "), "{message}");
        }
        other => panic!("expected Error::Ida, got {other:?}"),
    }
    // Setters report IDA's input checks the same way.
    match ida.set_max_order(0) {
        Err(Error::Ida { function, flag, flag_name, message }) => {
            assert_eq!(function, "IDASetMaxOrd");
            assert_eq!(flag, -22);
            assert_eq!(flag_name, "IDA_ILL_INPUT");
            assert!(message.contains("maxord"), "{message}");
        }
        other => panic!("expected Error::Ida, got {other:?}"),
    }
}
