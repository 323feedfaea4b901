//! ISO 2631-1:1997 frequency weightings as streaming digital filters, with
//! weighted RMS and vibration dose value (VDV) accumulators.
//!
//! Each weighting is, per ISO 2631-1:1997 Annex A (parameters as in its
//! Table A.2, repeated in ISO 8041 Table 3.1), the product
//! `W(s) = K · H_h(s) · H_l(s) · H_t(s) · H_s(s)` of
//!
//! * band-limiting high pass, 2nd-order Butterworth at `f1`:
//!   `H_h = s² / (s² + √2·ω1·s + ω1²)`;
//! * band-limiting low pass, 2nd-order Butterworth at `f2`:
//!   `H_l = ω2² / (s² + √2·ω2·s + ω2²)`;
//! * acceleration–velocity transition:
//!   `H_t = (1 + s/ω3) / (1 + s/(Q4·ω4) + s²/ω4²)`;
//! * upward step: `H_s = (1 + s/(Q5·ω5) + s²/ω5²) / (1 + s/(Q6·ω6) + s²/ω6²) · (ω5/ω6)²`,
//!   i.e. unit gain at high frequency and `(f5/f6)²` at low frequency, which is
//!   the form that reproduces the standard's Table 3 (Wk(1 Hz) = 0.482);
//!
//! with `ω = 2π·f`; Wd and We have no upward step (`f5 = f6 = ∞`).
//!
//! The digital filter is a cascade of one biquad per section, each obtained by
//! the bilinear transform prewarped at that section's own characteristic
//! frequency: `f1` for the high pass, `f2` for the low pass, `f4` for the
//! transition and `√(f5·f6)` for the step. The response is then exact at those
//! frequencies. Elsewhere the bilinear map evaluates the analog section at
//! `f·tan(πf/fs)/(πf/fs)` (relative to its prewarp point), a frequency shift of
//! `δ(f) = tan(πf/fs)/(πf/fs) − 1` that matters only where a section's
//! magnitude slopes: in the band the weightings fall at most as 1/f, so the
//! magnitude error is at most δ(f), which is 0.2 % at fs/25, 0.8 % at fs/20
//! and 3.4 % at fs/10. At 1 kHz Wk is off by −0.13 % at 25 Hz, −0.5 % at 50 Hz,
//! −1.4 % at 80 Hz and −3.3 % at 100 Hz (`tests/it/comfort.rs`,
//! `docs/indices.md`); sample at 2 kHz or more where content above 50 Hz
//! matters.

use nalgebra::Complex;
use std::f64::consts::{PI, SQRT_2};
use thiserror::Error;

/// Bad input to a weighting filter or an exposure accumulator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ComfortError {
    #[error(
        "sample rate {sample_rate} Hz is too low for weighting {curve:?}: it must exceed {minimum} Hz (twice its band-limiting frequency f2)"
    )]
    /// A sample rate at or below twice the weighting's band-limiting frequency f2.
    SampleRateTooLow {
        /// The weighting asked for.
        curve: WeightingCurve,
        /// The rate given, Hz.
        sample_rate: f64,
        /// The rate it must exceed, Hz.
        minimum: f64,
    },
    /// A NaN or infinite input sample.
    #[error("input sample {sample} is not finite ({value})")]
    NonFiniteInput {
        /// Its index, from 0.
        sample: usize,
        /// The value given.
        value: f64,
    },
    /// A time step that is not positive and finite.
    #[error("sample {sample}: time step {dt} s must be positive and finite")]
    InvalidTimeStep {
        /// The sample's index, from 0.
        sample: usize,
        /// The step given, s.
        dt: f64,
    },
}

/// The frequency weightings of ISO 2631-1:1997 provided here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightingCurve {
    /// Vertical (z) whole-body vibration, seated/standing (Table 3).
    Wk,
    /// Horizontal (x, y) whole-body vibration (Table 3).
    Wd,
    /// Rotational (roll, pitch, yaw) vibration (Table 4).
    We,
}

