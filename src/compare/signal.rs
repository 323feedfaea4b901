//! One channel of a build as a signal, and the one rule for putting two builds on the same grid:
//! the candidate linearly interpolated onto the reference's samples over the span both cover,
//! never extrapolated. The metrics, the overlay plots and traces.csv all use it.

use crate::engine::BuildError;
use std::cmp::Ordering;

/// One channel of one build: `values[i]` sampled at `time[i]`.
#[derive(Debug, Clone, Copy)]
pub struct Signal<'a> {
    /// Sample times, s, strictly increasing.
    pub time: &'a [f64],
    /// Values in the channel's unit, one per time.
    pub values: &'a [f64],
}

/// One build's recorded output: its time grid and each channel's samples on it.
#[derive(Debug, Clone)]
pub struct Trace<'a> {
    /// Sample times, s, strictly increasing.
    pub time: &'a [f64],
    /// Each channel by name, its values on `time`.
    pub channels: Vec<(&'a str, &'a [f64])>,
}

impl<'a> Trace<'a> {
    /// The channel `channel` of this trace, if it has it.
    pub fn signal(&self, channel: &str) -> Option<Signal<'a>> {
        self.channels
            .iter()
            .find(|(name, _)| *name == channel)
            .map(|&(_, values)| Signal {
                time: self.time,
                values,
            })
    }
}

/// What running one build of a scenario produced: a trace, or the reason there is none (the
/// build failed to assemble, its solver diverged, ...).
#[derive(Debug, Clone)]
pub struct Build<'a> {
    /// The build's registry name.
    pub name: &'a str,
    /// Its trace, or why it has none.
    pub outcome: Result<Trace<'a>, BuildError>,
}

/// Why a channel could not be compared at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// Time and values of different lengths.
    #[error("{build}: {len_t} time samples but {len_v} values")]
    LengthMismatch {
        /// The series at fault: `reference`, `candidate` or a build's `time`.
        build: &'static str,
        /// Time samples.
        len_t: usize,
        /// Values.
        len_v: usize,
    },
    /// Fewer than two samples.
    #[error("{build}: needs at least 2 samples, has {len}")]
    TooShort {
        /// The series at fault: `reference`, `candidate` or a build's `time`.
        build: &'static str,
        /// Samples it has.
        len: usize,
    },
    /// A time that is not finite or does not increase.
    #[error("{build}: time is not finite and strictly increasing at sample {index}")]
    BadTime {
        /// The series at fault: `reference`, `candidate` or a build's `time`.
        build: &'static str,
        /// The first bad sample.
        index: usize,
    },
    /// The two builds share fewer than two reference samples of time.
    #[error("the builds' time spans do not overlap in at least 2 reference samples")]
    NoOverlap,
}
/// Linear interpolation of a sampled signal at `t`, clamped to its end values outside its span.
/// Returns the sample itself when `t` is a sample time.
pub(crate) fn interpolate(time: &[f64], values: &[f64], t: f64) -> f64 {
    between(time, values, time.partition_point(|&ti| ti < t), t)
}

/// Samples `signal` at every time of the ascending `grid` by linear interpolation, clamped to
/// its end values outside its span.
pub fn resample(signal: Signal, grid: &[f64]) -> Vec<f64> {
    let (time, values) = (signal.time, signal.values);
    let mut upper = 0;
    grid.iter()
        .map(|&t| {
            while upper < time.len() && time[upper] < t {
                upper += 1;
            }
            between(time, values, upper, t)
        })
        .collect()
}

