//! Every metric against cases computed by hand (derivations in the comments), the verdict rules,
//! and invariances that must hold for any input.

use proptest::prelude::*;
use std::f64::consts::PI;
use twincar::compare::{
    compare_channel, compare_scenario, error_budget, first_order_error, format_value, metrics,
    Build, Limits, Signal, Status, Tolerances, Trace,
};
use twincar::engine::BuildError;

/// Limits with every check on and all tube terms zero unless a test sets them.
fn limits() -> Limits {
    Limits {
        floor: 0.0,
        nrmse: Some(0.01),
        max_abs_error: Some(0.01),
        peak_error: Some(0.01),
        peak_time_shift: Some(0.01),
        correlation: Some(0.99),
        correlation_from_nrmse: false,
        lag: Some(0.01),
        lag_window: 0.2,
        tube_rel: 0.0,
        tube_abs: 0.0,
        tube_slack: 0.0,
        tube_max_outside: Some(0.0),
    }
}

fn grid(dt: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

fn sample(t: &[f64], f: impl Fn(f64) -> f64) -> Vec<f64> {
    t.iter().map(|&x| f(x)).collect()
}

fn sig<'a>(time: &'a [f64], values: &'a [f64]) -> Signal<'a> {
    Signal { time, values }
}

const DT: f64 = 0.01;
/// Ten whole periods of a 1 Hz sine at 100 samples per period, end point excluded, so discrete
/// sums of sin², cos² and sin·cos equal their continuous averages exactly.
const N: usize = 1000;
const OMEGA: f64 = 2.0 * PI;

#[test]
fn shifted_sine_correlation_nrmse_and_max_error() {
    let t = grid(DT, N);
    let tau = 0.0237;
    let phi = OMEGA * tau;
    let r = sample(&t, |x| (OMEGA * x).sin());
    let c = sample(&t, |x| (OMEGA * (x - tau)).sin());
    let m = metrics(sig(&t, &r), sig(&t, &c), &limits()).unwrap();
    // Both means are 0 and Σ sin(a)·sin(a − φ) = (N/2)·cos φ over whole periods.
    assert!((m.correlation.unwrap() - phi.cos()).abs() < 1e-12);
    // sin(a) − sin(a − φ) = 2 sin(φ/2) cos(a − φ/2): RMS √2·sin(φ/2); the samples hit ±1 exactly
    // (t = 0.25 and 0.75 are samples), so the range is 2.
    assert!((m.reference_range - 2.0).abs() < 1e-12);
    assert!((m.nrmse - 2f64.sqrt() * (phi / 2.0).sin() / 2.0).abs() < 1e-12);
    // The largest error is 2 sin(φ/2) where cos(a − φ/2) = ±1; the nearest sample is at most half
    // a step away, so at least 2 sin(φ/2)·cos(ω·dt/2).
    let e = 2.0 * (phi / 2.0).sin();
    assert!(m.max_abs_error <= e + 1e-12);
    assert!(m.max_abs_error >= e * (OMEGA * DT / 2.0).cos());
}

#[test]
fn shifted_sine_lag() {
    let t = grid(DT, N);
    let r = sample(&t, |x| (OMEGA * x).sin());
    for tau in [0.0237, -0.0512, 0.03] {
        let c = sample(&t, |x| (OMEGA * (x - tau)).sin());
        let m = metrics(sig(&t, &r), sig(&t, &c), &limits()).unwrap();
        // Near its peak the overlap correlation is cos(θ(k − f)) with θ = ω·dt and f the
        // fractional lag; the parabola through three samples of it has its vertex at
        // tan(θf)/(2 tan(θ/2)), off by f·θ²(f²/3 − 1/12) ≤ 2e-4 samples here. The overlap's
        // partial period tilts the correlation by O(1/N) per sample against a curvature θ²,
        // moving the vertex by O(1/(N·θ)) = 0.016 samples at most.
        assert!(
            (m.lag.unwrap() - tau).abs() < 0.02 * DT,
            "tau {tau}: lag {}",
            m.lag.unwrap()
        );
        assert!(!m.lag_at_window_edge);
    }
}

/// A Gaussian pulse exp(−((t − t0)/w)²) and its copy delayed by τ.
fn pulses(tau: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (t0, w) = (5.0, 0.3);
    let t = grid(DT, N);
    let g = |x: f64| (-((x - t0) / w).powi(2)).exp();
    let r = sample(&t, g);
    let c = sample(&t, |x| g(x - tau));
    (t, r, c)
}

#[test]
fn pulse_peak_shift_lag_and_correlation() {
    let tau = 0.0237;
    let w: f64 = 0.3;
    let (t, r, c) = pulses(tau);
    let m = metrics(sig(&t, &r), sig(&t, &c), &limits()).unwrap();
    // The reference peak is a sample (t = 5), found exactly by symmetry. The parabola through
    // three samples of 1 − u²/w² + u⁴/(2w⁴) misplaces an off-sample vertex by
    // f·(dt²/2w²)(4f² − 1) samples, −9.30e-5 samples = −9.30e-7 s for f = 0.37; the next term is
    // smaller by another dt²/w².
    assert!((m.reference_peak_time - 5.0).abs() < 1e-9);
    let f = tau / DT - 2.0;
    let vertex_error = DT * f * (DT * DT / (2.0 * w * w)) * (4.0 * f * f - 1.0);
    assert!((m.peak_time_shift - tau - vertex_error).abs() < 1e-8);
    // The correlation of two pulses of width w is a pulse of width √2·w, halving that vertex
    // error; the removal of each overlap's mean adds the same order.
    assert!((m.lag.unwrap() - tau).abs() < 2e-6);
    // Sums of the pulse equal its integrals to rounding (it is smooth and ~0 at the ends):
    // ∫g·g(·−τ) = w√(π/2)·exp(−τ²/2w²), ∫g² = w√(π/2), ∫g = w√π. With the mean over L = 10 s
    // removed, ρ = (I(τ) − πw²/L) / (I(0) − πw²/L).
    let l = N as f64 * DT;
    let i = |tau: f64| w * (PI / 2.0).sqrt() * (-tau * tau / (2.0 * w * w)).exp();
    let rho = (i(tau) - PI * w * w / l) / (i(0.0) - PI * w * w / l);
    assert!((m.correlation.unwrap() - rho).abs() < 1e-9);
    // Error at the reference peak: g(5 − τ) − 1.
    let expected = (-(tau / w).powi(2)).exp() - 1.0;
    assert!((m.peak_error - expected).abs() < 1e-12);
    assert!((m.peak_error_rel - expected.abs()).abs() < 1e-12);
}

#[test]
fn constant_offset() {
    let t = grid(DT, N);
    let d = 0.05;
    let r = sample(&t, |x| 3.0 * (OMEGA * x).sin());
    let c: Vec<f64> = r.iter().map(|v| v + d).collect();
    let m = metrics(sig(&t, &r), sig(&t, &c), &limits()).unwrap();
    // RMSE = d, range = 6 (samples at ±3 exactly).
    assert!((m.rmse - d).abs() < 1e-12);
    assert!((m.nrmse - d / 6.0).abs() < 1e-12);
    assert!((m.max_abs_error - d).abs() < 1e-12);
    assert!((m.peak_error - d).abs() < 1e-12);
    assert!((m.peak_error_rel - d / 3.0).abs() < 1e-12);
    assert!((m.correlation.unwrap() - 1.0).abs() < 1e-12);
    assert!(m.lag.unwrap().abs() < 1e-9);
    // Tube without slack: an offset beyond the half-height puts every sample outside.
    assert_eq!(m.tube_outside, m.tube_tested);
    let wide = Limits {
        tube_abs: 0.051,
        ..limits()
    };
    let m = metrics(sig(&t, &r), sig(&t, &c), &wide).unwrap();
    assert_eq!(m.tube_outside, 0);
    // rel·range + abs: 0.0085·6 + 0 = 0.051 as well.
    let rel = Limits {
        tube_rel: 0.0085,
        ..limits()
    };
    let m = metrics(sig(&t, &r), sig(&t, &c), &rel).unwrap();
    assert!((m.tube_half_height - 0.051).abs() < 1e-15);
    assert_eq!(m.tube_outside, 0);
}

#[test]
fn tube_on_a_ramp_counts_exactly() {
    // r = a·t, c = a·(t − τ): with slack s the tube at t spans [a(t − s) − δ, a(t + s) + δ], so a
    // candidate sample is outside exactly when a(τ − s) > δ, and all tested samples are.
    let a = 2.0;
    let t = grid(DT, 1001);
    let r = sample(&t, |x| a * x);
    let s = 0.02;
    let delta = 0.01;
    for (tau, all_out) in [
        (0.015, false),
        (0.0249, false),
        (0.0251, true),
        (0.05, true),
    ] {
        let c = sample(&t, |x| a * (x - tau));
        let lim = Limits {
            tube_abs: delta,
            tube_slack: s,
            ..limits()
        };
        let m = metrics(sig(&t, &r), sig(&t, &c), &lim).unwrap();
        // Samples within s of either end are not tested: t in [0.02, 9.98] leaves 997 of 1001.
        assert_eq!(m.tube_tested, 997);
        assert_eq!(m.tube_outside, if all_out { 997 } else { 0 }, "tau {tau}");
    }
}

#[test]
fn tube_that_tests_nothing_fails() {
    // Five samples span 0.04 s, less than twice a 0.05 s slack: no candidate sample is tested.
    let t = grid(DT, 5);
    let r = sample(&t, |x| x);
    let lim = Limits {
        tube_slack: 0.05,
        ..limits()
    };
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &r), lim);
    assert_eq!(v.metrics.as_ref().unwrap().tube_tested, 0);
    assert_eq!(v.status, Status::Fail);
    assert!(v.failures[0].reason.starts_with("tube tested no sample"));
}

