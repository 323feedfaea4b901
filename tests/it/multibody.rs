//! The multibody build against the linear model: closed-form natural frequencies and static
//! offsets, and time histories against the analytic build on the same inputs.

use std::f64::consts::PI;
use twincar::channels::{self, Traces, NAMES};
use twincar::compare::Tolerances;
use twincar::engine::analytic::Analytic;
use twincar::engine::multibody::{Assembly, JointFlavour, MultibodyEngine, MultibodySettings};
use twincar::engine::nonlinear::Nonlinear;
use twincar::engine::{BuildError, Engine};
use twincar::linear::LinearSystem;
use twincar::model::{MatQ, Model, VecQ, NQ};
use twincar::road::{Road, Side, WheelInputs};
use twincar::vehicle::{Corner, Vehicle};

use crate::common::{nrmse, sedan};

/// The raw build (no extrapolation): these tests measure rapier's own first-order behaviour.
fn engine(dt: f64, substeps: usize) -> MultibodyEngine {
    MultibodyEngine::new(MultibodySettings {
        dt,
        substeps,
        joints: JointFlavour::Impulse,
        extrapolate: false,
    })
    .expect("valid settings")
}

const SPEED: f64 = 10.0;
const DT: f64 = 1e-3;

/// A half-cosine bump of `height` over `length` starting at `start`, on the chosen sides.
struct Bump {
    height: f64,
    length: f64,
    start: f64,
    left: bool,
    right: bool,
}

impl Bump {
    fn left_wheels() -> Bump {
        Bump {
            height: 0.05,
            length: 0.5,
            start: 1.0,
            left: true,
            right: false,
        }
    }

    fn phase(&self, side: Side, x: f64) -> Option<f64> {
        let on = match side {
            Side::Left => self.left,
            Side::Right => self.right,
        };
        let u = (x - self.start) / self.length;
        (on && (0.0..1.0).contains(&u)).then_some(2.0 * PI * u)
    }
}

impl Road for Bump {
    fn height(&self, side: Side, x: f64) -> f64 {
        self.phase(side, x)
            .map_or(0.0, |p| 0.5 * self.height * (1.0 - p.cos()))
    }
    fn slope(&self, side: Side, x: f64) -> f64 {
        self.phase(side, x).map_or(0.0, |p| {
            0.5 * self.height * 2.0 * PI / self.length * p.sin()
        })
    }
    fn extent(&self) -> (f64, f64) {
        (0.0, 100.0)
    }
}

/// A sine of `amplitude` and `wavelength` from x = 0 (flat before), the right path in phase with
/// the left or opposite.
struct Sine {
    amplitude: f64,
    wavelength: f64,
    anti_phase: bool,
}

impl Sine {
    fn sign(&self, side: Side) -> f64 {
        if self.anti_phase && side == Side::Right {
            -1.0
        } else {
            1.0
        }
    }
}

impl Road for Sine {
    fn height(&self, side: Side, x: f64) -> f64 {
        if x < 0.0 {
            return 0.0;
        }
        self.sign(side) * self.amplitude * (2.0 * PI * x / self.wavelength).sin()
    }
    fn slope(&self, side: Side, x: f64) -> f64 {
        if x < 0.0 {
            return 0.0;
        }
        let k = 2.0 * PI / self.wavelength;
        self.sign(side) * self.amplitude * k * (k * x).cos()
    }
    fn extent(&self) -> (f64, f64) {
        (0.0, 1000.0)
    }
}

/// The analytic build: the linear model stepped exactly with the road linear between samples,
/// as the multibody build's kinematic road moves.
fn reference(vehicle: &Vehicle, inputs: &WheelInputs) -> Traces {
    Analytic::default()
        .run(vehicle, inputs)
        .expect("the analytic build runs")
}

fn peak_index(x: &[f64]) -> usize {
    (0..x.len())
        .max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs()))
        .unwrap()
}

/// Every channel: the body, its accelerations, and all four wheels, suspensions and tyres.
const COMPARED: [&str; 18] = NAMES;

