//! Output safety end to end: every command that writes refuses to destroy a user's folder, writes
//! whole or not at all, leaves no temporaries behind (even when killed), and says what it wrote.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn twincar(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out: Output = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shipped(path: &str) -> String {
    root()
        .join("scenarios")
        .join(path)
        .to_string_lossy()
        .into_owned()
}

/// A scenario over the textbook sedan and left bump, `duration` s, with `builds`; `extra` is
/// appended.
fn scenario(dir: &Path, name: &str, duration: f64, builds: &str, extra: &str) -> String {
    let path = dir.join(format!("{name}.toml"));
    fs::write(
        &path,
        format!(
            "vehicle = {:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = {duration}\n\
             builds = {builds}\n{extra}\n",
            crate::common::sedan_path(),
            shipped("roads/bump-left.toml"),
        ),
    )
    .unwrap();
    path.to_string_lossy().into_owned()
}

/// A scenario whose second build is a command that leaves `ran` in `dir` when it is started, so
/// a test can tell whether any build ran.
fn telltale(dir: &Path) -> String {
    let ran = dir.join("ran");
    scenario(
        dir,
        "telltale",
        0.5,
        "[\"analytic\", \"ext\"]",
        &format!("[external.ext]\ncommand = [\"touch\", {ran:?}]"),
    )
}

/// Every entry of `dir`, sorted, hidden ones included.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Names in `dir` (recursively) that look like twincar's temporaries.
fn litter(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(".twincar-tmp-") {
            found.push(e.path());
        } else if e.file_type().unwrap().is_dir() {
            found.extend(litter(&e.path()));
        }
    }
    found
}

/// A user's folder: a file and a sub-folder with a file.
fn user_folder(path: &Path) {
    fs::create_dir_all(path.join("sub")).unwrap();
    fs::write(path.join("keep.txt"), "mine").unwrap();
    fs::write(path.join("sub/notes.txt"), "also mine").unwrap();
}

fn user_folder_intact(path: &Path) {
    assert_eq!(entries(path), ["keep.txt", "sub"]);
    assert_eq!(fs::read_to_string(path.join("keep.txt")).unwrap(), "mine");
    assert_eq!(
        fs::read_to_string(path.join("sub/notes.txt")).unwrap(),
        "also mine"
    );
}

/// The report-folder commands, each with the arguments before `--out`.
fn folder_commands(dir: &Path) -> Vec<Vec<String>> {
    let s = telltale(dir);
    vec![
        vec!["check".into(), s.clone()],
        vec![
            "converge".into(),
            s.clone(),
            "--substeps".into(),
            "1,2,4".into(),
        ],
        vec!["envelope".into(), s, "--amplitudes".into(), "0.01".into()],
    ]
}

#[test]
fn a_foreign_folder_is_refused_before_any_build_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("mine");
    user_folder(&target);
    for args in folder_commands(dir.path()) {
        let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
        args.extend(["--out", "mine"]);
        let (code, stdout, stderr) = twincar(&args, dir.path());
        assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
        assert!(
            stderr.contains("mine: refusing to replace this folder")
                && stderr.contains("twincar did not write it")
                && stderr.contains("give --out a new or empty folder"),
            "{args:?}: {stderr}"
        );
        assert!(
            !dir.path().join("ran").exists(),
            "{args:?} ran a build first"
        );
        user_folder_intact(&target);
        assert!(litter(dir.path()).is_empty(), "{:?}", litter(dir.path()));
    }
}

#[test]
fn dot_dotdot_a_file_a_path_under_a_file_and_an_unwritable_parent_are_refused_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("file.txt"), "mine").unwrap();
    let cases = [
        (".", "an output needs a name of its own"),
        ("..", "an output needs a name of its own"),
        ("file.txt", "exists and is not a folder"),
        ("file.txt/report", "file.txt is not a folder"),
        // Root may write anywhere but not into /proc: an unwritable parent for any user.
        ("/proc/twincar-report", "cannot create files in /proc"),
    ];
    for args in folder_commands(dir.path()) {
        for (out, message) in cases {
            let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
            args.extend(["--out", out]);
            let (code, stdout, stderr) = twincar(&args, dir.path());
            assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
            assert!(stderr.contains(message), "{args:?}: {stderr}");
            assert!(!stdout.contains("PASS"), "{args:?} ran: {stdout}");
            assert!(!dir.path().join("ran").exists(), "{args:?} ran a build");
            assert_eq!(entries(dir.path()), ["file.txt", "telltale.toml"]);
            assert_eq!(
                fs::read_to_string(dir.path().join("file.txt")).unwrap(),
                "mine"
            );
        }
    }
}

