//! Measured-file readers: round trips, the 544 m profile, and every kind of bad input named by
//! file, line and rule.

use std::path::{Path, PathBuf};
use twincar::road::erd::{self, Erd};
use twincar::road::spec::{Measured, RoadSpec};
use twincar::road::table::{Scales, Table};
use twincar::road::{Profile, Road, Side};

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Reads a CSV the way a road file would and returns the error text (which must name the file).
fn csv_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "bad.csv", text);
    let err = Table::read_csv(&p, Scales::METRES).unwrap_err();
    assert_eq!(err.file, p);
    err.to_string()
}

#[test]
fn csv_bad_inputs_name_line_and_rule() {
    let cases = [
        (
            "distance,left,right\n0,0,0\n1,0,0\n1,0,0\n",
            "line 4, column `distance`: distance 1 repeats",
        ),
        (
            "distance,left,right\n0,0,0\n2,0,0\n1,0,0\n",
            "line 4, column `distance`: distances must increase: 1 follows 2",
        ),
        (
            "distance,left,right\n0,0,0\n1,NaN,0\n",
            "line 3, column `left`: must be a finite number, got `NaN`",
        ),
        (
            "distance,left,right\n0,0,0\n1,,0\n",
            "line 3, column `left`: blank cell",
        ),
        (
            "distance,left,right\n0,0,0\n1,0\n",
            "line 3: expected 3 columns, found 2",
        ),
        (
            "distance,left,right\n0,0,0\n1,0,0,4\n",
            "line 3: expected 3 columns, found 4",
        ),
        (
            "distance,left,right\n0,0,0\n1,0.0x,0\n",
            "line 3, column `left`: `0.0x` is not a number",
        ),
        ("distance,left,right\n", "a header but no data rows"),
        (
            "distance,left,right\n0,0,0\n",
            "line 2: a profile needs at least two rows",
        ),
        (
            "station,left,right\n0,0,0\n",
            "line 1: header must start with `distance`",
        ),
    ];
    for (text, expected) in cases {
        let msg = csv_error(text);
        assert!(msg.contains("bad.csv: "), "{msg}");
        assert!(msg.contains(expected), "expected `{expected}` in `{msg}`");
    }
}

#[test]
fn csv_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let p = Profile {
        distance: (0..50).map(|i| 3.0 + i as f64 * 0.1).collect(),
        left: (0..50).map(|i| (i as f64 * 0.37).sin() * 0.01).collect(),
        right: (0..50)
            .map(|i| (i as f64 * 0.21).cos() * 0.003 - 1.0 / 3.0)
            .collect(),
    };
    let path = dir.path().join("p.csv");
    p.write_csv(&path).unwrap();
    assert_eq!(Profile::read_csv(&path).unwrap(), p);
}

#[test]
fn erd_round_trip_and_units() {
    let dir = tempfile::tempdir().unwrap();
    let p = Profile {
        distance: (0..40).map(|i| i as f64 * 0.25).collect(),
        left: (0..40).map(|i| (i as f64).sin() * 1e-3).collect(),
        right: (0..40).map(|i| (i as f64).cos() * 2e-3).collect(),
    };
    let path = dir.path().join("p.erd");
    erd::write(&p, 0.25, "round trip", &path).unwrap();
    let back = Measured::plain(&path).read(&path, 0).unwrap();
    // Default datum subtracts the first height: compare with the same shift.
    assert_eq!(back.distance, p.distance);
    for i in 0..40 {
        assert!((back.left[i] - (p.left[i] - p.left[0])).abs() < 1e-18);
        assert!((back.right[i] - (p.right[i] - p.right[0])).abs() < 1e-18);
    }
    let erd = Erd::read(&path).unwrap();
    assert_eq!(erd.names, ["left", "right"]);
    assert_eq!(erd.channels[0], p.left);

    // Units honoured: mm heights and ft spacing.
    let text = "ERDFILEV2.00\n     2,     3,     -1,      1,      5,       0.5,     -1,\n\
                TITLE   units\nUNITSNAMmm      in\nXUNITS  ft\nEND\n1 1\n2 2\n3 3\n";
    let path = write(&dir, "u.erd", text);
    let t = Erd::read(&path)
        .unwrap()
        .to_table(&path, None, None)
        .unwrap();
    assert_eq!(t.distance, [0.0, 0.5 * 0.3048, 1.0 * 0.3048]);
    assert_eq!(t.channels[0], [1e-3, 2e-3, 3e-3]);
    assert_eq!(t.channels[1], [1.0 * 0.0254, 2.0 * 0.0254, 3.0 * 0.0254]);
}

