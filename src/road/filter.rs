//! Zero-phase profile filters, by wavelength: Butterworth high-, low- and band-pass run forward and
//! backward, and the moving average used before IRI (250 mm base length).
//!
//! Forward–backward filtering squares the magnitude response, so a design at the stated cutoff
//! would be −6 dB there. Each pass is therefore designed so that the *combined* response is
//! exactly −3 dB (amplitude 1/√2) at the cutoff wavelength; the phase is zero at every wavelength.
//!
//! Edges are handled as `scipy.signal.sosfiltfilt` does by default: the signal is extended at
//! each end by an odd reflection about its end value (2·x₀ − x_k), of length
//! 3·(2·sections + 1 − first-order sections), and each pass starts from the filter's steady
//! state for a constant input equal to the first value it sees.

use std::f64::consts::PI;

/// One second-order section, y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Numerator [b0, b1, b2].
    pub b: [f64; 3],
    /// Denominator [1, a1, a2].
    pub a: [f64; 3],
}

impl Section {
    fn dc_gain(&self) -> f64 {
        self.b.iter().sum::<f64>() / self.a.iter().sum::<f64>()
    }

    fn is_first_order(&self) -> bool {
        self.b[2] == 0.0 && self.a[2] == 0.0
    }

    /// Steady-state transposed-direct-form-II state for a unit constant input.
    fn unit_state(&self) -> [f64; 2] {
        let g = self.dc_gain();
        let z2 = self.b[2] - self.a[2] * g;
        let z1 = self.b[1] - self.a[1] * g + z2;
        [z1, z2]
    }
}

/// Which band a Butterworth filter passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Wavelengths longer than the cutoff.
    Low,
    /// Wavelengths shorter than the cutoff.
    High,
}

/// A digital Butterworth filter as second-order sections, for forward–backward use.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    /// The cascade, applied in order.
    pub sections: Vec<Section>,
}

impl Butterworth {
    /// Order-`order` Butterworth of the given pass type with its forward–backward −3 dB point at
    /// `cutoff_wavelength` (m), for samples `spacing` (m) apart. Needs cutoff_wavelength > 2·spacing.
    pub fn new(pass: Pass, order: usize, cutoff_wavelength: f64, spacing: f64) -> Butterworth {
        // Bilinear transform with prewarping: |H(ω)|² = 1/(1 + (tan(ω/2)/K)^±2N) exactly.
        let warped = (PI * spacing / cutoff_wavelength).tan();
        // Choose K so that the squared magnitude of one pass is 1/√2 at the cutoff.
        let shift = (2f64.sqrt() - 1.0).powf(1.0 / (2.0 * order as f64));
        let k = match pass {
            Pass::Low => warped / shift,
            Pass::High => warped * shift,
        };
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for j in 0..order / 2 {
            // Analog prototype pole pair: s² + a·s + 1 with a = 2 sin((2j + 1)π/(2N)).
            let a = 2.0 * ((2 * j + 1) as f64 * PI / (2.0 * order as f64)).sin();
            let a0 = 1.0 + a * k + k * k;
            let den = [1.0, (2.0 * k * k - 2.0) / a0, (1.0 - a * k + k * k) / a0];
            let b = match pass {
                Pass::Low => [k * k / a0, 2.0 * k * k / a0, k * k / a0],
                Pass::High => [1.0 / a0, -2.0 / a0, 1.0 / a0],
            };
            sections.push(Section { b, a: den });
        }
        if order % 2 == 1 {
            let a0 = 1.0 + k;
            let den = [1.0, (k - 1.0) / a0, 0.0];
            let b = match pass {
                Pass::Low => [k / a0, k / a0, 0.0],
                Pass::High => [1.0 / a0, -1.0 / a0, 0.0],
            };
            sections.push(Section { b, a: den });
        }
        Butterworth { sections }
    }

    /// Samples each end is extended by (scipy's default `padlen` for `sosfiltfilt`).
    pub(crate) fn pad_length(&self) -> usize {
        let first_order = self.sections.iter().filter(|s| s.is_first_order()).count();
        3 * (2 * self.sections.len() + 1 - first_order)
    }

    /// One causal pass, starting from the steady state for a constant input `x[0]`.
    fn run(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else { return };
        let mut scale = first;
        for s in &self.sections {
            let [z1, z2] = s.unit_state();
            let (mut z1, mut z2) = (z1 * scale, z2 * scale);
            scale *= s.dc_gain();
            for v in x.iter_mut() {
                let xin = *v;
                let y = s.b[0] * xin + z1;
                z1 = s.b[1] * xin - s.a[1] * y + z2;
                z2 = s.b[2] * xin - s.a[2] * y;
                *v = y;
            }
        }
    }

    /// Zero-phase forward–backward filtering; None when the signal is no longer than the padding.
    pub fn filtfilt(&self, x: &[f64]) -> Option<Vec<f64>> {
        let n = x.len();
        let pad = self.pad_length();
        if n <= pad {
            return None;
        }
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
        self.run(&mut ext);
        ext.reverse();
        self.run(&mut ext);
        ext.reverse();
        Some(ext[pad..pad + n].to_vec())
    }
}

