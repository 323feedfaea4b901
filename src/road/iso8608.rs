//! ISO 8608 random roads: the displacement PSD Gd(n) = Gd(n0)·(n/n0)^−w with n0 = 0.1 cycles/m,
//! the roughness classes A–H, generation of a road with that PSD, and the reverse: fitting Gd(n0)
//! and w to a profile and naming its class.

use super::profile::Profile;
use super::psd::{welch, Spectrum};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rustfft::{num_complex::Complex, FftPlanner};
use std::f64::consts::PI;

/// Reference spatial frequency, cycles/m.
pub(crate) const N0: f64 = 0.1;
/// The band ISO 8608 classifies over, cycles/m.
pub const BAND: (f64, f64) = (0.011, 2.83);

/// A roughness class: Gd(n0) in [lower, upper) m³, geometric mean `mean`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Class {
    /// 'A' (smoothest) to 'H'.
    pub letter: char,
    /// Lower bound of Gd(n0), m³.
    pub lower: f64,
    /// Upper bound of Gd(n0), m³.
    pub upper: f64,
    /// Gd(n0) as ISO 8608 tabulates it, m³: the geometric mean of the bounds above class A.
    pub mean: f64,
}

/// Classes A–H: each spans a factor 4 in Gd(n0) (a factor 2 in amplitude), A starting at 0.
pub fn classes() -> [Class; 8] {
    let mut out = [Class {
        letter: 'A',
        lower: 0.0,
        upper: 0.0,
        mean: 0.0,
    }; 8];
    for (i, c) in out.iter_mut().enumerate() {
        let mean = 16e-6 * 4f64.powi(i as i32);
        *c = Class {
            letter: (b'A' + i as u8) as char,
            lower: if i == 0 { 0.0 } else { mean / 2.0 },
            upper: if i == 7 { f64::INFINITY } else { mean * 2.0 },
            mean,
        };
    }
    out
}

/// The class of `letter` (`"c"` or `"C"`), if it is one of A–H.
pub fn class_named(letter: &str) -> Option<Class> {
    let mut chars = letter.trim().chars();
    let c = chars.next()?.to_ascii_uppercase();
    if chars.next().is_some() {
        return None;
    }
    classes().into_iter().find(|k| k.letter == c)
}

/// The class whose range holds `gd_n0` (m³); H for anything above.
pub fn class_of(gd_n0: f64) -> Class {
    let all = classes();
    *all.iter().find(|c| gd_n0 < c.upper).unwrap_or(&all[7])
}

/// ∫ Gd(n0)·(n/n0)^−w dn from n1 to n2.
pub fn psd_integral(gd_n0: f64, waviness: f64, n1: f64, n2: f64) -> f64 {
    let c = gd_n0 * N0.powf(waviness);
    if (waviness - 1.0).abs() < 1e-12 {
        c * (n2 / n1).ln()
    } else {
        c * (n2.powf(1.0 - waviness) - n1.powf(1.0 - waviness)) / (1.0 - waviness)
    }
}

/// How the right path relates to the left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathRelation {
    /// The right path equals the left.
    Identical,
    /// The right path is generated independently with the same PSD.
    Independent,
    /// Same PSD on both paths with the coherence γ(n) between them (the real ratio of the
    /// cross-spectrum to the PSD): the right path's harmonic is γ·left + √(1 − γ²)·independent.
    Coherent {
        /// Distance between the paths, m.
        track: f64,
        /// The coherence function.
        model: Coherence,
    },
}

/// The coherence γ(n) between two wheel paths of a road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coherence {
    /// Two parallel tracks `track` apart on an isotropic surface whose track PSD is ∝ n^−w:
    /// γ = x^ν·K_ν(x)/(2^(ν−1)·Γ(ν)), x = 2π·n·track, ν = w/2 (for w = 2, γ = x·K₁(x)).
    Isotropic,
    /// γ = exp(−decay·n·track).
    Exponential {
        /// Decay rate, dimensionless.
        decay: f64,
    },
}

impl Coherence {
    /// γ at spatial frequency `n` (cycles/m) for paths `track` m apart on a road of waviness w.
    pub fn at(&self, n: f64, track: f64, waviness: f64) -> f64 {
        match *self {
            Coherence::Exponential { decay } => (-decay * n * track).exp(),
            Coherence::Isotropic => {
                let x = 2.0 * PI * n * track;
                let nu = waviness / 2.0;
                if x == 0.0 {
                    return 1.0;
                }
                (x.powf(nu) * bessel_k(nu, x) / (2f64.powf(nu - 1.0) * gamma(nu))).min(1.0)
            }
        }
    }
}