fn erd_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "bad.erd", text);
    let err = Erd::read(&p)
        .and_then(|e| e.to_table(&p, None, None))
        .unwrap_err();
    assert_eq!(err.file, p);
    err.to_string()
}

#[test]
fn erd_bad_inputs() {
    let head = "ERDFILEV2.00\n     2,     3,     -1,      1,      5,       0.25,     -1,\nUNITSNAMm       m\nXUNITS  m\nEND\n";
    let cases = [
        (
            format!("{head}0 0\n1 1\n"),
            "declares 3 samples per channel, but the file has 2",
        ),
        (
            format!("{head}0 0\n1 1\n2 2\n3 3\n"),
            "line 9: the header (line 2) declares 3 samples",
        ),
        (
            format!("{head}0 0\n1 x\n2 2\n"),
            "line 7, channel 2: `x` is not a number",
        ),
        (format!("{head}0 0\n1\n2 2\n"), "line 7: expected 2 values"),
        (
            head.replace("UNITSNAMm       m", "UNITSNAMm       furlong") + "0 0\n1 1\n2 2\n",
            "UNITSNAM: unknown length unit `furlong`",
        ),
        (
            head.replace("XUNITS  m\n", "") + "0 0\n1 1\n2 2\n",
            "no `XUNITS` line",
        ),
        (
            "ERDFILEV1\n".to_string(),
            "line 1: an ERD file starts with `ERDFILEV2.00`",
        ),
        (head.replace("END\n", ""), "no `END` line"),
    ];
    for (text, expected) in cases {
        let msg = erd_error(&text);
        assert!(msg.contains(expected), "expected `{expected}` in `{msg}`");
    }
}

#[test]
fn whitespace_columns_read_the_544_m_profile() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roads/sorel-544m/profile_1.txt");
    let t = Table::read_columns(&path, Scales::METRES).unwrap();
    assert_eq!(t.len(), 2177);
    assert_eq!(t.distance[0], 478.0);
    assert_eq!(t.distance[2176], 1022.0);
    assert_eq!(t.channels[0][0], 583.1370);
    let p = Measured::plain(&path).read(&path, 0).unwrap();
    assert_eq!(p.extent(), (0.0, 544.0));
    assert_eq!(p.uniform_spacing(), Some(0.25));
    assert_eq!(p.left, p.right);
    assert!((p.height(Side::Left, 0.25) - (583.1337 - 583.1370)).abs() < 1e-12);
}

#[test]
fn whitespace_columns_bad_inputs() {
    let dir = tempfile::tempdir().unwrap();
    for (text, expected) in [
        (
            "0 1\n1 2\n1 3\n",
            "line 3, column `distance`: distance 1 repeats",
        ),
        ("0 1\n1 2 3\n", "line 2: expected 2 columns, found 3"),
        ("0 1\n1 two\n", "line 2, column `1`: `two` is not a number"),
        ("\n# nothing\n", "no data rows"),
    ] {
        let p = write(&dir, "bad.txt", text);
        let msg = Table::read_columns(&p, Scales::METRES)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("bad.txt") && msg.contains(expected),
            "expected `{expected}` in `{msg}`"
        );
    }
}

/// RIDE layout: 17 lasers across the lane, left path the mean of lasers 3–7, right of 11–15.
#[test]
fn multi_laser_averaging() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("distance");
    for k in 1..=17 {
        text.push_str(&format!(",laser{k}"));
    }
    text.push('\n');
    for i in 0..5 {
        text.push_str(&format!("{}", i as f64 * 0.1));
        for k in 1..=17 {
            text.push_str(&format!(",{}", (k * 1000 + i) as f64));
        }
        text.push('\n');
    }
    write(&dir, "lasers.csv", &text);
    let road = write(
        &dir,
        "ride.toml",
        "[[layer]]\nkind = \"measured\"\nfile = \"lasers.csv\"\nunits = \"mm\"\ndatum = \"file\"\n\
         left = [3, 4, 5, 6, 7]\nright = [\"laser11\", \"laser12\", \"laser13\", \"laser14\", \"laser15\"]\n",
    );
    let built = RoadSpec::load(&road).unwrap().build().unwrap();
    // Mean of k·1000 + i over k = 3…7 is 5000 + i mm; over 11…15, 13000 + i mm.
    for i in 0..5 {
        let x = i as f64 * 0.1;
        assert!((built.height(Side::Left, x) - (5.0 + i as f64 * 1e-3)).abs() < 1e-12);
        assert!((built.height(Side::Right, x) - (13.0 + i as f64 * 1e-3)).abs() < 1e-12);
    }
    // A laser that is not there is named.
    let road = write(
        &dir,
        "bad.toml",
        "[[layer]]\nkind = \"measured\"\nfile = \"lasers.csv\"\nunits = \"mm\"\nleft = [3, 18]\nright = [11]\n",
    );
    let msg = RoadSpec::load(&road)
        .unwrap()
        .build()
        .err()
        .unwrap()
        .to_string();
    assert!(
        msg.contains("bad.toml: layer 1, key `left`: no channel 18"),
        "{msg}"
    );
}