#[test]
fn tube_on_a_sine_with_shift_inside_and_beyond_slack() {
    let t = grid(DT, N);
    let r = sample(&t, |x| (OMEGA * x).sin());
    let lim = Limits {
        // Covers the piecewise-linear reference's sag below the sine at its peaks,
        // (ω·dt)²/8 = 4.9e-4.
        tube_abs: 1e-3,
        tube_slack: 0.02,
        ..limits()
    };
    let inside = sample(&t, |x| (OMEGA * (x - 0.015)).sin());
    let m = metrics(sig(&t, &r), sig(&t, &inside), &lim).unwrap();
    assert_eq!(m.tube_outside, 0);
    // τ = 0.04 > s = 0.02: wherever the sine is monotonic over [t − τ, t + s] the candidate lies
    // beyond the window's end value by 2|cos(ω(t − (τ+s)/2))|·sin(ω(τ − s)/2), which exceeds δ
    // unless |cos| < 0.008. Monotonic fails only within τ + s = 0.06 s of the two extrema per
    // period, so at least 1 − 2·0.06 − 2·(2·0.008/ω) ≈ 0.875 of the samples are outside.
    let beyond = sample(&t, |x| (OMEGA * (x - 0.04)).sin());
    let m = metrics(sig(&t, &r), sig(&t, &beyond), &lim).unwrap();
    assert!(
        m.tube_outside_fraction >= 0.87,
        "{}",
        m.tube_outside_fraction
    );
}

