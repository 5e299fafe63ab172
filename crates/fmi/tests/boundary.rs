//! The FMU's C boundary, called as an importer calls it: the exported FMU unpacked, its shared
//! object dlopened, every `fmi2…` function through its C signature (see `harness`).
//!
//! Each expected number comes from outside the runtime: the RC's closed form and
//! `kirchhoff simulate`'s CSV for the same model (the RC, the EHA), the EHA plant's rest state from its file
//! (2.5 MPa precharge, x = 0), a run of one instance alone.

mod harness;

use std::sync::Mutex;

use harness::*;

/// The RC of models/rc.ron as Co-Simulation, stepped at its output step (10 ms): against the
/// closed form v = 10·(1 − e^(−t/1 s)) V, and against `kirchhoff simulate`'s CSV at the same
/// times, both to the solution's own error.
#[test]
fn rc_co_simulation_is_the_closed_form_and_simulate() {
    let fmu = export("models/rc.ron", "cs").open();
    assert_eq!(version(&fmu), "2.0");
    let inst = fmu.instantiate("rc", CS).expect("fmi2Instantiate");
    let (h, n) = (0.01, 500);
    inst.initialise(5.0);
    let v = fmu.vr("v");
    let mut fmu_rows = vec![(0.0, inst.real(v))];
    for k in 0..n {
        assert_eq!(inst.do_step(k as f64 * h, h), OK, "fmi2DoStep {k}");
        fmu_rows.push(((k + 1) as f64 * h, inst.real(v)));
    }
    assert_eq!(inst.terminate(), OK);

    // The closed form, with tests/closed_form.rs's error measure (the max error over the run
    // relative to the signal's scale, 10 V): within ten times the model's rtol (1e-8), which
    // bounds an adaptive BDF's global error here (it is 1.7e-8).
    let err = fmu_rows.iter().map(|&(t, v)| (v - 10.0 * (1.0 - (-t).exp())).abs()).fold(0.0, f64::max) / 10.0;
    eprintln!("rc CS: max |v − closed form| / 10 V = {err:.3e}");
    assert!(err < 1e-7, "rc CS: relative error {err:.3e} against the closed form");

    // simulate's CSV (13 significant digits). The session stops IDA at every communication
    // point (simulate steps past its output times), so the two take different steps: they agree
    // to the solution's own error, the closed-form bound above, not to the last digit.
    let (_, rows) = simulate_csv("models/rc.ron", &fmu.root);
    let rows: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
    assert_eq!(rows.len(), fmu_rows.len(), "simulate's rows and the FMU's communication points");
    let mut worst: f64 = 0.0;
    for (&(ts, vs), &(tf, vf)) in rows.iter().zip(&fmu_rows) {
        assert!((ts - tf).abs() < 1e-9, "times {ts} and {tf}");
        worst = worst.max((vs - vf).abs() / 10.0);
    }
    eprintln!("rc CS: max |v − simulate's v| / 10 V = {worst:.3e}");
    assert!(worst < 1e-7, "rc CS: relative difference {worst:.3e} from simulate");
}

