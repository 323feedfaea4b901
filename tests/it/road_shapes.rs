//! Analytic shapes are exact where the builds sample them, and the per-wheel inputs put the rear
//! wheels on the front wheels' paths exactly (a+b)/v later.

use std::f64::consts::PI;
use twincar::road::shapes::{Bump, BumpShape, Sine, Sweep, WheelPaths};
use twincar::road::{Road, Side, WheelInputs};
use twincar::vehicle::Corner;

use crate::common::sedan;

fn bump(shape: BumpShape, paths: WheelPaths) -> Bump {
    Bump {
        shape,
        height: 0.05,
        length: 0.5,
        start: 2.0,
        paths,
    }
}

#[test]
fn half_cosine_bump_is_exact_at_every_sample() {
    let b = bump(BumpShape::HalfCosine, WheelPaths::Left);
    for k in 0..=1000 {
        let x = 1.9 + k as f64 * 0.0007;
        let u = x - 2.0;
        let (h, s) = if (0.0..0.5).contains(&u) {
            (
                0.025 * (1.0 - (2.0 * PI * u / 0.5).cos()),
                0.025 * (2.0 * PI / 0.5) * (2.0 * PI * u / 0.5).sin(),
            )
        } else {
            (0.0, 0.0)
        };
        assert!((b.height(Side::Left, x) - h).abs() < 1e-17, "x = {x}");
        assert!((b.slope(Side::Left, x) - s).abs() < 1e-15, "x = {x}");
        assert_eq!(b.height(Side::Right, x), 0.0);
    }
    // Peak at mid-length, exactly the stated height.
    assert_eq!(b.height(Side::Left, 2.25), 0.05);
}

#[test]
fn triangular_and_rectangular_bumps() {
    let t = bump(BumpShape::Triangular, WheelPaths::Both);
    assert_eq!(t.height(Side::Right, 2.25), 0.05);
    assert!((t.height(Side::Left, 2.125) - 0.025).abs() < 1e-17);
    assert!((t.height(Side::Left, 2.375) - 0.025).abs() < 1e-17);
    assert!((t.slope(Side::Left, 2.1) - 0.2).abs() < 1e-15);
    assert!((t.slope(Side::Left, 2.4) + 0.2).abs() < 1e-15);
    assert_eq!(t.height(Side::Left, 2.5), 0.0);
    let r = bump(BumpShape::Rectangular, WheelPaths::Right);
    assert_eq!(r.height(Side::Right, 2.0), 0.05);
    assert_eq!(r.height(Side::Right, 2.4999), 0.05);
    assert_eq!(r.height(Side::Right, 2.5), 0.0);
    assert_eq!(r.height(Side::Left, 2.2), 0.0);
}

fn sine(phase_deg: f64) -> Sine {
    Sine {
        amplitude: 0.01,
        sweep: Sweep::Fixed { wavelength: 1.25 },
        phase: phase_deg.to_radians(),
        start: 0.0,
        length: 50.0,
        fade_in: 0.0,
        fade_out: 0.0,
    }
}

#[test]
fn sine_phase_between_paths_is_exact() {
    for phase in [0.0, 90.0, 180.0, 37.5] {
        let s = sine(phase);
        for k in 0..500 {
            let x = k as f64 * 0.0913;
            let th = 2.0 * PI * x / 1.25;
            assert!((s.height(Side::Left, x) - 0.01 * th.sin()).abs() < 1e-15);
            assert!(
                (s.height(Side::Right, x) - 0.01 * (th + phase.to_radians()).sin()).abs() < 1e-15
            );
            assert!(
                (s.slope(Side::Right, x)
                    - 0.01 * 2.0 * PI / 1.25 * (th + phase.to_radians()).cos())
                .abs()
                    < 1e-13
            );
        }
    }
    // Anti-phase: the right path is the left path mirrored.
    let s = sine(180.0);
    for k in 0..100 {
        let x = k as f64 * 0.37;
        assert!((s.height(Side::Left, x) + s.height(Side::Right, x)).abs() < 1e-15);
    }
}

