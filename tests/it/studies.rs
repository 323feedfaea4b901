//! The studies: the order estimators on sequences of known order, the convergence of the real
//! multibody build over the bump, the mutation self-test catching every fault, the linearity
//! envelope's pieces, and the commands' exit codes.

use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::engine::analytic::Fault;
use twincar::road::{Road, Side};
use twincar::scenario::Scenario;
use twincar::study::events::EventKind;
use twincar::study::{self, Crossing, Scaled, FAULTS};
use twincar::vehicle::Corner;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// h_k = 1 ms / 2^k, k = 0 … n−1.
fn halvings(n: usize) -> Vec<f64> {
    (0..n).map(|k| 1e-3 / f64::powi(2.0, k as i32)).collect()
}

#[test]
fn first_order_sequence_gives_order_one() {
    let h = halvings(6);
    // A floor a million times below the smallest error barely bends the line.
    let e: Vec<f64> = h.iter().map(|h| 10.0 * h + 1e-10).collect();
    for p in study::pair_orders(&h, &e) {
        assert!((p - 1.0).abs() < 1e-4, "pair order {p}");
    }
    assert!((study::fitted_order(&h, &e) - 1.0).abs() < 1e-4);
}

#[test]
fn second_order_sequence_gives_order_two() {
    let h = halvings(6);
    let e: Vec<f64> = h.iter().map(|h| 3e3 * h * h).collect();
    for p in study::pair_orders(&h, &e) {
        assert!((p - 2.0).abs() < 1e-9, "pair order {p}");
    }
    assert!((study::fitted_order(&h, &e) - 2.0).abs() < 1e-9);
}

#[test]
fn order_from_unequal_refinements() {
    // Substeps 10, 25, 40: ratios 2.5 and 1.6; e ∝ h must still read as order 1.
    let h = [1e-4, 4e-5, 2.5e-5];
    let e: Vec<f64> = h.iter().map(|h| 7.0 * h).collect();
    for p in study::pair_orders(&h, &e) {
        assert!((p - 1.0).abs() < 1e-12);
    }
}

#[test]
fn richardson_removes_the_first_order_term() {
    // y(h) = y0 + c·h exactly: two levels give y0 back for any ratio.
    let y0 = [0.3, -1.2, 4.0];
    let at = |h: f64| y0.map(|y| y + 2.5 * h);
    let halved = study::richardson(&at(2e-4), &at(1e-4), 2.0, 1.0);
    let unequal = study::richardson(&at(1e-4), &at(4e-5), 2.5, 1.0);
    for ((a, b), y) in halved.iter().zip(&unequal).zip(y0) {
        assert!((a - y).abs() < 1e-12 && (b - y).abs() < 1e-12);
    }
    // For a first order, halving, it is 2·y_fine − y_coarse.
    assert_eq!(study::richardson(&[1.0], &[3.0], 2.0, 1.0), vec![5.0]);
}

#[test]
fn levels_near_the_floor_are_not_judged() {
    // A numerical error c·h and an uncorrelated floor f add in RMS, as NRMSEs of independent
    // errors do. The judged levels are those above 5 f, and their fitted order stays near 1
    // though the fit over every level does not.
    let h = halvings(10);
    let floor = 1e-4;
    let e: Vec<f64> = h
        .iter()
        .map(|h| ((20.0 * h).powi(2) + floor * floor).sqrt())
        .collect();
    let judged = study::judged_levels(&e, floor);
    // 20·h > 5e-4 ⇔ h > 2.5e-5: h = 1e-3 … 3.125e-5, six levels.
    assert_eq!(judged, 6);
    let order = study::fitted_order(&h[..judged], &e[..judged]);
    assert!(
        (0.99..=1.0).contains(&order),
        "order above the floor {order}"
    );
    // The last levels lie on the floor: over all of them the slope reads 0.88.
    assert!(study::fitted_order(&h, &e) < 0.9);
}

