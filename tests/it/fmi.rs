//! FMU builds: an independently written FMU of the 7-DOF car (C against the official FMI 2.0
//! and 3.0 headers, `scenarios/fmu/car7/`, compiled here with the machine's `cc`) through both
//! versions and both interfaces agreeing with the analytic build through `check`; the mapping
//! (scale, deviation, offset, parameters from the vehicle file, a sweep point); every failure
//! the build's own, with the FMU's words; `fmu inspect`; the shipped FMU being its source.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::engine::fmu::{Fmu, FmuSettings};
use twincar::{Analytic, Engine, Vehicle, WheelInputs};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn source() -> PathBuf {
    root().join("scenarios/fmu/car7")
}

/// Compiles the test FMU of FMI `version` (2 or 3) with the fault `fault` (car7.h) into
/// `dir/NAME.fmu`, its binary under `platform` (this machine's unless a test says otherwise).
fn build_fmu(dir: &Path, name: &str, version: u8, fault: u8, platform: Option<&str>) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let so = dir.join(format!("{name}.so"));
    let out = Command::new("cc")
        .args(["-std=c99", "-D_DEFAULT_SOURCE", "-O2", "-shared", "-fPIC"])
        .arg(format!("-DCAR7_FAULT={fault}"))
        .arg(format!(
            "-I{}",
            source().join(format!("headers/fmi{version}")).display()
        ))
        .arg(source().join(format!("fmi{version}.c")))
        .arg("-o")
        .arg(&so)
        .arg("-lm")
        .output()
        .expect("the FMU tests compile their FMU with `cc`, which is not on PATH");
    assert!(
        out.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let platform = platform.unwrap_or(if version == 2 {
        "linux64"
    } else {
        "x86_64-linux"
    });
    let fmu = dir.join(format!("{name}.fmu"));
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let xml = std::fs::read(source().join(format!("fmi{version}/modelDescription.xml"))).unwrap();
    zip.start_file("modelDescription.xml", options).unwrap();
    zip.write_all(&xml).unwrap();
    zip.start_file(format!("binaries/{platform}/car7.so"), options)
        .unwrap();
    zip.write_all(&std::fs::read(&so).unwrap()).unwrap();
    zip.finish().unwrap();
    fmu
}

/// The shipped scenario's `[fmu.car7]` table (everything after its header line) with `path`
/// and `instance` replaced.
fn fmu_table(path: &Path, instance: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenarios/sedan-fmu-import.toml")).unwrap();
    let table = &text[text.find("[fmu.car7]\n").unwrap()..text.find("[tolerance.all]").unwrap()];
    table
        .replace("path = \"fmu/car7-fmi2.fmu\"", &format!("path = {path:?}"))
        .replace("instance = \"cs\"", &format!("instance = \"{instance}\""))
}

