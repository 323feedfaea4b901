//! Sweeps: grid expansion, sharding and merging, vehicle keys, and the physics a damping sweep
//! must show.

use std::path::{Path, PathBuf};
use twincar::model::Model;
use twincar::modes::modes;
use twincar::sweep::{self, apply, Combine, Level, MergeError, Shard, Sweep, Table};
use twincar::vehicle::Corner;

/// A sweep file in a fresh folder over the shipped left-bump scenario's road, speed and builds
/// on the textbook sedan.
fn sweep_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let scenario = dir.join("bump-left.toml");
    let road = std::fs::canonicalize("scenarios/roads/bump-left.toml").unwrap();
    std::fs::write(
        &scenario,
        format!(
            "vehicle = {:?}\nroad = {road:?}\nspeed = \"10 m/s\"\n\
             builds = [\"analytic\", \"multibody\"]\n",
            crate::common::sedan_path()
        ),
    )
    .unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("scenario = {:?}\n{body}", scenario)).unwrap();
    path
}

use crate::common::sedan;

#[test]
fn a_grid_has_the_product_of_its_levels_and_the_last_entry_varies_fastest() {
    let dir = tempfile::tempdir().unwrap();
    let path = sweep_file(
        dir.path(),
        "grid",
        "[[vary]]\nkey = \"body.mass\"\nvalues = [1000.0, 1200.0, 1400.0]\n\
         [[vary]]\nkey = \"rear.damping\"\nrange = { from = 1000.0, to = 1600.0, steps = 4 }\n",
    );
    let s = Sweep::load(&path).unwrap();
    assert_eq!(s.mode, Combine::Grid);
    assert_eq!(s.len(), 12);
    assert_eq!(s.point(0), vec![Level::Set(1000.0), Level::Set(1000.0)]);
    assert_eq!(s.point(1), vec![Level::Set(1000.0), Level::Set(1200.0)]);
    assert_eq!(s.point(4), vec![Level::Set(1200.0), Level::Set(1000.0)]);
    assert_eq!(s.point(11), vec![Level::Set(1400.0), Level::Set(1600.0)]);
    assert_eq!(
        s.header()[..4],
        ["point", "body.mass [kg]", "rear.damping [N*s/m]", "verdict"].map(String::from)
    );
    // A sweep of the scenario's own builds unless it names others.
    assert_eq!(s.scenario.builds, ["analytic", "multibody", "nonlinear"]);
}

#[test]
fn zip_advances_entries_together_and_needs_equal_lengths() {
    let dir = tempfile::tempdir().unwrap();
    let zip = "mode = \"zip\"\n[[vary]]\nkey = \"front.damping\"\nscale = { from = 0.5, to = 1.5, steps = 5 }\n\
               [[vary]]\nkey = \"rear.damping\"\nfactors = [0.5, 0.75, 1.0, 1.25, 1.5]\n";
    let s = Sweep::load(sweep_file(dir.path(), "zip", zip)).unwrap();
    assert_eq!(s.len(), 5);
    assert_eq!(s.point(3), vec![Level::Scale(1.25), Level::Scale(1.25)]);
    let v = s.vehicle(&sedan(), 3).unwrap();
    assert_eq!(v.corner(Corner::FrontRight).damping, 1.25 * 1500.0);
    assert_eq!(v.corner(Corner::RearLeft).damping, 1.25 * 1300.0);
    let uneven = zip.replace("1.25, 1.5]", "1.25]");
    let err = Sweep::load(sweep_file(dir.path(), "uneven", &uneven)).unwrap_err();
    assert!(
        err.to_string().contains("zip needs equally many levels"),
        "{err}"
    );
}

#[test]
fn every_shard_partition_covers_every_point_exactly_once() {
    for total in [1, 7, 9, 15, 100] {
        for count in 1..=8 {
            let mut seen = vec![0; total];
            for index in 0..count {
                for p in (Shard { index, count }).points(total) {
                    assert_eq!(p % count, index);
                    seen[p] += 1;
                }
            }
            assert!(
                seen.iter().all(|&n| n == 1),
                "{total} points in {count} shards"
            );
        }
    }
    assert!("3/3".parse::<Shard>().is_err());
    assert!("1-3".parse::<Shard>().is_err());
    assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
}

