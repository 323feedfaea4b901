//! The analytic build against physics: agreement of the exact recurrence with an independent
//! Runge–Kutta integration, steady-state sine response against the frequency response, energy
//! balance, and the symmetries of a symmetric car.

use nalgebra::Complex;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::f64::consts::PI;
use twincar::channels::{self, Traces};
use twincar::engine::analytic::{Analytic, Fault, Integrator};
use twincar::engine::external::{External, ExternalSettings};
use twincar::engine::{BuildError, Engine};
use twincar::frf::{wheel_response, Frf, INPUTS};
use twincar::linear::{Discretisation, FusedStepper, LinearSystem, OutputMap, Step, Stepper};
use twincar::model::{Model, StaticState, VecQ, NQ, NX};
use twincar::road::WheelInputs;
use twincar::vehicle::{Corner, Vehicle};

use crate::common;
use common::arb_vehicle;

use common::{peak, sedan, sedan_path, sedan_with_bars, vehicle};

/// Inputs whose heights are given per wheel as functions of time; the rates are the chord slopes
/// of the piecewise-linear road the samples define (what a profile sampled at its own spacing gives).
fn inputs_from(dt: f64, n: usize, height: impl Fn(usize, f64) -> f64) -> WheelInputs {
    let height: [Vec<f64>; 4] =
        std::array::from_fn(|i| (0..n).map(|k| height(i, k as f64 * dt)).collect());
    let rate = std::array::from_fn(|i| {
        let h = &height[i];
        (0..n)
            .map(|k| {
                if k + 1 < n {
                    (h[k + 1] - h[k]) / dt
                } else {
                    0.0
                }
            })
            .collect()
    });
    WheelInputs {
        dt,
        speed: 20.0,
        height,
        rate,
    }
}

/// Largest difference over the largest magnitude, per channel.
fn worst_relative_difference(a: &Traces, b: &Traces) -> (String, f64) {
    channels::NAMES
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let scale = a.columns[c].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = a.columns[c]
                .iter()
                .zip(&b.columns[c])
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            (name.to_string(), diff / scale)
        })
        .fold((String::new(), 0.0), |w, c| if c.1 > w.1 { c } else { w })
}

#[test]
fn exact_and_runge_kutta_agree_on_a_rough_road_with_tyre_damping() {
    let car = vehicle("suv");
    assert!(car.corners.iter().all(|c| c.tyre_damping > 0.0));
    let mut rng = Pcg64::seed_from_u64(7);
    let dt = 0.002;
    let n = 1500;
    // Independent random heights at every sample and wheel, on top of an absolute elevation.
    let noise: Vec<[f64; 4]> = (0..n)
        .map(|_| std::array::from_fn(|_| rng.random_range(-0.01..0.01)))
        .collect();
    let inputs = inputs_from(dt, n, |i, t| 250.0 + noise[(t / dt).round() as usize][i]);
    let exact = Analytic::new(Integrator::Exact).run(&car, &inputs).unwrap();
    let rk = Analytic::new(Integrator::RungeKutta)
        .run(&car, &inputs)
        .unwrap();
    let (channel, worst) = worst_relative_difference(&exact, &rk);
    assert!(worst < 1e-8, "{channel}: relative difference {worst:e}");
}