/// The value at `t` given `upper`, the first sample index whose time is not before `t`.
fn between(time: &[f64], values: &[f64], upper: usize, t: f64) -> f64 {
    let n = time.len();
    if upper == 0 {
        return values[0];
    }
    if upper == n {
        return values[n - 1];
    }
    if time[upper] == t {
        return values[upper];
    }
    let (t0, t1) = (time[upper - 1], time[upper]);
    let (v0, v1) = (values[upper - 1], values[upper]);
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

/// Two signals on the reference's grid over the span both cover ([`compared_range`]).
pub(crate) struct Aligned<'a> {
    /// The reference sample times compared.
    pub grid: &'a [f64],
    /// Index range of `grid` in the reference.
    pub range: std::ops::Range<usize>,
    /// The reference's own samples there.
    pub reference: &'a [f64],
    /// The candidate interpolated there.
    pub candidate: Vec<f64>,
}

impl Aligned<'_> {
    /// The candidate on the reference grid, or `None` when the two overlap in fewer than 2
    /// reference samples.
    pub fn of<'a>(reference: Signal<'a>, candidate: Signal) -> Option<Aligned<'a>> {
        let range = compared_range(reference.time, candidate.time);
        if range.len() < 2 {
            return None;
        }
        let grid = &reference.time[range.clone()];
        Some(Aligned {
            grid,
            reference: &reference.values[range.clone()],
            candidate: resample(candidate, grid),
            range,
        })
    }

    /// Candidate − reference at every grid time.
    pub fn difference(&self) -> Vec<f64> {
        self.candidate
            .iter()
            .zip(self.reference)
            .map(|(c, r)| c - r)
            .collect()
    }
}

/// The median step of a time grid with at least 2 samples.
pub(crate) fn median_step(time: &[f64]) -> f64 {
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

pub(crate) fn check_time(build: &'static str, time: &[f64]) -> Result<(), CompareError> {
    if time.len() < 2 {
        return Err(CompareError::TooShort {
            build,
            len: time.len(),
        });
    }
    if let Some(index) = time.iter().position(|t| !t.is_finite()) {
        return Err(CompareError::BadTime { build, index });
    }
    if let Some(i) = time.windows(2).position(|w| w[1] <= w[0]) {
        return Err(CompareError::BadTime {
            build,
            index: i + 1,
        });
    }
    Ok(())
}

pub(crate) fn check_signal(build: &'static str, s: Signal) -> Result<(), CompareError> {
    if s.time.len() != s.values.len() {
        return Err(CompareError::LengthMismatch {
            build,
            len_t: s.time.len(),
            len_v: s.values.len(),
        });
    }
    check_time(build, s.time)
}

/// Index range of `time` within \[lo, hi\], widened by `eps` so that grids meant to be equal but
/// rounded differently keep their end samples.
fn index_range(time: &[f64], lo: f64, hi: f64, eps: f64) -> std::ops::Range<usize> {
    time.partition_point(|&t| t < lo - eps)..time.partition_point(|&t| t <= hi + eps)
}

/// Indices of the `reference` samples inside the span both grids cover (both ascending). The
/// span is widened by 1e-9 of its length so that grids meant to be equal but rounded differently
/// keep their end samples; the candidate is then clamped, not extrapolated, by at most that much.
pub(crate) fn compared_range(reference: &[f64], candidate: &[f64]) -> std::ops::Range<usize> {
    let (Some(&r0), Some(&r1), Some(&c0), Some(&c1)) = (
        reference.first(),
        reference.last(),
        candidate.first(),
        candidate.last(),
    ) else {
        return 0..0;
    };
    let (lo, hi) = (r0.max(c0), r1.min(c1));
    if hi.partial_cmp(&lo) != Some(Ordering::Greater) {
        return 0..0;
    }
    index_range(reference, lo, hi, 1e-9 * (hi - lo))
}

/// Non-finite samples of a channel: how many, and the time of the first.
pub(crate) fn non_finite(signal: Signal) -> Option<(usize, f64)> {
    let bad: Vec<usize> = (0..signal.values.len())
        .filter(|&i| !signal.values[i].is_finite())
        .collect();
    let first = *bad.first()?;
    Some((
        bad.len(),
        signal.time.get(first).copied().unwrap_or(f64::NAN),
    ))
}
