//! Zero-phase filters: −3 dB at the cutoff wavelength, no phase shift, and the moving average's
//! closed form on a sine.

use std::f64::consts::PI;
use twincar::road::filter::{moving_average, Butterworth, Filter, Pass};

/// Amplitude and phase of y against sin(kx) by least squares on the interior samples.
fn gain_and_phase(x: &[f64], y: &[f64], wavelength: f64, from: usize, to: usize) -> (f64, f64) {
    let k = 2.0 * PI / wavelength;
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in from..to {
        let (s, c) = (k * x[i]).sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        ys += y[i] * s;
        yc += y[i] * c;
    }
    let det = ss * cc - sc * sc;
    let a = (ys * cc - yc * sc) / det;
    let b = (yc * ss - ys * sc) / det;
    ((a * a + b * b).sqrt(), b.atan2(a))
}

fn sine(wavelength: f64, dx: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n).map(|i| i as f64 * dx).collect();
    let z = x
        .iter()
        .map(|&xi| (2.0 * PI * xi / wavelength).sin())
        .collect();
    (x, z)
}

#[test]
fn butterworth_is_minus_3_db_at_cutoff_and_zero_phase() {
    let dx = 0.1;
    for order in [1, 2, 3, 4] {
        for (pass, cutoff) in [(Pass::Low, 2.0), (Pass::High, 20.0)] {
            let f = Butterworth::new(pass, order, cutoff, dx);
            let (x, z) = sine(cutoff, dx, 40_000);
            let y = f.filtfilt(&z).unwrap();
            let (g, ph) = gain_and_phase(&x, &y, cutoff, 10_000, 30_000);
            assert!(
                (g - 0.5f64.sqrt()).abs() < 1e-6,
                "{pass:?} order {order}: gain {g}"
            );
            assert!(ph.abs() < 1e-6, "{pass:?} order {order}: phase {ph}");
        }
    }
}

#[test]
fn pass_and_stop_bands() {
    let dx = 0.1;
    let high = Butterworth::new(Pass::High, 2, 20.0, dx);
    // Butterworth: forward–backward amplitude 1/(1 + r^4) with r the prewarped frequency ratio
    // over the per-pass design point; check one octave into each band against that formula.
    let shift = (2f64.sqrt() - 1.0).powf(0.25);
    let design = (PI * dx / 20.0).tan() * shift;
    for wavelength in [10.0, 40.0] {
        let (x, z) = sine(wavelength, dx, 40_000);
        let y = high.filtfilt(&z).unwrap();
        let (g, ph) = gain_and_phase(&x, &y, wavelength, 10_000, 30_000);
        let r = design / (PI * dx / wavelength).tan();
        let expected = 1.0 / (1.0 + r.powi(4));
        assert!(
            (g - expected).abs() < 1e-6,
            "{wavelength} m: {g} vs {expected}"
        );
        assert!(ph.abs() < 1e-6);
    }
}

#[test]
fn band_pass_passes_the_middle() {
    let dx = 0.05;
    let f = Filter::BandPass {
        long: 30.0,
        short: 0.5,
        order: 3,
    };
    let (x, z) = sine(4.0, dx, 20_000);
    let y = f.apply(&x, &z, dx).unwrap();
    let (g, ph) = gain_and_phase(&x, &y, 4.0, 5_000, 15_000);
    assert!((g - 1.0).abs() < 1e-3, "gain {g}");
    assert!(ph.abs() < 1e-9);
}

#[test]
fn moving_average_of_a_sine_is_the_sinc_scaled_sine() {
    // Mean of sin(kx) over [x − L/2, x + L/2] is sin(kx)·sin(kL/2)/(kL/2); linear interpolation
    // at 1 mm spacing leaves an error of order (k·dx)²/8.
    let dx = 0.001;
    let wavelength = 1.0;
    let (x, z) = sine(wavelength, dx, 10_000);
    let y = moving_average(&x, &z, 0.25);
    let k = 2.0 * PI / wavelength;
    let factor = (k * 0.125).sin() / (k * 0.125);
    for i in 200..9800 {
        assert!((y[i] - factor * z[i]).abs() < 1e-5, "i = {i}");
    }
    // Zero phase also at a spacing the window is not a whole number of samples of.
    let (x, z) = sine(wavelength, 0.03, 2000);
    let y = moving_average(&x, &z, 0.25);
    let (g, ph) = gain_and_phase(&x, &y, wavelength, 100, 1900);
    assert!(ph.abs() < 1e-12);
    assert!((g - factor).abs() < 0.01);
}

#[test]
fn filter_errors_explain_themselves() {
    let (x, z) = sine(1.0, 0.1, 50);
    let e = Filter::HighPass {
        wavelength: 0.15,
        order: 2,
    }
    .apply(&x, &z, 0.1)
    .unwrap_err()
    .to_string();
    assert!(e.contains("twice the spacing"), "{e}");
    let e = Filter::LowPass {
        wavelength: 5.0,
        order: 8,
    }
    .apply(&x[..20], &z[..20], 0.1)
    .unwrap_err()
    .to_string();
    assert!(e.contains("too short"), "{e}");
}
