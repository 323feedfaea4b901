//! The nonlinear build against physics it must obey: exact static equilibrium, the linear model
//! as the small-amplitude limit with second-order differences, conservation of energy and of the
//! momenta no external force or torque changes, and mirror symmetry.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use twincar::channels::{self, Traces};
use twincar::engine::analytic::Analytic;
use twincar::engine::nonlinear::{wheel_dof, Car, Nonlinear, RoadPoint, State, VecN};
use twincar::engine::nonlinear::{PITCH, ROLL, X, Y, YAW, Z};
use twincar::engine::{BuildError, Engine};
use twincar::model::{Model, StaticState};
use twincar::road::WheelInputs;
use twincar::vehicle::{Corner, Vehicle};

use crate::common::{inputs, sedan};

fn undamped(mut vehicle: Vehicle) -> Vehicle {
    for c in &mut vehicle.corners {
        c.damping = 0.0;
        c.tyre_damping = 0.0;
    }
    vehicle
}

fn car_on(vehicle: &Vehicle, heights: [f64; 4]) -> Car {
    let model = Model::new(vehicle);
    Car::new(vehicle, &StaticState::solve(vehicle, &model, heights), 0.0)
}

fn max_abs(x: impl IntoIterator<Item = f64>) -> f64 {
    x.into_iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Least-squares slope of log y against log x.
fn log_slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn level_static_pose_is_an_exact_equilibrium() {
    let vehicle = sedan();
    // A warped road as well as a flat one: the loads differ per corner, yet level, every force is
    // vertical and every lever arm is the linear model's, so the linear static loads balance.
    for heights in [[0.0; 4], [0.02, -0.01, 0.0, 0.015]] {
        let car = car_on(&vehicle, heights);
        let a = car
            .acceleration(&State::rest(), &RoadPoint::default())
            .unwrap();
        assert!(max_abs(a.iter().copied()) < 1e-10, "{heights:?}: {a}");
    }
    let n = 2001;
    let traces = Nonlinear::default()
        .run(&vehicle, &inputs(1e-3, n, |_, _| 0.0))
        .unwrap();
    let stat = StaticState::solve(&vehicle, &Model::new(&vehicle), [0.0; 4]);
    for (c, name) in channels::NAMES.iter().enumerate() {
        let col = traces.channel(name).unwrap();
        assert_eq!(col.len(), n);
        let expected = match Corner::ALL.iter().find(|&&k| channels::tyre(k) == c) {
            Some(k) => stat.corners[k.index()].tyre_load,
            None => 0.0,
        };
        let worst = max_abs(col.iter().map(|v| v - expected));
        assert!(worst < 1e-10 * expected.abs().max(1.0), "{name}: {worst}");
    }
}

#[test]
fn at_rest_the_response_to_a_road_rate_is_the_linear_one() {
    // At t = 0 the car is at rest in the level pose, where the nonlinear equations are the linear
    // ones exactly; with tyre damping the road rate at the instant loads the tyres at once (the
    // body feels it only through the springs), and both builds take it from the inputs.
    let mut vehicle = sedan();
    for c in &mut vehicle.corners {
        c.tyre_damping = 500.0;
    }
    let inp = inputs(1e-2, 3, |c, t| {
        let phase = c.index() as f64;
        0.01 * (2.0 * PI * 5.0 * t + phase).sin()
    });
    let nl = Nonlinear::default().run(&vehicle, &inp).unwrap();
    let lin = Analytic::default().run(&vehicle, &inp).unwrap();
    for (c, name) in channels::NAMES.iter().enumerate() {
        let (a, b) = (nl.columns[c][0], lin.columns[c][0]);
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{name}: {a} vs {b}"
        );
    }
    // The damper's share is there: ct times the inputs' rate on top of the static load.
    let stat = StaticState::solve(&vehicle, &Model::new(&vehicle), inp.heights_at(0));
    let fl = Corner::FrontLeft.index();
    let expected = stat.corners[fl].tyre_load + 500.0 * inp.rate[fl][0];
    let tyre = nl.channel("tyre_fl").unwrap()[0];
    assert!(
        (tyre - expected).abs() < 1e-9 * expected,
        "{tyre} vs {expected}"
    );
}

