//! The ride pipeline: interval accounting, symmetry, agreement with the analytic build's own run,
//! the steady-state sine response against the frequency response, and bad input.

use nalgebra::Complex;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;
use twincar::engine::analytic::Analytic;
use twincar::engine::Engine;
use twincar::indices::comfort::{Weighting, WeightingCurve};
use twincar::indices::ride::check::index_traces;
use twincar::indices::ride::stream::Row;
use twincar::indices::ride::{self, Pair, RideRow, Settings, Source, STATISTICS};
use twincar::model::Model;
use twincar::road::{Profile, WheelInputs};

use crate::common::{sedan, sedan_path};

/// Statistic `t` of signal `s` in an interval's values.
fn value(i: &ride::RideInterval, s: usize, t: usize) -> f64 {
    i.values[s * STATISTICS.len() + t]
}

fn rows(n: usize, dx: f64, left: impl Fn(f64) -> f64, right: impl Fn(f64) -> f64) -> Vec<Row> {
    (0..n)
        .map(|k| {
            let x = k as f64 * dx;
            Row {
                distance: x,
                left: left(x),
                right: right(x),
            }
        })
        .collect()
}

/// A rough but deterministic road: a few incommensurate sines per path.
fn rough(x: f64) -> f64 {
    0.004 * (2.0 * PI * x / 7.3).sin()
        + 0.002 * (2.0 * PI * x / 1.9 + 0.4).sin()
        + 0.001 * (x * 5.7).sin()
}

fn drive(rows: Vec<Row>, pair: &Pair, settings: &Settings) -> Vec<RideRow> {
    let mut out = Vec::new();
    ride::run(
        Source::Rows(rows),
        None,
        std::slice::from_ref(pair),
        settings,
        |r| {
            out.push(r.clone());
            Ok(())
        },
        &|_| {},
    )
    .unwrap();
    out
}

#[test]
fn interval_mean_squares_weighted_by_duration_add_up_to_the_whole_run() {
    let pair = Pair::new("sedan", sedan(), 20.0);
    let road = || rows(4001, 0.05, rough, |x| rough(x + 3.0));
    let short = drive(
        road(),
        &pair,
        &Settings {
            interval: 10.0,
            ..Settings::default()
        },
    );
    let whole = drive(
        road(),
        &pair,
        &Settings {
            interval: 1e6,
            ..Settings::default()
        },
    );
    assert_eq!(whole.len(), 1);
    let w = whole[0].pairs[0].unwrap();
    let total: f64 = short.iter().map(|r| r.pairs[0].unwrap().duration).sum();
    assert!((total - w.duration).abs() <= 1e-9 * w.duration);
    // Every raw and weighted RMS (statistics 0 and 2) of every signal.
    for s in 0..4 {
        for t in [0, 2] {
            let sum: f64 = short
                .iter()
                .map(|r| {
                    let i = r.pairs[0].unwrap();
                    value(&i, s, t).powi(2) * i.duration
                })
                .sum();
            let expected = value(&w, s, t).powi(2) * w.duration;
            assert!(
                (sum - expected).abs() <= 1e-12 * expected,
                "signal {s} statistic {t}: {sum} vs {expected}"
            );
        }
        // The VDV's fourth powers add up the same way, and the maximum is the largest.
        let vdv4: f64 = short
            .iter()
            .map(|r| value(&r.pairs[0].unwrap(), s, 3).powi(4))
            .sum();
        assert!((vdv4 - value(&w, s, 3).powi(4)).abs() <= 1e-12 * vdv4);
        let max = short
            .iter()
            .map(|r| value(&r.pairs[0].unwrap(), s, 1))
            .fold(0.0, f64::max);
        assert_eq!(max, value(&w, s, 1));
    }
}