#[test]
fn identical_series_agree_exactly() {
    let (t, r, _) = pulses(0.0);
    let m = metrics(sig(&t, &r), sig(&t, &r), &limits()).unwrap();
    assert_eq!(m.rmse, 0.0);
    assert_eq!(m.nrmse, 0.0);
    assert_eq!(m.max_abs_error, 0.0);
    assert_eq!(m.peak_error, 0.0);
    assert_eq!(m.peak_time_shift, 0.0);
    assert!((m.correlation.unwrap() - 1.0).abs() < 1e-15);
    assert!(m.lag.unwrap().abs() < 1e-9);
    assert_eq!(m.tube_outside, 0);
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &r), limits());
    assert_eq!(v.status, Status::Pass);
    assert!(v.failures.is_empty());
}

#[test]
fn candidate_on_another_grid_and_shorter_span() {
    // Candidate sampled three times as densely, covering only [2, 8] s, with a constant offset:
    // linear interpolation of a sine sampled at dt/3 errs by at most (ω·dt/3)²/8 = 5.5e-5.
    let t = grid(DT, N);
    let r = sample(&t, |x| (OMEGA * x).sin());
    let tc: Vec<f64> = (0..=1800).map(|i| 2.0 + i as f64 * DT / 3.0).collect();
    let c = sample(&tc, |x| (OMEGA * x).sin() + 0.1);
    let m = metrics(sig(&t, &r), sig(&tc, &c), &limits()).unwrap();
    assert!((m.span[0] - 2.0).abs() < 1e-12 && (m.span[1] - 8.0).abs() < 1e-9);
    // Reference samples at 2.00, 2.01, ..., 8.00.
    assert_eq!(m.samples, 601);
    assert!((m.max_abs_error - 0.1).abs() < 6e-5);
    assert!((m.rmse - 0.1).abs() < 6e-5);
}

