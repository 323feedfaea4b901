//! Vehicle files: every validation rule has a test of its message (file, key, rule).

use twincar::vehicle::{Corner, Vehicle};

use crate::common::SEDAN;

fn parse(text: &str) -> Result<Vehicle, String> {
    Vehicle::from_toml(text, "cars/test.toml").map_err(|e| e.to_string())
}

/// The sedan with one `key = value` line replaced (the first line that starts with `key =`
/// inside `section`).
fn with(section: &str, key: &str, value: &str) -> String {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut done = false;
    for line in SEDAN.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        if !done && current == section && t.starts_with(&format!("{key} ")) {
            out.push(format!("{key} = {value}"));
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "test helper: no {section}.{key} in the sedan");
    out.join("\n")
}

fn without(section: &str, key: &str) -> String {
    with(section, key, "0").replace(&format!("\n{key} = 0"), "")
}

#[test]
fn sedan_reads_as_written() {
    let v = parse(SEDAN).unwrap();
    assert_eq!(v.name, "Mid-size sedan");
    assert_eq!(v.gravity, 9.81);
    assert_eq!(v.body.mass, 1200.0);
    assert_eq!(v.corner(Corner::FrontRight).spring_stiffness, 20000.0);
    assert_eq!(v.corner(Corner::RearLeft).unsprung_mass, 35.0);
    assert_eq!(v.corner_x(Corner::FrontLeft), 1.2);
    assert_eq!(v.corner_x(Corner::RearRight), -1.5);
    assert_eq!(v.corner_y(Corner::FrontLeft), 0.75);
    assert_eq!(v.corner_y(Corner::RearRight), -0.75);
}

#[test]
fn shipped_vehicles_all_read() {
    for name in ["sedan", "suv", "truck"] {
        Vehicle::load(format!("scenarios/vehicles/{name}.toml")).unwrap();
    }
}

#[test]
fn gravity_defaults_to_standard() {
    let v = parse(&SEDAN.replace("gravity = 9.81\n", "")).unwrap();
    assert_eq!(v.gravity, 9.81);
}

#[test]
fn corner_overrides_apply_to_one_corner_only() {
    let text = format!("{SEDAN}\n[corners.rear_right]\ndamping = 900.0\ntyre_damping = 50.0\n");
    let v = parse(&text).unwrap();
    assert_eq!(v.corner(Corner::RearRight).damping, 900.0);
    assert_eq!(v.corner(Corner::RearRight).tyre_damping, 50.0);
    assert_eq!(v.corner(Corner::RearLeft).damping, 1300.0);
    assert_eq!(v.corner(Corner::RearRight).spring_stiffness, 18000.0);
}

#[test]
fn to_toml_round_trips() {
    let text = format!("{SEDAN}\n[corners.front_left]\nspring_stiffness = 21000.0\n");
    let v = parse(&text).unwrap();
    assert_eq!(parse(&v.to_toml()).unwrap(), v);
}

#[test]
fn range_rule_for_masses_inertias_lengths_stiffnesses() {
    let cases = [
        ("body", "mass"),
        ("body", "roll_inertia"),
        ("body", "pitch_inertia"),
        ("body", "yaw_inertia"),
        ("body", "cg_to_front_axle"),
        ("body", "cg_to_rear_axle"),
        ("body", "track_front"),
        ("body", "track_rear"),
        ("front", "unsprung_mass"),
        ("front", "spring_stiffness"),
        ("rear", "tyre_stiffness"),
    ];
    for (section, key) in cases {
        for bad in ["0.0", "-1.0", "nan", "inf"] {
            let err = parse(&with(section, key, bad)).unwrap_err();
            assert!(err.starts_with("cars/test.toml: "), "{err}");
            assert!(
                err.contains(&format!("key `{section}.{key}`")),
                "{section}.{key} = {bad}: {err}"
            );
            assert!(err.contains("must be within ["), "{err}");
        }
    }
}

