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
