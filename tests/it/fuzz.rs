//! Property-based fuzzing of every reader: the shipped files (or small files made from them) with
//! bytes flipped, the text cut short, and numbers replaced by 1e308, -1, nan, inf, 0, 1e-300 or a
//! huge integer. Each reader must return a valid result or an error that names the file: never a
//! panic, an abort or a hang (the sample-count limits bound the work any input can ask for; a case
//! that hangs hangs this test, which is then a real failure). Case counts are bounded so that the
//! file runs in well under a minute in release on two cores; CI runs it with the other tests.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use twincar::error::InputError;
use twincar::model::Model;
use twincar::road::crg::CrgSurface;
use twincar::road::erd::{self, Erd};
use twincar::road::table::{Scales, Table};
use twincar::road::{Profile, Road, RoadSpec, Side};
use twincar::scenario::Scenario;
use twincar::sweep::Sweep;
use twincar::vehicle::Vehicle;

fn shipped(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(path)
}

/// What replaces a number: each an edge of some domain.
const NUMBERS: [&str; 10] = [
    "1e308",
    "-1",
    "nan",
    "inf",
    "-inf",
    "0",
    "1e-300",
    "-0.0",
    "99999999999999999999999",
    "18446744073709551616",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Byte at (index mod length) set to the value.
    Flip(usize, u8),
    /// Cut at (index mod length).
    Truncate(usize),
    /// The (index mod count)-th number in the text replaced.
    Number(usize, &'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), proptest::sample::select(NUMBERS.to_vec()))
            .prop_map(|(i, n)| Mutation::Number(i, n)),
    ]
}

/// One to three mutations, applied in order.
fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    proptest::collection::vec(mutation(), 1..=3)
}

/// Spans of the numbers in `bytes`: a digit run with its sign, point and exponent.
fn numbers(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && matches!(bytes[start - 1], b'-' | b'+') {
                start -= 1;
            }
            let mut end = i;
            while end < bytes.len()
                && (bytes[end].is_ascii_digit()
                    || bytes[end] == b'.'
                    || ((bytes[end] == b'e' || bytes[end] == b'E')
                        && end + 1 < bytes.len()
                        && (bytes[end + 1].is_ascii_digit()
                            || bytes[end + 1] == b'-'
                            || bytes[end + 1] == b'+'))
                    || (matches!(bytes[end], b'-' | b'+') && matches!(bytes[end - 1], b'e' | b'E')))
            {
                end += 1;
            }
            spans.push((start, end));
            i = end;
        } else {
            i += 1;
        }
    }
    spans
}

fn apply(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        if bytes.is_empty() {
            break;
        }
        match *m {
            Mutation::Flip(i, b) => {
                let k = i % bytes.len();
                bytes[k] = b;
            }
            Mutation::Truncate(i) => bytes.truncate(i % bytes.len()),
            Mutation::Number(i, n) => {
                let spans = numbers(&bytes);
                if let Some(&(a, b)) = spans.get(i % spans.len().max(1)) {
                    bytes.splice(a..b, n.bytes());
                }
            }
        }
    }
    bytes
}

/// An error must name the file it is about, first in its message: one of `files` when the
/// reader has only those to blame, any file when a mutated path points elsewhere (a scenario
/// whose vehicle path lost a byte is refused naming the path it was given).
fn names_a_file(err: &InputError, files: &[&Path]) -> Result<(), TestCaseError> {
    let text = err.to_string();
    let named = err.file.display().to_string();
    prop_assert!(
        !named.is_empty() && text.starts_with(&named),
        "the error names no file first: {text}"
    );
    prop_assert!(
        files.is_empty() || files.iter().any(|f| err.file == *f),
        "the error names {named}, none of {files:?}: {text}"
    );
    Ok(())
}

/// Runs `check` on `cases` mutations of `original`. The mutations come from a fixed seed, so that
/// CI runs the same bounded set every time (a random seed once drew a 5 M-sample isotropic road
/// that took minutes to generate); `PROPTEST_RNG_SEED=N` explores another set.
fn fuzz(cases: u32, original: &[u8], check: impl Fn(&[u8]) -> Result<(), TestCaseError>) {
    let rng_seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .map_or(RngSeed::Fixed(0), RngSeed::Fixed);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed,
        ..Config::default()
    });
    runner
        .run(&mutations(), |m| check(&apply(original.to_vec(), &m)))
        .unwrap();
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A file beside the shipped ones' folder copy, so that relative paths inside still resolve.
fn temp_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn vehicle_files() {
    for name in ["sedan", "suv", "truck"] {
        let file = shipped(&format!("vehicles/{name}.toml"));
        fuzz(500, &std::fs::read(&file).unwrap(), |bytes| {
            match Vehicle::from_toml(&text(bytes), &file) {
                Ok(v) => {
                    // A valid vehicle is one every command can analyse.
                    let modes = twincar::modes::modes(&Model::new(&v));
                    prop_assert!(modes.is_ok(), "{modes:?}");
                    prop_assert!(modes.unwrap().iter().all(|m| m.natural_hz.is_finite()));
                }
                Err(e) => names_a_file(&e, &[&file])?,
            }
            Ok(())
        });
    }
}