#[test]
fn keys_reach_the_body_the_axles_and_single_corners() {
    let v = sedan();
    let w = apply(
        &v,
        "corners.rear_right.spring_stiffness",
        Level::Set(25000.0),
    )
    .unwrap();
    assert_eq!(w.corner(Corner::RearRight).spring_stiffness, 25000.0);
    assert_eq!(w.corner(Corner::RearLeft).spring_stiffness, 18000.0);
    let w = apply(&v, "body.mass", Level::Scale(1.5)).unwrap();
    assert_eq!(w.body.mass, 1800.0);
    let w = apply(&v, "gravity", Level::Set(9.80665)).unwrap();
    assert_eq!(w.gravity, 9.80665);
    let w = apply(&v, "front.tyre_stiffness", Level::Scale(0.5)).unwrap();
    assert_eq!(w.corner(Corner::FrontLeft).tyre_stiffness, 100000.0);
    assert_eq!(w.corner(Corner::FrontRight).tyre_stiffness, 100000.0);
    assert_eq!(w.corner(Corner::RearLeft).tyre_stiffness, 200000.0);
}

#[test]
fn key_errors_name_the_key_and_the_rule() {
    let v = sedan();
    let err = apply(&v, "corners.front_left.damping", Level::Set(-10.0))
        .unwrap_err()
        .to_string();
    assert!(err.contains("corners.front_left.damping"), "{err}");
    assert!(
        err.contains("must be within [0, 1e7] N s/m, got -10"),
        "{err}"
    );
    let err = apply(&v, "front.dampng", Level::Scale(1.0))
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown vehicle key `front.dampng`"), "{err}");
    let err = apply(&v, "corners.middle.damping", Level::Scale(1.0))
        .unwrap_err()
        .to_string();
    assert!(err.contains("corners.middle.damping"), "{err}");

    // In a sweep file the error also names the file and the entry, before anything runs.
    let dir = tempfile::tempdir().unwrap();
    let path = sweep_file(
        dir.path(),
        "negative",
        "[[vary]]\nkey = \"rear.damping\"\nrange = { from = -500.0, to = 500.0, steps = 3 }\n",
    );
    let err = Sweep::load(&path).unwrap_err().to_string();
    assert!(err.contains("negative.toml"), "{err}");
    assert!(err.contains("key `rear.damping` = -500"), "{err}");
    let path = sweep_file(
        dir.path(),
        "typo",
        "[[vary]]\nkey = \"body.mas\"\nvalues = [1.0]\n",
    );
    let err = Sweep::load(&path).unwrap_err().to_string();
    assert!(err.contains("[[vary]] entry 1 (key `body.mas`)"), "{err}");
    let path = sweep_file(
        dir.path(),
        "unknown",
        "colour = 1\n[[vary]]\nkey = \"body.mass\"\nvalues = [1.0]\n",
    );
    assert!(Sweep::load(&path)
        .unwrap_err()
        .to_string()
        .contains("colour"));
}

/// 2 × 3 analytic-only points: seconds even in a debug build.
fn small_sweep(dir: &Path, name: &str, extra: &str) -> Sweep {
    let body = format!(
        "[run]\nbuilds = [\"analytic\"]\n{extra}\n[[vary]]\nkey = \"front.spring_stiffness\"\n\
         factors = [0.9, 1.1]\n[[vary]]\nkey = \"body.mass\"\nvalues = [1100.0, 1200.0, 1300.0]\n"
    );
    Sweep::load(sweep_file(dir, name, &body)).unwrap()
}

/// Writes a table and its sidecar as `twincar sweep` does.
fn write_table(t: &Table, path: &Path) {
    let csv = t.to_csv();
    std::fs::write(path, &csv).unwrap();
    std::fs::write(Table::sidecar_path(path), t.sidecar(&csv)).unwrap();
}

#[test]
fn merged_shards_equal_the_unsharded_table_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_sweep(dir.path(), "small", "");
    let whole = sweep::table(&s, None, || {}).unwrap();
    assert_eq!(whole.rows.len(), 6);
    let mut shards = Vec::new();
    // Given out of order, as a scheduler's files arrive.
    for index in [2, 0, 1] {
        let t = sweep::table(&s, Some(Shard { index, count: 3 }), || {}).unwrap();
        let path = dir.path().join(format!("shard-{index}.csv"));
        write_table(&t, &path);
        shards.push((path.clone(), Table::read(&path).unwrap()));
    }
    let merged = sweep::merge(&shards).unwrap();
    assert_eq!(merged.to_csv(), whole.to_csv());

    // A shard counted twice, a shard missing, a shard of another sweep: all refused.
    let mut twice = shards.clone();
    twice.push(shards[0].clone());
    assert!(matches!(
        sweep::merge(&twice),
        Err(MergeError::Duplicate { point: 2, .. })
    ));
    assert!(matches!(
        sweep::merge(&shards[..2]),
        Err(MergeError::Missing { missing: 2, .. })
    ));
    let other = small_sweep(dir.path(), "small2", "plot = \"hz_bounce\"");
    assert_ne!(other.hash, s.hash);
    let foreign = sweep::table(&other, Some(Shard { index: 1, count: 3 }), || {}).unwrap();
    let mut mixed = shards[..2].to_vec();
    mixed.push((dir.path().join("foreign.csv"), foreign));
    let err = sweep::merge(&mixed).unwrap_err();
    assert!(matches!(err, MergeError::Mismatch { .. }), "{err}");
    assert!(err.to_string().contains("foreign.csv"), "{err}");
}