/// A generated ISO 8608 road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso8608 {
    /// Gd(n0), displacement PSD at n0 = 0.1 cycles/m, m³.
    pub gd_n0: f64,
    /// w, the PSD's slope exponent (2 for the standard's classes).
    pub waviness: f64,
    /// Road length, m.
    pub length: f64,
    /// Sample spacing, m.
    pub spacing: f64,
    /// Random seed: the same seed gives the same road.
    pub seed: u64,
    /// Frequencies carrying power, cycles/m.
    pub band: (f64, f64),
    /// How the right path relates to the left.
    pub paths: PathRelation,
}

impl Iso8608 {
    /// The road on x ∈ [0, P], P = N·spacing with N = round(length/spacing): a sum of harmonics
    /// at n_k = k/P for every k with n_k in the band (and below Nyquist), each of amplitude
    /// √(2·∫Gd dn) over its cell [n_k − 1/(2P), n_k + 1/(2P)] and a phase uniform on [0, 2π) from
    /// PCG-64 seeded with `seed` (left-path phases first, in increasing k, then the independent
    /// ones). The sum is evaluated exactly at the samples by one inverse FFT, so the samples'
    /// variance is the PSD's integral over the cells. Each path is shifted to start at height 0.
    pub fn generate(&self) -> Profile {
        let n = ((self.length / self.spacing).round() as usize).max(4);
        let period = n as f64 * self.spacing;
        let k_lo = ((self.band.0 * period).ceil() as usize).max(1);
        let k_hi = ((self.band.1 * period).floor() as usize).min((n - 1) / 2);
        let mut rng = Pcg64::seed_from_u64(self.seed);
        let mut draw = |count: usize| -> Vec<f64> {
            (0..count).map(|_| 2.0 * PI * rng.random::<f64>()).collect()
        };
        let count = (k_hi + 1).saturating_sub(k_lo);
        let phase_left = draw(count);
        let phase_other = match self.paths {
            PathRelation::Identical => Vec::new(),
            _ => draw(count),
        };
        let mut left = vec![Complex::new(0.0, 0.0); n];
        let mut right = vec![Complex::new(0.0, 0.0); n];
        for (i, k) in (k_lo..=k_hi).enumerate() {
            let nk = k as f64 / period;
            let half = 0.5 / period;
            let amplitude =
                (2.0 * psd_integral(self.gd_n0, self.waviness, nk - half, nk + half)).sqrt();
            let l = Complex::from_polar(amplitude, phase_left[i]);
            left[k] = l;
            right[k] = match self.paths {
                PathRelation::Identical => l,
                PathRelation::Independent => Complex::from_polar(amplitude, phase_other[i]),
                PathRelation::Coherent { track, model } => {
                    let g = model.at(nk, track, self.waviness);
                    l * g + Complex::from_polar(amplitude, phase_other[i]) * (1.0 - g * g).sqrt()
                }
            };
        }
        let ifft = FftPlanner::new().plan_fft_inverse(n);
        let to_path = |mut spectrum: Vec<Complex<f64>>| -> Vec<f64> {
            ifft.process(&mut spectrum);
            let z0 = spectrum[0].re;
            let mut z: Vec<f64> = spectrum.iter().map(|c| c.re - z0).collect();
            // The sum is periodic: close the last cell with the first sample.
            z.push(0.0);
            z
        };
        let left = to_path(left);
        let right = to_path(right);
        Profile {
            distance: (0..=n).map(|j| j as f64 * self.spacing).collect(),
            left,
            right,
        }
    }
}

/// Gd(n0), w and class fitted to a spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Fitted Gd(n0), m³.
    pub gd_n0: f64,
    /// Fitted waviness w.
    pub waviness: f64,
    /// The class of the fitted Gd(n0).
    pub class: Class,
    /// The frequency range fitted, cycles/m.
    pub band: (f64, f64),
    /// Third-octave bands used.
    pub points: usize,
}

/// Welch segment length for classification: the largest power of two giving at least about
/// eight half-overlapping segments.
pub(crate) fn segment_for(samples: usize) -> usize {
    let mut m = 64;
    while m * 2 <= samples / 4 {
        m *= 2;
    }
    m
}

