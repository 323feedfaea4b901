//! External builds a user can trust: consent before any command runs, contained child processes
//! (environment, process group, bounded output), paths resolved against the scenario's folder,
//! validated settings, the declared step in the tolerances, kept work folders, unit headers, and
//! discovery that lists each scenario once.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use twincar::channels;
use twincar::compare::{first_order_error, Tolerances};
use twincar::harness::{self, Overrides};
use twincar::scenario::{self, Scenario};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn twincar(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_twincar"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn text(output: &Output) -> (i32, String, String) {
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// A short scenario over the textbook sedan and left bump whose second build is `[external.ext]`
/// with the given settings lines.
fn scenario(dir: &Path, name: &str, external: &str) -> PathBuf {
    let r = root().join("scenarios");
    let text = format!(
        "vehicle = {:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = 0.5\n\
         builds = [\"analytic\", \"ext\"]\n[external.ext]\n{external}\n",
        crate::common::sedan_path(),
        r.join("roads/bump-left.toml"),
    );
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// A scenario whose external build is the shell script `script`, with further settings lines.
fn shell(dir: &Path, name: &str, script: &str, settings: &str) -> PathBuf {
    let command = array(&["sh", "-c", script]);
    scenario(dir, name, &format!("command = {command}\n{settings}"))
}

/// `twincar check FILE --no-report` from `cwd`.
fn check_file(cwd: &Path, file: &Path) -> (i32, String, String) {
    text(&twincar(
        cwd,
        &["check", file.to_str().unwrap(), "--no-report"],
    ))
}

/// A TOML array of strings.
fn array(items: &[&str]) -> String {
    format!(
        "[{}]",
        items
            .iter()
            .map(|s| format!("{s:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn python_script() -> String {
    root()
        .join("scenarios/external/linear7dof.py")
        .to_string_lossy()
        .into_owned()
}

// ---------------------------------------------------------------------------------------------
// 1. The program path resolves against the scenario's folder

#[test]
fn the_shipped_external_scenario_runs_from_any_working_directory() {
    let elsewhere = tempfile::tempdir().unwrap();
    let absolute = root().join("scenarios/sedan-external-python.toml");
    let absolute = absolute.to_string_lossy();
    let runs = [
        (root().join("scenarios"), "sedan-external-python.toml"),
        (root().join("scenarios"), "./sedan-external-python.toml"),
        (root(), "scenarios/sedan-external-python.toml"),
        (elsewhere.path().to_path_buf(), absolute.as_ref()),
    ];
    for (cwd, file) in &runs {
        let (code, stdout, stderr) = text(&twincar(cwd, &["check", file, "--no-report"]));
        assert_eq!(code, 0, "from {}: {file}: {stdout}{stderr}", cwd.display());
        assert!(
            stdout.contains("sedan-external-python  analytic vs python  PASS"),
            "{stdout}"
        );
    }
}

#[test]
fn only_the_program_path_is_resolved_and_only_against_the_scenario_folder() {
    let dir = tempfile::tempdir().unwrap();
    let nested = dir.path().join("a/b");
    // `../../bin/sh` from a/b is <tmp>/bin/sh, which does not exist: it must not be found
    // through the work folder (where it would reach /bin/sh).
    let escape = scenario(
        &nested,
        "escape",
        "command = [\"../../bin/sh\", \"-c\", \"true\"]",
    );
    let (code, stdout, _) = check_file(dir.path(), &escape);
    assert_eq!(code, 2, "{stdout}");
    assert!(
        stdout.contains("cannot start `../../bin/sh -c true`"),
        "{stdout}"
    );
    // An argument that happens to name a file beside the scenario reaches the program unchanged.
    std::fs::write(nested.join("data.txt"), "x").unwrap();
    let seen = dir.path().join("argument.txt");
    let script = format!("printf %s \"$1\" > {:?}; exit 1", seen);
    let args = scenario(
        &nested,
        "args",
        &format!(
            "command = {}",
            array(&["sh", "-c", &script, "sh", "data.txt"])
        ),
    );
    let (code, stdout, _) = check_file(dir.path(), &args);
    assert_eq!(code, 2, "{stdout}");
    assert_eq!(std::fs::read_to_string(&seen).unwrap(), "data.txt");
}

// ---------------------------------------------------------------------------------------------
// 2. Consent

/// A folder with an ordinary scenario and two deep ones whose commands would leave a marker.
fn vendored_tree(dir: &Path) -> (PathBuf, PathBuf, Vec<PathBuf>) {
    let r = root().join("scenarios");
    std::fs::write(
        dir.join("plain.toml"),
        format!(
            "vehicle = {:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = 0.5\n\
             builds = [\"analytic\", \"nonlinear\"]\n",
            crate::common::sedan_path(),
            r.join("roads/bump-left.toml")
        ),
    )
    .unwrap();
    let markers: Vec<PathBuf> = ["one", "two"].iter().map(|m| dir.join(m)).collect();
    let a = shell(
        &dir.join("vendor/deep"),
        "innocent",
        &format!("touch {:?}", markers[0]),
        "",
    );
    let b = shell(
        &dir.join("vendor"),
        "other",
        &format!("touch {:?}", markers[1]),
        "",
    );
    (a, b, markers)
}

#[test]
fn scenarios_found_in_a_folder_run_no_external_command_without_consent() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, markers) = vendored_tree(dir.path());
    let (code, stdout, stderr) = text(&twincar(dir.path(), &["check", ".", "--no-report"]));
    assert_eq!(code, 2, "{stdout}{stderr}");
    // Refused before any build started: no table, no marker, and every command with its file.
    assert!(!stdout.contains("scenario "), "a build ran: {stdout}");
    assert!(markers.iter().all(|m| !m.exists()));
    for (file, marker) in [(&a, &markers[0]), (&b, &markers[1])] {
        let rel = file.strip_prefix(dir.path()).unwrap();
        let line = format!(
            "`sh -c touch {:?}` (build `ext` of ./{})",
            marker,
            rel.display()
        );
        assert!(stderr.contains(&line), "expected {line} in {stderr}");
    }
    assert!(stderr.contains("--allow-external"), "{stderr}");

    // With consent both run, each announced before the table.
    let (code, stdout, _) = text(&twincar(
        dir.path(),
        &["check", ".", "--no-report", "--allow-external"],
    ));
    assert_eq!(code, 2, "the markers write no traces: {stdout}");
    assert!(markers.iter().all(|m| m.exists()));
    let announced = stdout
        .find("running external command `sh -c touch")
        .unwrap();
    assert!(announced < stdout.find("scenario ").unwrap(), "{stdout}");
}

#[test]
fn a_scenario_named_on_the_command_line_runs_its_command_and_says_so_first() {
    let dir = tempfile::tempdir().unwrap();
    let (a, _, markers) = vendored_tree(dir.path());
    let (_, stdout, _) = check_file(dir.path(), &a);
    assert!(markers[0].exists() && !markers[1].exists());
    let announced = stdout
        .find(&format!(
            "running external command `sh -c touch {:?}`",
            markers[0]
        ))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(announced < stdout.find("scenario ").unwrap(), "{stdout}");
}

#[test]
fn the_main_job_refuses_the_shipped_external_scenario_without_consent() {
    let (code, stdout, stderr) = text(&twincar(&root(), &["check", "--no-report"]));
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.contains(
            "`external/linear7dof.py` (build `python` of scenarios/sedan-external-python.toml)"
        ),
        "{stderr}"
    );
}

#[test]
fn a_sweep_runs_external_commands_only_with_consent() {
    let dir = tempfile::tempdir().unwrap();
    let marker = dir.path().join("ran");
    shell(dir.path(), "base", &format!("touch {:?}", marker), "");
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        "scenario = \"base.toml\"\n[[vary]]\nkey = \"front.damping\"\nfactors = [1.0]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let args = [
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, _, stderr) = text(&twincar(dir.path(), &args));
    assert_eq!(code, 2, "{stderr}");
    let line = format!(
        "`sh -c touch {:?}` (build `ext` of {})",
        marker,
        dir.path().join("base.toml").display()
    );
    assert!(stderr.contains(&line), "expected {line} in {stderr}");
    assert!(!marker.exists() && !out.exists());
    let (_, stdout, stderr) = text(&twincar(
        dir.path(),
        &[&args[..], &["--allow-external"]].concat(),
    ));
    assert!(marker.exists(), "{stdout}{stderr}");
}

// ---------------------------------------------------------------------------------------------
// 3. Contained child processes

#[test]
fn the_command_sees_only_the_allowed_environment() {
    let dir = tempfile::tempdir().unwrap();
    let dump = dir.path().join("env.txt");
    let code = format!(
        "import os; open({:?}, 'w').write('\\n'.join(sorted(os.environ))); raise SystemExit(1)",
        dump
    );
    // The interpreter itself: `python3` on PATH may be a shell shim that adds its own variables.
    let python = Command::new("python3")
        .args(["-c", "import sys; print(sys.executable)"])
        .output()
        .expect("python3 is needed to run the external-build tests");
    let python = String::from_utf8(python.stdout).unwrap();
    let s = scenario(
        dir.path(),
        "env",
        &format!(
            "command = {}\nenv = [\"MY_SETTING\"]",
            array(&[python.trim(), "-c", &code])
        ),
    );
    let output = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(["check", s.to_str().unwrap(), "--no-report"])
        .env("LANG", "C.UTF-8")
        .env("CLOUD_SECRET_TOKEN", "leak")
        .env("MY_SETTING", "kept")
        .env("TWINCAR_EXTRA", "passed")
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let seen = std::fs::read_to_string(&dump).unwrap();
    let seen: Vec<&str> = seen.lines().collect();
    for name in &seen {
        assert!(
            ["PATH", "HOME", "LANG", "TMPDIR", "MY_SETTING"].contains(name)
                || name.starts_with("TWINCAR_"),
            "the command saw `{name}`: {seen:?}"
        );
    }
    for name in [
        "PATH",
        "LANG",
        "MY_SETTING",
        "TWINCAR_EXTRA",
        "TWINCAR_VEHICLE",
        "TWINCAR_INPUTS",
        "TWINCAR_OUT",
    ] {
        assert!(seen.contains(&name), "`{name}` missing: {seen:?}");
    }
}

/// Live (not yet reaped zombie) processes whose process group is `pgid`.
fn group_members(pgid: i32) -> Vec<i32> {
    let mut members = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // After the `(comm)` field: state, ppid, pgrp.
        let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
        if fields[0] != "Z" && fields[2].parse::<i32>() == Ok(pgid) {
            members.push(pid);
        }
    }
    members
}

