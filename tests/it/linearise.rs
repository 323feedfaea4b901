//! Linearising the car: `simulate --linearise` and a scenario's `linearise = true` run every build
//! on the car as the linear model sees it, the damper curves at their slope at rest, no stops,
//! bilateral tyres, the bars kept.

use crate::common::SEDAN;
use std::path::Path;
use std::process::Command;
use twincar::scenario::Scenario;
use twincar::vehicle::Corner;

/// The sedan with a bar, a damper curve whose slope at rest is the file's 1500 N s/m (4000 in
/// bump and 8000 in rebound at the origin, scaled by a quarter), a bump stop touched at once and
/// tyres that lift off; and the same sedan with only the bar.
fn cars(dir: &Path) -> (String, String) {
    let bar = SEDAN.replace(
        "tyre_damping = 0.0         # N s/m",
        "tyre_damping = 0.0\nanti_roll_stiffness = 20000.0",
    );
    assert_ne!(bar, SEDAN, "the sedan's front tyre_damping line moved");
    let full = format!(
        "tyre_lift_off = true\n{bar}\n[front.damper]\nvelocity = [-0.5, -0.1, 0.0, 0.1, 0.5]\n\
         force = [-2000.0, -800.0, 0.0, 400.0, 800.0]\n[front.bump_stop]\nclearance = 0.0\n\
         stiffness = 1e5\n"
    );
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    (write("full.toml", &full), write("bar.toml", &bar))
}

fn simulate(vehicle: &str, extra: &[&str], out: &Path) -> String {
    let road = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/roads/bump-left.toml"
    );
    let status = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args([
            "simulate",
            "--vehicle",
            vehicle,
            "--road",
            road,
            "--speed",
            "10 m/s",
        ])
        .args(["--engine", "nonlinear", "--duration", "1.5", "--out"])
        .arg(out)
        .args(extra)
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn simulate_linearise_runs_the_car_the_linear_model_sees() {
    let dir = tempfile::tempdir().unwrap();
    let (full, bar) = cars(dir.path());
    let linearised = simulate(&full, &["--linearise"], &dir.path().join("a.csv"));
    let textbook = simulate(&bar, &[], &dir.path().join("b.csv"));
    let exact = simulate(&full, &[], &dir.path().join("c.csv"));
    assert_eq!(linearised, textbook);
    assert_ne!(exact, textbook);
}

#[test]
fn a_scenario_may_linearise_its_car_for_every_build() {
    let dir = tempfile::tempdir().unwrap();
    let (full, _) = cars(dir.path());
    let scenario = |linearise: &str| {
        let p = dir.path().join("s.toml");
        std::fs::write(
            &p,
            format!(
                "vehicle = {full:?}\n{linearise}speed = \"10 m/s\"\nbuilds = [\"analytic\", \"nonlinear\"]\n\
                 road = {:?}\n",
                concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/roads/bump-left.toml")
            ),
        )
        .unwrap();
        Scenario::load(&p).unwrap().load_vehicle().unwrap()
    };
    let exact = scenario("");
    assert!(!exact.is_linear() && exact.tyre_lift_off);
    let linear = scenario("linearise = true\n");
    assert!(linear.is_linear());
    assert_eq!(linear, exact.linearised());
    let fl = linear.corner(Corner::FrontLeft);
    assert!(fl.bump_stop.is_none() && fl.damper.is_none());
    assert_eq!((fl.damping, fl.anti_roll_stiffness), (1500.0, 20000.0));
}