/// A scenario running analytic against the FMU build `car7` of `table`, at the shipped
/// scenario's tolerance.
fn scenario(dir: &Path, name: &str, table: &str, vehicle: &Path) -> PathBuf {
    let r = root().join("scenarios");
    let text = format!(
        "vehicle = {vehicle:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = 1.5\n\
         builds = [\"analytic\", \"car7\"]\nlinearise = true\n{table}\n[tolerance.all]\nnrmse = 1e-6\n",
        r.join("roads/bump-left.toml"),
    );
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn sedan() -> PathBuf {
    root().join("scenarios/vehicles/sedan.toml")
}

/// `twincar ARGS` → (exit code, stdout, stderr).
fn twincar(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn check(file: &Path) -> (i32, String, String) {
    twincar(&["check", file.to_str().unwrap(), "--no-report"])
}

fn agrees(version: u8, instance: &str) {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", version, 0, None);
    let s = scenario(dir.path(), "s", &fmu_table(&fmu, instance), &sedan());
    let (code, out, err) = check(&s);
    // At the shipped scenario's tolerance (NRMSE 1e-6 on every channel); measured 1.2e-11
    // (CS: the C FMU steps RK4 at 0.1 ms) and 7.7e-11 (ME: twincar's Dormand–Prince).
    assert_eq!(code, 0, "FMI {version} {instance}: {out}{err}");
    assert!(out.contains("analytic vs car7  PASS"), "{out}");
}

#[test]
fn fmi2_co_simulation_agrees_with_analytic() {
    agrees(2, "cs");
}

#[test]
fn fmi2_model_exchange_agrees_with_analytic() {
    agrees(2, "me");
}

#[test]
fn fmi3_co_simulation_agrees_with_analytic() {
    agrees(3, "cs");
}

#[test]
fn fmi3_model_exchange_agrees_with_analytic() {
    agrees(3, "me");
}

#[test]
fn the_shipped_scenario_passes_and_its_fmu_is_its_source_rebuilt() {
    let (code, out, err) = check(&root().join("scenarios/sedan-fmu-import.toml"));
    assert_eq!(code, 0, "{out}{err}");
    // The committed FMU against one built here from the committed source: the same model
    // description, and traces that agree to rounding (compilers may order floating point
    // differently, so the binaries need not be byte-equal).
    let dir = tempfile::tempdir().unwrap();
    let rebuilt = build_fmu(dir.path(), "car7", 2, 0, None);
    let shipped = root().join("scenarios/fmu/car7-fmi2.fmu");
    let xml = |f: &Path| {
        let mut z = zip::ZipArchive::new(std::fs::File::open(f).unwrap()).unwrap();
        let mut s = String::new();
        std::io::Read::read_to_string(&mut z.by_name("modelDescription.xml").unwrap(), &mut s)
            .unwrap();
        s
    };
    assert_eq!(xml(&shipped), xml(&rebuilt));
    let vehicle = Vehicle::load(&sedan()).unwrap();
    let inputs = bump_inputs(&vehicle);
    let run = |f: &Path| in_process(&fmu_table(f, "cs"), &vehicle, &inputs).unwrap();
    let (a, b) = (run(&shipped), run(&rebuilt));
    for (ca, cb) in a.columns.iter().zip(&b.columns) {
        for (x, y) in ca.iter().zip(cb) {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} vs {y}");
        }
    }
}

fn bump_inputs(vehicle: &Vehicle) -> WheelInputs {
    let road = twincar::road::load(root().join("scenarios/roads/bump-left.toml")).unwrap();
    WheelInputs::sample(road.as_ref(), vehicle, 10.0, 1e-3, 1500)
}

/// The FMU build of `table` (a `[fmu.car7]` table) run in this process.
fn in_process(
    table: &str,
    vehicle: &Vehicle,
    inputs: &WheelInputs,
) -> Result<twincar::Traces, twincar::BuildError> {
    let doc: toml::Table = toml::from_str(table).unwrap();
    let settings: FmuSettings = doc["fmu"]["car7"].clone().try_into().unwrap();
    Fmu::new("car7", settings, Path::new("/"))?.run_in_process(vehicle, inputs)
}

fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn deviation_scale_and_offset_map_the_fmus_outputs_to_twincars() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, None);
    let vehicle = Vehicle::load(&sedan()).unwrap().linearised();
    let inputs = bump_inputs(&vehicle);
    let reference = Analytic::default().run(&vehicle, &inputs).unwrap();
    let table = fmu_table(&fmu, "cs");
    let mapped = in_process(&table, &vehicle, &inputs).unwrap();
    let heave = &reference.columns[twincar::channels::HEAVE];
    let roll = &reference.columns[twincar::channels::ROLL];
    assert!(max_abs_difference(&mapped.columns[0], heave) < 1e-9);
    assert!(max_abs_difference(&mapped.columns[1], roll) < 1e-9);
    // Without `deviation` the heave is the CG's height above the road, 0.55 m less the static
    // sag: far from a deviation.
    let absolute = table.replace("deviation = true", "deviation = false");
    let raw = in_process(&absolute, &vehicle, &inputs).unwrap();
    assert!(
        max_abs_difference(&raw.columns[0], heave) > 0.3,
        "{}",
        raw.columns[0][0]
    );
    // An offset is added after the scale: roll in degrees with scale 1 and offset 2 is
    // 2 + roll·180/π.
    let offset = table.replace("scale = 0.017453292519943295", "scale = 1.0, offset = 2.0");
    let shifted = in_process(&offset, &vehicle, &inputs).unwrap();
    let expected: Vec<f64> = roll.iter().map(|r| 2.0 + r.to_degrees()).collect();
    assert!(max_abs_difference(&shifted.columns[1], &expected) < 1e-7);
}