/// Waits (SIGKILL takes effect asynchronously) until the group is empty or 10 s have passed, and
/// returns what is left.
fn members_after_kill(pgid: i32) -> Vec<i32> {
    for _ in 0..1000 {
        if group_members(pgid).is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    group_members(pgid)
}

fn read_pgid(file: &Path) -> i32 {
    for _ in 0..3000 {
        if let Ok(t) = std::fs::read_to_string(file) {
            if t.ends_with('\n') {
                return t.trim().parse().unwrap();
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the command never wrote {}", file.display());
}

#[test]
fn no_process_of_the_build_survives_its_timeout_or_its_exit() {
    let dir = tempfile::tempdir().unwrap();
    for (name, script, timeout, expected) in [
        // A background writer and a subshell's child, both grandchildren of twincar.
        (
            "hang",
            "(sleep 300 &); sleep 300 & sleep 300",
            "0.5",
            "did not finish within",
        ),
        (
            "leave",
            "sleep 300 & exit 3",
            "30",
            "exited with exit status: 3",
        ),
    ] {
        let pidfile = dir.path().join(format!("{name}.pid"));
        let script = format!("echo $$ > {pidfile:?}; {script}");
        let s = shell(dir.path(), name, &script, &format!("timeout = {timeout}"));
        let (code, stdout, _) = check_file(dir.path(), &s);
        assert_eq!(code, 2);
        assert!(stdout.contains(expected), "{name}: {stdout}");
        let pgid = read_pgid(&pidfile);
        assert_eq!(
            members_after_kill(pgid),
            Vec::<i32>::new(),
            "{name}: survivors"
        );
    }
}

#[test]
fn an_interrupted_twincar_kills_the_build_group() {
    let dir = tempfile::tempdir().unwrap();
    let pidfile = dir.path().join("pid");
    let script = format!("echo $$ > {pidfile:?}; sleep 300 & sleep 300");
    let s = shell(dir.path(), "interrupted", &script, "");
    for signal in [libc::SIGTERM, libc::SIGINT] {
        let _ = std::fs::remove_file(&pidfile);
        let mut child = Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(["check", s.to_str().unwrap(), "--no-report"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let pgid = read_pgid(&pidfile);
        assert!(!group_members(pgid).is_empty());
        // SAFETY: a signal to our own child.
        unsafe { libc::kill(child.id() as i32, signal) };
        let status = child.wait().unwrap();
        assert!(!status.success());
        assert_eq!(
            members_after_kill(pgid),
            Vec::<i32>::new(),
            "signal {signal}"
        );
    }
}

/// Peak resident memory of a finished child, bytes (wait4's ru_maxrss).
fn run_measuring_peak(cwd: &Path, args: &[&str]) -> (String, u64) {
    let child = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .current_dir(cwd)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id() as i32;
    let mut stdout = String::new();
    std::io::Read::read_to_string(&mut child.stdout.unwrap(), &mut stdout).unwrap();
    // SAFETY: wait4 writes only into the status and the rusage given.
    let peak = unsafe {
        let mut status = 0;
        let mut usage: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::wait4(pid, &mut status, 0, &mut usage), pid);
        usage.ru_maxrss as u64 * 1024
    };
    (stdout, peak)
}

#[test]
fn a_flood_of_standard_error_costs_bounded_memory_and_a_short_quote() {
    // 200 MB on one line: read whole (as before), it alone would be 200 MB of RSS.
    let dir = tempfile::tempdir().unwrap();
    let script = "head -c 200000000 /dev/zero | tr '\\0' x >&2; echo 'the last words' >&2; exit 1";
    let s = shell(dir.path(), "flood", script, "");
    let (stdout, peak) =
        run_measuring_peak(dir.path(), &["check", s.to_str().unwrap(), "--no-report"]);
    assert!(peak < 100_000_000, "peak RSS {peak} bytes");
    assert!(stdout.contains("exited with exit status: 1"), "{stdout}");
    assert!(stdout.contains("the last words"), "{stdout}");
    assert!(
        stdout.len() < 2000,
        "{} bytes of verdict table",
        stdout.len()
    );
}

#[test]
fn an_oversized_traces_file_is_refused_while_reading() {
    // 501 input instants justify about 2 MB; 50 MB on one line is refused, not parsed.
    let dir = tempfile::tempdir().unwrap();
    let script = "head -c 50000000 /dev/zero | tr '\\0' x > \"$TWINCAR_OUT\"";
    let s = shell(dir.path(), "huge", script, "");
    let (stdout, peak) =
        run_measuring_peak(dir.path(), &["check", s.to_str().unwrap(), "--no-report"]);
    assert!(stdout.contains("traces.csv: 50000000 bytes is larger than the 2056192 bytes 501 input instants justify"), "{stdout}");
    assert!(peak < 100_000_000, "peak RSS {peak} bytes");
}

#[test]
fn bad_external_settings_are_refused_at_load_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    for (settings, key, rule) in [
        (
            "command = []",
            "external.ext.command",
            "must name a program",
        ),
        ("command = [\"\"]", "external.ext.command", "is empty"),
        (
            "command = [\"true\"]\ntimeout = 0",
            "external.ext.timeout",
            "must be positive",
        ),
        (
            "command = [\"true\"]\ntimeout = -1",
            "external.ext.timeout",
            "must be positive",
        ),
        (
            "command = [\"true\"]\ntimeout = nan",
            "external.ext.timeout",
            "got NaN",
        ),
        (
            "command = [\"true\"]\ntimeout = 1e300",
            "external.ext.timeout",
            "at most 86400 s",
        ),
        (
            "command = [\"true\"]\nstep = 0",
            "external.ext.step",
            "must be positive",
        ),
        (
            "command = [\"true\"]\nenv = [\"A=B\"]",
            "external.ext.env",
            "`A=B` is not a variable name",
        ),
    ] {
        let path = scenario(dir.path(), "bad", settings);
        let err = Scenario::load(&path).unwrap_err().to_string();
        let expected = format!("{}: key `{key}`: ", path.display());
        assert!(
            err.starts_with(&expected) && err.contains(rule),
            "{settings}: {err}"
        );
        // The command line says the same and exits 2.
        let (code, _, stderr) = check_file(dir.path(), &path);
        assert_eq!(code, 2);
        assert!(stderr.contains(&expected), "{stderr}");
    }
}

// ---------------------------------------------------------------------------------------------
// 4. The contract: the declared step, the kept work folder, unit headers

#[test]
fn a_declared_step_enters_the_tolerances_like_the_multibody_substep() {
    let dir = tempfile::tempdir().unwrap();
    let command = format!("command = {}", array(&["python3", &python_script()]));
    let plain = Scenario::load(scenario(dir.path(), "plain", &command)).unwrap();
    let stepped = Scenario::load(scenario(
        dir.path(),
        "stepped",
        &format!("{command}\nstep = 1e-4"),
    ))
    .unwrap();
    // Each build declares its own step: none without `step`.
    let step = |s: &Scenario| s.catalogue.step(&s.builds[1], &Overrides::default());
    assert_eq!(step(&plain), 0.0);
    assert_eq!(step(&stepped), 1e-4);
    let outcome = harness::run(&stepped, &Overrides::default()).unwrap();
    let tolerances = Tolerances::default();
    // The pair's budget: the external build's step error, and the geometric floor a build of
    // unknown kinematics is given against the linear model.
    let overrides = Overrides::default();
    let vehicle = stepped.load_vehicle().unwrap();
    let budget = harness::budget(
        &stepped,
        &vehicle,
        &overrides,
        &outcome.runs[0],
        &outcome.runs[1],
    );
    assert_eq!(
        budget.numerical,
        twincar::compare::error_budget(first_order_error(1e-4))
    );
    assert_eq!(budget.h_sub, 1e-4);
    for c in &outcome.verdicts[0].channels {
        let metrics = c.metrics.as_ref().unwrap();
        let expected = tolerances
            .resolve_budget(&c.channel, &budget, stepped.dt)
            .measured(metrics);
        let unstepped = tolerances
            .resolve(&c.channel, 0.0, 0.0, stepped.dt)
            .measured(metrics);
        assert_eq!(c.limits.correlation, expected.correlation, "{}", c.channel);
        assert_eq!(c.limits.peak_error, expected.peak_error, "{}", c.channel);
        assert_eq!(c.limits.nrmse, expected.nrmse, "{}", c.channel);
        assert!(
            c.limits.correlation < unstepped.correlation,
            "{}",
            c.channel
        );
    }
}

#[test]
fn keep_work_keeps_inputs_traces_and_stderr_and_a_failure_names_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let keep = dir.path().join("work");
    let good = scenario(
        dir.path(),
        "good",
        &format!("command = {}", array(&["python3", &python_script()])),
    );
    let bad = shell(dir.path(), "bad", "echo broken >&2; exit 4", "");
    let args = [
        "check",
        good.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--no-report",
        "--keep-work",
        keep.to_str().unwrap(),
    ];
    let (code, stdout, _) = text(&twincar(dir.path(), &args));
    assert_eq!(code, 2, "{stdout}");
    let folder = |scenario: &str| {
        let entries: Vec<PathBuf> = std::fs::read_dir(keep.join(scenario))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(entries.len(), 1, "{entries:?}");
        entries[0].clone()
    };
    let kept = folder("good");
    for file in ["vehicle.toml", "inputs.csv", "traces.csv", "stderr.txt"] {
        assert!(
            kept.join(file).is_file(),
            "{file} not kept in {}",
            kept.display()
        );
    }
    let kept = folder("bad");
    assert_eq!(
        std::fs::read_to_string(kept.join("stderr.txt")).unwrap(),
        "broken\n"
    );
    assert!(
        stdout.contains(&format!("(work folder kept: {})", kept.display())),
        "{stdout}"
    );
    // A second run keeps a second folder beside the first rather than replacing it.
    text(&twincar(dir.path(), &args));
    assert_eq!(std::fs::read_dir(keep.join("bad")).unwrap().count(), 2);
}

/// The shipped Python build with its header rewritten to `header`.
fn with_header(dir: &Path, name: &str, header: &[String]) -> PathBuf {
    let rewrite =
        "import os,sys; p=os.environ['TWINCAR_OUT']; rows=open(p).read().split('\\n',1); \
                   open(p,'w').write(sys.argv[1]+'\\n'+rows[1])";
    let script = format!(
        "python3 {:?} && python3 -c \"{rewrite}\" '{}'",
        python_script(),
        header.join(",")
    );
    shell(dir, name, &script, "")
}

#[test]
fn traces_headers_may_carry_twincar_units_but_not_others() {
    let dir = tempfile::tempdir().unwrap();
    let mut header = vec![channels::column_header("time", "s")];
    header.extend(
        channels::NAMES
            .iter()
            .map(|n| channels::column_header(n, channels::unit_of(n).unwrap())),
    );
    assert_eq!(header[1], "heave [m]");
    let units = with_header(dir.path(), "units", &header);
    let (code, stdout, _) = check_file(dir.path(), &units);
    assert_eq!(code, 0, "{stdout}");
    header[1] = "heave [mm]".into();
    let wrong = with_header(dir.path(), "wrong", &header);
    let (code, stdout, _) = check_file(dir.path(), &wrong);
    assert_eq!(code, 2);
    assert!(
        stdout.contains("line 1: column `heave [mm]`: twincar's unit for `heave` is `m`, not `mm`"),
        "{stdout}"
    );
}

// ---------------------------------------------------------------------------------------------
// 5. Discovery

#[test]
fn discovery_lists_each_scenario_once_through_symbolic_link_loops() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "only", "command = [\"true\"]");
    std::os::unix::fs::symlink(".", dir.path().join("self")).unwrap();
    let found = scenario::discover(&[dir.path().to_path_buf()]).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].path, s);
    assert!(!found[0].named);
    // Named as well as found: listed once, as named.
    let found = scenario::discover(&[dir.path().to_path_buf(), s.clone()]).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].named);
}

