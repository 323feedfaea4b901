//! Speed of the analytic build's state recurrence (target: ≥ 20 million samples/s on one core) and
//! of a whole run with every channel.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::time::Instant;
use twincar::engine::analytic::Analytic;
use twincar::engine::Engine;
use twincar::linear::{Discretisation, LinearSystem, Step, Stepper};
use twincar::road::WheelInputs;
use twincar::vehicle::Vehicle;

const SAMPLES: usize = 100_000;

/// The textbook sedan, the linear car whose speed the figures in the docs track.
fn sedan() -> Vehicle {
    Vehicle::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/textbook-sedan.toml"
    ))
    .unwrap()
}

/// A smooth two-track road sampled at 1 kHz, as plain per-sample height quadruples.
fn heights() -> Vec<[f64; 4]> {
    (0..SAMPLES)
        .map(|k| {
            let t = k as f64 * 1e-3;
            [
                0.01 * (7.0 * t).sin(),
                0.01 * (5.0 * t).cos(),
                0.01 * (7.0 * t - 1.0).sin(),
                0.01 * (5.0 * t - 1.0).cos(),
            ]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let vehicle = sedan();
    let system = LinearSystem::new(&vehicle);
    let disc = Discretisation::exact(&system.state_space, 1e-3);
    let road = heights();

    // A plain measurement first, so the figure the target speaks of is printed as such.
    let start = Instant::now();
    let mut stepper = Stepper::new(&disc, road[0]);
    for h in &road[1..] {
        black_box(stepper.step(*h));
    }
    let rate = (SAMPLES - 1) as f64 / start.elapsed().as_secs_f64();
    println!("state recurrence: {:.1} million samples/s", rate / 1e6);

    let mut group = c.benchmark_group("analytic");
    group.throughput(Throughput::Elements(SAMPLES as u64 - 1));
    group.bench_function("state recurrence", |b| {
        b.iter(|| {
            let mut stepper = Stepper::new(&disc, road[0]);
            for h in &road[1..] {
                black_box(stepper.step(black_box(*h)));
            }
        })
    });
    let inputs = WheelInputs {
        dt: 1e-3,
        speed: 20.0,
        height: std::array::from_fn(|i| road.iter().map(|h| h[i]).collect()),
        rate: std::array::from_fn(|_| vec![0.0; SAMPLES]),
    };
    group.bench_function("run with every channel", |b| {
        b.iter_batched(
            || inputs.clone(),
            |inputs| Analytic::default().run(&vehicle, &inputs).unwrap(),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
