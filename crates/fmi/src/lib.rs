//! The FMI 2.0 C functions of every Kirchhoff FMU (Model Exchange and Co-Simulation).
//!
//! This crate is the shared object `binaries/linux64/NAME.so` of an exported FMU, and the
//! second place (after `sundials-wrapper`) where `unsafe` is allowed: only to read the
//! importer's pointers and to call its logger. Everything else is [`kirchhoff_fmu::Instance`],
//! safe Rust.
//!
//! At the boundary:
//! - every entry point catches panics and returns `fmi2Error`, with the panic's message sent
//!   through the importer's logger;
//! - an instance is a `Box` handed out as `fmi2Component`, and recorded in a process-wide set
//!   of live instances: a pointer that is not one of them (a freed instance, a foreign pointer,
//!   null) gets `fmi2Error`, never a dereference;
//! - two instances share nothing (the model, the integrator and the buffers are per instance);
//!   `fmi2FreeInstance` drops everything the instance owns;
//! - a call in a state where FMI 2.0 does not allow it returns `fmi2Error` (the instance
//!   checks its state machine on every call);
//! - SUNDIALS and KLU are linked in statically (`build.rs`), so the FMU needs only the C
//!   library on the importing machine.
#![allow(unsafe_code)]
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]
// The entry points are the FMI 2.0 ABI, called from C: their pointer arguments follow the
// standard's contract (each dereference is checked for null and commented), and marking them
// `unsafe fn` would change nothing for a C caller.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::collections::HashSet;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Mutex;

use fmi_sys::fmi2::*;
use kirchhoff_fmu::{Instance, Interface};

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// One instance as the importer holds it.
struct Component {
    instance: Instance,
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    /// The instance name, for the logger.
    name: CString,
    logging: bool,
    /// The last string a getter returned, kept alive until the next call.
    _strings: Vec<CString>,
}

/// The live instances, by address.
static LIVE: Mutex<Option<HashSet<usize>>> = Mutex::new(None);

fn register(p: *mut Component) {
    let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    live.get_or_insert_with(HashSet::new).insert(p as usize);
}

/// Removes `p`; the set itself goes with the last instance, so that a library unloaded with no
/// instance left holds no allocation in its static memory (which dlclose would leak).
fn unregister(p: *mut Component) -> bool {
    let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    let removed = live.as_mut().is_some_and(|s| s.remove(&(p as usize)));
    if live.as_ref().is_some_and(|s| s.is_empty()) {
        *live = None;
    }
    removed
}

fn is_live(p: *mut Component) -> bool {
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    live.as_ref().is_some_and(|s| s.contains(&(p as usize)))
}

/// Sends `message` to the importer's logger (a null logger is skipped).
fn log_to(
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: &CStr,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let category = CString::new(category).unwrap_or_default();
    // The message goes through "%s": a '%' in it is not a format directive.
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the logger is the importer's function (FMI 2.0, fmi2CallbackFunctions), called with
    // its own environment pointer and NUL-terminated strings that live for the call; the format
    // "%s" takes exactly the one string argument passed.
    unsafe {
        logger(environment, name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), message.as_ptr());
    }
}

impl Component {
    fn log(&self, status: fmi2Status, category: &str, message: &str) {
        log_to(self.logger, self.environment, &self.name, status, category, message);
    }

    /// The instance's messages (events) go to the logger when logging is on.
    fn flush(&mut self) {
        let messages = std::mem::take(&mut self.instance.messages);
        if self.logging {
            for (category, m) in messages {
                self.log(OK, category, &m);
            }
        }
    }
}

/// Runs `f` on the instance behind `c`: a pointer that is not a live instance, an error or a
/// panic gives `fmi2Error` (logged). An error that is not a call in a wrong state puts the
/// instance in its error state.
fn with(c: fmi2Component, what: &str, f: impl FnOnce(&mut Component) -> Result<(), String>) -> fmi2Status {
    let p = c as *mut Component;
    if p.is_null() || !is_live(p) {
        return ERROR;
    }
    // SAFETY: `p` is a live instance: a `Box<Component>` leaked by `fmi2Instantiate` and not yet
    // freed (it is in `LIVE`). FMI 2.0 forbids calling one instance from two threads at once, so
    // this is the only reference for the duration of the call.
    let comp = unsafe { &mut *p };
    let result = catch_unwind(AssertUnwindSafe(|| f(&mut *comp)));
    match result {
        Ok(Ok(())) => {
            comp.flush();
            OK
        }
        Ok(Err(message)) => {
            comp.flush();
            if !message.contains(kirchhoff_fmu::WRONG_STATE) {
                comp.instance.fail();
            }
            comp.log(ERROR, "logStatusError", &format!("{what}: {message}"));
            ERROR
        }
        Err(panic) => {
            let text = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            comp.instance.fail();
            comp.log(ERROR, "logStatusError", &format!("{what}: internal error (a panic): {text}"));
            ERROR
        }
    }
}

/// The `n` values at `p` (none when `n` is 0, whatever `p` is).
fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err("a null array".into());
    }
    // SAFETY: FMI 2.0 passes arrays of `n` elements that stay valid for the call; `p` is not
    // null and the length is the importer's.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The `n` places at `p` to write into.
fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err("a null array".into());
    }
    // SAFETY: as in `slice`; the importer's output array is not aliased by anything we hold.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string, or `None` for null.