#[test]
fn partial_intervals_follow_the_documented_rules() {
    // 200 m profile from 50 m; the CG starts a = 1.2 m behind the first distance and ends 1.2 m
    // short of the last: the stretch before the first distance is dropped, interval 0 is complete,
    // and the last one ends where the CG stopped.
    let vehicle = sedan();
    let a = vehicle.body.cg_to_front_axle;
    let pair = Pair::new("sedan", vehicle, 20.0);
    let mut profile = rows(4001, 0.05, rough, rough);
    profile.iter_mut().for_each(|r| r.distance += 50.0);
    let out = drive(
        profile,
        &pair,
        &Settings {
            interval: 30.0,
            ..Settings::default()
        },
    );
    let last_cg = 250.0 - a;
    assert_eq!(out.len(), ((last_cg - 50.0) / 30.0).ceil() as usize);
    for (i, r) in out.iter().enumerate() {
        assert!((r.start - (50.0 + 30.0 * i as f64)).abs() < 1e-9);
        let last = i + 1 == out.len();
        assert_eq!(r.complete, !last, "interval {i}");
        let end = if last { last_cg } else { r.start + 30.0 };
        assert!(
            (r.end - end).abs() < 1e-9,
            "interval {i}: end {} vs {end}",
            r.end
        );
        assert!(r.iri.iter().all(Option::is_some));
    }
    // The last interval's duration is the time the CG took to cover its part.
    let d = out.last().unwrap().pairs[0].unwrap().duration;
    let expected = (last_cg - out.last().unwrap().start) / 20.0;
    assert!(
        (d - expected).abs() <= 0.05 / 20.0 + 1e-12,
        "{d} vs {expected}"
    );
}

#[test]
fn a_symmetric_car_on_identical_paths_does_not_roll() {
    let pair = Pair::new("sedan", sedan(), 20.0);
    let out = drive(rows(4001, 0.05, rough, rough), &pair, &Settings::default());
    for r in &out {
        let i = r.pairs[0].unwrap();
        let heave = value(&i, 0, 0);
        assert!(heave > 0.01);
        for t in 0..4 {
            // Roll is driven by the left/right difference only: zero up to the rounding of heights
            // of order 1e-2 m through the recurrence (relative 1e-16, amplified by the modes).
            assert!(
                value(&i, 1, t) <= 1e-12 * heave,
                "roll statistic {t}: {}",
                value(&i, 1, t)
            );
        }
        assert_eq!(r.iri[0], r.iri[1]);
    }
}

/// The streamed pipeline against the analytic build's own run over the same profile at the same
/// instants, both indexed by the same `Indexer`: at 80 km/h and 0.1 m (222 Hz) the pipeline
/// steps once per sample by default and twice with `min_rate` 250 Hz; the wheelbase is 27
/// samples, so the instants and rear-wheel positions coincide exactly either way.
#[test]
fn the_stream_agrees_with_the_analytic_build() {
    let vehicle = sedan();
    let speed = 80.0 / 3.6;
    let dx = 0.1;
    let profile_rows = rows(3001, dx, rough, |x| rough(x + 1.1));
    let pair = Pair::new("sedan", vehicle.clone(), speed);
    for (min_rate, steps) in [(200.0, 1), (250.0, 2)] {
        let settings = Settings {
            min_rate,
            ..Settings::default()
        };
        assert_eq!(settings.steps_per_sample(speed / dx), steps);
        let streamed = drive(profile_rows.clone(), &pair, &settings);

        let profile = Profile {
            distance: profile_rows.iter().map(|r| r.distance).collect(),
            left: profile_rows.iter().map(|r| r.left).collect(),
            right: profile_rows.iter().map(|r| r.right).collect(),
        };
        let dt = dx / speed / steps as f64;
        let n = steps * (profile_rows.len() - 1) + 1;
        let inputs = WheelInputs::sample(&profile, &vehicle, speed, dt, n);
        let traces = Analytic::default().run(&vehicle, &inputs).unwrap();
        let reference = index_traces(
            &traces,
            &settings,
            0.0,
            speed,
            vehicle.body.cg_to_front_axle,
        )
        .unwrap();
        let reference: Vec<_> = reference.into_iter().filter(|i| i.index >= 0).collect();
        assert_eq!(streamed.len(), reference.len());
        for (s, r) in streamed.iter().zip(&reference) {
            let s = s.pairs[0].unwrap();
            for k in 0..ride::N_INDICES {
                let (a, b) = (s.values[k], r.values[k]);
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                    "{steps} step(s): interval {}, value {k}: {a} vs {b}",
                    r.index
                );
            }
        }
    }
}

#[test]
fn each_sample_takes_the_fewest_steps_that_reach_the_rate_and_exceed_the_filters_bound() {
    let at = |min_rate: f64, sample_rate: f64| {
        Settings {
            min_rate,
            ..Settings::default()
        }
        .steps_per_sample(sample_rate)
    };
    assert_eq!(at(200.0, 222.2), 1);
    assert_eq!(at(200.0, 444.4), 1);
    // Exactly 200 Hz would put the 100 Hz band limit on Nyquist: one more step.
    assert_eq!(at(200.0, 200.0), 2);
    assert_eq!(at(200.0, 150.0), 2);
    assert_eq!(at(200.0, 100.0), 3);
    assert_eq!(at(250.0, 222.2), 2);
    assert_eq!(at(1000.0, 222.2), 5);
    // A low min_rate never takes the filters below their bound.
    assert_eq!(at(1.0, 150.0), 2);
}