fn worst(got: &Traces, want: &Traces, names: &[&str]) -> (f64, String) {
    names
        .iter()
        .map(|name| {
            let e = nrmse(got.channel(name).unwrap(), want.channel(name).unwrap());
            (e, name.to_string())
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

fn bump_inputs(vehicle: &Vehicle, duration: f64) -> WheelInputs {
    let n = (duration / DT).round() as usize;
    WheelInputs::sample(&Bump::left_wheels(), vehicle, SPEED, DT, n)
}

#[test]
fn natural_frequencies_and_numerical_damping_at_the_default_substep() {
    free_vibration(MultibodySettings::default());
}

#[test]
fn natural_frequencies_and_numerical_damping_at_a_quarter_millisecond_substep() {
    free_vibration(MultibodySettings {
        dt: 1e-3,
        substeps: 4,
        joints: JointFlavour::Impulse,
        extrapolate: false,
    });
}

/// All seven modes, each excited alone by its mode shape with all damping removed: the frequency
/// within 0.5 % of the linear model's and a numerical damping ratio below 0.01.
fn free_vibration(settings: MultibodySettings) {
    let mut car = sedan();
    for c in car.corners.iter_mut() {
        c.damping = 0.0;
        c.tyre_damping = 0.0;
    }
    let model = Model::new(&car);
    // Generalised eigenproblem K φ = ω² M φ with diagonal M: symmetric form M^-½ K M^-½.
    let m_half_inv = MatQ::from_diagonal(&model.mass.diagonal().map(|m| 1.0 / m.sqrt()));
    let eig = (m_half_inv * model.stiffness * m_half_inv).symmetric_eigen();
    let h = settings.dt;
    for j in 0..NQ {
        let omega = eig.eigenvalues[j].sqrt();
        let f_exact = omega / (2.0 * PI);
        let shape: VecQ = m_half_inv * eig.eigenvectors.column(j);
        // 1 mm at the largest wheel or body-corner excursion keeps finite rotations negligible.
        let scale = 1e-3 / shape.amax();
        let mut assembly = Assembly::new(&car, &settings, [0.0; 4]);
        assembly.displace(&(shape * scale)).expect("impulse joints");
        let periods = 8.0;
        let steps = (periods / f_exact / h).ceil() as usize;
        // Modal coordinate η = φᵀ M q isolates the mode even where two are nearly degenerate.
        let project = |q: &VecQ| (shape.transpose() * model.mass * q)[0];
        let mut eta = vec![project(&assembly.configuration().q)];
        for _ in 0..steps {
            assembly.step();
            eta.push(project(&assembly.configuration().q));
        }
        let crossings: Vec<f64> = (1..eta.len())
            .filter(|&k| eta[k - 1] > 0.0 && eta[k] <= 0.0 || eta[k - 1] < 0.0 && eta[k] >= 0.0)
            .map(|k| (k as f64 - 1.0 + eta[k - 1] / (eta[k - 1] - eta[k])) * h)
            .collect();
        let half_periods = (crossings.len() - 1) as f64;
        let f = half_periods / (2.0 * (crossings[crossings.len() - 1] - crossings[0]));
        // Log decrement over the positive peaks, each refined by a parabola through 3 samples.
        let peaks: Vec<f64> = (1..eta.len() - 1)
            .filter(|&k| eta[k] > eta[k - 1] && eta[k] >= eta[k + 1] && eta[k] > 0.0)
            .map(|k| {
                let (a, b, c) = (eta[k - 1], eta[k], eta[k + 1]);
                b - (a - c).powi(2) / (8.0 * (a - 2.0 * b + c))
            })
            .collect();
        let cycles = (peaks.len() - 1) as f64;
        let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / cycles;
        let zeta = delta / (4.0 * PI * PI + delta * delta).sqrt();
        let err = (f - f_exact) / f_exact;
        // An implicit spring integrated at h_sub damps at ζ ≈ ω·h_sub/2.
        let predicted = omega * settings.substep() / 2.0;
        println!(
            "mode {j}: exact {f_exact:.4} Hz, multibody {f:.4} Hz ({:+.3} %), zeta {zeta:.5} \
             (ω·h_sub/2 = {predicted:.5})",
            100.0 * err
        );
        assert!(err.abs() < 0.005, "mode {j}: frequency error {err}");
        assert!(zeta < 0.01, "mode {j}: numerical damping ratio {zeta}");
        assert!(
            (zeta - predicted).abs() < 0.05 * predicted,
            "mode {j}: numerical damping {zeta}, ω·h_sub/2 = {predicted}"
        );
    }
}

#[test]
fn static_offsets_on_a_warped_road_match_the_static_state_with_iso_signs() {
    let car = sedan();
    let model = Model::new(&car);
    // Left front up 20 mm, right rear up 10 mm, ramped over 0.5 s and held for 7.5 s.
    let target = [0.02, 0.0, 0.0, 0.01];
    let n = 8000;
    let ramp = |k: usize| (k as f64 * DT / 0.5).min(1.0);
    let inputs = WheelInputs {
        dt: DT,
        speed: SPEED,
        height: [0, 1, 2, 3].map(|i| (0..n).map(|k| target[i] * ramp(k)).collect()),
        rate: [0, 1, 2, 3].map(|i| {
            (0..n)
                .map(|k| if ramp(k) < 1.0 { target[i] / 0.5 } else { 0.0 })
                .collect()
        }),
    };
    let traces = engine(DT, 10).run(&car, &inputs).expect("runs");
    let q0 = model.static_solution([0.0; 4], true);
    let q1 = model.static_solution(target, true);
    let last = n - 1;
    let want = [q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]];
    // Left front raised: positive roll (left side up) and positive pitch would lower the nose, so
    // the raised front must read negative pitch; the model says the same with its own signs.
    assert!(want[1] > 0.0 && want[2] < 0.0);
    for (ch, w) in [channels::HEAVE, channels::ROLL, channels::PITCH]
        .into_iter()
        .zip(want)
    {
        let got = traces.columns[ch][last];
        assert!(
            (got - w).abs() < 1e-3 * w.abs() + 1e-7,
            "{}: {got} vs static {w}",
            NAMES[ch]
        );
    }
    let statics = twincar::model::StaticState::solve(&car, &model, target);
    for corner in Corner::ALL {
        let got = traces.columns[channels::tyre(corner)][last];
        let w = statics.corners[corner.index()].tyre_load;
        assert!(
            (got - w).abs() < 0.05,
            "tyre {}: {got} vs {w}",
            corner.suffix()
        );
    }
}

#[test]
fn the_multibody_preloads_are_the_linear_static_state_on_a_road_hundreds_of_metres_up() {
    // One rule, in StaticState::solve: the static state is solved from the heights' mean, so the
    // multibody build carries the linear kernel's preloads to the bit on any road (it used to
    // solve on the absolute heights), and a road 350 m up loads the car as the same road at sea
    // level, its heave raised by the 350 m.
    let car = sedan();
    let warped = [0.012, -0.004, 0.003, 0.020];
    let raised = warped.map(|h| h + 350.0);
    let linear = LinearSystem::new(&car).static_state(raised);
    let assembly = Assembly::new(&car, &MultibodySettings::default(), raised);
    assert_eq!(assembly.statics(), &linear);
    let level = twincar::model::StaticState::solve(&car, &Model::new(&car), warped);
    for (got, want) in linear.corners.iter().zip(&level.corners) {
        for (g, w) in [
            (got.tyre_load, want.tyre_load),
            (got.spring_load, want.spring_load),
        ] {
            assert!((g - w).abs() < 1e-9 * w.abs(), "{g} vs {w}");
        }
        assert!((got.wheel - (want.wheel + 350.0)).abs() < 1e-9);
    }
    assert!((linear.heave - (level.heave + 350.0)).abs() < 1e-9);
    assert!((linear.roll - level.roll).abs() < 1e-12 && (linear.pitch - level.pitch).abs() < 1e-12);
}

#[test]
fn bump_under_the_left_wheels_agrees_at_the_default_step() {
    let car = sedan();
    let inputs = bump_inputs(&car, 2.0);
    let got = engine(DT, 10).run(&car, &inputs).expect("runs");
    let want = reference(&car, &inputs);
    for name in COMPARED {
        let g = got.channel(name).unwrap();
        let w = want.channel(name).unwrap();
        let e = nrmse(g, w);
        println!(
            "bump {name}: NRMSE {e:.5}, peak at {} vs {} samples",
            peak_index(g),
            peak_index(w)
        );
        assert!(e <= 0.02, "{name}: NRMSE {e}");
        assert!(
            peak_index(g).abs_diff(peak_index(w)) <= 1,
            "{name}: peak at sample {} vs {}",
            peak_index(g),
            peak_index(w)
        );
    }
}

#[test]
fn reduced_coordinate_suspension_joints_agree_as_well() {
    let car = sedan();
    let inputs = bump_inputs(&car, 1.0);
    let got = MultibodyEngine::new(MultibodySettings {
        joints: JointFlavour::Multibody,
        ..Default::default()
    })
    .unwrap()
    .run(&car, &inputs)
    .expect("runs");
    let (e, name) = worst(&got, &reference(&car, &inputs), &COMPARED);
    assert!(e <= 0.02, "{name}: NRMSE {e}");
}

fn sine_case(frequency: f64, anti_phase: bool) {
    let car = sedan();
    let road = Sine {
        amplitude: 0.01,
        wavelength: SPEED / frequency,
        anti_phase,
    };
    let n = (4.0 / DT) as usize;
    let inputs = WheelInputs::sample(&road, &car, SPEED, DT, n);
    let got = engine(DT, 10).run(&car, &inputs).expect("runs");
    let want = reference(&car, &inputs);
    let (excited, zero): (Vec<&str>, Vec<&str>) = if anti_phase {
        (
            vec![
                "roll", "roll_acc", "wheel_fl", "wheel_rl", "tyre_fl", "tyre_rl",
            ],
            vec!["heave", "heave_acc", "pitch", "pitch_acc"],
        )
    } else {
        (
            vec![
                "heave",
                "pitch",
                "heave_acc",
                "pitch_acc",
                "wheel_fl",
                "wheel_rl",
                "tyre_fl",
                "tyre_rl",
            ],
            vec!["roll", "roll_acc"],
        )
    };
    for name in &excited {
        let e = nrmse(got.channel(name).unwrap(), want.channel(name).unwrap());
        println!("{frequency} Hz anti {anti_phase} {name}: NRMSE {e:.5}");
        // In the steady state each channel has one maximum per input period: compare where, in
        // the last full period.
        let period = (1.0 / (frequency * DT)).round() as usize;
        let last = |x: &[f64]| {
            (n - period..n)
                .max_by(|&a, &b| x[a].total_cmp(&x[b]))
                .unwrap()
        };
        let (pg, pw) = (
            last(got.channel(name).unwrap()),
            last(want.channel(name).unwrap()),
        );
        assert!(pg.abs_diff(pw) <= 1, "{name}: peak at sample {pg} vs {pw}");
        assert!(
            e <= 0.01,
            "{frequency} Hz, anti-phase {anti_phase}: {name} NRMSE {e}"
        );
    }
    for name in &zero {
        let peak = got
            .channel(name)
            .unwrap()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        println!("{frequency} Hz anti {anti_phase} {name}: |max| {peak:.3e}");
        assert!(
            peak < 1e-3,
            "{name} should be zero by symmetry, peaks at {peak}"
        );
    }
}

#[test]
fn one_hertz_sine_in_phase() {
    sine_case(1.0, false);
}

#[test]
fn one_hertz_sine_anti_phase() {
    sine_case(1.0, true);
}

#[test]
fn eight_hertz_sine_in_phase() {
    sine_case(8.0, false);
}

#[test]
fn eight_hertz_sine_anti_phase() {
    sine_case(8.0, true);
}

#[test]
fn halving_the_substep_halves_the_error() {
    let car = sedan();
    let inputs = bump_inputs(&car, 1.5);
    let want = reference(&car, &inputs);
    let errors: Vec<f64> = [2, 4, 8]
        .iter()
        .map(|&s| {
            let got = engine(DT, s).run(&car, &inputs).expect("runs");
            let (e, name) = worst(&got, &want, &COMPARED);
            println!("h_sub = 1/{} s: worst NRMSE {e:.5} ({name})", 1000 * s);
            e
        })
        .collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (0.9..=1.1).contains(&order),
            "observed order {order} from {pair:?}"
        );
    }
}