fn trace_build<'a>(name: &'a str, t: &'a [f64], channels: &[(&'a str, &'a [f64])]) -> Build<'a> {
    Build {
        name,
        outcome: Ok(Trace {
            time: t,
            channels: channels.to_vec(),
        }),
    }
}

#[test]
fn nan_in_candidate_fails_the_channel_and_errs_the_build() {
    let (t, r, _) = pulses(0.0);
    let mut c = r.clone();
    c[400] = f64::NAN;
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &c), limits());
    assert_eq!(v.status, Status::Fail);
    assert_eq!(v.failures[0].metric, "finite");
    assert!(
        v.failures[0].reason.contains("t = 4"),
        "{}",
        v.failures[0].reason
    );

    let reference = trace_build("analytic", &t, &[("heave", &r), ("roll", &r)]);
    let candidate = trace_build("multibody", &t, &[("heave", &c), ("roll", &r)]);
    let s = compare_scenario(
        "bump",
        &["heave", "roll"],
        &reference,
        &candidate,
        1e-3,
        0.0,
        &Tolerances::default(),
    );
    match &s.status {
        Status::Error(message) => assert!(message.contains("multibody"), "{message}"),
        other => panic!("expected an error, got {other:?}"),
    }
    assert_eq!(s.channels[0].status, Status::Fail);
    assert_eq!(s.channels[1].status, Status::Pass);
}

#[test]
fn failed_build_is_an_error_never_agreement() {
    let (t, r, _) = pulses(0.0);
    let reference = trace_build("analytic", &t, &[("heave", &r)]);
    let candidate = Build {
        name: "multibody",
        outcome: Err(BuildError::Failed {
            build: "multibody".into(),
            message: "solver diverged at t = 1.2 s".into(),
        }),
    };
    let s = compare_scenario(
        "bump",
        &["heave"],
        &reference,
        &candidate,
        1e-3,
        0.0,
        &Tolerances::default(),
    );
    assert!(matches!(&s.status, Status::Error(m) if m.contains("diverged")));
    assert!(matches!(s.channels[0].status, Status::Error(_)));
    // A channel missing from one build is an error too.
    let candidate = trace_build("multibody", &t, &[("roll", &r)]);
    let s = compare_scenario(
        "bump",
        &["heave"],
        &reference,
        &candidate,
        1e-3,
        0.0,
        &Tolerances::default(),
    );
    assert!(matches!(&s.status, Status::Error(m) if m.contains("missing from build multibody")));
}

#[test]
fn failure_reasons_are_readable_and_verdict_serialises() {
    let t = grid(DT, N);
    let r = sample(&t, |x| (OMEGA * x).sin());
    let c: Vec<f64> = r.iter().map(|v| v + 0.068).collect();
    // NRMSE = 0.068 / 2 = 0.034.
    let v = compare_channel(
        "heave",
        sig(&t, &r),
        sig(&t, &c),
        Limits {
            nrmse: Some(0.02),
            ..limits()
        },
    );
    assert_eq!(v.status, Status::Fail);
    let reasons: Vec<&str> = v.failures.iter().map(|f| f.reason.as_str()).collect();
    assert!(reasons.contains(&"nrmse 0.034 > 0.02"), "{reasons:?}");
    let json = serde_json::to_value(&v).unwrap();
    assert_eq!(json["status"], "fail");
    assert_eq!(json["channel"], "heave");
    assert!((json["metrics"]["nrmse"].as_f64().unwrap() - 0.034).abs() < 1e-12);
    let back: twincar::compare::ChannelVerdict = serde_json::from_value(json).unwrap();
    assert_eq!(back.status, Status::Fail);
}

#[test]
fn constant_candidate_has_no_correlation_or_lag() {
    // A stuck build: 0.3 everywhere, whose mean subtraction leaves only rounding residue.
    let t = grid(DT, N);
    let r = sample(&t, |x| (OMEGA * x).sin());
    let c = vec![0.3; N];
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &c), limits());
    let m = v.metrics.as_ref().unwrap();
    assert_eq!(m.correlation, None);
    assert_eq!(m.lag, None);
    let reasons: Vec<&str> = v.failures.iter().map(|f| f.reason.as_str()).collect();
    assert!(reasons.contains(&"correlation undefined: the candidate is constant"));
    assert!(reasons.contains(&"lag undefined: the candidate is constant"));
}

