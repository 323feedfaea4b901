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

/// A car of the seeded population the geometric ratios were fitted on (`random.Random(20261223)`,
/// the sedan's body and axle parameters each scaled by its own factor in [0.7, 1.3];
/// docs/metrics.md), written out as its vehicle file.
fn fitted_car(name: &str, body: [f64; 8], front: [f64; 6], rear: [f64; 6]) -> Vehicle {
    let keys = [
        "mass",
        "roll_inertia",
        "pitch_inertia",
        "yaw_inertia",
        "cg_to_front_axle",
        "cg_to_rear_axle",
        "track_front",
        "track_rear",
    ];
    let axle = [
        "unsprung_mass",
        "spring_stiffness",
        "damping",
        "tyre_stiffness",
        "tyre_damping",
        "anti_roll_stiffness",
    ];
    let table = |keys: &[&str], values: &[f64]| -> String {
        keys.iter()
            .zip(values)
            .map(|(k, v)| format!("{k} = {v:?}\n"))
            .collect()
    };
    let text = format!(
        "name = \"{name}\"\ngravity = 9.81\n[body]\n{}[front]\n{}[rear]\n{}",
        table(&keys, &body),
        table(&axle, &front),
        table(&axle, &rear)
    );
    Vehicle::from_toml(&text, format!("{name}.toml")).unwrap()
}

/// `car` on the shipped scenario `file` with its builds as they are.
fn drive(file: &str, car: &Vehicle) -> harness::Outcome {
    let scenario =
        Scenario::load(format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let (_, road) = harness::load_inputs(&scenario).unwrap();
    harness::run_vehicle(&scenario, car, road.as_ref(), &Overrides::default()).unwrap()
}

/// The verdict of `channel` in the pair `reference` vs `candidate`.
fn channel<'a>(
    outcome: &'a harness::Outcome,
    reference: &str,
    candidate: &str,
    channel: &str,
) -> &'a twincar::compare::ChannelVerdict {
    let v = outcome
        .verdicts
        .iter()
        .find(|v| v.reference == reference && v.candidate == candidate)
        .unwrap();
    v.channels.iter().find(|c| c.channel == channel).unwrap()
}