#[test]
fn its_own_folder_is_replaced_whole_and_an_empty_one_is_used() {
    let dir = tempfile::tempdir().unwrap();
    // 2.5 s: the front wheels reach the bump after its 20 m lead-in.
    let s = scenario(dir.path(), "bump", 2.5, "[\"analytic\", \"multibody\"]", "");
    let runs: [&[&str]; 3] = [
        &["check", &s],
        &["converge", &s, "--substeps", "1,2,4"],
        &["envelope", &s, "--amplitudes", "0.01"],
    ];
    for (k, args) in runs.iter().enumerate() {
        let out = format!("out{k}");
        let target = dir.path().join(&out);
        fs::create_dir(&target).unwrap();
        let mut args = args.to_vec();
        args.extend(["--out", &out]);
        let (code, stdout, stderr) = twincar(&args, dir.path());
        assert!(code == 0 || code == 1, "{args:?}: {stdout}{stderr}");
        let first = entries(&target);
        assert!(
            first.contains(&twincar::io::MARKER.to_string()),
            "{first:?}"
        );
        // A file put into a report is part of the report: the next run replaces it all.
        fs::write(target.join("stray.txt"), "left in a report").unwrap();
        let (code, stdout, stderr) = twincar(&args, dir.path());
        assert!(code == 0 || code == 1, "{args:?}: {stdout}{stderr}");
        assert_eq!(entries(&target), first, "{args:?}");
        assert!(litter(dir.path()).is_empty(), "{:?}", litter(dir.path()));
    }
}

#[test]
fn stale_temporaries_of_dead_runs_go_and_look_alikes_stay() {
    let dir = tempfile::tempdir().unwrap();
    // A pid that ran and is gone.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let marker = |pid: u32| {
        format!(
            "written by twincar: this folder is replaced as a whole by its next run\npid {pid}\n"
        )
    };
    let stale = dir.path().join(".twincar-tmp-0badf00d");
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join(twincar::io::MARKER), marker(dead)).unwrap();
    fs::write(stale.join("traces.csv"), "half a report").unwrap();
    // Look-alikes: the name without the marker, a marker of other content, a live process's.
    let unmarked = dir.path().join(".twincar-tmp-mine");
    user_folder(&unmarked);
    let other = dir.path().join(".twincar-tmp-other");
    fs::create_dir(&other).unwrap();
    fs::write(other.join(twincar::io::MARKER), "my own notes\npid 1\n").unwrap();
    let live = dir.path().join(".twincar-tmp-live");
    fs::create_dir(&live).unwrap();
    fs::write(live.join(twincar::io::MARKER), marker(std::process::id())).unwrap();
    let file = dir.path().join(".twincar-tmp-file");
    fs::write(&file, marker(dead)).unwrap();

    let s = scenario(dir.path(), "bump", 0.5, "[\"analytic\", \"nonlinear\"]", "");
    let (code, stdout, stderr) = twincar(&["check", &s, "--out", "report"], dir.path());
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        !stale.exists(),
        "the dead run's staging folder is still there"
    );
    user_folder_intact(&unmarked);
    assert_eq!(
        fs::read_to_string(other.join(twincar::io::MARKER)).unwrap(),
        "my own notes\npid 1\n"
    );
    assert!(live.join(twincar::io::MARKER).exists());
    assert!(file.exists());
}

/// Sends SIGTERM to `child` once `ready` holds (polled; no timing is asserted) and returns its
/// exit code.
fn terminate_when(child: &mut std::process::Child, ready: impl Fn() -> bool) -> Option<i32> {
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it could be interrupted");
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    child.wait().unwrap().code()
}

/// The staging folder in `dir` with `file` in it, if there is one.
fn staged_with(dir: &Path, file: &str) -> bool {
    litter(dir).iter().any(|p| p.join(file).exists())
}