/// `kirchhoff simulate MODEL` into a CSV under `dir`: its header and rows (t first).
fn simulate_csv(model: &str, dir: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv = dir.join("simulate.csv");
    let out = std::process::Command::new(build())
        .args(["simulate", "--quiet"])
        .arg(workspace().join(model))
        .arg("-o")
        .arg(&csv)
        .output()
        .expect("kirchhoff simulate");
    assert!(out.status.success(), "simulate {model}: {}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().expect("a header").split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

/// The EHA (models/eha.ron, its command step a time event at 0.1 s) as Co-Simulation with fixed
/// 1 ms steps, the importer's time k·h: every step succeeds, across the time event too (the
/// communication point the FMU sums from its steps lands a few ulps past it), and x agrees with
/// `kirchhoff simulate` to the bound, 1e-7 m, at every millisecond.
#[test]
fn eha_co_simulation_with_fixed_steps_is_simulate() {
    let fmu = export("models/eha.ron", "cs").open();
    let (header, rows) = simulate_csv("models/eha.ron", &fmu.root);
    let col = header.iter().position(|h| h == "x").expect("a column x");
    let inst = fmu.instantiate("eha", CS).unwrap();
    inst.initialise(2.0);
    let x = fmu.vr("x");
    let mut worst: f64 = (inst.real(x) - rows[0][col]).abs();
    for k in 0..2000 {
        assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), OK, "fmi2DoStep {k}");
        assert!((rows[k + 1][0] - (k + 1) as f64 * 1e-3).abs() < 1e-9, "simulate's rows every ms");
        worst = worst.max((inst.real(x) - rows[k + 1][col]).abs());
    }
    eprintln!("eha CS: max |x − simulate's x| = {worst:.3e} m");
    assert!(worst < 1e-7, "max |Δx| = {worst:e} m");
    assert!((inst.real(x) - 0.01).abs() < 1e-5, "x(2 s) near the 10 mm command");
}

/// `steps` 1 ms steps of the EHA plant from step `k0`, reading x and P1 after each.
fn eha_track(inst: &Instance, fmu: &Fmu, k0: usize, steps: usize) -> Vec<(f64, f64)> {
    let (x, p1) = (fmu.vr("x"), fmu.vr("P1"));
    (k0..k0 + steps)
        .map(|k| {
            assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), OK, "fmi2DoStep {k}");
            (inst.real(x), inst.real(p1))
        })
        .collect()
}

/// Two instances of the EHA plant in one process, stepped in turn, one driven with U = 10 V and
/// one with U = 0 V: the second stays at rest, the first is what it is alone.
#[test]
fn two_instances_are_independent() {
    let fmu = export("models/eha_plant.ron", "cs").open();
    let steps = 300;
    let (a, b) = (fmu.instantiate("a", CS).unwrap(), fmu.instantiate("b", CS).unwrap());
    assert_ne!(a.raw(), b.raw());
    let u = fmu.vr("U");
    a.initialise(steps as f64 * 1e-3);
    b.initialise(steps as f64 * 1e-3);
    assert_eq!(a.set_real(&[u], &[10.0]), OK);
    assert_eq!(b.set_real(&[u], &[0.0]), OK);
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for k in 0..steps {
        ta.extend(eha_track(&a, &fmu, k, 1));
        tb.extend(eha_track(&b, &fmu, k, 1));
    }
    drop((a, b));
    for (k, &(x, p1)) in tb.iter().enumerate() {
        assert_eq!(x, 0.0, "U = 0 V: x at step {k}");
        assert_eq!(p1, 2.5e6, "U = 0 V: P1 at step {k}");
    }
    let alone = fmu.instantiate("alone", CS).unwrap();
    alone.initialise(steps as f64 * 1e-3);
    assert_eq!(alone.set_real(&[u], &[10.0]), OK);
    let t_alone = eha_track(&alone, &fmu, 0, steps);
    assert!(t_alone.last().unwrap().0 > 1e-3, "U = 10 V moves the rod: x = {:e}", t_alone.last().unwrap().0);
    assert_eq!(ta, t_alone, "the driven instance beside another and alone");
}

/// What the logger saw: (instance name, level, message).
static LOG: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        LOG.lock().unwrap().push((r.target().to_string(), r.level(), r.args().to_string()));
    }
    fn flush(&self) {}
}

/// The importer's logger: fmi-sys's C function (FMI's logger is C-variadic, which stable Rust
/// cannot define); it formats the message and hands it to the `log` facade, collected in `LOG`.
fn logger() -> fmi2CallbackLogger {
    static CAPTURE: Capture = Capture;
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        log::set_logger(&CAPTURE).expect("no other logger");
        log::set_max_level(log::LevelFilter::Trace);
    });
    Some(fmi_sys::fmi2::logger::callback_logger_handler)
}