/// The peak |roll| or |pitch| of a build's run, rad.
fn peak_rotation(outcome: &harness::Outcome, build: &str) -> f64 {
    let (_, t) = outcome.runs.iter().find(|(b, _)| b == build).unwrap();
    let t = t.as_ref().unwrap();
    ["roll", "pitch"]
        .iter()
        .flat_map(|c| t.channel(c).unwrap())
        .fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// Car 70 of the fit population on the 8 Hz in-phase sine: at 8 Hz its two axles' pitch inputs
/// nearly cancel, and what pitch is left differs from the nonlinear build's by an NRMSE of 7.4e-5,
/// above the 2·0.95·θ/(2√2) that one geometric ratio for every channel allowed. Pitch's own ratio
/// holds it, and every other pair and channel still agrees.
#[test]
fn a_car_whose_8hz_pitch_nearly_cancels_passes_at_pitch_s_own_ratio() {
    let car = fitted_car(
        "random 70",
        [
            1256.8617302700632,
            401.593791014224,
            2238.65833488944,
            2169.3474960156805,
            1.0538647978547553,
            1.2612009541981868,
            1.627094002379918,
            1.7380447979992566,
        ],
        [
            30.76824807880549,
            14357.430447950195,
            1833.153392265457,
            206962.18213384165,
            0.0,
            12635.277906633433,
        ],
        [
            27.287924124438327,
            14447.684241106363,
            1440.7226207040349,
            218390.947663054,
            0.0,
            4829.739570149789,
        ],
    );
    let outcome = drive("sedan-sine-8hz-in-phase.toml", &car);
    let pitch = channel(&outcome, "analytic", "nonlinear", "pitch");
    let one_ratio = 2.0 * 0.95 * peak_rotation(&outcome, "nonlinear") / (8f64).sqrt();
    let nrmse = pitch.metrics.as_ref().unwrap().nrmse;
    assert!(
        nrmse > one_ratio,
        "{nrmse} within the one ratio's {one_ratio}"
    );
    assert_eq!(outcome.status(), Status::Pass, "{:?}", pitch);
}

/// Car 61 of the fit population on the 1 Hz anti-phase sine: its narrow tracks (1.05 m, 1.18 m)
/// roll it by 0.031 rad, and the second-order heave that finite rotations give (the linear model
/// has none) reaches 6.7e-5 m, above the 5e-5 m the scenario set by hand. The derived floor
/// (`compare::SecondOrder`) holds it.
#[test]
fn a_narrow_track_car_s_second_order_heave_is_within_its_derived_floor() {
    let car = fitted_car(
        "random 61",
        [
            1248.3586097853602,
            544.7940176727551,
            2130.6092119919595,
            1917.252556963626,
            1.2234840735246448,
            1.5427753661910062,
            1.0524807482001721,
            1.1783430849543295,
        ],
        [
            30.650938993684967,
            14674.746740018785,
            1129.72705080779,
            192815.1419412389,
            0.0,
            19009.904066165727,
        ],
        [
            41.026581976297784,
            17091.675806867184,
            1674.8820012758645,
            216349.3922754483,
            0.0,
            4785.9530694533005,
        ],
    );
    let outcome = drive("sedan-sine-1hz-anti-phase.toml", &car);
    for candidate in ["multibody", "nonlinear"] {
        let heave = channel(&outcome, "analytic", candidate, "heave");
        let m = heave.metrics.as_ref().unwrap();
        assert!(
            m.reference_range < 1e-12,
            "the linear model has no heave here"
        );
        assert!(m.max_abs_error > 5e-5, "{candidate}: {}", m.max_abs_error);
    }
    assert_eq!(outcome.status(), Status::Pass);
}

/// The second-order heave against the nonlinear build where it is the whole heave (an anti-phase
/// road, on which the linear model has none): tilted by φ and θ the springs carry cos φ·cos θ of
/// the body's weight, so in the mean over the steady oscillation the CG stands δ·mean(Δ) higher,
/// Δ = 1 − cos φ·cos θ, δ the springs' static deflection weighted by the CG's place between the
/// axles (the static response to the mean of the force; the force's oscillation averages out).
/// Measured 2 % above on both cars (third order and the wheels' small motion). Its peak stays
/// within the 1.80·δ·max Δ a mode damped at ζ ≥ 0.25 can overshoot to.
#[test]
fn the_second_order_heave_of_a_rolling_car_is_its_static_spring_deflection_times_its_tilt() {
    for file in ["sedan-sine-1hz-anti-phase.toml", "suv-sine-roll.toml"] {
        let scenario =
            Scenario::load(format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let outcome = harness::run(&scenario, &Overrides::default()).unwrap();
        let (vehicle, _) = harness::load_inputs(&scenario).unwrap();
        let at = |b: &str| outcome.runs.iter().position(|(n, _)| n == b).unwrap();
        let (analytic, nonlinear) = (
            &outcome.runs[at("analytic")],
            &outcome.runs[at("nonlinear")],
        );
        let budget = harness::budget(
            &scenario,
            &vehicle,
            &Overrides::default(),
            analytic,
            nonlinear,
        );
        let t = nonlinear.1.as_ref().unwrap();
        let (roll, pitch, heave) = (
            t.channel("roll").unwrap(),
            t.channel("pitch").unwrap(),
            t.channel("heave").unwrap(),
        );
        let tilt: Vec<f64> = roll
            .iter()
            .zip(pitch)
            .map(|(f, p)| 1.0 - f.cos() * p.cos())
            .collect();
        let max_tilt = tilt.iter().cloned().fold(0.0, f64::max);
        let sag = budget.second_order.heave / max_tilt;
        let steady = t.len() / 2..t.len();
        let mean = |x: &[f64]| x[steady.clone()].iter().sum::<f64>() / steady.len() as f64;
        let (mean_heave, mean_tilt) = (mean(heave), mean(&tilt));
        assert!(mean_heave > 0.0, "{file}: the springs extend");
        let ratio = mean_heave / (sag * mean_tilt);
        assert!((ratio - 1.0).abs() < 0.05, "{file}: {ratio}");
        let peak = heave.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(peak <= 1.80 * budget.second_order.heave, "{file}: {peak}");
    }
}