#[test]
fn sigterm_during_the_builds_or_the_write_leaves_the_old_report_and_no_litter() {
    let dir = tempfile::tempdir().unwrap();
    let quick = scenario(
        dir.path(),
        "quick",
        0.5,
        "[\"analytic\", \"nonlinear\"]",
        "",
    );
    let (code, stdout, stderr) = twincar(&["check", &quick, "--out", "report"], dir.path());
    assert_eq!(code, 0, "{stdout}{stderr}");
    let old = fs::read_to_string(dir.path().join("report/summary.json")).unwrap();
    // One minute of a car at 1 kHz, every sample kept: seconds of building, then a write of
    // ~70 MB of traces and 18 plots of 60 000 points.
    let long = scenario(
        dir.path(),
        "long",
        60.0,
        "[\"analytic\", \"nonlinear\"]",
        "",
    );
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(["check", &long, "--out", "report", "--traces", "full"])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    // During the builds: the staging folder exists, nothing is in it yet but the marker.
    let mut child = spawn();
    let code = terminate_when(&mut child, || staged_with(dir.path(), twincar::io::MARKER));
    assert_eq!(code, Some(143));
    // During the write: summary.json is the first file of the report.
    let mut child = spawn();
    let code = terminate_when(&mut child, || staged_with(dir.path(), "summary.json"));
    assert_eq!(code, Some(143));
    assert!(litter(dir.path()).is_empty(), "{:?}", litter(dir.path()));
    assert_eq!(entries(dir.path()), ["long.toml", "quick.toml", "report"]);
    assert_eq!(
        fs::read_to_string(dir.path().join("report/summary.json")).unwrap(),
        old
    );
    assert!(dir.path().join("report/quick/traces.csv").exists());
}

#[test]
fn simulate_refuses_a_folder_replaces_its_file_and_says_what_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = crate::common::sedan_path();
    let road = shipped("roads/bump-left.toml");
    let base = [
        "simulate",
        "--vehicle",
        &vehicle,
        "--road",
        &road,
        "--speed",
        "10 m/s",
        "--duration",
        "0.1",
        "--out",
    ];
    let run = |out: &str| {
        let mut args = base.to_vec();
        args.push(out);
        twincar(&args, dir.path())
    };
    user_folder(&dir.path().join("mine"));
    let (code, _, stderr) = run("mine");
    assert_eq!(code, 2);
    assert!(stderr.contains("mine: is a folder, not a file"), "{stderr}");
    user_folder_intact(&dir.path().join("mine"));
    let (code, _, stderr) = run("mine/keep.txt/traces.csv");
    assert_eq!(code, 2);
    assert!(stderr.contains("keep.txt is not a folder"), "{stderr}");
    user_folder_intact(&dir.path().join("mine"));

    fs::write(dir.path().join("traces.csv"), "an older run").unwrap();
    let (code, stdout, stderr) = run("traces.csv");
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        stdout.trim(),
        "traces.csv: 101 samples of 18 channels, t = 0 to 0.1 s"
    );
    let csv = fs::read_to_string(dir.path().join("traces.csv")).unwrap();
    assert_eq!(csv.lines().count(), 102);
    // A failing run leaves the file as it was and nothing beside it.
    let mut args = base.to_vec();
    args.extend(["traces.csv", "--dt", "-1"]);
    let (code, ..) = twincar(&args, dir.path());
    assert_eq!(code, 2);
    assert_eq!(
        fs::read_to_string(dir.path().join("traces.csv")).unwrap(),
        csv
    );
    assert!(litter(dir.path()).is_empty(), "{:?}", litter(dir.path()));
    // Missing parent folders are made.
    let (code, _, stderr) = run("new/deeper/traces.csv");
    assert_eq!(code, 0, "{stderr}");
    assert!(dir.path().join("new/deeper/traces.csv").exists());
}

#[test]
fn iri_and_frf_print_to_stdout_without_out() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("p.csv");
    let rows: String = (0..=2000)
        .map(|i| format!("{},{}\n", i as f64 * 0.1, 0.002 * (i as f64 * 0.37).sin()))
        .collect();
    fs::write(&profile, format!("distance,elevation\n{rows}")).unwrap();
    let p = profile.to_string_lossy();
    let (code, stdout, stderr) = twincar(&["iri", &p], dir.path());
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines[0], "start [m],end [m],iri [m/km]");
    assert_eq!(lines.len(), 3, "{stdout}");
    let (code, _, stderr) = twincar(&["iri", &p, "--out", "iri.csv"], dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        fs::read_to_string(dir.path().join("iri.csv")).unwrap(),
        stdout
    );

    let vehicle = crate::common::sedan_path();
    let (code, stdout, stderr) = twincar(&["frf", &vehicle], dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.starts_with("frequency"), "{}", &stdout[..80]);
    assert_eq!(stdout.lines().count(), 151);
    assert_eq!(entries(dir.path()), ["iri.csv", "p.csv"]);
}