/// Annex A parameters of one weighting (Hz, dimensionless Q and gain);
/// `f64::INFINITY` marks an absent term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingParameters {
    /// High-pass band-limiting corner, Hz.
    pub f1: f64,
    /// Low-pass band-limiting corner, Hz.
    pub f2: f64,
    /// Acceleration-velocity transition, zero, Hz.
    pub f3: f64,
    /// Acceleration-velocity transition, pole (quality factor q4), Hz.
    pub f4: f64,
    pub(crate) q4: f64,
    /// Upward step, zero (quality factor q5), Hz.
    pub f5: f64,
    pub(crate) q5: f64,
    /// Upward step, pole (quality factor q6), Hz.
    pub f6: f64,
    pub(crate) q6: f64,
    /// Gain.
    pub k: f64,
}

impl WeightingCurve {
    /// ISO 2631-1:1997 Table A.2 (= ISO 8041:2005 Table 3.1).
    pub const fn parameters(self) -> WeightingParameters {
        const INF: f64 = f64::INFINITY;
        match self {
            Self::Wk => WeightingParameters {
                f1: 0.4,
                f2: 100.0,
                f3: 12.5,
                f4: 12.5,
                q4: 0.63,
                f5: 2.37,
                q5: 0.91,
                f6: 3.35,
                q6: 0.91,
                k: 1.0,
            },
            Self::Wd => WeightingParameters {
                f1: 0.4,
                f2: 100.0,
                f3: 2.0,
                f4: 2.0,
                q4: 0.63,
                f5: INF,
                q5: 1.0,
                f6: INF,
                q6: 1.0,
                k: 1.0,
            },
            Self::We => WeightingParameters {
                f1: 0.4,
                f2: 100.0,
                f3: 1.0,
                f4: 1.0,
                q4: 0.63,
                f5: INF,
                q5: 1.0,
                f6: INF,
                q6: 1.0,
                k: 1.0,
            },
        }
    }

    /// Analog weighting `W(j·2πf)`.
    pub fn response(self, frequency: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * frequency);
        let p = self.parameters();
        analog_sections(&p)
            .iter()
            .fold(Complex::new(p.k, 0.0), |w, section| w * section.response(s))
    }

    /// Analog weighting magnitude `|W(f)|`.
    pub fn magnitude(self, frequency: f64) -> f64 {
        self.response(frequency).norm()
    }

    /// The digital filter needs a sample rate above this, Hz: twice the band-limiting frequency
    /// `f2` (the low pass cannot be placed otherwise).
    pub(crate) fn rate_bound(self) -> f64 {
        2.0 * self.parameters().f2
    }
}

/// `(n0 + n1·s + n2·s²) / (d0 + d1·s + d2·s²)`, with the frequency (Hz) at
/// which its bilinear transform is prewarped.
#[derive(Debug, Clone, Copy)]
struct AnalogSection {
    num: [f64; 3],
    den: [f64; 3],
    prewarp: f64,
}

impl AnalogSection {
    fn response(&self, s: Complex<f64>) -> Complex<f64> {
        let poly = |c: &[f64; 3]| (s * c[2] + c[1]) * s + c[0];
        poly(&self.num) / poly(&self.den)
    }
}

fn analog_sections(p: &WeightingParameters) -> Vec<AnalogSection> {
    let inv = |f: f64| 1.0 / (2.0 * PI * f);
    let mut sections = vec![
        AnalogSection {
            num: [0.0, 0.0, inv(p.f1) * inv(p.f1)],
            den: [1.0, SQRT_2 * inv(p.f1), inv(p.f1) * inv(p.f1)],
            prewarp: p.f1,
        },
        AnalogSection {
            num: [1.0, 0.0, 0.0],
            den: [1.0, SQRT_2 * inv(p.f2), inv(p.f2) * inv(p.f2)],
            prewarp: p.f2,
        },
        AnalogSection {
            num: [1.0, inv(p.f3), 0.0],
            den: [1.0, inv(p.f4) / p.q4, inv(p.f4) * inv(p.f4)],
            prewarp: p.f4,
        },
    ];
    // Wd and We have no upward step (f5 = f6 = ∞).
    if p.f5.is_finite() {
        let dc = (p.f5 / p.f6).powi(2);
        sections.push(AnalogSection {
            num: [dc, dc * inv(p.f5) / p.q5, dc * inv(p.f5) * inv(p.f5)],
            den: [1.0, inv(p.f6) / p.q6, inv(p.f6) * inv(p.f6)],
            prewarp: (p.f5 * p.f6).sqrt(),
        });
    }
    sections
}

/// Direct-form-II-transposed biquad `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    state: [f64; 2],
}

