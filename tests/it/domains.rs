//! Numeric domains: every value outside its stated range is refused when its file is read, naming
//! the file, the key and the range, before anything is built, allocated or written. One test per
//! case that once passed loading and then spun, aborted on allocation or failed mid-build.

use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::limits;
use twincar::road::crg::CrgSurface;
use twincar::road::erd::Erd;
use twincar::road::RoadSpec;
use twincar::scenario::Scenario;
use twincar::sweep::Sweep;
use twincar::vehicle::Vehicle;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped(path: &str) -> PathBuf {
    root().join("scenarios").join(path)
}

/// The sedan with one `key = value` line replaced (the first that starts with `key =`).
fn sedan_with(key: &str, value: &str) -> String {
    let text = crate::common::SEDAN;
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key} =")))
        .unwrap_or_else(|| panic!("the sedan has a `{key}` line"));
    text.replacen(line, &format!("{key} = {value}"), 1)
}

fn twincar(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `check SCENARIO --out DIR` on a scenario written in a fresh folder: (exit code, stderr,
/// whether DIR exists afterwards).
fn check_scenario(body: &str, extra: &[(&str, &str)]) -> (i32, String, bool) {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in extra {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let text = body
        .replace("SEDAN", &crate::common::sedan_path())
        .replace("ROADS", &shipped("roads").to_string_lossy());
    let file = dir.path().join("case.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("report");
    let (code, err) = twincar(&[
        "check",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (code, err, out.exists())
}

const BUMP: &str = "vehicle = \"SEDAN\"\nroad = \"ROADS/bump-left.toml\"\nspeed = \"10 m/s\"\nbuilds = [\"analytic\", \"multibody\"]\n";

/// Exit 2, the message holds every piece, and no report folder.
fn assert_refused(body: &str, extra: &[(&str, &str)], wanted: &[&str]) {
    let (code, err, written) = check_scenario(body, extra);
    assert_eq!(code, 2, "{err}");
    for w in wanted {
        assert!(err.contains(w), "`{w}` missing from: {err}");
    }
    assert!(!written, "a refused check wrote its report folder");
}

// ---- vehicles -------------------------------------------------------------------------------

#[test]
fn a_body_mass_of_1e308_is_refused_with_its_range() {
    let err = Vehicle::from_toml(&sedan_with("mass", "1e308"), "car.toml").unwrap_err();
    assert_eq!(err.location, "key `body.mass`");
    assert!(err.to_string().starts_with("car.toml: "), "{err}");
    assert!(err.rule.contains("[10, 1e6] kg"), "{err}");
    assert!(err.rule.contains("1e308"), "{err}");
}

#[test]
fn a_spring_rate_of_1e_minus_300_is_refused_with_its_range() {
    let err =
        Vehicle::from_toml(&sedan_with("spring_stiffness", "1e-300"), "car.toml").unwrap_err();
    assert_eq!(err.location, "key `front.spring_stiffness`");
    assert!(err.rule.contains("N/m"), "{err}");
}

/// `modes` on a 1e308 mass used to spin in the SVD of a non-finite matrix; it now stops at the
/// loader with exit 2.
#[test]
fn modes_on_a_1e308_vehicle_exits_2_instead_of_spinning() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("big.toml");
    std::fs::write(&file, sedan_with("mass", "1e308")).unwrap();
    let (code, err) = twincar(&["modes", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("big.toml") && err.contains("body.mass"),
        "{err}"
    );
}

/// A sweep that sets a key to 1e308 used to reach the modes of every point (and spin there).
#[test]
fn a_sweep_level_of_1e308_is_refused_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            "scenario = {:?}\n[[vary]]\nkey = \"body.mass\"\nvalues = [1200.0, 1e308]\n",
            shipped("sedan-bump-left.toml")
        ),
    )
    .unwrap();
    let err = Sweep::load(&file).unwrap_err().to_string();
    assert!(
        err.contains("sweep.toml") && err.contains("point 1"),
        "{err}"
    );
    assert!(err.contains("[10, 1e6] kg"), "{err}");
}

/// A car inside every parameter range can still be too stiff for the step: its fastest mode must
/// lie below the step's Nyquist frequency (0.1 kg wheels on 1e9 N/m tyres ring at 16 kHz).
#[test]
fn a_mode_above_the_nyquist_frequency_of_dt_is_refused_naming_both_files() {
    let stiff = sedan_with("unsprung_mass", "0.1").replace("200000.0", "1e9");
    let body = BUMP.replace("SEDAN", "stiff.toml");
    let (code, err, written) = check_scenario(&body, &[("stiff.toml", &stiff)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("case.toml") && err.contains("stiff.toml"),
        "{err}"
    );
    assert!(err.contains("key `dt`") && err.contains("Nyquist"), "{err}");
    assert!(!written);
}

// ---- speeds and sample counts ---------------------------------------------------------------

#[test]
fn a_speed_of_1e9_km_h_is_refused_with_the_speed_range() {
    let e = twincar::speed::parse_speed("1e9 km/h")
        .unwrap_err()
        .to_string();
    assert!(e.contains("[0.1, 150] m/s"), "{e}");
    assert_refused(
        &BUMP.replace("10 m/s", "1e9 km/h"),
        &[],
        &["case.toml", "key `speed`", "150"],
    );
}

/// 5 s of road at dt = 1e-6 is 5 000 001 samples: more than a run may hold.
#[test]
fn a_step_that_gives_too_many_samples_is_refused_before_any_build() {
    assert_refused(
        &format!("{}dt = 1e-6\n", BUMP.replace("multibody", "nonlinear")),
        &[],
        &["case.toml", "key `dt`", "5000000"],
    );
}

#[test]
fn a_duration_that_gives_too_many_samples_is_refused_at_load() {
    let err = Scenario::from_toml(&format!("{BUMP}duration = 1e6\n"), Path::new("case.toml"))
        .unwrap_err();
    assert_eq!(err.location, "key `duration`");
    assert!(err.rule.contains("limit of 5000000"), "{err}");
}

#[test]
fn a_road_length_of_1e9_is_refused_at_load() {
    let text = "[[layer]]\nkind = \"sine\"\namplitude = 0.01\nwavelength = 10.0\nlength = 1e9\n";
    let err = RoadSpec::from_toml(text, "long.toml").unwrap_err();
    assert_eq!(err.location, "layer 1, key `length`");
    assert!(err.rule.contains("1e7"), "{err}");
}

#[test]
fn a_lead_in_of_1e9_is_refused_at_load() {
    let text = "lead_in = 1e9\n[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.05\nlength = 0.5\npath = \"both\"\n";
    let err = RoadSpec::from_toml(text, "long.toml").unwrap_err();
    assert_eq!(err.location, "key `lead_in`");
}

/// 1 km at 1 µm is 1e9 samples of a generated road.
#[test]
fn an_iso8608_spacing_that_gives_too_many_samples_is_refused_at_load() {
    let text = "[[layer]]\nkind = \"iso8608\"\nclass = \"C\"\nlength = 1000.0\nspacing = 1e-6\n";
    let err = RoadSpec::from_toml(text, "random.toml").unwrap_err();
    assert_eq!(err.location, "layer 1, key `spacing`");
    assert!(err.rule.contains("limit of 5000000"), "{err}");
}

#[test]
fn road_generate_at_a_nanometre_spacing_is_refused_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.csv");
    let road = shipped("roads/bump-left.toml");
    let (code, err) = twincar(&[
        "road",
        "generate",
        road.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--spacing",
        "1e-9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bump-left.toml") && err.contains("limit"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn an_erd_sample_count_beyond_the_limit_is_refused_before_allocating() {
    let text = "ERDFILEV2.00\n1, 1000000000000000000, -1, 1, 5, 0.25, -1\nEND\n0.0\n";
    let err = Erd::parse(text, Path::new("huge.erd")).unwrap_err();
    assert_eq!(err.location, "line 2");
    assert!(err.rule.contains("limit of 5000000"), "{err}");
}

#[test]
fn a_sweep_grid_beyond_the_point_limit_is_refused_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            "scenario = {:?}\n[[vary]]\nkey = \"front.damping\"\nscale = {{ from = 0.5, to = 1.5, steps = 1000 }}\n\
             [[vary]]\nkey = \"rear.damping\"\nscale = {{ from = 0.5, to = 1.5, steps = 1000 }}\n",
            shipped("sedan-bump-left.toml")
        ),
    )
    .unwrap();
    let err = Sweep::load(&file).unwrap_err().to_string();
    assert!(
        err.contains("sweep.toml") && err.contains("1000000 points"),
        "{err}"
    );
    assert!(err.contains(&limits::MAX_SWEEP_POINTS.to_string()), "{err}");
}

#[test]
fn a_sweep_step_count_of_1e12_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            "scenario = {:?}\n[[vary]]\nkey = \"front.damping\"\nscale = {{ from = 0.5, to = 1.5, steps = 1000000000000 }}\n",
            shipped("sedan-bump-left.toml")
        ),
    )
    .unwrap();
    let err = Sweep::load(&file).unwrap_err().to_string();
    assert!(err.contains("scale.steps"), "{err}");
}