#[test]
fn steady_state_sine_response_is_the_frequency_response() {
    let car = vehicle("suv");
    let model = Model::new(&car);
    let (f, amplitude) = (3.0, 0.01);
    let omega = 2.0 * PI * f;
    let phase = [0.0, 1.1, 2.3, -0.7];
    let (dt, n) = (1e-4, 120_001);
    let mut inputs = inputs_from(dt, n, |i, t| amplitude * (omega * t + phase[i]).sin());
    // The exact road rate at each instant, which the outputs use.
    for (rate, psi) in inputs.rate.iter_mut().zip(phase) {
        *rate = (0..n)
            .map(|k| amplitude * omega * (omega * k as f64 * dt + psi).cos())
            .collect();
    }
    let traces = Analytic::default().run(&car, &inputs).unwrap();
    let h = wheel_response(&car, &model, (0.0, 0.0), omega);
    // w = A sin(ωt + ψ) = Re(−jA e^{jψ} e^{jωt}).
    let w: [Complex<f64>; 4] =
        std::array::from_fn(|i| Complex::new(0.0, -amplitude) * Complex::from_polar(1.0, phase[i]));
    // The last second holds three whole periods; by then the slowest transient, e^{−ζωt} with
    // ζω ≈ 2 s⁻¹, is below 1e-8 of the response.
    let window = (n - 10_000)..n;
    let fundamental = |y: &[f64]| {
        let (mut re, mut im) = (0.0, 0.0);
        for k in window.clone() {
            let t = k as f64 * dt;
            re += y[k] * (omega * t).cos();
            im -= y[k] * (omega * t).sin();
        }
        Complex::new(re, im) * (2.0 / window.len() as f64)
    };
    let statics = StaticState::solve(&car, &model, inputs.heights_at(0)).tyre_loads();
    let pairs = [
        ("heave_acc", 0, None),
        ("roll_acc", 1, None),
        ("pitch_acc", 2, None),
        ("susp_fl", 4, None),
        ("susp_rr", 7, None),
        ("tyre_fr", 9, Some(statics[1])),
        ("tyre_rl", 10, Some(statics[2])),
    ];
    for (channel, output, offset) in pairs {
        let y: Vec<f64> = traces
            .channel(channel)
            .unwrap()
            .iter()
            .map(|v| v - offset.unwrap_or(0.0))
            .collect();
        let simulated = fundamental(&y);
        let expected: Complex<f64> = (0..4).map(|i| h[(output, i)] * w[i]).sum();
        // Linear interpolation of a sine between samples loses (ωΔt)²/12 ≈ 3e-7 of its amplitude.
        let error = (simulated - expected).norm() / expected.norm();
        assert!(
            error < 1e-5,
            "{channel}: {simulated} vs {expected} ({error:e})"
        );
    }
}

/// Road heights that differ at every sample, the same for a wheel pair with `sign`.
fn paired_road(sign: f64) -> WheelInputs {
    let mut rng = Pcg64::seed_from_u64(11);
    let n = 3000;
    let path: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.random_range(-0.02..0.02), rng.random_range(-0.02..0.02)])
        .collect();
    inputs_from(1e-3, n, |i, t| {
        let k = (t / 1e-3).round() as usize;
        let axle = if i < 2 { path[k][0] } else { path[k][1] };
        if i % 2 == 0 {
            axle
        } else {
            sign * axle
        }
    })
}

#[test]
fn symmetric_car_separates_in_phase_and_anti_phase_motion() {
    let car = sedan();
    let build = Analytic::default();
    let in_phase = build.run(&car, &paired_road(1.0)).unwrap();
    let anti_phase = build.run(&car, &paired_road(-1.0)).unwrap();
    // Scale: the same motions when only the left wheels are driven.
    let mut one_side = paired_road(1.0);
    for i in [1, 3] {
        one_side.height[i].iter_mut().for_each(|h| *h = 0.0);
        one_side.rate[i].iter_mut().for_each(|r| *r = 0.0);
    }
    let one_side = build.run(&car, &one_side).unwrap();
    for (traces, zero) in [
        (&in_phase, ["roll", "roll_acc"].as_slice()),
        (
            &anti_phase,
            ["heave", "pitch", "heave_acc", "pitch_acc"].as_slice(),
        ),
    ] {
        for channel in zero {
            let ratio = peak(traces, channel) / peak(&one_side, channel);
            assert!(ratio < 1e-11, "{channel}: {ratio:e}");
        }
    }
    let model = Model::new(&car);
    for f in [0.5, 1.3, 5.0, 12.0, 25.0] {
        let frf = Frf::compute(&car, (0.0, 0.0), &[f]);
        let at = |input: &str, output: usize| {
            let i = INPUTS.iter().position(|p| p.name == input).unwrap();
            frf.values[0][i][output].norm()
        };
        let scale = wheel_response(&car, &model, (0.0, 0.0), 2.0 * PI * f);
        for (input, output) in [
            ("front_in_phase", 1),
            ("rear_in_phase", 1),
            ("front_anti_phase", 0),
            ("front_anti_phase", 2),
            ("rear_anti_phase", 0),
            ("rear_anti_phase", 2),
        ] {
            assert!(
                at(input, output) < 1e-12 * scale[(output, 0)].norm(),
                "{input} {output} at {f} Hz"
            );
        }
    }
}