/// The shipped bump (0.05 m × 0.5 m half-cosine under the left wheels) 2 m after the start, so a
/// 1.5 s run covers both axles crossing it and the response after; the car linearised, so that
/// the multibody build converges to the analytic one.
fn short_bump_text(vehicle: &str) -> String {
    format!(
        r#"
vehicle = {vehicle:?}
speed = "10 m/s"
duration = 1.5
builds = ["analytic", "multibody"]
linearise = true

[road]
lead_in = 2.0
lead_out = 20.0

[[road.layer]]
kind = "bump"
shape = "half-cosine"
height = 0.05
length = 0.5
path = "left"
"#
    )
}

fn short_bump() -> Scenario {
    Scenario::from_toml(
        &short_bump_text(&crate::common::sedan_path()),
        &root().join("scenarios/short-bump.toml"),
    )
    .expect("scenario parses")
}

/// The shipped SUV, whose parts act over the lift-off scenario's bump: the left tyres leave the
/// road and land.
#[test]
fn on_a_car_with_nonlinear_parts_the_multibody_build_converges_to_the_nonlinear_one() {
    let scenario = Scenario::load(root().join("scenarios/suv-lift-off.toml")).unwrap();
    let c = study::converge(&scenario, &[10, 20, 40], || {}).expect("study runs");
    // Against the analytic build, the linearisation, the error read 0.24 at every level: a
    // floor no step removes. Against the exact solution of the same parts it halves with h_sub.
    assert_eq!(c.reference, "nonlinear");
    assert!(
        (0.8..=1.2).contains(&c.pair_orders[0]),
        "order {:?}",
        c.pair_orders
    );
    assert!(c.levels[0].agreement.aggregate < 5e-3);
}

#[test]
fn multibody_over_the_bump_converges_at_first_order() {
    let scenario = short_bump();
    let c = study::converge(&scenario, &[1, 2, 4, 8], || {}).expect("study runs");
    assert_eq!(c.reference, "analytic");
    // Rapier's implicit joint motors add numerical damping ω·h_sub/2: first order in h_sub
    // (docs/multibody.md). At these coarse steps the error is well above the geometric floor.
    assert!(
        (0.9..=1.1).contains(&c.fitted_order),
        "aggregate order {}",
        c.fitted_order
    );
    let observed: Vec<_> = c.observed().collect();
    assert!(!observed.is_empty(), "no channel above its floor");
    for o in observed {
        let order = o.order.unwrap();
        assert!((0.9..=1.1).contains(&order), "{} order {order}", o.channel);
    }
    // Extrapolation leaves less than the finest level's error: the first-order term is most of
    // it.
    let finest = c.levels.last().unwrap().agreement.aggregate;
    assert!(c.extrapolated.aggregate < finest / 2.0);
}

fn shipped(names: &[&str]) -> Vec<Scenario> {
    names
        .iter()
        .map(|n| Scenario::load(root().join("scenarios").join(n)).expect("shipped scenario loads"))
        .collect()
}

#[test]
fn selftest_catches_every_fault_and_passes_the_correct_model() {
    let (scenarios, skipped) = study::selftest_scenarios(shipped(&[
        "sedan-bump-left.toml",
        "sedan-bump-both.toml",
        "sedan-external-python.toml",
    ]));
    assert_eq!(scenarios.len(), 2);
    assert_eq!(skipped.len(), 1, "the external-only scenario is left out");
    // The linear car's equation faults; those of the parts need the scenarios that exercise the
    // parts (selftest_catches_each_parts_fault_where_its_part_acts).
    let faults = &FAULTS[..5];
    let result = study::selftest(&scenarios, faults, || {}).expect("self-test runs");
    for j in &result.correct.judgements {
        assert!(
            j.passed,
            "correct model fails {}: {:?}",
            j.scenario, j.failed
        );
    }
    assert_eq!(result.faults.len(), faults.len());
    for f in &result.faults {
        assert!(f.caught(), "{:?} not caught", f.fault);
    }
    assert!(result.passed());
    // Each fault shows where its physics says: roll inertia only moves roll, and the bump under
    // both wheels (no roll input) cannot see it.
    let roll = result
        .faults
        .iter()
        .find(|f| f.fault == Some(Fault::RollInertiaOff))
        .unwrap();
    let by: Vec<_> = roll.caught_by().collect();
    assert_eq!(by.len(), 1);
    assert_eq!(by[0].scenario, "sedan-bump-left");
    assert!(by[0].failed.iter().any(|c| c == "roll_acc"));
    let swapped = result
        .faults
        .iter()
        .find(|f| f.fault == Some(Fault::SwappedAxleDistances))
        .unwrap();
    assert!(swapped
        .caught_by()
        .all(|j| j.failed.iter().any(|c| c == "pitch")));
}

