//! Manners of the command line as a whole: every printing command ends quietly when its reader
//! closes the pipe, and every command and argument has help text.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn shipped(path: &str) -> String {
    root().join(path).to_string_lossy().into_owned()
}

/// A short scenario (a 1 cm bump 1 m ahead, 0.6 s) for the commands that run studies.
pub(crate) fn short_scenario(dir: &Path) -> PathBuf {
    let path = dir.join("short.toml");
    std::fs::write(
        &path,
        format!(
            "vehicle = {:?}\nspeed = \"10 m/s\"\nduration = 0.6\nbuilds = [\"analytic\", \"multibody\"]\n\
             [road]\nlead_in = 1.0\nlead_out = 5.0\n[[road.layer]]\nkind = \"bump\"\n\
             shape = \"half-cosine\"\nheight = 0.01\nlength = 0.5\npath = \"left\"\n",
            crate::common::sedan_path()
        ),
    )
    .unwrap();
    path
}

#[cfg(unix)]
#[test]
fn every_printing_command_ends_quietly_when_its_reader_closes() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let short = short_scenario(dir.path());
    let short = short.to_string_lossy().into_owned();
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        "scenario = \"short.toml\"\nmode = \"zip\"\n[[vary]]\nkey = \"front.damping\"\n\
         scale = { from = 0.8, to = 1.2, steps = 2 }\n",
    )
    .unwrap();
    let sweep = sweep.to_string_lossy().into_owned();
    let sedan = crate::common::sedan_path();
    let bump = shipped("scenarios/sedan-bump-left.toml");
    let baselines = shipped("scenarios/baselines");
    let measured = shipped("scenarios/roads/sorel-544m/profile_1.txt");
    let road = shipped("scenarios/roads/iso8608-c.toml");
    let commands: Vec<Vec<String>> = [
        vec!["--help"],
        vec!["modes", &sedan],
        vec!["modes", "--json", &sedan],
        vec!["road", "classify", &road],
        vec!["road", "generate", &road, "--out", &d("road.csv")],
        vec!["road", "show", &road, "--out", &d("road.svg")],
        vec!["baseline", "check", &bump, "--dir", &baselines],
        vec!["check", "--no-report", &short],
        vec!["check", &short, "--out", &d("report")],
        vec!["converge", &short, "--substeps", "1,2,4"],
        vec![
            "envelope",
            &short,
            "--amplitudes",
            "0.01,0.02",
            "--substeps",
            "5",
        ],
        vec!["selftest", &short],
        vec!["sweep", &sweep, "--out", &d("sweeps")],
        vec![
            "simulate",
            "--vehicle",
            &sedan,
            "--road",
            &road,
            "--speed",
            "20 m/s",
            "--duration",
            "1",
            "--out",
            &d("sim.csv"),
        ],
        vec!["frf", &sedan, "--out", &d("frf")],
        vec!["iri", &measured, "--out", &d("iri.csv")],
        vec![
            "ride",
            &measured,
            "--vehicle",
            &sedan,
            "--speed",
            "80 km/h",
            "--out",
            &d("ride"),
        ],
    ]
    .into_iter()
    .map(|c| c.into_iter().map(String::from).collect())
    .collect();
    for args in commands {
        let mut child = Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before the command prints anything: its first line meets a closed
        // pipe, whatever the timing.
        drop(child.stdout.take());
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(
            output.status.success() || output.status.signal() == Some(libc::SIGPIPE),
            "{args:?}: {:?}: {stderr}",
            output.status
        );
    }
}

#[test]
fn every_command_and_argument_has_help_text() {
    use clap::CommandFactory;
    fn walk(command: &clap::Command, path: &str, blank: &mut Vec<String>) {
        let path = format!("{path} {}", command.get_name());
        if command
            .get_about()
            .is_none_or(|a| a.to_string().trim().is_empty())
        {
            blank.push(path.clone());
        }
        for arg in command.get_arguments() {
            let id = arg.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            if help.trim().is_empty() {
                blank.push(format!("{path} <{id}>"));
            }
        }
        for sub in command.get_subcommands() {
            if sub.get_name() != "help" {
                walk(sub, &path, blank);
            }
        }
    }
    let mut blank = Vec::new();
    walk(&twincar::cli::Cli::command(), "", &mut blank);
    assert!(blank.is_empty(), "no help text: {blank:#?}");
}

#[test]
fn long_commands_draw_no_progress_bar_when_stderr_is_not_a_terminal() {
    // The bars (cli::progress) are for a person at a terminal: redirected, or in CI, stderr
    // carries nothing but what went wrong.
    let dir = tempfile::tempdir().unwrap();
    let short = short_scenario(dir.path());
    let commands: [&[&str]; 3] = [
        &["converge", "--substeps", "1,2,4"],
        &["envelope", "--amplitudes", "0.01,0.02", "--substeps", "5"],
        &["selftest"],
    ];
    for ci in [None, Some("true")] {
        for args in commands {
            let mut command = Command::new(env!("CARGO_BIN_EXE_twincar"));
            command.args(&args[..1]).arg(&short).args(&args[1..]);
            match ci {
                Some(v) => command.env("CI", v),
                None => command.env_remove("CI"),
            };
            let output = command.output().unwrap();
            let stdout = String::from_utf8_lossy(&output.stdout);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(!stdout.is_empty(), "{args:?} printed nothing");
            assert!(stderr.is_empty(), "{args:?} CI={ci:?}: stderr {stderr:?}");
        }
    }
}