/// A UTF-8 byte-order mark (what Windows editors write) is skipped by every text reader alike:
/// the ERD and column readers refused a file the CSV reader took.
#[test]
fn byte_order_mark_is_accepted_by_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let bom = "\u{feff}";
    let erd = write(
        &dir,
        "bom.erd",
        &format!("{bom}ERDFILEV2.00\n     1,     3,     -1,      1,      5,       0.5,     -1,\nUNITSNAMm\nXUNITS  m\nEND\n0\n1\n2\n"),
    );
    let csv = write(
        &dir,
        "bom.csv",
        &format!("{bom}distance,elevation\n0,0\n0.5,1\n1,2\n"),
    );
    let columns = write(&dir, "bom.txt", &format!("{bom}0 0\n0.5 1\n1 2\n"));
    for path in [erd, csv, columns] {
        let p = Measured::plain(&path)
            .read(&path, 0)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.distance, [0.0, 0.5, 1.0], "{}", path.display());
        assert_eq!(p.left, [0.0, 1.0, 2.0], "{}", path.display());
    }
}

/// Samples that fall on a profile's knots take the right-hand slope there, as `Road::slope`
/// promises: x0 + v·k·dt rounds a few ulps short of about a fifth of the knots, which took the
/// left-hand slope (the state is unaffected; the tyre damping force, and so the tyre load, was).
#[test]
fn wheel_inputs_at_knots_take_the_right_hand_slope() {
    use twincar::road::WheelInputs;
    use twincar::vehicle::Corner;
    let car = crate::common::sedan();
    // Knots every 0.1 m, a different slope on every segment; at 20 m/s and 5 ms every sample is a
    // knot, and the 2.7 m wheelbase is 27 knots, so the rear wheels are on knots too.
    let dx = 0.1;
    let n_knots = 400;
    let z = |j: usize| 1e-3 * ((j * j) % 7) as f64;
    let p = Profile {
        distance: (0..n_knots).map(|j| j as f64 * dx).collect(),
        left: (0..n_knots).map(z).collect(),
        right: (0..n_knots).map(|j| -z(j)).collect(),
    };
    let (speed, dt) = (20.0, 0.005);
    let inputs = WheelInputs::sample(&p, &car, speed, dt, 300);
    let mut short = 0;
    for corner in Corner::ALL {
        let behind = if corner.is_front() {
            0.0
        } else {
            car.wheelbase()
        };
        let sign = if corner.is_left() { 1.0 } else { -1.0 };
        for k in 0..inputs.len() {
            let x = speed * (k as f64 * dt) - behind;
            let j = (x / dx).round();
            if j < 0.0 {
                continue;
            }
            let j = j as usize;
            short += usize::from(x < p.distance[j]);
            let right_hand = sign * (z(j + 1) - z(j)) / dx;
            let rate = inputs.rate[corner.index()][k];
            assert!(
                (rate - speed * right_hand).abs() <= 1e-9 * speed,
                "{corner:?} k = {k} at knot {j}: rate {rate} vs right-hand {}",
                speed * right_hand
            );
            assert!((inputs.height[corner.index()][k] - sign * z(j)).abs() < 1e-15);
        }
    }
    // The case arises: some instants do land short of their knot.
    assert!(short > 50, "only {short} instants short of a knot");
}

/// The ERD reader holds heights to the same domain, in metres after `UNITSNAM`, naming the line.
#[test]
fn erd_heights_beyond_the_domain_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let head = "ERDFILEV2.00\n     1,     3,     -1,      1,      5,       0.25,     -1,\nUNITSNAMmm\nXUNITS  m\nEND\n";
    let ok = write(&dir, "ok.erd", &format!("{head}0\n15000\n0\n"));
    assert_eq!(Measured::plain(&ok).read(&ok, 0).unwrap().left[1], 15.0);
    let bad = write(&dir, "bad.erd", &format!("{head}0\n1e308\n0\n"));
    let e = Measured::plain(&bad).read(&bad, 0).unwrap_err();
    assert_eq!(e.location, "line 7, channel 1", "{e}");
    assert!(e.rule.contains("beyond ±10000 m"), "{e}");
}
