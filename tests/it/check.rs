//! `twincar check` end to end: exit codes, verdicts that name what disagrees, the report files,
//! and external builds that fail in each way they can.

use std::path::{Path, PathBuf};
use std::process::Command;
use twincar::compare::Status;
use twincar::engine::analytic::Fault;
use twincar::harness::{self, Overrides};
use twincar::scenario::Scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scenario file in `dir` whose vehicle and road are the shipped ones.
fn scenario(dir: &Path, name: &str, body: &str) -> PathBuf {
    let r = root().join("scenarios");
    let text = format!(
        "vehicle = {:?}\nspeed = \"10 m/s\"\n{body}\n",
        crate::common::sedan_path()
    )
    .replace("ROADS", &r.join("roads").to_string_lossy());
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn check(args: &[&Path], out: &Path) -> (i32, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .arg("check")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

const BUMP: &str =
    "road = \"ROADS/bump-left.toml\"\nduration = 2.5\nbuilds = [\"analytic\", \"multibody\"]";

#[test]
fn agreeing_builds_exit_0_with_a_full_report() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "bump", BUMP);
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&s], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout.contains("bump") && stdout.contains("PASS"),
        "{stdout}"
    );
    assert!(
        stdout.contains("1 scenarios, 1 comparisons: 1 agree, 0 disagree, 0 errors"),
        "{stdout}"
    );

    // junit.xml parses and has one testcase per channel, none failing.
    let xml = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), twincar::channels::N_CHANNELS);
    assert!(!doc
        .descendants()
        .any(|n| n.has_tag_name("failure") || n.has_tag_name("error")));

    // report.html shows every channel with a plot; traces.csv has both builds.
    let html = std::fs::read_to_string(out.join("bump/report.html")).unwrap();
    for name in twincar::channels::NAMES {
        assert!(html.contains(name), "report.html lacks {name}");
    }
    assert_eq!(
        html.matches("<div class=\"chart\">").count(),
        twincar::channels::N_CHANNELS
    );
    let csv = std::fs::read_to_string(out.join("bump/traces.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "time [s]",
        "roll_acc_analytic [rad/s^2]",
        "roll_acc_multibody [rad/s^2]",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "traces.csv lacks {col}: {header}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["agree"], 1);
    assert!(out.join("index.html").exists());
}

#[test]
fn a_deliberate_fault_fails_and_names_the_channel() {
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::load(scenario(dir.path(), "bump", BUMP)).unwrap();
    let correct = harness::run(&s, &Overrides::default()).unwrap();
    assert_eq!(correct.status(), Status::Pass);
    // Roll inertia 10 % off changes roll and nothing that is decoupled from it on a symmetric car:
    // the verdict must fail on roll and not on the channels roll cannot reach.
    let faulty = harness::run(
        &s,
        &Overrides {
            fault: Some(Fault::RollInertiaOff),
            ..Overrides::default()
        },
    )
    .unwrap();
    assert_eq!(faulty.status(), Status::Fail);
    let failed: Vec<&str> = faulty.verdicts[0]
        .channels
        .iter()
        .filter(|c| c.status == Status::Fail)
        .map(|c| c.channel.as_str())
        .collect();
    assert!(
        failed.contains(&"roll_acc") && failed.contains(&"roll"),
        "{failed:?}"
    );
    for decoupled in ["heave", "pitch", "heave_acc", "pitch_acc"] {
        assert!(
            !failed.contains(&decoupled),
            "{decoupled} failed: {failed:?}"
        );
    }
}

#[test]
fn disagreement_exits_1_and_the_table_names_the_channel() {
    let dir = tempfile::tempdir().unwrap();
    // The multibody build is 1e-3 off at best; a 1e-9 NRMSE demand on roll must fail, on roll.
    let s = scenario(
        dir.path(),
        "strict",
        &format!("{BUMP}\n[tolerance.channels.roll]\nnrmse = 1e-9"),
    );
    let (code, stdout, stderr) = check(&[&s], &dir.path().join("report"));
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stdout.contains("FAIL") && stdout.contains("roll (nrmse"),
        "{stdout}"
    );
}

