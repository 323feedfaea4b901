//! The FMI functions called as an importer calls them, on the sedan: Co-Simulation's exactness
//! for any partition of the run into communication steps, held and first-order-hold inputs;
//! Model Exchange's derivatives at closed-form states and integrated by the importer; and the
//! calls the FMU refuses.

use std::ffi::{c_int, c_void, CString};
use twincar::channels::{self, NAMES};
use twincar::export::{token, Fmi, VEHICLE_RESOURCE};
use twincar_car::fmi2::*;

const SEDAN: &str = include_str!("../../scenarios/vehicles/sedan.toml");
const OK: c_int = 0;
const ERROR: c_int = 3;
const HEIGHT_FL: u32 = 101;
const RATE_FL: u32 = 121;
const MODEL_EXCHANGE: c_int = 0;
const CO_SIMULATION: c_int = 1;
/// The 14 continuous states: q = [heave, roll, pitch, wheel_fl … wheel_rr], then q̇.
const NX: usize = 14;
/// body.mass: the second parameter (after gravity).
const BODY_MASS: u32 = 1002;

struct Fmu {
    p: *mut c_void,
    _resources: tempfile::TempDir,
}

impl Fmu {
    /// A Co-Simulation instance of the sedan's FMU; `guid` overrides its token.
    fn new(guid: Option<&str>) -> Option<Fmu> {
        Fmu::of_kind(guid, CO_SIMULATION)
    }

    /// A Model Exchange instance, initialised on a flat road and in continuous-time mode after
    /// the event iteration FMI 2.0 asks for (which has nothing to report: no event is due).
    fn exchange() -> Fmu {
        let fmu = Fmu::of_kind(None, MODEL_EXCHANGE).unwrap();
        fmu.start();
        let mut info = Fmi2EventInfo {
            new_discrete_states_needed: 1,
            terminate_simulation: 1,
            nominals_of_continuous_states_changed: 1,
            values_of_continuous_states_changed: 1,
            next_event_time_defined: 1,
            next_event_time: 1.0,
        };
        // SAFETY: a live instance and its event info.
        unsafe {
            assert_eq!(fmi2NewDiscreteStates(fmu.p, &mut info), OK);
            assert_eq!(fmi2EnterContinuousTimeMode(fmu.p), OK);
        }
        assert_eq!(info.new_discrete_states_needed, 0);
        assert_eq!(info.terminate_simulation, 0);
        assert_eq!(info.next_event_time_defined, 0);
        fmu
    }

    fn of_kind(guid: Option<&str>, kind: c_int) -> Option<Fmu> {
        let resources = tempfile::tempdir().unwrap();
        std::fs::write(resources.path().join(VEHICLE_RESOURCE), SEDAN).unwrap();
        let own = token(SEDAN, Fmi::Two);
        let guid = CString::new(guid.unwrap_or(&own)).unwrap();
        let uri = CString::new(format!("file://{}", resources.path().display())).unwrap();
        // SAFETY: valid strings; null callbacks mean no logger.
        let p = unsafe {
            fmi2Instantiate(
                c"car".as_ptr(),
                kind,
                guid.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        (!p.is_null()).then_some(Fmu {
            p,
            _resources: resources,
        })
    }

    fn start(&self) {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.p, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(self.p), OK);
            assert_eq!(fmi2ExitInitializationMode(self.p), OK);
        }
    }

    fn set(&self, vr: u32, value: f64) -> c_int {
        // SAFETY: one value reference, one value.
        unsafe { fmi2SetReal(self.p, &vr, 1, &value) }
    }

    fn slope(&self, vr: u32, value: f64) -> c_int {
        // SAFETY: one of each.
        unsafe { fmi2SetRealInputDerivatives(self.p, &vr, 1, &1, &value) }
    }

    fn step(&self, h: f64) {
        // SAFETY: a live instance.
        assert_eq!(unsafe { fmi2DoStep(self.p, 0.0, h, 1) }, OK);
    }

    fn set_states(&self, x: &[f64; NX]) -> c_int {
        // SAFETY: NX states.
        unsafe { fmi2SetContinuousStates(self.p, x.as_ptr(), NX) }
    }

