//! `twincar export fmu`: the exported FMU run by a third-party importer (FMPy, driven by
//! `fmi_export.py`) against `twincar simulate --engine analytic` on the same road samples.
//! FMPy and numpy must be installed (`pip install fmpy numpy`, as `.ci/run` does); a test fails
//! saying so when they are not.

use crate::common::nrmse;
use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::channels::NAMES;
use twincar::{Vehicle, WheelInputs};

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
        let mut csv = String::from("time,height_fl,height_fr,height_rl,height_rr\n");
        for k in 0..n {
            let h = inputs.heights_at(k);
            csv += &format!(
                "{:?},{:?},{:?},{:?},{:?}\n",
                inputs.time(k),
                h[0],
                h[1],
                h[2],
                h[3]
            );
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
            let vehicle = self.vehicle.to_str().unwrap();
            twincar(&["export", "fmu", vehicle, "--out", &fmu, "--fmi", fmi]);
        }
        let out = self.path(&format!("{mode}{fmi}.csv"));
        let inputs = self.path("inputs.csv");
        let mut args = vec![fmu.as_str(), &inputs, &out, mode];
        args.extend_from_slice(params);
        fmpy(&args);
        read(Path::new(&out))
    }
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
/// damping's term reads the road's rate: the FMU's is the slope of the line it holds over the
/// step just taken, the analytic build's the road's own slope at the sample, so the tyre
/// channels differ by exactly c_t times the difference of the two rates.
#[test]
fn the_exported_suv_is_its_linearisation_up_to_the_road_rate_of_its_damped_tyres() {
    let suv = Path::new(VEHICLES).join("suv.toml");
    let car = Vehicle::load(&suv).unwrap();
    assert!(!car.is_linear() && car.anti_roll()[0].stiffness > 0.0);
    let case = Case::new(&suv);
    let mut want = case.analytic();
    let inputs = &case.inputs;
    for (k, row) in want.iter_mut().enumerate().skip(1) {
        for corner in twincar::Corner::ALL {
            let i = corner.index();
            let slope = (inputs.height[i][k] - inputs.height[i][k - 1]) / DT;
            let c_t = car.corner(corner).tyre_damping;
            row[1 + twincar::channels::tyre(corner)] += c_t * (slope - inputs.rate[i][k]);
        }
    }
    let fmu = case.path("car2.fmu");
    let fmu_got = case.run("2", "foh", &[]);
    let (name, w) = worst(&errors(&fmu_got, &want));
    assert!(w <= 1e-9, "{name} NRMSE {w:e}");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut md = String::new();
    std::io::Read::read_to_string(
        &mut archive.by_name("modelDescription.xml").unwrap(),
        &mut md,
    )
    .unwrap();
    assert!(md.contains("this is its linearisation"), "{md}");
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