fn energy(model: &Model, x: &[f64; NX]) -> f64 {
    let q = VecQ::from_column_slice(&x[..NQ]);
    let v = VecQ::from_column_slice(&x[NQ..]);
    0.5 * (v.transpose() * model.mass * v)[0] + 0.5 * (q.transpose() * model.stiffness * q)[0]
}

/// Free vibration from a displaced state on a flat road: with no damping T + V stays constant; with
/// damping the energy lost equals ∫ q̇ᵀ C q̇ dt.
#[test]
fn energy_is_conserved_without_damping_and_dissipated_by_c_with_it() {
    let start = [0.03, 0.02, -0.015, 0.004, -0.006, 0.002, 0.005];
    let mut x0 = [0.0; NX];
    x0[..NQ].copy_from_slice(&start);
    for damped in [false, true] {
        let mut car = vehicle("suv");
        if !damped {
            for c in &mut car.corners {
                c.damping = 0.0;
                c.tyre_damping = 0.0;
            }
        }
        let system = LinearSystem::new(&car);
        let dt = 1e-4;
        let disc = Discretisation::exact(&system.state_space, dt);
        let mut stepper = Stepper::from_state(&disc, x0, [0.0; 4]);
        let e0 = energy(&system.model, &x0);
        let power = |x: &[f64; NX]| {
            let v = VecQ::from_column_slice(&x[NQ..]);
            (v.transpose() * system.model.damping * v)[0]
        };
        // 3 s in an even number of steps for composite Simpson: its error, about
        // T·Δt⁴·max|P''''|/180 with P oscillating up to ~2·13 Hz, is below 1e-9·E₀.
        let n = 30_000;
        let mut integral = power(&x0);
        let mut max_drift: f64 = 0.0;
        for k in 1..=n {
            let x = *stepper.step([0.0; 4]);
            let weight = if k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            integral += weight * power(&x);
            if !damped {
                max_drift = max_drift.max((energy(&system.model, &x) - e0).abs());
            }
        }
        integral *= dt / 3.0;
        let e_end = energy(&system.model, stepper.state());
        if damped {
            assert!(e_end < 0.01 * e0, "free vibration should have decayed");
            let imbalance = (e0 - e_end - integral).abs() / e0;
            assert!(
                imbalance < 1e-8,
                "energy balance off by {imbalance:e} of E0"
            );
        } else {
            assert!(
                max_drift < 1e-10 * e0,
                "energy drifted by {:e} of E0",
                max_drift / e0
            );
        }
    }
}

/// A half-cosine bump 0.05 m high and 0.5 m long under the left wheels at 10 m/s, the front wheel
/// reaching it at 0.2 s and the rear one a wheelbase later.
fn left_bump(car: &Vehicle, base: f64) -> WheelInputs {
    let (v, dt, n) = (10.0, 1e-3, 2500);
    let bump = |x: f64| {
        if (2.0..2.5).contains(&x) {
            0.025 * (1.0 - (2.0 * PI * (x - 2.0) / 0.5).cos())
        } else {
            0.0
        }
    };
    let wheelbase = car.wheelbase();
    inputs_from(dt, n, |i, t| {
        let x = v * t - if i < 2 { 0.0 } else { wheelbase };
        base + if i % 2 == 0 { bump(x) } else { 0.0 }
    })
}

