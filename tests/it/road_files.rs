//! Road files: every shipped road builds; each kind parses to the road it describes; bad files are
//! named with the line or key and the rule.

use std::path::{Path, PathBuf};
use twincar::road::spec::RoadSpec;
use twincar::road::{load, Road, Side};

fn roads() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roads")
}

fn shipped() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(roads()).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            let r = p.join("road.toml");
            if r.exists() {
                out.push(r);
            }
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn every_shipped_road_builds() {
    let all = shipped();
    assert!(all.len() >= 13, "{all:?}");
    for path in all {
        let road = load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (a, b) = road.extent();
        assert!(b > a + 20.0, "{}: extent {a}…{b}", path.display());
        // The lead-in is flat and level with the static car.
        for side in [Side::Left, Side::Right] {
            assert_eq!(road.height(side, a), 0.0, "{}", path.display());
            assert_eq!(road.slope(side, a), 0.0, "{}", path.display());
        }
    }
}

fn parse(text: &str) -> Result<RoadSpec, String> {
    RoadSpec::from_toml(text, "road.toml").map_err(|e| e.to_string())
}

#[test]
fn shipped_bump_is_the_half_cosine_asked_for() {
    let road = load(roads().join("bump-left.toml")).unwrap();
    assert_eq!(road.extent(), (-20.0, 30.5));
    assert_eq!(road.height(Side::Left, 0.25), 0.05);
    assert_eq!(road.height(Side::Right, 0.25), 0.0);
    let both = load(roads().join("bump-both.toml")).unwrap();
    assert_eq!(both.height(Side::Right, 0.25), 0.05);
}

#[test]
fn shipped_sines_are_in_and_anti_phase() {
    for (file, wavelength, sign) in [
        ("sine-1hz-in-phase.toml", 10.0, 1.0),
        ("sine-1hz-anti-phase.toml", 10.0, -1.0),
        ("sine-8hz-in-phase.toml", 1.25, 1.0),
        ("sine-8hz-anti-phase.toml", 1.25, -1.0),
    ] {
        let road = load(roads().join(file)).unwrap();
        // Past the fade-in: a full-amplitude crest a quarter wavelength into a period.
        let x = 5.0 * wavelength + 0.25 * wavelength;
        let l = road.height(Side::Left, x);
        let r = road.height(Side::Right, x);
        assert!(l > 0.0);
        assert!((r - sign * l).abs() < 1e-15, "{file}");
    }
}

#[test]
fn composition_sums_layers() {
    let road = load(roads().join("bump-on-measured.toml")).unwrap();
    let plain = load(roads().join("sorel-544m/road.toml")).unwrap();
    let x = 100.25;
    assert!((road.height(Side::Left, x) - plain.height(Side::Left, x) - 0.05).abs() < 1e-12);
    assert!((road.height(Side::Right, x) - plain.height(Side::Right, x)).abs() < 1e-15);
}

#[test]
fn each_kind_parses() {
    let spec = parse(
        r#"
        lead_in = 5.0
        [[layer]]
        kind = "bump"
        shape = "triangular"
        height = 0.02
        length = 4.0
        start = 1.0
        path = "right"
        [[layer]]
        kind = "sine"
        amplitude = 0.01
        wavelength = 2.0
        length = 20.0
        phase = 90.0
        start = 10.0
        [[layer]]
        kind = "swept-sine"
        amplitude = 0.001
        wavelengths = [10.0, 1.0]
        length = 50.0
        sweep = "linear"
        start = 40.0
        [[layer]]
        kind = "iso8608"
        gd_n0 = 1e-5
        waviness = 2.2
        length = 100.0
        spacing = 0.1
        seed = 3
        paths = "exponential"
        track = 1.6
        decay = 3.0
        "#,
    )
    .unwrap();
    assert_eq!(spec.layers.len(), 4);
    let road = spec.build().unwrap();
    assert_eq!(road.extent(), (-5.0, 100.0));
}

#[test]
fn bad_road_files_name_line_or_key() {
    let cases = [
        ("[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.05\nlength = 0.5\npath = \"left\"\nwidth = 2\n", "road.toml: line"),
        ("[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.05\nlength = 0.5\npath = \"left\"\nwidth = 2\n", "unknown field `width`"),
        ("[[layer]]\nkind = \"bump\"\nshape = \"round\"\nheight = 0.05\nlength = 0.5\npath = \"left\"\n", "unknown variant `round`"),
        ("[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.05\nlength = -0.5\npath = \"left\"\n", "layer 1, key `length`: must be a positive number"),
        ("[[layer]]\nkind = \"hill\"\n", "unknown variant `hill`"),
        ("lead_in = -1.0\n[[layer]]\nkind = \"sine\"\namplitude = 0.01\nwavelength = 1.0\nlength = 5.0\n", "key `lead_in`"),
        ("name = \"x\"\n", "at least one [[layer]]"),
        ("[[layer]]\nkind = \"iso8608\"\nclass = \"J\"\nlength = 100.0\n", "layer 1, key `class`: must be one of A–H"),
        ("[[layer]]\nkind = \"iso8608\"\nclass = \"C\"\ngd_n0 = 1e-4\nlength = 100.0\n", "exactly one of `class`"),
        ("[[layer]]\nkind = \"iso8608\"\nclass = \"C\"\nlength = 100.0\npaths = \"isotropic\"\n", "key `track`: coherent paths need"),
        ("[[layer]]\nkind = \"sine\"\namplitude = 0.01\nwavelength = 1.0\nlength = 5.0\nfade_in = 3.0\nfade_out = 3.0\n", "exceed the length"),
        ("[[layer]]\nkind = \"measured\"\nfile = \"p.csv\"\nunits = \"yards\"\n", "layer 1, key `units`: unknown length unit `yards`"),
        ("[[layer]]\nkind = \"measured\"\nfile = \"p.crg\"\n", "key `track`: an OpenCRG layer needs"),
        ("[[layer]]\nkind = \"measured\"\nfile = \"p.csv\"\nfilters = [{ kind = \"high-pass\", wavelength = 50.0, slope = 2 }]\n", "unknown field `slope`"),
    ];
    for (text, expected) in cases {
        let msg = parse(text)
            .err()
            .unwrap_or_else(|| panic!("accepted: {text}"));
        assert!(msg.contains(expected), "expected `{expected}` in `{msg}`");
    }
}