#[test]
fn bad_scenario_exits_2_naming_file_and_key_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "typo", &format!("{BUMP}\nsubsteps = 20"));
    let out = dir.path().join("report");
    let (code, _, stderr) = check(&[&s], &out);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("typo.toml") && stderr.contains("unknown field `substeps`"),
        "{stderr}"
    );
    assert!(!out.exists(), "a report was written for bad input");

    let s = scenario(dir.path(), "bare", &BUMP.replace("\"10 m/s\"", "\"10\""));
    let s2 = std::fs::read_to_string(&s)
        .unwrap()
        .replace("\"10 m/s\"", "\"10\"");
    std::fs::write(&s, s2).unwrap();
    let (code, _, stderr) = check(&[&s], &out);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("key `speed`") && stderr.contains("no unit"),
        "{stderr}"
    );

    let s = scenario(
        dir.path(),
        "unknown",
        &BUMP.replace("\"multibody\"", "\"mystery\""),
    );
    let (code, _, stderr) = check(&[&s], &out);
    assert_eq!(code, 2);
    assert!(stderr.contains("unknown build `mystery`"), "{stderr}");
}

/// A scenario whose second build is the shell command `script`.
fn external(dir: &Path, name: &str, script: &str, timeout: f64) -> PathBuf {
    let exe = dir.join(format!("{name}.sh"));
    std::fs::write(&exe, format!("#!/bin/sh\n{script}\n")).unwrap();
    scenario(
        dir,
        name,
        &format!(
            "road = \"ROADS/bump-left.toml\"\nduration = 0.5\nbuilds = [\"analytic\", \"ext\"]\n\
             [external.ext]\ncommand = [\"sh\", {:?}]\ntimeout = {timeout}",
            exe
        ),
    )
}

#[test]
fn failing_external_builds_are_errors_of_that_build_never_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("crash", "echo 'model blew up' >&2; exit 3", 30.0, "exited with exit status: 3: model blew up"),
        ("hang", "sleep 30", 0.5, "did not finish within its timeout of 0.5 s"),
        ("nothing", "true", 30.0, "traces.csv: cannot read"),
        ("garbage", "printf 'time,heave\\n0,1\\n' > \"$TWINCAR_OUT\"", 30.0, "no column `roll`"),
        (
            "nan",
            // The analytic build's own traces with one NaN: echo the header, then NaN rows.
            "python3 -c \"import csv,os;r=list(csv.DictReader(open(os.environ['TWINCAR_INPUTS'])));\
names='time heave roll pitch heave_acc roll_acc pitch_acc wheel_fl wheel_fr wheel_rl wheel_rr susp_fl susp_fr susp_rl susp_rr tyre_fl tyre_fr tyre_rl tyre_rr'.split();\
w=csv.writer(open(os.environ['TWINCAR_OUT'],'w'));w.writerow(names);\
[w.writerow([x['time']]+['nan']*18) for x in r]\"",
            30.0,
            "non-finite value",
        ),
    ];
    for (name, script, timeout, expected) in cases {
        let s = external(dir.path(), name, script, timeout);
        let out = dir.path().join(format!("report-{name}"));
        let (code, stdout, stderr) = check(&[&s], &out);
        assert_eq!(code, 2, "{name}: {stdout}{stderr}");
        assert!(stdout.contains("ERROR"), "{name}: {stdout}");
        assert!(
            stdout.contains(expected),
            "{name}: expected `{expected}` in {stdout}"
        );
        // The report of a failed build is still written, and says so.
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains("\"errors\": 1"), "{name}: {summary}");
    }
}

#[test]
fn the_python_external_build_agrees_with_the_analytic_build() {
    let s = Scenario::load(root().join("scenarios/sedan-external-python.toml")).unwrap();
    let outcome = harness::run(&s, &Overrides::default()).unwrap();
    assert_eq!(
        outcome.status(),
        Status::Pass,
        "{:?}",
        outcome.verdicts[0].status
    );
    // Two independent codes of one linear model: the largest NRMSE is rounding-level.
    let worst = outcome.verdicts[0]
        .channels
        .iter()
        .filter_map(|c| c.metrics.as_ref().map(|m| m.nrmse))
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "worst NRMSE {worst}");
}

/// The `<testsuite>` elements of a junit.xml with their properties by name.
fn junit_suites(xml: &str) -> Vec<Vec<(String, String)>> {
    let doc = roxmltree::Document::parse(xml).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("testsuite"))
        .map(|suite| {
            suite
                .descendants()
                .filter(|n| n.has_tag_name("property"))
                .map(|p| {
                    (
                        p.attribute("name").unwrap().to_string(),
                        p.attribute("value").unwrap().to_string(),
                    )
                })
                .collect()
        })
        .collect()
}