#[test]
fn damping_must_be_finite_and_non_negative_but_may_be_zero() {
    for (section, key) in [("front", "damping"), ("rear", "tyre_damping")] {
        parse(&with(section, key, "0.0")).unwrap();
        for bad in ["-0.5", "nan", "-inf"] {
            let err = parse(&with(section, key, bad)).unwrap_err();
            assert!(err.contains(&format!("key `{section}.{key}`")), "{err}");
            assert!(err.contains("must be within [0, 1e7] N s/m"), "{err}");
        }
    }
}

#[test]
fn gravity_must_be_positive() {
    let err = parse(&SEDAN.replace("gravity = 9.81", "gravity = -9.81")).unwrap_err();
    assert!(
        err.contains("key `gravity`") && err.contains("must be within [0.1, 100] m/s^2"),
        "{err}"
    );
}

#[test]
fn override_values_obey_the_same_rules_and_name_the_corner() {
    let text = format!("{SEDAN}\n[corners.front_right]\nspring_stiffness = -5.0\n");
    let err = parse(&text).unwrap_err();
    assert!(
        err.contains("key `corners.front_right.spring_stiffness`"),
        "{err}"
    );
    assert!(err.contains("must be within [1, 1e9] N/m, got -5"), "{err}");
}

#[test]
fn missing_keys_are_named() {
    let err = parse(&without("body", "pitch_inertia")).unwrap_err();
    assert!(err.contains("cars/test.toml"), "{err}");
    assert!(err.contains("missing field `pitch_inertia`"), "{err}");
    let err = parse(&without("rear", "tyre_damping")).unwrap_err();
    assert!(err.contains("missing field `tyre_damping`"), "{err}");
}

#[test]
fn unknown_keys_are_rejected_with_their_line() {
    let text = SEDAN.replace("track_rear = 1.5", "track_rear = 1.5\nwheel_base = 2.7");
    let line = text
        .lines()
        .position(|l| l.starts_with("wheel_base"))
        .unwrap()
        + 1;
    let err = parse(&text).unwrap_err();
    assert!(err.contains("unknown field `wheel_base`"), "{err}");
    assert!(err.contains(&format!("line {line}:")), "{err}");
    let err = parse(&format!("{SEDAN}\n[corners.middle]\ndamping = 1.0\n")).unwrap_err();
    assert!(err.contains("unknown field `middle`"), "{err}");
    let err = parse(&format!("{SEDAN}\ncolour = \"red\"\n")).unwrap_err();
    assert!(err.contains("unknown field `colour`"), "{err}");
}

#[test]
fn text_in_a_number_field_is_a_type_error() {
    let err = parse(&with("body", "mass", "\"heavy\"")).unwrap_err();
    assert!(err.contains("line"), "{err}");
    assert!(err.contains("invalid type"), "{err}");
}

#[test]
fn empty_name_is_rejected() {
    let err = parse(&SEDAN.replace("name = \"Mid-size sedan\"", "name = \" \"")).unwrap_err();
    assert!(
        err.contains("key `name`") && err.contains("must not be empty"),
        "{err}"
    );
}

#[test]
fn unreadable_file_names_the_file() {
    let err = Vehicle::load("no/such/car.toml").unwrap_err().to_string();
    assert!(err.starts_with("no/such/car.toml: cannot read"), "{err}");
}