    fn states(&self) -> [f64; NX] {
        let mut x = [f64::NAN; NX];
        // SAFETY: room for NX states.
        assert_eq!(
            unsafe { fmi2GetContinuousStates(self.p, x.as_mut_ptr(), NX) },
            OK
        );
        x
    }

    fn derivatives(&self) -> [f64; NX] {
        let mut dx = [f64::NAN; NX];
        // SAFETY: room for NX derivatives.
        assert_eq!(
            unsafe { fmi2GetDerivatives(self.p, dx.as_mut_ptr(), NX) },
            OK
        );
        dx
    }

    fn outputs(&self) -> Vec<f64> {
        let vrs: Vec<u32> = (1..=NAMES.len() as u32).collect();
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: as many values as references.
        let status = unsafe { fmi2GetReal(self.p, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        assert_eq!(status, OK);
        values
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { fmi2FreeInstance(self.p) }
    }
}

fn close(a: &[f64], b: &[f64], what: &str) {
    for (c, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * y.abs().max(1e-3),
            "{what}: {} {x} vs {y}",
            NAMES[c]
        );
    }
}

/// The recurrence is exact for the input it is given, so the state at 0.2 s does not depend on
/// how the importer splits the run: one step, ten, or steps of unequal length.
#[test]
fn the_state_does_not_depend_on_the_communication_steps() {
    for slope in [0.0, 0.05] {
        let at_end = |steps: &[f64]| {
            let fmu = Fmu::new(None).unwrap();
            fmu.start();
            // A 10 mm step under the front-left wheel, held or then rising at `slope` m/s.
            assert_eq!(fmu.set(HEIGHT_FL, 0.01), OK);
            for &h in steps {
                assert_eq!(fmu.slope(HEIGHT_FL, slope), OK);
                fmu.step(h);
            }
            fmu.outputs()
        };
        let one = at_end(&[0.2]);
        close(&at_end(&[0.02; 10]), &one, "ten steps");
        close(&at_end(&[0.05, 0.01, 0.04, 0.1]), &one, "unequal steps");
    }
}

/// Held for long enough, a raised road under one wheel leaves the car at rest on it: the body's
/// weight is carried as before, so the four tyre loads still sum to the static total.
#[test]
fn a_held_raised_road_comes_to_rest_with_the_weight_unchanged() {
    let fmu = Fmu::new(None).unwrap();
    fmu.start();
    let loads = |y: &[f64]| {
        twincar::Corner::ALL
            .map(|c| y[channels::tyre(c)])
            .iter()
            .sum::<f64>()
    };
    let before = loads(&fmu.outputs());
    assert_eq!(fmu.set(HEIGHT_FL, 0.01), OK);
    for _ in 0..100 {
        fmu.step(0.1);
    }
    let y = fmu.outputs();
    assert!(
        (loads(&y) - before).abs() < 1e-6 * before,
        "{} vs {before}",
        loads(&y)
    );
    assert!(
        y[channels::HEAVE_ACC].abs() < 1e-9,
        "still accelerating: {}",
        y[channels::HEAVE_ACC]
    );
    assert!(
        y[channels::wheel(twincar::Corner::FrontLeft)] > 0.0,
        "the wheel rode up the step"
    );
}

#[test]
fn another_exports_token_is_refused() {
    assert!(Fmu::new(Some("{00000000-0000-0000-0000-000000000000}")).is_none());
}

#[test]
fn a_parameter_is_fixed_once_the_run_has_started_and_checked_against_its_domain() {
    let fmu = Fmu::new(None).unwrap();
    assert_eq!(fmu.set(BODY_MASS, -5.0), OK);
    // SAFETY: a live instance; the bad mass is refused when the model is built.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.p), OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.p), ERROR);
    }
    let fmu = Fmu::new(None).unwrap();
    fmu.start();
    assert_eq!(fmu.set(BODY_MASS, 1300.0), ERROR);
    assert_eq!(
        fmu.slope(BODY_MASS, 1.0),
        ERROR,
        "only the heights have derivatives"
    );
}

/// The sedan, as its vehicle file describes it.
fn sedan() -> twincar::Vehicle {
    twincar::Vehicle::from_toml(SEDAN, "sedan.toml").unwrap()
}

