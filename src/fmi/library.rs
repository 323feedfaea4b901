//! An FMU's binary loaded and one instance of it, behind one [`Instance`] for FMI 2.0 and 3.0:
//! the few functions twincar calls, looked up by name (`dlopen`/`dlsym`), each call's status
//! turned into an [`FmiError`] naming the function and the time. The FMU's log messages go to
//! standard error as they come (the FMU worker's standard error is what a failed build quotes).
//!
//! This runs the FMU's native code: callers run it in the FMU worker process
//! (`engine::fmu`), so a crash or an endless step is that process's end, not twincar's.

use super::description::{Description, Interface, Kind, Version};
use super::FmiError;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;

/// What an instance of either FMI version does for twincar's run loops.
pub trait Instance {
    /// Initialisation mode entered at `start` s (FMI 2.0: setup experiment and enter).
    fn enter_initialisation(&mut self, start: f64) -> Result<(), FmiError>;
    /// Initialisation mode left.
    fn exit_initialisation(&mut self) -> Result<(), FmiError>;
    /// Real (`Float64`) values set.
    fn set(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError>;
    /// Real (`Float64`) values read.
    fn get(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError>;
    /// FMI 2.0 CS: first derivatives of real inputs for the coming step.
    fn set_input_derivatives(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError>;
    /// CS: one communication step from `t` of length `h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError>;
    /// ME: the model's time.
    fn set_time(&mut self, t: f64) -> Result<(), FmiError>;
    /// ME: the continuous states.
    fn set_states(&mut self, x: &[f64]) -> Result<(), FmiError>;
    /// ME: the continuous states.
    fn get_states(&mut self, x: &mut [f64]) -> Result<(), FmiError>;
    /// ME: the states' derivatives.
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError>;
    /// ME: the event indicators.
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmiError>;
    /// ME: an integrator step completed; whether the FMU asks for event mode (step event) or
    /// to terminate.
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmiError>;
    /// ME: event mode entered.
    fn enter_event_mode(&mut self) -> Result<(), FmiError>;
    /// ME: one event iteration; (iterate again, terminate, next time event if any).
    fn update_discrete_states(&mut self) -> Result<(bool, bool, Option<f64>), FmiError>;
    /// ME: continuous-time mode entered.
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmiError>;
    /// ME, FMI 3.0: the number of event indicators (FMI 2.0 declares it in the description).
    fn event_indicator_count(&mut self, declared: usize) -> Result<usize, FmiError>;
}

/// A loaded shared library, closed on drop.
struct Library {
    handle: *mut c_void,
    file: String,
}

impl Library {
    fn open(path: &Path) -> Result<Library, FmiError> {
        let file = path.display().to_string();
        let c = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| FmiError::Load {
            file: file.clone(),
            cause: "the path holds a NUL byte".into(),
        })?;
        // SAFETY: dlopen with a NUL-terminated path; a null handle is checked.
        let handle = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            return Err(FmiError::Load {
                file,
                cause: dlerror(),
            });
        }
        Ok(Library { handle, file })
    }

    /// The function `name`, typed `F` (a function pointer type the caller states).
    fn symbol<F: Copy>(&self, name: &str) -> Result<F, FmiError> {
        let c = CString::new(name).expect("FMI names hold no NUL");
        // SAFETY: dlsym on a live handle; a null result is checked.
        let p = unsafe { libc::dlsym(self.handle, c.as_ptr()) };
        if p.is_null() {
            return Err(FmiError::Load {
                file: self.file.clone(),
                cause: format!("the binary has no function `{name}`"),
            });
        }
        assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
        // SAFETY: F is a function pointer type of the FMI signature `name` has.
        Ok(unsafe { std::mem::transmute_copy(&p) })
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        // SAFETY: the handle came from dlopen; every instance using it is already freed.
        unsafe { libc::dlclose(self.handle) };
    }
}

fn dlerror() -> String {
    // SAFETY: dlerror returns null or a NUL-terminated message.
    unsafe {
        let e = libc::dlerror();
        if e.is_null() {
            "unknown dlopen error".into()
        } else {
            CStr::from_ptr(e).to_string_lossy().into_owned()
        }
    }
}

/// The name of an FMI status (the same numbering in 2.0 and 3.0 up to Fatal).
fn status_name(version: Version, status: c_int) -> String {
    let names = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"];
    let prefix = match version {
        Version::Fmi2 => "fmi2",
        Version::Fmi3 => "fmi3",
    };
    match names.get(status as usize) {
        Some(n) => format!("{prefix}{n}"),
        None => format!("status {status}"),
    }
}

/// Called by the loggers with the formatted message: written to standard error at once, so
/// that a failing run's last lines are the FMU's own words.
#[no_mangle]
extern "C" fn twincar_fmi_log(
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let level = ["ok", "warning", "discard", "error", "fatal", "pending"]
        .get(status as usize)
        .copied()
        .unwrap_or("?");
    eprintln!(
        "FMU {} [{level}] {}: {}",
        text(instance),
        text(category),
        text(message)
    );
}

extern "C" {
    /// The variadic FMI 2.0 logger of `logger.c`.
    fn twincar_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
}

/// The FMI 3.0 logger: the message is already formatted.
extern "C" fn fmi3_logger(
    _env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    twincar_fmi_log(c"fmi3".as_ptr(), status, category, message);
}

/// A function's status checked: anything past Warning fails with the function's name and time.
fn check(version: Version, function: &str, t: f64, status: c_int) -> Result<(), FmiError> {
    if status <= 1 {
        Ok(())
    } else {
        Err(FmiError::Status {
            function: function.to_string(),
            time: t,
            status: status_name(version, status),
        })
    }
}

/// Loads the binary of `interface` at `library` and instantiates it.
pub fn instantiate(
    description: &Description,
    interface: &Interface,
    library: &Path,
    resources: &Path,
) -> Result<Box<dyn Instance>, FmiError> {
    let lib = Library::open(library)?;
    match description.version {
        Version::Fmi2 => Ok(Box::new(Fmi2::new(lib, description, interface, resources)?)),
        Version::Fmi3 => Ok(Box::new(Fmi3::new(lib, description, interface, resources)?)),
    }
}

fn file_uri(dir: &Path) -> String {
    format!("file://{}/", dir.display())
}

// ---------------------------------------------------------------------------------------------
// FMI 2.0

type C2 = *mut c_void;

#[repr(C)]
struct Callbacks2 {
    logger: *const c_void,
    allocate: extern "C" fn(usize, usize) -> *mut c_void,
    free: extern "C" fn(*mut c_void),
    step_finished: *const c_void,
    env: *mut c_void,
}

extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc as FMI 2.0's allocateMemory asks (zeroed).
    unsafe { libc::calloc(n, size) }
}