/// The messages logged for instance `name`.
fn logged(name: &str) -> Vec<(log::Level, String)> {
    LOG.lock().unwrap().iter().filter(|m| m.0 == name).map(|m| (m.1, m.2.clone())).collect()
}

/// A wrong GUID, an unknown FMU type or no resource location: fmi2Instantiate returns NULL and
/// says why through the logger.
#[test]
fn instantiate_refuses_a_wrong_guid() {
    let fmu = export("models/eha_plant.ron", "cs").open();
    let wrong = "{00000000-0000-0000-0000-000000000000}";
    assert!(fmu.instantiate_with("wrong_guid", CS, wrong, logger()).is_none());
    let msgs = logged("wrong_guid");
    eprintln!("logged: {msgs:?}");
    assert!(
        msgs.iter().any(|(l, m)| *l == log::Level::Error && m.contains("GUID") && m.contains(wrong)),
        "the logger was told about the GUID: {msgs:?}"
    );
    assert!(fmu.instantiate_with("wrong_type", 7, &fmu.guid, logger()).is_none());
    assert!(!logged("wrong_type").is_empty());
    // SAFETY: valid strings and a null resource location, which the standard does not allow: the
    // runtime must refuse it rather than read it.
    let c = unsafe {
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = std::ffi::CString::new(fmu.guid.clone()).unwrap();
        fmu.lib().fmi2Instantiate(c"x".as_ptr(), CS, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0)
    };
    assert!(c.is_null());
    // The right GUID works.
    assert!(fmu.instantiate_with("right_guid", CS, &fmu.guid.clone(), logger()).is_some());
}

/// Calls in a state or an interface where FMI 2.0 does not allow them return fmi2Error (and a
/// message), and the instance then does what the standard allows.
#[test]
fn wrong_calls_return_error() {
    let fmu = export("models/eha_plant.ron", "cs").open();
    let guid = fmu.guid.clone();
    let (x, u) = (fmu.vr("x"), fmu.vr("U"));

    // fmi2DoStep before fmi2ExitInitializationMode: refused, and the instance goes on.
    let inst = fmu.instantiate_with("early", CS, &guid, logger()).unwrap();
    assert_eq!(inst.do_step(0.0, 1e-3), ERROR, "fmi2DoStep after fmi2Instantiate");
    assert_eq!(inst.setup(None, 0.0, Some(1.0)), OK);
    assert_eq!(inst.enter_init(), OK);
    assert_eq!(inst.do_step(0.0, 1e-3), ERROR, "fmi2DoStep in initialisation mode");
    assert_eq!(inst.setup(None, 0.0, Some(1.0)), ERROR, "fmi2SetupExperiment twice");
    assert_eq!(inst.exit_init(), OK);
    assert_eq!(inst.do_step(0.0, 1e-3), OK, "fmi2DoStep once initialised");
    assert_eq!(inst.do_step(0.5, 1e-3), ERROR, "a step from a time the FMU is not at");
    assert_eq!(inst.do_step(1e-3, -1e-3), ERROR, "a negative step");
    assert_eq!(inst.terminate(), OK);
    assert_eq!(inst.do_step(1e-3, 1e-3), ERROR, "fmi2DoStep after fmi2Terminate");
    let msgs = logged("early");
    assert!(msgs.iter().any(|(_, m)| m.contains("fmi2DoStep") && m.contains("not allowed")), "{msgs:?}");
    drop(inst);

    // A Model Exchange function on a Co-Simulation instance.
    let inst = fmu.instantiate_with("cs_derivatives", CS, &guid, logger()).unwrap();
    inst.initialise(1.0);
    let mut dx = [0.0; 7];
    assert_eq!(inst.get_derivatives(&mut dx), ERROR, "fmi2GetDerivatives on a CS instance");
    assert!(!logged("cs_derivatives").is_empty());
    assert_eq!(inst.terminate(), OK, "fmi2Terminate after an error");
    drop(inst);

    // Setting an output, or a value reference that does not exist; null arrays.
    let inst = fmu.instantiate_with("set_output", CS, &guid, logger()).unwrap();
    inst.initialise(1.0);
    assert_eq!(inst.set_real(&[x], &[0.01]), ERROR, "fmi2SetReal of an output");
    assert_eq!(inst.set_real(&[999], &[0.0]), ERROR, "fmi2SetReal of no variable");
    let mut out = [f64::NAN];
    assert_eq!(inst.get_real(&[999], &mut out), ERROR, "fmi2GetReal of no variable");
    assert_eq!(inst.real(x), 0.0, "the getters still work after an error");
    // SAFETY: null arrays with a nonzero length, which the runtime must refuse without reading.
    unsafe {
        assert_eq!(fmu.lib().fmi2GetReal(inst.raw(), std::ptr::null(), 1, out.as_mut_ptr()), ERROR);
        assert_eq!(fmu.lib().fmi2SetReal(inst.raw(), &u, 1, std::ptr::null()), ERROR);
    }
    drop(inst);

    // A freed instance passed again (the runtime's set of live instances): errors, and a second
    // fmi2FreeInstance does nothing.
    let inst = fmu.instantiate("freed", CS).unwrap();
    inst.initialise(1.0);
    let dangling = inst.raw();
    drop(inst);
    let mut v = [0.0];
    // SAFETY: `dangling` is a freed component, on purpose: the runtime checks it against its
    // live set before any use; the arrays are live.
    unsafe {
        let lib = fmu.lib();
        assert_eq!(lib.fmi2DoStep(dangling, 0.0, 1e-3, 1), ERROR, "fmi2DoStep on a freed instance");
        assert_eq!(lib.fmi2GetReal(dangling, &x, 1, v.as_mut_ptr()), ERROR);
        assert_eq!(lib.fmi2SetReal(dangling, &u, 1, v.as_ptr()), ERROR);
        assert_eq!(lib.fmi2Terminate(dangling), ERROR);
        lib.fmi2FreeInstance(dangling);
    }
    calls_with(&fmu, dangling);
    calls_with(&fmu, std::ptr::null_mut());
}