#[test]
fn zero_by_symmetry_channel_uses_the_floor() {
    // Analytic roll on a symmetric road is exactly 0; the multibody one is rounding noise.
    let t = grid(DT, N);
    let r = vec![0.0; N];
    let c = sample(&t, |x| 1e-12 * (37.0 * x).sin());
    let tol = Tolerances::default();
    let v = compare_channel(
        "roll",
        sig(&t, &r),
        sig(&t, &c),
        tol.resolve("roll", 1e-3, 0.0, DT),
    );
    assert_eq!(v.status, Status::Pass, "{:?}", v.failures);
    let m = v.metrics.unwrap();
    // Normalised by the 1e-5 rad floor, not by the zero range.
    assert_eq!(m.normaliser, 1e-5);
    assert!(m.nrmse < 1e-6);
    assert!(!v.notes.is_empty());
}

#[test]
fn zero_channel_is_judged_by_staying_within_its_floor() {
    // A second-order effect (a symmetric car rolls, the finite-rotation build heaves by ~φ²) of
    // 0.7 of the floor passes however large it is relative to the zero reference; 1.3 of it fails
    // and the reason names the floor.
    let t = grid(DT, N);
    let r = vec![0.0; N];
    let tol = Tolerances::default();
    let limits = tol.resolve("heave", 1e-4, 0.0, DT);
    let floor = limits.floor;
    for (scale, pass) in [(0.7, true), (1.3, false)] {
        let c = sample(&t, |x| scale * floor * (OMEGA * x).sin());
        let v = compare_channel("heave", sig(&t, &r), sig(&t, &c), limits.clone());
        assert_eq!(v.status == Status::Pass, pass, "{scale}: {:?}", v.failures);
        if !pass {
            assert_eq!(v.failures.len(), 1, "{:?}", v.failures);
            assert_eq!(v.failures[0].metric, "zero_channel");
            assert!(
                v.failures[0].reason.contains("within its floor"),
                "{:?}",
                v.failures
            );
        }
    }
}

#[test]
fn default_limits_follow_the_numerical_error() {
    // ε = 2√2·e for a numerical error e (NRMSE), so the NRMSE limit ε/(2√2) is e itself: a
    // build that solves its equations to rounding adds nothing, a build whose error nobody measured
    // the old 3 % allowance. A first-order implicit integrator's theoretical e at step h is
    // (2π·12 / (2·0.25))·h/(2√2) = 150.80·h/(2√2): ε(1 ms) = 0.150796.
    assert_eq!(error_budget(0.0), 0.0);
    assert!((error_budget(1e-3) - 8f64.sqrt() * 1e-3).abs() < 1e-15);
    assert!((error_budget(twincar::compare::UNMEASURED_ERROR) - 0.03).abs() < 1e-15);
    let e = first_order_error(1e-3);
    let epsilon = 0.150796;
    assert!((error_budget(e) - epsilon).abs() < 1e-6);
    let l = Tolerances::default().resolve("heave", 1e-3, e, 2e-3);
    assert!((l.nrmse.unwrap() - epsilon / 8f64.sqrt()).abs() < 1e-6);
    assert!((l.peak_error.unwrap() - epsilon).abs() < 1e-6);
    assert!((l.tube_rel - epsilon / 2.0).abs() < 1e-6);
    assert_eq!(l.tube_abs, 1e-5);
    assert_eq!(l.tube_slack, 2e-3);
    // Lag: one output step plus h/(2ζ) = 2h.
    assert!((l.lag.unwrap() - 4e-3).abs() < 1e-15);
    // The correlation limit waits for the reference (next test).
    assert_eq!(l.correlation, None);
    assert!(l.correlation_from_nrmse);
    assert_eq!(l.max_abs_error, None);
    assert_eq!(l.peak_time_shift, None);
}

