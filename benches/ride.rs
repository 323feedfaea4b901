//! Throughput of the ride pipeline, in profile samples per second (one sample = one row of the
//! two-path profile, whatever number of steps the car takes per row).
//!
//! * end to end: read a 1 M-row CSV, simulate, index, IRI, write ride.csv (all threads);
//! * simulation + indexing alone: [`ride::drive`] on rows in memory, one thread;
//! * the same model through scipy.signal.lsim (`benches/ride_reference.py`), as a ratio.
//!
//! Targets: end to end ≥ 5 M samples/s on the 2-core machine; simulation + indexing ≥ 20 M/s per
//! core. Figures are the best of several repetitions (the machine is shared). Run with
//! `cargo bench --bench ride`; the reference needs `pip install numpy scipy` once beforehand.

use std::f64::consts::PI;
use std::io::Write;
use std::time::Instant;
use twincar::indices::ride::stream::{CsvRows, Row};
use twincar::indices::ride::{self, Pair, Settings, Source};
use twincar::vehicle::Vehicle;

const SAMPLES: usize = 1_000_000;
const REPEATS: usize = 5;

fn rows(spacing: f64) -> Vec<Row> {
    (0..SAMPLES)
        .map(|k| {
            let x = k as f64 * spacing;
            let z = |phase: f64| {
                0.004 * (2.0 * PI * x / 7.3 + phase).sin()
                    + 0.002 * (2.0 * PI * x / 1.9).sin()
                    + 0.001 * (5.7 * x + phase).sin()
            };
            Row {
                distance: x,
                left: z(0.0),
                right: z(1.0),
            }
        })
        .collect()
}

fn best(mut f: impl FnMut()) -> f64 {
    (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let sedan = Vehicle::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/textbook-sedan.toml"
    ))
    .unwrap();
    let speed = 80.0 / 3.6;
    let pair = Pair::new("sedan", sedan, speed);
    let dir = tempfile::tempdir().unwrap();
    println!(
        "ride pipeline, {SAMPLES} two-path profile samples, sedan at 80 km/h, best of {REPEATS}"
    );
    // 0.05 m gives 444 Hz and 0.1 m 222 Hz: one step per sample each at the default min_rate;
    // 0.1 m at min_rate 250 Hz takes two.
    for (spacing, min_rate) in [(0.05, None), (0.1, None), (0.1, Some(250.0))] {
        let defaults = Settings::default();
        let settings = Settings {
            min_rate: min_rate.unwrap_or(defaults.min_rate),
            ..defaults
        };
        let profile = rows(spacing);
        let steps = settings.steps_per_sample(speed / spacing) as f64;
        let drive = best(|| {
            let mut n = 0usize;
            ride::drive(
                &pair,
                &settings,
                profile[0],
                spacing,
                profile.iter().copied(),
                |_| {
                    n += 1;
                    true
                },
            )
            .unwrap();
            std::hint::black_box(n);
        });
        if spacing == 0.05 {
            split(&pair, &settings, &profile);
        }
        let path = dir.path().join(format!("profile_{spacing}.csv"));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        writeln!(f, "distance,left,right").unwrap();
        for r in &profile {
            writeln!(f, "{:.3},{:.6},{:.6}", r.distance, r.left, r.right).unwrap();
        }
        drop(f);
        let out = dir.path().join("ride.csv");
        let end_to_end = best(|| {
            let mut w = std::io::BufWriter::new(std::fs::File::create(&out).unwrap());
            writeln!(
                w,
                "{}",
                ride::csv_header(std::slice::from_ref(&pair)).join(",")
            )
            .unwrap();
            ride::run(
                Source::Csv(
                    CsvRows::open(&path, &twincar::indices::ride::stream::Columns::default())
                        .unwrap(),
                ),
                None,
                std::slice::from_ref(&pair),
                &settings,
                |row| {
                    writeln!(w, "{}", ride::csv_record(row).join(","))?;
                    Ok(())
                },
                &|_| {},
            )
            .unwrap();
            w.flush().unwrap();
        });
        let m = |t: f64| SAMPLES as f64 / t / 1e6;
        println!(
            "dx {spacing} m, min_rate {} Hz ({steps} step(s)/sample): simulation+indexing {:.1} M samples/s ({:.1} M steps/s) on one core; end to end {:.1} M samples/s",
            settings.min_rate,
            m(drive),
            m(drive) * steps,
            m(end_to_end)
        );
        if spacing == 0.05 {
            reference(&pair, spacing, drive, dir.path());
        }
    }
}