/// Every function on the component `c` (null or freed) returns fmi2Error.
fn calls_with(fmu: &Fmu, c: fmi2Component) {
    let (vr, mut v) = (0u32, [0.0f64; 1]);
    let mut status = OK;
    let mut info = fmi2EventInfo::default();
    let (mut b1, mut b2) = (0, 0);
    // SAFETY: a null or freed component, on purpose (checked against the live set before any
    // use); every other pointer is live and of the right length.
    let statuses = unsafe {
        let lib = fmu.lib();
        [
            lib.fmi2SetDebugLogging(c, 1, 0, std::ptr::null()),
            lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            lib.fmi2EnterInitializationMode(c),
            lib.fmi2ExitInitializationMode(c),
            lib.fmi2DoStep(c, 0.0, 1e-3, 1),
            lib.fmi2GetReal(c, &vr, 1, v.as_mut_ptr()),
            lib.fmi2SetReal(c, &vr, 1, v.as_ptr()),
            lib.fmi2GetDerivatives(c, v.as_mut_ptr(), 1),
            lib.fmi2GetContinuousStates(c, v.as_mut_ptr(), 1),
            lib.fmi2SetTime(c, 0.0),
            lib.fmi2NewDiscreteStates(c, &mut info),
            lib.fmi2CompletedIntegratorStep(c, 1, &mut b1, &mut b2),
            lib.fmi2GetStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut status),
            lib.fmi2Terminate(c),
            lib.fmi2Reset(c),
        ]
    };
    for (k, s) in statuses.iter().enumerate() {
        assert_eq!(*s, ERROR, "call {k} with component {c:?}");
    }
    // SAFETY: as above; fmi2FreeInstance of null is a no-op.
    unsafe { fmu.lib().fmi2FreeInstance(c) };
}