#[test]
fn the_vehicle_file_drives_the_fmus_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 3, 0, None);
    // A car the FMU's start values do not describe: heavier, stiffer at the front, with a
    // stiffer front bar (the FMU's start values are the sedan's without bars).
    let text = std::fs::read_to_string(sedan())
        .unwrap()
        .replace("mass = 1200.0", "mass = 1500.0")
        .replace("spring_stiffness = 20000.0", "spring_stiffness = 26000.0")
        .replace(
            "anti_roll_stiffness = 17500.0",
            "anti_roll_stiffness = 30000.0",
        );
    let vehicle_file = dir.path().join("heavy-car.toml");
    std::fs::write(&vehicle_file, text).unwrap();
    let s = scenario(dir.path(), "heavy", &fmu_table(&fmu, "cs"), &vehicle_file);
    let (code, out, err) = check(&s);
    assert_eq!(code, 0, "{out}{err}");
    // Unmapped, the FMU keeps its own (the sedan's) mass and disagrees.
    let unmapped = fmu_table(&fmu, "cs").replace("\"body.mass\" = \"m_body\"\n", "");
    let s = scenario(dir.path(), "unmapped", &unmapped, &vehicle_file);
    let (code, out, err) = check(&s);
    assert_eq!(code, 1, "{out}{err}");
}

#[test]
fn a_sweep_point_sets_the_fmus_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, None);
    let s = scenario(dir.path(), "s", &fmu_table(&fmu, "cs"), &sedan());
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!("scenario = {s:?}\n[[vary]]\nkey = \"body.mass\"\nvalues = [900.0, 1600.0]\n"),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let (code, out, err) = twincar(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--allow-external",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    // Both points agree: the FMU took each point's mass (its own start value is 1200 kg, at
    // which the analytic car of 900 or 1600 kg would disagree far beyond 1e-6).
    assert_eq!(code, 0, "{out}{err}");
}

// ---------------------------------------------------------------------------------------------
// Failures: each the build's, exit 2, in words that say what and where.

/// `check` on the FMU build of `table` → (exit code, everything printed).
fn failing(dir: &Path, table: &str) -> (i32, String) {
    let s = scenario(dir, "s", table, &sedan());
    let (code, out, err) = check(&s);
    (code, format!("{out}{err}"))
}

#[test]
fn a_missing_fmu_is_the_builds_failure() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text) = failing(dir.path(), &fmu_table(&dir.path().join("gone.fmu"), "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("cannot read the FMU") && text.contains("gone.fmu"),
        "{text}"
    );
}

#[test]
fn a_malformed_fmu_is_the_builds_failure() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.fmu");
    std::fs::write(&bad, "not a zip").unwrap();
    let (code, text) = failing(dir.path(), &fmu_table(&bad, "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("is not a readable FMU: not a zip archive"),
        "{text}"
    );
}

#[test]
fn a_missing_variable_lists_the_fmus_names_nearest_first() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, None);
    let table =
        fmu_table(&fmu, "cs").replace("pitch = \"body.pitch\"", "pitch = \"body.pitch_rad\"");
    let (code, text) = failing(dir.path(), &table);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains(
            "key `outputs.pitch`: the FMU has no output `body.pitch_rad`; its outputs are \
             body.pitch_acc, body.pitch, body.roll_deg,"
        ),
        "{text}"
    );
}

#[test]
fn an_fmu_without_this_platforms_binary_is_the_builds_failure() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, Some("win64"));
    let (code, text) = failing(dir.path(), &fmu_table(&fmu, "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("has no binary for this platform: no binaries/linux64/car7.so; it has binaries for win64"),
        "{text}"
    );
}

#[test]
fn an_fmi2_error_quotes_the_fmus_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 1, None);
    let (code, text) = failing(dir.path(), &fmu_table(&fmu, "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("injected fault: the step from t >= 0.5 s fails"),
        "{text}"
    );
    assert!(
        text.contains("fmi2DoStep at t = 0.5 s returned fmi2Error"),
        "{text}"
    );
}

#[test]
fn an_fmi3_error_quotes_the_fmus_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 3, 1, None);
    let (code, text) = failing(dir.path(), &fmu_table(&fmu, "me"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("injected fault: time t >= 0.5 s is refused"),
        "{text}"
    );
    assert!(
        text.contains("fmi3SetTime") && text.contains("fmi3Error"),
        "{text}"
    );
}

#[test]
fn a_nan_output_is_the_builds_failure() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 2, None);
    let (code, text) = failing(dir.path(), &fmu_table(&fmu, "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("output `body.z` (channel heave) is NaN at t = 0.5"),
        "{text}"
    );
}

#[test]
fn an_endless_step_times_out_and_twincar_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 3, None);
    let table =
        fmu_table(&fmu, "cs").replace("instance = \"cs\"", "instance = \"cs\"\ntimeout = 2.0");
    let (code, text) = failing(dir.path(), &table);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("did not finish within its timeout of 2 s and was killed"),
        "{text}"
    );
}

#[test]
fn a_crashing_fmu_is_the_builds_failure() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 4, None);
    let (code, text) = failing(dir.path(), &fmu_table(&fmu, "cs"));
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("SIGSEGV"), "{text}");
}