/// The file an external build reads (docs/external.md): the vehicle-file layout with both axles
/// and then every corner written out, so the command resolves no defaults or overrides.
#[test]
fn to_toml_writes_the_axles_and_every_corner_out() {
    let text = format!("{SEDAN}\n[corners.rear_right]\ndamping = 900.0\n");
    let axle = |m: &str, k: &str, c: &str| {
        format!(
            "unsprung_mass = {m}\nspring_stiffness = {k}\ndamping = {c}\n\
             tyre_stiffness = 200000.0\ntyre_damping = 0.0\n"
        )
    };
    let front = axle("40.0", "20000.0", "1500.0");
    let rear = axle("35.0", "18000.0", "1300.0");
    let expected = format!(
        "name = \"Mid-size sedan\"\ngravity = 9.81\n\n[body]\nmass = 1200.0\nroll_inertia = 450.0\n\
         pitch_inertia = 2000.0\nyaw_inertia = 2200.0\ncg_to_front_axle = 1.2\n\
         cg_to_rear_axle = 1.5\ntrack_front = 1.5\ntrack_rear = 1.5\n\n[front]\n{front}\n\
         [rear]\n{rear}\n[corners.front_left]\n{front}\n[corners.front_right]\n{front}\n\
         [corners.rear_left]\n{rear}\n[corners.rear_right]\n{}",
        axle("35.0", "18000.0", "900.0")
    );
    assert_eq!(parse(&text).unwrap().to_toml(), expected);
}

/// An override is read onto its axle's values after the file is parsed; its errors still carry the
/// line of the key (or, for a mistyped value, of the `[corners.*]` header).
#[test]
fn override_errors_keep_their_line() {
    let text = format!("{SEDAN}\n[corners.rear_right]\ndamping = 900.0\ndampng = 1.0\n");
    let err = parse(&text).unwrap_err();
    let line = text.lines().count();
    assert!(
        err.contains(&format!("line {line}: unknown field `dampng`")),
        "{err}"
    );
    let text = format!("{SEDAN}\n[corners.rear_right]\ndamping = \"soft\"\n");
    let err = parse(&text).unwrap_err();
    let header = text.lines().count() - 1;
    assert!(
        err.contains(&format!("line {header}: invalid type")),
        "{err}"
    );
}

/// The sedan's text with `extra` appended (new tables and keys after the file's own).
fn plus(extra: &str) -> String {
    format!("{SEDAN}\n{extra}")
}

const CURVE: &str = "[front.damper]\nvelocity = [-0.5, -0.1, 0.0, 0.1, 0.5]\n\
                     force = [-2000.0, -800.0, 0.0, 400.0, 800.0]\n";

#[test]
fn a_damper_curve_sets_the_rate_at_rest_when_damping_is_left_out() {
    let text = without("front", "damping") + "\n" + CURVE;
    let v = parse(&text).unwrap();
    // Rebound 8000 N s/m and bump 4000 N s/m at the origin: the mean.
    assert_eq!(v.corner(Corner::FrontLeft).damping, 6000.0);
    assert_eq!(
        v.corner(Corner::FrontRight).damper_law().force(-0.3),
        -1400.0
    );
    assert!(!v.is_linear());
    assert!(v.linearised().is_linear());
    assert_eq!(v.linearised().corner(Corner::FrontLeft).damping, 6000.0);
}

#[test]
fn damping_beside_a_curve_scales_the_whole_curve_to_its_rate_at_rest() {
    // The sedan's front damping, 1500 N s/m, is a quarter of the curve's 6000.
    let v = parse(&plus(CURVE)).unwrap();
    let law = v.corner(Corner::FrontLeft).damper_law();
    assert_eq!(law.slope_at_zero(), 1500.0);
    assert_eq!(law.force(0.5), 200.0);
    assert_eq!(law.force(-0.5), -500.0);
    // The file written for other builds carries the curve as the builds run it.
    let back = parse(&v.to_toml()).unwrap();
    assert_eq!(back.corner(Corner::FrontLeft).damper_law(), law);
    assert_eq!(back, Vehicle { ..back.clone() });
    assert_eq!(back.corner(Corner::FrontRight).damping, 1500.0);
}

