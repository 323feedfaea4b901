//! The shared library of the FMUs `twincar export fmu` writes: the FMI 2.0 and FMI 3.0
//! Co-Simulation and Model Exchange C interface over [`twincar::export::Car`], which holds the
//! model. Each function here only checks its arguments, converts them and logs what the model
//! refuses through the importer's logger. The two versions' functions have distinct names, so one
//! library serves both. A function the FMU does not offer (FMU states, directional derivatives)
//! returns an error status and logs that it is not supported. The model has no events: the event
//! mode's calls have nothing to do and report no event.

#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use twincar::export::{self, Car, CarError, Fmi};
use twincar::model::NX;
use twincar::Vehicle;

/// FMI status codes, the same numbers in both versions.
const OK: c_int = 0;
const ERROR: c_int = 3;

type Fmi2Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct Fmi2Callbacks {
    logger: Option<Fmi2Logger>,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

type Fmi3Logger = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

enum Logger {
    Fmi2(Option<Fmi2Logger>, *mut c_void),
    Fmi3(Option<Fmi3Logger>, *mut c_void),
}

/// One instance: the model, the vehicle it started from (for reset) and the importer's logger.
struct Instance {
    car: Car,
    vehicle: Vehicle,
    name: CString,
    logger: Logger,
    start_time: f64,
}

impl Logger {
    /// Passes `message` to the importer's logger (errors only: FMI leaves the rest to the
    /// debug-logging switch, and this FMU has nothing else to say).
    fn log(&self, instance: &CStr, status: c_int, message: &str) {
        let text = CString::new(message.replace('\0', " ")).expect("no NUL left");
        let category = c"logStatusError";
        // SAFETY: the importer gave these callbacks for the instance's lifetime; the strings
        // live until the call returns. The FMI 2.0 logger formats its message: "%s" keeps a `%`
        // in ours literal.
        unsafe {
            match *self {
                Logger::Fmi2(Some(f), env) => f(
                    env,
                    instance.as_ptr(),
                    status,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    text.as_ptr(),
                ),
                Logger::Fmi3(Some(f), env) => f(env, status, category.as_ptr(), text.as_ptr()),
                _ => {}
            }
        }
    }
}

impl Instance {
    fn log(&self, status: c_int, message: &str) {
        self.logger.log(&self.name, status, message);
    }

    /// The status of a model call, logging a refusal.
    fn status(&self, result: Result<(), CarError>) -> c_int {
        match result {
            Ok(()) => OK,
            Err(e) => {
                self.log(ERROR, &e.to_string());
                ERROR
            }
        }
    }
}

/// The instance behind an FMI pointer.
///
/// # Safety
/// `p` is null or a pointer an instantiate function of this library returned and that has not
/// been freed.
unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    (p as *mut Instance).as_mut()
}

/// A C string argument as text ("" for null).
///
/// # Safety
/// `s` is null or a NUL-terminated string.
unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        CStr::from_ptr(s).to_string_lossy().into_owned()
    }
}

/// The folder of FMI 2.0's `fmuResourceLocation`, a file URI (`file:///…`, `file:/…`).
fn resource_folder(uri: &str) -> PathBuf {
    let path = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let bytes = path.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                decoded.push(b);
                i += 3;
            }
            (b, _) => {
                decoded.push(b);
                i += 1;
            }
        }
    }
    PathBuf::from(String::from_utf8_lossy(&decoded).into_owned())
}