/// The table is a plain CSV (no `#` line, so every CSV reader takes it) with units in its header;
/// its sidecar records a SHA-256 of it, and a shard whose numbers were edited is refused.
#[test]
fn tables_are_plain_csv_and_an_edited_shard_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_sweep(dir.path(), "plain", "");
    let t = sweep::table(&s, Some(Shard { index: 0, count: 2 }), || {}).unwrap();
    let path = dir.path().join("plain.shard-0-of-2.csv");
    write_table(&t, &path);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(!text.starts_with('#'));
    // The csv crate with default settings, as any reader would: every row as wide as the header.
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header[..3],
        ["point", "front.spring_stiffness/base", "body.mass [kg]"]
    );
    for h in [
        "rms_heave_acc [m/s^2]",
        "min_tyre_load [N]",
        "hz_bounce [Hz]",
        "zeta_bounce",
    ] {
        assert!(header.iter().any(|c| c == h), "no `{h}` in {header:?}");
    }
    assert_eq!(
        reader.records().map(|r| r.unwrap().len()).sum::<usize>(),
        3 * header.len()
    );
    let sidecar: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("plain.shard-0-of-2.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(sidecar["shard"], "0/2");
    assert_eq!(sidecar["points"], 6);
    assert_eq!(Table::read(&path).unwrap(), t);
    // One digit of one figure changed: refused, naming the file and the sidecar.
    let row = text.lines().nth(1).unwrap();
    let edited_row = row.replacen(",1100.0,", ",1101.0,", 1);
    assert_ne!(row, edited_row);
    std::fs::write(&path, text.replacen(row, &edited_row, 1)).unwrap();
    let err = Table::read(&path).unwrap_err().to_string();
    assert!(
        err.contains("plain.shard-0-of-2.csv") && err.contains("edited"),
        "{err}"
    );
    assert!(err.contains("plain.shard-0-of-2.json"), "{err}");
    // A table without its sidecar is refused too.
    std::fs::write(&path, &text).unwrap();
    std::fs::remove_file(dir.path().join("plain.shard-0-of-2.json")).unwrap();
    assert!(Table::read(&path)
        .unwrap_err()
        .to_string()
        .contains("sidecar"));
}

#[test]
fn the_bounce_damping_ratio_scales_with_the_dampers() {
    // Reference: the modal (first-order) damping ratio ζ₁ = φᵀCφ / (2ω φᵀMφ) of the undamped
    // bounce shape φ, linear in C by construction. The damped eigenvalue departs from it only
    // through damping coupling to the other modes, a second-order effect: (ζ − ζ₁)/ζ₁ = O(ζ²).
    // So the sweep's ζ must (a) follow the factor to 1e-3 at light damping, (b) depart
    // quadratically (halving the damping quarters the departure), (c) stay within a few per cent
    // up to 1.4x (ζ ≈ 0.36, ζ² ≈ 0.13; the pitch mode only 8 % away makes the coefficient
    // small but not negligible).
    let dir = tempfile::tempdir().unwrap();
    let factors = [0.05, 0.1, 0.6, 0.8, 1.0, 1.2, 1.4];
    let body = format!(
        "mode = \"zip\"\n[run]\nbuilds = [\"analytic\"]\n\
         [[vary]]\nkey = \"front.damping\"\nfactors = {factors:?}\n\
         [[vary]]\nkey = \"rear.damping\"\nfactors = {factors:?}\n"
    );
    let s = Sweep::load(sweep_file(dir.path(), "damping", &body)).unwrap();
    let t = sweep::table(&s, None, || {}).unwrap();
    let col = t.header.iter().position(|h| h == "zeta_bounce").unwrap();
    let model = Model::new(&sedan());
    let bounce = modes(&model)
        .unwrap()
        .into_iter()
        .find(|m| m.name == "bounce")
        .unwrap();
    let phi = nalgebra::SVector::<f64, 7>::from(bounce.shape);
    let omega = 2.0 * std::f64::consts::PI * bounce.undamped_hz;
    let modal = (phi.transpose() * model.damping * phi)[0]
        / (2.0 * omega * (phi.transpose() * model.mass * phi)[0]);
    let departure: Vec<f64> = t
        .rows
        .iter()
        .zip(factors)
        .map(|(row, f)| row[col].parse::<f64>().unwrap() / (f * modal) - 1.0)
        .collect();
    assert!(departure[0].abs() < 1e-3, "{departure:?}");
    let ratio = departure[1] / departure[0];
    assert!(
        (3.5..4.5).contains(&ratio),
        "departure not quadratic: {departure:?}"
    );
    assert!(departure.iter().all(|d| d.abs() < 0.03), "{departure:?}");
    // At factor 1 the sweep reports what `modes` says of the unswept car.
    assert_eq!(t.rows[4][col].parse::<f64>().unwrap(), bounce.damping_ratio);
}