#[test]
fn a_corner_may_replace_its_axles_damper_curve_or_rescale_it() {
    let text = plus(&format!(
        "{CURVE}[corners.front_right.damper]\nvelocity = [-1.0, 1.0]\nforce = [-900.0, 900.0]\n\
         [corners.front_left]\ndamping = 3000.0\n"
    ));
    let v = parse(&text).unwrap();
    assert_eq!(v.corner(Corner::FrontRight).damping, 900.0);
    assert_eq!(v.corner(Corner::FrontRight).damper_law().force(0.5), 450.0);
    assert_eq!(v.corner(Corner::FrontLeft).damper_law().force(0.5), 400.0);
}

#[test]
fn a_damper_curve_breaking_a_rule_names_the_file_line_and_rule() {
    let text = plus("[front.damper]\nvelocity = [-0.5, 0.0, 0.5]\nforce = [-100.0, 0.0, -50.0]\n");
    let e = parse(&text).unwrap_err();
    assert!(
        e.contains("cars/test.toml") && e.contains("non-decreasing"),
        "{e}"
    );
    let line = SEDAN.lines().count() + 2;
    assert!(e.contains(&format!("line {line}")), "{e}");
    let text = without("rear", "damping");
    let e = parse(&text).unwrap_err();
    assert!(e.contains("[rear]") && e.contains("`damping`"), "{e}");
}

#[test]
fn stops_read_as_a_stiffness_or_a_table_and_not_both() {
    let text = plus(
        "[front.bump_stop]\nclearance = 0.06\nstiffness = 2e5\n\
         [rear.rebound_stop]\nclearance = 0.08\ndeflection = [0.0, 0.01]\nforce = [0.0, 500.0]\n",
    );
    let v = parse(&text).unwrap();
    let stop = v.corner(Corner::FrontLeft).bump_stop.clone().unwrap();
    assert_eq!(stop.clearance(), 0.06);
    assert!((stop.force(0.07) - 2e3).abs() < 1e-9);
    let rebound = v.corner(Corner::RearRight).rebound_stop.clone().unwrap();
    assert!((rebound.force(0.085) - 250.0).abs() < 1e-9);
    assert!(v.corner(Corner::FrontLeft).rebound_stop.is_none());
    assert_eq!(parse(&v.to_toml()).unwrap(), v);
    let both = plus("[front.bump_stop]\nclearance = 0.06\nstiffness = 2e5\ndeflection = [0.0, 0.01]\nforce = [0.0, 1.0]\n");
    assert!(parse(&both).unwrap_err().contains("not both"));
    let negative = plus("[front.bump_stop]\nclearance = -0.01\nstiffness = 2e5\n");
    let e = parse(&negative).unwrap_err();
    assert!(e.contains("clearance") && e.contains("at least 0"), "{e}");
}

#[test]
fn an_anti_roll_bar_is_set_per_axle_and_refused_per_corner() {
    let v = parse(&with(
        "front",
        "damping",
        "1500.0\nanti_roll_stiffness = 25000.0",
    ))
    .unwrap();
    let bars = v.anti_roll();
    assert_eq!((bars[0].stiffness, bars[1].stiffness), (25000.0, 0.0));
    assert_eq!(v.corner(Corner::FrontRight).anti_roll_stiffness, 25000.0);
    assert_eq!(parse(&v.to_toml()).unwrap(), v);
    let e = parse(&plus("[corners.rear_left]\nanti_roll_stiffness = 1.0\n")).unwrap_err();
    assert!(
        e.contains("belongs to its axle") && e.contains("[rear]"),
        "{e}"
    );
    let e = parse(&with(
        "rear",
        "damping",
        "1300.0\nanti_roll_stiffness = -5.0",
    ))
    .unwrap_err();
    assert!(e.contains("rear.anti_roll_stiffness"), "{e}");
    let e =
        twincar::vehicle::fields::resolve("corners.front_left.anti_roll_stiffness").unwrap_err();
    assert!(e.to_string().contains("belong to the axle"), "{e}");
}