/// A profile filter as road files state it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    /// Passes wavelengths shorter than `wavelength`.
    HighPass {
        /// Cutoff wavelength, m.
        wavelength: f64,
        /// Butterworth order, 1 to 8.
        order: usize,
    },
    /// Passes wavelengths longer than `wavelength`.
    LowPass {
        /// Cutoff wavelength, m.
        wavelength: f64,
        /// Butterworth order, 1 to 8.
        order: usize,
    },
    /// Passes wavelengths between `short` and `long`: a high-pass at `long` then a low-pass at
    /// `short`, each of `order`.
    BandPass {
        /// Longest wavelength passed, m.
        long: f64,
        /// Shortest wavelength passed, m.
        short: f64,
        /// Butterworth order of each filter, 1 to 8.
        order: usize,
    },
    /// Mean of the profile (linear between samples) over a centred window of `length` m.
    MovingAverage {
        /// Window length, m.
        length: f64,
    },
}

/// Why a filter cannot be made or applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FilterError {
    /// A cutoff at or below the Nyquist wavelength of the profile.
    #[error("cutoff wavelength {wavelength} m must exceed twice the spacing ({twice_spacing} m)")]
    CutoffTooShort {
        /// The cutoff given, m.
        wavelength: f64,
        /// Twice the profile's spacing, m.
        twice_spacing: f64,
    },
    /// A profile shorter than the filter's edge padding.
    #[error("the profile is too short for this filter's edge padding")]
    TooShort,
    /// A Butterworth order outside 1 to 8.
    #[error("{0}")]
    Order(#[from] OrderError),
    /// A band-pass whose short wavelength is not shorter than its long one.
    #[error("must be shorter than long_wavelength")]
    BandInverted,
    /// A number of the `--prefilter` text form.
    #[error("`{number}` in `{text}` is not a positive number")]
    NotPositive {
        /// The number as written.
        number: String,
        /// The whole filter text.
        text: String,
    },
    /// An order of the `--prefilter` text form.
    #[error("filter order {0}")]
    TextOrder(OrderError),
    /// Text that is not one of the `--prefilter` forms (the text given).
    #[error(
        "`{0}` is not a filter: use high-pass:λ[:order], low-pass:λ[:order], \
         band-pass:λlong:λshort[:order] or moving-average:length"
    )]
    Syntax(String),
}

/// A Butterworth order outside 1 to 8.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("must be 1 to 8, got {0}")]
pub struct OrderError(pub f64);

/// The order of a Butterworth filter, 1 to 8: the rule a road file's `order` key and the
/// `--prefilter` text form share.
pub fn order(order: f64) -> Result<usize, OrderError> {
    if order.fract() == 0.0 && (1.0..=8.0).contains(&order) {
        Ok(order as usize)
    } else {
        Err(OrderError(order))
    }
}

/// The band of a band pass, `short` to `long` (m): `short` must be the shorter, the rule a road
/// file's band-pass and the `--prefilter` text form share.
pub fn band(long: f64, short: f64) -> Result<(), FilterError> {
    if short >= long {
        return Err(FilterError::BandInverted);
    }
    Ok(())
}

impl Filter {
    /// Filters a path sampled at `distance`, or explains why it cannot.
    pub fn apply(
        &self,
        distance: &[f64],
        z: &[f64],
        spacing: f64,
    ) -> Result<Vec<f64>, FilterError> {
        let butter = |pass, wavelength: f64, order: usize, z: &[f64]| {
            if wavelength <= 2.0 * spacing {
                return Err(FilterError::CutoffTooShort {
                    wavelength,
                    twice_spacing: 2.0 * spacing,
                });
            }
            Butterworth::new(pass, order, wavelength, spacing)
                .filtfilt(z)
                .ok_or(FilterError::TooShort)
        };
        match *self {
            Filter::HighPass { wavelength, order } => butter(Pass::High, wavelength, order, z),
            Filter::LowPass { wavelength, order } => butter(Pass::Low, wavelength, order, z),
            Filter::BandPass { long, short, order } => {
                let high = butter(Pass::High, long, order, z)?;
                butter(Pass::Low, short, order, &high)
            }
            Filter::MovingAverage { length } => Ok(moving_average(distance, z, length)),
        }
    }
}

/// The `--prefilter` text form: `high-pass:λ[:order]`, `low-pass:λ[:order]`,
/// `band-pass:λlong:λshort[:order]`, `moving-average:length` (m; order 2 unless given).
impl std::str::FromStr for Filter {
    type Err = FilterError;