#[test]
fn a_car_parked_on_a_warped_road_stays_in_its_static_equilibrium() {
    let car = vehicle("suv");
    let warp = [412.03, 411.98, 411.995, 412.02];
    let inputs = inputs_from(1e-3, 500, |i, _| warp[i]);
    let traces = Analytic::default().run(&car, &inputs).unwrap();
    let mean = warp.iter().sum::<f64>() / 4.0;
    let statics = StaticState::solve(&car, &Model::new(&car), warp.map(|w| w - mean));
    for (c, name) in channels::NAMES.iter().enumerate() {
        let first_tyre = channels::tyre(Corner::FrontLeft);
        let expected = if c >= first_tyre {
            statics.tyre_loads()[c - first_tyre]
        } else {
            0.0
        };
        for v in &traces.columns[c] {
            assert!(
                (v - expected).abs() <= 1e-9 * expected.abs().max(1.0),
                "{name}: {v}"
            );
        }
    }
    // The warp is carried diagonally: FL and RR, lifted relative to the other two, take more.
    let loads = statics.tyre_loads();
    assert!(loads[0] + loads[3] > loads[1] + loads[2]);
    assert!(traces.warnings.is_empty());
}

#[test]
fn every_injected_fault_changes_the_body_response() {
    let car = sedan();
    let inputs = left_bump(&car, 180.0);
    let truth = Analytic::default().run(&car, &inputs).unwrap();
    for fault in [
        Fault::FlippedDamper(Corner::RearRight),
        Fault::SwappedAxleDistances,
        Fault::RollInertiaOff,
        Fault::RearDelayOmitted,
        Fault::SpringOnRoadHeight,
    ] {
        let faulty = Analytic::default()
            .with_fault(fault)
            .run(&car, &inputs)
            .unwrap();
        let worst = ["heave_acc", "roll_acc", "pitch_acc"]
            .iter()
            .map(|name| {
                let (a, b) = (truth.channel(name).unwrap(), faulty.channel(name).unwrap());
                let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                a.iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
                    / scale
            })
            .fold(0.0, f64::max);
        assert!(
            worst > 0.02,
            "{fault:?}: body accelerations within {worst:e}"
        );
    }
}

// The commands that expose the analytic model.

fn twincar(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .output()
        .unwrap()
}

