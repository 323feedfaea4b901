//! The linear model against hand calculations: static loads, the decoupled quarter-car limit,
//! the sedan's modes from an independent measurement, and the structure of M, C and K.

use nalgebra::SymmetricEigen;
use proptest::prelude::*;
use twincar::linear::StateSpace;
use twincar::model::{MatQ, Model, StaticState};
use twincar::modes::modes;
use twincar::vehicle::{Body, Corner, CornerParams, Vehicle};

use crate::common;
use common::arb_vehicle;

use common::sedan;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// The undamped frequencies of the textbook sedan (tests/fixtures/textbook-sedan.toml), measured independently (a separate
/// eigen-analysis recorded with the multibody study in /work/shared/notes/rapier.md for the same car:
/// unsprung 40/35 kg, ks 20000/18000 N/m), three decimals.
#[test]
fn sedan_modes_match_the_independent_measurement() {
    let car = sedan();
    let found = modes(&Model::new(&car)).expect("the sedan is analysable");
    let expected = [
        ("bounce", 1.189),
        ("pitch", 1.285),
        ("roll", 1.481),
        ("front wheel tramp", 11.808),
        ("front wheel hop", 11.809),
        ("rear wheel tramp", 12.565),
        ("rear wheel hop", 12.567),
    ];
    for (mode, (name, hz)) in found.iter().zip(expected) {
        assert_eq!(mode.name, name, "{found:#?}");
        assert!(
            (mode.undamped_hz - hz).abs() <= 0.0005 + 1e-12,
            "{name}: {}",
            mode.undamped_hz
        );
        assert!(mode.damping_ratio > 0.0 && mode.damping_ratio < 1.0);
        assert!(mode.natural_hz > 0.0 && mode.damped_hz < mode.natural_hz);
    }
}

fn corner(unsprung_mass: f64, spring_stiffness: f64, tyre_stiffness: f64) -> CornerParams {
    CornerParams::linear(
        unsprung_mass,
        spring_stiffness,
        1400.0,
        tyre_stiffness,
        80.0,
    )
}

fn car(body: Body, corners: [CornerParams; 4]) -> Vehicle {
    Vehicle {
        name: "test".to_string(),
        gravity: 9.81,
        body,
        corners,
        tyre_lift_off: false,
    }
}

fn body(a: f64, b: f64, track_front: f64, track_rear: f64) -> Body {
    Body {
        mass: 1350.0,
        roll_inertia: 520.0,
        pitch_inertia: 2300.0,
        yaw_inertia: 2500.0,
        cg_to_front_axle: a,
        cg_to_rear_axle: b,
        track_front,
        track_rear,
    }
}

#[test]
fn symmetric_car_splits_its_weight_by_the_lever_rule() {
    let car = sedan();
    let s = StaticState::solve(&car, &Model::new(&car), [0.0; 4]);
    let (m, g) = (car.body.mass, car.gravity);
    let (a, b) = (car.body.cg_to_front_axle, car.body.cg_to_rear_axle);
    for c in Corner::ALL {
        let share = if c.is_front() { b } else { a };
        let expected = m * g * share / (2.0 * (a + b)) + car.corner(c).unsprung_mass * g;
        let load = s.corners[c.index()].tyre_load;
        assert!(close(load, expected, 1e-12), "{c:?}: {load} vs {expected}");
        let spring = m * g * share / (2.0 * (a + b));
        assert!(close(s.corners[c.index()].spring_load, spring, 1e-12));
    }
}

