//! Forward sensitivities through IDAS on a problem with a closed form.

use sundials_wrapper::{Atol, Ida, Task};

/// ẏ = −a·y, y(0) = y0: y = y0·e^{−at}, and its sensitivity to `a` is s = ∂y/∂a = −t·y0·e^{−at}
/// (differentiate the closed form), with ṡ(0) = −y0 from the sensitivity equation
/// ṡ + a·s + y = 0 at s(0) = 0.
#[test]
fn decay_rate_sensitivity_matches_the_closed_form() {
    let (a, y0) = (2.0, 3.0);
    let mut ida = Ida::new(0.0, &[y0], &[-a * y0], move |_t, y, yp, r| {
        r[0] = yp[0] + a * y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-10, Atol::Scalar(1e-12)).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida.sens_init(&[0.0], &[-y0], move |_: &mut (), args, out| {
        // F_y s + F_ẏ ṡ + F_a = a·s + ṡ + y.
        out.get_mut(0)[0] = a * args.s(0)[0] + args.sp(0)[0] + args.y[0];
        Ok(())
    })
    .unwrap();
    ida.sens_tolerances(1e-10, &[1e-12]).unwrap();
    ida.set_sens_err_con(true).unwrap();
    let mut worst = 0.0f64;
    for &t in &[0.1, 0.5, 1.0, 2.0] {
        let step = ida.solve(t, Task::Normal).unwrap();
        let mut s = [0.0];
        ida.sens_dky(step.t, 0, &mut s).unwrap();
        let exact = -step.t * y0 * (-a * step.t).exp();
        worst = worst.max((s[0] - exact).abs() / exact.abs());
    }
    assert!(worst < 1e-7, "largest relative error of ∂y/∂a: {worst:e}");
}

/// After `reinit` the sensitivities are off: `solve` refuses until `sens_reinit` sets them.
#[test]
fn solve_refuses_stale_sensitivities_after_reinit() {
    let mut ida = Ida::new(0.0, &[1.0], &[-1.0], |_t, y, yp, r| {
        r[0] = yp[0] + y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-8, Atol::Scalar(1e-10)).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida.sens_init(&[1.0], &[-1.0], |_: &mut (), args, out| {
        out.get_mut(0)[0] = args.s(0)[0] + args.sp(0)[0];
        Ok(())
    })
    .unwrap();
    ida.solve(0.5, Task::Normal).unwrap();
    ida.reinit(0.5, &[0.6], &[-0.6]).unwrap();
    assert!(ida.solve(1.0, Task::Normal).is_err());
    ida.sens_reinit(&[0.6], &[-0.6]).unwrap();
    let step = ida.solve(1.0, Task::Normal).unwrap();
    // s solves the same equation as y here (∂y/∂y0 of ẏ = −y): s(t) = 0.6·e^{−(t − 0.5)}.
    let mut s = [0.0];
    ida.sens_dky(step.t, 0, &mut s).unwrap();
    let exact = 0.6 * (-(step.t - 0.5)).exp();
    assert!((s[0] - exact).abs() < 1e-6, "s = {}, exact {exact}", s[0]);
}

/// The same problem with the exact linear corrector: the correction of the sensitivity equations'
/// residual r at the predicted values is −r/(a + cj) (F_y + cj·F_ẏ = a + cj); the states' steps
/// are then those of a run without sensitivities, to the bit.
#[test]
fn the_linear_corrector_matches_the_closed_form_and_keeps_the_states_steps() {
    let (a, y0) = (2.0, 3.0);
    let make = || {
        let mut ida = Ida::new(0.0, &[y0], &[-a * y0], move |_t, y, yp, r| {
            r[0] = yp[0] + a * y[0];
            Ok(())
        })
        .unwrap();
        ida.set_tolerances(1e-8, Atol::Scalar(1e-10)).unwrap();
        ida.set_dense_solver(None).unwrap();
        ida
    };
    let mut plain = make();
    let mut ida = make();
    ida.sens_init(&[0.0], &[-y0], move |_: &mut (), args, out| {
        out.get_mut(0)[0] = a * args.s(0)[0] + args.sp(0)[0] + args.y[0];
        Ok(())
    })
    .unwrap();
    ida.sens_tolerances(1e-8, &[1e-10]).unwrap();
    ida.set_sens_err_con(false).unwrap();
    ida.set_sens_linear_corrector(move |_: &mut (), c, out| {
        out.get_mut(0)[0] = -c.residual(0)[0] / (a + c.cj);
        Ok(())
    })
    .unwrap();
    let mut worst = 0.0f64;
    for &t in &[0.1, 0.5, 1.0, 2.0] {
        let step = ida.solve(t, Task::Normal).unwrap();
        let plain_step = plain.solve(t, Task::Normal).unwrap();
        assert_eq!(
            (step.t, ida.y()[0]),
            (plain_step.t, plain.y()[0]),
            "the states left the plain run's steps"
        );
        let mut s = [0.0];
        ida.sens_dky(step.t, 0, &mut s).unwrap();
        let exact = -step.t * y0 * (-a * step.t).exp();
        worst = worst.max((s[0] - exact).abs() / exact.abs());
    }
    assert_eq!(ida.stats().unwrap().steps, plain.stats().unwrap().steps);
    let st = ida.sens_stats().unwrap();
    assert_eq!(st.nonlinear_conv_fails, 0);
    assert!(worst < 1e-5, "largest relative error of ∂y/∂a: {worst:e}");
}