/// Each fault in the parts is caught by the scenario whose physics reaches it, and only there:
/// the bar's sign by the linearised roll sine (analytic against the other builds), the mirrored
/// damper curves by the full-car pothole and bump (nonlinear against multibody), the exchanged
/// stops by the bump that reaches the bump stops and not by the pothole, whose travel (±34 mm at
/// the front) stays short of every clearance (70 mm bump, 90 mm rebound). The linearised car
/// carries no curve and no stop, so the faults in them change nothing there.
#[test]
fn selftest_catches_each_parts_fault_where_its_part_acts() {
    let (scenarios, skipped) = study::selftest_scenarios(shipped(&[
        "suv-sine-roll.toml",
        "suv-pothole.toml",
        "suv-bump-stop.toml",
    ]));
    assert!(skipped.is_empty(), "{skipped:?}");
    let faults = [
        Fault::AntiRollSign,
        Fault::BumpReboundSwapped,
        Fault::StopClearanceSign,
    ];
    assert_eq!(
        FAULTS[5..],
        faults,
        "every fault `twincar selftest` injects is tested"
    );
    let result = study::selftest(&scenarios, &faults, || {}).expect("self-test runs");
    for j in &result.correct.judgements {
        assert!(
            j.passed,
            "correct builds fail {}: {:?}",
            j.scenario, j.failed
        );
    }
    let caught_by = |fault: Fault| -> Vec<String> {
        let f = result
            .faults
            .iter()
            .find(|f| f.fault == Some(fault))
            .unwrap();
        f.caught_by().map(|j| j.scenario.clone()).collect()
    };
    assert_eq!(caught_by(Fault::AntiRollSign), ["suv-sine-roll"]);
    assert_eq!(
        caught_by(Fault::BumpReboundSwapped),
        ["suv-pothole", "suv-bump-stop"]
    );
    assert_eq!(caught_by(Fault::StopClearanceSign), ["suv-bump-stop"]);
    // A fault is judged only where its build runs: the bar's in the one scenario with the
    // analytic build, the parts' in all three (each runs the nonlinear build).
    let judged = |fault: Fault| {
        let f = result
            .faults
            .iter()
            .find(|f| f.fault == Some(fault))
            .unwrap();
        f.judgements.len()
    };
    assert_eq!(judged(Fault::AntiRollSign), 1);
    assert_eq!(judged(Fault::StopClearanceSign), 3);
    assert!(result.passed());
}

struct Ramp;

impl Road for Ramp {
    fn height(&self, side: Side, x: f64) -> f64 {
        match side {
            Side::Left => 0.1 + 0.02 * x,
            Side::Right => -0.03 * x,
        }
    }
    fn slope(&self, side: Side, _: f64) -> f64 {
        match side {
            Side::Left => 0.02,
            Side::Right => -0.03,
        }
    }
    fn extent(&self) -> (f64, f64) {
        (0.0, 10.0)
    }
}

#[test]
fn scaled_road_scales_heights_and_slopes_only() {
    let scaled = Scaled {
        road: &Ramp,
        factor: 0.5,
    };
    assert_eq!(scaled.height(Side::Left, 2.0), 0.5 * (0.1 + 0.04));
    assert_eq!(scaled.slope(Side::Right, 2.0), -0.015);
    assert_eq!(scaled.extent(), (0.0, 10.0));
}