#[test]
fn fade_in_starts_level_and_reaches_full_amplitude() {
    let s = Sine {
        fade_in: 2.5,
        fade_out: 2.5,
        ..sine(90.0)
    };
    assert_eq!(s.height(Side::Right, 0.0), 0.0);
    assert_eq!(s.slope(Side::Right, 0.0), 0.0);
    // Past the fade the shape is the plain sine.
    let x = 10.3;
    assert!((s.height(Side::Right, x) - sine(90.0).height(Side::Right, x)).abs() < 1e-16);
    // Slope is the derivative of height (central difference).
    for x in [0.3, 1.1, 2.2, 48.0, 49.7] {
        let h = 1e-6;
        let d = (s.height(Side::Left, x + h) - s.height(Side::Left, x - h)) / (2.0 * h);
        assert!((d - s.slope(Side::Left, x)).abs() < 1e-8, "x = {x}");
    }
}

#[test]
fn log_sweep_frequency_and_phase() {
    // 10 m to 1.25 m over 300 m: three octaves, one per 100 m.
    let s = Sine {
        sweep: Sweep::Log { n1: 0.1, n2: 0.8 },
        length: 300.0,
        ..sine(0.0)
    };
    assert!((s.frequency_at(0.0) - 0.1).abs() < 1e-15);
    assert!((s.frequency_at(100.0) - 0.2).abs() < 1e-14);
    assert!((s.frequency_at(300.0) - 0.8).abs() < 1e-14);
    // θ(u) = 2π·n1·L/ln8·(8^(u/L) − 1): at u = 100 m that is 2π·0.1·300/ln 8 cycles.
    let theta = 2.0 * PI * 0.1 * 300.0 / 8f64.ln() * (2.0 - 1.0);
    assert!((s.height(Side::Left, 100.0) - 0.01 * theta.sin()).abs() < 1e-14);
    for x in [5.0, 150.0, 290.0] {
        let h = 1e-6;
        let d = (s.height(Side::Left, x + h) - s.height(Side::Left, x - h)) / (2.0 * h);
        assert!((d - s.slope(Side::Left, x)).abs() < 1e-7);
    }
}

#[test]
fn rear_wheels_follow_the_front_path_a_wheelbase_later() {
    let car = sedan();
    let road = Bump {
        start: 5.0,
        ..bump(BumpShape::HalfCosine, WheelPaths::Left)
    };
    let (v, dt, n) = (10.0, 1e-3, 2000);
    let inputs = WheelInputs::sample(&road, &car, v, dt, n);
    let x0 = road.extent().0;
    let wb = car.wheelbase();
    let exact = |x: f64| {
        let u = x - 5.0;
        if (0.0..0.5).contains(&u) {
            0.025 * (1.0 - (2.0 * PI * u / 0.5).cos())
        } else {
            0.0
        }
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let fl = inputs.height[Corner::FrontLeft.index()][k];
        let rl = inputs.height[Corner::RearLeft.index()][k];
        assert!((fl - exact(x0 + v * t)).abs() < 1e-15);
        assert!((rl - exact(x0 + v * t - wb)).abs() < 1e-15, "t = {t}");
        assert_eq!(inputs.height[Corner::FrontRight.index()][k], 0.0);
        assert_eq!(inputs.height[Corner::RearRight.index()][k], 0.0);
    }
    // The rate is speed times slope.
    let k = 30;
    let x = x0 + v * k as f64 * dt;
    assert!((inputs.rate[0][k] - v * road.slope(Side::Left, x)).abs() < 1e-15);
    // The rear peak comes (a+b)/v after the front peak.
    let argmax = |c: Corner| {
        let h = &inputs.height[c.index()];
        (0..n)
            .max_by(|&i, &j| h[i].partial_cmp(&h[j]).unwrap())
            .unwrap()
    };
    let delay = (argmax(Corner::RearLeft) - argmax(Corner::FrontLeft)) as f64 * dt;
    assert!((delay - wb / v).abs() <= dt);
}