/// The multibody mirror of the nonlinear build's test of the same name: the bars carry static
/// load on a warped road (1 cm under FL, bars 30/12 kN·m/rad: 43 N of FL's 75 N), and the
/// build's preloads must include that share, or the car settles away from the static solution
/// (by about 43 N / 20 kN/m ≈ 2 mm of FL travel).
#[test]
fn a_car_with_bars_parked_on_a_warped_road_stays_where_the_static_solution_puts_it() {
    let car = crate::common::sedan_with_bars();
    let heights = [0.01, 0.0, 0.0, 0.0];
    let n = 1001;
    let inputs = WheelInputs {
        dt: DT,
        speed: SPEED,
        height: heights.map(|h| vec![h; n]),
        rate: [0, 1, 2, 3].map(|_| vec![0.0; n]),
    };
    let traces = engine(DT, 10).run(&car, &inputs).expect("runs");
    for name in ["heave", "roll", "pitch", "susp_fl", "susp_rr"] {
        let worst = crate::common::peak(&traces, name);
        // Measured at 10 substeps: roll 9.5e-10 rad, susp_fl 7.0e-10 m, susp_rr 6.5e-10 m,
        // heave 4e-12 m (the solver's residual, as for the car at rest): 1e-8 is an order above
        // and five below a missing bar preload.
        assert!(worst < 1e-8, "{name} moved by {worst}");
    }
}

