//! Fixtures and generators shared by the integration tests.

use proptest::prelude::*;
use twincar::road::WheelInputs;
use twincar::vehicle::{Body, Corner, CornerParams, Vehicle};

/// The text of the textbook sedan, the linear reference car of the tests: the shipped sedan's
/// masses, geometry, springs and viscous dampers without its parts (bars, damper curves, stops,
/// lift-off), so that the tests of the linear equations do not move with the shipped car.
pub const SEDAN: &str = include_str!("../../fixtures/textbook-sedan.toml");

/// The textbook sedan's file, for tests that name it in a scenario or on a command line.
pub fn sedan_path() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/textbook-sedan.toml"
    )
    .to_string()
}

/// The textbook sedan: tests that mean "the sedan" load the file, so they cannot drift from it.
pub fn sedan() -> Vehicle {
    Vehicle::load(sedan_path()).unwrap()
}

/// The textbook sedan with anti-roll bars of 30 kN·m/rad front and 12 kN·m/rad rear.
pub fn sedan_with_bars() -> Vehicle {
    let mut car = sedan();
    for c in Corner::ALL {
        car.corners[c.index()].anti_roll_stiffness = if c.is_front() { 30000.0 } else { 12000.0 };
    }
    car
}

/// The largest magnitude of the channel `channel` over a run.
pub fn peak(traces: &twincar::channels::Traces, channel: &str) -> f64 {
    traces
        .channel(channel)
        .unwrap()
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// A shipped vehicle, `scenarios/vehicles/<name>.toml`.
pub fn vehicle(name: &str) -> Vehicle {
    Vehicle::load(format!(
        "{}/scenarios/vehicles/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

pub fn arb_corner() -> impl Strategy<Value = CornerParams> {
    (10.0..120.0, 5e3..1e5, 0.0..8e3, 5e4..5e5, 0.0..500.0)
        .prop_map(|(mu, ks, cs, kt, ct)| CornerParams::linear(mu, ks, cs, kt, ct))
}

/// Well-formed vehicles with every corner different.
pub fn arb_vehicle() -> impl Strategy<Value = Vehicle> {
    (
        (300.0..5000.0, 100.0..3000.0, 300.0..8000.0),
        (0.4..3.0, 0.4..3.0, 0.8..2.2, 0.8..2.2),
        [arb_corner(), arb_corner(), arb_corner(), arb_corner()],
    )
        .prop_map(|((mass, ixx, iyy), (a, b, tf, tr), corners)| Vehicle {
            name: "random".to_string(),
            gravity: 9.81,
            body: Body {
                mass,
                roll_inertia: ixx,
                pitch_inertia: iyy,
                yaw_inertia: ixx + iyy,
                cg_to_front_axle: a,
                cg_to_rear_axle: b,
                track_front: tf,
                track_rear: tr,
            },
            corners,
            tyre_lift_off: false,
        })
}

/// Inputs sampled from `road(corner, t)`, with rates by central differences. The builds drive the
/// car with the slope of the interpolation between samples and report the instants with these.
pub fn inputs(dt: f64, n: usize, road: impl Fn(Corner, f64) -> f64) -> WheelInputs {
    let height = Corner::ALL.map(|c| (0..n).map(|k| road(c, k as f64 * dt)).collect());
    let h = 1e-7;
    let rate = Corner::ALL.map(|c| {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                (road(c, t + h) - road(c, t - h)) / (2.0 * h)
            })
            .collect()
    });
    WheelInputs {
        dt,
        speed: 10.0,
        height,
        rate,
    }
}

/// RMS error over the range of the reference channel.
pub fn nrmse(got: &[f64], want: &[f64]) -> f64 {
    let n = want.len() as f64;
    let rms = (got
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let (lo, hi) = want
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    rms / (hi - lo)
}