/// `x` minus its mean.
fn centred(x: &[f64]) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - mean).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[test]
fn the_default_correlation_limit_is_the_lowest_an_error_within_the_nrmse_limit_gives() {
    // A 0.2 s pulse in a 10 s record: its standard deviation is far below range/(2√2), the
    // sine's, so a limit sized for a sine, 1 − ε²/2, would fail errors the NRMSE limit allows.
    // The correlation is the cosine of the angle between the centred series; an error of RMS
    // ρσ turns the reference furthest, by arcsin ρ, when it removes ρ² of the reference and adds
    // the rest orthogonally: correlation √(1 − ρ²) exactly, the limit. An orthogonal error of
    // the same RMS gives 1/√(1 + ρ²), above it.
    let t = grid(DT, N);
    let r = sample(&t, |x| (-((x - 3.0) / 0.1).powi(2)).exp());
    let x = centred(&r);
    let sigma = (dot(&x, &x) / N as f64).sqrt();
    assert!(3.0 * sigma < 1.0 / 8f64.sqrt(), "σ {sigma} of a range 1");
    // An orthogonal, zero-mean direction: a sine with the pulse's component removed.
    let v = centred(&sample(&t, |x| (2.0 * PI * 0.37 * x).sin()));
    let k = dot(&v, &x) / dot(&x, &x);
    let v: Vec<f64> = v.iter().zip(&x).map(|(a, b)| a - k * b).collect();
    let unit = (dot(&v, &v) / N as f64).sqrt();
    let rho: f64 = 0.3;
    let rms = rho * sigma;
    let tol = Tolerances::default();
    let mut limits = tol.resolve("heave", 0.0, 0.0, DT);
    limits.nrmse = Some(1.0001 * rms); // the range is 1
    let worst: Vec<f64> = (0..N)
        .map(|i| r[i] - rho * rho * x[i] + rho * (1.0 - rho * rho).sqrt() * sigma * v[i] / unit)
        .collect();
    let orthogonal: Vec<f64> = (0..N).map(|i| r[i] + rms * v[i] / unit).collect();
    let limit = (1.0 - (1.0001 * rho).powi(2)).sqrt();
    for (case, c, correlation) in [
        ("worst", &worst, (1.0 - rho * rho).sqrt()),
        ("orthogonal", &orthogonal, 1.0 / (1.0 + rho * rho).sqrt()),
    ] {
        let v = compare_channel("heave", sig(&t, &r), sig(&t, c), limits.clone());
        let m = v.metrics.as_ref().unwrap();
        assert!(
            (m.rmse - rms).abs() < 1e-12 * rms,
            "{case}: rmse {}",
            m.rmse
        );
        assert!((m.reference_std - sigma).abs() < 1e-15, "{case}");
        assert!(
            (m.correlation.unwrap() - correlation).abs() < 1e-12,
            "{case}"
        );
        assert!(
            (v.limits.correlation.unwrap() - limit).abs() < 1e-12,
            "{case}"
        );
        assert!(
            v.failures.iter().all(|f| f.metric != "correlation"),
            "{case}: {:?}",
            v.failures
        );
        // The sine's rule would have failed both.
        let epsilon = 8f64.sqrt() * limits.nrmse.unwrap();
        assert!(
            m.correlation.unwrap() < 1.0 - epsilon * epsilon / 2.0,
            "{case}"
        );
    }
    // A set correlation is kept as set.
    let set = Limits {
        correlation: Some(0.99),
        correlation_from_nrmse: false,
        ..limits
    };
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &worst), set);
    assert_eq!(v.limits.correlation, Some(0.99));
    assert!(v.failures.iter().any(|f| f.metric == "correlation"));
}

#[test]
fn on_a_sine_the_default_correlation_limit_is_that_of_its_amplitude_error() {
    // σ = A/√2 and range 2A: r/σ = 2√2·NRMSE = ε, the limit √(1 − ε²) ≈ 1 − ε²/2.
    let t = grid(DT, N);
    let r = sample(&t, |x| 3.0 * (OMEGA * x).sin());
    let limits = Tolerances::default().resolve("heave", 0.0, 0.01, DT);
    let v = compare_channel("heave", sig(&t, &r), sig(&t, &r), limits);
    let epsilon = 8f64.sqrt() * 0.01;
    assert!((v.limits.correlation.unwrap() - (1.0 - epsilon * epsilon).sqrt()).abs() < 1e-12);
}