/// A path too short or too coarse for an ISO 8608 fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ClassifyError {
    /// Fewer than 256 samples (the count given).
    #[error("{0} samples are too few for a PSD fit (need at least 256)")]
    TooFewSamples(usize),
    /// A supported band (lowest, highest frequency, cycles/m) narrower than an octave.
    #[error("the profile supports only {0:.3}–{1:.3} cycles/m, less than an octave")]
    BandTooNarrow(f64, f64),
    /// Fewer than three third-octave bands inside the supported band.
    #[error("fewer than three third-octave bands to fit")]
    TooFewBands,
}

/// The PSD of a path and its ISO 8608 fit: least squares of log Gd against log n over the ISO
/// band clipped to what the profile supports (from four frequency resolutions above zero to 0.8 of
/// Nyquist), on third-octave band means so that each octave weighs the same.
pub fn classify(z: &[f64], spacing: f64) -> Result<(Spectrum, Fit), ClassifyError> {
    if z.len() < 256 {
        return Err(ClassifyError::TooFewSamples(z.len()));
    }
    let spectrum = welch(z, spacing, segment_for(z.len()));
    let df = spectrum.frequency[1];
    let band = (BAND.0.max(4.0 * df), BAND.1.min(0.8 * 0.5 / spacing));
    if band.0 * 2.0 > band.1 {
        return Err(ClassifyError::BandTooNarrow(band.0, band.1));
    }
    // Third-octave bands about n0: index j covers n0·2^((j ± ½)/3).
    let mut groups: std::collections::BTreeMap<i64, (f64, f64, usize)> = Default::default();
    for (&f, &p) in spectrum.frequency.iter().zip(&spectrum.psd) {
        if f < band.0 || f > band.1 {
            continue;
        }
        let j = (3.0 * (f / N0).log2()).round() as i64;
        let e = groups.entry(j).or_insert((0.0, 0.0, 0));
        e.0 += f.ln();
        e.1 += p;
        e.2 += 1;
    }
    let points: Vec<(f64, f64)> = groups
        .values()
        .filter(|g| g.1 > 0.0)
        .map(|&(lnf, p, c)| ((lnf / c as f64 - N0.ln()), (p / c as f64).ln()))
        .collect();
    if points.len() < 3 {
        return Err(ClassifyError::TooFewBands);
    }
    let m = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / m;
    let my = points.iter().map(|p| p.1).sum::<f64>() / m;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let gd_n0 = (my - slope * mx).exp();
    Ok((
        spectrum,
        Fit {
            gd_n0,
            waviness: -slope,
            class: class_of(gd_n0),
            band,
            points: points.len(),
        },
    ))
}

/// Γ(x) for x > 0 (Lanczos, g = 7, nine terms; relative error below 1e-13).
fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return PI / ((PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let t = x + G + 0.5;
    let sum = C[1..]
        .iter()
        .enumerate()
        .fold(C[0], |acc, (i, c)| acc + c / (x + (i + 1) as f64));
    (2.0 * PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * sum
}

/// Modified Bessel function K_ν(x), x > 0, from K_ν(x) = ∫₀^∞ exp(−x·cosh t)·cosh(νt) dt by the
/// trapezoidal rule, which converges geometrically for this smooth, rapidly decaying integrand.
fn bessel_k(nu: f64, x: f64) -> f64 {
    let h = 0.01;
    let mut sum = 0.5 * (-x).exp();
    let mut t: f64 = h;
    loop {
        let term = (-x * t.cosh() + nu * t).exp() * 0.5 * (1.0 + (-2.0 * nu * t).exp());
        sum += term;
        // A non-finite term (x ≤ 0 or an overflow) would never fall below the bound: stop there
        // rather than spin; at t = 60, cosh t = 5.7e25 makes the term negligible for any x the
        // road limits allow.
        if term < 1e-17 * sum || !term.is_finite() || t > 60.0 {
            break;
        }
        t += h;
    }
    sum * h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_k_matches_closed_forms() {
        // K_{1/2}(x) = √(π/(2x))·e^−x; K_1(1) = 0.6019072301972346 (A&S table 9.8).
        for x in [0.05, 0.3, 1.0, 4.0] {
            let exact = (PI / (2.0 * x)).sqrt() * (-x).exp();
            assert!((bessel_k(0.5, x) / exact - 1.0).abs() < 1e-10);
        }
        assert!((bessel_k(1.0, 1.0) - 0.601_907_230_197_234_6).abs() < 1e-12);
    }

    #[test]
    fn gamma_matches_factorials_and_half() {
        assert!((gamma(5.0) - 24.0).abs() < 1e-11);
        assert!((gamma(0.5) - PI.sqrt()).abs() < 1e-13);
    }
}
