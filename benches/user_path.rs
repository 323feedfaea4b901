//! The commands a user runs, timed as the user runs them: the release binary on the shipped files,
//! wall clock, best of a few runs. Absolute seconds on a shared machine swing 2–3× with load, so
//! each figure is also given as a ratio against a fixed reference workload timed in the same run
//! (a single-threaded arithmetic loop, `reference()`), together with the machine and its load.
//!
//! `cargo bench --bench user_path` prints one Markdown row per command; the speed figures in
//! README.md and docs/ quote its rows.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fixed amount of single-threaded work whose time tracks how fast this machine is right now:
/// a dependent floating-point recurrence (no memory traffic, no vectorisation across iterations).
fn reference() -> f64 {
    let start = Instant::now();
    let mut x = 0.5_f64;
    for _ in 0..200_000_000u64 {
        x = 3.9 * x * (1.0 - x);
    }
    std::hint::black_box(x);
    start.elapsed().as_secs_f64()
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores")
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|t| t.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// Best wall time of `runs` runs of `twincar ARGS` in the repository root.
fn time_command(args: &[&str], runs: usize) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let start = Instant::now();
        let status = Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(args)
            .current_dir(root())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .expect("the twincar binary runs");
        let t = start.elapsed().as_secs_f64();
        assert!(
            matches!(status.code(), Some(0 | 1)),
            "`twincar {}` failed: {status}",
            args.join(" ")
        );
        best = best.min(t);
    }
    best
}

/// `twincar simulate` of the sedan over the left bump at 36 km/h (5.05 s of road) by `engine`.
fn simulate<'a>(engine: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "simulate",
        "--vehicle",
        "scenarios/vehicles/sedan.toml",
        "--road",
        "scenarios/roads/bump-left.toml",
        "--speed",
        "36 km/h",
        "--engine",
        engine,
        "--out",
        out,
    ]
}

/// The FMU build's cost (docs/fmi.md, "Measured agreement"): `check` of the shipped
/// `sedan-fmu-export` scenario (the analytic build against its own exported FMU, run through the
/// import path and the worker process) against `simulate --engine analytic` of the same samples,
/// at the scenario's 3 s and at 30 s, so that the difference splits into a cost per run (the
/// export, the worker's start, the archive) and a cost per step.
fn fmu_build(unit: f64, dir: &std::path::Path) {
    let scenarios = root().join("scenarios");
    let text = std::fs::read_to_string(scenarios.join("sedan-fmu-export.toml"))
        .expect("the shipped scenario")
        .replace(
            "\"vehicles/",
            &format!("\"{}/vehicles/", scenarios.display()),
        )
        .replace("\"roads/", &format!("\"{}/roads/", scenarios.display()));
    let trace = dir.join("fmu-analytic.csv").to_string_lossy().into_owned();
    let mut rows = Vec::new();
    for duration in [3.0_f64, 30.0] {
        let file = dir.join(format!("sedan-fmu-export-{duration}.toml"));
        std::fs::write(
            &file,
            text.replace("duration = 3.0", &format!("duration = {duration:?}")),
        )
        .expect("a temporary scenario");
        let file = file.to_string_lossy().into_owned();
        let d = duration.to_string();
        // 36 km/h is the scenario's 10 m/s.
        let mut analytic = simulate("analytic", &trace);
        analytic.extend(["--duration", &d, "--dt", "0.001"]);
        let a = time_command(&analytic, 5);
        let f = time_command(&["check", &file, "--no-report"], 5);
        let samples = (duration / 1e-3).round() + 1.0;
        println!(
            "| {duration} s, {samples} samples: `simulate --engine analytic` | {a:.3} | {:.3} | {} |",
            a / unit,
            load()
        );
        println!(
            "| {duration} s, {samples} samples: `check` analytic vs exported FMU | {f:.3} | {:.3} | {} |",
            f / unit,
            load()
        );
        rows.push((samples, a, f));
    }
    let [(n0, a0, f0), (n1, a1, f1)] = rows[..] else {
        unreachable!("two durations")
    };
    let per_step = |t0: f64, t1: f64| (t1 - t0) / (n1 - n0) * 1e6;
    println!(
        "check with the FMU / analytic alone: {:.2} at {n0} samples, {:.2} at {n1}; per step \
         {:.2} µs against {:.2} µs; per run {:.3} s against {:.3} s",
        f0 / a0,
        f1 / a1,
        per_step(f0, f1),
        per_step(a0, a1),
        f0 - per_step(f0, f1) * 1e-6 * n0,
        a0 - per_step(a0, a1) * 1e-6 * n0,
    );
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument selects commands by substring.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let out = tempfile::tempdir().expect("a temporary folder");
    let report = out.path().join("reports");
    let ride_out = out.path().join("ride");
    let report_s = report.to_string_lossy().into_owned();
    let ride_s = ride_out.to_string_lossy().into_owned();
    let sweep_s = out.path().join("sweeps").to_string_lossy().into_owned();
    let trace_s = out.path().join("traces.csv").to_string_lossy().into_owned();
    let commands: Vec<(&str, Vec<&str>, usize)> = vec![
        (
            "check (the main job, report written)",
            vec!["check", "--allow-external", "--out", &report_s],
            3,
        ),
        (
            "check --no-report",
            vec!["check", "--allow-external", "--no-report"],
            3,
        ),
        ("selftest", vec!["selftest"], 1),
        (
            "sweep, 9 points",
            vec![
                "sweep",
                "scenarios/sweeps/sedan-damping.toml",
                "--out",
                &sweep_s,
            ],
            3,
        ),
        (
            "ride, 544 m at 80 km/h",
            vec![
                "ride",
                "scenarios/roads/sorel-544m/profile_1.txt",
                "--vehicle",
                "scenarios/vehicles/sedan.toml",
                "--speed",
                "80 km/h",
                "--interval",
                "100",
                "--out",
                &ride_s,
            ],
            5,
        ),
        ("modes", vec!["modes", "scenarios/vehicles/sedan.toml"], 5),
        (
            "simulate multibody, 5.05 s of road",
            simulate("multibody", &trace_s),
            3,
        ),
        (
            "simulate nonlinear, 5.05 s of road",
            simulate("nonlinear", &trace_s),
            3,
        ),
    ];
    println!("machine: {}; load average before: {}", machine(), load());
    let unit = reference();
    println!("reference workload: {unit:.3} s");
    println!("| command | wall [s] | × reference | load average after |");
    println!("|---|---|---|---|");
    if filter
        .as_ref()
        .is_none_or(|f| "fmu build".contains(f.as_str()))
    {
        fmu_build(unit, out.path());
    }
    for (label, args, runs) in &commands {
        if filter.as_ref().is_some_and(|f| !label.contains(f.as_str())) {
            continue;
        }
        let t = time_command(args, *runs);
        println!(
            "| `twincar {}` ({label}) | {t:.2} | {:.2} | {} |",
            args.join(" ")
                .replace(&report_s, "DIR")
                .replace(&ride_s, "DIR")
                .replace(&sweep_s, "DIR")
                .replace(&trace_s, "FILE"),
            t / unit,
            load()
        );
    }
}
