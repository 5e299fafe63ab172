//! The EHA scenarios of issue 4 against the paper's expected response and exact balances.

use kirchhoff::solver::{Event, Memory, Options, Summary};

fn run_file(path: &str, tweak: impl FnOnce(&mut Options)) -> (Memory, Summary) {
    let nl = kirchhoff::load(std::path::Path::new(path)).unwrap_or_else(|d| panic!("{}", d.render()));
    let mut opts = kirchhoff::options(&nl.simulation);
    tweak(&mut opts);
    kirchhoff::run_netlist(&nl, &opts).unwrap_or_else(|e| panic!("{e}"))
}

fn col(m: &Memory, name: &str) -> Vec<f64> {
    m.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// First time after `after` at which `x` reaches `level`, by linear interpolation of the samples.
fn crossing(t: &[f64], x: &[f64], level: f64, after: f64) -> f64 {
    for i in 1..t.len() {
        if t[i] > after && x[i - 1] < level && x[i] >= level {
            return t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]);
        }
    }
    panic!("never reaches {level}");
}

fn events_of<'a>(s: &'a Summary, comp: &str) -> Vec<&'a Event> {
    s.events.iter().filter(|e| e.component == comp).collect()
}

#[test]
fn nominal_step_matches_the_paper() {
    let (m, s) = run_file("models/eha.ron", |_| {});
    let x = col(&m, "x");
    let final_mm = x.last().copied().unwrap() * 1e3;
    let t10 = crossing(&m.t, &x, 0.001, 0.1);
    let t90 = crossing(&m.t, &x, 0.009, 0.1);
    let rise = t90 - t10;
    assert!((rise - 0.50).abs() <= 0.01, "10–90 % rise time {rise} s");
    assert!((final_mm - 9.998).abs() <= 0.005, "x(2 s) = {final_mm} mm");
    // No valve opens and the controller never saturates: the only event is the command step.
    assert_eq!(s.events.len(), 1, "{:?}", s.events);
    assert_eq!(s.events[0].component, "x_cmd");
    let (pac, p2) = (col(&m, "Pac"), col(&m, "P2"));
    let peak = pac.iter().zip(&p2).map(|(a, b)| a - b).fold(f64::MIN, f64::max);
    assert!(peak > 3e3 && peak < 1e4, "Pac − P2 peaks at {peak} Pa (below the 10 kPa crack)");
    let u = col(&m, "U");
    assert!(u.iter().all(|v| v.abs() < 270.0));
}

#[test]
fn duty_cycle_saturates_and_opens_valves() {
    let (m, s) = run_file("models/eha_duty.ron", |_| {});
    let u = col(&m, "U");
    let umin = u.iter().copied().fold(f64::MAX, f64::min);
    assert!((umin + 270.0).abs() < 1e-6, "U reaches {umin} V");
    let sat: Vec<_> = events_of(&s, "limit");
    assert_eq!(sat[0].event, "saturate low");
    assert!((sat[0].t - 1.0).abs() < 1e-12, "saturates at the reversal command, t = {}", sat[0].t);
    let cv2 = events_of(&s, "cv2");
    let after_load = cv2.iter().filter(|e| e.t > 1.8).count();
    assert!(after_load > 100, "valve 2 switched {after_load} times after the load step");
    // Opening and closing alternate for each valve, starting with an opening.
    for v in ["cv1", "cv2"] {
        for (k, e) in events_of(&s, v).iter().enumerate() {
            assert_eq!(e.event, if k % 2 == 0 { "open" } else { "close" }, "{v} event {k} at {}", e.t);
        }
    }
}

/// Every valve opening of a 2 µs-step reference that lasts over 40 µs is found at the model's
/// tolerances, at the right time. Shorter openings exceed the crack by ~150 Pa, less than the
/// ≈ 300 Pa global error of the 199 Hz ringing at rtol 1e-7, so whether the computed trajectory
/// has them at all is decided by round-off and the linear solver, not by event detection (which
/// `interior_scan_finds_crossings_within_one_step` proves on a closed form).
#[test]
fn duty_cycle_finds_every_well_conditioned_valve_opening() {
    let stop = 2.0;
    let openings = |s: &Summary| -> Vec<(f64, f64)> {
        let ev: Vec<&Event> = s.events.iter().filter(|e| e.component == "cv2" && e.t > 1.8).collect();
        ev.chunks(2).filter(|p| p.len() == 2).map(|p| (p[0].t, p[1].t)).collect()
    };
    let (_, reference) = run_file("models/eha_duty.ron", |o| {
        o.stop = stop;
        o.max_step = Some(2e-6);
    });
    let (_, run) = run_file("models/eha_duty.ron", |o| o.stop = stop);
    let (r, s) = (openings(&reference), openings(&run));
    assert!(r.len() >= 15, "reference has {} openings after the load step", r.len());
    let short = r.iter().filter(|(a, b)| b - a < 40e-6).count();
    assert!(short <= 2, "{short} openings shorter than 40 µs");
    for &(a, b) in r.iter().filter(|(a, b)| b - a >= 40e-6) {
        let found = s.iter().any(|&(c, d)| (c - a).abs() < 30e-6 && (d - b).abs() < 30e-6);
        assert!(found, "opening {a:.6}–{b:.6} s ({:.0} µs) not found", (b - a) * 1e6);
    }
    assert!(s.len() + short >= r.len() && s.len() <= r.len() + short);
}