#[test]
fn euler_rates_give_the_angular_velocity_and_iso_signs() {
    let mut s = State::rest();
    s.q[ROLL] = 0.3;
    s.q[PITCH] = -0.2;
    s.q[YAW] = 0.5;
    s.v[ROLL] = 0.7;
    s.v[PITCH] = -0.4;
    s.v[YAW] = 0.9;
    // Ṙ·Rᵀ = [ω]× in world axes, by central differences along the motion.
    let h = 1e-6;
    let r = |t: f64| Car::rotation(&(s.q + s.v * t)).into_inner();
    let skew: Matrix3<f64> = (r(h) - r(-h)) / (2.0 * h) * r(0.0).transpose();
    let fd = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
    let omega = Car::angular_velocity(&s);
    assert!((omega - fd).norm() < 1e-8, "{omega} vs {fd}");

    let car = car_on(&sedan(), [0.0; 4]);
    let height = |q: VecN, c: Corner| {
        car.wheel_position(
            &State {
                q,
                v: VecN::zeros(),
            },
            c,
        )[2]
    };
    let mut q = VecN::zeros();
    q[ROLL] = 0.01;
    assert!(height(q, Corner::FrontLeft) > 0.0 && height(q, Corner::FrontRight) < 0.0);
    q[ROLL] = 0.0;
    q[PITCH] = 0.01;
    assert!(height(q, Corner::FrontLeft) < 0.0 && height(q, Corner::RearLeft) > 0.0);
}

/// Differences between the builds on one channel over a run.
fn channel_diff(a: &Traces, b: &Traces, name: &str) -> f64 {
    let (x, y) = (a.channel(name).unwrap(), b.channel(name).unwrap());
    max_abs(x.iter().zip(y).map(|(p, q)| p - q))
}

#[test]
fn reduces_to_the_linear_model_with_second_order_differences() {
    // Anti-phase 1 Hz sine, the same at both axles: mostly roll. The car is symmetric left to
    // right, so mirroring the road (A → −A) mirrors the motion: heave and pitch are even in A
    // (zero in the linear model, O(A²) here), roll is odd (its difference O(A³)), and each corner
    // channel has a linear part O(A) and a second-order part O(A²).
    let vehicle = sedan();
    let amplitudes = [0.001, 0.002, 0.004, 0.008];
    let runs: Vec<(Traces, Traces)> = amplitudes
        .iter()
        .map(|&a| {
            let inp = inputs(1e-3, 3001, |c, t| {
                let side = if c.is_left() { 1.0 } else { -1.0 };
                side * a * (2.0 * PI * t).sin()
            });
            (
                Nonlinear::default().run(&vehicle, &inp).unwrap(),
                Analytic::default().run(&vehicle, &inp).unwrap(),
            )
        })
        .collect();
    let slope = |name: &str, relative: bool| {
        let d: Vec<f64> = runs
            .iter()
            .map(|(nl, lin)| {
                let diff = channel_diff(nl, lin, name);
                if !relative {
                    return diff;
                }
                let col = lin.channel(name).unwrap();
                let start = col[0];
                diff / max_abs(col.iter().map(|v| v - start))
            })
            .collect();
        log_slope(&amplitudes, &d)
    };
    for name in ["heave", "pitch", "heave_acc", "pitch_acc"] {
        let s = slope(name, false);
        assert!((s - 2.0).abs() < 0.05, "{name}: slope {s}");
    }
    for name in ["roll", "roll_acc"] {
        let s = slope(name, false);
        assert!((s - 3.0).abs() < 0.05, "{name}: slope {s}");
    }
    for corner in Corner::ALL {
        for name in [
            channels::NAMES[channels::wheel(corner)],
            channels::NAMES[channels::susp(corner)],
            channels::NAMES[channels::tyre(corner)],
        ] {
            let (abs, rel) = (slope(name, false), slope(name, true));
            assert!((abs - 2.0).abs() < 0.05, "{name}: absolute slope {abs}");
            assert!((rel - 1.0).abs() < 0.05, "{name}: relative slope {rel}");
        }
    }
    // At 1 mm the builds agree to a part in a thousand of the motion.
    let (nl, lin) = &runs[0];
    let roll = lin.channel("roll").unwrap();
    assert!(channel_diff(nl, lin, "roll") < 1e-3 * max_abs(roll.iter().copied()));
}