#[test]
fn tyres_lift_off_only_when_the_file_says() {
    assert!(!parse(SEDAN).unwrap().tyre_lift_off);
    let v = parse(&format!("tyre_lift_off = true\n{SEDAN}")).unwrap();
    assert!(v.tyre_lift_off && v.parts().unilateral_tyres && !v.is_linear());
    assert_eq!(parse(&v.to_toml()).unwrap(), v);
}

/// Regression: `damping = 0` beside a curve scaled it flat, a curve the reader refuses, so the
/// file written for external builds and sweeps did not read back.
#[test]
fn damping_beside_a_curve_must_be_above_zero() {
    let e = parse(&(with("front", "damping", "0.0") + "\n" + CURVE)).unwrap_err();
    assert!(
        e.contains("key `front.damping`") && e.contains("must be above 0"),
        "{e}"
    );
    let corner = plus(&format!("{CURVE}[corners.front_right]\ndamping = 0.0\n"));
    let e = parse(&corner).unwrap_err();
    assert!(e.contains("key `corners.front_right.damping`"), "{e}");
    // Without a curve a zero rate is a car without dampers, as before.
    parse(&with("front", "damping", "0.0")).unwrap();
}

#[test]
fn a_corner_may_replace_its_axles_stops_and_keeps_the_rest() {
    let text = plus(
        "[front.bump_stop]\nclearance = 0.06\nstiffness = 2e5\n\
         [corners.front_right.bump_stop]\nclearance = 0.05\nstiffness = 3e5\n\
         [corners.front_right.rebound_stop]\nclearance = 0.07\nstiffness = 1e5\n",
    );
    let v = parse(&text).unwrap();
    let clearance = |c: Corner| v.corner(c).bump_stop.as_ref().map(|s| s.clearance());
    assert_eq!(clearance(Corner::FrontLeft), Some(0.06));
    assert_eq!(clearance(Corner::FrontRight), Some(0.05));
    assert_eq!(clearance(Corner::RearLeft), None);
    assert!(v.corner(Corner::FrontLeft).rebound_stop.is_none());
    assert!(
        (v.corner(Corner::FrontRight)
            .rebound_stop
            .as_ref()
            .unwrap()
            .force(0.08)
            - 1e3)
            .abs()
            < 1e-9
    );
    assert_eq!(parse(&v.to_toml()).unwrap(), v);
}

/// The file an external build reads carries the parts as the builds run them: each corner's
/// curve already scaled to its `damping`, the stops, the bar in `[front]`/`[rear]` only, and
/// `tyre_lift_off` at the top.
#[test]
fn to_toml_writes_the_parts_as_the_builds_run_them() {
    let text = format!(
        "tyre_lift_off = true\n{}\n{CURVE}[front.bump_stop]\nclearance = 0.05\nstiffness = 1e5\n",
        with("front", "damping", "3000.0\nanti_roll_stiffness = 25000.0")
    );
    let written = parse(&text).unwrap().to_toml();
    let table: toml::Table = written.parse().unwrap();
    assert_eq!(table["tyre_lift_off"].as_bool(), Some(true));
    assert_eq!(
        table["front"]["anti_roll_stiffness"].as_float(),
        Some(25000.0)
    );
    let corners = table["corners"].as_table().unwrap();
    for (name, corner) in corners {
        assert!(corner.get("anti_roll_stiffness").is_none(), "{name}");
    }
    // 3000 N s/m is half the curve's 6000: every force halved, velocities as written.
    let curve = &corners["front_left"]["damper"];
    let force: Vec<f64> = curve["force"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_float().unwrap())
        .collect();
    assert_eq!(force, [-1000.0, -400.0, 0.0, 200.0, 400.0]);
    assert_eq!(corners["front_right"]["damping"].as_float(), Some(3000.0));
    assert_eq!(
        corners["front_right"]["bump_stop"]["clearance"].as_float(),
        Some(0.05)
    );
    assert!(corners["rear_left"].get("damper").is_none());
}
