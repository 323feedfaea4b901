//! The regression guard: the shipped scenarios' analytic builds still produce their stored
//! baselines, and a change to the equations or the car is caught with the channel named.

use std::path::{Path, PathBuf};
use twincar::baseline::{self, Baseline, BaselineError, DEFAULT_DIR, TOLERANCE};
use twincar::engine::analytic::Fault;
use twincar::harness::Overrides;
use twincar::scenario::{self, Scenario};

fn shipped() -> Vec<Scenario> {
    scenario::discover(&[PathBuf::from("scenarios")])
        .unwrap()
        .iter()
        .map(|f| Scenario::load(&f.path).unwrap())
        .filter(|s| s.builds.iter().any(|b| b == baseline::BUILD))
        .collect()
}

#[test]
fn shipped_scenarios_match_their_baselines() {
    let scenarios = shipped();
    assert!(scenarios.len() >= 10, "found {} scenarios", scenarios.len());
    for s in &scenarios {
        let changes = baseline::check(s, Path::new(DEFAULT_DIR), &Overrides::default())
            .unwrap_or_else(|e| panic!("{}: {e}", s.name));
        assert!(
            changes.is_empty(),
            "{} moved:\n{}",
            s.name,
            baseline::changes_table(&changes)
        );
    }
}

fn bump_left() -> Scenario {
    Scenario::load("scenarios/sedan-bump-left.toml").unwrap()
}

#[test]
fn a_wrong_roll_inertia_moves_the_roll_mode_and_is_named() {
    let overrides = Overrides {
        fault: Some(Fault::RollInertiaOff),
        ..Overrides::default()
    };
    let changes = baseline::check(&bump_left(), Path::new(DEFAULT_DIR), &overrides).unwrap();
    assert!(!changes.is_empty());
    // Roll inertia 10 % high: the roll mode's frequency falls by 1 − 1/√1.1 ≈ 4.7 % (roll
    // stiffness unchanged), and roll acceleration is what moves most.
    let roll_mode = changes
        .iter()
        .find(|c| c.what == "mode roll natural_hz")
        .expect("roll frequency moved");
    let expected = 1.0 / 1.1f64.sqrt() - 1.0;
    assert!(
        (roll_mode.relative() - expected).abs() < 0.1 * expected.abs(),
        "roll frequency moved by {} (expected about {expected})",
        roll_mode.relative()
    );
    assert!(changes.iter().any(|c| c.what == "channel roll_acc rms"));
    // Bounce involves no roll: its figures stay within tolerance.
    assert!(!changes.iter().any(|c| c.what.starts_with("mode bounce")));
    let table = baseline::changes_table(&changes);
    assert!(table.contains("roll_acc"), "{table}");
}

#[test]
fn a_softer_front_damper_is_caught_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bump_left();
    let vehicle_text = std::fs::read_to_string(&scenario.vehicle)
        .unwrap()
        .replace("damping = 1500.0", "damping = 1485.0");
    let vehicle = dir.path().join("sedan.toml");
    std::fs::write(&vehicle, vehicle_text).unwrap();
    let perturbed = Scenario {
        vehicle,
        ..scenario.clone()
    };
    let changes =
        baseline::check(&perturbed, Path::new(DEFAULT_DIR), &Overrides::default()).unwrap();
    // 1 % less front damping: every front-related figure moves by far more than the tolerance,
    // and the static loads (which no damper carries) do not move.
    assert!(changes
        .iter()
        .any(|c| c.what.starts_with("channel susp_fl")));
    assert!(changes.iter().all(|c| !c.what.starts_with("static")));
    assert!(changes[0].relative().abs() > 1e3 * TOLERANCE);
    for w in changes.windows(2) {
        assert!(
            w[0].relative().abs() >= w[1].relative().abs(),
            "ordered by size"
        );
    }
}

#[test]
fn a_saved_baseline_reads_back_equal_and_checks_clean() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bump_left();
    let run = baseline::compute(&scenario, &Overrides::default()).unwrap();
    let folder = baseline::folder(dir.path(), &scenario.name);
    run.baseline.save(&folder).unwrap();
    assert_eq!(Baseline::load(&folder).unwrap(), run.baseline);
    assert_eq!(run.baseline.time.len(), baseline::BASELINE_INSTANTS);
    assert!(
        baseline::check(&scenario, dir.path(), &Overrides::default())
            .unwrap()
            .is_empty()
    );
}

#[test]
fn a_missing_baseline_says_how_to_create_it() {
    let dir = tempfile::tempdir().unwrap();
    let err = baseline::check(&bump_left(), dir.path(), &Overrides::default()).unwrap_err();
    assert!(matches!(err, BaselineError::Missing { .. }));
    let message = err.to_string();
    assert!(
        message.contains("twincar baseline save scenarios/sedan-bump-left.toml --dir"),
        "{message}"
    );
}

#[test]
fn static_loads_are_the_weight_shared_by_the_lever_rule() {
    // Independent of the build: each axle carries the sprung weight by the lever rule plus its
    // own unsprung weight, shared equally by its two wheels (symmetric car, flat road).
    let run = baseline::compute(&bump_left(), &Overrides::default()).unwrap();
    let (m, a, b, g) = (1200.0, 1.2, 1.5, 9.81);
    let front = (m * g * b / (a + b) + 2.0 * 40.0 * g) / 2.0;
    let rear = (m * g * a / (a + b) + 2.0 * 35.0 * g) / 2.0;
    let loads = run.baseline.figures.static_tyre_load;
    for (load, want) in loads.iter().zip([front, front, rear, rear]) {
        assert!((load - want).abs() < 1e-6 * want, "{load} vs {want}");
    }
}

/// The command line's exit codes: 0 unchanged, 1 moved (with the channel named), 2 no baseline.
#[test]
fn the_command_exits_0_unchanged_1_moved_2_missing() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::fs::canonicalize("scenarios").unwrap();
    let vehicle = dir.path().join("sedan.toml");
    std::fs::copy(crate::common::sedan_path(), &vehicle).unwrap();
    let scenario = dir.path().join("bump.toml");
    std::fs::write(
        &scenario,
        format!(
            "vehicle = \"sedan.toml\"\nroad = {:?}\nspeed = \"10 m/s\"\nbuilds = [\"analytic\", \"multibody\"]\n",
            root.join("roads/bump-left.toml")
        ),
    )
    .unwrap();
    let store = dir.path().join("baselines");
    let twincar = |action: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(["baseline", action])
            .arg(&scenario)
            .arg("--dir")
            .arg(&store)
            .output()
            .unwrap()
    };
    assert_eq!(twincar("check").status.code(), Some(2));
    assert!(String::from_utf8_lossy(&twincar("check").stderr).contains("twincar baseline save"));
    assert_eq!(twincar("save").status.code(), Some(0));
    assert_eq!(twincar("check").status.code(), Some(0));
    let text = std::fs::read_to_string(&vehicle)
        .unwrap()
        .replace("tyre_stiffness = 200000.0", "tyre_stiffness = 210000.0");
    std::fs::write(&vehicle, text).unwrap();
    let out = twincar("check");
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("CHANGED"), "{stdout}");
    assert!(
        stdout.contains("mode front wheel hop natural_hz"),
        "{stdout}"
    );
}