/// A new instance of the FMU whose resources are in `resources`, if its token is `token`;
/// otherwise null, the reason logged.
fn instantiate(
    name: String,
    token: &str,
    resources: PathBuf,
    fmi: Fmi,
    logger: Logger,
) -> *mut c_void {
    let name = CString::new(name.replace('\0', " ")).expect("no NUL left");
    let file = resources.join(export::VEHICLE_RESOURCE);
    let loaded = std::fs::read_to_string(&file)
        .map_err(|e| format!("{}: {e}", file.display()))
        .and_then(|text| {
            let own = export::token(&text, fmi);
            if own != token {
                return Err(format!(
                    "the instantiation token {token} is not this FMU's ({own}): the model \
                     description and the library come from different exports"
                ));
            }
            Vehicle::from_toml(&text, &file).map_err(|e| e.to_string())
        });
    match loaded {
        Ok(vehicle) => Box::into_raw(Box::new(Instance {
            car: Car::new(vehicle.clone()),
            vehicle,
            name,
            logger,
            start_time: 0.0,
        })) as *mut c_void,
        Err(message) => {
            logger.log(&name, ERROR, &message);
            std::ptr::null_mut()
        }
    }
}

/// Gets `n` values into `values`.
///
/// # Safety
/// `vr` and `values` point to `n` elements each (or `n` is 0).
unsafe fn get_reals(i: &Instance, vr: *const u32, n: usize, values: *mut f64) -> c_int {
    if n == 0 {
        return OK;
    }
    let (vr, values) = (
        std::slice::from_raw_parts(vr, n),
        std::slice::from_raw_parts_mut(values, n),
    );
    i.status(i.car.get(vr, values))
}

/// Sets `n` values.
///
/// # Safety
/// As [`get_reals`].
unsafe fn set_reals(i: &mut Instance, vr: *const u32, n: usize, values: *const f64) -> c_int {
    for k in 0..n {
        let result = i.car.set(*vr.add(k), *values.add(k));
        if result.is_err() {
            return i.status(result);
        }
    }
    OK
}

/// The bodies both versions share, one each.
///
/// # Safety
/// `p` is null or a live instance of this library (freed once, by [`free`]).
unsafe fn free(p: *mut c_void) {
    if !p.is_null() {
        drop(Box::from_raw(p as *mut Instance));
    }
}

/// A call with nothing to do: OK for an instance.
///
/// # Safety
/// As [`free`].
unsafe fn nothing_to_do(p: *mut c_void) -> c_int {
    if instance(p).is_some() {
        OK
    } else {
        ERROR
    }
}

/// Records the start time (setup or initialisation).
///
/// # Safety
/// As [`free`].
unsafe fn set_start(p: *mut c_void, start: f64) -> c_int {
    match instance(p) {
        Some(i) => {
            i.start_time = start;
            OK
        }
        None => ERROR,
    }
}

/// Ends initialisation: the model is built.
///
/// # Safety
/// As [`free`].
unsafe fn exit_initialization(p: *mut c_void) -> c_int {
    match instance(p) {
        Some(i) => {
            let result = i.car.start(i.start_time);
            i.status(result)
        }
        None => ERROR,
    }
}

/// Sets the time (Model Exchange).
///
/// # Safety
/// As [`free`].
unsafe fn set_time(p: *mut c_void, time: f64) -> c_int {
    match instance(p) {
        Some(i) => {
            let result = i.car.set_time(time);
            i.status(result)
        }
        None => ERROR,
    }
}

/// The model's n-vectors an integrator reads: the states, their derivatives, their nominals.
#[derive(Clone, Copy)]
enum Vector {
    States,
    Derivatives,
    Nominals,
}

/// Copies one of the n-vectors into `values`, `n` being the FMU's number of states (or, for
/// event indicators, which this FMU has none of, zero).
///
/// # Safety
/// As [`free`]; `values` holds `n` elements.
unsafe fn get_vector(p: *mut c_void, what: Vector, values: *mut f64, n: usize) -> c_int {
    let Some(i) = instance(p) else { return ERROR };
    let x = match what {
        Vector::States => Ok(i.car.states()),
        Vector::Derivatives => i.car.derivatives(),
        // FMI's default nominal: the states are metres, radians and their rates, and a ride's
        // deviations are far below 1, so an importer's tolerance on them is its own choice.
        Vector::Nominals => Ok([1.0; NX]),
    };
    let result = x.and_then(|x| {
        if n != NX {
            return Err(CarError::States(n));
        }
        std::slice::from_raw_parts_mut(values, n).copy_from_slice(&x);
        Ok(())
    });
    i.status(result)
}

