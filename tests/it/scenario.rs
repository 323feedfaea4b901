//! Scenario files: every rule has a test of its message (file, key, rule).

use std::path::Path;
use twincar::scenario::{discover, RoadRef, Scenario};

const BASE: &str = "vehicle = \"vehicles/sedan.toml\"\nroad = \"roads/bump-left.toml\"\n\
                    speed = \"36 km/h\"\nbuilds = [\"analytic\", \"multibody\"]\n";

fn parse(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml(text, Path::new("scenarios/test.toml")).map_err(|e| e.to_string())
}

fn error(extra: &str) -> String {
    parse(&format!("{BASE}{extra}")).unwrap_err()
}

#[test]
fn a_minimal_scenario_takes_its_defaults() {
    let s = parse(BASE).unwrap();
    assert_eq!(s.name, "test");
    assert!((s.speed - 10.0).abs() < 1e-12);
    assert_eq!(s.dt, 1e-3);
    assert_eq!(s.channels.len(), twincar::channels::N_CHANNELS);
    assert_eq!(s.vehicle, Path::new("scenarios/vehicles/sedan.toml"));
    assert!(
        matches!(&s.road, RoadRef::File(p) if p == Path::new("scenarios/roads/bump-left.toml"))
    );
}

#[test]
fn rules_name_the_key() {
    let cases = [
        ("duration = -1.0", "key `duration`", "at least one step"),
        ("dt = 0.0", "key `dt`", "must be within [1e-6, 1] s"),
        (
            "channels = [\"heave\", \"yaw\"]",
            "key `channels`",
            "unknown channel `yaw`",
        ),
        (
            "[tolerance.all]\nnrmse = -0.1",
            "table `tolerance`",
            "must be finite and >= 0",
        ),
        (
            "[tolerance.channels.yaw]\nnrmse = 0.1",
            "table `tolerance`",
            "no such channel",
        ),
        (
            "[convergence]\norder = [1.1, 0.9]",
            "key `convergence.order`",
            "low < high",
        ),
        (
            "[convergence]\norder = [0.9, 1.1]\nsubsteps = [10, 20, 40]",
            "key `convergence.substeps`",
            "at least five",
        ),
        (
            "[multibody]\nsubstep = 4",
            "line",
            "unknown field `substep`",
        ),
    ];
    for (extra, location, rule) in cases {
        let e = error(extra);
        assert!(e.starts_with("scenarios/test.toml: "), "{e}");
        assert!(e.contains(location) && e.contains(rule), "`{extra}`: {e}");
    }
}

#[test]
fn builds_are_checked() {
    let one = BASE.replace(
        "builds = [\"analytic\", \"multibody\"]",
        "builds = [\"analytic\"]",
    );
    assert!(parse(&one).unwrap_err().contains("at least two builds"));
    let twice = BASE.replace("\"multibody\"]", "\"analytic\"]");
    assert!(parse(&twice)
        .unwrap_err()
        .contains("`analytic` is named twice"));
    let clash = format!("{BASE}[external.analytic]\ncommand = [\"true\"]\n");
    assert!(parse(&clash)
        .unwrap_err()
        .contains("cannot take the name of an internal one"));
}

#[test]
fn the_shipped_scenarios_all_load() {
    let files = discover(&["scenarios".into()]).unwrap();
    assert!(files.len() >= 14, "{files:?}");
    for f in files {
        Scenario::load(&f.path).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The shipped cars carry their parts, and each damper curve's slope at rest is the `damping`
/// the car had before it had curves (sedan 1500/1300, SUV 2600/2700, truck 3500/4500 N s/m):
/// the linearised car is that car plus its bars, so the linear scenarios move by the bars alone.
#[test]
fn the_shipped_cars_linearise_to_their_viscous_rates_plus_the_bars() {
    use twincar::vehicle::{Corner, Vehicle};
    for (file, rates) in [
        ("sedan", [1500.0, 1300.0]),
        ("suv", [2600.0, 2700.0]),
        ("truck", [3500.0, 4500.0]),
    ] {
        let car = Vehicle::load(format!("scenarios/vehicles/{file}.toml")).unwrap();
        assert!(!car.is_linear() && car.tyre_lift_off, "{file}");
        let linear = car.linearised();
        for (corner, rate) in [(Corner::FrontLeft, rates[0]), (Corner::RearLeft, rates[1])] {
            let c = car.corner(corner);
            let curve = c.damper.as_ref().expect("a damper curve");
            assert!((curve.slope_at_zero() - rate).abs() < 1e-9 * rate, "{file}");
            // Rebound stiffer than bump, digressive past the knee.
            assert!(-curve.force(-0.05) > 1.5 * curve.force(0.05), "{file}");
            assert!(
                curve.force(0.5) - curve.force(0.25) < 0.25 * 0.5 * rate,
                "{file}"
            );
            assert!(c.bump_stop.is_some() && c.rebound_stop.is_some(), "{file}");
            assert_eq!(linear.corner(corner).damping, rate, "{file}");
        }
        assert!(car.anti_roll()[0].stiffness > 0.0, "{file}: a front bar");
        assert_eq!(linear.anti_roll(), car.anti_roll(), "{file}");
    }
}

/// Every shipped scenario either checks the linear equations (`linearise`) or runs the full car
/// with the nonlinear and multibody builds, the equation check of the parts.
#[test]
fn every_shipped_scenario_is_a_linear_check_or_compares_the_parts_builds() {
    for found in discover(&["scenarios".into()]).unwrap() {
        let s = Scenario::load(&found.path).unwrap();
        let car = s.load_vehicle().unwrap();
        let has = |b: &str| s.builds.iter().any(|x| x == b);
        assert!(
            car.is_linear() || (has("nonlinear") && has("multibody")),
            "{}",
            s.name
        );
    }
}
