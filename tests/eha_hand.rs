//! The netlist EHA against the hand-written one (`benches/eha_hand.rs`): two independent
//! formulations of the same physics must give the same trajectory.

#[path = "../benches/eha_hand.rs"]
mod eha_hand;
#[path = "../benches/fleet.rs"]
mod fleet;

#[test]
fn netlist_and_hand_written_eha_agree() {
    let rtol = 1e-10;
    let hand = eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, rtol, 1e-10);
    let nl = kirchhoff::load(std::path::Path::new("models/eha.ron")).unwrap();
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    opts.settings.rtol = rtol;
    opts.settings.atol = 1e-10;
    let (m, _) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    let (x, p1) = (m.column("x").unwrap(), m.column("P1").unwrap());
    assert_eq!(m.t.len(), hand.t.len());
    let mut dx: f64 = 0.0;
    let mut dp: f64 = 0.0;
    for k in 0..m.t.len() {
        assert!((m.t[k] - hand.t[k]).abs() < 1e-12);
        dx = dx.max((x[k] - hand.x[k]).abs());
        dp = dp.max((p1[k] - hand.p1[k]).abs());
    }
    eprintln!("max |Δx| = {dx:e} m, max |ΔP1| = {dp:e} Pa");
    assert!(dx < 1e-9, "max |Δx| = {dx} m");
    assert!(dp < 1.0, "max |ΔP1| = {dp} Pa");
    assert!(hand.x.last().unwrap() * 1e3 > 9.99, "the hand-written model reaches the set point");
}

/// The duty cycle of `models/eha_duty.ron` in the hand-written model: +30 mm at 0.1 s, −10 mm at
/// 1.0 s, a 10 kN load opposing +x from 1.8 s.
fn hand_duty() -> eha_hand::Eha {
    eha_hand::Eha { cmd: &[(0.1, 0.03), (1.0, -0.01)], fex: &[(1.8, 1e4)], ..eha_hand::Eha::nominal() }
}

/// The netlist's event name for the hand-written model's surface (`-1` a time event): surfaces 0
/// and 1 are the saturation's limits, 2 and 3 the valves, 4 and 5 the stops.
fn hand_component(surface: i32) -> &'static str {
    match surface {
        -1 => "time",
        0 | 1 => "limit",
        2 => "cv1",
        3 => "cv2",
        _ => "cylinder",
    }
}

/// The duty cycle's events — how many, which component, when — come from the hand-written model,
/// not from a run of the netlist: at rtol 1e-9 both have the same events in the same order, at the
/// same times to within the solutions' own error (each run's event times move by up to 7 µs between
/// rtol 1e-7 and 1e-9, the valves' crossings being shallow), and the same x.
#[test]
fn netlist_and_hand_written_duty_cycle_have_the_same_events() {
    let (rtol, atol, stop) = (1e-9, 1e-10, 2.5);
    let hand = eha_hand::simulate(hand_duty(), stop, 1e-3, rtol, atol);
    let nl = kirchhoff::load(std::path::Path::new("models/eha_duty.ron")).unwrap();
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    opts.settings.rtol = rtol;
    opts.settings.atol = atol;
    let (m, s) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    let netlist: Vec<(f64, &str)> = s
        .events
        .iter()
        .map(|e| (e.t, if e.direction == 0 { "time" } else { e.component.as_str() }))
        .collect();
    // The hand-written model sets a saturation that a command step carries past a limit at the
    // restart, without logging it. The reversal at 1.0 s (30 mm → −10 mm, x ≈ 30 mm) asks
    // Kp·40 mm = 296 V, beyond the 270 V limit, so the netlist's log has `limit` (saturate low) at
    // that step; the first step asks 222 V and carries nothing.
    let mut hand_events: Vec<(f64, &str)> = Vec::new();
    for &(t, k) in &hand.events {
        hand_events.push((t, hand_component(k)));
        if k == -1 && t == 1.0 {
            hand_events.push((t, "limit"));
        }
    }
    let names = |v: &[(f64, &str)]| v.iter().map(|e| e.1.to_string()).collect::<Vec<_>>();
    assert_eq!(names(&netlist), names(&hand_events), "the same events in the same order");
    // The three time events are the file's breakpoints: 0.1 s, 1.0 s, 1.8 s.
    let times: Vec<f64> = netlist.iter().filter(|e| e.1 == "time").map(|e| e.0).collect();
    assert_eq!(times, [0.1, 1.0, 1.8]);
    let worst = netlist.iter().zip(&hand_events).map(|(a, b)| (a.0 - b.0).abs()).fold(0.0, f64::max);
    eprintln!("{} events, event times differ by up to {worst:.2e} s", netlist.len());
    assert!(worst < 1e-6, "event times differ by up to {worst:e} s");
    let x = m.column("x").unwrap();
    assert_eq!(m.t.len(), hand.t.len());
    let dx = x.iter().zip(&hand.x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dx < 1e-8, "max |Δx| = {dx:e} m");
}