/// The static problem solved another way: each corner is a spring and a tyre in series carrying
/// the wheel's weight between them, so the spring load is Fᵢ = kᵢ(wᵢ − hᵢ − m_uᵢg/ktᵢ) with
/// kᵢ = ksᵢktᵢ/(ksᵢ+ktᵢ) and hᵢ = z + yᵢφ − xᵢθ the body's corner height; the body's force and two
/// moment balances are three equations in (z, φ, θ).
fn hand_static(car: &Vehicle, w: [f64; 4]) -> ([f64; 3], [f64; 4]) {
    let g = car.gravity;
    let mut lhs = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for c in Corner::ALL {
        let p = car.corner(c);
        let k = p.spring_stiffness * p.tyre_stiffness / (p.spring_stiffness + p.tyre_stiffness);
        let (x, y) = (car.corner_x(c), car.corner_y(c));
        let free = w[c.index()] - p.unsprung_mass * g / p.tyre_stiffness;
        // Fᵢ = k(free − z − yφ + xθ), weighted by 1, y, x for the three balances.
        for (row, weight) in [1.0, y, x].into_iter().enumerate() {
            lhs[(row, 0)] += weight * k;
            lhs[(row, 1)] += weight * k * y;
            lhs[(row, 2)] -= weight * k * x;
            rhs[row] += weight * k * free;
        }
    }
    rhs[0] -= car.body.mass * g;
    let pose = lhs.lu().solve(&rhs).unwrap();
    let loads = Corner::ALL.map(|c| {
        let p = car.corner(c);
        let k = p.spring_stiffness * p.tyre_stiffness / (p.spring_stiffness + p.tyre_stiffness);
        let h = pose[0] + car.corner_y(c) * pose[1] - car.corner_x(c) * pose[2];
        k * (w[c.index()] - h - p.unsprung_mass * g / p.tyre_stiffness) + p.unsprung_mass * g
    });
    ([pose[0], pose[1], pose[2]], loads)
}

#[test]
fn asymmetric_car_on_a_warped_road_matches_the_hand_calculation() {
    let car = car(
        body(1.15, 1.55, 1.52, 1.47),
        [
            corner(42.0, 21000.0, 210000.0),
            corner(38.0, 23500.0, 195000.0),
            corner(36.0, 17500.0, 205000.0),
            corner(33.0, 19000.0, 190000.0),
        ],
    );
    for w in [[0.0; 4], [0.012, -0.004, 0.003, 0.020]] {
        let s = StaticState::solve(&car, &Model::new(&car), w);
        let (pose, loads) = hand_static(&car, w);
        for (got, want) in [s.heave, s.roll, s.pitch].iter().zip(pose) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        let g = car.gravity;
        let (mut total, mut about_x, mut about_y) = (0.0, 0.0, 0.0);
        for c in Corner::ALL {
            let load = s.corners[c.index()].tyre_load;
            assert!(
                close(load, loads[c.index()], 1e-10),
                "{c:?}: {load} vs {}",
                loads[c.index()]
            );
            total += load;
            // Tyre loads balance the whole car's weight and its moments about the sprung CG: the
            // body's weight acts there, each wheel's at its corner.
            about_x += (load - car.corner(c).unsprung_mass * g) * car.corner_y(c);
            about_y += (load - car.corner(c).unsprung_mass * g) * car.corner_x(c);
        }
        let weight = car.total_mass() * g;
        assert!(close(total, weight, 1e-12), "{total} vs {weight}");
        assert!(about_x.abs() < 1e-9 * weight && about_y.abs() < 1e-9 * weight);
    }
}

#[test]
fn warp_loads_a_car_with_equal_corners_diagonally() {
    // Equal corners and tracks: rigid heave, roll and pitch absorb three of the four corner
    // patterns, so lifting one corner by δ leaves the warp pattern (+,−,−,+)·δ/4 on series
    // springs k = ks·kt/(ks+kt), whatever a and b are.
    let c = corner(40.0, 20000.0, 200000.0);
    let car = car(body(1.1, 1.6, 1.5, 1.5), std::array::from_fn(|_| c.clone()));
    let model = Model::new(&car);
    let delta = 0.01;
    let flat = StaticState::solve(&car, &model, [0.0; 4]).tyre_loads();
    let warped = StaticState::solve(&car, &model, [delta, 0.0, 0.0, 0.0]).tyre_loads();
    let k = c.spring_stiffness * c.tyre_stiffness / (c.spring_stiffness + c.tyre_stiffness);
    for (i, sign) in [1.0, -1.0, -1.0, 1.0].into_iter().enumerate() {
        let expected = sign * k * delta / 4.0;
        assert!(
            close(warped[i] - flat[i], expected, 1e-9),
            "{i}: {}",
            warped[i] - flat[i]
        );
    }
}

/// The two-mass quarter car: m_s m_u ω⁴ − (m_s(ks + kt) + m_u ks) ω² + ks kt = 0.
fn quarter_car_hz(ms: f64, mu: f64, ks: f64, kt: f64) -> (f64, f64) {
    let b = ms * (ks + kt) + mu * ks;
    let disc = (b * b - 4.0 * ms * mu * ks * kt).sqrt();
    let low = ((b - disc) / (2.0 * ms * mu)).sqrt();
    let high = ((b + disc) / (2.0 * ms * mu)).sqrt();
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    (hz(low), hz(high))
}