// ---------------------------------------------------------------------------------------------
// The shipped example carries the suspension parts (docs/external.md, "The parts")

/// The sedan with every part: front and rear bars, a damper curve with knees at ±0.15 m/s
/// (rebound twice bump) in front and at +0.1 m/s behind, scaled to the sedan's `damping`, a
/// linear bump stop and a rebound stop in front, a table bump stop behind, and tyres that lift
/// off. Built on the loaded sedan rather than on its text, so it holds whatever parts the shipped
/// file gains.
fn sedan_with_every_part() -> twincar::Vehicle {
    use twincar::parts::{Damper, Stop, StopLaw};
    let mut v = crate::common::sedan();
    v.tyre_lift_off = true;
    for c in twincar::Corner::ALL {
        let p = &mut v.corners[c.index()];
        if c.is_front() {
            p.anti_roll_stiffness = 20000.0;
            p.damper = Some(
                Damper::table(
                    &[-1.0, -0.15, 0.0, 0.15, 1.0],
                    &[-1040.0, -360.0, 0.0, 180.0, 520.0],
                )
                .unwrap(),
            );
            p.bump_stop = Some(Stop::new(0.03, &StopLaw::Stiffness(1e5)).unwrap());
            p.rebound_stop = Some(Stop::new(0.025, &StopLaw::Stiffness(5e4)).unwrap());
        } else {
            p.anti_roll_stiffness = 8000.0;
            p.damper =
                Some(Damper::table(&[-0.1, 0.0, 0.1, 0.8], &[-300.0, 0.0, 100.0, 300.0]).unwrap());
            let table = StopLaw::Table {
                deflection: vec![0.0, 0.01, 0.02],
                force: vec![0.0, 1000.0, 4000.0],
            };
            p.bump_stop = Some(Stop::new(0.035, &table).unwrap());
            p.rebound_stop = None;
        }
    }
    // Through the file format, as a user would write it (the reader takes `damping` as the scale).
    twincar::Vehicle::from_toml(&v.to_toml(), "parts.toml").unwrap()
}