extern "C" fn free(p: *mut c_void) {
    // SAFETY: p came from `allocate` (or is null).
    unsafe { libc::free(p) }
}

#[repr(C)]
#[derive(Default)]
struct EventInfo2 {
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}

struct Fmi2 {
    c: C2,
    t: f64,
    free_instance: extern "C" fn(C2),
    setup: extern "C" fn(C2, c_int, f64, f64, c_int, f64) -> c_int,
    enter_init: extern "C" fn(C2) -> c_int,
    exit_init: extern "C" fn(C2) -> c_int,
    terminate: extern "C" fn(C2) -> c_int,
    set_real: extern "C" fn(C2, *const u32, usize, *const f64) -> c_int,
    get_real: extern "C" fn(C2, *const u32, usize, *mut f64) -> c_int,
    cs: Option<Cs2>,
    me: Option<Me2>,
    /// The derivatives' orders `fmi2SetRealInputDerivatives` takes, all 1.
    order: Vec<c_int>,
    _callbacks: Box<Callbacks2>,
    _lib: Library,
}

struct Cs2 {
    set_input_derivatives:
        Option<extern "C" fn(C2, *const u32, usize, *const c_int, *const f64) -> c_int>,
    do_step: extern "C" fn(C2, f64, f64, c_int) -> c_int,
}

struct Me2 {
    set_time: extern "C" fn(C2, f64) -> c_int,
    set_states: extern "C" fn(C2, *const f64, usize) -> c_int,
    get_states: extern "C" fn(C2, *mut f64, usize) -> c_int,
    get_derivatives: extern "C" fn(C2, *mut f64, usize) -> c_int,
    get_event_indicators: extern "C" fn(C2, *mut f64, usize) -> c_int,
    completed: extern "C" fn(C2, c_int, *mut c_int, *mut c_int) -> c_int,
    enter_event_mode: extern "C" fn(C2) -> c_int,
    new_discrete_states: extern "C" fn(C2, *mut EventInfo2) -> c_int,
    enter_continuous: extern "C" fn(C2) -> c_int,
}

