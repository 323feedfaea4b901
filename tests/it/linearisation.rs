//! The analytic build's linearisation of a car with nonlinear parts, and the warnings it raises
//! when its run leaves the region where that holds: each first instant against a hand
//! calculation on a quasi-static road.

use twincar::channels::Traces;
use twincar::engine::analytic::Analytic;
use twincar::engine::Engine;
use twincar::parts::{Damper, Stop, StopLaw};
use twincar::vehicle::{Corner, Vehicle};
use twincar::warning::{Warning, WarningKind};

use crate::common::{inputs, sedan};

const DT: f64 = 0.01;
const N: usize = 1001;

/// The sedan with four front corners and equal tracks. Lifting the road under FL by δ then
/// compresses FL by G·δ with G = kt/(4(ks + kt)) and extends FR by as much: rigid heave, pitch and
/// roll take three of the four corner patterns, the warp (+,−,−,+)·δ/4 is left on the springs and
/// tyres in series, k = ks·kt/(ks + kt), and FL's suspension carries kδ/4 (docs/model.md).
fn square_car() -> Vehicle {
    let mut car = sedan();
    car.body.track_rear = car.body.track_front;
    car.corners = std::array::from_fn(|_| car.corners[0].clone());
    car
}

/// G of `square_car`: FL's compression per metre of road under FL, statically.
fn gain(car: &Vehicle) -> f64 {
    let p = car.corner(Corner::FrontLeft);
    p.tyre_stiffness / (4.0 * (p.spring_stiffness + p.tyre_stiffness))
}

fn run(car: &Vehicle, road_fl: impl Fn(f64) -> f64) -> Traces {
    let inputs = inputs(DT, N, |c, t| {
        if c == Corner::FrontLeft {
            road_fl(t)
        } else {
            0.0
        }
    });
    Analytic::default().run(car, &inputs).unwrap()
}

fn of_kind(t: &Traces, kind: WarningKind) -> Vec<&Warning> {
    t.warnings.iter().filter(|w| w.kind == kind).collect()
}

/// The warning of `kind` on `channel`, where it is the only one of its kind on `channels`.
fn on(t: &Traces, kind: WarningKind, channel: &str, channels: &[&str]) -> Warning {
    let found = of_kind(t, kind);
    let seen: Vec<&str> = found.iter().map(|w| w.channel.as_str()).collect();
    assert_eq!(seen, channels, "{kind:?}: {:?}", t.warnings);
    let w = found.iter().find(|w| w.channel == channel).unwrap();
    // First time only: the count is of the samples from then on that stay outside.
    assert!(w.samples >= 1);
    (*w).clone()
}

/// The one warning of `kind`, on `channel`.
fn only(t: &Traces, kind: WarningKind, channel: &str) -> Warning {
    on(t, kind, channel, &[channel])
}

/// A quasi-static ramp's response lags the static one by a constant time (the dampers'), the
/// same at every limit: so two limits reached at t₁ and t₂ are apart by exactly their distance
/// over the static rate, to the sample spacing (each first time is the first sample past).
fn apart_by(t1: f64, t2: f64, want: f64) {
    assert!(
        ((t2 - t1) - want).abs() <= DT + 1e-9,
        "{t1} → {t2}: {} vs {want}",
        t2 - t1
    );
}

fn stop(clearance: f64) -> Option<Stop> {
    Some(Stop::new(clearance, &StopLaw::Stiffness(1e5)).unwrap())
}

#[test]
fn the_stops_warn_when_the_travel_passes_their_clearance() {
    // Road under FL rising at 1 cm/s: FL compresses at G·v, FR extends at G·v.
    let v = 0.01;
    let times = [0.008, 0.018].map(|clearance| {
        let mut car = square_car();
        car.corners[0].bump_stop = stop(clearance);
        car.corners[1].rebound_stop = stop(clearance);
        let t = run(&car, |t| v * t);
        let bump = only(&t, WarningKind::BumpStop, "susp_fl");
        let rebound = only(&t, WarningKind::ReboundStop, "susp_fr");
        assert!(bump.extreme > clearance && rebound.extreme < -clearance);
        // The static travel at the first time is the clearance, less the lag's share.
        assert!(
            (bump.time - clearance / (gain(&car) * v)).abs() < 0.2,
            "{bump:?}"
        );
        assert!((bump.time - rebound.time).abs() <= DT + 1e-9);
        bump.time
    });
    apart_by(times[0], times[1], 0.010 / (gain(&square_car()) * v));
}