/// The worst NRMSE over the channels of two runs on one grid, and its channel.
fn worst_nrmse(got: &twincar::Traces, want: &twincar::Traces) -> (f64, &'static str) {
    channels::NAMES
        .iter()
        .map(|&n| {
            let e = crate::common::nrmse(got.channel(n).unwrap(), want.channel(n).unwrap());
            (e, n)
        })
        .fold((0.0, ""), |w, x| if x.0 > w.0 { x } else { w })
}

/// A scenario over the sedan and the left bump (5 cm, 0.5 m, 10 m/s) for 3 s, with the shipped
/// example as build `python` and the given builds.
fn python_scenario(dir: &Path, builds: &[&str]) -> Scenario {
    let r = root().join("scenarios");
    let text = format!(
        "vehicle = {:?}\nroad = {:?}\nspeed = \"10 m/s\"\nduration = 3.0\nbuilds = {}\n\
         [external.python]\ncommand = {}\n",
        crate::common::sedan_path(),
        r.join("roads/bump-left.toml"),
        array(builds),
        array(&[&python_script()]),
    );
    let path = dir.join("parts.toml");
    std::fs::write(&path, text).unwrap();
    Scenario::load(path).unwrap()
}

fn traces<'a>(outcome: &'a twincar::Outcome, build: &str) -> &'a twincar::Traces {
    let run = outcome.runs.iter().find(|(n, _)| n == build).unwrap();
    run.1.as_ref().unwrap()
}