impl Biquad {
    /// Bilinear transform `s = c·(1 − z⁻¹)/(1 + z⁻¹)` with `c = ωp / tan(ωp·T/2)`,
    /// so that the digital response at `fp` equals the analog one there.
    fn bilinear(section: &AnalogSection, sample_rate: f64) -> Self {
        let wp = 2.0 * PI * section.prewarp;
        let c = wp / (wp / (2.0 * sample_rate)).tan();
        let map = |p: &[f64; 3]| {
            let (p0, p1, p2) = (p[0], p[1] * c, p[2] * c * c);
            [p0 + p1 + p2, 2.0 * (p0 - p2), p0 - p1 + p2]
        };
        let n = map(&section.num);
        let d = map(&section.den);
        Self {
            b: [n[0] / d[0], n[1] / d[0], n[2] / d[0]],
            a: [d[1] / d[0], d[2] / d[0]],
            state: [0.0; 2],
        }
    }

    #[inline]
    fn push(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.state[0];
        self.state[0] = self.b[1] * x - self.a[0] * y + self.state[1];
        self.state[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    fn response(&self, z_inv: Complex<f64>) -> Complex<f64> {
        let num = (z_inv * self.b[2] + self.b[1]) * z_inv + self.b[0];
        let den = (z_inv * self.a[1] + self.a[0]) * z_inv + 1.0;
        num / den
    }
}

/// Streaming ISO 2631-1 weighting filter at a fixed sample rate.
#[derive(Debug, Clone)]
pub struct Weighting {
    curve: WeightingCurve,
    sample_rate: f64,
    gain: f64,
    sections: Vec<Biquad>,
    samples: usize,
}

impl Weighting {
    /// Filter for `curve` at `sample_rate` Hz; the rate must exceed
    /// `WeightingCurve::rate_bound`.
    pub fn new(curve: WeightingCurve, sample_rate: f64) -> Result<Self, ComfortError> {
        let p = curve.parameters();
        let minimum = curve.rate_bound();
        if !(sample_rate.is_finite() && sample_rate > minimum) {
            return Err(ComfortError::SampleRateTooLow {
                curve,
                sample_rate,
                minimum,
            });
        }
        let sections = analog_sections(&p)
            .iter()
            .map(|s| Biquad::bilinear(s, sample_rate))
            .collect();
        Ok(Self {
            curve,
            sample_rate,
            gain: p.k,
            sections,
            samples: 0,
        })
    }

    /// The weighting the filter applies.
    pub fn curve(&self) -> WeightingCurve {
        self.curve
    }

    /// The sample rate the filter was designed for, Hz.
    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// Filters one input sample (starting from rest) into one weighted sample.
    #[inline]
    pub fn push(&mut self, x: f64) -> Result<f64, ComfortError> {
        if !x.is_finite() {
            return Err(ComfortError::NonFiniteInput {
                sample: self.samples,
                value: x,
            });
        }
        self.samples += 1;
        Ok(self
            .sections
            .iter_mut()
            .fold(self.gain * x, |y, section| section.push(y)))
    }

    /// Digital frequency response at `frequency` Hz.
    pub fn response(&self, frequency: f64) -> Complex<f64> {
        let z_inv = Complex::from_polar(1.0, -2.0 * PI * frequency / self.sample_rate);
        self.sections
            .iter()
            .fold(Complex::new(self.gain, 0.0), |h, s| h * s.response(z_inv))
    }

    /// Digital magnitude response at `frequency` Hz.
    pub fn magnitude(&self, frequency: f64) -> f64 {
        self.response(frequency).norm()
    }
}

/// Most sections any weighting has (Wk: band limits, transition, upward step).
const MAX_SECTIONS: usize = 4;

/// Section `k` of four weightings side by side, one lane per channel, so the four biquads of a
/// stage run as one vector operation.
#[derive(Debug, Clone, Copy)]
struct BiquadLanes {
    b: [[f64; 4]; 3],
    a: [[f64; 4]; 2],
    state: [[f64; 4]; 2],
}

/// Four streaming ISO 2631-1 weighting filters at one sample rate, run together: the per-sample
/// cost of one vectorised cascade instead of four scalar ones. A curve with fewer sections than
/// another is padded with identity sections, which pass their input through exactly.
///
/// Unlike [`Weighting::push`], [`WeightingBank::push`] does not check its input: a non-finite
/// sample propagates into every later output of its channel, so the caller checks the outputs
/// where it already handles them (the ride indexer's interval accumulator rejects any
/// non-finite value it is given, raw or weighted).
#[derive(Debug, Clone)]
pub struct WeightingBank {
    gain: [f64; 4],
    sections: [BiquadLanes; MAX_SECTIONS],
}

impl WeightingBank {
    /// Filters for `curves` at `sample_rate` Hz, under the rule of [`Weighting::new`].
    pub fn new(curves: [WeightingCurve; 4], sample_rate: f64) -> Result<Self, ComfortError> {
        let identity = BiquadLanes {
            b: [[1.0; 4], [0.0; 4], [0.0; 4]],
            a: [[0.0; 4]; 2],
            state: [[0.0; 4]; 2],
        };
        let mut bank = WeightingBank {
            gain: [1.0; 4],
            sections: [identity; MAX_SECTIONS],
        };
        for (c, &curve) in curves.iter().enumerate() {
            let filter = Weighting::new(curve, sample_rate)?;
            bank.gain[c] = filter.gain;
            for (lanes, section) in bank.sections.iter_mut().zip(&filter.sections) {
                for i in 0..3 {
                    lanes.b[i][c] = section.b[i];
                }
                for i in 0..2 {
                    lanes.a[i][c] = section.a[i];
                }
            }
        }
        Ok(bank)
    }

    /// Filters one sample of each channel (starting from rest) into one weighted sample each.
    #[inline]
    pub fn push(&mut self, x: [f64; 4]) -> [f64; 4] {
        let mut y: [f64; 4] = std::array::from_fn(|c| self.gain[c] * x[c]);
        for s in &mut self.sections {
            let out: [f64; 4] = std::array::from_fn(|c| s.b[0][c] * y[c] + s.state[0][c]);
            for c in 0..4 {
                s.state[0][c] = s.b[1][c] * y[c] - s.a[0][c] * out[c] + s.state[1][c];
                s.state[1][c] = s.b[2][c] * y[c] - s.a[1][c] * out[c];
            }
            y = out;
        }
        y
    }
}

/// Running weighted RMS `√(∫a²dt / T)` and vibration dose value
/// `VDV = (∫a⁴dt)^¼` (ISO 2631-1:1997 clause 6), by the rectangle rule: each sample
/// stands for the time step that follows it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Exposure {
    duration: f64,
    sum_sq: f64,
    sum_4: f64,
    samples: usize,
}

impl Exposure {
    /// An accumulator that has seen no sample.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a weighted sample `a` standing for `dt` seconds.
    #[inline]
    pub fn push(&mut self, a: f64, dt: f64) -> Result<(), ComfortError> {
        if !a.is_finite() {
            return Err(ComfortError::NonFiniteInput {
                sample: self.samples,
                value: a,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ComfortError::InvalidTimeStep {
                sample: self.samples,
                dt,
            });
        }
        let a2 = a * a;
        self.duration += dt;
        self.sum_sq += a2 * dt;
        self.sum_4 += a2 * a2 * dt;
        self.samples += 1;
        Ok(())
    }

    /// Total time accumulated (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Weighted RMS (units of `a`); zero before any sample.
    pub fn rms(&self) -> f64 {
        if self.duration > 0.0 {
            (self.sum_sq / self.duration).sqrt()
        } else {
            0.0
        }
    }

    /// Vibration dose value (units of `a`·s^¼, m/s^1.75 for acceleration).
    pub fn vdv(&self) -> f64 {
        self.sum_4.sqrt().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bank is the four scalar cascades run side by side, identity padding included: the
    /// same operations in the same order, so equal to the last bit.
    #[test]
    fn bank_equals_four_scalar_filters() {
        use WeightingCurve::*;
        let curves = [Wk, We, Wd, Wk];
        let mut bank = WeightingBank::new(curves, 500.0).unwrap();
        let mut scalar = curves.map(|c| Weighting::new(c, 500.0).unwrap());
        for k in 0..2000 {
            let t = k as f64 / 500.0;
            let x = [t.sin(), (3.0 * t).cos(), (17.0 * t).sin(), (40.0 * t).cos()];
            let y = bank.push(x);
            for c in 0..4 {
                assert_eq!(y[c], scalar[c].push(x[c]).unwrap());
            }
        }
        assert!(WeightingBank::new(curves, 200.0).is_err());
    }
}
