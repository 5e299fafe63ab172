//! The Co-Simulation functions.

use fmi_sys::fmi2::*;

use crate::{slice_mut, unsupported, with, ERROR, OK};

use kirchhoff_fmu::Phase;

#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2DoStep", |comp| comp.instance.do_step(currentCommunicationPoint, communicationStepSize))
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // fmi2DoStep never returns fmi2Pending: there is no step to cancel.
    with(c, "fmi2CancelStep", |_| Err("no asynchronous step is running".into()))
}

#[no_mangle]
pub extern "C" fn fmi2GetStatus(c: fmi2Component, _s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    with(c, "fmi2GetStatus", |comp| {
        let out = slice_mut(value, 1)?;
        out[0] = if comp.instance.phase() == Phase::Error { ERROR } else { OK };
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    with(c, "fmi2GetRealStatus", |comp| {
        let out = slice_mut(value, 1)?;
        if s != fmi2StatusKind_fmi2LastSuccessfulTime {
            return Err(format!("status kind {s} has no real value"));
        }
        out[0] = comp.instance.last_successful_time().ok_or("no step has been taken")?;
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _v: *mut fmi2Integer,
) -> fmi2Status {
    unsupported(c, "fmi2GetIntegerStatus")
}

#[no_mangle]
pub extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2GetBooleanStatus", |_| {
        let out = slice_mut(value, 1)?;
        if s != fmi2StatusKind_fmi2Terminated {
            return Err(format!("status kind {s} has no boolean value"));
        }
        out[0] = 0;
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _v: *mut fmi2String,
) -> fmi2Status {
    unsupported(c, "fmi2GetStringStatus")
}