fn property<'a>(suite: &'a [(String, String)], name: &str) -> Vec<&'a str> {
    suite
        .iter()
        .filter(|(n, _)| n == name)
        .map(|(_, v)| v.as_str())
        .collect()
}

#[test]
fn tyre_lift_off_passes_and_is_flagged_everywhere_once() {
    // A 5 cm bump at 10 m/s throws the left wheels off the road: the linear tyre pulls them down
    // instead, in both builds alike. The builds agree on that idealisation, so the verdict is
    // PASS (docs/metrics.md, "Validity warnings"), but every display flags it, and the lift-off
    // both builds see at both left corners reads as one line naming both builds and corners.
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "bump", BUMP);
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&s], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("bump ")).unwrap();
    assert!(line.contains("PASS") && line.contains("lift-off"), "{line}");
    let warning_lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("  bump: lift-off"))
        .collect();
    assert_eq!(warning_lines.len(), 1, "{stdout}");
    assert!(
        warning_lines[0].contains("at tyre_fl, tyre_rl (analytic, multibody)"),
        "{stdout}"
    );
    // The meaning is given once.
    assert_eq!(
        stdout.matches("would leave the road").count(),
        1,
        "{stdout}"
    );

    // summary.json keeps the data per build: the right wheels stay on the road, the left ones
    // go below zero load in both builds, within 2 % of each other (the builds agree).
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["warned"], 1);
    let validity = summary["comparisons"][0]["validity"].as_array().unwrap();
    let extreme = |build: &str, channel: &str| {
        validity
            .iter()
            .find(|w| w["build"] == build && w["channel"] == channel)
            .map(|w| {
                assert_eq!(w["kind"], "lift_off");
                assert!(w["samples"].as_u64().unwrap() > 0);
                w["extreme"].as_f64().unwrap()
            })
    };
    for channel in ["tyre_fl", "tyre_rl"] {
        let (a, m) = (
            extreme("analytic", channel).unwrap(),
            extreme("multibody", channel).unwrap(),
        );
        assert!(a < 0.0 && m < 0.0, "{channel}: {a} {m}");
        assert!((a - m).abs() < 0.02 * a.abs(), "{channel}: {a} {m}");
    }
    assert!(extreme("analytic", "tyre_fr").is_none() && extreme("analytic", "tyre_rr").is_none());

    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let row = index
        .lines()
        .find(|l| l.contains("bump/report.html"))
        .unwrap();
    assert!(
        row.contains("class=\"warn\"") && row.contains("lift-off"),
        "{row}"
    );
    let page = std::fs::read_to_string(out.join("bump/report.html")).unwrap();
    let h1 = page.lines().find(|l| l.starts_with("<h1>")).unwrap();
    assert!(h1.contains("badge warn") && h1.contains("lift-off"), "{h1}");
    // The page lists the warning before the verdict table.
    let listed = page
        .find("at tyre_fl, tyre_rl (analytic, multibody)")
        .unwrap();
    assert!(listed < page.find("Verdict per channel").unwrap());

    let xml = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    let suites = junit_suites(&xml);
    let warnings = property(&suites[0], "warning");
    assert_eq!(warnings.len(), 1, "{xml}");
    assert!(warnings[0].contains("at tyre_fl, tyre_rl (analytic, multibody)"));
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let system_out = |case: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name("testcase") && n.attribute("name") == Some(case))
            .unwrap()
            .children()
            .any(|n| n.has_tag_name("system-out"))
    };
    assert!(system_out("tyre_fl") && system_out("tyre_rl"));
    assert!(!system_out("tyre_fr") && !system_out("heave"));
}