/// The same model's body accelerations over the same road through scipy.signal.lsim.
fn reference(pair: &Pair, spacing: f64, drive_seconds: f64, dir: &std::path::Path) {
    let system = twincar::linear::LinearSystem::new(&pair.vehicle);
    let ss = &system.state_space;
    let matrix = |m: &dyn Fn(usize, usize) -> f64, r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..c).map(|j| m(i, j)).collect()).collect()
    };
    let json = serde_json::json!({
        "a": matrix(&|i, j| ss.a[(i, j)], 14, 14),
        "b_height": matrix(&|i, j| ss.b_height[(i, j)], 14, 4),
        "b_rate": matrix(&|i, j| ss.b_rate[(i, j)], 14, 4),
        "dt": spacing / pair.speed,
        "delay": pair.vehicle.wheelbase() / pair.speed,
        "samples": SAMPLES,
    });
    let model = dir.join("model.json");
    std::fs::write(&model, json.to_string()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/ride_reference.py");
    match std::process::Command::new("python3")
        .arg(script)
        .arg(&model)
        .output()
    {
        Ok(out) if out.status.success() => {
            let seconds: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
            println!(
                "scipy.signal.lsim, same model and samples: {:.2} M samples/s; twincar drive is {:.0}x faster",
                SAMPLES as f64 / seconds / 1e6,
                seconds / drive_seconds
            );
        }
        Ok(out) => println!(
            "reference skipped: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ),
        Err(e) => println!("reference skipped: python3: {e}"),
    }
}

/// Where one step's time goes: the stepper with its three output rows (in the modal form unless
/// the car's eigenbasis is refused), and the indexing (four weighting filters and the interval
/// accumulator) of precomputed accelerations.
fn split(pair: &Pair, settings: &Settings, profile: &[Row]) {
    use twincar::linear::{Discretisation, FusedStepper, LinearSystem, OutputMap};
    let dt = 0.05 / pair.speed;
    let system = LinearSystem::new(&pair.vehicle);
    let disc = Discretisation::exact(&system.state_space, dt);
    let start = [
        profile[0].left,
        profile[0].right,
        profile[0].left,
        profile[0].right,
    ];
    let acc = OutputMap::new(&system, &system.static_state(start)).rows([3, 4, 5]);
    let lag = (pair.vehicle.wheelbase() / 0.05).round() as usize;
    let mut out = vec![[0.0; 3]; profile.len()];
    let form = if FusedStepper::new(&system, &disc, &acc, start).is_modal() {
        "modal"
    } else {
        "dense"
    };
    let recurrence = best(|| {
        let mut stepper = FusedStepper::new(&system, &disc, &acc, start);
        for k in 1..profile.len() {
            let rear = &profile[k.saturating_sub(lag)];
            out[k - 1] = stepper.step([profile[k].left, profile[k].right, rear.left, rear.right]);
        }
        std::hint::black_box(&out);
    });
    let indexing = best(|| {
        let mut indexer = ride::Indexer::new(settings, 0.0, 1.0 / dt).unwrap();
        let mut n = 0;
        for (k, [h, r, p]) in out.iter().enumerate() {
            n += indexer.push(k as f64 * 0.05, *h, *r, *p).unwrap().is_some() as usize;
        }
        std::hint::black_box(n);
    });
    let m = |t: f64| profile.len() as f64 / t / 1e6;
    println!(
        "  split at one step/sample: {form} recurrence + 3 output rows {:.1} M steps/s; indexing (4 weighting filters, interval sums) {:.1} M steps/s",
        m(recurrence),
        m(indexing)
    );
}