/// The state of the car lifted rigidly by `front` under the front wheels and `rear` under the
/// rear ones, at rest: every spring and tyre as loaded as in static equilibrium.
fn rigid_lift(front: f64, rear: f64) -> [f64; NX] {
    let car = sedan();
    let (a, b) = (car.body.cg_to_front_axle, car.body.cg_to_rear_axle);
    let mut x = [0.0; NX];
    x[0] = (front * b + rear * a) / (a + b);
    // Positive pitch lowers the nose.
    x[2] = -(front - rear) / (a + b);
    x[3..7].copy_from_slice(&[front, front, rear, rear]);
    x
}

/// Model Exchange at closed-form states: at rest in static equilibrium the derivatives are
/// zero; on a road raised under the wheels with the car not yet moved, the only forces are the
/// tyres' k_t·h on the wheels, so each wheel accelerates at k_t h / m_u and nothing else does;
/// once the car is lifted rigidly onto that road (uniformly, or about the rear axle) every
/// spring carries its static load again and the derivatives vanish.
#[test]
fn model_exchange_derivatives_vanish_at_rest_and_are_the_tyre_force_on_a_raised_road() {
    let fmu = Fmu::exchange();
    assert_eq!(fmu.states(), [0.0; NX], "the car starts at rest");
    assert_eq!(fmu.derivatives(), [0.0; NX], "static equilibrium");
    let car = sedan();
    let h = 0.01;
    for vr in HEIGHT_FL..HEIGHT_FL + 4 {
        assert_eq!(fmu.set(vr, h), OK);
    }
    let dx = fmu.derivatives();
    for (j, v) in dx.iter().enumerate() {
        let want = match j {
            10..=13 => {
                let p = car.corner(twincar::Corner::ALL[j - 10]);
                p.tyre_stiffness * h / p.unsprung_mass
            }
            _ => 0.0,
        };
        assert!(
            (v - want).abs() <= 1e-12 * want.abs().max(1.0),
            "state {j}: {v} vs k_t h / m_u = {want}"
        );
    }
    for (front, rear) in [(h, h), (h, 0.0)] {
        for (k, vr) in (HEIGHT_FL..HEIGHT_FL + 4).enumerate() {
            assert_eq!(fmu.set(vr, if k < 2 { front } else { rear }), OK);
        }
        assert_eq!(fmu.set_states(&rigid_lift(front, rear)), OK);
        assert_eq!(fmu.states(), rigid_lift(front, rear));
        for (j, v) in fmu.derivatives().iter().enumerate() {
            assert!(
                v.abs() < 1e-9,
                "lift {front}/{rear}: state {j} derivative {v}"
            );
        }
    }
}