/// The weighting filters at 222 Hz (the default for a 0.1 m profile at 80 km/h) against ten
/// steps per sample on a rough two-track road. The bilinear map shifts a section's response from
/// f to f·tan(πf/fs)/(πf/fs), a relative error of about (πf/fs)²/3 where the weighting slopes:
/// 0.4 % at 8 Hz, 1 % at the 12 Hz wheel hop, and the weighted accelerations' power lies below
/// that, so the weighted RMS must agree within 1 %. Maxima are of samples, not of the signal,
/// and the raw signals keep content near 100 Hz: they may differ more, bounded here by 3 %.
#[test]
fn indices_at_the_filters_bound_agree_with_a_ten_times_finer_step() {
    let speed = 80.0 / 3.6;
    let road = || rows(10001, 0.1, rough, |x| rough(x + 3.0) + 0.5 * rough(2.3 * x));
    let pair = Pair::new("sedan", sedan(), speed);
    let run = |min_rate| {
        let settings = Settings {
            interval: 100.0,
            min_rate,
            ..Settings::default()
        };
        drive(road(), &pair, &settings)
    };
    let (coarse, fine) = (run(200.0), run(2222.3));
    assert_eq!(coarse.len(), fine.len());
    for (c, f) in coarse.iter().zip(&fine).filter(|(c, _)| c.complete) {
        let (c, f) = (c.pairs[0].unwrap(), f.pairs[0].unwrap());
        for s in 0..4 {
            for (t, tolerance) in [(0, 0.03), (1, 0.03), (2, 0.01), (3, 0.01)] {
                let (a, b) = (value(&c, s, t), value(&f, s, t));
                assert!(
                    (a / b - 1.0).abs() < tolerance,
                    "signal {s} statistic {} at {}: {a} vs {b}",
                    STATISTICS[t],
                    c.start
                );
            }
        }
    }
}

/// A sine road of wavelength λ at speed v excites f = v/λ; in steady state the body's heave
/// acceleration is |H(f)|·A, with H the sum of the four wheels' responses, the rear ones delayed
/// by (a+b)/v, and its weighted RMS |H|·|W(f)|·A/√2, W the digital Wk filter at the run's rate.
/// Intervals of whole periods after 20 s of settling (the slowest transient, the 0.4 Hz weighting
/// high-pass, has decayed by e^-40). Tolerance 1e-3: the profile is piecewise linear at 200
/// samples per wavelength, which scales the fundamental by sinc²(dx/λ) = 1 − 8e-5 and adds
/// harmonics above 200·f that the body does not pass.
#[test]
fn a_sine_road_gives_the_frequency_response_times_the_weighting() {
    let vehicle = sedan();
    let (speed, wavelength, amplitude) = (20.0, 10.0, 0.005);
    let f = speed / wavelength;
    let sine = |x: f64| amplitude * (2.0 * PI * x / wavelength).sin();
    let pair = Pair::new("sedan", vehicle.clone(), speed);
    let out = drive(
        rows(16001, 0.05, sine, sine),
        &pair,
        &Settings {
            interval: 50.0,
            ..Settings::default()
        },
    );

    let model = Model::new(&vehicle);
    let omega = 2.0 * PI * f;
    let h = twincar::frf::wheel_response(&vehicle, &model, (0.0, 0.4), omega);
    let delay = Complex::from_polar(1.0, -omega * vehicle.wheelbase() / speed);
    let total = |row: usize| h[(row, 0)] + h[(row, 1)] + (h[(row, 2)] + h[(row, 3)]) * delay;
    let fs = 1.0 / (0.05 / speed);
    let wk = Weighting::new(WeightingCurve::Wk, fs).unwrap().magnitude(f);
    let heave = total(0).norm() * amplitude / 2f64.sqrt();
    let combined = total(twincar::frf::POINT_ACC).norm() * amplitude / 2f64.sqrt();
    let checked: Vec<_> = out
        .iter()
        .filter(|r| r.start >= 400.0 && r.complete)
        .collect();
    assert!(checked.len() >= 5);
    for r in checked {
        let i = r.pairs[0].unwrap();
        for (name, got, want) in [
            ("heave_acc_rms", value(&i, 0, 0), heave),
            ("heave_acc_wrms", value(&i, 0, 2), heave * wk),
            ("combined_acc_wrms", value(&i, 3, 2), combined * wk),
        ] {
            assert!(
                (got / want - 1.0).abs() < 1e-3,
                "{name} at {}: {got} vs {want}",
                r.start
            );
        }
    }
}