#[test]
fn car_at_rest_stays_at_rest() {
    let car = sedan();
    let inputs = WheelInputs {
        dt: DT,
        speed: SPEED,
        height: [0, 1, 2, 3].map(|_| vec![0.03; 2000]),
        rate: [0, 1, 2, 3].map(|_| vec![0.0; 2000]),
    };
    let traces = engine(DT, 10).run(&car, &inputs).expect("runs");
    let statics = twincar::model::StaticState::solve(&car, &Model::new(&car), [0.03; 4]);
    for (ch, name) in NAMES.iter().enumerate() {
        let col = &traces.columns[ch];
        let reference = if name.starts_with("tyre") {
            statics.corners[ch - channels::tyre(Corner::FrontLeft)].tyre_load
        } else {
            0.0
        };
        let worst = col.iter().fold(0.0f64, |m, v| m.max((v - reference).abs()));
        // 1e-9 in SI units, of the load for the tyres; accelerations are second differences over
        // Δ² = 1e-6 s², so 1e-15 m of solver residual already reads 1e-9 m/s².
        let bound = if name.ends_with("_acc") {
            1e-6
        } else {
            1e-9 * reference.abs().max(1.0)
        };
        assert!(worst < bound, "{name} moved by {worst} from {reference}");
    }
}