#[test]
fn decoupled_car_has_the_quarter_car_frequencies() {
    // Iyy = m·a·b makes the sprung mass dynamically two point masses m·b/L and m·a/L on the axles,
    // so the in-phase motions split into a front and a rear quarter car with no coupling.
    let (a, b) = (1.2, 1.5);
    let mut bd = body(a, b, 1.5, 1.5);
    bd.pitch_inertia = bd.mass * a * b;
    let front = corner(40.0, 20000.0, 200000.0);
    let rear = corner(35.0, 18000.0, 220000.0);
    let car = car(bd, [front.clone(), front, rear.clone(), rear]);
    let found = modes(&Model::new(&car)).expect("the sedan is analysable");
    let hz = |name: &str| found.iter().find(|m| m.name == name).unwrap().undamped_hz;
    let m = bd.mass;
    let (f_low, f_high) = quarter_car_hz(m * b / (2.0 * (a + b)), 40.0, 20000.0, 200000.0);
    let (r_low, r_high) = quarter_car_hz(m * a / (2.0 * (a + b)), 35.0, 18000.0, 220000.0);
    let mut body_modes = [hz("bounce"), hz("pitch")];
    body_modes.sort_by(f64::total_cmp);
    let mut quarter = [f_low, r_low];
    quarter.sort_by(f64::total_cmp);
    for (got, want) in body_modes.iter().zip(quarter) {
        assert!(close(*got, want, 1e-10), "{got} vs {want}");
    }
    assert!(
        close(hz("front wheel hop"), f_high, 1e-10),
        "{} vs {f_high}",
        hz("front wheel hop")
    );
    assert!(
        close(hz("rear wheel hop"), r_high, 1e-10),
        "{} vs {r_high}",
        hz("rear wheel hop")
    );
}

fn is_symmetric(m: &MatQ, rel: f64) -> bool {
    let scale = m.abs().max();
    (m - m.transpose()).abs().max() <= rel * scale
}

fn min_eigenvalue_ratio(m: &MatQ) -> f64 {
    let e = SymmetricEigen::new(*m).eigenvalues;
    e.min() / e.abs().max()
}

proptest! {
    #[test]
    fn matrices_are_symmetric_and_definite(car in arb_vehicle()) {
        let model = Model::new(&car);
        for m in [&model.mass, &model.stiffness, &model.damping] {
            prop_assert!(is_symmetric(m, 1e-15));
        }
        prop_assert!(model.mass.cholesky().is_some());
        prop_assert!(model.stiffness.cholesky().is_some());
        prop_assert!(min_eigenvalue_ratio(&model.stiffness) > 0.0);
        // C = Σ cs g gᵀ + ct e eᵀ is a sum of rank-one positive terms: no eigenvalue below rounding.
        prop_assert!(min_eigenvalue_ratio(&model.damping) > -1e-12);
    }

    #[test]
    fn static_loads_carry_the_weight(car in arb_vehicle(), w in prop::array::uniform4(-0.05..0.05f64)) {
        let s = StaticState::solve(&car, &Model::new(&car), w);
        let total: f64 = s.tyre_loads().iter().sum();
        let weight = car.total_mass() * car.gravity;
        prop_assert!(close(total, weight, 1e-10), "{} vs {}", total, weight);
    }
}

#[test]
fn overdamped_modes_are_pairs_of_real_eigenvalues() {
    // Dampers far beyond critical: ζ ≈ cs/(2√(ks·m_s)) ≈ 6 for the body on its springs.
    let mut car = sedan();
    for c in &mut car.corners {
        c.damping = 30000.0;
    }
    let model = Model::new(&car);
    let found = modes(&model).expect("the model is analysable");
    let overdamped: Vec<_> = found.iter().filter(|m| m.damping_ratio > 1.0).collect();
    assert!(!overdamped.is_empty(), "{found:#?}");
    let mut eigenvalues: Vec<nalgebra::Complex<f64>> = StateSpace::new(&model)
        .a
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    // Each mode's s² + 2ζωs + ω² must have two of A's eigenvalues as roots, all 14 used once.
    for m in &found {
        let w = 2.0 * std::f64::consts::PI * m.natural_hz;
        let z = m.damping_ratio;
        let disc = nalgebra::Complex::new(z * z - 1.0, 0.0).sqrt() * w;
        for root in [-z * w + disc, -z * w - disc] {
            let (i, distance) = eigenvalues
                .iter()
                .map(|l| (l - root).norm())
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(
                distance < 1e-8 * root.norm(),
                "{}: root {root} unmatched",
                m.name
            );
            eigenvalues.swap_remove(i);
        }
        if z > 1.0 {
            assert_eq!(m.damped_hz, 0.0);
        }
    }
    assert!(eigenvalues.is_empty());
}