    fn from_str(text: &str) -> Result<Filter, FilterError> {
        let mut parts = text.split(':').map(str::trim);
        let kind = parts.next().unwrap_or("");
        let numbers: Vec<f64> = parts
            .map(|p| {
                p.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .ok_or_else(|| FilterError::NotPositive {
                        number: p.to_string(),
                        text: text.to_string(),
                    })
            })
            .collect::<Result<_, _>>()?;
        let order_at = |i: usize| -> Result<usize, FilterError> {
            numbers
                .get(i)
                .map_or(Ok(2), |&o| order(o).map_err(FilterError::TextOrder))
        };
        let usage = || FilterError::Syntax(text.to_string());
        match (kind, numbers.len()) {
            ("high-pass", 1 | 2) => Ok(Filter::HighPass {
                wavelength: numbers[0],
                order: order_at(1)?,
            }),
            ("low-pass", 1 | 2) => Ok(Filter::LowPass {
                wavelength: numbers[0],
                order: order_at(1)?,
            }),
            ("band-pass", 2 | 3) => {
                // An inverted band is a misread form, answered with the usage.
                band(numbers[0], numbers[1]).map_err(|_| usage())?;
                Ok(Filter::BandPass {
                    long: numbers[0],
                    short: numbers[1],
                    order: order_at(2)?,
                })
            }
            ("moving-average", 1) => Ok(Filter::MovingAverage { length: numbers[0] }),
            _ => Err(usage()),
        }
    }
}

/// Centred moving average of a piecewise-linear profile: the exact mean over [x − L/2, x + L/2],
/// the window clipped to the profile at its ends. Zero phase at any spacing.
pub fn moving_average(distance: &[f64], z: &[f64], length: f64) -> Vec<f64> {
    let n = distance.len();
    // Cumulative integral at the samples (trapezoids are exact for linear segments).
    let mut cumulative = Vec::with_capacity(n);
    let mut acc = 0.0;
    cumulative.push(0.0);
    for i in 1..n {
        acc += 0.5 * (z[i] + z[i - 1]) * (distance[i] - distance[i - 1]);
        cumulative.push(acc);
    }
    let integral_to = |x: f64, hint: &mut usize| -> f64 {
        while *hint + 1 < n - 1 && distance[*hint + 1] <= x {
            *hint += 1;
        }
        while *hint > 0 && distance[*hint] > x {
            *hint -= 1;
        }
        let i = *hint;
        let h = distance[i + 1] - distance[i];
        let t = x - distance[i];
        let slope = (z[i + 1] - z[i]) / h;
        cumulative[i] + z[i] * t + 0.5 * slope * t * t
    };
    let (lo, hi) = (distance[0], distance[n - 1]);
    let (mut ia, mut ib) = (0, 0);
    distance
        .iter()
        .map(|&x| {
            let a = (x - 0.5 * length).max(lo);
            let b = (x + 0.5 * length).min(hi);
            (integral_to(b, &mut ib) - integral_to(a, &mut ia)) / (b - a)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::spec::RoadSpec;

    fn refusal(text: &str) -> String {
        text.parse::<Filter>().unwrap_err().to_string()
    }

    #[test]
    fn the_text_form_reads_every_kind_with_order_2_by_default() {
        assert_eq!(
            "band-pass:10:1:3".parse::<Filter>(),
            Ok(Filter::BandPass {
                long: 10.0,
                short: 1.0,
                order: 3
            })
        );
        assert_eq!(
            " high-pass : 5 ".parse::<Filter>(),
            Ok(Filter::HighPass {
                wavelength: 5.0,
                order: 2
            })
        );
        assert_eq!(
            "moving-average:0.25".parse::<Filter>(),
            Ok(Filter::MovingAverage { length: 0.25 })
        );
    }

    #[test]
    fn the_text_form_refuses_with_the_rule_broken() {
        assert_eq!(
            refusal("high-pass:10:9"),
            "filter order must be 1 to 8, got 9"
        );
        assert_eq!(
            refusal("low-pass:10:2.5"),
            "filter order must be 1 to 8, got 2.5"
        );
        assert_eq!(
            refusal("low-pass:-3"),
            "`-3` in `low-pass:-3` is not a positive number"
        );
        // An inverted band reads as a misread form.
        for text in ["band-pass:1:10", "notch:3", "moving-average:1:2"] {
            assert_eq!(
                refusal(text),
                format!(
                    "`{text}` is not a filter: use high-pass:λ[:order], low-pass:λ[:order], \
                     band-pass:λlong:λshort[:order] or moving-average:length"
                )
            );
        }
    }

    /// A road file's filters obey the same order and band rules, named by their keys.
    #[test]
    fn a_road_file_breaks_the_same_rules_at_its_keys() {
        let road = |filter: &str| {
            let text = format!(
                "[[layer]]\nkind = \"measured\"\nfile = \"p.csv\"\n[[layer.filters]]\n{filter}\n"
            );
            RoadSpec::from_toml(&text, "r.toml")
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            road("kind = \"high-pass\"\nwavelength = 10.0\norder = 9"),
            "r.toml: layer 1, key `filters.order`: must be 1 to 8, got 9"
        );
        assert_eq!(
            road("kind = \"band-pass\"\nlong_wavelength = 1.0\nshort_wavelength = 10.0\norder = 9"),
            "r.toml: layer 1, key `filters.short_wavelength`: must be shorter than long_wavelength"
        );
    }
}
