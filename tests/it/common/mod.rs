//! Fixtures and generators shared by the integration tests.

use proptest::prelude::*;
use twincar::vehicle::{Body, CornerParams, Vehicle};

/// The text of the shipped sedan, the reference car of the tests.
pub const SEDAN: &str = include_str!("../../../scenarios/vehicles/sedan.toml");

/// The shipped sedan: tests that mean "the sedan" load the file, so they cannot drift from it.
pub fn sedan() -> Vehicle {
    vehicle("sedan")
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
    (10.0..120.0, 5e3..1e5, 0.0..8e3, 5e4..5e5, 0.0..500.0).prop_map(|(mu, ks, cs, kt, ct)| {
        CornerParams {
            unsprung_mass: mu,
            spring_stiffness: ks,
            damping: cs,
            tyre_stiffness: kt,
            tyre_damping: ct,
        }
    })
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
        })
}