#[test]
fn terminal_index_summary_and_junit_give_the_same_counts() {
    // Two scenarios, four comparisons: one two-build scenario with lift-off (a 5 cm bump), one
    // three-build scenario (three pairs) over a 5 mm bump, a tenth of the load swing: no lift-off.
    let dir = tempfile::tempdir().unwrap();
    let lift = scenario(dir.path(), "lift", BUMP);
    let three = scenario(
        dir.path(),
        "three",
        "duration = 2.5\nbuilds = [\"analytic\", \"multibody\", \"nonlinear\"]\n\
         [road]\nlead_in = 20.0\nlead_out = 30.0\n[[road.layer]]\nkind = \"bump\"\n\
         shape = \"half-cosine\"\nheight = 0.005\nlength = 0.5\npath = \"left\"",
    );
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&lift, &three], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let expected = twincar::compare::Counts {
        scenarios: 2,
        comparisons: 4,
        agree: 4,
        disagree: 0,
        errors: 0,
        holds: 0,
        departs: 0,
        warned: 1,
    };
    let line =
        "2 scenarios, 4 comparisons: 4 agree, 0 disagree, 0 errors; 1 scenarios with warnings";
    assert_eq!(expected.to_string(), line);
    assert!(stdout.lines().any(|l| l == line), "{stdout}");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains(&format!("<p>{line}.</p>")), "{index}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let counts: twincar::compare::Counts =
        serde_json::from_value(summary["counts"].clone()).unwrap();
    assert_eq!(counts, expected);
    assert_eq!(summary["comparisons"].as_array().unwrap().len(), 4);
    // junit.xml: a testsuite per comparison, its scenario, verdict and warnings as properties.
    let suites = junit_suites(&std::fs::read_to_string(out.join("junit.xml")).unwrap());
    let mut scenarios: Vec<&str> = suites
        .iter()
        .flat_map(|s| property(s, "scenario"))
        .collect();
    scenarios.dedup();
    let verdicts: Vec<&str> = suites.iter().flat_map(|s| property(s, "verdict")).collect();
    let mut warned: Vec<&str> = suites
        .iter()
        .filter(|s| !property(s, "warning").is_empty())
        .flat_map(|s| property(s, "scenario"))
        .collect();
    warned.dedup();
    assert_eq!(
        twincar::compare::Counts {
            scenarios: scenarios.len(),
            comparisons: suites.len(),
            agree: verdicts.iter().filter(|v| **v == "agree").count(),
            disagree: verdicts.iter().filter(|v| **v == "disagree").count(),
            errors: verdicts.iter().filter(|v| **v == "error").count(),
            holds: verdicts.iter().filter(|v| **v == "holds").count(),
            departs: verdicts.iter().filter(|v| **v == "departs").count(),
            warned: warned.len(),
        },
        expected
    );
    assert_eq!(scenarios, ["lift", "three"]);
}

/// The textbook sedan with a bump stop at the front wheels 10 mm from static equilibrium: the
/// 5 cm bump compresses the front left suspension well past it (the linear car reaches ~3 cm).
fn sedan_with_bump_stop(dir: &Path) -> PathBuf {
    let sedan = crate::common::SEDAN;
    let path = dir.join("sedan-stop.toml");
    let stop = "\n[front.bump_stop]\nclearance = 0.01\nstiffness = 100000.0\n";
    std::fs::write(&path, format!("{sedan}{stop}")).unwrap();
    path
}

/// A scenario over the 5 cm bump of the car with the bump stop, three builds, `extra` appended.
fn stop_scenario(dir: &Path, name: &str, builds: &str, extra: &str) -> PathBuf {
    let text = format!(
        "vehicle = {:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = 2.5\nbuilds = {builds}\n{extra}\n",
        sedan_with_bump_stop(dir),
        root().join("scenarios/roads/bump-left.toml"),
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

const THREE: &str = "[\"analytic\", \"nonlinear\", \"multibody\"]";

/// summary.json's (comparison, check, status) triples.
fn checks(out: &Path) -> Vec<(String, String, String)> {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let field = |k: &str| c[k].as_str().unwrap().to_string();
            (field("scenario"), field("check"), field("status"))
        })
        .collect()
}

fn row<'a>(stdout: &'a str, builds: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| l.contains(builds))
        .unwrap_or_else(|| panic!("no row for {builds}:\n{stdout}"))
}