#[test]
fn energy_is_conserved_without_damping_or_input() {
    let vehicle = undamped(sedan());
    let car = car_on(&vehicle, [0.0; 4]);
    // Large, mixed motion: several degrees of roll and pitch, so every velocity-product term of
    // the equations works.
    let mut start = State::rest();
    start.v[Z] = 0.3;
    start.v[ROLL] = 1.5;
    start.v[PITCH] = 0.8;
    start.v[YAW] = 0.2;
    for (i, c) in Corner::ALL.iter().enumerate() {
        start.v[wheel_dof(*c)] = 0.1 * (i as f64 + 1.0);
    }
    let e0 = car.energy(&start, [0.0; 4]);
    let kinetic = e0 - car.energy(&State::rest(), [0.0; 4]);
    let flat = inputs(1e-3, 5001, |_, _| 0.0);
    // Largest energy error over 5 s, and the largest roll reached.
    let drift = |build: Nonlinear| {
        let (mut worst, mut roll): (f64, f64) = (0.0, 0.0);
        build
            .simulate(&car, &flat, start, |_, s, road| {
                worst = worst.max((car.energy(s, road.height) - e0).abs());
                roll = roll.max(s.q[ROLL].abs());
                Ok(())
            })
            .unwrap();
        (worst, roll)
    };
    let default = Nonlinear::default();
    let (worst, roll) = drift(default.clone());
    assert!(roll > 0.1, "roll reached only {roll} rad");
    // A hundred times the relative tolerance over some five thousand steps.
    assert!(
        worst < 100.0 * default.rtol * kinetic,
        "energy drifted {worst} J of {kinetic} J"
    );
    // What drift there is belongs to the integrator: it shrinks with the tolerance (as about
    // tolerance^(4/5) for a fifth-order pair), where an error in the equations would not.
    let tight = Nonlinear {
        rtol: default.rtol * 1e-2,
        atol: default.atol * 1e-2,
        ..default
    };
    let (tighter, _) = drift(tight);
    assert!(tighter < worst / 30.0, "{tighter} J vs {worst} J");
}

#[test]
fn no_horizontal_force_or_vertical_torque_moves_the_centre_of_mass_or_turns_the_car() {
    // A hard single-wheel bump excites x, y and yaw through the geometry; the tyres carry no
    // horizontal force and vertical forces have no moment about a vertical axis, so the system's
    // centre of mass must stay put horizontally and its angular momentum about the vertical stay
    // zero.
    let vehicle = sedan();
    let car = car_on(&vehicle, [0.0; 4]);
    let bump = |c: Corner, t: f64| {
        if c == Corner::FrontLeft && t < 0.1 {
            0.04 * (1.0 - (2.0 * PI * t / 0.1).cos())
        } else {
            0.0
        }
    };
    let b = &vehicle.body;
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        b.roll_inertia,
        b.pitch_inertia,
        b.yaw_inertia,
    ));
    let total = vehicle.total_mass();
    let mut start_cm = None;
    let (mut cm, mut spin, mut drift, mut yaw): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    Nonlinear::default()
        .simulate(&car, &inputs(1e-3, 2001, bump), State::rest(), |_, s, _| {
            let c = Vector3::new(s.q[X], s.q[Y], s.q[Z]);
            let cdot = Vector3::new(s.v[X], s.v[Y], s.v[Z]);
            let rot = Car::rotation(&s.q);
            let mut first_moment = c * b.mass;
            let mut momentum =
                c.cross(&cdot) * b.mass + rot * inertia * rot.inverse() * Car::angular_velocity(s);
            for corner in Corner::ALL {
                let m = vehicle.corner(corner).unsprung_mass;
                let r = car.wheel_position(s, corner);
                first_moment += r * m;
                momentum += r.cross(&car.wheel_velocity(s, corner)) * m;
            }
            let here = (first_moment / total).xy();
            cm = cm.max((here - *start_cm.get_or_insert(here)).norm());
            spin = spin.max(momentum.z.abs());
            drift = drift.max(c.xy().norm());
            yaw = yaw.max(s.q[YAW].abs());
            Ok(())
        })
        .unwrap();
    assert!(drift > 1e-6 && yaw > 1e-7, "drift {drift} m, yaw {yaw} rad");
    assert!(cm < 1e-12, "centre of mass moved {cm} m");
    assert!(
        spin < 1e-9,
        "angular momentum about the vertical {spin} N m s"
    );
}

#[test]
fn symmetric_car_on_an_in_phase_road_does_not_roll() {
    let vehicle = sedan();
    let wheelbase_delay = 0.27;
    let inp = inputs(1e-3, 3001, |c, t| {
        let t = if c.is_front() { t } else { t - wheelbase_delay };
        if t > 0.0 {
            0.03 * (2.0 * PI * 1.3 * t).sin()
        } else {
            0.0
        }
    });
    let traces = Nonlinear::default().run(&vehicle, &inp).unwrap();
    let pitch = max_abs(traces.channel("pitch").unwrap().iter().copied());
    assert!(pitch > 1e-3);
    for name in ["roll", "roll_acc"] {
        let worst = max_abs(traces.channel(name).unwrap().iter().copied());
        assert!(worst < 1e-12, "{name}: {worst}");
    }
    for (left, right) in [
        (Corner::FrontLeft, Corner::FrontRight),
        (Corner::RearLeft, Corner::RearRight),
    ] {
        for channel in [channels::wheel, channels::susp, channels::tyre] {
            let (l, r) = (
                &traces.columns[channel(left)],
                &traces.columns[channel(right)],
            );
            let worst = max_abs(l.iter().zip(r).map(|(a, b)| a - b));
            let scale = max_abs(l.iter().copied());
            assert!(
                worst < 1e-12 * scale,
                "{}: {worst}",
                channels::NAMES[channel(left)]
            );
        }
    }
}