/// Sets the continuous states.
///
/// # Safety
/// As [`free`]; `values` holds `n` elements.
unsafe fn set_states(p: *mut c_void, values: *const f64, n: usize) -> c_int {
    let Some(i) = instance(p) else { return ERROR };
    let x = if n == 0 {
        &[][..]
    } else {
        std::slice::from_raw_parts(values, n)
    };
    let result = i.car.set_states(x);
    i.status(result)
}

/// The event indicators: the FMU has none, so only an empty request is fine.
///
/// # Safety
/// As [`free`].
unsafe fn no_event_indicators(p: *mut c_void, n: usize) -> c_int {
    match (instance(p), n) {
        (Some(_), 0) => OK,
        (Some(i), _) => {
            i.log(
                ERROR,
                &format!("{n} event indicators asked for: this FMU has none"),
            );
            ERROR
        }
        (None, _) => ERROR,
    }
}

/// Back to the state after instantiation.
///
/// # Safety
/// As [`free`].
unsafe fn reset(p: *mut c_void) -> c_int {
    match instance(p) {
        Some(i) => {
            i.car = Car::new(i.vehicle.clone());
            i.start_time = 0.0;
            OK
        }
        None => ERROR,
    }
}

/// Declares functions of the interface this FMU does not offer: each logs so and returns an
/// error status (FMI gives them the instance first, or none for a null-returning instantiate).
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(p: *mut c_void) -> c_int {
            if let Some(i) = instance(p) {
                i.log(ERROR, concat!(stringify!($name), " is not supported by this FMU"));
            }
            ERROR
        }
    )*};
}

/// Declares getters and setters of variable types the FMU has none of: fine for no variable.
macro_rules! no_variables {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(p: *mut c_void, _vr: *const u32, n: usize) -> c_int {
            match (instance(p), n) {
                (Some(_), 0) => OK,
                (Some(i), _) => {
                    i.log(ERROR, concat!(stringify!($name), ": this FMU has no variable of the type"));
                    ERROR
                }
                (None, _) => ERROR,
            }
        }
    )*};
}

/// Declares one version's Model Exchange functions of time, states and event indicators, whose
/// C signatures FMI 2.0 and 3.0 share: set the time, set and get the states, get their
/// derivatives and nominals, get the (no) event indicators.
macro_rules! state_functions {
    ($set_time:ident, $set:ident, $get:ident, $derivatives:ident, $nominals:ident, $indicators:ident,) => {
        /// # Safety
        /// `p` is a live instance of this library.
        #[no_mangle]
        pub unsafe extern "C" fn $set_time(p: *mut c_void, time: f64) -> c_int {
            set_time(p, time)
        }

        /// # Safety
        /// As the time's setter; `x` holds `n` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $set(p: *mut c_void, x: *const f64, n: usize) -> c_int {
            set_states(p, x, n)
        }

        /// # Safety
        /// As the states' setter, `x` writable.
        #[no_mangle]
        pub unsafe extern "C" fn $get(p: *mut c_void, x: *mut f64, n: usize) -> c_int {
            get_vector(p, Vector::States, x, n)
        }

        /// # Safety
        /// As the states' getter.
        #[no_mangle]
        pub unsafe extern "C" fn $derivatives(p: *mut c_void, dx: *mut f64, n: usize) -> c_int {
            get_vector(p, Vector::Derivatives, dx, n)
        }

        /// # Safety
        /// As the states' getter.
        #[no_mangle]
        pub unsafe extern "C" fn $nominals(p: *mut c_void, x: *mut f64, n: usize) -> c_int {
            get_vector(p, Vector::Nominals, x, n)
        }

        /// # Safety
        /// As the time's setter.
        #[no_mangle]
        pub unsafe extern "C" fn $indicators(p: *mut c_void, _z: *mut f64, n: usize) -> c_int {
            no_event_indicators(p, n)
        }
    };
}

pub mod fmi2;
pub mod fmi3;
