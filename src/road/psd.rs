//! Displacement power spectral density of a uniformly sampled profile by Welch's method.

use rustfft::{num_complex::Complex, FftPlanner};

/// One-sided PSD: `psd[k]` (m³ = m²/(cycles/m)) at spatial frequency `frequency[k]` (cycles/m).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Spatial frequencies, cycles/m.
    pub frequency: Vec<f64>,
    /// PSD at each frequency, m³.
    pub psd: Vec<f64>,
    /// Samples per segment.
    pub segment: usize,
    /// Number of segments averaged.
    pub averages: usize,
}

/// Welch estimate with Hann-windowed segments of `segment` samples overlapping by half, each
/// detrended by its least-squares line first (a road's grade would otherwise leak into the low
/// frequencies). Density scaling: the integral of the PSD over frequency is the variance.
pub(crate) fn welch(z: &[f64], spacing: f64, segment: usize) -> Spectrum {
    let m = segment.min(z.len());
    let step = (m / 2).max(1);
    let window: Vec<f64> = (0..m)
        .map(|j| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * j as f64 / m as f64).cos())
        .collect();
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(m);
    let bins = m / 2 + 1;
    let mut sum = vec![0.0; bins];
    let mut buf = vec![Complex::new(0.0, 0.0); m];
    let mut averages = 0;
    let mut start = 0;
    while start + m <= z.len() {
        let seg = &z[start..start + m];
        let (a, b) = line_fit(seg);
        for (j, c) in buf.iter_mut().enumerate() {
            *c = Complex::new((seg[j] - a - b * j as f64) * window[j], 0.0);
        }
        fft.process(&mut buf);
        for (k, s) in sum.iter_mut().enumerate() {
            *s += buf[k].norm_sqr();
        }
        averages += 1;
        start += step;
    }
    let scale = spacing / (window_power * averages as f64);
    let psd = sum
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let one_sided = if k == 0 || (m % 2 == 0 && k == m / 2) {
                1.0
            } else {
                2.0
            };
            one_sided * s * scale
        })
        .collect();
    Spectrum {
        frequency: (0..bins).map(|k| k as f64 / (m as f64 * spacing)).collect(),
        psd,
        segment: m,
        averages,
    }
}

/// Intercept and slope of the least-squares line through (j, y_j).
fn line_fit(y: &[f64]) -> (f64, f64) {
    let n = y.len() as f64;
    let mean_j = (n - 1.0) / 2.0;
    let mean_y = y.iter().sum::<f64>() / n;
    let (mut sjy, mut sjj) = (0.0, 0.0);
    for (j, &v) in y.iter().enumerate() {
        let dj = j as f64 - mean_j;
        sjy += dj * (v - mean_y);
        sjj += dj * dj;
    }
    let b = if sjj > 0.0 { sjy / sjj } else { 0.0 };
    (mean_y - b * mean_j, b)
}
