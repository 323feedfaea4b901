//! The FMI 3.0 Co-Simulation and Model Exchange functions. FMI 3.0 has no call for input derivatives: the heights'
//! derivatives are inputs of their own, `der(height_fl)` …, set like any input.

use super::*;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// FMI 3.0's contract for fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required_intermediate: usize,
    environment: *mut c_void,
    log_message: Option<Fmi3Logger>,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let logger = Logger::Fmi3(log_message, environment);
    let folder = PathBuf::from(text(resources));
    instantiate(text(name), &text(token), folder, Fmi::Three, logger)
}

/// # Safety
/// FMI 3.0's contract for fmi3InstantiateModelExchange.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log_message: Option<Fmi3Logger>,
) -> *mut c_void {
    let logger = Logger::Fmi3(log_message, environment);
    let folder = PathBuf::from(text(resources));
    instantiate(text(name), &text(token), folder, Fmi::Three, logger)
}

/// This FMU offers Model Exchange and Co-Simulation only.
#[no_mangle]
pub extern "C" fn fmi3InstantiateScheduledExecution() -> *mut c_void {
    std::ptr::null_mut()
}

/// # Safety
/// `p` is an instance of this library, freed once.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(p: *mut c_void) {
    free(p)
}

/// # Safety
/// As [`fmi3FreeInstance`], not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    p: *mut c_void,
    _on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    p: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start: f64,
    _stop_defined: bool,
    _stop: f64,
) -> c_int {
    set_start(p, start)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(p: *mut c_void) -> c_int {
    exit_initialization(p)
}

/// Step mode needs nothing: the FMU has no events.
///
/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(p: *mut c_void) -> c_int {
    reset(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`]; `vr` holds `n` elements and `values` `n_values` (scalars: n).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    p: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    match instance(p) {
        Some(i) if n_values == n => get_reals(i, vr, n, values),
        Some(i) => {
            i.log(
                ERROR,
                "fmi3GetFloat64: every variable of this FMU is a scalar",
            );
            ERROR
        }
        None => ERROR,
    }
}

/// # Safety
/// As [`fmi3GetFloat64`].
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    p: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    match instance(p) {
        Some(i) if n_values == n => set_reals(i, vr, n, values),
        Some(i) => {
            i.log(
                ERROR,
                "fmi3SetFloat64: every variable of this FMU is a scalar",
            );
            ERROR
        }
        None => ERROR,
    }
}

/// # Safety
/// As [`fmi3SetDebugLogging`]; the out-pointers point to their values.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    p: *mut c_void,
    _time: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    let Some(i) = instance(p) else { return ERROR };
    let result = i.car.step(h);
    *event_handling_needed = false;
    *terminate = false;
    *early_return = false;
    *last_successful_time = i.car.time();
    i.status(result)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// The model has no discrete states and no events: nothing changes, no event is due.
///
/// # Safety
/// As [`fmi3SetDebugLogging`]; the out-pointers point to their values.
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    p: *mut c_void,
    update_needed: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> c_int {
    *update_needed = false;
    *terminate = false;
    *nominals_changed = false;
    *values_changed = false;
    *next_event_time_defined = false;
    *next_event_time = 0.0;
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3SetDebugLogging`].
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(p: *mut c_void) -> c_int {
    nothing_to_do(p)
}

/// No step event: the model has no events.
///
/// # Safety
/// As [`fmi3SetDebugLogging`]; the out-pointers point to booleans.
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    p: *mut c_void,
    _no_set_prior: bool,
    enter_event_mode: *mut bool,
    terminate: *mut bool,
) -> c_int {
    *enter_event_mode = false;
    *terminate = false;
    nothing_to_do(p)
}

state_functions!(
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetEventIndicators,
);

/// # Safety
/// As [`fmi3SetDebugLogging`]; `n` points to a size.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(p: *mut c_void, n: *mut usize) -> c_int {
    *n = NX;
    nothing_to_do(p)
}

/// # Safety
/// As [`fmi3GetNumberOfContinuousStates`].
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(p: *mut c_void, n: *mut usize) -> c_int {
    *n = 0;
    nothing_to_do(p)
}

no_variables!(
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetInt32,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetBoolean,
    fmi3GetString,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetInt32,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetBoolean,
    fmi3SetString,
    fmi3SetBinary,
    fmi3SetClock,
);

unsupported!(
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);
