//! The Model Exchange functions.

use fmi_sys::fmi2::*;

use crate::{boolean, slice, slice_mut, with};

#[no_mangle]
pub extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterEventMode", |comp| comp.instance.enter_event_mode())
}

#[no_mangle]
pub extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    with(c, "fmi2NewDiscreteStates", |comp| {
        let out = slice_mut(info, 1)?;
        let e = comp.instance.new_discrete_states()?;
        out[0] = fmi2EventInfo {
            newDiscreteStatesNeeded: boolean(e.new_discrete_states_needed),
            terminateSimulation: boolean(e.terminate_simulation),
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: boolean(e.values_of_continuous_states_changed),
            nextEventTimeDefined: boolean(e.next_event_time.is_some()),
            nextEventTime: e.next_event_time.unwrap_or(0.0),
        };
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterContinuousTimeMode", |comp| comp.instance.enter_continuous_time_mode())
}

#[no_mangle]
pub extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2CompletedIntegratorStep", |comp| {
        let (enter, terminate) = (slice_mut(enterEventMode, 1)?, slice_mut(terminateSimulation, 1)?);
        enter[0] = boolean(comp.instance.completed_integrator_step()?);
        terminate[0] = 0;
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with(c, "fmi2SetTime", |comp| comp.instance.set_time(time))
}

#[no_mangle]
pub extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    with(c, "fmi2SetContinuousStates", |comp| comp.instance.set_continuous_states(slice(x, nx)?))
}

#[no_mangle]
pub extern "C" fn fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status {
    with(c, "fmi2GetDerivatives", |comp| comp.instance.get_derivatives(slice_mut(dx, nx)?))
}

#[no_mangle]
pub extern "C" fn fmi2GetEventIndicators(c: fmi2Component, g: *mut fmi2Real, ni: usize) -> fmi2Status {
    with(c, "fmi2GetEventIndicators", |comp| comp.instance.get_event_indicators(slice_mut(g, ni)?))
}

#[no_mangle]
pub extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    with(c, "fmi2GetContinuousStates", |comp| comp.instance.get_continuous_states(slice_mut(x, nx)?))
}

#[no_mangle]
pub extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    with(c, "fmi2GetNominalsOfContinuousStates", |comp| comp.instance.nominals(slice_mut(x, nx)?))
}
