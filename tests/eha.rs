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

/// The interior scan finds valve openings that begin and end within one step. The reference is the
/// same model with the step bounded to 10 µs, far below the shortest opening; without the scan the
/// default-tolerance run misses openings, with it the event sequence is the reference's.
#[test]
fn duty_cycle_finds_every_short_valve_opening() {
    let stop = 2.0;
    let names = |s: &Summary| -> Vec<String> {
        s.events.iter().filter(|e| e.t > 1.8).map(|e| format!("{}.{}", e.component, e.event)).collect()
    };
    let (_, reference) = run_file("models/eha_duty.ron", |o| {
        o.stop = stop;
        o.max_step = Some(1e-5);
    });
    let (_, scanned) = run_file("models/eha_duty.ron", |o| o.stop = stop);
    let (_, blind) = run_file("models/eha_duty.ron", |o| {
        o.stop = stop;
        o.interior_scan = false;
    });
    let (r, sc, bl) = (names(&reference), names(&scanned), names(&blind));
    assert!(r.len() > 30, "reference has {} events after the load step", r.len());
    assert_eq!(sc, r, "with the interior scan the event sequence is the reference's");
    assert!(bl.len() < r.len(), "without the scan {} of {} events are found", bl.len(), r.len());
    assert!(scanned.interior_events > 0);
    // Event times agree with the reference to well within the shortest opening.
    let t = |s: &Summary| s.events.iter().filter(|e| e.t > 1.8).map(|e| e.t).collect::<Vec<_>>();
    let worst = t(&reference).iter().zip(t(&scanned)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let opens: Vec<&Event> = reference.events.iter().filter(|e| e.component == "cv2" && e.t > 1.8).collect();
    let shortest = opens.chunks(2).filter(|p| p.len() == 2).map(|p| p[1].t - p[0].t).fold(f64::MAX, f64::min);
    assert!(shortest < 1e-4, "the shortest opening lasts {shortest} s: tens of microseconds");
    assert!(worst < shortest / 4.0, "event times differ by up to {worst} s; shortest opening {shortest} s");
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