#[test]
fn an_fmu_printing_to_standard_output_leaves_its_traces_whole() {
    // The worker hands its traces over on its standard output, so the FMU's own prints (here a
    // line every step) must land on standard error instead, not amid the traces.
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 5, None);
    let s = scenario(dir.path(), "s", &fmu_table(&fmu, "cs"), &sedan());
    let (code, out, err) = check(&s);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("analytic vs car7  PASS"), "{out}");
}

#[test]
fn an_fmu_of_a_scenario_not_named_needs_consent() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, None);
    scenario(
        &dir.path().join("found"),
        "s",
        &fmu_table(&fmu, "cs"),
        &sedan(),
    );
    let folder = dir.path().join("found");
    let (code, out, err) = twincar(&["check", folder.to_str().unwrap(), "--no-report"]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("refusing to run") && err.contains("FMU "),
        "{err}"
    );
    let (code, out, err) = twincar(&[
        "check",
        folder.to_str().unwrap(),
        "--no-report",
        "--allow-external",
    ]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn an_unknown_key_of_an_fmu_table_is_refused_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 2, 0, None);
    let table =
        fmu_table(&fmu, "cs").replace("instance = \"cs\"", "instance = \"cs\"\nsolver = \"cvode\"");
    let (code, text) = failing(dir.path(), &table);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("unknown field `solver`"), "{text}");
    let unmapped = fmu_table(&fmu, "cs").replace("tyre_rr = \"tyre_rr.Fz\"\n", "");
    let (code, text) = failing(dir.path(), &unmapped);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("fmu.car7.outputs") && text.contains("missing tyre_rr"),
        "{text}"
    );
}

#[test]
fn inspect_lists_variables_capabilities_and_a_skeleton() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "car7", 3, 0, None);
    let (code, out, err) = twincar(&["fmu", "inspect", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("car7 (FMI 3.0)"), "{out}");
    assert!(
        out.contains("Co-Simulation: binary for x86_64-linux; inputs first-order held"),
        "{out}"
    );
    assert!(
        out.contains("Model Exchange: binary for x86_64-linux; 14 states"),
        "{out}"
    );
    let row = out.lines().find(|l| l.starts_with("m_body ")).unwrap();
    assert_eq!(
        row.split_whitespace().collect::<Vec<_>>(),
        ["m_body", "parameter", "tunable", "Float64", "kg", "1200.0"]
    );
    assert!(
        out.contains("[fmu.car7.inputs]") && out.contains("height_fl = \"\""),
        "{out}"
    );
    assert!(out.contains("tyre_rr = \"\"  # N"), "{out}");
}

/// The exported FMU runs twincar's linear car (its parts' slopes at rest, as the analytic build),
/// so on a car with parts and without `linearise` it is an equation check against the analytic
/// build, and passes as one; a foreign FMU is not known to be linear, so against the analytic
/// build the same car is a linearisation check.
#[test]
fn the_exported_fmu_is_a_linear_build_and_a_foreign_fmu_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let unlinearised = |name: &str| {
        let file = root().join(format!("scenarios/{name}.toml"));
        let text = std::fs::read_to_string(&file)
            .unwrap()
            .replace("linearise = true", "linearise = false");
        assert!(text.contains("linearise = false"), "{name} linearises");
        (twincar::Scenario::from_toml(&text, &file).unwrap(), text)
    };
    let (export, text) = unlinearised("sedan-fmu-export");
    let vehicle = export.load_vehicle().unwrap();
    assert!(!vehicle.is_linear(), "the sedan has nonlinear parts");
    let check_of =
        |s: &twincar::Scenario, a: &str, b: &str| twincar::harness::check_of(s, &vehicle, a, b);
    use twincar::compare::Check;
    assert_eq!(check_of(&export, "analytic", "exported"), Check::Equation);
    let (import, _) = unlinearised("sedan-fmu-import");
    assert_eq!(check_of(&import, "analytic", "car7"), Check::Linearisation);
    // Run as a user runs it: an equation check that passes, not "the linear model holds".
    let absolute = root().join("scenarios").display().to_string();
    let file = dir.path().join("unlinearised.toml");
    std::fs::write(
        &file,
        text.replace("\"vehicles/", &format!("\"{absolute}/vehicles/"))
            .replace("\"roads/", &format!("\"{absolute}/roads/")),
    )
    .unwrap();
    let (code, out, err) = check(&file);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("analytic vs exported  PASS"), "{out}");
    assert!(!out.contains("linearisation check"), "{out}");
}
