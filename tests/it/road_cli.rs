//! `twincar road …` end to end through the binary.

use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::road::{Profile, Road, Side};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_twincar"))
}

fn roads() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roads")
}

#[test]
fn generate_writes_the_analytic_bump() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bump.csv");
    let status = bin()
        .args(["road", "generate"])
        .arg(roads().join("bump-both.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--spacing", "0.01"])
        .status()
        .unwrap();
    assert!(status.success());
    let p = Profile::read_csv(&out).unwrap();
    assert_eq!(p.extent().0, -20.0);
    for (i, &x) in p.distance.iter().enumerate() {
        let h = if (0.0..0.5).contains(&x) {
            0.025 * (1.0 - (2.0 * std::f64::consts::PI * x / 0.5).cos())
        } else {
            0.0
        };
        assert!(
            (p.left[i] - h).abs() < 1e-15 && (p.right[i] - h).abs() < 1e-15,
            "x = {x}"
        );
    }
    // ERD output reads back (distance restarts at 0 in ERD) with the same heights.
    let erd = dir.path().join("bump.erd");
    assert!(bin()
        .args(["road", "generate"])
        .arg(roads().join("bump-both.toml"))
        .arg("--out")
        .arg(&erd)
        .args(["--spacing", "0.01"])
        .status()
        .unwrap()
        .success());
    let m = twincar::road::spec::Measured {
        datum: twincar::road::spec::Datum::File,
        ..twincar::road::spec::Measured::plain(&erd)
    };
    let back = m.read(&erd, 0).unwrap();
    assert_eq!(back.left, p.left);
    assert!((back.height(Side::Right, 20.25) - 0.05).abs() < 1e-12);
}

#[test]
fn classify_names_the_class() {
    let out = bin()
        .args(["road", "classify"])
        .arg(roads().join("iso8608-d.toml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("left") || l.starts_with("right"))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    for r in rows {
        assert_eq!(r.split_whitespace().nth(3), Some("D"), "{r}");
    }
}

#[test]
fn show_and_classify_write_svg() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("paths.svg");
    assert!(bin()
        .args(["road", "show"])
        .arg(roads().join("belgian-block/road.toml"))
        .arg("--out")
        .arg(&svg)
        .status()
        .unwrap()
        .success());
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let psd = dir.path().join("psd.svg");
    assert!(bin()
        .args(["road", "classify"])
        .arg(roads().join("sorel-544m/profile_1.txt"))
        .arg("--out")
        .arg(&psd)
        .status()
        .unwrap()
        .success());
    assert!(std::fs::read_to_string(&psd).unwrap().contains("G/H"));
}

#[test]
fn bad_input_exits_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[[layer]]\nkind = \"sine\"\namplitude = 0.01\nwavelength = 0\nlength = 5.0\n",
    )
    .unwrap();
    let out = bin()
        .args(["road", "generate"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("x.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("bad.toml: layer 1, key `wavelength`: must be a positive number"),
        "{err}"
    );
    assert!(!dir.path().join("x.csv").exists());
}

/// Without --spacing, `road generate` samples at the spacing the road's layers state: an ISO 8608
/// layer generated at 0.2 m comes out as its own samples, not resampled to 0.05 m.
#[test]
fn generate_honours_a_layers_own_spacing() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("iso.toml");
    std::fs::write(
        &road,
        "[[layer]]\nkind = \"iso8608\"\nclass = \"C\"\nlength = 40.0\nspacing = 0.2\nseed = 3\n",
    )
    .unwrap();
    let out = dir.path().join("iso.csv");
    let run = bin()
        .args(["road", "generate"])
        .arg(&road)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written = Profile::read_csv(&out).unwrap();
    let spec = twincar::road::spec::RoadSpec::load(&road).unwrap();
    let twincar::road::spec::LayerSpec::Iso8608 { road: iso, .. } = &spec.layers[0] else {
        panic!("an ISO 8608 layer");
    };
    let own = iso.generate();
    assert_eq!(written.len(), own.len());
    for i in 0..own.len() {
        assert!((written.distance[i] - own.distance[i]).abs() < 1e-12);
        assert!((written.left[i] - own.left[i]).abs() < 1e-15, "sample {i}");
    }
    // --spacing still rules when given.
    let run = bin()
        .args(["road", "generate"])
        .arg(&road)
        .arg("--out")
        .arg(&out)
        .args(["--spacing", "0.1"])
        .output()
        .unwrap();
    assert!(run.status.success());
    assert_eq!(Profile::read_csv(&out).unwrap().len(), 2 * own.len() - 1);
}