impl Fmi2 {
    fn new(
        lib: Library,
        d: &Description,
        interface: &Interface,
        resources: &Path,
    ) -> Result<Fmi2, FmiError> {
        type Instantiate = extern "C" fn(
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const Callbacks2,
            c_int,
            c_int,
        ) -> C2;
        let instantiate: Instantiate = lib.symbol("fmi2Instantiate")?;
        let callbacks = Box::new(Callbacks2 {
            logger: twincar_fmi2_logger as *const c_void,
            allocate,
            free,
            step_finished: std::ptr::null(),
            env: std::ptr::null_mut(),
        });
        let name = CString::new(d.model_name.as_str()).unwrap_or_default();
        let guid = CString::new(d.token.as_str()).unwrap_or_default();
        let uri = CString::new(file_uri(resources)).unwrap_or_default();
        let kind = match interface.kind {
            Kind::Me => 0,
            Kind::Cs => 1,
        };
        let cs = match interface.kind {
            Kind::Cs => Some(Cs2 {
                set_input_derivatives: lib.symbol("fmi2SetRealInputDerivatives").ok(),
                do_step: lib.symbol("fmi2DoStep")?,
            }),
            Kind::Me => None,
        };
        let me = match interface.kind {
            Kind::Me => Some(Me2 {
                set_time: lib.symbol("fmi2SetTime")?,
                set_states: lib.symbol("fmi2SetContinuousStates")?,
                get_states: lib.symbol("fmi2GetContinuousStates")?,
                get_derivatives: lib.symbol("fmi2GetDerivatives")?,
                get_event_indicators: lib.symbol("fmi2GetEventIndicators")?,
                completed: lib.symbol("fmi2CompletedIntegratorStep")?,
                enter_event_mode: lib.symbol("fmi2EnterEventMode")?,
                new_discrete_states: lib.symbol("fmi2NewDiscreteStates")?,
                enter_continuous: lib.symbol("fmi2EnterContinuousTimeMode")?,
            }),
            Kind::Cs => None,
        };
        let mut out = Fmi2 {
            c: std::ptr::null_mut(),
            t: 0.0,
            free_instance: lib.symbol("fmi2FreeInstance")?,
            setup: lib.symbol("fmi2SetupExperiment")?,
            enter_init: lib.symbol("fmi2EnterInitializationMode")?,
            exit_init: lib.symbol("fmi2ExitInitializationMode")?,
            terminate: lib.symbol("fmi2Terminate")?,
            set_real: lib.symbol("fmi2SetReal")?,
            get_real: lib.symbol("fmi2GetReal")?,
            cs,
            me,
            order: Vec::new(),
            _callbacks: callbacks,
            _lib: lib,
        };
        let c = instantiate(
            name.as_ptr(),
            kind,
            guid.as_ptr(),
            uri.as_ptr(),
            &*out._callbacks,
            0,
            1,
        );
        if c.is_null() {
            return Err(FmiError::Status {
                function: "fmi2Instantiate".into(),
                time: 0.0,
                status: "a null instance".into(),
            });
        }
        out.c = c;
        Ok(out)
    }

    fn ok(&self, function: &str, status: c_int) -> Result<(), FmiError> {
        check(Version::Fmi2, function, self.t, status)
    }

    fn me(&self) -> &Me2 {
        self.me.as_ref().expect("a Model Exchange instance")
    }
}

impl Drop for Fmi2 {
    fn drop(&mut self) {
        if !self.c.is_null() {
            (self.terminate)(self.c);
            (self.free_instance)(self.c);
        }
    }
}