#[test]
fn a_car_on_its_bump_stop_departs_from_the_linear_model_without_failing_the_run() {
    // The analytic build runs the car linearised (no stop); the nonlinear and multibody builds
    // carry the stop. analytic vs X is a linearisation check: it departs (the stop is physics the
    // linear model lacks) and says so, but the run exits 0 because the equation check, nonlinear
    // vs multibody, agrees.
    let dir = tempfile::tempdir().unwrap();
    let s = stop_scenario(dir.path(), "stop", THREE, "");
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&s], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    for pair in ["analytic vs nonlinear", "analytic vs multibody"] {
        let line = row(&stdout, pair);
        assert!(
            line.contains("DEPARTS")
                && line.contains("linearisation check: linear model departs (")
                && line.contains("from t = 2.0"),
            "{line}"
        );
    }
    let line = row(&stdout, "nonlinear vs multibody");
    assert!(
        line.contains("PASS") && !line.contains("linearisation"),
        "{line}"
    );
    assert!(
        stdout.contains(
            "1 scenarios, 3 comparisons: 1 agree, 0 disagree, 0 errors; 2 linearisation checks: \
             linear model holds in 0, departs in 2 (not failures);"
        ),
        "{stdout}"
    );
    assert_eq!(
        checks(&out),
        [
            ("stop [analytic vs nonlinear]", "linearisation", "fail"),
            ("stop [analytic vs multibody]", "linearisation", "fail"),
            ("stop [nonlinear vs multibody]", "equation", "pass"),
        ]
        .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
    );
    let xml = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    let suites = junit_suites(&xml);
    let of = |name| {
        suites
            .iter()
            .map(|s| property(s, name)[0])
            .collect::<Vec<_>>()
    };
    assert_eq!(of("check"), ["linearisation", "linearisation", "equation"]);
    assert_eq!(of("verdict"), ["departs", "departs", "agree"]);
    // A departure is not a JUnit failure (CI would go red on it), but each channel says it.
    assert!(!xml.contains("<failure"), "{xml}");
    assert!(xml.contains("linear model departs (linearisation check, not a failure)"));
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("departs (linearisation)"), "{index}");
}

#[test]
fn an_equation_check_that_disagrees_fails_a_run_of_a_nonlinear_car() {
    // The same car with a heave limit no two builds meet: the linearisation checks depart as
    // before, and the equation check nonlinear vs multibody now disagrees, which exits 1.
    let dir = tempfile::tempdir().unwrap();
    let tight = "[tolerance.channels.heave]\nnrmse = 1e-6";
    let s = stop_scenario(dir.path(), "stop", THREE, tight);
    let (code, stdout, stderr) = check(&[&s], &dir.path().join("report"));
    assert_eq!(code, 1, "{stdout}{stderr}");
    let line = row(&stdout, "nonlinear vs multibody");
    assert!(
        line.contains("FAIL") && line.contains("heave (nrmse"),
        "{line}"
    );
    assert!(row(&stdout, "analytic vs nonlinear").contains("DEPARTS"));
}

#[test]
fn a_linearised_scenario_checks_equations_only() {
    // `linearise = true` gives every build the linearised car: every comparison is an equation
    // check, and the three builds agree on it.
    let dir = tempfile::tempdir().unwrap();
    let s = stop_scenario(dir.path(), "stop", THREE, "linearise = true");
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&s], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(!stdout.contains("linearisation"), "{stdout}");
    assert!(
        stdout.contains("1 scenarios, 3 comparisons: 3 agree, 0 disagree, 0 errors; 1 scenarios"),
        "{stdout}"
    );
    assert!(checks(&out)
        .iter()
        .all(|(_, c, s)| c == "equation" && s == "pass"));
}

#[test]
fn a_scenario_of_linearisation_checks_only_says_nothing_guards_its_equations() {
    let dir = tempfile::tempdir().unwrap();
    let only = "[\"analytic\", \"nonlinear\"]";
    let s = stop_scenario(dir.path(), "alone", only, "");
    let (code, stdout, stderr) = check(&[&s], &dir.path().join("report"));
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout.contains("  alone: no equation check: every comparison is a linearisation check"),
        "{stdout}"
    );
    // A linear car's scenario of the same two builds is an equation check and says nothing.
    let linear = scenario(
        dir.path(),
        "linear",
        "road = \"ROADS/bump-left.toml\"\nduration = 2.5\nbuilds = [\"analytic\", \"nonlinear\"]",
    );
    let out = dir.path().join("linear-report");
    let (code, stdout, _) = check(&[&linear], &out);
    assert_eq!(code, 0, "{stdout}");
    assert!(!stdout.contains("no equation check"), "{stdout}");
    assert_eq!(checks(&out)[0].1, "equation");
}
