//! Zero false alarms: the correct builds agree, at the default tolerances, on random cars around
//! the shipped sedan, each car checked against the vehicle domains of limits.rs by reading it
//! back as a vehicle file.

use twincar::compare::Status;
use twincar::harness::{self, Overrides};
use twincar::scenario::Scenario;
use twincar::vehicle::Vehicle;

/// xorshift64*: the same 50 cars on every run.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        low + (high - low) * u
    }
}

/// The sedan with every body and axle parameter scaled by its own factor in [0.7, 1.3] (both
/// corners of an axle alike, as a vehicle file writes them).
fn random_car(base: &Vehicle, rng: &mut Rng) -> Vehicle {
    let mut car = base.clone();
    let b = &mut car.body;
    for v in [
        &mut b.mass,
        &mut b.roll_inertia,
        &mut b.pitch_inertia,
        &mut b.yaw_inertia,
        &mut b.cg_to_front_axle,
        &mut b.cg_to_rear_axle,
        &mut b.track_front,
        &mut b.track_rear,
    ] {
        *v *= rng.uniform(0.7, 1.3);
    }
    for axle in [[0, 1], [2, 3]] {
        let f: Vec<f64> = (0..6).map(|_| rng.uniform(0.7, 1.3)).collect();
        for i in axle {
            let c = &mut car.corners[i];
            c.unsprung_mass *= f[0];
            c.spring_stiffness *= f[1];
            c.damping *= f[2];
            c.tyre_stiffness *= f[3];
            c.tyre_damping *= f[4];
            c.anti_roll_stiffness *= f[5];
        }
    }
    car.name = "random".into();
    // Read back as a file: the domains of limits.rs hold for every car of the sweep.
    Vehicle::from_toml(&car.to_toml(), "random.toml").expect("a random car within the domains")
}

#[test]
fn fifty_random_cars_pass_the_three_builds_at_the_default_tolerances() {
    let root = env!("CARGO_MANIFEST_DIR");
    let scenarios: Vec<Scenario> = ["sedan-bump-left.toml", "sedan-sine-1hz-anti-phase.toml"]
        .iter()
        .map(|n| Scenario::load(format!("{root}/scenarios/{n}")).unwrap())
        .collect();
    let mut rng = Rng(0x7417_ca12);
    for k in 0..50 {
        // The two roads alternate: the bump's transient and the sine's roll near the body mode.
        let scenario = &scenarios[k % 2];
        let (base, road) = harness::load_inputs(scenario).unwrap();
        assert_eq!(scenario.builds, ["analytic", "multibody", "nonlinear"]);
        let car = random_car(&base, &mut rng);
        let outcome =
            harness::run_vehicle(scenario, &car, road.as_ref(), &Overrides::default()).unwrap();
        let failed: Vec<String> = outcome
            .verdicts
            .iter()
            .filter(|v| v.gate() != Status::Pass)
            .flat_map(|v| {
                v.channels
                    .iter()
                    .filter(|c| c.status != Status::Pass)
                    .map(move |c| format!("{}: {} {:?}", v.scenario, c.channel, c.failures))
            })
            .collect();
        assert!(failed.is_empty(), "car {k} {car:?}: {failed:#?}");
    }
}
