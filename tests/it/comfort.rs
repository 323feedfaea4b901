//! ISO 2631-1 weightings against the standard's tables, digital against
//! analog, and the RMS / VDV accumulators against closed forms.

use std::f64::consts::PI;
use twincar::indices::comfort::{ComfortError, Exposure, Weighting, WeightingCurve};

/// Nominal one-third-octave centre frequencies 0.1 … 400 Hz of ISO 2631-1
/// Tables 3 and 4 (band numbers −10 … 26). The tables are computed at these
/// nominal values, not at the exact 10^(n/10): at 0.125 Hz the exact frequency
/// would move Wk by 1.4 %, far outside the table's rounding.
const FREQUENCIES: [f64; 37] = [
    0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0,
    5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
    200.0, 250.0, 315.0, 400.0,
];

/// ISO 2631-1:1997 Table 3, Wk, factors ×1000.
const WK: [f64; 30] = [
    31.2, 48.6, 79.0, 121.0, 182.0, 263.0, 352.0, 418.0, 459.0, 477.0, 482.0, 484.0, 494.0, 531.0,
    631.0, 804.0, 967.0, 1039.0, 1054.0, 1036.0, 988.0, 902.0, 768.0, 636.0, 513.0, 405.0, 314.0,
    246.0, 186.0, 132.0,
];

/// ISO 2631-1:1997 Table 3, Wd, factors ×1000, 0.1 … 400 Hz.
const WD: [f64; 37] = [
    62.4, 97.3, 158.0, 243.0, 365.0, 530.0, 713.0, 853.0, 944.0, 992.0, 1011.0, 1008.0, 968.0,
    890.0, 776.0, 642.0, 512.0, 409.0, 323.0, 253.0, 212.0, 161.0, 125.0, 100.0, 80.0, 63.2, 49.4,
    38.8, 29.5, 21.1, 14.1, 8.63, 4.55, 2.43, 1.26, 0.64, 0.31,
];

/// ISO 2631-1:1997 Table 4, We, factors ×1000, 0.1 … 80 Hz.
const WE: [f64; 30] = [
    62.5, 97.5, 159.0, 245.0, 368.0, 536.0, 723.0, 862.0, 939.0, 941.0, 880.0, 772.0, 632.0, 512.0,
    409.0, 323.0, 253.0, 202.0, 160.0, 125.0, 100.0, 80.1, 62.5, 50.0, 39.9, 31.6, 24.7, 19.4,
    14.8, 10.5,
];

/// One unit in the last digit of a three-significant-figure table entry
/// (entries of 1000 and more carry four digits, still in units of 1).
fn last_digit(value: f64) -> f64 {
    if value >= 100.0 {
        1.0
    } else if value >= 10.0 {
        0.1
    } else {
        0.01
    }
}

/// The tables are printed to three significant figures, but not all entries
/// are rounded to nearest (Wk at 1.25 Hz and 16 Hz are 0.55 and 0.70 units
/// below the Annex A formula, i.e. truncated), so the tolerance is one unit in
/// the last printed digit rather than half a unit.
fn check_table(curve: WeightingCurve, table: &[f64], skip: &[f64]) {
    for (&f, &value) in FREQUENCIES.iter().zip(table) {
        if skip.contains(&f) {
            continue;
        }
        let w = 1000.0 * curve.magnitude(f);
        assert!(
            (w - value).abs() <= last_digit(value),
            "{curve:?} at {f} Hz: {w:.3} vs table {value}"
        );
    }
}

#[test]
fn wk_matches_table_3() {
    check_table(WeightingCurve::Wk, &WK, &[]);
}

#[test]
fn we_matches_table_4() {
    check_table(WeightingCurve::We, &WE, &[]);
}

#[test]
fn wd_matches_table_3() {
    // The table's 212 at 10 Hz is off the Annex A formula (201.7) by ten units
    // while its neighbours (253 at 8 Hz, 161 at 12.5 Hz) follow the formula and
    // the 1/f slope of the velocity region; it is a misprint and left out.
    check_table(WeightingCurve::Wd, &WD, &[10.0]);
    assert!((1000.0 * WeightingCurve::Wd.magnitude(10.0) - 201.7).abs() < 0.05);
}