/// A valid road is built and has finite heights at its ends.
fn check_road(spec: Result<RoadSpec, InputError>) -> Result<(), TestCaseError> {
    let built = spec.and_then(|s| s.build());
    match built {
        Ok(road) => {
            let (a, b) = road.extent();
            prop_assert!(a.is_finite() && b.is_finite() && a <= b, "extent {a} {b}");
            for x in [a, 0.5 * (a + b), b] {
                prop_assert!(road.height(Side::Left, x).is_finite());
            }
        }
        Err(e) => names_a_file(&e, &[])?,
    }
    Ok(())
}

#[test]
fn road_files() {
    for name in [
        "bump-left.toml",
        "sine-8hz-in-phase.toml",
        "swept-sine.toml",
        "iso8608-c.toml",
        "bump-on-measured.toml",
    ] {
        let file = shipped(&format!("roads/{name}"));
        fuzz(200, &std::fs::read(&file).unwrap(), |bytes| {
            check_road(RoadSpec::from_toml(&text(bytes), &file))
        });
    }
}

#[test]
fn scenario_files() {
    for name in [
        "sedan-bump-left.toml",
        "sedan-sine-1hz-in-phase.toml",
        "sedan-three-builds.toml",
    ] {
        let file = shipped(name);
        fuzz(300, &std::fs::read(&file).unwrap(), |bytes| {
            let loaded = Scenario::from_toml(&text(bytes), &file).and_then(|s| {
                // A valid scenario's inputs can be made: vehicle, road and the samples.
                let (vehicle, road) = twincar::harness::load_inputs(&s)?;
                twincar::harness::wheel_inputs(&s, &vehicle, road.as_ref()).map(|i| i.len())
            });
            match loaded {
                Ok(n) => prop_assert!(n >= 2 && n <= twincar::limits::MAX_SAMPLES),
                Err(e) => names_a_file(&e, &[])?,
            }
            Ok(())
        });
    }
}

#[test]
fn sweep_files() {
    let file = shipped("sweeps/sedan-damping.toml");
    fuzz(300, &std::fs::read(&file).unwrap(), |bytes| {
        match Sweep::from_toml(&text(bytes), &file) {
            Ok(s) => prop_assert!(s.len() >= 1 && s.len() <= twincar::limits::MAX_SWEEP_POINTS),
            Err(e) => names_a_file(&e, &[])?,
        }
        Ok(())
    });
}

/// 200 rows of the Belgian block's wheel paths as `distance,left,right`.
fn small_csv() -> Vec<u8> {
    let full = std::fs::read_to_string(shipped("roads/belgian-block/belgian_block_wheelpaths.csv"))
        .unwrap();
    let mut out = String::from("distance,left,right\n");
    for line in full.lines().skip(1).take(200) {
        let f: Vec<&str> = line.split(',').collect();
        out.push_str(&format!("{},{},{}\n", f[0], f[1], f[2]));
    }
    out.into_bytes()
}

fn check_profile(p: Result<Profile, InputError>, file: &Path) -> Result<(), TestCaseError> {
    match p {
        Ok(p) => {
            prop_assert!(p.len() >= 2);
            prop_assert!(p.left.iter().chain(&p.right).all(|v| v.is_finite()));
            prop_assert!(p.distance.windows(2).all(|w| w[1] > w[0]));
        }
        Err(e) => names_a_file(&e, &[file])?,
    }
    Ok(())
}

#[test]
fn csv_profiles_and_tables() {
    let dir = tempfile::tempdir().unwrap();
    fuzz(500, &small_csv(), |bytes| {
        let file = temp_file(dir.path(), "profile.csv", bytes);
        check_profile(Profile::read_csv(&file), &file)?;
        match Table::read_csv(&file, Scales::METRES) {
            Ok(t) => prop_assert!(t.len() >= 2),
            Err(e) => names_a_file(&e, &[&file])?,
        }
        Ok(())
    });
}