impl Instance for Fmi2 {
    fn enter_initialisation(&mut self, start: f64) -> Result<(), FmiError> {
        self.t = start;
        self.ok(
            "fmi2SetupExperiment",
            (self.setup)(self.c, 0, 0.0, start, 0, 0.0),
        )?;
        self.ok("fmi2EnterInitializationMode", (self.enter_init)(self.c))
    }
    fn exit_initialisation(&mut self) -> Result<(), FmiError> {
        self.ok("fmi2ExitInitializationMode", (self.exit_init)(self.c))
    }
    fn set(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let s = (self.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr());
        self.ok("fmi2SetReal", s)
    }
    fn get(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.get_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr());
        self.ok("fmi2GetReal", s)
    }
    fn set_input_derivatives(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let f = self
            .cs
            .as_ref()
            .and_then(|cs| cs.set_input_derivatives)
            .ok_or_else(|| FmiError::Load {
                file: self._lib.file.clone(),
                cause: "canInterpolateInputs is declared but there is no \
                        fmi2SetRealInputDerivatives"
                    .into(),
            })?;
        // Every derivative is the first: one array kept for the instance, not one a step.
        self.order.resize(vrs.len(), 1);
        let s = f(
            self.c,
            vrs.as_ptr(),
            vrs.len(),
            self.order.as_ptr(),
            values.as_ptr(),
        );
        self.ok("fmi2SetRealInputDerivatives", s)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        self.t = t;
        let cs = self.cs.as_ref().expect("a Co-Simulation instance");
        let s = (cs.do_step)(self.c, t, h, 1);
        self.ok("fmi2DoStep", s)
    }
    fn set_time(&mut self, t: f64) -> Result<(), FmiError> {
        self.t = t;
        self.ok("fmi2SetTime", (self.me().set_time)(self.c, t))
    }
    fn set_states(&mut self, x: &[f64]) -> Result<(), FmiError> {
        let s = (self.me().set_states)(self.c, x.as_ptr(), x.len());
        self.ok("fmi2SetContinuousStates", s)
    }
    fn get_states(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_states)(self.c, x.as_mut_ptr(), x.len());
        self.ok("fmi2GetContinuousStates", s)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_derivatives)(self.c, dx.as_mut_ptr(), dx.len());
        self.ok("fmi2GetDerivatives", s)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_event_indicators)(self.c, z.as_mut_ptr(), z.len());
        self.ok("fmi2GetEventIndicators", s)
    }
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmiError> {
        let (mut event, mut terminate) = (0, 0);
        let s = (self.me().completed)(self.c, 1, &mut event, &mut terminate);
        self.ok("fmi2CompletedIntegratorStep", s)?;
        Ok((event != 0, terminate != 0))
    }
    fn enter_event_mode(&mut self) -> Result<(), FmiError> {
        self.ok("fmi2EnterEventMode", (self.me().enter_event_mode)(self.c))
    }
    fn update_discrete_states(&mut self) -> Result<(bool, bool, Option<f64>), FmiError> {
        let mut info = EventInfo2::default();
        let s = (self.me().new_discrete_states)(self.c, &mut info);
        self.ok("fmi2NewDiscreteStates", s)?;
        let next = (info.next_event_time_defined != 0).then_some(info.next_event_time);
        Ok((
            info.new_discrete_states_needed != 0,
            info.terminate_simulation != 0,
            next,
        ))
    }
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmiError> {
        self.ok(
            "fmi2EnterContinuousTimeMode",
            (self.me().enter_continuous)(self.c),
        )
    }
    fn event_indicator_count(&mut self, declared: usize) -> Result<usize, FmiError> {
        Ok(declared)
    }
}

// ---------------------------------------------------------------------------------------------
// FMI 3.0

type C3 = *mut c_void;
type B3 = bool;

struct Fmi3 {
    c: C3,
    t: f64,
    free_instance: extern "C" fn(C3),
    enter_init: extern "C" fn(C3, B3, f64, f64, B3, f64) -> c_int,
    exit_init: extern "C" fn(C3) -> c_int,
    terminate: extern "C" fn(C3) -> c_int,
    set_f64: extern "C" fn(C3, *const u32, usize, *const f64, usize) -> c_int,
    get_f64: extern "C" fn(C3, *const u32, usize, *mut f64, usize) -> c_int,
    do_step: Option<extern "C" fn(C3, f64, f64, B3, *mut B3, *mut B3, *mut B3, *mut f64) -> c_int>,
    me: Option<Me3>,
    _lib: Library,
}

