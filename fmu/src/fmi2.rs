//! The FMI 2.0 Co-Simulation and Model Exchange functions.

use super::*;

/// fmi2ModelExchange and fmi2CoSimulation, the two kinds of instance.
const KINDS: [c_int; 2] = [0, 1];
/// fmi2Terminated, the one boolean status.
const TERMINATED: c_int = 4;
/// fmi2LastSuccessfulTime, the one real status.
const LAST_SUCCESSFUL_TIME: c_int = 2;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0's contract for fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    kind: c_int,
    guid: *const c_char,
    resources: *const c_char,
    functions: *const Fmi2Callbacks,
    _visible: c_int,
    _logging_on: c_int,
) -> *mut c_void {
    let (logger, env) = match functions.as_ref() {
        Some(f) => (f.logger, f.environment),
        None => (None, std::ptr::null_mut()),
    };
    let logger = Logger::Fmi2(logger, env);
    if !KINDS.contains(&kind) {
        let name = CString::new(text(name).replace('\0', " ")).expect("no NUL left");
        logger.log(
            &name,
            ERROR,
            &format!(
                "instance kind {kind}: this FMU offers Model Exchange (0) and Co-Simulation (1)"
            ),
        );
        return std::ptr::null_mut();
    }
    let folder = resource_folder(&text(resources));
    instantiate(text(name), &text(guid), folder, Fmi::Two, logger)
}

/// # Safety
/// `p` is an instance of this library, freed once.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(p: *mut c_void) {
    free(p)
}

/// # Safety
/// As [`fmi2FreeInstance`], not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    p: *mut c_void,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    p: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> c_int {
    set_start(p, start)
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(p: *mut c_void) -> c_int {
    exit_initialization(p)
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(p: *mut c_void) -> c_int {
    reset(p)
}

/// # Safety
/// As [`fmi2SetDebugLogging`]; `vr` and `values` hold `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    p: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> c_int {
    match instance(p) {
        Some(i) => get_reals(i, vr, n, values),
        None => ERROR,
    }
}

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    p: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> c_int {
    match instance(p) {
        Some(i) => set_reals(i, vr, n, values),
        None => ERROR,
    }
}

/// The first derivatives of the road heights over the coming step (first-order hold); an
/// importer that never sets them gets held heights.
///
/// # Safety
/// As [`fmi2GetReal`]; `order` holds `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    p: *mut c_void,
    vr: *const u32,
    n: usize,
    order: *const c_int,
    values: *const f64,
) -> c_int {
    let Some(i) = instance(p) else { return ERROR };
    for k in 0..n {
        let (vr, order) = (*vr.add(k), *order.add(k));
        let Some(slope) = Car::slope_of(vr).filter(|_| order == 1) else {
            i.log(
                ERROR,
                &format!(
                    "fmi2SetRealInputDerivatives: value reference {vr}, order {order}: only the \
                     first derivatives of the road heights can be set"
                ),
            );
            return ERROR;
        };
        let result = i.car.set(slope, *values.add(k));
        if result.is_err() {
            return i.status(result);
        }
    }
    OK
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    p: *mut c_void,
    _time: f64,
    h: f64,
    _no_set_prior: c_int,
) -> c_int {
    match instance(p) {
        Some(i) => {
            let result = i.car.step(h);
            i.status(result)
        }
        None => ERROR,
    }
}

/// # Safety
/// As [`fmi2SetDebugLogging`]; `value` points to a real.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(p: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    match instance(p) {
        Some(i) if kind == LAST_SUCCESSFUL_TIME => {
            *value = i.car.time();
            OK
        }
        _ => ERROR,
    }
}

/// # Safety
/// As [`fmi2SetDebugLogging`]; `value` points to a boolean.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    p: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> c_int {
    match instance(p) {
        // doStep never returns fmi2Discard, so the FMU never asks to end the run.
        Some(_) if kind == TERMINATED => {
            *value = 0;
            OK
        }
        _ => ERROR,
    }
}

/// fmi2EventInfo.
#[repr(C)]
pub struct Fmi2EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// The model has no discrete states and no events: nothing changes, no event is due.
///
/// # Safety
/// As [`fmi2SetDebugLogging`]; `info` points to an fmi2EventInfo.
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(p: *mut c_void, info: *mut Fmi2EventInfo) -> c_int {
    let status = nothing_to_do(p);
    if let Some(info) = info.as_mut() {
        *info = Fmi2EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
    }
    status
}

/// # Safety
/// As [`fmi2SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// No step event: the model has no events.
///
/// # Safety
/// As [`fmi2SetDebugLogging`]; the out-pointers point to booleans.
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    p: *mut c_void,
    _no_set_prior: c_int,
    enter_event_mode: *mut c_int,
    terminate: *mut c_int,
) -> c_int {
    *enter_event_mode = 0;
    *terminate = 0;
    nothing_to_do(p)
}

state_functions!(
    fmi2SetTime,
    fmi2SetContinuousStates,
    fmi2GetContinuousStates,
    fmi2GetDerivatives,
    fmi2GetNominalsOfContinuousStates,
    fmi2GetEventIndicators,
);

no_variables!(
    fmi2GetInteger,
    fmi2GetBoolean,
    fmi2GetString,
    fmi2SetInteger,
    fmi2SetBoolean,
    fmi2SetString,
);

unsupported!(
    fmi2GetFMUstate,
    fmi2SetFMUstate,
    fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate,
    fmi2GetDirectionalDerivative,
    fmi2GetRealOutputDerivatives,
    fmi2CancelStep,
    fmi2GetStatus,
    fmi2GetIntegerStatus,
    fmi2GetStringStatus,
);
