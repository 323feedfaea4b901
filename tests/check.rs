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
        r.join("vehicles/sedan.toml")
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
        stdout.contains("1 scenarios: 1 agree, 0 disagree, 0 errors"),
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

    // report.html shows every channel with a plot; traces.csv has both builds and the difference.
    let html = std::fs::read_to_string(out.join("bump/report.html")).unwrap();
    for name in twincar::channels::NAMES {
        assert!(html.contains(name), "report.html lacks {name}");
    }
    assert!(html.matches("<svg").count() >= twincar::channels::N_CHANNELS);
    let csv = std::fs::read_to_string(out.join("bump/traces.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "time [s]",
        "roll_acc_analytic [rad/s^2]",
        "roll_acc_multibody [rad/s^2]",
        "roll_acc_diff [rad/s^2]",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "traces.csv lacks {col}: {header}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["passed"], 1);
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

#[test]
fn tyre_lift_off_is_a_warning_in_the_summary() {
    // A 5 cm bump at 10 m/s throws the left wheels off the road (the linear tyre pulls): both
    // builds say so, and summary.json carries it.
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "bump", BUMP);
    let out = dir.path().join("report");
    let (code, stdout, stderr) = check(&[&s], &out);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let warnings = summary["scenarios"][0]["warnings"].as_array().unwrap();
    for build in ["analytic", "multibody"] {
        assert!(
            warnings.iter().any(|w| {
                let w = w.as_str().unwrap();
                w.starts_with(&format!("{build}: tyre_fl")) && w.contains("below zero")
            }),
            "{warnings:?}"
        );
    }
}
