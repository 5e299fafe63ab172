//! Root finding with restarts: a ball dropped from height H bounces with
//! restitution e; after each impact the solver is restarted (IDAReInit) with
//! v -> -e v. Closed form: first impact at t1 = sqrt(2H/g), the k-th flight
//! lasts 2 e^k t1, so impact n happens at
//!     t_n = t1 (1 + 2 (e + e^2 + ... + e^(n-1))) = t1 (1 + 2 e (1 - e^(n-1)) / (1 - e)).

use sundials_wrapper::{Atol, Ida, StepKind, Task};

const G: f64 = 9.81;
const H: f64 = 10.0;
const E: f64 = 0.8;

fn impact_time(n: u32) -> f64 {
    let t1 = (2.0 * H / G).sqrt();
    t1 * (1.0 + 2.0 * E * (1.0 - E.powi(n as i32 - 1)) / (1.0 - E))
}

#[test]
fn bounce_times_follow_geometric_series() {
    // y = (height, velocity): h' = v, v' = -g, as a DAE residual.
    let mut ida = Ida::new(0.0, &[H, 0.0], &[0.0, -G], |_t, y, yp, r| {
        r[0] = yp[0] - y[1];
        r[1] = yp[1] + G;
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(1e-12, Atol::Scalar(1e-12)).unwrap();
    ida.set_dense_solver(None).unwrap();
    ida.set_roots(1, |_t, y, _yp, g| {
        g[0] = y[0];
        Ok(())
    })
    .unwrap();
    ida.set_root_directions(&[-1]).unwrap(); // only falling through h = 0
    ida.set_no_inactive_root_warning().unwrap(); // h = 0 exactly after a restart

    let n_bounces = 8;
    let mut times = Vec::new();
    let mut t = 0.0;
    while times.len() < n_bounces {
        let step = ida.solve(t + 100.0, Task::Normal).unwrap();
        assert_eq!(step.kind, StepKind::Root, "expected an impact");
        let mut found = [0];
        ida.roots_found(&mut found).unwrap();
        assert_eq!(found, [-1]);
        t = step.t;
        times.push(t);
        let v = ida.y()[1];
        assert!(v < 0.0, "falling at impact");
        let v_new = -E * v;
        ida.reinit(t, &[0.0, v_new], &[v_new, -G]).unwrap();
    }

    for (i, &t) in times.iter().enumerate() {
        let exact = impact_time(i as u32 + 1);
        assert!(
            (t - exact).abs() < 1e-8,
            "impact {}: t = {t:.15}, closed form {exact:.15}, diff {:e}",
            i + 1,
            t - exact
        );
    }
    // Sanity of the closed form itself: the series converges to
    // t1 (1 + 2e/(1-e)) = 9 t1 for e = 0.8, and the times increase.
    assert!(times.windows(2).all(|w| w[1] > w[0]));
    assert!(*times.last().unwrap() < 9.0 * (2.0 * H / G).sqrt());
}
