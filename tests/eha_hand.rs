//! The netlist EHA against the hand-written one (`benches/eha_hand.rs`): two independent
//! formulations of the same physics must give the same trajectory.

#[path = "../benches/eha_hand.rs"]
mod eha_hand;

#[test]
fn netlist_and_hand_written_eha_agree() {
    let rtol = 1e-10;
    let hand = eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, rtol, 1e-10);
    let nl = kirchhoff::load(std::path::Path::new("models/eha.ron")).unwrap();
    let mut opts = kirchhoff::options(&nl.simulation);
    opts.rtol = rtol;
    opts.atol = 1e-10;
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
