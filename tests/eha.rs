//! The EHA scenarios of issue 4 against the paper's expected response and exact balances.

use kirchhoff::solver::{Event, Memory, Options, Summary};

mod common;
#[path = "../benches/eha_hand.rs"]
mod eha_hand;

fn run_file(path: &str, tweak: impl FnOnce(&mut Options)) -> (Memory, Summary) {
    let nl = kirchhoff::load(std::path::Path::new(path)).unwrap_or_else(|d| panic!("{}", d.render()));
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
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

/// The nominal step, run on to 6 s so that it settles. Its numbers come from outside the program:
/// the ≈ 0.5 s rise time is the paper's; x(2 s) is the hand-written model's (`benches/eha_hand.rs`,
/// the paper's equations 1–8 written directly against IDA, at rtol 1e-10); and the final position
/// is the command exactly, because at rest every flow is zero, so P1 = P2 = Pac (no leakage), the
/// pump torque D·(P1 − P2) is zero, so ω = 0 and i = 0, so U = R·i + Ke·ω = 0 = Kp·(x_cmd − x).
#[test]
fn nominal_step_matches_the_paper() {
    let (m, s) = run_file("models/eha.ron", |o| o.settings.stop = 6.0);
    let x = col(&m, "x");
    let t10 = crossing(&m.t, &x, 0.001, 0.1);
    let t90 = crossing(&m.t, &x, 0.009, 0.1);
    let rise = t90 - t10;
    assert!((rise - 0.50).abs() <= 0.01, "10–90 % rise time {rise} s");
    let k2 = m.t.iter().position(|&t| (t - 2.0).abs() < 1e-9).expect("a row at 2 s");
    let hand = eha_hand::simulate(eha_hand::Eha::nominal(), 2.0, 1e-3, 1e-10, 1e-10);
    let x2_hand = *hand.x.last().unwrap();
    // The run's own error in x at rtol 1e-6 is ≈ 2.4e-8 m; x is still 2.2 µm short of the command at
    // 2 s, so a tolerance of 1e-7 m tells a slower or faster approach from the right one.
    assert!((x[k2] - x2_hand).abs() < 1e-7, "x(2 s) = {} m, hand-written model {x2_hand} m", x[k2]);
    // The slowest closed-loop pole is ≈ 1/0.23 s (the 0.5 s rise of a first-order lag), so by 6 s the
    // transient is below 1e-13 m: what is left is the run's error. An offset from a torque or a flow
    // that does not vanish at rest (1 mA of current is R·i/Kp = 0.2 µm) would break 1e-9 m.
    let x_end = *x.last().unwrap();
    assert!((x_end - 0.010).abs() < 1e-9, "x(6 s) = {x_end} m, the command is 0.010 m");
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
    // Valve 2 opens once per cycle of the oil column's ringing, whose frequency follows from the
    // linearized equations 6–8 of models/eha.ron: the two chambers are springs in parallel on the
    // piston, k_oil = β·A²·(1/(V1 + A·x) + 1/(V2 − A·x)), against the load mass M (the motor, seen
    // through the pump as J·(A/D)² ≈ 1.2e5 kg, is a wall: it moves the frequency by 1e-4), so
    // f = √(k_oil/M)/2π: 199.3 Hz at |x| = 10 mm with β = 6.5e8 Pa, A = 19 cm², V1 = V2 = 152 cm³,
    // M = 20 kg. Each period between successive openings after 2 s must be 1/f at that period's
    // mean x, to 1e-3: computing with the chamber volumes at x = 0 instead would be off by 0.9 %.
    let (beta, area, vol, mass) = (6.5e8, 19e-4, 152e-6, 20.0);
    let f_oil = |x: f64| {
        (beta * area * area * (1.0 / (vol + area * x) + 1.0 / (vol - area * x)) / mass).sqrt()
            / (2.0 * std::f64::consts::PI)
    };
    assert!((f_oil(0.01) - 199.3).abs() < 0.05, "the paper's parameters give {} Hz", f_oil(0.01));
    let x = col(&m, "x");
    let opens: Vec<f64> = cv2.iter().filter(|e| e.event == "open" && e.t > 2.0).map(|e| e.t).collect();
    assert!(opens.len() > 80, "{} openings after 2 s", opens.len());
    for w in opens.windows(2) {
        let rows: Vec<f64> =
            m.t.iter().zip(&x).filter(|(t, _)| **t >= w[0] && **t <= w[1]).map(|p| *p.1).collect();
        let x_mean = rows.iter().sum::<f64>() / rows.len() as f64;
        let ratio = (w[1] - w[0]) * f_oil(x_mean);
        assert!((ratio - 1.0).abs() < 1e-3, "period {} s at x = {x_mean} m: {ratio} of 1/f", w[1] - w[0]);
    }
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
        o.settings.stop = stop;
        o.settings.max_step = Some(2e-6);
    });
    let (_, run) = run_file("models/eha_duty.ron", |o| o.settings.stop = stop);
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
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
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
    let mut opts = kirchhoff::solver::Options::new(nl.simulation.clone());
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