struct Me3 {
    set_time: extern "C" fn(C3, f64) -> c_int,
    set_states: extern "C" fn(C3, *const f64, usize) -> c_int,
    get_states: extern "C" fn(C3, *mut f64, usize) -> c_int,
    get_derivatives: extern "C" fn(C3, *mut f64, usize) -> c_int,
    get_event_indicators: extern "C" fn(C3, *mut f64, usize) -> c_int,
    event_indicator_count: extern "C" fn(C3, *mut usize) -> c_int,
    completed: extern "C" fn(C3, B3, *mut B3, *mut B3) -> c_int,
    enter_event_mode: extern "C" fn(C3) -> c_int,
    update_discrete:
        extern "C" fn(C3, *mut B3, *mut B3, *mut B3, *mut B3, *mut B3, *mut f64) -> c_int,
    enter_continuous: extern "C" fn(C3) -> c_int,
}

impl Fmi3 {
    fn new(
        lib: Library,
        d: &Description,
        interface: &Interface,
        resources: &Path,
    ) -> Result<Fmi3, FmiError> {
        type Logger = extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
        let name = CString::new(d.model_name.as_str()).unwrap_or_default();
        let token = CString::new(d.token.as_str()).unwrap_or_default();
        let path = CString::new(format!("{}/", resources.display())).unwrap_or_default();
        let logger: Logger = fmi3_logger;
        let (c, function) = match interface.kind {
            Kind::Cs => {
                type Instantiate = extern "C" fn(
                    *const c_char,
                    *const c_char,
                    *const c_char,
                    B3,
                    B3,
                    B3,
                    B3,
                    *const u32,
                    usize,
                    *mut c_void,
                    Logger,
                    *const c_void,
                ) -> C3;
                let f: Instantiate = lib.symbol("fmi3InstantiateCoSimulation")?;
                let c = f(
                    name.as_ptr(),
                    token.as_ptr(),
                    path.as_ptr(),
                    false,
                    true,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    std::ptr::null_mut(),
                    logger,
                    std::ptr::null(),
                );
                (c, "fmi3InstantiateCoSimulation")
            }
            Kind::Me => {
                type Instantiate = extern "C" fn(
                    *const c_char,
                    *const c_char,
                    *const c_char,
                    B3,
                    B3,
                    *mut c_void,
                    Logger,
                ) -> C3;
                let f: Instantiate = lib.symbol("fmi3InstantiateModelExchange")?;
                let c = f(
                    name.as_ptr(),
                    token.as_ptr(),
                    path.as_ptr(),
                    false,
                    true,
                    std::ptr::null_mut(),
                    logger,
                );
                (c, "fmi3InstantiateModelExchange")
            }
        };
        let me = match interface.kind {
            Kind::Me => Some(Me3 {
                set_time: lib.symbol("fmi3SetTime")?,
                set_states: lib.symbol("fmi3SetContinuousStates")?,
                get_states: lib.symbol("fmi3GetContinuousStates")?,
                get_derivatives: lib.symbol("fmi3GetContinuousStateDerivatives")?,
                get_event_indicators: lib.symbol("fmi3GetEventIndicators")?,
                event_indicator_count: lib.symbol("fmi3GetNumberOfEventIndicators")?,
                completed: lib.symbol("fmi3CompletedIntegratorStep")?,
                enter_event_mode: lib.symbol("fmi3EnterEventMode")?,
                update_discrete: lib.symbol("fmi3UpdateDiscreteStates")?,
                enter_continuous: lib.symbol("fmi3EnterContinuousTimeMode")?,
            }),
            Kind::Cs => None,
        };
        let out = Fmi3 {
            c,
            t: 0.0,
            free_instance: lib.symbol("fmi3FreeInstance")?,
            enter_init: lib.symbol("fmi3EnterInitializationMode")?,
            exit_init: lib.symbol("fmi3ExitInitializationMode")?,
            terminate: lib.symbol("fmi3Terminate")?,
            set_f64: lib.symbol("fmi3SetFloat64")?,
            get_f64: lib.symbol("fmi3GetFloat64")?,
            do_step: match interface.kind {
                Kind::Cs => Some(lib.symbol("fmi3DoStep")?),
                Kind::Me => None,
            },
            me,
            _lib: lib,
        };
        if c.is_null() {
            return Err(FmiError::Status {
                function: function.into(),
                time: 0.0,
                status: "a null instance".into(),
            });
        }
        Ok(out)
    }