/// The anti-roll bars of the test car, front and rear, N·m/rad.
const BARS: [f64; 2] = [30000.0, 12000.0];

/// `car` with the bars `BARS` on its axles.
fn with_bars(mut car: Vehicle) -> Vehicle {
    for c in Corner::ALL {
        car.corners[c.index()].anti_roll_stiffness = BARS[usize::from(!c.is_front())];
    }
    car
}

/// Per axle, by hand: the suspension's roll stiffness about the axle, two corner springs at ±t/2
/// (ks·t²/2) plus the bar (K), and the tyres' (kt·t²/2), N·m/rad.
fn axle_roll_stiffness(car: &Vehicle, bar: f64, left: Corner) -> (f64, f64) {
    let (p, t) = (car.corner(left), 2.0 * car.corner_y(left));
    (
        p.spring_stiffness * t * t / 2.0 + bar,
        p.tyre_stiffness * t * t / 2.0,
    )
}

#[test]
fn a_bar_enters_k_on_roll_and_its_wheels_only() {
    let plain = sedan();
    let (k0, k) = (
        Model::new(&plain).stiffness,
        Model::new(&with_bars(plain.clone())).stiffness,
    );
    // In-phase bump and pitch leave the bar unloaded: their rows and columns are the plain car's.
    for dof in [0, 2] {
        assert_eq!(k.column(dof), k0.column(dof));
        assert_eq!(k.row(dof), k0.row(dof));
    }
    // The rest by hand from V = ½(K/t²)(s_l − s_r)², s_l − s_r = z_wl − z_wr − tφ.
    let mut want = k0;
    for (bar, left, right) in [
        (BARS[0], Corner::FrontLeft, Corner::FrontRight),
        (BARS[1], Corner::RearLeft, Corner::RearRight),
    ] {
        let t = plain.corner_y(left) - plain.corner_y(right);
        let (l, r) = (3 + left.index(), 3 + right.index());
        want[(1, 1)] += bar;
        for (w, sign) in [(l, 1.0), (r, -1.0)] {
            want[(1, w)] -= sign * bar / t;
            want[(w, 1)] -= sign * bar / t;
            want[(w, w)] += bar / (t * t);
        }
        want[(l, r)] -= bar / (t * t);
        want[(r, l)] -= bar / (t * t);
    }
    let scale = k.abs().max();
    assert!((k - want).abs().max() <= 1e-15 * scale, "{k} vs {want}");
}

#[test]
fn the_bars_add_their_rates_to_the_static_roll_stiffness() {
    // A pure roll moment on the body of the (left–right symmetric) sedan, heave and pitch free:
    // the roll stiffness is 1/(K⁻¹)φφ over the coordinates that move.
    let car = with_bars(sedan());
    let k = Model::new(&car).stiffness;
    let axles = [
        axle_roll_stiffness(&car, BARS[0], Corner::FrontLeft),
        axle_roll_stiffness(&car, BARS[1], Corner::RearLeft),
    ];
    // Rigid tyres: the wheels held, only the body's block moves.
    let body = k.fixed_view::<3, 3>(0, 0).into_owned();
    let rigid = 1.0 / body.try_inverse().unwrap()[(1, 1)];
    let want: f64 = axles.iter().map(|(s, _)| s).sum();
    assert!(close(rigid, want, 1e-12), "{rigid} vs {want}");
    // Tyres in series with each axle's suspension, the axles in parallel.
    let series = 1.0 / k.try_inverse().unwrap()[(1, 1)];
    let want: f64 = axles.iter().map(|(s, t)| s * t / (s + t)).sum();
    assert!(close(series, want, 1e-12), "{series} vs {want}");
}