/// The example against the nonlinear build, which carries every part exactly (events located),
/// over a bump that drives the front left corner 26 mm past its bump stop and 15 mm past its
/// rebound stop, the rear left 28 mm past its table stop, and lifts both left wheels.
///
/// What may separate them is not the parts: the example has small-angle kinematics and
/// point-mass wheels, the nonlinear build finite rotations and 0.01 kg m² wheels, and that alone
/// separates the analytic build from the nonlinear one on the textbook sedan over this bump
/// (measured 2.9e-4, roll). With every part the gap measured 3.1e-4 (susp_fr): the parts add
/// under 10 %, so the test allows 1.5 times the textbook gap. The example's own step error is
/// far below it (RK4 at 0.1 ms against 25 µs: 9.4e-7), and the parts matter 500 times more
/// than the gap: the nonlinear build on the car linearised differs by 0.16.
#[test]
fn the_example_carries_every_part_as_the_nonlinear_build_does() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = python_scenario(dir.path(), &["nonlinear", "python"]);
    let (_, road) = harness::load_inputs(&scenario).unwrap();
    let car = sedan_with_every_part();
    let outcome =
        harness::run_vehicle(&scenario, &car, road.as_ref(), &Overrides::default()).unwrap();
    let (exact, python) = (traces(&outcome, "nonlinear"), traces(&outcome, "python"));

    // The run reaches every part, in both builds.
    for t in [exact, python] {
        let peak = |c: &str| {
            t.channel(c)
                .unwrap()
                .iter()
                .fold(f64::MIN, |m, x| m.max(*x))
        };
        let least = |c: &str| {
            t.channel(c)
                .unwrap()
                .iter()
                .fold(f64::MAX, |m, x| m.min(*x))
        };
        assert!(
            peak("susp_fl") > 0.03 + 0.02,
            "front bump stop: {}",
            peak("susp_fl")
        );
        assert!(
            least("susp_fl") < -0.025 - 0.01,
            "rebound stop: {}",
            least("susp_fl")
        );
        assert!(
            peak("susp_rl") > 0.035 + 0.02,
            "rear bump stop: {}",
            peak("susp_rl")
        );
        for c in ["tyre_fl", "tyre_rl"] {
            let airborne = t.channel(c).unwrap().iter().filter(|&&x| x == 0.0).count();
            assert!(
                airborne > 20,
                "{c} lifts off: {airborne} samples at zero load"
            );
            assert!(least(c) >= 0.0, "{c} never pulls: {}", least(c));
        }
    }

    let engine = |name: &str| scenario.engine(name, &Overrides::default()).unwrap();
    let run = |name: &str, v: &twincar::Vehicle| engine(name).run(v, &outcome.inputs).unwrap();
    let textbook = {
        let mut v = crate::common::sedan().linearised();
        v.corners
            .iter_mut()
            .for_each(|c| c.anti_roll_stiffness = 0.0);
        v
    };
    let (geometry, _) = worst_nrmse(&run("analytic", &textbook), &run("nonlinear", &textbook));
    let (gap, channel) = worst_nrmse(python, exact);
    let (parts, _) = worst_nrmse(&run("nonlinear", &car.linearised()), exact);
    assert!(
        gap <= 1.5 * geometry,
        "example vs nonlinear {gap:.3e} ({channel}), textbook geometry gap {geometry:.3e}"
    );
    assert!(
        parts > 100.0 * gap,
        "the parts matter: {parts:.3e} vs {gap:.3e}"
    );
}

/// With the bar alone the car is linear, so the example and the analytic build (the bar in its
/// stiffness matrix) are the same equations and agree to rounding, as on the textbook car
/// (1.2e-11 in the shipped scenario): any sign or track error in either bar would show at the
/// bar's share of the roll stiffness, here two fifths (28 of 70.75 kN m/rad).
#[test]
fn with_the_bars_alone_the_example_agrees_with_the_analytic_build_to_rounding() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = python_scenario(dir.path(), &["analytic", "python"]);
    let (_, road) = harness::load_inputs(&scenario).unwrap();
    let mut car = crate::common::sedan().linearised();
    for c in twincar::Corner::ALL {
        car.corners[c.index()].anti_roll_stiffness = if c.is_front() { 20000.0 } else { 8000.0 };
    }
    let outcome =
        harness::run_vehicle(&scenario, &car, road.as_ref(), &Overrides::default()).unwrap();
    let (gap, channel) = worst_nrmse(traces(&outcome, "python"), traces(&outcome, "analytic"));
    assert!(gap < 1e-9, "{gap:.3e} at {channel}");
}