    fn ok(&self, function: &str, status: c_int) -> Result<(), FmiError> {
        check(Version::Fmi3, function, self.t, status)
    }

    fn me(&self) -> &Me3 {
        self.me.as_ref().expect("a Model Exchange instance")
    }
}

impl Drop for Fmi3 {
    fn drop(&mut self) {
        if !self.c.is_null() {
            (self.terminate)(self.c);
            (self.free_instance)(self.c);
        }
    }
}

impl Instance for Fmi3 {
    fn enter_initialisation(&mut self, start: f64) -> Result<(), FmiError> {
        self.t = start;
        let s = (self.enter_init)(self.c, false, 0.0, start, false, 0.0);
        self.ok("fmi3EnterInitializationMode", s)
    }
    fn exit_initialisation(&mut self) -> Result<(), FmiError> {
        self.ok("fmi3ExitInitializationMode", (self.exit_init)(self.c))
    }
    fn set(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let s = (self.set_f64)(
            self.c,
            vrs.as_ptr(),
            vrs.len(),
            values.as_ptr(),
            values.len(),
        );
        self.ok("fmi3SetFloat64", s)
    }
    fn get(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        let n = values.len();
        let s = (self.get_f64)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), n);
        self.ok("fmi3GetFloat64", s)
    }
    fn set_input_derivatives(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        // FMI 3.0 input derivatives are inputs of their own (declared `derivative` of the input).
        self.set(vrs, values)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        self.t = t;
        let f = self.do_step.expect("a Co-Simulation instance");
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
        let s = f(
            self.c,
            t,
            h,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        );
        self.ok("fmi3DoStep", s)?;
        if terminate || early {
            return Err(FmiError::Status {
                function: "fmi3DoStep".into(),
                time: t,
                status: format!(
                    "an early end at t = {last} s (terminateSimulation or earlyReturn)"
                ),
            });
        }
        Ok(())
    }
    fn set_time(&mut self, t: f64) -> Result<(), FmiError> {
        self.t = t;
        self.ok("fmi3SetTime", (self.me().set_time)(self.c, t))
    }
    fn set_states(&mut self, x: &[f64]) -> Result<(), FmiError> {
        let s = (self.me().set_states)(self.c, x.as_ptr(), x.len());
        self.ok("fmi3SetContinuousStates", s)
    }
    fn get_states(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_states)(self.c, x.as_mut_ptr(), x.len());
        self.ok("fmi3GetContinuousStates", s)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_derivatives)(self.c, dx.as_mut_ptr(), dx.len());
        self.ok("fmi3GetContinuousStateDerivatives", s)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmiError> {
        let s = (self.me().get_event_indicators)(self.c, z.as_mut_ptr(), z.len());
        self.ok("fmi3GetEventIndicators", s)
    }
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmiError> {
        let (mut event, mut terminate) = (false, false);
        let s = (self.me().completed)(self.c, true, &mut event, &mut terminate);
        self.ok("fmi3CompletedIntegratorStep", s)?;
        Ok((event, terminate))
    }
    fn enter_event_mode(&mut self) -> Result<(), FmiError> {
        self.ok("fmi3EnterEventMode", (self.me().enter_event_mode)(self.c))
    }
    fn update_discrete_states(&mut self) -> Result<(bool, bool, Option<f64>), FmiError> {
        let (mut again, mut terminate, mut nominals, mut values, mut defined) =
            (false, false, false, false, false);
        let mut next = 0.0;
        let s = (self.me().update_discrete)(
            self.c,
            &mut again,
            &mut terminate,
            &mut nominals,
            &mut values,
            &mut defined,
            &mut next,
        );
        self.ok("fmi3UpdateDiscreteStates", s)?;
        Ok((again, terminate, defined.then_some(next)))
    }
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmiError> {
        self.ok(
            "fmi3EnterContinuousTimeMode",
            (self.me().enter_continuous)(self.c),
        )
    }
    fn event_indicator_count(&mut self, _declared: usize) -> Result<usize, FmiError> {
        let mut n = 0usize;
        let s = (self.me().event_indicator_count)(self.c, &mut n);
        self.ok("fmi3GetNumberOfEventIndicators", s)?;
        Ok(n)
    }
}