fn twincar(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_input_exits_2_names_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.csv");
    std::fs::write(&good, "distance,left,right\n0,0,0\n0.1,0,0\n").unwrap();
    let cases: [(&str, &str, Vec<String>, Vec<&str>); 5] = [
        (
            "bare-speed",
            "",
            vec!["--speed".into(), "80".into()],
            vec!["no unit"],
        ),
        (
            "header",
            "distance,left,rigth\n0,0,0\n",
            vec!["--speed".into(), "80 km/h".into()],
            vec!["header.csv", "line 1", "rigth"],
        ),
        (
            "order",
            "distance,left,right\n0,0,0\n0.1,0,0\n0.1,0,0\n",
            vec!["--speed".into(), "80 km/h".into()],
            vec!["order.csv", "line 4", "must increase"],
        ),
        (
            "rate",
            "",
            vec!["--speed".into(), "80 km/h".into(), "--min-rate=0".into()],
            vec!["--min-rate", "within [1, 100000] Hz"],
        ),
        (
            "runs",
            "",
            vec![
                "--runs".into(),
                dir.path().join("runs.toml").display().to_string(),
            ],
            vec!["runs.toml", "line 3", "no unit"],
        ),
    ];
    std::fs::write(
        dir.path().join("runs.toml"),
        format!("[[run]]\nvehicle = {:?}\nspeed = \"80\"\n", sedan_path()),
    )
    .unwrap();
    for (name, text, extra, expected) in cases {
        let profile = if text.is_empty() {
            good.clone()
        } else {
            let p = dir.path().join(format!("{name}.csv"));
            std::fs::write(&p, text).unwrap();
            p
        };
        let out = dir.path().join(format!("out-{name}"));
        let mut args = vec!["ride".to_string(), profile.display().to_string()];
        if name != "runs" {
            args.extend(["--vehicle".to_string(), sedan_path()]);
        }
        args.extend(extra);
        args.extend(["--out".to_string(), out.display().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let result = twincar(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{name}: {stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{name}: `{e}` not in {stderr}");
        }
        assert!(!out.exists(), "{name}: {} was written", out.display());
    }
    // The iri command reads with the same rules.
    let out = dir.path().join("iri.csv");
    let result = twincar(&[
        "iri",
        dir.path().join("order.csv").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("line 4"));
    assert!(!out.exists());
}

#[test]
fn packed_output_rows_are_those_rows_of_the_output_map() {
    use twincar::linear::{LinearSystem, OutputMap};
    let system = LinearSystem::new(&sedan());
    let map = OutputMap::new(&system, &system.static_state([0.01, 0.0, -0.02, 0.005]));
    let x: [f64; twincar::model::NX] = std::array::from_fn(|j| (j as f64 * 0.37).sin() * 0.01);
    let (d, rate) = ([0.003, -0.002, 0.001, 0.004], [0.2, -0.1, 0.05, 0.3]);
    // Tyre loads carry the static offset, so their rows check it too.
    let channels = [
        3,
        5,
        twincar::channels::tyre(twincar::vehicle::Corner::RearLeft),
    ];
    let packed = map.rows(channels).eval(&x, &d, &rate);
    for (c, v) in channels.iter().zip(packed) {
        let one = map.channel(*c, &x, &d, &rate);
        assert!(
            (one - v).abs() <= 1e-13 * one.abs().max(1.0),
            "channel {c}: {v} vs {one}"
        );
    }
}

#[test]
fn several_pairs_get_one_column_group_each_and_a_stretch_is_checked_against_multibody() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("road.csv");
    let mut text = String::from("distance,left,right\n");
    for r in rows(1201, 0.05, rough, |x| rough(x + 2.0)) {
        text.push_str(&format!("{},{},{}\n", r.distance, r.left, r.right));
    }
    std::fs::write(&profile, text).unwrap();
    let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ride/sedan-and-truck.toml");
    let out = dir.path().join("out");
    let result = twincar(&[
        "ride",
        profile.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--check-with",
        "multibody",
        "--from",
        "10",
        "--to",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        result.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let csv = std::fs::read_to_string(out.join("ride.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 3 + 2 * ride::N_INDICES + 3);
    assert_eq!(header[..3], ["start [m]", "end [m]", "complete"]);
    assert_eq!(header[3], "heave_acc_rms@sedan_80kmh [m/s^2]");
    assert_eq!(
        header[3 + ride::N_INDICES],
        "heave_acc_rms@truck_60kmh [m/s^2]"
    );
    assert!(header.contains(&"roll_acc_vdv@truck_60kmh [rad/s^1.75]"));
    assert!(header.contains(&"combined_acc_wrms@sedan_80kmh [m/s^2]"));
    assert_eq!(header[header.len() - 1], "iri_mean [m/km]");
    // 60 m of road: intervals [0, 10) … [50, 60), the last partial.
    assert_eq!(csv.lines().count(), 1 + 6);
    assert!(out.join("ride.svg").exists());
    // Two pairs × two 10 m intervals of the stretch × every index, each with a finite value from
    // both builds.
    let check = std::fs::read_to_string(out.join("check.csv")).unwrap();
    assert_eq!(check.lines().count(), 1 + 2 * 2 * ride::N_INDICES);
    for line in check.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        for v in &cells[5..8] {
            assert!(v.parse::<f64>().unwrap().is_finite(), "{line}");
        }
    }
    assert!(String::from_utf8_lossy(&result.stdout).contains("combined_acc_vdv"));
}

/// A profile of `n` rows at 0.25 m on one path, with row `k` (file line k + 2) replaced.
fn profile_with(dir: &Path, name: &str, n: usize, k: usize, row: &str) -> std::path::PathBuf {
    let mut text = String::from("distance,elevation\n");
    for i in 0..n {
        if i == k {
            text.push_str(row);
        } else {
            text.push_str(&format!(
                "{},{}",
                i as f64 * 0.25,
                1e-3 * (i as f64 * 0.3).sin()
            ));
        }
        text.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `iri` and `ride` on `profile`; both must exit 2, write nothing and say each of `expected`.
fn both_refuse(profile: &Path, expected: &[&str]) -> Vec<String> {
    let dir = profile.parent().unwrap();
    let (iri_out, ride_out) = (dir.join("iri-out.csv"), dir.join("ride-out"));
    let runs = [
        twincar(&[
            "iri",
            profile.to_str().unwrap(),
            "--out",
            iri_out.to_str().unwrap(),
        ]),
        twincar(&[
            "ride",
            profile.to_str().unwrap(),
            "--vehicle",
            &sedan_path(),
            "--speed",
            "80 km/h",
            "--out",
            ride_out.to_str().unwrap(),
        ]),
    ];
    let mut messages = Vec::new();
    for result in runs {
        let stderr = String::from_utf8_lossy(&result.stderr).to_string();
        assert_eq!(result.status.code(), Some(2), "{stderr}");
        for e in expected {
            assert!(stderr.contains(e), "`{e}` not in {stderr}");
        }
        messages.push(stderr);
    }
    assert!(!iri_out.exists() && !ride_out.exists());
    messages
}

#[test]
fn a_malformed_record_is_reported_at_its_own_line() {
    // Line 502 has three fields: the streaming reader named line 501, the row before.
    let dir = tempfile::tempdir().unwrap();
    let p = profile_with(dir.path(), "fields.csv", 600, 500, "125,0,7");
    for message in both_refuse(&p, &["line 502:", "3 fields"]) {
        assert!(!message.contains("line 501"), "{message}");
    }
}

#[test]
fn a_refused_profile_is_named_once_and_not_as_the_output() {
    // `iri` said `cannot write <--out>: <profile>: …` and `ride` named the profile twice.
    let dir = tempfile::tempdir().unwrap();
    let p = profile_with(dir.path(), "word.csv", 600, 500, "125,abc");
    for message in both_refuse(
        &p,
        &["line 502, column `elevation`", "`abc` is not a number"],
    ) {
        assert!(!message.contains("cannot write"), "{message}");
        assert_eq!(message.matches("word.csv").count(), 1, "{message}");
    }
}

#[test]
fn heights_and_distances_beyond_the_profile_domain_are_refused_where_they_are() {
    // A 1e308 height surfaced as `IRI: sample 499 … NaN`; a 1e308 distance made the resampler
    // try to fill 1e308 m.
    let dir = tempfile::tempdir().unwrap();
    let high = profile_with(dir.path(), "high.csv", 600, 500, "125,1e308");
    both_refuse(
        &high,
        &[
            "line 502, column `elevation`",
            "height `1e308`",
            "beyond ±10000 m",
        ],
    );
    let far = profile_with(dir.path(), "far.csv", 600, 599, "1e308,0");
    for message in both_refuse(&far, &["line 601, column `distance`", "beyond ±1e7 m"]) {
        // No 309-digit number anywhere in the message.
        assert!(!message.contains(&"0".repeat(30)), "{message}");
    }
    // The bound is in metres, after the units: 15 000 mm is a 15 m height and is read.
    let mm = dir.path().join("mm.csv");
    std::fs::write(&mm, "distance,elevation\n0,0\n0.25,15000\n0.5,0\n").unwrap();
    let road = dir.path().join("mm.toml");
    std::fs::write(
        &road,
        "[[layer]]\nkind = \"measured\"\nfile = \"mm.csv\"\nunits = \"mm\"\n",
    )
    .unwrap();
    let p = twincar::road::spec::profile_of(&road, None).unwrap();
    assert_eq!(p.left.iter().copied().fold(0.0, f64::max), 15.0);
    std::fs::write(&mm, "distance,elevation\n0,0\n0.25,15000\n0.5,0\n").unwrap();
    std::fs::write(
        &road,
        "[[layer]]\nkind = \"measured\"\nfile = \"mm.csv\"\nunits = \"km\"\n",
    )
    .unwrap();
    let e = twincar::road::spec::profile_of(&road, None).unwrap_err();
    assert_eq!(e.location, "line 3, column `elevation`", "{e}");
    assert!(e.rule.contains("1.5e7 m"), "{e}");
}

#[test]
fn a_gap_of_more_than_a_hundred_first_steps_is_refused() {
    // A 999 km gap was interpolated silently by `ride` and `iri`.
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("distance,elevation\n");
    for i in 0..10 {
        text.push_str(&format!("{},0\n", i as f64 * 0.25));
    }
    text.push_str("999000,0\n999000.25,0\n");
    let p = dir.path().join("gap.csv");
    std::fs::write(&p, &text).unwrap();
    both_refuse(
        &p,
        &[
            "line 12, column `distance`",
            "a gap of",
            "split the file at the gap",
        ],
    );
    // The in-memory reader (a road file's measured layer) refuses it by the same rule.
    let e = twincar::road::table::Table::read_csv(&p, twincar::road::table::Scales::METRES)
        .unwrap_err();
    assert_eq!(e.location, "line 12, column `distance`");
    // 100 first steps is still a dropout that may be bridged.
    let mut text = String::from("distance,elevation\n0,0\n0.25,0\n0.5,0\n");
    text.push_str(&format!("{},0\n", 0.5 + 100.0 * 0.25));
    std::fs::write(&p, &text).unwrap();
    assert!(
        twincar::road::table::Table::read_csv(&p, twincar::road::table::Scales::METRES).is_ok()
    );
}

#[test]
fn check_with_reports_indices_zero_to_rounding_as_such() {
    // One path under both wheels of a symmetric car: roll is zero in both builds up to rounding
    // (~1e-17), and its relative difference was printed as 9.997e-1.
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("road.csv");
    let mut text = String::from("distance,elevation\n");
    for r in rows(801, 0.05, rough, rough) {
        text.push_str(&format!("{},{}\n", r.distance, r.left));
    }
    std::fs::write(&profile, text).unwrap();
    let out = dir.path().join("out");
    let result = twincar(&[
        "ride",
        profile.to_str().unwrap(),
        "--vehicle",
        &sedan_path(),
        "--speed",
        "80 km/h",
        "--check-with",
        "multibody",
        "--from",
        "5",
        "--to",
        "25",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert_eq!(
        result.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let line = |name: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} in {stdout}"))
            .to_string()
    };
    for index in [
        "roll_acc_rms",
        "roll_acc_max",
        "roll_acc_wrms",
        "roll_acc_vdv",
    ] {
        assert!(line(index).contains("zero to rounding"), "{stdout}");
    }
    // Heave and pitch are real responses and keep their figure (about 1 % on this road).
    for index in ["heave_acc_rms", "pitch_acc_wrms"] {
        let w: f64 = line(index)
            .split_whitespace()
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(w > 0.0 && w < 0.1, "{index}: {w}");
    }
    let check = std::fs::read_to_string(out.join("check.csv")).unwrap();
    for row in check.lines().filter(|l| l.contains(",roll_acc_")) {
        assert!(row.ends_with(','), "{row}");
    }
}
