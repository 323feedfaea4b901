//! `twincar export fmu`: the exported FMU run by a third-party importer (FMPy, driven by
//! `fmi_export.py`, as Co-Simulation and as Model Exchange with FMPy's own integrators) against
//! `twincar simulate --engine analytic` on the same road samples and against closed forms, and
//! through twincar's own import path (`[fmu.NAME] export = 2`, with `instance = "me"` its Model
//! Exchange interface on twincar's integrator; the shipped `sedan-fmu-export` scenario).
//! FMPy and numpy must be installed (`pip install fmpy numpy`, as `.ci/run` does); a test fails
//! saying so when they are not.

use crate::common::nrmse;
use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::channels::NAMES;
use twincar::engine::fmu::{Fmu, FmuSettings};
use twincar::{Corner, Engine, Traces, Vehicle, WheelInputs};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/it/fmi_export.py");
const VEHICLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/vehicles");
const BUMP: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/roads/bump-left.toml"
);
const DT: f64 = 1e-3;
const SPEED: f64 = 10.0;

fn twincar(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .output()
        .expect("twincar runs");
    assert!(
        out.status.success(),
        "twincar {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `twincar export fmu VEHICLE --out FMU --fmi FMI`.
fn export(vehicle: &Path, fmu: &str, fmi: &str) {
    twincar(&[
        "export",
        "fmu",
        vehicle.to_str().unwrap(),
        "--out",
        fmu,
        "--fmi",
        fmi,
    ]);
}

/// Runs the FMPy driver; its failure (FMPy missing included) fails the test with its message.
fn fmpy(args: &[&str]) -> String {
    let out = Command::new("python3")
        .arg(SCRIPT)
        .args(args)
        .output()
        .expect("python3 runs (the FMU tests need python3 with fmpy and numpy)");
    assert!(
        out.status.success(),
        "fmi_export.py {args:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The rows of a CSV of numbers, header dropped.
fn read(path: &Path) -> Vec<Vec<f64>> {
    let mut reader = csv::Reader::from_path(path).expect("a CSV");
    reader
        .records()
        .map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn column(rows: &[Vec<f64>], c: usize) -> Vec<f64> {
    rows.iter().map(|r| r[c]).collect()
}

/// A run of one vehicle file on the bump: the analytic build's channels and the road samples.
struct Case {
    dir: tempfile::TempDir,
    vehicle: PathBuf,
    inputs: WheelInputs,
}

impl Case {
    fn new(vehicle: &Path) -> Case {
        let dir = tempfile::tempdir().unwrap();
        let reference = dir.path().join("analytic.csv");
        twincar(&[
            "simulate",
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--road",
            BUMP,
            "--speed",
            "10 m/s",
            "--dt",
            "0.001",
            "--engine",
            "analytic",
            "--out",
            reference.to_str().unwrap(),
        ]);
        let n = read(&reference).len();
        let car = Vehicle::load(vehicle).unwrap();
        let road = twincar::road::load(Path::new(BUMP)).unwrap();
        let inputs = WheelInputs::sample(road.as_ref(), &car, SPEED, DT, n);
        let mut csv = String::from(
            "time,height_fl,height_fr,height_rl,height_rr,rate_fl,rate_fr,rate_rl,rate_rr\n",
        );
        for k in 0..n {
            let row: Vec<String> = std::iter::once(inputs.time(k))
                .chain(inputs.heights_at(k))
                .chain(inputs.rate.iter().map(|r| r[k]))
                .map(|x| format!("{x:?}"))
                .collect();
            csv += &(row.join(",") + "\n");
        }
        std::fs::write(dir.path().join("inputs.csv"), csv).unwrap();
        Case {
            dir,
            vehicle: vehicle.to_path_buf(),
            inputs,
        }
    }

    fn path(&self, name: &str) -> String {
        self.dir.path().join(name).to_str().unwrap().to_string()
    }

    fn analytic(&self) -> Vec<Vec<f64>> {
        read(Path::new(&self.path("analytic.csv")))
    }

    /// Exports the FMU (FMI `fmi`) and runs it in `mode` with `params`.
    fn run(&self, fmi: &str, mode: &str, params: &[&str]) -> Vec<Vec<f64>> {
        let fmu = self.path(&format!("car{fmi}.fmu"));
        if !Path::new(&fmu).exists() {
            export(&self.vehicle, &fmu, fmi);
        }
        let out = self.path(&format!("{mode}{fmi}.csv"));
        let inputs = self.path("inputs.csv");
        let mut args = vec![fmu.as_str(), &inputs, &out, mode];
        args.extend_from_slice(params);
        fmpy(&args);
        read(Path::new(&out))
    }
}

/// Every `every`-th row of `rows`, from the first: a run output more finely than the analytic
/// build's samples, on those samples.
fn on_samples(rows: Vec<Vec<f64>>, every: usize) -> Vec<Vec<f64>> {
    rows.into_iter().step_by(every).collect()
}

/// NRMSE of each channel of `got` against `want`, by channel name.
fn errors(got: &[Vec<f64>], want: &[Vec<f64>]) -> Vec<(&'static str, f64)> {
    assert_eq!(got.len(), want.len(), "as many samples");
    let t = column(got, 0);
    assert_eq!(got[0].len(), NAMES.len() + 1);
    for (k, time) in t.iter().enumerate() {
        assert!(
            (time - k as f64 * DT).abs() < 1e-9,
            "sample {k} at {time} s"
        );
    }
    NAMES
        .iter()
        .enumerate()
        .map(|(c, name)| (*name, nrmse(&column(got, c + 1), &column(want, c + 1))))
        .collect()
}

fn worst(errors: &[(&'static str, f64)]) -> (&'static str, f64) {
    errors
        .iter()
        .copied()
        .fold(("", 0.0), |w, e| if e.1 > w.1 { e } else { w })
}

fn sedan() -> PathBuf {
    Path::new(VEHICLES).join("sedan.toml")
}

#[test]
fn the_exported_sedan_run_by_fmpy_with_input_derivatives_is_the_analytic_build() {
    let case = Case::new(&sedan());
    for fmi in ["2", "3"] {
        let e = errors(&case.run(fmi, "foh", &[]), &case.analytic());
        eprintln!("FMI {fmi}, first-order hold: {e:?}");
        let (name, w) = worst(&e);
        assert!(
            w <= 1e-9,
            "FMI {fmi}: {name} NRMSE {w:e} against the analytic build"
        );
    }
}

#[test]
fn without_derivatives_the_inputs_are_held_as_fmpys_own_master_holds_them() {
    let case = Case::new(&sedan());
    for fmi in ["2", "3"] {
        let held = case.run(fmi, "held", &[]);
        // FMPy's simulate_fmu sets the table's value at each communication point and no
        // derivative: the same held input as the loop that sets heights only.
        let simulated = case.run(fmi, "simulate", &[]);
        let (name, w) = worst(&errors(&simulated, &held));
        assert!(
            w <= 1e-12,
            "FMI {fmi}: simulate_fmu against held, {name} {w:e}"
        );
        // A held road is the first-order hold's road late by half a step on average: an error
        // of first order in dt, far above the hold's round-off and far below the signal.
        let e = errors(&held, &case.analytic());
        eprintln!("FMI {fmi}, held: {e:?}");
        let (name, w) = worst(&e);
        assert!(
            (1e-6..1e-1).contains(&w),
            "FMI {fmi}: held {name} NRMSE {w:e}"
        );
    }
}

#[test]
fn fmpy_validate_reports_no_problems() {
    let case = Case::new(&sedan());
    for fmi in ["2", "3"] {
        case.run(fmi, "foh", &[]);
        let fmu = case.path(&format!("car{fmi}.fmu"));
        let problems = fmpy(&[&fmu, "-", "-", "validate"]);
        assert!(problems.trim().is_empty(), "FMI {fmi}: {problems}");
    }
}

#[test]
fn a_parameter_set_in_the_fmu_is_the_same_change_in_the_vehicle_file() {
    let text = std::fs::read_to_string(sedan()).unwrap();
    let heavier = text.replace("mass = 1200.0", "mass = 1320.0");
    assert_ne!(heavier, text, "the sedan's body mass is 1200 kg");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sedan-heavier.toml");
    std::fs::write(&file, heavier).unwrap();
    let (base, changed) = (Case::new(&sedan()), Case::new(&file));
    for fmi in ["2", "3"] {
        let fmu = base.run(fmi, "foh", &["body.mass=1320"]);
        let (name, w) = worst(&errors(&fmu, &changed.analytic()));
        assert!(
            w <= 1e-9,
            "FMI {fmi}: {name} NRMSE {w:e} against the heavier file"
        );
        // And the change is one the comparison sees.
        let (_, moved) = worst(&errors(&fmu, &base.analytic()));
        assert!(
            moved > 1e-3,
            "body.mass +10 % moved the response by {moved:e} only"
        );
    }
}

/// The SUV has anti-roll bars, damper curves, stops and tyres that lift off: the FMU is its
/// linearisation, which is what the analytic build runs. Its tyres are damped, and the tyre
/// damping's term reads the road's rate. An importer that gives the FMU the road's rates
/// (`rate_*`) gets the analytic build's result; one that does not gets the slope of the line the
/// FMU holds over the step just taken instead of the road's own slope at the sample, so the tyre
/// channels differ by exactly c_t times the difference of the two rates.
#[test]
fn the_exported_suv_is_its_linearisation_and_its_damped_tyres_read_the_rates_given() {
    let suv = Path::new(VEHICLES).join("suv.toml");
    let car = Vehicle::load(&suv).unwrap();
    assert!(!car.is_linear() && car.anti_roll()[0].stiffness > 0.0);
    assert!(Corner::ALL
        .iter()
        .all(|c| car.corner(*c).tyre_damping > 0.0));
    let case = Case::new(&suv);
    let analytic = case.analytic();
    for fmi in ["2", "3"] {
        let (name, w) = worst(&errors(&case.run(fmi, "rates", &[]), &analytic));
        eprintln!("SUV, FMI {fmi}, rates given: worst {name} {w:e}");
        assert!(w <= 1e-9, "FMI {fmi}, rates given: {name} NRMSE {w:e}");
    }
    let mut slopes = analytic.clone();
    let inputs = &case.inputs;
    for (k, row) in slopes.iter_mut().enumerate().skip(1) {
        for corner in Corner::ALL {
            let i = corner.index();
            let slope = (inputs.height[i][k] - inputs.height[i][k - 1]) / DT;
            let c_t = car.corner(corner).tyre_damping;
            row[1 + twincar::channels::tyre(corner)] += c_t * (slope - inputs.rate[i][k]);
        }
    }
    let without = case.run("2", "foh", &[]);
    let (name, w) = worst(&errors(&without, &slopes));
    assert!(w <= 1e-9, "no rates: {name} NRMSE {w:e}");
    // And the difference is one the comparison sees.
    let (_, moved) = worst(&errors(&without, &analytic));
    assert!(
        moved > 1e-6,
        "the rates moved the tyre loads by {moved:e} only"
    );
    let fmu = case.path("car2.fmu");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut md = String::new();
    std::io::Read::read_to_string(
        &mut archive.by_name("modelDescription.xml").unwrap(),
        &mut md,
    )
    .unwrap();
    assert!(md.contains("this is its linearisation"), "{md}");
}

/// FMPy's own Model Exchange master with its forward Euler: one Euler step per output interval,
/// the heights set at each output point from the table (linearly interpolated, so the road is
/// the analytic build's first-order hold sampled there) and held until the next. Both the Euler
/// step and the held input err at first order in the interval, so halving it halves the error
/// against the analytic build: the convergence order is the check that the FMU's derivatives
/// are the analytic build's equations (a wrong term would leave an error that does not vanish).
#[test]
fn fmpy_euler_on_the_model_exchange_interface_converges_to_the_analytic_build_at_first_order() {
    let case = Case::new(&sedan());
    let analytic = case.analytic();
    for fmi in ["2", "3"] {
        let e: Vec<f64> = [1usize, 2, 4]
            .iter()
            .map(|&split| {
                let mode = format!("me:euler:{:?}", DT / split as f64);
                let got = on_samples(case.run(fmi, &mode, &[]), split);
                worst(&errors(&got, &analytic)).1
            })
            .collect();
        eprintln!("FMI {fmi}, FMPy Euler at 1, 1/2, 1/4 ms: worst NRMSE {e:?}");
        for pair in e.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!(
                (1.8..2.3).contains(&ratio),
                "FMI {fmi}: halving the interval divided the error by {ratio} ({e:?})"
            );
        }
    }
}

/// A step of h under both front wheels, held: the linear car comes to rest lifted rigidly
/// about the rear contact patches, every spring and tyre as loaded as before (the one static
/// state with unchanged forces), so heave = h·b/(a + b), pitch = −h/(a + b) (nose up), the front
/// wheels at h, the rear ones, roll and every deflection at 0, the tyre loads static and the
/// accelerations zero — whatever the stiffnesses. FMPy integrates the FMU's Model Exchange
/// interface with CVode and with its forward Euler; the step is an input event of FMPy's table
/// (two rows at its time), after which the heights are constant.
#[test]
fn fmpy_integrating_the_model_exchange_interface_brings_a_front_step_to_the_rigid_lift() {
    const H: f64 = 0.01;
    let car = Vehicle::load(sedan()).unwrap();
    let (a, b) = (car.body.cg_to_front_axle, car.body.cg_to_rear_axle);
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("step.csv");
    let mut csv = String::from(
        "time,height_fl,height_fr,height_rl,height_rr,rate_fl,rate_fr,rate_rl,rate_rr\n",
    );
    for (t, h) in [(0.0, 0.0), (0.1, 0.0), (0.1, H), (10.0, H)] {
        csv += &format!("{t:?},{h:?},{h:?},0.0,0.0,0.0,0.0,0.0,0.0\n");
    }
    std::fs::write(&inputs, csv).unwrap();
    let mut want = [0.0; NAMES.len()];
    want[twincar::channels::HEAVE] = H * b / (a + b);
    want[twincar::channels::PITCH] = -H / (a + b);
    want[twincar::channels::wheel(Corner::FrontLeft)] = H;
    want[twincar::channels::wheel(Corner::FrontRight)] = H;
    for fmi in ["2", "3"] {
        let fmu = dir.path().join(format!("car{fmi}.fmu"));
        let fmu = fmu.to_str().unwrap();
        export(&sedan(), fmu, fmi);
        for solver in ["me:cvode:0.001:1e-9", "me:euler:0.001"] {
            let out = dir.path().join("out.csv");
            fmpy(&[fmu, inputs.to_str().unwrap(), out.to_str().unwrap(), solver]);
            let rows = read(&out);
            let (first, last) = (&rows[0], rows.last().unwrap());
            assert!((last[0] - 10.0).abs() < 1e-9, "ends at {} s", last[0]);
            for (c, name) in NAMES.iter().enumerate() {
                let got = last[c + 1];
                let (expected, bound) = if name.starts_with("tyre") {
                    // Total loads: the static ones, which the run starts from.
                    (first[c + 1], 1e-7 * first[c + 1])
                } else if name.ends_with("_acc") {
                    (0.0, 1e-6)
                } else {
                    (want[c], 1e-7 * H)
                };
                eprintln!("FMI {fmi}, {solver}: {name} {got:e} (closed form {expected:e})");
                assert!(
                    (got - expected).abs() <= bound,
                    "FMI {fmi}, {solver}: {name} = {got:e}, closed form {expected:e}"
                );
            }
        }
    }
}

/// The model structure's dependencies are the car's physics (docs/model.md), declared for any
/// parameters: a body acceleration depends on every state and no input (the road acts through
/// the tyres on the wheels only); a wheel's acceleration on the body's motion, its own, its
/// axle's other wheel's position (the anti-roll bar, a spring) and its corner's height and rate
/// (tyre spring and damper); a tyre load on its wheel and its corner's inputs; a position's
/// derivative on its rate alone. The sedan's tyres are undamped, so its matrices have no rate
/// term: the declared dependency on `rate_fl` is the one another tyre damping gives.
#[test]
fn the_model_structure_declares_what_the_physics_couples() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("sedan3.fmu");
    let fmu = fmu.to_str().unwrap();
    export(&sedan(), fmu, "3");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut md = String::new();
    std::io::Read::read_to_string(
        &mut archive.by_name("modelDescription.xml").unwrap(),
        &mut md,
    )
    .unwrap();
    let doc = roxmltree::Document::parse(&md).unwrap();
    let names: std::collections::BTreeMap<&str, &str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Float64"))
        .map(|n| {
            (
                n.attribute("valueReference").unwrap(),
                n.attribute("name").unwrap(),
            )
        })
        .collect();
    let depends = |element: &str, name: &str| -> std::collections::BTreeSet<String> {
        let unknown = doc
            .descendants()
            .find(|n| {
                n.has_tag_name(element) && names[n.attribute("valueReference").unwrap()] == name
            })
            .unwrap_or_else(|| panic!("no {element} {name}"));
        unknown
            .attribute("dependencies")
            .unwrap()
            .split_whitespace()
            .map(|vr| names[vr].to_string())
            .collect()
    };
    let set = |v: &[&str]| -> std::collections::BTreeSet<String> {
        v.iter().map(|s| s.to_string()).collect()
    };
    let q = [
        "heave", "roll", "pitch", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
    ];
    let states: Vec<String> = q
        .iter()
        .map(|c| format!("state.{c}"))
        .chain(q.iter().map(|c| format!("state.{c}_rate")))
        .collect();
    let all: Vec<&str> = states.iter().map(String::as_str).collect();
    let fl_inputs = ["height_fl", "rate_fl", "der(height_fl)"];
    assert_eq!(depends("Output", "heave_acc"), set(&all));
    assert_eq!(depends("Output", "heave"), set(&["state.heave"]));
    assert_eq!(
        depends("Output", "susp_fl"),
        set(&["state.heave", "state.roll", "state.pitch", "state.wheel_fl"])
    );
    let mut tyre = vec!["state.wheel_fl", "state.wheel_fl_rate"];
    tyre.extend(fl_inputs);
    assert_eq!(depends("Output", "tyre_fl"), set(&tyre));
    assert_eq!(
        depends("ContinuousStateDerivative", "der(state.pitch)"),
        set(&["state.pitch_rate"])
    );
    let mut wheel = vec![
        "state.heave",
        "state.roll",
        "state.pitch",
        "state.wheel_fl",
        "state.wheel_fr",
        "state.heave_rate",
        "state.roll_rate",
        "state.pitch_rate",
        "state.wheel_fl_rate",
    ];
    wheel.extend(fl_inputs);
    assert_eq!(
        depends("ContinuousStateDerivative", "der(state.wheel_fl_rate)"),
        set(&wheel)
    );
    assert_eq!(
        depends("ContinuousStateDerivative", "der(state.roll_rate)"),
        set(&all)
    );
}

#[test]
fn export_refuses_to_write_over_its_vehicle_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sedan.toml");
    std::fs::copy(sedan(), &file).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args([
            "export",
            "fmu",
            file.to_str().unwrap(),
            "--out",
            file.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("names an input of the export"));
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        std::fs::read_to_string(sedan()).unwrap()
    );
}

/// The build of a `[fmu.exported]` table, run in this process.
fn exported_build(table: &str) -> Result<Fmu, twincar::BuildError> {
    let doc: toml::Table = toml::from_str(table).unwrap();
    let settings: FmuSettings = doc["fmu"]["exported"].clone().try_into().unwrap();
    Fmu::new("exported", settings, Path::new("/"))
}

/// The traces of the `[fmu.exported]` table with `keys`, run in this process.
fn exported_run(keys: &str, car: &Vehicle, inputs: &WheelInputs) -> Traces {
    exported_build(&format!("[fmu.exported]\n{keys}\n"))
        .unwrap()
        .run_in_process(car, inputs)
        .unwrap()
}

/// The worst NRMSE over the channels of `got` against `want`.
fn worst_traces(got: &Traces, want: &Traces) -> (&'static str, f64) {
    let e: Vec<(&'static str, f64)> = NAMES
        .iter()
        .zip(got.columns.iter().zip(&want.columns))
        .map(|(name, (g, w))| (*name, nrmse(g, w)))
        .collect();
    worst(&e)
}

/// The bump road's first 4 s: its 20 m lead-in takes 2 s at 10 m/s, so the front wheels meet
/// the bump at 2 s and the rear ones a wheelbase later.
fn bump(vehicle: &Vehicle) -> WheelInputs {
    let road = twincar::road::load(Path::new(BUMP)).unwrap();
    let inputs = WheelInputs::sample(road.as_ref(), vehicle, SPEED, DT, 4000);
    for i in [0, 2] {
        let top = inputs.height[i].iter().cloned().fold(0.0, f64::max);
        assert!(
            top > 0.04,
            "the 50 mm bump is under wheel {i} in the run: {top} m"
        );
    }
    inputs
}

/// The build of the file `twincar export fmu` writes for `vehicle` (FMI `fmi`) into `dir`,
/// mapped by the skeleton `fmu inspect` prints for it (every name filled, as the FMU's are
/// twincar's), with `keys` added to its table; and what `fmu inspect` printed.
fn deployed(vehicle: &Path, fmi: u8, dir: &Path, keys: &str) -> (Fmu, String) {
    let stem = vehicle.file_stem().unwrap().to_str().unwrap();
    let fmu = dir.join(format!("{stem}{fmi}.fmu"));
    let (fmu, fmi) = (fmu.to_str().unwrap(), fmi.to_string());
    export(vehicle, fmu, &fmi);
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(["fmu", "inspect", fmu])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let skeleton = &text[text.find("[fmu.").expect("a skeleton")..];
    let unfilled = skeleton
        .lines()
        .any(|l| !l.starts_with('#') && l.contains("= \"\""));
    assert!(!unfilled, "every name filled: {skeleton}");
    // The build's own keys go before its first sub-table.
    let skeleton = skeleton.replacen("\n\n", &format!("\n{keys}\n"), 1);
    let doc: toml::Table = toml::from_str(&skeleton).unwrap();
    let (name, table) = doc["fmu"].as_table().unwrap().iter().next().unwrap();
    let settings: FmuSettings = table.clone().try_into().unwrap();
    (Fmu::new(name, settings, dir).unwrap(), text)
}

/// `export = 2` and `export = 3` are the FMU `twincar export fmu` writes, run through twincar's
/// own import path: the same traces as that file mapped by the skeleton `fmu inspect` prints
/// (every name filled, as the FMU's are twincar's), and the analytic build's to round-off, the
/// SUV's damped tyres included (the import sets the rates).
#[test]
fn the_export_build_is_the_exported_file_through_the_import_path_and_the_analytic_build() {
    let dir = tempfile::tempdir().unwrap();
    for (vehicle, fmi) in [("sedan", 2), ("sedan", 3), ("suv", 2)] {
        let file = Path::new(VEHICLES).join(format!("{vehicle}.toml"));
        let car = Vehicle::load(&file).unwrap().linearised();
        let inputs = bump(&car);
        let analytic = twincar::Analytic::default().run(&car, &inputs).unwrap();
        let built = exported_run(&format!("export = {fmi}"), &car, &inputs);
        let (name, w) = worst_traces(&built, &analytic);
        eprintln!("{vehicle}, export = {fmi}: worst {name} {w:e}");
        assert!(w <= 1e-9, "{vehicle} FMI {fmi}: {name} NRMSE {w:e}");
        if vehicle != "sedan" {
            continue;
        }
        // The file a user deploys, mapped by the skeleton `fmu inspect` prints for it.
        let (deployed, _) = deployed(&file, fmi, dir.path(), "");
        let deployed = deployed.run_in_process(&car, &inputs).unwrap();
        assert_eq!(deployed.columns, built.columns, "FMI {fmi}");
    }
}

/// The exported FMU's Model Exchange interface through twincar's own importer (`instance =
/// "me"`): twincar's adaptive Dormand–Prince integrator (relative tolerance 1e-9) on the FMU's
/// derivatives, the heights and rates set at every evaluation as the first-order hold gives
/// them, against the analytic build's exact recurrence. Both forms: `export = 2 | 3` with the
/// instance key, and the deployed file mapped by the skeleton `fmu inspect` prints, which gives
/// the same traces. The SUV's damped tyres read the rates the importer sets.
#[test]
fn the_exported_model_exchange_interface_through_twincars_integrator_is_the_analytic_build() {
    let dir = tempfile::tempdir().unwrap();
    for (vehicle, fmi) in [("sedan", 2), ("sedan", 3), ("suv", 2), ("suv", 3)] {
        let file = Path::new(VEHICLES).join(format!("{vehicle}.toml"));
        let car = Vehicle::load(&file).unwrap().linearised();
        let inputs = bump(&car);
        let analytic = twincar::Analytic::default().run(&car, &inputs).unwrap();
        let built = exported_run(&format!("export = {fmi}\ninstance = \"me\""), &car, &inputs);
        let (name, w) = worst_traces(&built, &analytic);
        eprintln!("{vehicle}, export = {fmi}, Model Exchange: worst {name} {w:e}");
        // The integrator's relative tolerance bounds the error (measured: 5.9e-11 sedan, 3.9e-11
        // SUV).
        assert!(w <= 1e-9, "{vehicle} FMI {fmi} ME: {name} NRMSE {w:e}");
        // And it is the Model Exchange interface that ran: not the Co-Simulation one's
        // round-off agreement.
        let cs = exported_run(&format!("export = {fmi}"), &car, &inputs);
        assert_ne!(cs.columns, built.columns, "{vehicle} FMI {fmi}");
        let (deployed, text) = deployed(&file, fmi, dir.path(), "instance = \"me\"\n");
        assert!(
            text.contains("Model Exchange: binary for") && text.contains("14 states, 0 event"),
            "{text}"
        );
        let deployed = deployed.run_in_process(&car, &inputs).unwrap();
        assert_eq!(deployed.columns, built.columns, "{vehicle} FMI {fmi}");
    }
}

/// The export build exports the car it is given, so a sweep point (here a heavier body) is that
/// point's FMU.
#[test]
fn the_export_build_follows_the_car_it_is_given() {
    let base = Vehicle::load(sedan()).unwrap();
    let mut heavier = base.clone();
    heavier.body.mass *= 1.1;
    let inputs = bump(&base);
    let build = exported_build("[fmu.exported]\nexport = 2\n").unwrap();
    let got = build.run_in_process(&heavier, &inputs).unwrap();
    let want = twincar::Analytic::default().run(&heavier, &inputs).unwrap();
    let (name, w) = worst_traces(&got, &want);
    assert!(w <= 1e-9, "{name} NRMSE {w:e}");
    let base_run = build.run_in_process(&base, &inputs).unwrap();
    let (_, moved) = worst_traces(&got, &base_run);
    assert!(
        moved > 1e-3,
        "body.mass +10 % moved the FMU by {moved:e} only"
    );
}

/// The shipped scenario passes `check` at its 1e-9 tolerance, found by searching a folder and
/// without `--allow-external`: its binary is twincar's own library, not foreign code.
#[test]
fn the_shipped_export_scenario_passes_without_consent() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let text = std::fs::read_to_string(scenarios.join("sedan-fmu-export.toml"))
        .unwrap()
        .replace(
            "\"vehicles/",
            &format!("\"{}/vehicles/", scenarios.display()),
        )
        .replace("\"roads/", &format!("\"{}/roads/", scenarios.display()));
    std::fs::write(dir.path().join("sedan-fmu-export.toml"), text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(["check", dir.path().to_str().unwrap(), "--no-report"])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("analytic vs exported  PASS"), "{stdout}");
    assert!(!stderr.contains("external"), "{stderr}");
}

/// The export form's own rules, each refused with its key before anything runs.
#[test]
fn the_export_form_refuses_a_path_a_mapping_and_an_unknown_version() {
    for (table, key, rule) in [
        ("export = 4", "export", "must be 2 or 3"),
        (
            "export = 2\npath = \"car.fmu\"",
            "export",
            "takes no `path`",
        ),
        (
            "export = 2\n[fmu.exported.outputs]\nheave = \"z\"",
            "outputs",
            "takes no mapping tables",
        ),
        ("instance = \"cs\"", "path", "must name the .fmu file"),
    ] {
        let message = exported_build(&format!("[fmu.exported]\n{table}\n"))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            message.contains(&format!("key `{key}`")) && message.contains(rule),
            "{table}: {message}"
        );
    }
}