#[test]
fn bad_inputs_are_refused_with_the_reason() {
    let vehicle = sedan();
    let message = |inp: &WheelInputs| match Nonlinear::default().run(&vehicle, inp) {
        Err(BuildError::Failed { build, message }) => {
            assert_eq!(build, "nonlinear");
            message
        }
        other => panic!("expected a failure, got {other:?}"),
    };
    let mut inp = inputs(1e-3, 10, |_, _| 0.0);
    inp.height[Corner::RearRight.index()][4] = f64::NAN;
    let m = message(&inp);
    assert!(m.contains("rear_right") && m.contains("sample 4"), "{m}");
    assert!(message(&inputs(0.0, 10, |_, _| 0.0)).contains("step"));
    assert!(message(&inputs(1e-3, 0, |_, _| 0.0)).contains("no samples"));
    let tight = Nonlinear {
        rtol: -1.0,
        ..Nonlinear::default()
    };
    assert!(matches!(
        tight.run(&vehicle, &inputs(1e-3, 10, |_, _| 0.0)),
        Err(BuildError::Failed { .. })
    ));
}

#[test]
fn wheel_inertia_turns_with_the_body() {
    // The wheels cannot turn relative to the body, so their inertia is the body's: a car with
    // wheel inertia I_w behaves as one whose body inertias are 4·I_w larger.
    let wheel_inertia = 0.5;
    let plain = sedan();
    let mut lighter = plain.clone();
    for i in [
        &mut lighter.body.roll_inertia,
        &mut lighter.body.pitch_inertia,
        &mut lighter.body.yaw_inertia,
    ] {
        *i -= 4.0 * wheel_inertia;
    }
    let inp = inputs(1e-3, 1501, |c, t| {
        if c == Corner::FrontLeft {
            0.02 * (2.0 * PI * 1.5 * t).sin()
        } else {
            0.0
        }
    });
    let reference = Nonlinear::default().run(&plain, &inp).unwrap();
    let with_wheels = Nonlinear {
        wheel_inertia,
        ..Nonlinear::default()
    }
    .run(&lighter, &inp)
    .unwrap();
    let without = Nonlinear::default().run(&lighter, &inp).unwrap();
    let roll = max_abs(reference.channel("roll").unwrap().iter().copied());
    assert!(channel_diff(&reference, &with_wheels, "roll") < 1e-9 * roll);
    assert!(channel_diff(&reference, &without, "roll") > 1e-4 * roll);
}

#[test]
fn a_vehicle_too_stiff_for_the_explicit_method_is_refused() {
    let mut vehicle = sedan();
    vehicle.corners[Corner::FrontLeft.index()].tyre_stiffness = 1e20;
    let bump = inputs(1e-3, 11, |c, t| {
        if c == Corner::FrontLeft {
            0.01 * t / 1e-2
        } else {
            0.0
        }
    });
    match Nonlinear::default().run(&vehicle, &bump) {
        Err(BuildError::Failed { message, .. }) => assert!(message.contains("stiff"), "{message}"),
        other => panic!("expected a failure, got {other:?}"),
    }
}

#[test]
fn a_car_with_bars_parked_on_a_warped_road_stays_where_the_static_solution_puts_it() {
    // The bar carries static load on a warped road; the exact build starts its bar unloaded in
    // the static pose, so the static spring load it is preloaded with must include the bar's
    // share, or the car would settle away from the static solution. 1 cm under FL, bars
    // 30/12 kN·m/rad: the warp loads FL by 75 N, of which the bar carries 43 N.
    let car = crate::common::sedan_with_bars();
    let heights = [0.01, 0.0, 0.0, 0.0];
    let statics = StaticState::solve(&car, &Model::new(&car), heights);
    assert!(statics.corners[0].bar_load > 40.0, "{statics:?}");
    let traces = Nonlinear::default()
        .run(&car, &inputs(1e-3, 1001, |c, _| heights[c.index()]))
        .unwrap();
    for name in ["heave", "roll", "pitch", "susp_fl", "susp_rr"] {
        let worst = crate::common::peak(&traces, name);
        assert!(worst < 1e-12, "{name} moved by {worst}");
    }
}
