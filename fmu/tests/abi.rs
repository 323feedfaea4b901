//! The FMI 2.0 functions called as an importer calls them, on the sedan: exactness for any
//! partition of the run into communication steps, held and first-order-hold inputs, and the
//! calls the FMU refuses.

use std::ffi::{c_int, c_void, CString};
use twincar::channels::{self, NAMES};
use twincar::export::{token, Fmi, VEHICLE_RESOURCE};
use twincar_car::fmi2::*;

const SEDAN: &str = include_str!("../../scenarios/vehicles/sedan.toml");
const OK: c_int = 0;
const ERROR: c_int = 3;
const HEIGHT_FL: u32 = 101;
/// body.mass: the second parameter (after gravity).
const BODY_MASS: u32 = 1002;

struct Fmu {
    p: *mut c_void,
    _resources: tempfile::TempDir,
}

impl Fmu {
    /// An instance of the sedan's FMU, initialised on a flat road; `guid` overrides its token.
    fn new(guid: Option<&str>) -> Option<Fmu> {
        let resources = tempfile::tempdir().unwrap();
        std::fs::write(resources.path().join(VEHICLE_RESOURCE), SEDAN).unwrap();
        let own = token(SEDAN, Fmi::Two);
        let guid = CString::new(guid.unwrap_or(&own)).unwrap();
        let uri = CString::new(format!("file://{}", resources.path().display())).unwrap();
        // SAFETY: valid strings; null callbacks mean no logger.
        let p = unsafe {
            fmi2Instantiate(
                c"car".as_ptr(),
                1,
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
