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

fn load_average() -> String {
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

/// The FMU build's cost against the analytic build's, like for like: `Engine::run` of each build
/// of the shipped scenarios `sedan-fmu-export` (the analytic build against its own exported FMU,
/// through the import path and the worker process) and `sedan-fmu-import` (the independent C FMU
/// car7) on the same wheel inputs, at 3 s, 30 s and 300 s of road, fitted to a cost per run and a
/// cost per step; beside them the FMU's own compute (the time inside `doStep`) and the FMU run in
/// this process (`Fmu::run_in_process`: no worker, no hand-over). The FMU build's worker is this
/// bench's own program re-executed (`main` runs twincar's command line when asked to be the
/// worker), as it is `twincar` itself in a user's run.
fn fmu_build(unit: f64, dir: &std::path::Path) {
    use twincar::engine::fmu::{Fmu, FmuSettings};
    use twincar::fmi::description::{Kind, Unpacked};
    use twincar::{Engine, Overrides, Scenario};
    let scenarios = root().join("scenarios");
    let load = |name: &str, duration: f64| {
        let file = scenarios.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&file)
            .expect("the shipped scenario")
            .replace("duration = 3.0", &format!("duration = {duration:?}"));
        Scenario::from_toml(&text, &file).expect("the shipped scenario reads")
    };
    let durations = [3.0_f64, 30.0, 300.0];
    // Per duration: samples, then each build's best `Engine::run` time.
    let labels = [
        "analytic",
        "exported FMU (worker)",
        "exported FMU in process",
        "car7 FMU (worker)",
        "car7 FMU in process",
    ];
    let mut times: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut inside: Vec<(f64, f64, f64)> = Vec::new();
    for duration in durations {
        let export = load("sedan-fmu-export", duration);
        let import = load("sedan-fmu-import", duration);
        let (vehicle, road) = twincar::harness::load_inputs(&export).expect("its inputs");
        let inputs = twincar::harness::wheel_inputs(&export, &vehicle, road.as_ref())
            .expect("its wheel inputs");
        let overrides = Overrides::default();
        let build = |s: &Scenario, name: &str| s.engine(name, &overrides).expect("the build");
        let in_process = |table: &str, s: &Scenario| {
            let settings: FmuSettings = toml::from_str(table).expect("an FMU table");
            Fmu::new("fmu", settings, s.dir()).expect("the FMU build")
        };
        let exported = in_process("export = 2", &export);
        let car7_table = std::fs::read_to_string(scenarios.join("sedan-fmu-import.toml"))
            .expect("the shipped scenario");
        let car7_table = car7_table
            .split("[fmu.car7]")
            .nth(1)
            .expect("its car7 table")
            .split("\n[tolerance")
            .next()
            .expect("the table before the tolerances")
            .replace("[fmu.car7.", "[");
        let car7 = in_process(&car7_table, &import);
        let runs = if duration > 100.0 { 2 } else { 5 };
        let best = |run: &dyn Fn()| {
            (0..runs)
                .map(|_| {
                    let start = Instant::now();
                    run();
                    start.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let run = |e: &dyn Engine| {
            std::hint::black_box(e.run(&vehicle, &inputs).expect("the build runs"));
        };
        let builds: [&dyn Fn(); 5] = [
            &|| run(build(&export, "analytic").as_ref()),
            &|| run(build(&export, "exported").as_ref()),
            &|| {
                std::hint::black_box(exported.run_in_process(&vehicle, &inputs).expect("runs"));
            },
            &|| run(build(&import, "car7").as_ref()),
            &|| {
                std::hint::black_box(car7.run_in_process(&vehicle, &inputs).expect("runs"));
            },
        ];
        let t: Vec<f64> = builds.iter().map(|b| best(*b)).collect();
        let n = inputs.len() as f64;
        for (label, t) in labels.iter().zip(&t) {
            println!(
                "| Engine::run, {duration} s ({n} samples): {label} | {t:.4} | {:.4} | {} |",
                t / unit,
                load_average()
            );
        }
        // The FMU's own compute: the exported FMU of this car, and car7's file.
        let car = dir.join("exported-car.toml");
        std::fs::write(&car, vehicle.to_toml()).expect("a vehicle file");
        let exe = std::env::current_exe().expect("this bench's program");
        let library = twincar::export::library_for(&exe);
        let fmi = twincar::export::Fmi::Two;
        let deflated = dir.join("deflated.fmu");
        let stored = dir.join("stored.fmu");
        let export_deflated = best(&|| {
            twincar::export::write_fmu(&car, &deflated, fmi, &library).expect("the export")
        });
        let export_stored = best(&|| {
            twincar::export::write_private_fmu(&car, &stored, fmi, &library).expect("the export")
        });
        let unpack = |file: &std::path::Path| {
            best(&|| {
                std::hint::black_box(Unpacked::open(file).expect("unpacks"));
            })
        };
        let (unpack_deflated, unpack_stored) = (unpack(&deflated), unpack(&stored));
        // Best of the runs: the seconds inside doStep and inside every FMI call of the loop
        // (inputs, their derivatives, outputs, doStep), as `fmi::run` makes them.
        let compute = |file: &std::path::Path, prefix: [&str; 2]| -> (f64, f64) {
            let unpacked = Unpacked::open(file).expect("the FMU unpacks");
            let d = &unpacked.description;
            let interface = d.interface(Kind::Cs).expect("Co-Simulation");
            let binary = unpacked.library(interface).expect("its binary");
            let resources = unpacked.dir.path().join("resources");
            let corners = ["fl", "fr", "rl", "rr"];
            let vr = |name: String| d.variable(&name).expect("the input").value_reference;
            let mut vrs: Vec<u32> = corners.map(|c| vr(format!("{}{c}", prefix[0]))).to_vec();
            vrs.extend(corners.map(|c| vr(format!("{}{c}", prefix[1]))));
            let dvrs: Vec<u32> = vrs[..4]
                .iter()
                .map(|v| d.input_derivative(*v).expect("takes derivatives"))
                .collect();
            let outs: Vec<u32> = d
                .variables
                .iter()
                .filter(|v| v.causality == "output" && v.is_real())
                .map(|v| v.value_reference)
                .collect();
            let (mut step_best, mut calls_best) = (f64::INFINITY, f64::INFINITY);
            for _ in 0..runs {
                let mut fmu = twincar::fmi::library::instantiate(d, interface, &binary, &resources)
                    .expect("instantiates");
                fmu.enter_initialisation(0.0).expect("initialises");
                fmu.exit_initialisation().expect("initialises");
                let (mut step, mut calls) = (0.0, 0.0);
                let mut u = [0.0; 8];
                let mut y = vec![0.0; outs.len()];
                for k in 0..inputs.len() - 1 {
                    let (h0, h1) = (inputs.heights_at(k), inputs.heights_at(k + 1));
                    u[..4].copy_from_slice(&h0);
                    let slopes = [0, 1, 2, 3].map(|i| (h1[i] - h0[i]) / inputs.dt);
                    let start = Instant::now();
                    fmu.set(&vrs, &u).expect("sets");
                    fmu.set_input_derivatives(&dvrs, &slopes).expect("sets");
                    fmu.get(&outs, &mut y).expect("gets");
                    let before_step = Instant::now();
                    fmu.do_step(inputs.time(k), inputs.dt).expect("steps");
                    let end = Instant::now();
                    step += (end - before_step).as_secs_f64();
                    calls += (end - start).as_secs_f64();
                }
                step_best = step_best.min(step);
                calls_best = calls_best.min(calls);
            }
            (step_best, calls_best)
        };
        let e = compute(&stored, ["height_", "rate_"]);
        let c = compute(
            &scenarios.join("fmu/car7-fmi2.fmu"),
            ["road_", "road_rate_"],
        );
        println!(
            "| FMU's own compute, {duration} s ({n} samples): inside doStep / inside every FMI \
             call, exported FMU {:.4} / {:.4} s, car7 {:.4} / {:.4} s | | | {} |",
            e.0,
            e.1,
            c.0,
            c.1,
            load_average()
        );
        if duration == durations[0] {
            println!(
                "| the exported FMU's archive: written deflated {:.1} ms, stored {:.1} ms; \
                 unpacked deflated {:.1} ms, stored {:.1} ms | | | {} |",
                export_deflated * 1e3,
                export_stored * 1e3,
                unpack_deflated * 1e3,
                unpack_stored * 1e3,
                load_average()
            );
        }
        times.push((n, t));
        inside.push((n, e.1, c.1));
    }
    // Per step: the slope between the two longest records; per run: the shortest record less
    // its steps (a least-squares intercept swung by tens of ms with the machine's load).
    let [(n0, t0), _, (n1, t1)] = &times[..] else {
        unreachable!("three durations")
    };
    let split = |j: usize| {
        let step = (t1[j] - times[1].1[j]) / (n1 - times[1].0);
        (t0[j] - step * n0, step)
    };
    let [(_, e0, c0), (m, e_mid, c_mid), (_, e1, c1)] = inside[..] else {
        unreachable!("three durations")
    };
    let own_step = [(e1 - e_mid) / (n1 - m), (c1 - c_mid) / (n1 - m)];
    let own_run = [e0, c0];
    let (a_run, a_step) = split(0);
    for (j, label) in labels.iter().enumerate() {
        let (run, step) = split(j);
        println!(
            "{label}: per run {:.1} ms, per step {:.3} µs ({:.2}× analytic's {:.3} µs)",
            run * 1e3,
            step * 1e6,
            step / a_step,
            a_step * 1e6
        );
    }
    println!(
        "FMU's own compute per step (every FMI call): exported FMU {:.3} µs, car7 {:.3} µs; \
         analytic per run {:.1} ms",
        own_step[0] * 1e6,
        own_step[1] * 1e6,
        a_run * 1e3
    );
    for (k, (label, j)) in [("exported FMU", 1), ("car7", 3)].into_iter().enumerate() {
        let (_, step) = split(j);
        let ratios: Vec<String> = times
            .iter()
            .zip(&inside)
            .map(|((n, t), (_, e, c))| {
                let own = if k == 0 { e } else { c };
                format!("{:.2} at {n}", t[j] / (2.0 * t[0] + own))
            })
            .collect();
        println!(
            "{label} (worker): per step {:.3} µs against 2 × {:.3} + {:.3} = {:.3} µs; run / \
             (2 × analytic + FMU compute), the target held where ≤ 1: {}; FMU compute of the \
             3 s run {:.1} ms",
            step * 1e6,
            a_step * 1e6,
            own_step[k] * 1e6,
            (2.0 * a_step + own_step[k]) * 1e6,
            ratios.join(", "),
            own_run[k] * 1e3
        );
    }
}

fn main() -> std::process::ExitCode {
    // The FMU build re-executes its program as its worker (`fmu worker PLAN`): in this bench
    // that program is the bench, which then is twincar.
    if std::env::args().nth(1).as_deref() == Some("fmu") {
        return twincar::cli::main();
    }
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
        (
            "check of the exported sedan FMU, 3 s",
            vec!["check", "scenarios/sedan-fmu-export.toml", "--no-report"],
            5,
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
    println!(
        "machine: {}; load average before: {}",
        machine(),
        load_average()
    );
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
            load_average()
        );
    }
    std::process::ExitCode::SUCCESS
}