#[test]
fn ride_min_rate_beyond_its_range_is_refused() {
    let (code, err) = twincar(&[
        "ride",
        shipped("roads/belgian-block/belgian_block_wheelpaths.csv")
            .to_str()
            .unwrap(),
        "--vehicle",
        &crate::common::sedan_path(),
        "--speed",
        "10 m/s",
        "--min-rate",
        "1e12",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--min-rate") && err.contains("Hz"), "{err}");
}

#[test]
fn iri_at_a_spacing_too_fine_for_its_start_up_buffer_is_an_error() {
    let err = twincar::indices::iri::IriStream::new(0.0, 1e-300, 100.0)
        .err()
        .unwrap();
    assert!(err.to_string().contains("at least"), "{err}");
}

/// `twincar simulate` of `vehicle` over the shipped left bump at 10 m/s with `extra` arguments,
/// into a file of a fresh folder: the exit code, stderr, and whether the file exists afterwards.
fn simulate_bump(vehicle: &Path, extra: &[&str]) -> (i32, String, bool) {
    let (code, err, written) = simulate_bump_csv(vehicle, extra);
    (code, err, written.is_some())
}

/// [`simulate_bump`] with the file's text, if it was written.
fn simulate_bump_csv(vehicle: &Path, extra: &[&str]) -> (i32, String, Option<String>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let road = shipped("roads/bump-left.toml");
    let mut args = vec![
        "simulate",
        "--vehicle",
        vehicle.to_str().unwrap(),
        "--road",
        road.to_str().unwrap(),
        "--speed",
        "10 m/s",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, err) = twincar(&args);
    (code, err, std::fs::read_to_string(&out).ok())
}

#[test]
fn simulate_refuses_a_run_beyond_the_streamed_limit_without_writing() {
    let sedan = PathBuf::from(crate::common::sedan_path());
    let (code, err, written) = simulate_bump(&sedan, &["--duration", "1e7", "--dt", "1e-3"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--duration") && err.contains("1000000000"),
        "{err}"
    );
    assert!(!written);
}

#[test]
fn simulate_refuses_a_held_run_beyond_the_sample_limit() {
    let sedan = PathBuf::from(crate::common::sedan_path());
    let (code, err, written) =
        simulate_bump(&sedan, &["--engine", "multibody", "--duration", "1e5"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("limit of 5000000"), "{err}");
    assert!(!written);
}

/// `check` counted a run's samples with an absolute allowance (+1e-9) and `simulate` with a
/// relative one (×(1 + 1e-12)): 4.999999999997 s at 1 ms is 4999.999999997 steps, which the first
/// floored to 5000 samples and the second rounded up to the 5 s instant, 5001. Both now count
/// through `limits::samples_over`: the 3 ps short of 5 s is rounding, and the 5 s instant is in.
#[test]
fn simulate_and_check_give_a_run_the_same_samples() {
    let (duration, dt) = ("4.999999999997", "1e-3");
    let (vehicle, road) = (
        PathBuf::from(crate::common::sedan_path()),
        shipped("roads/bump-left.toml"),
    );
    let (code, err, csv) = simulate_bump_csv(&vehicle, &["--duration", duration, "--dt", dt]);
    assert_eq!(code, 0, "{err}");
    let simulated = csv.unwrap_or_default().lines().count() - 1;
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::from_toml(
        &format!(
            "vehicle = {vehicle:?}\nroad = {road:?}\nspeed = \"10 m/s\"\nduration = {duration}\n\
             dt = {dt}\nbuilds = [\"analytic\", \"multibody\"]\n"
        ),
        &dir.path().join("case.toml"),
    )
    .unwrap();
    let (car, surface) = twincar::harness::load_inputs(&scenario).unwrap();
    let checked = twincar::harness::wheel_inputs(&scenario, &car, surface.as_ref())
        .unwrap()
        .len();
    assert_eq!((simulated, checked), (5001, 5001));
}

// ---- OpenCRG --------------------------------------------------------------------------------

fn belgian() -> Vec<u8> {
    std::fs::read(shipped("roads/belgian-block/belgian_block.crg")).unwrap()
}

/// The Belgian block with one header line replaced.
fn belgian_with(from: &str, to: &str) -> Vec<u8> {
    let bytes = belgian();
    let at = bytes
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap_or_else(|| panic!("`{from}` is in the file"));
    let mut out = bytes[..at].to_vec();
    out.extend_from_slice(to.as_bytes());
    out.extend_from_slice(&bytes[at + from.len()..]);
    out
}

const INCREMENT: &str = "reference_line_increment =  1.0000000000000000e-002";

#[test]
fn a_crg_increment_contradicting_the_u_line_is_refused() {
    for bad in ["0", "-0.01", "1e-300"] {
        let bytes = belgian_with(INCREMENT, &format!("reference_line_increment = {bad}"));
        let err = CrgSurface::parse(&bytes, Path::new("bb.crg")).unwrap_err();
        assert_eq!(err.location, "line 43", "{bad}: {err}");
        assert!(
            err.rule.contains("contradicts the `U:` line"),
            "{bad}: {err}"
        );
    }
}

#[test]
fn a_crg_start_u_of_nan_is_refused() {
    let bytes = belgian_with(
        "reference_line_start_u   =  7.3000000000000000e+002",
        "reference_line_start_u   =  nan",
    );
    let err = CrgSurface::parse(&bytes, Path::new("bb.crg")).unwrap_err();
    assert_eq!(err.location, "line 41");
    assert!(err.rule.contains("not a finite number"), "{err}");
}

/// Without a `U:` line a 1e-300 increment announces 1e303 records.
#[test]
fn a_crg_grid_beyond_the_sample_limit_is_refused_before_allocating() {
    let bytes = belgian_with(INCREMENT, "reference_line_increment = 1e-300");
    let bytes = {
        let from = b"U:reference line u,m,730.000,0.010\n";
        let at = bytes.windows(from.len()).position(|w| w == from).unwrap();
        [&bytes[..at], &bytes[at + from.len()..]].concat()
    };
    let err = CrgSurface::parse(&bytes, Path::new("bb.crg")).unwrap_err();
    assert!(err.rule.contains("limit of 5000000"), "{err}");
}

#[test]
fn an_infinite_crg_cell_is_refused() {
    let mut bytes = belgian();
    let start = bytes
        .windows(73)
        .position(|w| w[..72].iter().all(|&b| b == b'$') && w[72] == b'\n')
        .unwrap()
        + 73;
    // Record 1, channel 2 (long section 1): after the phi channel's 4 bytes.
    bytes[start + 4..start + 8].copy_from_slice(&f32::INFINITY.to_be_bytes());
    let err = CrgSurface::parse(&bytes, Path::new("bb.crg")).unwrap_err();
    assert!(err.to_string().contains("bb.crg"), "{err}");
    assert!(
        err.rule.contains("record 1") && err.rule.contains("inf"),
        "{err}"
    );
}

// ---- scenario settings that used to fail at build time, leaving a report -------------------

#[test]
fn an_empty_channel_list_is_refused_at_load() {
    assert_refused(
        &format!("{BUMP}channels = []\n"),
        &[],
        &["case.toml", "key `channels`", "at least one channel"],
    );
}

#[test]
fn zero_multibody_substeps_are_refused_at_load() {
    assert_refused(
        &format!("{BUMP}[multibody]\nsubsteps = 0\n"),
        &[],
        &["case.toml", "key `multibody.substeps`", "must be 1 to"],
    );
}

/// The inputs' step (the scenario's dt) must be a whole number of multibody physics steps: the
/// multibody build outputs only at its own instants.
#[test]
fn a_dt_that_is_not_a_multiple_of_the_multibody_step_is_refused_at_load() {
    assert_refused(
        &format!("{BUMP}dt = 0.0015\n"),
        &[],
        &["case.toml", "key `dt`", "multiple of the multibody step"],
    );
}

#[test]
fn a_duration_shorter_than_one_step_is_refused_at_load() {
    assert_refused(
        &format!("{BUMP}duration = 1e-9\n"),
        &[],
        &["case.toml", "key `duration`", "at least one step"],
    );
}

#[test]
fn a_bump_height_of_1e308_is_refused_at_load() {
    let road = "[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 1e308\nlength = 0.5\npath = \"left\"\n";
    let body = BUMP.replace("ROADS/bump-left.toml", "tall.toml");
    assert_refused(
        &body,
        &[("tall.toml", road)],
        &["tall.toml", "layer 1, key `height`", "[-10, 10] m"],
    );
}

// ---- numerical build failures name the files ------------------------------------------------

/// A car whose wheel hop (about 400 Hz) is below the Nyquist frequency of the 1 ms step passes
/// loading, but one multibody substep per step (ω·h ≈ 2.6 > 2) diverges: the error names the
/// scenario and the vehicle file.
#[test]
fn a_build_that_diverges_names_the_scenario_and_the_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let stiff = sedan_with("unsprung_mass", "1.0").replace("200000.0", "6e6");
    std::fs::write(dir.path().join("stiff.toml"), stiff).unwrap();
    let text = BUMP
        .replace("SEDAN", "stiff.toml")
        .replace("ROADS", &shipped("roads").to_string_lossy())
        + "[multibody]\nsubsteps = 1\nextrapolate = false\n";
    let file = dir.path().join("case.toml");
    std::fs::write(&file, text).unwrap();
    let scenario = Scenario::load(&file).unwrap();
    let outcome = twincar::harness::run(&scenario, &Default::default()).unwrap();
    let (_, multibody) = &outcome.runs[1];
    let err = multibody
        .as_ref()
        .expect_err("one substep diverges")
        .to_string();
    assert!(
        err.contains("case.toml") && err.contains("stiff.toml"),
        "{err}"
    );
}

// ---- simulate streams -------------------------------------------------------------------------

/// `simulate --engine analytic` streams its rows (2 M rows: 429 MB peak RSS held, 6.6 MB
/// streamed): the streamed samples and lift-off warnings must be the stored run's, bit for bit.
#[test]
fn the_streamed_analytic_run_is_the_stored_run() {
    use twincar::engine::analytic::Analytic;
    use twincar::engine::Engine;
    use twincar::road::{Road, RoadUnderWheels, WheelInputs};
    let car = crate::common::sedan();
    // A 0.3 m kerb at 20 m/s throws the wheels off the road: the warnings are compared too.
    let road = RoadSpec::from_toml(
        "lead_in = 5.0\nlead_out = 20.0\n[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.3\nlength = 0.5\npath = \"left\"\n",
        "kerb.toml",
    )
    .unwrap()
    .build()
    .unwrap();
    let (speed, dt) = (20.0, 1e-3);
    let n = ((road.extent().1 - road.extent().0) / speed / dt) as usize;
    let stored = Analytic::default()
        .run(&car, &WheelInputs::sample(&road, &car, speed, dt, n))
        .unwrap();
    assert!(!stored.warnings.is_empty(), "the kerb lifts a wheel");
    let mut k = 0;
    let warnings = Analytic::default()
        .stream(
            &car,
            &RoadUnderWheels::new(&road, &car, speed, dt),
            n,
            |t, sample| {
                assert_eq!(t.to_bits(), stored.time[k].to_bits());
                for (c, v) in sample.iter().enumerate() {
                    assert_eq!(
                        v.to_bits(),
                        stored.columns[c][k].to_bits(),
                        "sample {k}, channel {c}"
                    );
                }
                k += 1;
                true
            },
        )
        .unwrap();
    assert_eq!(k, n);
    assert_eq!(warnings, stored.warnings);
}

#[test]
fn simulate_multibody_refuses_a_car_too_stiff_for_its_step() {
    let dir = tempfile::tempdir().unwrap();
    let car = dir.path().join("stiff.toml");
    std::fs::write(
        &car,
        sedan_with("unsprung_mass", "0.1").replace("200000.0", "1e9"),
    )
    .unwrap();
    let (code, err, written) = simulate_bump(&car, &["--engine", "multibody"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("stiff.toml") && err.contains("Nyquist"),
        "{err}"
    );
    assert!(!written);
}

/// `converge` runs the multibody build at each listed substep count: 4e9 of them would never end.
#[test]
fn convergence_substeps_beyond_the_substep_limit_are_refused_at_load() {
    let err = Scenario::from_toml(
        &format!(
            "{BUMP}[convergence]\norder = [0.9, 1.1]\nsubsteps = [10, 20, 40, 80, 4000000000]\n"
        ),
        Path::new("case.toml"),
    )
    .unwrap_err();
    assert_eq!(err.location, "key `convergence.substeps`");
    assert!(err.rule.contains("at most 10000"), "{err}");
}