#[test]
fn whitespace_column_files() {
    let full = std::fs::read_to_string(shipped("roads/sorel-544m/profile_1.txt")).unwrap();
    let small: String = full.lines().take(300).map(|l| format!("{l}\n")).collect();
    let dir = tempfile::tempdir().unwrap();
    fuzz(500, small.as_bytes(), |bytes| {
        let file = temp_file(dir.path(), "profile.txt", bytes);
        match Table::read_columns(&file, Scales::METRES) {
            Ok(t) => prop_assert!(t.len() >= 2),
            Err(e) => names_a_file(&e, &[&file])?,
        }
        Ok(())
    });
}

#[test]
fn erd_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = temp_file(dir.path(), "source.csv", &small_csv());
    let profile = Profile::read_csv(&csv).unwrap();
    let source = dir.path().join("source.erd");
    erd::write(&profile, 0.01, "fuzz", &source).unwrap();
    let original = std::fs::read(&source).unwrap();
    let file = dir.path().join("profile.erd");
    fuzz(500, &original, |bytes| {
        match Erd::parse(&text(bytes), &file).and_then(|e| e.to_table(&file, None, None)) {
            Ok(t) => prop_assert!(t.len() >= 2),
            Err(e) => names_a_file(&e, &[&file])?,
        }
        Ok(())
    });
}

fn belgian() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| std::fs::read(shipped("roads/belgian-block/belgian_block.crg")).unwrap())
}

/// Where the binary data block starts (after the `$$$$…` line).
fn data_start(bytes: &[u8]) -> usize {
    bytes
        .windows(73)
        .position(|w| w[..72].iter().all(|&b| b == b'$') && w[72] == b'\n')
        .unwrap()
        + 73
}

fn check_crg(bytes: &[u8], file: &Path) -> Result<(), TestCaseError> {
    match CrgSurface::parse(bytes, file) {
        Ok(s) => {
            prop_assert!(s.nu * s.nv <= twincar::limits::MAX_SAMPLES);
            let p = s.wheel_paths(1.5, 0.0);
            prop_assert!(p.left.iter().chain(&p.right).all(|v| v.is_finite()));
        }
        Err(e) => names_a_file(&e, &[file])?,
    }
    Ok(())
}

/// Mutations of the header (numbers, bytes, a cut) on the whole binary file, and of the data
/// block's bytes (a flipped byte can make any float, infinities and NaN included).
#[test]
fn crg_binary_files() {
    let bytes = belgian();
    let start = data_start(bytes);
    let file = Path::new("belgian_block.crg");
    fuzz(100, &bytes[..start], |header| {
        let mut whole = header.to_vec();
        whole.extend_from_slice(&bytes[start..]);
        check_crg(&whole, file)
    });
    let mut runner = TestRunner::new(Config {
        cases: 100,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(
            &proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
            |flips| {
                let mut whole = bytes.to_vec();
                let n = whole.len() - start;
                for (i, b) in flips {
                    whole[start + i % n] = b;
                }
                check_crg(&whole, file)
            },
        )
        .unwrap();
}

/// The first 51 records (u from 730 to 730.5 m) as compact text (KRFI), mutated anywhere.
#[test]
fn crg_text_files() {
    let bytes = belgian();
    let start = data_start(bytes);
    let channels = 342;
    let records = 51;
    let mut out = text(&bytes[..start]).replace("#:KRBI", "#:KRFI").replace(
        "reference_line_end_u     =  7.4000000000000000e+002",
        "reference_line_end_u     =  7.3050000000000000e+002",
    );
    for k in 0..channels * records {
        let v = f32::from_be_bytes(bytes[start + 4 * k..start + 4 * k + 4].try_into().unwrap());
        out.push_str(&format!("{v:>10.6}"));
        if k % 7 == 6 {
            out.push('\n');
        }
    }
    let file = Path::new("belgian_text.crg");
    check_crg(out.as_bytes(), file).unwrap();
    fuzz(200, out.as_bytes(), |b| check_crg(b, file));
}

/// The numeric substitution finds every number, with its sign and exponent.
#[test]
fn numbers_are_found_whole() {
    let text = b"mass = 1200.0 # kg\nx = -1.5e-3, y = 7\n";
    let spans: Vec<&[u8]> = numbers(text).iter().map(|&(a, b)| &text[a..b]).collect();
    assert_eq!(spans, [&b"1200.0"[..], b"-1.5e-3", b"7"]);
    let replaced = apply(text.to_vec(), &[Mutation::Number(1, "1e308")]);
    assert_eq!(replaced, b"mass = 1200.0 # kg\nx = 1e308, y = 7\n");
}