#[test]
fn a_car_with_identical_axles_rolls_as_a_two_mass_chain() {
    // Left–right symmetric, so roll leaves heave and pitch alone; identical axles (same track,
    // corners and bar), so the roll mode's two wheel pairs tramp together and the roll motions
    // reduce exactly to a quarter car in roll: the body's Ixx on the suspension's roll stiffness
    // Σ(ks·t²/2 + K), the wheels' roll inertia Σ 2·m_u(t/2)² on the tyres' Σ kt·t²/2.
    let c = corner(40.0, 20000.0, 200000.0);
    let mut car = car(body(1.2, 1.5, 1.5, 1.5), std::array::from_fn(|_| c.clone()));
    for corner in &mut car.corners {
        corner.anti_roll_stiffness = BARS[0];
    }
    let found = modes(&Model::new(&car)).unwrap();
    let roll = found.iter().find(|m| m.name == "roll").unwrap().undamped_hz;
    let (s, t) = axle_roll_stiffness(&car, BARS[0], Corner::FrontLeft);
    let track = car.body.track_front;
    let wheels = 2.0 * 2.0 * 40.0 * (track / 2.0).powi(2);
    let (want, _) = quarter_car_hz(car.body.roll_inertia, wheels, 2.0 * s, 2.0 * t);
    assert!(close(roll, want, 1e-10), "{roll} vs {want}");
    // The body on its suspension alone, sqrt(K_roll/Ixx) = 2.26 Hz: the tyres' compliance and
    // the wheels' inertia lower it (to 2.03 Hz).
    let body_alone = (2.0 * s / car.body.roll_inertia).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(roll < body_alone, "{roll} vs {body_alone}");
}

#[test]
fn warp_loads_a_car_with_bars_through_its_two_axles_in_series() {
    // The car of `warp_loads_a_car_with_equal_corners_diagonally` with bars K_f ≠ K_r. Lifting
    // FL by δ leaves, after rigid heave, pitch and roll, the warp pattern (+,−,−,+)·u, u = δ/4.
    // Warp loads each axle antisymmetrically (no net force, no pitch moment), so each wheel of an
    // axle sees s_l = −s_r and the bar adds (K/t²)·2s to ks·s: a wheel rate k_e = ks + 2K/t², in
    // series with kt, k = k_e·kt/(k_e + kt) per axle. Body roll φ balances the axles' moments,
    // k_f(u − tφ/2) + k_r(−u − tφ/2) = 0, so the FL load is k_f(u − tφ/2) = 2·k_f·k_r/(k_f + k_r)·u.
    let c = corner(40.0, 20000.0, 200000.0);
    let plain = car(body(1.1, 1.6, 1.5, 1.5), std::array::from_fn(|_| c.clone()));
    let car = with_bars(plain);
    let model = Model::new(&car);
    let (delta, t) = (0.01, car.body.track_front);
    let u = delta / 4.0;
    let flat = StaticState::solve(&car, &model, [0.0; 4]);
    let warped = StaticState::solve(&car, &model, [delta, 0.0, 0.0, 0.0]);
    let wheel_rate = |bar: f64| c.spring_stiffness + 2.0 * bar / (t * t);
    let series =
        |bar: f64| wheel_rate(bar) * c.tyre_stiffness / (wheel_rate(bar) + c.tyre_stiffness);
    let (kf, kr) = (series(BARS[0]), series(BARS[1]));
    let load = 2.0 * kf * kr / (kf + kr) * u;
    for (i, sign) in [1.0, -1.0, -1.0, 1.0].into_iter().enumerate() {
        let (f, w) = (&flat.corners[i], &warped.corners[i]);
        let change = w.tyre_load - f.tyre_load;
        assert!(
            close(change, sign * load, 1e-9),
            "{i}: {change} vs {}",
            sign * load
        );
        // The suspension carries the same change; the bar's share of it is (2K/t²)/k_e.
        let bar = BARS[usize::from(i >= 2)];
        assert!(close(w.spring_load - f.spring_load, sign * load, 1e-9));
        let share = 2.0 * bar / (t * t) / wheel_rate(bar);
        assert!(
            close(w.bar_load, sign * load * share, 1e-9),
            "{i}: {}",
            w.bar_load
        );
        assert_eq!(f.bar_load, 0.0);
    }
    // The body rolls rigidly with the roll pattern (+,−,+,−)·u, tφ/2 = u, and by the warp's
    // tφ/2 = u(k_f − k_r)/(k_f + k_r) on top: the stiffer front axle wins.
    let roll = 2.0 * u / t * (1.0 + (kf - kr) / (kf + kr));
    assert!(
        close(warped.roll - flat.roll, roll, 1e-9),
        "{} vs {roll}",
        warped.roll
    );
}