/// An importer integrating the Model Exchange derivatives (here classic RK4 at 0.1 ms, the
/// road's height and rate set at every stage as they are at that time) reaches the state the
/// Co-Simulation interface's exact recurrence gives for the same road, a ramp under the
/// front-left wheel: two independent solutions of the same equations.
#[test]
fn model_exchange_integrated_by_the_importer_is_the_co_simulation_step() {
    let (slope, end) = (0.05, 0.2);
    let cs = Fmu::new(None).unwrap();
    cs.start();
    assert_eq!(cs.slope(HEIGHT_FL, slope), OK);
    cs.step(end);
    let fmu = Fmu::exchange();
    let derivative = |t: f64, x: &[f64; NX]| {
        // SAFETY: a live instance.
        assert_eq!(unsafe { fmi2SetTime(fmu.p, t) }, OK);
        assert_eq!(fmu.set(HEIGHT_FL, slope * t), OK);
        assert_eq!(fmu.set(RATE_FL, slope), OK);
        assert_eq!(fmu.set_states(x), OK);
        fmu.derivatives()
    };
    let n = 2000;
    let dt = end / n as f64;
    let mut x = [0.0; NX];
    let along = |x: &[f64; NX], k: &[f64; NX], s: f64| -> [f64; NX] {
        std::array::from_fn(|j| x[j] + s * k[j])
    };
    for i in 0..n {
        let t = i as f64 * dt;
        let k1 = derivative(t, &x);
        let k2 = derivative(t + dt / 2.0, &along(&x, &k1, dt / 2.0));
        let k3 = derivative(t + dt / 2.0, &along(&x, &k2, dt / 2.0));
        let k4 = derivative(t + dt, &along(&x, &k3, dt));
        x = std::array::from_fn(|j| x[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
        // SAFETY: a live instance; the flags are written.
        let (mut event, mut terminate) = (1, 1);
        let status = unsafe { fmi2CompletedIntegratorStep(fmu.p, 1, &mut event, &mut terminate) };
        assert_eq!((status, event, terminate), (OK, 0, 0));
    }
    derivative(end, &x);
    close(&fmu.outputs(), &cs.outputs(), "RK4 of the derivatives");
}

#[test]
fn model_exchange_refuses_what_it_does_not_have() {
    assert!(Fmu::of_kind(None, 2).is_none(), "no third kind of instance");
    let fmu = Fmu::of_kind(None, MODEL_EXCHANGE).unwrap();
    assert_eq!(
        fmu.set_states(&[0.0; NX]),
        ERROR,
        "no states to set before initialisation ends"
    );
    let fmu = Fmu::exchange();
    let mut z = [0.0; 1];
    // SAFETY: a live instance; `z` holds what each call is told.
    unsafe {
        assert_eq!(fmi2GetEventIndicators(fmu.p, z.as_mut_ptr(), 0), OK);
        assert_eq!(fmi2GetEventIndicators(fmu.p, z.as_mut_ptr(), 1), ERROR);
        let x = [0.0; NX + 1];
        assert_eq!(fmi2SetContinuousStates(fmu.p, x.as_ptr(), NX + 1), ERROR);
        let mut nominal = [0.0; NX];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(fmu.p, nominal.as_mut_ptr(), NX),
            OK
        );
        assert_eq!(nominal, [1.0; NX]);
    }
    assert_eq!(fmu.set(201, 0.0), ERROR, "a state is not an input");
}

/// FMI 3.0's Model Exchange instance: the number of states, and a derivative at a closed form
/// (the front-left wheel on a road raised by h accelerates at k_t h / m_u).
#[test]
fn fmi3_model_exchange_has_the_states_and_their_derivatives() {
    use twincar_car::fmi3::*;
    let resources = tempfile::tempdir().unwrap();
    std::fs::write(resources.path().join(VEHICLE_RESOURCE), SEDAN).unwrap();
    let own = CString::new(token(SEDAN, Fmi::Three)).unwrap();
    let folder = CString::new(format!("{}/", resources.path().display())).unwrap();
    let car = sedan();
    let p = car.corner(twincar::Corner::FrontLeft);
    let h = 0.01;
    // SAFETY: valid strings, no logger; the instance is live until freed at the end.
    unsafe {
        let fmu = fmi3InstantiateModelExchange(
            c"car".as_ptr(),
            own.as_ptr(),
            folder.as_ptr(),
            false,
            false,
            std::ptr::null_mut(),
            None,
        );
        assert!(!fmu.is_null());
        assert_eq!(
            fmi3EnterInitializationMode(fmu, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(fmu), OK);
        let (mut nx, mut nz) = (0, 1);
        assert_eq!(fmi3GetNumberOfContinuousStates(fmu, &mut nx), OK);
        assert_eq!(fmi3GetNumberOfEventIndicators(fmu, &mut nz), OK);
        assert_eq!((nx, nz), (NX, 0));
        assert_eq!(fmi3EnterContinuousTimeMode(fmu), OK);
        assert_eq!(fmi3SetFloat64(fmu, &HEIGHT_FL, 1, &h, 1), OK);
        let mut dx = [f64::NAN; NX];
        assert_eq!(
            fmi3GetContinuousStateDerivatives(fmu, dx.as_mut_ptr(), NX),
            OK
        );
        let want = p.tyre_stiffness * h / p.unsprung_mass;
        assert!(
            (dx[10] - want).abs() <= 1e-12 * want,
            "{} vs {want}",
            dx[10]
        );
        assert!(
            dx.iter().enumerate().all(|(j, v)| j == 10 || *v == 0.0),
            "{dx:?}"
        );
        fmi3FreeInstance(fmu);
    }
}