/// A harmonic oscillator x = −A·cos(ωt) whose cylinder stop (negligible stiffness) sits at
/// 0.99999·A: x exceeds it for 2·acos(0.99999)/ω ≈ 0.9 ms per period, less than IDA's step at rtol 1e-8.
/// The exact contact and release times are (2k + 1)π/ω ∓ acos(0.99999)/ω. With the interior scan
/// every one is found; without it, most are not.
#[test]
fn interior_scan_finds_crossings_within_one_step() {
    let (amp, w, frac) = (0.1f64, 10.0f64, 0.99999f64);
    let text = format!(
        r#"(version: 1,
        components: {{
            "wall": Fixed, "spring": Spring(k: 100, s0: {s0}), "mass": Mass(m: 1, x0: {s0}),
            "tank": PressureSource(p: 1e5),
            "cyl": Cylinder(area: 1e-4, v1: 1e-4, v2: 1e-4, bulk_modulus: 1e9, x_min: -0.2, x_max: {xm},
                            stop_stiffness: 1e-9, stop_damping: 0, x0: {s0}, p1_0: 1e5, p2_0: 1e5),
        }},
        connections: [["wall.flange", "spring.a"], ["spring.b", "mass.flange", "cyl.rod"],
                      ["cyl.a", "cyl.b", "tank.port"]],
        outputs: {{ "x": "mass.x" }},
        simulation: (stop: 3, rtol: 1e-8, atol: 1e-11),
    )"#,
        s0 = -amp,
        xm = frac * amp
    );
    let nl = kirchhoff::parse("osc.ron", &text).unwrap_or_else(|d| panic!("{}", d.render()));
    let mut opts = kirchhoff::options(&nl.simulation);
    let (_, scanned) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    opts.interior_scan = false;
    let (_, blind) = kirchhoff::run_netlist(&nl, &opts).unwrap();
    let half = frac.acos() / w;
    let mut exact = Vec::new();
    for k in 0.. {
        let c = (2 * k + 1) as f64 * std::f64::consts::PI / w;
        if c + half > 3.0 {
            break;
        }
        exact.push(c - half);
        exact.push(c + half);
    }
    let times =
        |s: &Summary| s.events.iter().filter(|e| e.component == "cyl").map(|e| e.t).collect::<Vec<_>>();
    let found = times(&scanned);
    assert_eq!(found.len(), exact.len(), "scan found {found:?}, exact {exact:?}");
    for (f, e) in found.iter().zip(&exact) {
        // A tangential crossing: dx/dt there is only A·ω·sin(acos 0.99999) = 0.0045 m/s, so a
        // position error of 2e-7 m (2e-6 of A after 2.5 periods at rtol 1e-8) moves it by 5e-5 s;
        // a missed or spurious crossing would be off by ≥ 0.9 ms or change the count.
        assert!((f - e).abs() < 5e-5, "crossing at {f} s, exact {e} s");
    }
    let missed = exact.len() - times(&blind).len();
    assert!(
        missed >= exact.len() / 2,
        "without the scan {} of {} are found",
        times(&blind).len(),
        exact.len()
    );
    // Each contact found inside a step restarts there; its release is then an ordinary sign change.
    assert!(scanned.interior_events >= 1, "{} found inside a step", scanned.interior_events);
}

#[test]
fn end_stop_holds_without_chatter() {
    let (m, s) = run_file("models/eha_endstop.ron", |_| {});
    let stop = events_of(&s, "cylinder");
    assert_eq!(stop.len(), 1, "one contact and no release: {stop:?}");
    assert_eq!(stop[0].event, "upper stop contact");
    let (x, v, p1, p2) = (col(&m, "x"), col(&m, "v"), col(&m, "P1"), col(&m, "P2"));
    let n = m.t.len() - 1;
    // At rest on the stop the rod force balances the stop force: A·ΔP = k_s·d + c_s·v.
    let (area, ks, cs) = (19e-4, 1e8, 1e4);
    let rod = area * (p1[n] - p2[n]);
    let stop_force = ks * (x[n] - 0.04) + cs * v[n];
    assert!((rod - stop_force).abs() < 1e-3 * rod, "rod {rod} N vs stop {stop_force} N");
    assert!(p1[n] > 1.5e7, "chamber 1 builds to {} Pa", p1[n]);
    assert!(x.iter().all(|&x| x < 0.0405));
}

/// Chattering is reported with the component's name and the run stops, keeping the results up to
/// there. Valve 2 opens and closes once per 5 ms ringing cycle after the load step; a detector set
/// to "more than 3 switches within 20 ms" must call that chattering, at cv2, after 1.8 s.
#[test]
fn chattering_is_reported_with_the_component() {
    let nl = kirchhoff::load(std::path::Path::new("models/eha_duty.ron")).unwrap();
    let mut opts = kirchhoff::options(&nl.simulation);
    opts.chatter_count = 3;
    opts.chatter_window = 0.02;
    let err = kirchhoff::run_netlist(&nl, &opts).expect_err("chattering must stop the run");
    let kirchhoff::RunError::Solve(f) = err else { panic!("expected a solver failure") };
    match &f.error {
        kirchhoff::solver::SolveError::Chattering { t, component, count, .. } => {
            assert_eq!(component, "cv2");
            assert!(*t > 1.8 && *t < 1.9, "t = {t}");
            assert_eq!(*count, 4);
        }
        other => panic!("expected chattering, got {other}"),
    }
    assert!(f.summary.t_end > 1.8 && f.summary.rows > 1800, "results up to the failure are kept");
}