#[test]
fn tolerances_parse_override_and_reject_bad_input() {
    let tol: Tolerances = toml::from_str(
        "[all]\nnrmse = 0.05\ntube_slack = 0.002\n[channels.roll]\nnrmse = 0.1\nfloor = 1e-4\n",
    )
    .unwrap();
    tol.check(&["heave", "roll"]).unwrap();
    let roll = tol.resolve("roll", 0.0, 0.0, 1e-3);
    assert_eq!(roll.nrmse, Some(0.1));
    assert_eq!(roll.floor, 1e-4);
    assert_eq!(roll.tube_slack, 0.002);
    assert_eq!(tol.resolve("heave", 0.0, 0.0, 1e-3).nrmse, Some(0.05));

    let unknown = toml::from_str::<Tolerances>("[all]\nnrsme = 0.05\n").unwrap_err();
    assert!(unknown.to_string().contains("nrsme"), "{unknown}");
    let e = tol.check(&["heave"]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "tolerances.channels.roll: no such channel in this comparison"
    );
    let bad: Tolerances = toml::from_str("[channels.roll]\nnrmse = -1.0\n").unwrap();
    assert_eq!(
        bad.check(&["roll"]).unwrap_err().to_string(),
        "tolerances.channels.roll.nrmse: must be finite and >= 0, got -1"
    );
}

#[test]
fn formats_three_significant_digits() {
    assert_eq!(format_value(0.034), "0.034");
    assert_eq!(format_value(0.02), "0.02");
    assert_eq!(format_value(0.0123456), "0.0123");
    assert_eq!(format_value(1234.5), "1234");
    assert_eq!(format_value(2.5e-6), "2.50e-6");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// NRMSE, max error, correlation, lag and the tube compare differences and shapes, so adding
    /// one constant to both series changes none of them (the peak metrics do change: the
    /// constant moves where |reference| is largest).
    #[test]
    fn offset_invariance(
        amps in prop::collection::vec(-1.0f64..1.0, 4),
        shift in -0.03f64..0.03,
        offset in -50.0f64..50.0,
    ) {
        let t = grid(DT, 400);
        let f = |x: f64| amps[0] * (3.0 * x).sin() + amps[1] * (7.0 * x).cos()
            + amps[2] * (11.0 * x).sin() + amps[3] * x;
        let r = sample(&t, f);
        let c = sample(&t, |x| 1.1 * f(x - shift));
        let lim = Limits { tube_abs: 0.01, tube_slack: 0.02, ..limits() };
        let a = metrics(sig(&t, &r), sig(&t, &c), &lim).unwrap();
        let r2: Vec<f64> = r.iter().map(|v| v + offset).collect();
        let c2: Vec<f64> = c.iter().map(|v| v + offset).collect();
        let b = metrics(sig(&t, &r2), sig(&t, &c2), &lim).unwrap();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + x.abs());
        prop_assert!(close(a.nrmse, b.nrmse));
        prop_assert!(close(a.max_abs_error, b.max_abs_error));
        prop_assert!(close(a.correlation.unwrap(), b.correlation.unwrap()));
        prop_assert!((a.lag.unwrap() - b.lag.unwrap()).abs() < 1e-6);
        // The tube edges move with the sum's rounding; allow a sample landing on an edge to flip.
        prop_assert!(a.tube_outside.abs_diff(b.tube_outside) <= 1);
    }

    /// Scaling both series scales RMSE and range alike.
    #[test]
    fn nrmse_scale_invariance(
        amps in prop::collection::vec(0.1f64..1.0, 3),
        noise in -0.1f64..0.1,
        scale in 1e-3f64..1e3,
    ) {
        let t = grid(DT, 300);
        let f = |x: f64| amps[0] * (2.0 * x).sin() + amps[1] * (5.0 * x).cos() + amps[2];
        let r = sample(&t, f);
        let c = sample(&t, |x| f(x) + noise * (13.0 * x).sin());
        let a = metrics(sig(&t, &r), sig(&t, &c), &limits()).unwrap();
        let r2: Vec<f64> = r.iter().map(|v| v * scale).collect();
        let c2: Vec<f64> = c.iter().map(|v| v * scale).collect();
        let b = metrics(sig(&t, &r2), sig(&t, &c2), &limits()).unwrap();
        prop_assert!((a.nrmse - b.nrmse).abs() <= 1e-9 * a.nrmse.max(1e-12));
        prop_assert!((a.correlation.unwrap_or(1.0) - b.correlation.unwrap_or(1.0)).abs() < 1e-9);
        prop_assert!((a.peak_error_rel - b.peak_error_rel).abs() <= 1e-9 * (1.0 + a.peak_error_rel));
    }
}