#[test]
fn measured_file_errors_name_the_measured_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("p.csv"),
        "distance,left,right\n0,0,0\n1,0,x\n",
    )
    .unwrap();
    let road = dir.path().join("r.toml");
    std::fs::write(&road, "[[layer]]\nkind = \"measured\"\nfile = \"p.csv\"\n").unwrap();
    let msg = load(&road).err().unwrap().to_string();
    assert!(
        msg.contains("p.csv: line 3, column `right`: `x` is not a number"),
        "{msg}"
    );
    std::fs::write(
        &road,
        "[[layer]]\nkind = \"measured\"\nfile = \"missing.csv\"\n",
    )
    .unwrap();
    let msg = load(&road).err().unwrap().to_string();
    assert!(msg.contains("missing.csv: cannot read"), "{msg}");
}

#[test]
fn measured_filters_and_resampling() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("distance,elevation\n");
    // A 1 % grade plus a 2 m undulation; the high-pass at 20 m removes the grade.
    for i in 0..2001 {
        let x = i as f64 * 0.1;
        text.push_str(&format!(
            "{x},{}\n",
            0.01 * x + 0.002 * (2.0 * std::f64::consts::PI * x / 2.0).sin()
        ));
    }
    std::fs::write(dir.path().join("g.csv"), text).unwrap();
    let road = dir.path().join("r.toml");
    std::fs::write(
        &road,
        "[[layer]]\nkind = \"measured\"\nfile = \"g.csv\"\nspacing = 0.05\ndatum = \"file\"\n\
         filters = [{ kind = \"high-pass\", wavelength = 20.0, order = 2 }]\n",
    )
    .unwrap();
    let r = load(&road).unwrap();
    // In the middle only the undulation remains (its gain at 2 m is 1 to within 1e-4); checked
    // at the file's own samples, where resampling adds no interpolation error.
    for k in 0..40 {
        let x = 100.0 + k as f64 * 0.1;
        let expected = 0.002 * (2.0 * std::f64::consts::PI * x / 2.0).sin();
        assert!((r.height(Side::Left, x) - expected).abs() < 2e-6, "x = {x}");
    }
}

#[test]
fn iso_band_above_nyquist_is_refused() {
    let msg = parse("[[layer]]\nkind = \"iso8608\"\nclass = \"C\"\nlength = 100.0\nspacing = 1.0\nband = [0.6, 2.0]\n")
        .err()
        .unwrap();
    assert!(
        msg.contains("layer 1, key `band`: starts at 0.6 cycles/m, above the Nyquist"),
        "{msg}"
    );
}

/// An unknown key in a layer is reported at its own line: a layer is read through its `kind`,
/// which buffers the table, and the line of the table's header (4) was given for a key on line 11.
#[test]
fn an_unknown_key_in_a_layer_is_reported_at_its_line() {
    let text =
        "name = \"x\"\nlead_in = 5.0\n\n[[layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\n\
                height = 0.05\nlength = 0.5\npath = \"left\"\nstart = 1.0\nheigth = 3\n";
    let e = RoadSpec::from_toml(text, "road.toml").unwrap_err();
    assert_eq!(e.location, "line 11", "{e}");
    assert!(e.rule.contains("unknown field `heigth`"), "{e}");
    // The same in a scenario's inline `[road]` table: the scenario's line, not that of a copy.
    let scenario = "vehicle = \"vehicles/sedan.toml\"\nspeed = \"36 km/h\"\n\
                    builds = [\"analytic\", \"multibody\"]\n\n[road]\nlead_in = 5.0\n\n\
                    [[road.layer]]\nkind = \"bump\"\nshape = \"half-cosine\"\nheight = 0.05\n\
                    length = 0.5\npath = \"left\"\n\"heigth\" = 3\n";
    let e = twincar::scenario::Scenario::from_toml(scenario, Path::new("s.toml")).unwrap_err();
    assert_eq!(e.location, "line 14", "{e}");
    assert!(e.rule.contains("unknown field `heigth`"), "{e}");
    // And a rule of a layer's value in an inline road names the table.
    let bad = scenario
        .replace("\"heigth\" = 3\n", "")
        .replace("length = 0.5", "length = -0.5");
    let e = twincar::scenario::Scenario::from_toml(&bad, Path::new("s.toml")).unwrap_err();
    assert_eq!(e.location, "table `road`, layer 1, key `length`", "{e}");
}