/// The fleet benchmark's netlist (`benches/fleet.rs`) against the hand-written fleet
/// (`benches/eha_hand/fleet.rs`, one IDA, KLU, closed-form ẏ at the command steps instead of
/// IDACalcIC): copy 0's x at every output of 0–0.4 s, spread and identical command steps. The
/// expected trajectory is the hand-written model's; the bound is the solver tolerance's
/// (the single EHA agrees to 1e-9 m at these tolerances, `netlist_and_hand_written_eha_agree`).
#[test]
fn fleet_netlist_and_hand_written_fleet_agree() {
    let (n, stop, rtol, atol) = (3, 0.4, 1e-10, 1e-10);
    for spread in [true, false] {
        let hand =
            eha_hand::fleet::simulate_fleet(eha_hand::Eha::nominal(), n, spread, stop, 1e-3, rtol, atol);
        assert_eq!(hand.restarts, if spread { n } else { 1 }, "one restart per distinct command time");
        let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet_steps(n, stop, "klu", spread)).unwrap();
        let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
        opts.settings.rtol = rtol;
        opts.settings.atol = atol;
        let (m, _) = kirchhoff::run_netlist(&nl, &opts).unwrap();
        let x = m.column("x").unwrap();
        assert_eq!(m.t.len(), hand.run.t.len());
        let mut dx: f64 = 0.0;
        for (k, &xk) in x.iter().enumerate() {
            assert!((m.t[k] - hand.run.t[k]).abs() < 1e-12);
            dx = dx.max((xk - hand.run.x[k]).abs());
        }
        eprintln!("fleet of {n}, spread {spread}: max |Δx| = {dx:e} m");
        assert!(dx < 1e-9, "max |Δx| = {dx} m");
        // Not a trivial agreement: by 0.4 s the 10 mm step is under way (6.6 mm in the
        // hand-written model; the single EHA reaches 9.99 mm by 2 s).
        assert!(*hand.run.x.last().unwrap() > 5e-3);
    }
}

/// The fleet of `benches/fleet.rs` at its own tolerances (rtol 1e-6, atol 1e-8, KLU), command
/// steps spread over 0.1–0.11 s, against the hand-written fleet, which re-initialises IDA at each
/// command step with the consistent ẏ it computes in closed form (no IDACalcIC): Kirchhoff makes
/// each command step consistent in its own machine alone, so it takes no more steps and
/// evaluates no more Jacobians than the hand-written program (issue 17's "steps and Jacobian
/// evaluations per restart no more than the C's"; IDACalcIC on the whole model cost two
/// Jacobians more per restart), with the same trajectory to the tolerance.
#[test]
fn fleet_restarts_cost_no_more_than_the_hand_written_fleets() {
    let (n, stop, rtol, atol) = (5, 0.3, 1e-6, 1e-8);
    let hand = eha_hand::fleet::simulate_fleet(eha_hand::Eha::nominal(), n, true, stop, 1e-3, rtol, atol);
    assert_eq!(hand.restarts, n);
    let nl = kirchhoff::parse("fleet.ron", &fleet::eha_fleet_steps(n, stop, "klu", true)).unwrap();
    let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    let (m, s) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    assert_eq!(s.restarts_local, n, "each command step made consistent in its own machine");
    eprintln!(
        "fleet of {n}: Kirchhoff {} steps, {} Jacobians; hand-written {} steps, {} Jacobians",
        s.stats.steps, s.stats.jacobian_evals, hand.run.steps, hand.run.jacobian_evals
    );
    assert!(s.stats.steps <= hand.run.steps, "steps");
    assert!(s.stats.jacobian_evals <= hand.run.jacobian_evals, "Jacobian evaluations");
    let x = m.column("x").unwrap();
    let dx = x.iter().zip(&hand.run.x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // The single EHA at rtol 1e-6 is within 2.4e-8 m of its rtol-1e-10 reference (tests/eha.rs).
    assert!(dx < 1e-7, "copy 0's max |Δx| = {dx:e} m");
}