/// Bound on |digital − analog| / analog at `f` for sample rate `fs`, valid up
/// to fs/10 within the band (f ≤ f2 = 100 Hz). The bilinear transform evaluates
/// a section prewarped at a corner fp ≪ fs at the analog frequency
/// f·[tan(πf/fs)/(πf/fs)]·[(πfp/fs)/tan(πfp/fs)], i.e. a relative shift of
/// δ(f) = tan(πf/fs)/(πf/fs) − 1 (3.4 % at fs/10). In the band the weightings
/// fall at most as 1/f (the velocity region of the transition), so the
/// magnitude error is at most δ(f); the 100 Hz low pass, prewarped at its
/// corner, adds nothing at 100 Hz and less than the transition's share below.
/// 1e-4 covers the residual warping of the low corners.
fn digital_tolerance(f: f64, fs: f64) -> f64 {
    let u = PI * f / fs;
    u.tan() / u - 1.0 + 1e-4
}

#[test]
fn digital_filters_follow_the_analog_weightings_up_to_a_tenth_of_the_sample_rate() {
    for fs in [500.0, 1000.0, 2000.0] {
        for curve in [WeightingCurve::Wk, WeightingCurve::Wd, WeightingCurve::We] {
            let filter = Weighting::new(curve, fs).unwrap();
            let top = (fs / 10.0).min(curve.parameters().f2);
            for f in FREQUENCIES {
                if f > top {
                    continue;
                }
                let analog = curve.magnitude(f);
                let digital = filter.magnitude(f);
                let rel = (digital / analog - 1.0).abs();
                assert!(
                    rel <= digital_tolerance(f, fs),
                    "{curve:?} at {f} Hz, fs = {fs} Hz: digital {digital} vs analog {analog} ({rel:e})"
                );
            }
        }
    }
}

#[test]
fn weighted_rms_of_sines_is_the_weighting_times_the_rms() {
    // After 30 s the slowest transient (0.4 Hz high pass, decay rate
    // 0.707·2π·0.4 s⁻¹) is down by e⁻⁵³. The 8 s window holds whole periods of
    // every frequency below with an integer number of samples, over which the
    // sampled mean of sin² is exactly 1/2, so only the digital filter's own
    // deviation from the analog weighting remains.
    let fs = 1000.0;
    let dt = 1.0 / fs;
    let amplitude = 1.7;
    for curve in [WeightingCurve::Wk, WeightingCurve::We] {
        for f in [0.5, 1.0, 2.0, 4.0, 6.25, 8.0, 12.5, 16.0, 25.0, 50.0, 100.0] {
            let mut filter = Weighting::new(curve, fs).unwrap();
            let mut exposure = Exposure::new();
            for n in 0..38_000 {
                let t = n as f64 * dt;
                let y = filter.push(amplitude * (2.0 * PI * f * t).sin()).unwrap();
                if n >= 30_000 {
                    exposure.push(y, dt).unwrap();
                }
            }
            let expected = curve.magnitude(f) * amplitude / 2f64.sqrt();
            let rel = (exposure.rms() / expected - 1.0).abs();
            assert!(
                rel <= digital_tolerance(f, fs),
                "{curve:?} at {f} Hz: RMS {} vs {expected} ({rel:e})",
                exposure.rms()
            );
        }
    }
}

#[test]
fn vdv_of_a_sine_is_the_closed_form() {
    // ∫(A sin ωt)⁴ dt over whole periods = 3/8·A⁴·T; the rectangle rule is exact
    // for it with more than four samples per period.
    let (amplitude, f, fs, seconds) = (2.3, 5.0, 1000.0, 12.0);
    let mut exposure = Exposure::new();
    let n = (seconds * fs) as usize;
    for i in 0..n {
        let t = i as f64 / fs;
        exposure
            .push(amplitude * (2.0 * PI * f * t).sin(), 1.0 / fs)
            .unwrap();
    }
    let expected = (3.0 / 8.0 * amplitude.powi(4) * seconds).powf(0.25);
    assert!((exposure.vdv() / expected - 1.0).abs() < 1e-12);
    assert!((exposure.rms() / (amplitude / 2f64.sqrt()) - 1.0).abs() < 1e-12);
    assert!((exposure.duration() - seconds).abs() < 1e-9);
}

#[test]
fn bad_input_is_reported() {
    assert!(matches!(
        Weighting::new(WeightingCurve::Wk, 200.0),
        Err(ComfortError::SampleRateTooLow { .. })
    ));
    let mut filter = Weighting::new(WeightingCurve::Wk, 1000.0).unwrap();
    filter.push(1.0).unwrap();
    assert!(matches!(
        filter.push(f64::NAN),
        Err(ComfortError::NonFiniteInput { sample: 1, .. })
    ));
    let mut exposure = Exposure::new();
    assert!(matches!(
        exposure.push(1.0, 0.0),
        Err(ComfortError::InvalidTimeStep { sample: 0, .. })
    ));
}