fn text(p: fmi2String) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI 2.0 strings are NUL-terminated and valid for the call; `p` is not null.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// The folder a `file:` URI names (`file:///tmp/x/resources`, `file:/tmp/x/resources/`), with
/// `%XX` escapes decoded.
fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .ok_or_else(|| format!("resource location `{uri}` is not a file: URI"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Ok(b) = u8::from_str_radix(&rest[i + 1..i + 3], 16) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    Ok(PathBuf::from(String::from_utf8_lossy(&out).into_owned()))
}

fn boolean(b: bool) -> fmi2Boolean {
    b as fmi2Boolean
}

// ----- common functions --------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(|| {
        let (logger, environment) = if functions.is_null() {
            (None, std::ptr::null_mut())
        } else {
            // SAFETY: a non-null `functions` points to the importer's callback struct (FMI 2.0:
            // valid until fmi2FreeInstance); we copy the two fields we use.
            let f = unsafe { &*functions };
            (f.logger, f.componentEnvironment)
        };
        let name = text(instanceName).unwrap_or_default();
        let cname = CString::new(name.clone()).unwrap_or_default();
        let fail = |m: String| {
            log_to(logger, environment, &cname, ERROR, "logStatusError", &format!("fmi2Instantiate: {m}"));
            std::ptr::null_mut()
        };
        let interface = match fmuType {
            t if t == fmi2Type_fmi2ModelExchange => Interface::ModelExchange,
            t if t == fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            t => return fail(format!("unknown FMU type {t}")),
        };
        let Some(guid) = text(fmuGUID) else { return fail("no GUID".into()) };
        let Some(location) = text(fmuResourceLocation) else { return fail("no resource location".into()) };
        let resources = match resource_path(&location) {
            Ok(p) => p,
            Err(m) => return fail(m),
        };
        match Instance::new(&name, interface, &guid, &resources) {
            Ok(instance) => {
                let comp = Box::new(Component {
                    instance,
                    logger,
                    environment,
                    name: cname.clone(),
                    logging: loggingOn != 0,
                    _strings: Vec::new(),
                });
                let p = Box::into_raw(comp);
                register(p);
                p as fmi2Component
            }
            Err(m) => fail(m),
        }
    });
    result.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let p = c as *mut Component;
    if p.is_null() || !unregister(p) {
        return;
    }
    // SAFETY: `p` was live (just removed from `LIVE`, so no other call can reach it): the Box
    // leaked by fmi2Instantiate, dropped here exactly once.
    let comp = unsafe { Box::from_raw(p) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(comp)));
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    _n: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        comp.logging = loggingOn != 0;
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetupExperiment", |comp| {
        let tol = (toleranceDefined != 0).then_some(tolerance);
        let stop = (stopTimeDefined != 0).then_some(stopTime);
        comp.instance.setup_experiment(tol, startTime, stop)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterInitializationMode", |comp| comp.instance.enter_initialization())
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2ExitInitializationMode", |comp| comp.instance.exit_initialization())
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Terminate", |comp| comp.instance.terminate())
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Reset", |comp| {
        comp.instance.reset();
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with(c, "fmi2GetReal", |comp| {
        let (vr, value) = (slice(vr, nvr)?, slice_mut(value, nvr)?);
        comp.instance.get_real(vr, value)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetReal", |comp| {
        let (vr, value) = (slice(vr, nvr)?, slice(value, nvr)?);
        comp.instance.set_real(vr, value)
    })
}

/// The model has no integer, boolean or string variables: any value reference is an error.
fn no_such(nvr: usize, kind: &str) -> Result<(), String> {
    if nvr == 0 {
        Ok(())
    } else {
        Err(format!("the model has no {kind} variables"))
    }
}

#[no_mangle]
pub extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *mut fmi2Integer,
) -> fmi2Status {
    with(c, "fmi2GetInteger", |_| no_such(nvr, "integer"))
}

#[no_mangle]
pub extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2GetBoolean", |_| no_such(nvr, "boolean"))
}

#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *mut fmi2String,
) -> fmi2Status {
    with(c, "fmi2GetString", |_| no_such(nvr, "string"))
}

#[no_mangle]
pub extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *const fmi2Integer,
) -> fmi2Status {
    with(c, "fmi2SetInteger", |_| no_such(nvr, "integer"))
}

#[no_mangle]
pub extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *const fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2SetBoolean", |_| no_such(nvr, "boolean"))
}

#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _v: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetString", |_| no_such(nvr, "string"))
}

/// What the model description says the FMU cannot do (`canGetAndSetFMUstate="false"`,
/// `providesDirectionalDerivative="false"`).
fn unsupported(c: fmi2Component, what: &str) -> fmi2Status {
    with(c, what, |_| Err("not supported by this FMU (see its model description)".into()))
}

#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2GetFMUstate")
}

#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: fmi2Component, _s: fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2SetFMUstate")
}

#[no_mangle]
pub extern "C" fn fmi2FreeFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2FreeFMUstate")
}

#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _size: *mut usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _b: *mut fmi2Byte,
    _n: usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    _b: *const fmi2Byte,
    _n: usize,
    _s: *mut fmi2FMUstate,
) -> fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _u: *const fmi2ValueReference,
    _nu: usize,
    _z: *const fmi2ValueReference,
    _nz: usize,
    _dv: *const fmi2Real,
    _dz: *mut fmi2Real,
) -> fmi2Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

mod co_simulation;
mod model_exchange;

/// Keeps `c_void` in use for the documentation's `fmi2Component` type alias.
#[allow(dead_code)]
type Opaque = c_void;

#[cfg(test)]
mod tests {
    use super::resource_path;

    /// RFC 8089 file URIs, as FMPy and other importers write them.
    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources").unwrap().to_str(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(resource_path("file:/tmp/x/resources/").unwrap().to_str(), Some("/tmp/x/resources/"));
        assert_eq!(resource_path("file://localhost/tmp/x").unwrap().to_str(), Some("/tmp/x"));
        assert!(resource_path("http://example.com/x").is_err());
    }
}
