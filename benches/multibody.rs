//! Steps per second of the multibody build against stepping the same rapier world bare: the
//! build's wrapper (input interpolation, health checks every step, channel extraction) must cost
//! little next to rapier itself. Both sides build the world with `Assembly::new`, so they step an
//! identical world by construction; the bare side only moves the road bodies and calls
//! `PhysicsWorld::step`. A third bench times the per-step health checks alone, and a last pass
//! alternates the two sides to compare them under the same machine load.

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use rapier3d_f64::math::Vector;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;
use twincar::engine::multibody::{Assembly, JointFlavour, MultibodyEngine, MultibodySettings};
use twincar::engine::Engine;
use twincar::road::{Road, Side, WheelInputs};
use twincar::vehicle::Vehicle;

/// The test bump: 0.05 m × 0.5 m half-cosine under the left wheels, 1 m from the start.
struct Bump;

impl Road for Bump {
    fn height(&self, side: Side, x: f64) -> f64 {
        let u = (x - 1.0) / 0.5;
        if side == Side::Left && (0.0..1.0).contains(&u) {
            0.025 * (1.0 - (2.0 * PI * u).cos())
        } else {
            0.0
        }
    }
    fn slope(&self, side: Side, x: f64) -> f64 {
        let u = (x - 1.0) / 0.5;
        if side == Side::Left && (0.0..1.0).contains(&u) {
            0.025 * 2.0 * PI / 0.5 * (2.0 * PI * u).sin()
        } else {
            0.0
        }
    }
    fn extent(&self) -> (f64, f64) {
        (0.0, 100.0)
    }
}

const STEPS: usize = 1000;

/// The textbook sedan, the linear car whose speed the figures in the docs track.
fn sedan() -> Vehicle {
    Vehicle::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/textbook-sedan.toml"
    ))
    .unwrap()
}

fn settings(substeps: usize) -> MultibodySettings {
    MultibodySettings {
        dt: 1e-3,
        substeps,
        joints: JointFlavour::Impulse,
        extrapolate: false,
    }
}

/// The same world as `MultibodyEngine::run` builds, stepped with nothing but rapier calls.
fn bare(car: &Vehicle, settings: &MultibodySettings, inputs: &WheelInputs) -> Vector {
    let mut assembly = Assembly::new(car, settings, inputs.heights_at(0));
    for k in 1..=STEPS {
        let next = inputs.heights_at(k.min(STEPS - 1));
        for (i, h) in assembly.roads.iter().enumerate() {
            let road = &mut assembly.world.bodies[*h];
            let t = road.translation();
            road.set_next_kinematic_translation(Vector::new(t.x, t.y, next[i]));
        }
        assembly.world.step();
    }
    assembly.world.bodies[assembly.chassis].translation()
}

fn steps(c: &mut Criterion) {
    let car = sedan();
    let inputs = WheelInputs::sample(&Bump, &car, 10.0, 1e-3, STEPS);
    let mut group = c.benchmark_group("multibody steps");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);
    for substeps in [1, 10] {
        let settings = settings(substeps);
        let engine = MultibodyEngine::new(settings).unwrap();
        group.bench_with_input(BenchmarkId::new("engine", substeps), &settings, |b, _| {
            b.iter(|| black_box(engine.run(&car, &inputs).unwrap()))
        });
        group.bench_with_input(
            BenchmarkId::new("bare rapier", substeps),
            &settings,
            |b, s| b.iter(|| black_box(bare(&car, s, &inputs))),
        );
    }
    group.finish();
    // What the build adds to every physics step, alone: less sensitive to a loaded machine than
    // the difference of the two timings above. `energy` re-reads the configuration, so this is
    // an upper bound on the per-step checks of `run`.
    let assembly = Assembly::new(&car, &MultibodySettings::default(), [0.0; 4]);
    c.bench_function("multibody health checks per step", |b| {
        b.iter(|| {
            let config = assembly.check(black_box(0.0)).unwrap();
            black_box((config, assembly.energy()))
        })
    });
}

/// Criterion times the two sides minutes apart, and on a shared machine the load changes in
/// between. Alternating single runs and comparing the fastest of each sees both under the same
/// load: the ratio printed is the wrapper's cost.
fn interleaved_ratio() {
    let car = sedan();
    let inputs = WheelInputs::sample(&Bump, &car, 10.0, 1e-3, STEPS);
    for substeps in [1, 10] {
        let settings = settings(substeps);
        let engine = MultibodyEngine::new(settings).unwrap();
        let (mut fastest_engine, mut fastest_bare) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..40 {
            let t = Instant::now();
            black_box(engine.run(&car, &inputs).unwrap());
            fastest_engine = fastest_engine.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            black_box(bare(&car, &settings, &inputs));
            fastest_bare = fastest_bare.min(t.elapsed().as_secs_f64());
        }
        println!(
            "interleaved, {substeps} substep(s): engine {:.0} steps/s, bare rapier {:.0} steps/s, \
             engine time / bare time {:.3}",
            STEPS as f64 / fastest_engine,
            STEPS as f64 / fastest_bare,
            fastest_engine / fastest_bare
        );
    }
}

criterion_group!(benches, steps);

fn main() {
    benches();
    interleaved_ratio();
    Criterion::default().configure_from_args().final_summary();
}