/// A 100 m flat profile at 5 m spacing, with a 0.04 m step-ramp between 40 and 45 m on the left.
fn write_profile(dir: &std::path::Path) -> String {
    let path = dir.join("road.csv");
    let mut text = String::from("distance,left,right\n");
    for k in 0..=20 {
        let x = 5.0 * k as f64;
        let left = if x >= 45.0 { 120.04 } else { 120.0 };
        text.push_str(&format!("{x},{left},120.0\n"));
    }
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn simulate_writes_every_channel_on_the_profile_grid() {
    let dir = tempfile::tempdir().unwrap();
    let profile = write_profile(dir.path());
    let out = dir.path().join("traces.csv");
    let run = twincar(&[
        "simulate",
        "--vehicle",
        &sedan_path(),
        "--profile",
        &profile,
        "--speed",
        "18 km/h",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    // Every channel in order, each header with its SI unit.
    let columns: Vec<&str> = header.split(',').collect();
    assert_eq!(columns.len(), 1 + channels::N_CHANNELS);
    assert_eq!(
        columns[..5],
        [
            "time [s]",
            "heave [m]",
            "roll [rad]",
            "pitch [rad]",
            "heave_acc [m/s^2]"
        ]
    );
    assert_eq!(columns[6], "pitch_acc [rad/s^2]");
    assert_eq!(columns[18], "tyre_rr [N]");
    // 5 m spacing at 5 m/s: dt = 1 s; the front axle reaches 100 m at 20 s: 21 samples.
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 21);
    assert_eq!(rows[20][0], 20.0);
    let car = sedan();
    let statics = StaticState::solve(&car, &Model::new(&car), [0.0; 4]).tyre_loads();
    for (i, load) in statics.iter().enumerate() {
        assert!((rows[0][15 + i] - load).abs() < 1e-9 * load);
    }
}

#[test]
fn simulate_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let profile = write_profile(dir.path());
    let out = dir.path().join("traces.csv");
    let bare = twincar(&[
        "simulate",
        "--vehicle",
        &sedan_path(),
        "--profile",
        &profile,
        "--speed",
        "18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(bare.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bare.stderr).contains("no unit"));
    let broken = dir.path().join("broken.csv");
    std::fs::write(&broken, "distance,left,right\n0,0,0\n5,0,0\n4,0,0\n").unwrap();
    let run = twincar(&[
        "simulate",
        "--vehicle",
        &sedan_path(),
        "--profile",
        broken.to_str().unwrap(),
        "--speed",
        "18 km/h",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(2));
    let message = String::from_utf8_lossy(&run.stderr);
    assert!(
        message.contains("broken.csv") && message.contains("line 4"),
        "{message}"
    );
    assert!(!out.exists());
}

#[test]
fn modes_json_lists_seven_named_modes() {
    let run = twincar(&["modes", &sedan_path(), "--json"]);
    assert!(run.status.success());
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let modes = json["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 7);
    assert_eq!(modes[0]["name"], "bounce");
    for m in modes {
        assert_eq!(m["shape"].as_array().unwrap().len(), 7);
        for key in ["undamped_hz", "natural_hz", "damped_hz", "damping_ratio"] {
            assert!(m[key].as_f64().unwrap().is_finite());
        }
    }
    let table = twincar(&["modes", &sedan_path()]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("rear wheel hop") && text.contains("front_left"),
        "{text}"
    );
}

#[test]
fn frf_writes_every_pair_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frf");
    let run = twincar(&[
        "frf",
        &sedan_path(),
        "--out",
        out.to_str().unwrap(),
        "--point",
        "1.2,0.75",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(out.join("frf.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 2 * INPUTS.len() * twincar::frf::N_OUTPUTS);
    // Every column names its unit: a magnitude is output per metre of road input.
    assert_eq!(header[0], "frequency [Hz]");
    assert!(header.contains(&"point_acc/front_anti_phase_mag [(m/s^2)/m]"));
    assert!(header.contains(&"tyre_rr/rr_phase [deg]"));
    let first: f64 = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let last: f64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((first - 0.1).abs() < 1e-12 && (last - 30.0).abs() < 1e-9);
    let svg = std::fs::read_to_string(out.join("frf_heave_acc_magnitude.svg")).unwrap();
    assert!(svg.contains("<svg"));
    let bad = twincar(&[
        "frf",
        &sedan_path(),
        "--out",
        out.to_str().unwrap(),
        "--point",
        "1.2",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn an_unstable_model_is_reported_as_diverged() {
    // Dampers that feed energy in (impossible in a validated file, built here directly) make the
    // wheels' motion grow like e^{cs t/m_u}: past f64's range within a few seconds.
    let mut car = sedan();
    for c in &mut car.corners {
        c.damping = -15000.0;
    }
    let inputs = left_bump(&car, 0.0);
    for integrator in [Integrator::Exact, Integrator::RungeKutta] {
        match Analytic::new(integrator).run(&car, &inputs) {
            Err(BuildError::Diverged { build, time, .. }) => {
                assert_eq!(build, "analytic");
                assert!(time > 0.2 && time < 2.5, "{time}");
            }
            other => panic!(
                "{integrator:?}: expected divergence, got {:?}",
                other.map(|t| t.len())
            ),
        }
    }
}

/// The same linear car (the SUV linearised) written independently (scenarios/external/linear7dof.py:
/// corner forces by Newton–Euler, static equilibrium from a numerical Jacobian, RK4 at ≤ 0.1 ms),
/// driven through the external-build contract: an independent check of every sign and of the static offsets.
#[test]
fn analytic_agrees_with_the_independent_python_build() {
    let car = vehicle("suv").linearised();
    let mut inputs = left_bump(&car, 95.0);
    // Warp the start and add roughness on the right so that every coupling is exercised.
    let mut rng = Pcg64::seed_from_u64(3);
    let n = inputs.len();
    let right: Vec<f64> = (0..n).map(|_| rng.random_range(-0.003..0.003)).collect();
    for (i, offset) in [(1, 0.0), (3, 0.004)] {
        for (h, r) in inputs.height[i].iter_mut().zip(&right) {
            *h += r + offset;
        }
        for k in 0..n - 1 {
            inputs.rate[i][k] = (inputs.height[i][k + 1] - inputs.height[i][k]) / inputs.dt;
        }
    }
    let script = format!(
        "{}/scenarios/external/linear7dof.py",
        env!("CARGO_MANIFEST_DIR")
    );
    let settings = ExternalSettings {
        command: vec!["python3".to_string(), script],
        timeout: Some(300.0),
        env: Vec::new(),
        step: None,
        keep_work: None,
    };
    let python = External::new("python", settings, std::path::Path::new("."));
    let reference = Analytic::default().run(&car, &inputs).unwrap();
    let independent = python.run(&car, &inputs).unwrap();
    let (channel, worst) = worst_relative_difference(&reference, &independent);
    // RK4 at 0.1 ms leaves about T·ρ⁵h⁴/120 ≈ 1e-9 of the response.
    assert!(worst < 1e-8, "{channel}: relative difference {worst:e}");
}

/// The fused stepper (modal or dense) against the plain recurrence `Stepper` with the three
/// acceleration rows of `OutputMap` evaluated on its state, over `steps` steps of a random road
/// (a random walk of 1 mm steps per wheel from uneven starting heights). Returns whether the
/// stepper was modal and the largest difference of each state component and each output, relative
/// to that quantity's largest magnitude over the run.
fn fused_against_plain(car: &Vehicle, dt: f64, steps: usize, seed: u64) -> (bool, f64, f64) {
    let system = LinearSystem::new(car);
    let disc = Discretisation::exact(&system.state_space, dt);
    let start = [0.3, -0.2, 0.1, 0.05];
    let rows = OutputMap::new(&system, &system.static_state(start)).rows([
        channels::HEAVE_ACC,
        channels::ROLL_ACC,
        channels::PITCH_ACC,
    ]);
    let mut fused = FusedStepper::new(&system, &disc, &rows, start);
    let mut plain = Stepper::new(&disc, start);
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut heights = start;
    let (mut states, mut outputs) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        let d: [f64; 4] = std::array::from_fn(|i| heights[i] - start[i]);
        for h in &mut heights {
            *h += rng.random_range(-1e-3..1e-3);
        }
        let rate: [f64; 4] = std::array::from_fn(|i| (heights[i] - start[i] - d[i]) / dt);
        let expected = rows.eval(plain.state(), &d, &rate);
        let got = fused.step(heights);
        let x = *plain.step(heights);
        outputs.push((got, expected));
        states.push((fused.state(), x));
    }
    fn worst<const N: usize>(pairs: &[([f64; N], [f64; N])]) -> f64 {
        (0..N)
            .map(|c| {
                let scale = pairs.iter().fold(0.0f64, |m, (_, b)| m.max(b[c].abs()));
                let diff = pairs
                    .iter()
                    .fold(0.0f64, |m, (a, b)| m.max((a[c] - b[c]).abs()));
                diff / scale
            })
            .fold(0.0, f64::max)
    }
    (fused.is_modal(), worst(&states), worst(&outputs))
}

/// The ride pipeline's step at 0.05 m and 80 km/h, and two finer ones.
const FUSED_STEPS: [f64; 3] = [0.05 / (80.0 / 3.6), 1e-3, 1e-4];

#[test]
fn the_modal_stepper_is_the_exact_recurrence_for_the_shipped_vehicles() {
    for name in ["sedan", "suv", "truck"] {
        for (seed, dt) in FUSED_STEPS.into_iter().enumerate() {
            let (modal, state, output) = fused_against_plain(&vehicle(name), dt, 4000, seed as u64);
            assert!(modal, "{name} at dt {dt}: fell back to the dense form");
            assert!(
                state <= 1e-9 && output <= 1e-9,
                "{name} at dt {dt}: state {state:e}, outputs {output:e}"
            );
        }
    }
}

/// Dampers far beyond critical (ζ ≈ 6 for the body on its springs): the body modes become pairs
/// of real eigenvalues, which share the modal blocks.
#[test]
fn the_modal_stepper_handles_real_eigenvalues() {
    let mut car = sedan();
    for c in &mut car.corners {
        c.damping = 30000.0;
    }
    let eigenvalues = LinearSystem::new(&car).state_space.a.complex_eigenvalues();
    assert!(eigenvalues.iter().filter(|l| l.im == 0.0).count() >= 2);
    let (modal, state, output) = fused_against_plain(&car, FUSED_STEPS[0], 4000, 7);
    assert!(modal);
    assert!(
        state <= 1e-9 && output <= 1e-9,
        "state {state:e}, outputs {output:e}"
    );
}

/// Identical corners and tracks decouple the warp mode (front tramp against rear tramp) from the
/// body: m_u ẅ + (cs + ct) ẇ + (ks + kt) w = 0. With (cs + ct)² = 4 m_u (ks + kt) exactly
/// (4000² = 4·25·160 000) it is critically damped and A is defective: it has no eigenbasis, the
/// computed one is ill-conditioned, and the stepper falls back to the dense form.
#[test]
fn a_defective_model_falls_back_to_the_dense_recurrence() {
    let mut car = vehicle("truck");
    car.body.track_rear = car.body.track_front;
    for c in &mut car.corners {
        c.unsprung_mass = 25.0;
        c.spring_stiffness = 20_000.0;
        c.tyre_stiffness = 140_000.0;
        c.damping = 3000.0;
        c.tyre_damping = 1000.0;
    }
    let (modal, state, output) = fused_against_plain(&car, FUSED_STEPS[0], 4000, 11);
    assert!(!modal, "a defective A should not pass the modal check");
    assert!(
        state <= 1e-12 && output <= 1e-12,
        "state {state:e}, outputs {output:e}"
    );
}

/// Regression: a random car (found by the property test below) with an overdamped front-left
/// corner (10 kg, 5676 N·s/m) whose slow real roots sit among the body modes. Its real eigenbasis
/// passes the block check but is conditioned about 5e3, and the modal form drifted 2.9e-9 from
/// the exact recurrence over 3000 steps at 1e-4 s; such a basis is now refused for the dense form.
#[test]
fn an_ill_conditioned_eigenbasis_takes_the_dense_form_and_stays_exact() {
    let mut car = sedan();
    car.body.mass = 2934.2806290870144;
    car.body.roll_inertia = 836.3498998291795;
    car.body.pitch_inertia = 5661.574806023185;
    car.body.yaw_inertia = 6497.924705852365;
    car.body.cg_to_front_axle = 0.4;
    car.body.cg_to_rear_axle = 1.3378587146788214;
    car.body.track_front = 1.4632046147457034;
    car.body.track_rear = 1.8016089435372828;
    let corners = [
        (10.0, 5000.0, 5676.435040219247, 50000.0, 0.0),
        (119.70838800829773, 5000.0, 2347.82369202207, 50000.0, 0.0),
        (
            13.890417440985647,
            83763.84609339095,
            3915.7509439632413,
            214307.51435629078,
            34.32749062748112,
        ),
        (
            43.13808679141575,
            5000.0,
            6255.636202468115,
            302329.6978836925,
            0.0,
        ),
    ];
    for (c, (mu, ks, cs, kt, ct)) in car.corners.iter_mut().zip(corners) {
        c.unsprung_mass = mu;
        c.spring_stiffness = ks;
        c.damping = cs;
        c.tyre_stiffness = kt;
        c.tyre_damping = ct;
    }
    let (modal, state, output) = fused_against_plain(&car, 1e-4, 3000, 3);
    assert!(
        !modal,
        "an eigenbasis conditioned about 5e3 should take the dense form"
    );
    assert!(
        state <= 1e-9 && output <= 1e-9,
        "state {state:e}, outputs {output:e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random cars, including undamped corners and overdamped ones: whichever form the stepper
    /// takes, it is the exact recurrence.
    #[test]
    fn the_fused_stepper_is_the_exact_recurrence_for_random_vehicles(
        car in arb_vehicle(),
        dt in prop::sample::select(FUSED_STEPS.to_vec()),
    ) {
        let (modal, state, output) = fused_against_plain(&car, dt, 3000, 3);
        prop_assert!(state <= 1e-9 && output <= 1e-9, "modal {}: state {:e}, outputs {:e}", modal, state, output);
    }
}

/// The sedan with anti-roll bars of 30 kN·m/rad front and 12 kN·m/rad rear.

/// The worst NRMSE over the channels of the analytic against the nonlinear build on a 1 Hz sine
/// of amplitude `a` in anti-phase left and right (the road rolls, loading the bars), 4 s, over the
/// channels that move to first order.
fn anti_phase_nrmse(car: &Vehicle, a: f64) -> (f64, &'static str) {
    let inputs = common::inputs(1e-3, 4001, |c, t| {
        let side = if c.is_left() { 1.0 } else { -1.0 };
        side * a * (2.0 * PI * t).sin()
    });
    let analytic = Analytic::default().run(car, &inputs).unwrap();
    let exact = twincar::engine::nonlinear::Nonlinear::default()
        .run(car, &inputs)
        .unwrap();
    // Heave and pitch are zero to first order on a symmetric car rolled by the road: only the
    // finite rotation's second-order motion is left in them, with no first-order range to scale by.
    let first_order = |name: &&str| !["heave", "pitch"].iter().any(|p| name.starts_with(p));
    channels::NAMES
        .iter()
        .enumerate()
        .filter(|(_, name)| first_order(name))
        .map(|(c, name)| {
            (
                common::nrmse(&analytic.columns[c], &exact.columns[c]),
                *name,
            )
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

#[test]
fn with_bars_the_analytic_build_agrees_with_the_exact_one_to_the_finite_rotation_floor() {
    // The nonlinear build carries the bar exactly (its own force law) and rotates the body
    // finitely; the analytic one has the bar in K. What differs is the finite rotation, whose
    // error grows with the amplitude: halving the sine halves the relative error, where a wrong
    // bar rate or sign would leave an error that does not shrink.
    // Measured, worst channel: 1.43e-3 (susp_fl) without bars, 1.83e-3 (susp_fr) with them, each
    // halving with the amplitude to within 0.3 %.
    for (car, floor) in [(sedan(), 1.5e-3), (sedan_with_bars(), 2e-3)] {
        let (full, name) = anti_phase_nrmse(&car, 0.01);
        let (half, _) = anti_phase_nrmse(&car, 0.005);
        assert!(full < floor, "{:?}: {full} on {name}", car.anti_roll());
        assert!(
            (full / half - 2.0).abs() < 0.02,
            "{full} vs {half} at half amplitude"
        );
    }
}