/// KLU on a model with events: the duty cycle with the sparse solver has the dense run's events
/// (same count, components and kinds) and results, to within the solution's own error. Each linear
/// solver's own error is estimated as `compare --solver-error` does, by its distance from a run with
/// the same linear solver at tolerances 100× tighter; the two runs at the model's tolerances must
/// then differ by no more than the sum of their own errors (and the two tight runs by far less).
/// A linear solver that solved the Newton systems wrongly would converge to another trajectory at
/// every tolerance, so its difference from the dense runs would not shrink with its own error.
#[test]
fn klu_finds_the_dense_run_s_events_and_results_on_the_duty_cycle() {
    use kirchhoff::solver::LinearSolver;
    let run = |ls: LinearSolver, tighter: f64| {
        run_file("models/eha_duty.ron", |o| {
            o.settings.linear_solver = ls;
            o.settings.rtol /= tighter;
            o.settings.atol /= tighter;
        })
    };
    let (dense, sd) = run(LinearSolver::Dense, 1.0);
    let (klu, sk) = run(LinearSolver::Klu, 1.0);
    let (dense_ref, sdr) = run(LinearSolver::Dense, 100.0);
    let (klu_ref, skr) = run(LinearSolver::Klu, 100.0);
    assert_eq!(sd.linear_solver, LinearSolver::Dense);
    assert_eq!(sk.linear_solver, LinearSolver::Klu);
    let kinds =
        |s: &Summary| s.events.iter().map(|e| (e.component.clone(), e.event.clone())).collect::<Vec<_>>();
    assert_eq!(kinds(&sk), kinds(&sd), "KLU and dense log the same events in the same order");
    assert_eq!(kinds(&skr), kinds(&sdr));
    assert_eq!(kinds(&sk), kinds(&skr), "the model's tolerances find every event of the tight run");
    for (k, (ek, ed)) in sk.events.iter().zip(&sd.events).enumerate() {
        let own = (ed.t - sdr.events[k].t).abs() + (ek.t - skr.events[k].t).abs();
        // 1 ns: the bisection's resolution where a run's own error happens to be zero (time events).
        assert!(
            (ek.t - ed.t).abs() <= own + 1e-9,
            "event {k} ({} {}): KLU at {} s, dense at {} s, own errors {own:e} s",
            ek.component,
            ek.event,
            ek.t,
            ed.t
        );
    }
    let max_diff = |a: &Memory, b: &Memory, name: &str| {
        col(a, name).iter().zip(col(b, name)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    };
    assert_eq!(klu.t, dense.t);
    for name in &dense.names {
        let d = max_diff(&klu, &dense, name);
        let own = max_diff(&dense, &dense_ref, name) + max_diff(&klu, &klu_ref, name);
        let tight = max_diff(&klu_ref, &dense_ref, name);
        eprintln!("{name}: |KLU − dense| = {d:.3e}, own errors {own:.3e}, tight runs {tight:.3e}");
        assert!(d <= own, "{name}: KLU and dense differ by {d:e}, their own errors sum to {own:e}");
        assert!(tight <= 0.05 * own, "{name}: the tight runs differ by {tight:e}, own errors {own:e}");
    }
}

/// Regression: the duty cycle with these values (met by a fit) at rtol 1e-10 stopped at its
/// 30 mm command step (t = 0.1 s): IDACalcIC's line search failed with and without its line
/// search ("step too small"), the motor's armature balance left at 195 V. The restart now solves
/// the same consistency problem by Newton's method with the exact Jacobian when both fail, and
/// the run agrees with the same model at rtol 1e-9 (where IDACalcIC succeeds) to within that
/// run's own error.
#[test]
fn regression_a_command_step_at_tight_tolerance_restarts() {
    let text = std::fs::read_to_string(common::repo_path("models/eha_duty.ron")).unwrap();
    let model = |rtol: &str| {
        text.replace("bulk_modulus: \"6.5e8 Pa\"", "bulk_modulus: 603784364.9704815")
            .replace("Gain(k: \"7400 V/m\")", "Gain(k: 6499.6771250058455)")
            .replace("rtol: 1e-7, atol: 1e-8", rtol)
    };
    // The three replacements took (a model file edited later would otherwise test nothing).
    let m = model("RTOL");
    assert!(m.contains("603784364.9704815") && m.contains("6499.6771250058455") && m.contains("RTOL"));
    let tight = common::run("eha_duty_tight", &model("rtol: 1e-10, atol: 1e-12"));
    let loose = common::run("eha_duty_loose", &model("rtol: 1e-9, atol: 1e-11"));
    let (a, b) = (common::column(&tight, "x"), common::column(&loose, "x"));
    assert_eq!(a.len(), b.len());
    let worst = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    // The rtol-1e-9 run's own error in x is about 1e-9 m (README: the duty cycles agree to
    // 3.0e-10 m at 1e-9 against 1e-11).
    assert!(worst < 1e-8, "x differs by {worst:e} m");
}