#[test]
fn frf_says_what_it_wrote_and_writes_nothing_when_refused() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = crate::common::sedan_path();
    let (code, stdout, stderr) = twincar(&["frf", &vehicle, "--out", "frf"], dir.path());
    assert_eq!(code, 0, "{stderr}");
    // A magnitude and a phase plot per output.
    let plots = 2 * twincar::frf::OUTPUTS.len();
    assert_eq!(
        stdout.trim(),
        format!("frf/frf.csv: 150 frequencies from 0.1 to 30 Hz, and {plots} plots beside it")
    );
    assert_eq!(entries(&dir.path().join("frf")).len(), 1 + plots);
    // Masses of 1e300 overflow the model: exit 2, and not even the folder is made.
    let text = fs::read_to_string(&vehicle)
        .unwrap()
        .replacen("mass = ", "mass = 1e300 #", 1);
    fs::write(dir.path().join("huge.toml"), text).unwrap();
    let (code, stdout, stderr) = twincar(&["frf", "huge.toml", "--out", "bad"], dir.path());
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stderr.contains("huge.toml"), "{stderr}");
    assert!(!dir.path().join("bad").exists());
    let (code, stdout, _) = twincar(&["frf", "huge.toml"], dir.path());
    assert_eq!(code, 2);
    assert!(stdout.is_empty(), "{stdout}");
}

#[test]
fn road_show_says_what_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let road = shipped("roads/bump-left.toml");
    let (code, stdout, stderr) = twincar(
        &[
            "road",
            "show",
            &road,
            "--out",
            "paths.svg",
            "--spacing",
            "0.1",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    // 20 m lead-in before the bump at 0, 0.5 m of bump, 30 m lead-out: 50.5 m at 0.1 m.
    assert_eq!(
        stdout.trim(),
        "paths.svg: both wheel paths, 506 samples from -20 m to 30.5 m"
    );
    assert!(fs::read_to_string(dir.path().join("paths.svg"))
        .unwrap()
        .contains("<svg"));
}

#[test]
fn scenario_names_that_collide_with_report_files_or_are_too_long_are_refused_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let long = "n".repeat(300);
    for (name, rule) in [
        ("index.html", "a name the report keeps for its own file"),
        ("summary.json", "a name the report keeps for its own file"),
        ("assets", "a name the report keeps for its own file"),
        (long.as_str(), "file names are limited to 255"),
    ] {
        let s = scenario(
            dir.path(),
            "named",
            0.5,
            "[\"analytic\", \"nonlinear\"]",
            &format!("name = {name:?}"),
        );
        let (code, stdout, stderr) = twincar(&["check", &s, "--out", "report"], dir.path());
        assert_eq!(code, 2, "{stdout}{stderr}");
        assert!(
            stderr.contains("named.toml") && stderr.contains("key `name`") && stderr.contains(rule),
            "{stderr}"
        );
        assert!(!dir.path().join("report").exists());
    }
}

#[test]
fn check_in_a_fresh_clone_writes_reports_check_and_keeps_the_readme() {
    let dir = tempfile::tempdir().unwrap();
    let readme = fs::read_to_string(root().join("reports/README.md")).unwrap();
    fs::create_dir(dir.path().join("reports")).unwrap();
    fs::write(dir.path().join("reports/README.md"), &readme).unwrap();
    let s = scenario(dir.path(), "bump", 0.5, "[\"analytic\", \"nonlinear\"]", "");
    for _ in 0..2 {
        let (code, stdout, stderr) = twincar(&["check", &s], dir.path());
        assert_eq!(code, 0, "{stdout}{stderr}");
        assert!(
            stdout.ends_with("report: reports/check/index.html\n"),
            "{stdout}"
        );
    }
    assert_eq!(entries(&dir.path().join("reports")), ["README.md", "check"]);
    assert_eq!(
        fs::read_to_string(dir.path().join("reports/README.md")).unwrap(),
        readme
    );
    assert!(dir.path().join("reports/check/bump/report.html").exists());
}