#[test]
fn bump_amplitude_is_its_height() {
    let scenario = short_bump();
    let (_, inputs) = study::prepare(&scenario).unwrap();
    // The half-cosine peaks at exactly 0.05 m at its middle; the 1 kHz sampling at 10 m/s passes
    // within 5 mm of it, where cos deviates from 1 by (π·0.005/0.5)²/2 ≈ 5e-4 relative.
    let a = study::input_amplitude(&inputs);
    assert!((a - 0.05).abs() < 0.05 * 5e-4, "amplitude {a}");
}

#[test]
fn crossing_interpolates_in_log_log() {
    // e = k·A² crosses the tolerance at sqrt(tol / k), exactly for a power law.
    let a = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05];
    let e: Vec<f64> = a.iter().map(|a| 4.0 * a * a).collect();
    let Crossing::At(x) = study::crossing(&a, &e, 1e-4) else {
        panic!("no crossing")
    };
    assert!((x - (1e-4f64 / 4.0).sqrt()).abs() < 1e-12);
    assert_eq!(study::crossing(&a, &e, 1.0), Crossing::Above(0.05));
    assert_eq!(study::crossing(&a, &e, 1e-9), Crossing::Below(0.001));
}

fn twincar(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("twincar runs")
}

/// A scenario file in a temporary folder with the short bump and the given order band.
fn short_bump_file(dir: &Path, band: &str) -> PathBuf {
    let text = format!(
        "{}\n[convergence]\norder = {band}\n",
        short_bump_text(&crate::common::sedan_path())
    );
    let path = dir.join("bump.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn converge_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let file = short_bump_file(dir.path(), "[0.9, 1.1]");
    let file = file.to_str().unwrap();
    let out = twincar(&["converge", file, "--substeps", "1,2,4"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );

    let second = short_bump_file(dir.path(), "[1.9, 2.1]");
    let out = twincar(&["converge", second.to_str().unwrap(), "--substeps", "1,2,4"]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("substeps 1→2"),
        "names the level pair: {stdout}"
    );

    let out = twincar(&["converge", second.to_str().unwrap(), "--substeps", "4,2,8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("increasing"));
}

#[test]
fn envelope_rejects_bad_amplitudes() {
    let out = twincar(&[
        "envelope",
        "scenarios/sedan-bump-left.toml",
        "--amplitudes",
        "0.01,-0.02",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("amplitudes"));
}

#[test]
fn envelope_separates_geometry_from_numerics() {
    // Over a bump of 0.1 and 0.2 m, at 80 substeps (numerical error ~2e-4, first order in h_sub
    // and relative to the response, so the same at both heights). The linear model's geometric
    // error is at least first order in the angles, i.e. relative error ∝ amplitude: doubling the
    // bump at least doubles the analytic build's NRMSE. The nonlinear build keeps finite rotations
    // like rapier: only the numerical error is left, which does not grow with the amplitude.
    let scenario = short_bump();
    let e = study::envelope(&scenario, &[0.1, 0.2], 0.01, Some(80), || {}).expect("study runs");
    assert!((e.native_amplitude - 0.05).abs() < 1e-4);
    let [small, large] = [&e.points[0], &e.points[1]];
    let analytic = large.analytic.aggregate / small.analytic.aggregate;
    let nonlinear = large.nonlinear.aggregate / small.nonlinear.aggregate;
    assert!(analytic > 2.0, "analytic error grew ×{analytic}");
    assert!(
        (0.8..1.25).contains(&nonlinear),
        "nonlinear error changed ×{nonlinear}"
    );
    assert!(large.nonlinear.aggregate < large.analytic.aggregate / 5.0);
}

#[test]
fn over_the_bump_what_separates_the_finite_rotation_build_from_rapier_is_numerics() {
    // Issue 7's target on the bump at its own 0.05 m. If the nonlinear build carries the same
    // mechanics as rapier, their disagreement is rapier's first-order error in h_sub alone: it
    // halves with the substep, and at 400 substeps (h_sub 2.5e-6 s) it is below a fifth of the
    // linear model's, whose geometric part (roll ~2e-4 relative) no step removes.
    let scenario = short_bump();
    let at = |substeps| {
        study::envelope(&scenario, &[0.05], 0.01, Some(substeps), || {})
            .expect("study runs")
            .points[0]
            .clone()
    };
    let (coarse, fine) = (at(200), at(400));
    let halving = coarse.nonlinear.aggregate / fine.nonlinear.aggregate;
    assert!(
        (1.8..2.2).contains(&halving),
        "nonlinear vs multibody fell ×{halving} when h_sub halved"
    );
    let ratio = fine.analytic.aggregate / fine.nonlinear.aggregate;
    assert!(ratio >= 5.0, "only ×{ratio} closer: {fine:?}");
}

/// A car whose four corners are alike (the sedan's front corner, tracks equal) with a bump stop
/// at the front left 5 mm from static equilibrium, driven at 0.25 m/s over a 4 m half-cosine
/// bump under the left wheels, stopped before the rear wheel reaches it: the front left wheel
/// alone is raised, slowly.
fn warp_scenario(dir: &Path) -> PathBuf {
    let sedan = crate::common::SEDAN;
    let rear = "[rear]\nunsprung_mass = 40.0\nspring_stiffness = 20000.0\ndamping = 1500.0\n\
                tyre_stiffness = 200000.0\ntyre_damping = 0.0\n";
    let front_only = &sedan[..sedan.find("[rear]").unwrap()];
    let stop = "[corners.front_left.bump_stop]\nclearance = 0.005\nstiffness = 100000.0\n";
    std::fs::write(dir.join("warp.toml"), format!("{front_only}{rear}{stop}")).unwrap();
    let path = dir.join("warp-scenario.toml");
    std::fs::write(
        &path,
        "vehicle = \"warp.toml\"\nspeed = \"0.25 m/s\"\nduration = 12.0\n\
         builds = [\"analytic\", \"nonlinear\", \"multibody\"]\n\
         [road]\nlead_in = 0.5\nlead_out = 3.0\n[[road.layer]]\nkind = \"bump\"\n\
         shape = \"half-cosine\"\nheight = 0.01\nlength = 4.0\npath = \"left\"\n",
    )
    .unwrap();
    path
}

#[test]
fn envelope_finds_the_first_bump_stop_contact_where_the_static_warp_puts_it() {
    // Hand calculation. Raising one wheel of a car whose four corners are alike (each a spring
    // k_s in series with a tyre k_t, equal tracks) by h is, statically, a rigid motion of the body
    // (heave, roll, pitch) plus the warp h/4·(+1, −1, −1, +1) (FL, FR, RL, RR), which the rigid
    // patterns are orthogonal to: the corner's spring and tyre share a deflection of h/4, the
    // spring k_t/(k_s + k_t) of it. So the front left suspension compresses by
    //     s = h/4 · k_t/(k_s + k_t) = h/4 · 200000/220000 = 0.2273·h,
    // and the 5 mm stop is first touched at h* = 4·0.005·1.1 = 0.022 m. The bump is quasi-static:
    // its 16 s cosine period (0.0625 Hz) lies far below the body modes (≥ 1.2 Hz), an amplification
    // (f/f_n)² < 0.3 %, and the damper's lag changes the peak by a second-order 0.2 %.
    let (k_s, k_t, clearance) = (20000.0, 200000.0, 0.005);
    let per_metre = k_t / (k_s + k_t) / 4.0;
    let expected = clearance / per_metre;
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::load(warp_scenario(dir.path())).unwrap();
    let amplitudes = [0.01, 0.02, 0.025, 0.03];
    let e = study::envelope(&scenario, &amplitudes, 0.01, None, || {}).expect("study runs");
    // Below contact the nonlinear build's peak compression is the static warp's, to 1 %.
    let fl = |k: usize| {
        e.points[k]
            .reaches
            .iter()
            .find(|r| r.kind == EventKind::BumpStop)
            .unwrap()
            .clone()
    };
    for k in [0, 1] {
        let want = amplitudes[k] * per_metre / clearance;
        assert!(fl(k).time.is_none(), "{:?}", fl(k));
        assert!(
            (fl(k).reach / want - 1.0).abs() < 0.01,
            "{} vs {want}",
            fl(k).reach
        );
    }
    assert!(fl(2).time.is_some(), "contact at 0.025 m");
    // The one event group the car has: its stop, first touched between 0.02 and 0.025 m, at the
    // hand calculation's amplitude to the 1 % the peak compression was measured to.
    assert_eq!(e.events.len(), 1, "{:?}", e.events);
    let first = &e.events[0];
    assert_eq!(
        (first.kind, first.corner),
        (EventKind::BumpStop, Corner::FrontLeft)
    );
    let Crossing::At(a) = first.amplitude else {
        panic!("{:?}", first.amplitude)
    };
    assert!((a / expected - 1.0).abs() < 0.01, "{a} vs {expected}");
    assert_eq!(first.seen.map(|(a, _)| a), Some(0.025));
    // The command says it in words, and envelope.csv carries the part's reach and first contact
    // per amplitude, the figures the amplitude above is found from.
    let report = dir.path().join("envelope");
    let out = twincar(&[
        "envelope",
        dir.path().join("warp-scenario.toml").to_str().unwrap(),
        "--amplitudes",
        "0.01,0.02,0.025,0.03",
        "--out",
        report.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("nonlinear parts (nonlinear build): the bump stop FL first touches at an amplitude of 0.022"),
        "{text}"
    );
    let csv = std::fs::read_to_string(report.join("envelope.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let column = |name: &str| rows[0].iter().position(|h| *h == name).expect(name);
    assert_eq!(rows[0][0], "amplitude [m]");
    let (reach, time) = (
        column("bump_stop_fl_reach"),
        column("bump_stop_fl_time [s]"),
    );
    for (k, row) in rows[1..].iter().enumerate() {
        let r: f64 = row[reach].parse().unwrap();
        assert!((r - fl(k).reach).abs() <= 1e-12 * r, "{r} vs {:?}", fl(k));
        match fl(k).time {
            None => assert_eq!(row[time], "", "{row:?}"),
            Some(t) => assert!(
                (row[time].parse::<f64>().unwrap() - t).abs() < 1e-9,
                "{row:?}"
            ),
        }
    }
}

#[test]
fn a_linear_car_has_no_events_to_report() {
    let scenario = short_bump();
    let e = study::envelope(&scenario, &[0.01, 0.05], 0.01, None, || {}).expect("study runs");
    assert!(e.events.is_empty() && e.points.iter().all(|p| p.reaches.is_empty()));
}

#[test]
fn sensitivity_finds_a_mass_error_and_no_yaw_inertia_error() {
    use twincar::study::sensitivity::{self, DEFAULT_BRACKET};
    let scenarios = shipped(&["sedan-bump-left.toml"]);
    let keys = [
        ("body", "mass"),
        ("body", "yaw_inertia"),
        ("front", "tyre_damping"),
    ];
    let result = sensitivity::sensitivity(&scenarios, &keys, DEFAULT_BRACKET, || {}).unwrap();
    assert!(result.correct.iter().all(|j| j.passed));
    let (mass, yaw, tyre_damping) = (&result.rows[0], &result.rows[1], &result.rows[2]);
    // The linear 7-DOF model has no yaw freedom, and the sedan's tyres no damping (0 N s/m, which
    // no relative error changes): neither is in its model, so neither is searched, rather than
    // reported as an error too small to catch.
    for absent in [yaw, tyre_damping] {
        assert!(!absent.in_model, "{}", absent.key);
        assert_eq!((&absent.minus, &absent.plus), (&None, &None));
        assert_eq!(absent.runs, 0, "{}", absent.key);
    }
    assert!(mass.in_model);
    // The mass sets the static tyre loads (tyre_* are totals) and the heave mode: an error of
    // 1 % is far above what the exact pair resolves.
    for d in [&mass.minus, &mass.plus] {
        let d = d.as_ref().expect("a mass error is caught");
        assert!(d.size < 0.01, "{}", d.size);
        assert_eq!(d.scenario, "sedan-bump-left");
    }
}