#[test]
fn an_undamped_car_ringing_after_a_bump_raises_no_false_alarm() {
    // Without damping the step-end energy oscillates by ~ω·h_sub about a constant once the road is
    // still; at one substep of 1 ms that is the health check's worst case.
    let mut car = sedan();
    for c in car.corners.iter_mut() {
        c.damping = 0.0;
    }
    let inputs = bump_inputs(&car, 3.0);
    for substeps in [1, 10] {
        engine(DT, substeps)
            .run(&car, &inputs)
            .expect("a ringing undamped car is healthy");
    }
}

#[test]
fn physics_step_finer_than_the_inputs_keeps_the_output_grid() {
    let car = sedan();
    let coarse = WheelInputs::sample(&Bump::left_wheels(), &car, SPEED, 4e-3, 300);
    let traces = engine(1e-3, 10).run(&car, &coarse).expect("runs");
    assert_eq!(traces.len(), 300);
    assert!((traces.time[299] - 299.0 * 4e-3).abs() < 1e-12);
    let want = reference(&car, &coarse);
    let (e, name) = worst(&traces, &want, &["heave", "roll", "wheel_fl"]);
    assert!(e < 0.02, "{name}: NRMSE {e}");
}

#[test]
fn an_inputs_step_that_is_no_multiple_of_the_physics_step_is_refused() {
    let car = sedan();
    let inputs = WheelInputs::sample(&Bump::left_wheels(), &car, SPEED, 1.5e-3, 10);
    match engine(1e-3, 10).run(&car, &inputs) {
        Err(BuildError::Failed { build, message }) => {
            assert_eq!(build, "multibody");
            assert!(message.contains("integer multiple"), "{message}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn a_non_finite_road_is_refused_naming_wheel_and_sample() {
    let car = sedan();
    let mut inputs = bump_inputs(&car, 0.1);
    inputs.height[0][50] = f64::NAN;
    match engine(DT, 10).run(&car, &inputs) {
        Err(BuildError::Failed { build, message }) => {
            assert_eq!(build, "multibody");
            assert!(message.contains("wheel fl at sample 50"), "{message}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn settings_read_from_scenario_toml_and_reject_unknown_keys() {
    let s: MultibodySettings = toml::from_str("dt = 0.0005\njoints = \"multibody\"").unwrap();
    assert_eq!(s.dt, 0.0005);
    assert_eq!(s.substeps, 10);
    assert_eq!(s.joints, JointFlavour::Multibody);
    assert!(toml::from_str::<MultibodySettings>("substep = 4").is_err());
    assert!(MultibodyEngine::new(MultibodySettings {
        substeps: 0,
        ..Default::default()
    })
    .is_err());
}

// ---------------------------------------------------------------------------------------------
// Richardson extrapolation, against the nonlinear build (the same car's equations integrated to
// 1e-10, so what separates the two is the multibody build's numerical error alone)

/// The worst NRMSE over all eighteen channels, each normalised as `twincar check` does (by the
/// reference range or the channel's floor, whichever is larger: a channel zero by symmetry is
/// judged against its floor).
fn worst_against(reference: &Traces, got: &Traces) -> f64 {
    let channels: Vec<String> = NAMES.iter().map(|s| s.to_string()).collect();
    let a = twincar::study::agreement(reference, got, &channels, &Tolerances::default()).unwrap();
    a.channels.iter().fold(0.0, |m, (_, e)| m.max(*e))
}

fn exact(car: &Vehicle, inputs: &WheelInputs) -> Traces {
    Nonlinear::matching_multibody()
        .run(car, inputs)
        .expect("the nonlinear build runs")
}

fn built(substeps: usize, extrapolate: bool) -> MultibodyEngine {
    MultibodyEngine::new(MultibodySettings {
        substeps,
        extrapolate,
        ..MultibodySettings::default()
    })
    .unwrap()
}

fn sine_inputs(car: &Vehicle, anti_phase: bool) -> WheelInputs {
    let road = Sine {
        amplitude: 0.01,
        wavelength: SPEED,
        anti_phase,
    };
    WheelInputs::sample(&road, car, SPEED, DT, (4.0 / DT) as usize)
}

#[test]
fn the_extrapolated_build_converges_at_second_order() {
    // 2·x(h) − x(2h) cancels rapier's first-order error, so what is left is second order:
    // measured on the 1.5 s bump 8.8e-5, 2.26e-5, 5.7e-6 at 10, 20, 40 substeps (orders 1.96,
    // 1.98).
    let car = sedan();
    let inputs = bump_inputs(&car, 1.5);
    let want = exact(&car, &inputs);
    let errors: Vec<f64> = [10, 20, 40]
        .iter()
        .map(|&s| worst_against(&want, &built(s, true).run(&car, &inputs).unwrap()))
        .collect();
    println!("extrapolated worst NRMSE at 10, 20, 40 substeps: {errors:?}");
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (1.8..=2.2).contains(&order),
            "observed order {order} from {pair:?}"
        );
    }
}

#[test]
fn at_the_defaults_the_extrapolated_build_meets_the_exact_car_to_1e_4() {
    // Defaults: dt 1 ms, 10 substeps, extrapolated from 5 and 10. Measured worst NRMSE over all
    // eighteen channels against the nonlinear build: bump (2 s) 7.6e-5, 1 Hz in phase 6.0e-6, anti-phase
    // 1.2e-5 (4 s from rest). The raw run at the same 10 substeps: 1.9e-3, 4.3e-4 and 4.7e-4,
    // first order in h_sub. The raw figures stay available (`extrapolate = false`).
    let car = sedan();
    assert!(MultibodySettings::default().extrapolate);
    for (case, inputs) in [
        ("bump", bump_inputs(&car, 2.0)),
        ("1 Hz in phase", sine_inputs(&car, false)),
        ("1 Hz anti-phase", sine_inputs(&car, true)),
    ] {
        let want = exact(&car, &inputs);
        let default = MultibodyEngine::new(MultibodySettings::default()).unwrap();
        let extrapolated = worst_against(&want, &default.run(&car, &inputs).unwrap());
        let raw = worst_against(&want, &built(10, false).run(&car, &inputs).unwrap());
        println!("{case}: extrapolated {extrapolated:.2e}, raw {raw:.2e}");
        assert!(extrapolated <= 1e-4, "{case}: extrapolated {extrapolated}");
        // The gain is the first-order term cancelled: more than 20 times on each case.
        assert!(raw > 20.0 * extrapolated, "{case}: raw {raw}");
        // The budget the tolerances add covers it (with room for what the peak error and the
        // tube need on a transient and for random cars: `MultibodySettings::numerical_error`).
        let budget = MultibodySettings::default().numerical_error(&car);
        assert!(extrapolated <= budget, "budget {budget}");
    }
}

#[test]
fn extrapolation_needs_two_substeps_to_halve() {
    let err = MultibodyEngine::new(MultibodySettings {
        substeps: 1,
        ..Default::default()
    })
    .unwrap_err();
    assert!(err.to_string().contains("at least 2"), "{err}");
    assert!(built(1, false).settings().substeps == 1);
}

/// The multibody build's trace in the comparison's form.
fn as_trace(t: &Traces) -> twincar::compare::Trace<'_> {
    twincar::compare::Trace {
        time: &t.time,
        channels: NAMES
            .iter()
            .zip(&t.columns)
            .map(|(n, c)| (*n, c.as_slice()))
            .collect(),
    }
}

#[test]
fn a_multibody_damper_one_percent_off_is_caught_at_the_measured_budget() {
    // The shipped left bump, its multibody build given a front-left damper 1 % too stiff: its
    // pair with the nonlinear build (the same car, exact) is judged at the multibody build's
    // measured error (ε 2.1e-3 at the defaults) and fails; at the old budget, that measured
    // error plus the 3 % allowance for an unmeasured one, it passed.
    use twincar::compare::{compare_pair, error_budget, Budget, Build, Status, UNMEASURED_ERROR};
    use twincar::harness::{self, Overrides};
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/sedan-bump-left.toml"
    );
    let scenario = twincar::scenario::Scenario::load(file).unwrap();
    let overrides = Overrides::default();
    let (car, road) = harness::load_inputs(&scenario).unwrap();
    let outcome = harness::run_vehicle(&scenario, &car, road.as_ref(), &overrides).unwrap();
    assert_eq!(outcome.status(), Status::Pass, "the correct builds agree");
    let mut faulty = car.clone();
    faulty.corners[0].damping *= 1.01;
    let multibody = scenario
        .engine("multibody", &overrides)
        .unwrap()
        .run(&faulty, &outcome.inputs)
        .unwrap();
    let at = |name: &str| outcome.runs.iter().position(|(b, _)| b == name).unwrap();
    let (nonlinear, mb) = (
        &outcome.runs[at("nonlinear")],
        &outcome.runs[at("multibody")],
    );
    let faulty_run = (mb.0.clone(), Ok(multibody.clone()));
    let budget = harness::budget(&scenario, &car, &overrides, &faulty_run, nonlinear);
    let channels: Vec<&str> = scenario.channels.iter().map(String::as_str).collect();
    let judged = |budget: &Budget| {
        compare_pair(
            "fault",
            &channels,
            &Build {
                name: "multibody",
                outcome: Ok(as_trace(&multibody)),
            },
            &Build {
                name: "nonlinear",
                outcome: Ok(as_trace(nonlinear.1.as_ref().unwrap())),
            },
            budget,
            &scenario.tolerance,
        )
    };
    let measured = judged(&budget);
    assert_eq!(measured.status, Status::Fail, "{:?}", measured.channels);
    let allowance = Budget {
        numerical: budget.numerical + error_budget(UNMEASURED_ERROR),
        ..budget
    };
    assert_eq!(judged(&allowance).status, Status::Pass);
}