#[test]
fn a_damper_warns_when_its_velocity_passes_the_first_knee_away_from_rest() {
    // Road under FL accelerating at 1 cm/s²: FL's compression rate grows at G·a, FR's falls.
    let a = 0.01;
    let times = [0.005, 0.015].map(|knee| {
        let mut car = square_car();
        // Knees at rest (a knot the slope at rest averages over: no warning) and at ±knee, past
        // which the slope halves, and a second knee further out that the first one hides.
        let c = car.corners[0].damping;
        let v = [-1.0, -2.0 * knee, -knee, 0.0, knee, 2.0 * knee, 1.0];
        let f = v.map(|x: f64| c * x.signum() * x.abs().min(knee + 0.5 * (x.abs() - knee)));
        let curve = Damper::table(&v, &f).unwrap();
        assert_eq!(curve.slope_at_zero(), c);
        car.corners[0].damper = Some(curve.clone());
        car.corners[1].damper = Some(curve);
        assert!(!car.is_linear());
        let t = run(&car, |t| 0.5 * a * t * t);
        let bump = only(&t, WarningKind::DamperBumpKnee, "susp_fl");
        let rebound = only(&t, WarningKind::DamperReboundKnee, "susp_fr");
        assert!(bump.extreme > knee && rebound.extreme < -knee);
        assert!((bump.time - rebound.time).abs() <= DT + 1e-9);
        // The extreme is a velocity, and says so.
        assert!(bump.to_string().contains("m/s"), "{bump}");
        bump.time
    });
    apart_by(times[0], times[1], 0.010 / (gain(&square_car()) * a));
}

#[test]
fn a_tyre_that_can_lift_warns_when_its_load_reaches_zero() {
    // Road under FL falling at v: the warp unloads FL and RR at kv/4 from their static loads,
    // the lever rule's m·g·b/(2L) + m_u·g at the front and m·g·a/(2L) + m_u·g at the rear; two
    // speeds reach zero at times whose difference the lag drops out of.
    let mut car = square_car();
    car.tyre_lift_off = true;
    let p = car.corner(Corner::FrontLeft).clone();
    let (a, b, l) = (
        car.body.cg_to_front_axle,
        car.body.cg_to_rear_axle,
        car.wheelbase(),
    );
    let static_load = |share: f64| {
        car.body.mass * car.gravity * share / (2.0 * l) + p.unsprung_mass * car.gravity
    };
    let k = p.spring_stiffness * p.tyre_stiffness / (p.spring_stiffness + p.tyre_stiffness);
    let rate = |v: f64| k * v / 4.0;
    let corners = [("tyre_fl", static_load(b)), ("tyre_rr", static_load(a))];
    let times = [0.2, 0.1].map(|v| {
        let t = run(&car, |t| -v * t);
        corners.map(|(channel, _)| {
            let w = on(
                &t,
                WarningKind::TyreUnloaded,
                channel,
                &["tyre_fl", "tyre_rr"],
            );
            assert!(w.extreme <= 0.0);
            w.time
        })
    });
    for (i, (_, load)) in corners.iter().enumerate() {
        apart_by(
            times[0][i],
            times[1][i],
            load / rate(0.1) - load / rate(0.2),
        );
    }
    // The same car with bilateral tyres is its own linearisation there: only the lift-off
    // warning every build raises.
    car.tyre_lift_off = false;
    let t = run(&car, |t| -0.2 * t);
    assert!(of_kind(&t, WarningKind::TyreUnloaded).is_empty());
    assert!(!of_kind(&t, WarningKind::LiftOff).is_empty());
}

/// The analytic build warned a lifting wheel twice, "lift-off" and "tyre unloaded" on the same
/// tyre from the same sample (the SUV over the left bump: both at tyre_fl, tyre_rl from 2.040 s,
/// min -4822 N, 24 samples). One fact is one warning: "tyre unloaded" where the file's tyres can
/// lift, "lift-off" where they cannot.
#[test]
fn a_lifting_wheel_is_one_warning_of_the_analytic_build() {
    let mut car = square_car();
    for lifts in [true, false] {
        car.tyre_lift_off = lifts;
        let t = run(&car, |t| -0.2 * t);
        let on_fl: Vec<WarningKind> = t
            .warnings
            .iter()
            .filter(|w| w.channel == "tyre_fl")
            .map(|w| w.kind)
            .collect();
        let want = if lifts {
            WarningKind::TyreUnloaded
        } else {
            WarningKind::LiftOff
        };
        assert_eq!(on_fl, [want], "{:?}", t.warnings);
    }
}

#[test]
fn a_linear_car_raises_no_linearisation_warning_however_far_it_goes() {
    let t = run(&square_car(), |t| 0.05 * t * t);
    assert!(
        t.warnings.iter().all(|w| w.kind == WarningKind::LiftOff),
        "{:?}",
        t.warnings
    );
}