#[test]
fn the_shipped_sweeps_load() {
    let damping = Sweep::load("scenarios/sweeps/sedan-damping.toml").unwrap();
    assert_eq!((damping.mode, damping.len()), (Combine::Zip, 9));
    assert_eq!(damping.point(2), vec![Level::Scale(0.8), Level::Scale(0.8)]);
    let tyre_mass = Sweep::load("scenarios/sweeps/sedan-tyre-mass.toml").unwrap();
    assert_eq!((tyre_mass.mode, tyre_mass.len()), (Combine::Grid, 15));
}

/// The command line: a sweep in shards, merged, equals the unsharded table; a bad shard set
/// exits 2.
#[test]
fn the_command_runs_shards_and_merges_them() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_sweep(dir.path(), "cli", "");
    let twincar = |args: &[&std::ffi::OsStr]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = dir.path().join("out");
    let file = s.file.as_os_str();
    let o = twincar(&["sweep".as_ref(), file, "--out".as_ref(), out.as_os_str()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("cli.svg").exists());
    for shard in ["0/2", "1/2"] {
        let o = twincar(&[
            "sweep".as_ref(),
            file,
            "--shard".as_ref(),
            shard.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(0));
    }
    let merged = dir.path().join("merged.csv");
    let shard = |i: usize| out.join(format!("cli.shard-{i}-of-2.csv"));
    let o = twincar(&[
        "sweep".as_ref(),
        "merge".as_ref(),
        shard(0).as_os_str(),
        shard(1).as_os_str(),
        "--out".as_ref(),
        merged.as_os_str(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(out.join("cli.csv")).unwrap()
    );
    let o = twincar(&[
        "sweep".as_ref(),
        "merge".as_ref(),
        shard(0).as_os_str(),
        "--out".as_ref(),
        merged.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing from the shards"));
}

#[test]
fn the_bar_and_the_damper_curve_are_swept_whole() {
    let mut v = sedan().linearised();
    v.corners
        .iter_mut()
        .for_each(|c| c.anti_roll_stiffness = 17500.0);
    let w = apply(&v, "front.anti_roll_stiffness", Level::Scale(2.0)).unwrap();
    let bars = w.anti_roll();
    assert_eq!((bars[0].stiffness, bars[1].stiffness), (35000.0, 17500.0));
    let w = apply(&v, "rear.anti_roll_stiffness", Level::Set(0.0)).unwrap();
    assert_eq!(w.corner(Corner::RearRight).anti_roll_stiffness, 0.0);
    let e = apply(
        &v,
        "corners.front_left.anti_roll_stiffness",
        Level::Scale(2.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("belong to the axle"), "{e}");
    // A damper curve: the factor on `damping` multiplies every force of the curve.
    let curve = twincar::parts::Damper::table(
        &[-1.0, -0.125, 0.0, 0.125, 1.0],
        &[-950.0, -250.0, 0.0, 125.0, 475.0],
    )
    .unwrap();
    v.corners[0].damper = Some(curve.clone());
    v.corners[1].damper = Some(curve);
    let before = v.corner(Corner::FrontLeft).damper_law();
    let w = apply(&v, "front.damping", Level::Scale(0.5)).unwrap();
    for c in [Corner::FrontLeft, Corner::FrontRight] {
        let after = w.corner(c).damper_law();
        for speed in [-2.0, -0.5, -0.1, 0.05, 0.125, 0.7, 3.0] {
            let want = 0.5 * before.force(speed);
            assert!(
                (after.force(speed) - want).abs() < 1e-9 * want.abs(),
                "{c:?} at {speed}"
            );
        }
    }
    let e = apply(&v, "front.damping", Level::Scale(0.0)).unwrap_err();
    assert!(e.to_string().contains("slope at rest is 0"), "{e}");
}

#[test]
fn the_shipped_anti_roll_sweep_takes_the_front_bar_from_half_to_twice() {
    let s = Sweep::load("scenarios/sweeps/sedan-anti-roll.toml").unwrap();
    assert_eq!(s.len(), 7);
    let factors: Vec<Level> = (0..7).map(|p| s.point(p)[0]).collect();
    let want = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0].map(Level::Scale);
    assert_eq!(factors, want);
    assert_eq!(s.header()[1], "front.anti_roll_stiffness/base");
    assert_eq!(s.scenario.builds, ["nonlinear", "multibody"]);
}

/// The roll response to a 1 Hz anti-phase road as the front bar goes 0.5x to 2x, on the sedan
/// linearised with bars of 17500 (front) and 5750 N m/rad (rear), the nonlinear build (which
/// carries the bar) as reference.
///
/// With the rear wheels on the front wheels' road (wavelength = wheelbase), the body is one roll
/// oscillator driven through the roll stiffness, and 1 Hz lies below its roll mode (1.5 Hz
/// without bars): there the transmissibility falls as the stiffness rises, so the roll
/// acceleration falls with the bar (measured 0.446 to 0.407 rad/s²). On the shipped 10 m sine the
/// rear wheels meet the road 2.7 m later, 97° behind, and the body's roll follows the stiffness-
/// weighted mean of the two axles' road roll, |K_f·r + K_r·r·e^{-i97°}|/(K_f + K_r): stiffening
/// the stiffer axle brings it towards the front's own roll, so the roll response rises (quasi-
/// statically 0.665 to 0.719 of the road's roll from 0.5x to 2x; the sweep's RMS 0.298 to
/// 0.308 rad/s²).
#[test]
fn the_roll_response_follows_the_front_bar_as_the_axles_phase_says() {
    let dir = tempfile::tempdir().unwrap();
    let mut car = sedan().linearised();
    for c in Corner::ALL {
        car.corners[c.index()].anti_roll_stiffness = if c.is_front() { 17500.0 } else { 5750.0 };
    }
    std::fs::write(dir.path().join("bar.toml"), car.to_toml()).unwrap();
    let wheelbase = car.wheelbase();
    let roads = std::fs::canonicalize("scenarios/roads").unwrap();
    let in_phase = format!(
        "speed = \"{wheelbase} m/s\"\n[road]\nlead_in = 5.0\nlead_out = 5.0\n[[road.layer]]\n\
         kind = \"sine\"\namplitude = 0.01\nwavelength = {wheelbase}\nlength = {}\n\
         phase = 180.0\nfade_in = {}\nfade_out = {}\n",
        15.0 * wheelbase,
        2.0 * wheelbase,
        2.0 * wheelbase
    );
    let shipped = format!(
        "speed = \"10 m/s\"\nroad = {:?}\nduration = 10.0\n",
        roads.join("sine-1hz-anti-phase.toml")
    );
    let roll = |name: &str, road: &str| -> Vec<f64> {
        let scenario = dir.path().join(format!("{name}.toml"));
        let text =
            format!("vehicle = \"bar.toml\"\nbuilds = [\"nonlinear\", \"analytic\"]\n{road}");
        std::fs::write(&scenario, text).unwrap();
        let body = format!(
            "scenario = {scenario:?}\n[run]\nbuilds = [\"nonlinear\"]\n[[vary]]\n\
             key = \"front.anti_roll_stiffness\"\nscale = {{ from = 0.5, to = 2.0, steps = 7 }}\n"
        );
        let sweep = dir.path().join(format!("{name}-sweep.toml"));
        std::fs::write(&sweep, body).unwrap();
        let t = sweep::table(&Sweep::load(&sweep).unwrap(), None, || {}).unwrap();
        let col = t
            .header
            .iter()
            .position(|h| h.starts_with("rms_roll_acc"))
            .unwrap();
        t.rows.iter().map(|r| r[col].parse().unwrap()).collect()
    };
    let falls = roll("in-phase", &in_phase);
    assert!(falls.windows(2).all(|w| w[1] < w[0]), "{falls:?}");
    assert!(falls[6] < 0.95 * falls[0], "{falls:?}");
    let rises = roll("shipped", &shipped);
    assert!(rises.windows(2).all(|w| w[1] > w[0]), "{rises:?}");
}
