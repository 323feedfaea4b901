//! Reporting-interval accounting for ride indices along a road.
//!
//! An [`IntervalAccumulator`] is fed one sample at a time: the position of the
//! vehicle (its CG, or for IRI the profile station) along the road, the time
//! step the sample stands for, and a fixed-size set of channel values. It keeps,
//! per reporting interval and per channel, the duration-weighted mean square,
//! the RMS, the mean absolute value and the maximum absolute value, and hands
//! each interval back as soon as the run has moved past it.
//!
//! # Interval rules
//!
//! * Intervals are the half-open ranges `[origin + i·L, origin + (i+1)·L)` for
//!   every integer `i`, negative ones included: a run that starts before
//!   `origin` opens an interval that ends at `origin`.
//! * A sample belongs to the interval that contains its position. It contributes
//!   `value²·dt` and `|value|·dt` to that interval's sums and `dt` to its
//!   duration (rectangle rule: the sample stands for the time step that follows
//!   it). A step that straddles a boundary is not split between intervals.
//! * A position less than `BOUNDARY_TOLERANCE·L` below a boundary counts as on
//!   the boundary, so positions computed as `x0 + j·dx` land in the interval the
//!   exact arithmetic would put them in.
//! * An interval is emitted by the first push whose position lies beyond it, or
//!   by [`IntervalAccumulator::finish`] for the last one. Intervals that no sample
//!   falls into (jumped over by a step longer than `L`) are not emitted.
//! * [`IntervalReport::complete`] is true only if the run covered the whole
//!   interval: it entered it at or before its start (an earlier sample lies in an
//!   earlier interval, or the first sample of the run sits on the start) and left
//!   it (a later sample lies beyond it, or the end position given to `finish`
//!   reaches its end). The first and the last interval of a run are therefore
//!   typically partial; their statistics are still the correct duration-weighted
//!   values over the part that was driven, and `first_position`/`last_position`
//!   say which part that was.
//! * Positions must not decrease (the vehicle may stand still); time steps must
//!   be positive and finite; values must be finite.

use thiserror::Error;

/// Relative tolerance (in interval lengths) below a boundary within which a
/// position counts as on the boundary.
pub(crate) const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// Bad input to an [`IntervalAccumulator`]; `sample` is the 0-based index of
/// the offending push.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntervalError {
    /// An interval length that is not positive and finite.
    #[error("reporting interval length must be positive and finite, got {length} m")]
    InvalidLength {
        /// The length given, m.
        length: f64,
    },
    /// An interval origin that is not finite.
    #[error("interval origin must be finite, got {origin} m")]
    InvalidOrigin {
        /// The origin given, m.
        origin: f64,
    },
    /// A NaN or infinite position.
    #[error("sample {sample}: position {position} m is not finite")]
    NonFinitePosition {
        /// The push's index, from 0.
        sample: usize,
        /// The position given, m.
        position: f64,
    },
    #[error(
        "sample {sample}: position {position} m is behind the previous one ({previous} m); positions must not decrease"
    )]
    /// A position behind the previous one.
    PositionDecreased {
        /// The push's index, from 0.
        sample: usize,
        /// The position given, m.
        position: f64,
        /// The previous push's position, m.
        previous: f64,
    },
    /// A time step that is not positive and finite.
    #[error("sample {sample}: time step {dt} s must be positive and finite")]
    InvalidTimeStep {
        /// The push's index, from 0.
        sample: usize,
        /// The step given, s.
        dt: f64,
    },
    /// A NaN or infinite channel value.
    #[error("sample {sample}: value of channel {channel} is not finite ({value})")]
    NonFiniteValue {
        /// The push's index, from 0.
        sample: usize,
        /// The channel's index, from 0.
        channel: usize,
        /// The value given.
        value: f64,
    },
    /// A run end before the last pushed position.
    #[error("end position {end} m is before the last sample position {last} m")]
    EndBeforeLastSample {
        /// The end given, m.
        end: f64,
        /// The last pushed position, m.
        last: f64,
    },
}

/// Statistics of one channel over an interval (or a whole run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelStats {
    /// Duration-weighted mean of value².
    pub(crate) mean_square: f64,
    /// Square root of `mean_square`.
    pub rms: f64,
    /// Duration-weighted mean of |value|.
    pub(crate) mean_abs: f64,
    /// Largest |value| of any sample.
    pub max_abs: f64,
}

/// Running sums over a set of samples; the common core of intervals and totals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments<const N: usize> {
    /// Sum of the samples' time steps (s).
    pub duration: f64,
    /// Number of samples.
    pub samples: usize,
    sum_sq: [f64; N],
    sum_abs: [f64; N],
    max_abs: [f64; N],
}

impl<const N: usize> Default for Moments<N> {
    fn default() -> Self {
        Self {
            duration: 0.0,
            samples: 0,
            sum_sq: [0.0; N],
            sum_abs: [0.0; N],
            max_abs: [0.0; N],
        }
    }
}

impl<const N: usize> Moments<N> {
    #[inline]
    fn add(&mut self, dt: f64, values: &[f64; N]) {
        self.duration += dt;
        self.samples += 1;
        // Branch-free, so the channels go through in vector registers.
        for (c, &v) in values.iter().enumerate() {
            let a = v.abs();
            self.sum_sq[c] += v * v * dt;
            self.sum_abs[c] += a * dt;
            self.max_abs[c] = self.max_abs[c].max(a);
        }
    }

    /// Adds another set of samples' sums to these.
    fn merge(&mut self, other: &Self) {
        self.duration += other.duration;
        self.samples += other.samples;
        for c in 0..N {
            self.sum_sq[c] += other.sum_sq[c];
            self.sum_abs[c] += other.sum_abs[c];
            self.max_abs[c] = self.max_abs[c].max(other.max_abs[c]);
        }
    }

    /// Per-channel statistics; all zero if no sample was added.
    pub(crate) fn stats(&self) -> [ChannelStats; N] {
        std::array::from_fn(|c| {
            let (mean_square, mean_abs) = if self.duration > 0.0 {
                (
                    self.sum_sq[c] / self.duration,
                    self.sum_abs[c] / self.duration,
                )
            } else {
                (0.0, 0.0)
            };
            ChannelStats {
                mean_square,
                rms: mean_square.sqrt(),
                mean_abs,
                max_abs: self.max_abs[c],
            }
        })
    }
}

/// One finished reporting interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalReport<const N: usize> {
    /// Interval number `i` (0 is the interval starting at the origin).
    pub index: i64,
    /// Nominal start `origin + i·L` (m), inclusive.
    pub start: f64,
    /// Nominal end `origin + (i+1)·L` (m), exclusive.
    pub end: f64,
    /// Position of the first sample in the interval (m).
    pub(crate) first_position: f64,
    /// Position of the last sample in the interval (m).
    pub(crate) last_position: f64,
    /// Whether the run covered the interval from start to end (module docs).
    pub complete: bool,
    /// Duration and sample count of the interval.
    pub moments: Moments<N>,
    /// Per-channel statistics.
    pub channels: [ChannelStats; N],
}

#[derive(Debug, Clone, Copy)]
struct Open<const N: usize> {
    index: i64,
    first_position: f64,
    last_position: f64,
    entered_at_start: bool,
    /// Positions at or beyond this belong to a later interval.
    next_boundary: f64,
    moments: Moments<N>,
}

/// Streaming per-interval accumulator for `N` channels; see the module docs for
/// the interval rules.
#[derive(Debug, Clone)]
pub struct IntervalAccumulator<const N: usize> {
    origin: f64,
    length: f64,
    tolerance: f64,
    samples: usize,
    open: Option<Open<N>>,
    /// Sums over the closed intervals: the open one is added when it closes, so each sample is
    /// summed once.
    closed: Moments<N>,
}

impl<const N: usize> IntervalAccumulator<N> {
    /// Intervals of `length` metres counted from `origin`.
    pub fn new(origin: f64, length: f64) -> Result<Self, IntervalError> {
        if !(length.is_finite() && length > 0.0) {
            return Err(IntervalError::InvalidLength { length });
        }
        if !origin.is_finite() {
            return Err(IntervalError::InvalidOrigin { origin });
        }
        Ok(Self {
            origin,
            length,
            tolerance: BOUNDARY_TOLERANCE * length,
            samples: 0,
            open: None,
            closed: Moments::default(),
        })
    }

    /// Reporting interval length (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Sums over every sample pushed so far, across all intervals.
    pub fn total(&self) -> std::borrow::Cow<'_, Moments<N>> {
        match &self.open {
            Some(open) => {
                let mut total = self.closed;
                total.merge(&open.moments);
                std::borrow::Cow::Owned(total)
            }
            None => std::borrow::Cow::Borrowed(&self.closed),
        }
    }

    fn index_of(&self, position: f64) -> i64 {
        ((position - self.origin) / self.length + BOUNDARY_TOLERANCE).floor() as i64
    }

    fn boundary(&self, index: i64) -> f64 {
        self.origin + index as f64 * self.length
    }

    fn open_at(&self, position: f64, entered_at_start: bool) -> Open<N> {
        let index = self.index_of(position);
        let start = self.boundary(index);
        Open {
            index,
            first_position: position,
            last_position: position,
            entered_at_start: entered_at_start || position <= start + self.tolerance,
            next_boundary: self.boundary(index + 1) - self.tolerance,
            moments: Moments::default(),
        }
    }

    fn report(&self, open: &Open<N>, complete: bool) -> IntervalReport<N> {
        IntervalReport {
            index: open.index,
            start: self.boundary(open.index),
            end: self.boundary(open.index + 1),
            first_position: open.first_position,
            last_position: open.last_position,
            complete,
            moments: open.moments,
            channels: open.moments.stats(),
        }
    }

    /// Adds one sample; returns the interval it closed, if any.
    #[inline]
    pub fn push(
        &mut self,
        position: f64,
        dt: f64,
        values: &[f64; N],
    ) -> Result<Option<IntervalReport<N>>, IntervalError> {
        let sample = self.samples;
        if !position.is_finite() {
            return Err(IntervalError::NonFinitePosition { sample, position });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(IntervalError::InvalidTimeStep { sample, dt });
        }
        // v·0 is 0 for a finite v and NaN otherwise: one vector sum tests every channel, and
        // only a failing sample pays for finding which.
        if values.iter().map(|v| v * 0.0).sum::<f64>() != 0.0 {
            let channel = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(IntervalError::NonFiniteValue {
                sample,
                channel,
                value: values[channel],
            });
        }
        let mut closed = None;
        match &mut self.open {
            Some(open) if position < open.next_boundary => {
                if position < open.last_position {
                    return Err(IntervalError::PositionDecreased {
                        sample,
                        position,
                        previous: open.last_position,
                    });
                }
                open.last_position = position;
                open.moments.add(dt, values);
            }
            Some(open) => {
                let finished = *open;
                self.closed.merge(&finished.moments);
                closed = Some(self.report(&finished, finished.entered_at_start));
                let mut next = self.open_at(position, true);
                next.moments.add(dt, values);
                self.open = Some(next);
            }
            None => {
                let mut first = self.open_at(position, false);
                first.moments.add(dt, values);
                self.open = Some(first);
            }
        }
        self.samples += 1;
        Ok(closed)
    }

    /// Ends the run at `end_position` (m, not before the last sample) and
    /// returns the last interval, if any sample was pushed. It is complete if
    /// `end_position` reaches its nominal end.
    pub fn finish(self, end_position: f64) -> Result<Option<IntervalReport<N>>, IntervalError> {
        let Some(open) = self.open else {
            return Ok(None);
        };
        if end_position.is_nan() || end_position < open.last_position {
            return Err(IntervalError::EndBeforeLastSample {
                end: end_position,
                last: open.last_position,
            });
        }
        let complete = open.entered_at_start && end_position >= open.next_boundary;
        Ok(Some(self.report(&open, complete)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_configuration_and_samples() {
        assert!(IntervalAccumulator::<1>::new(0.0, 0.0).is_err());
        assert!(IntervalAccumulator::<1>::new(f64::NAN, 10.0).is_err());
        let mut acc = IntervalAccumulator::<2>::new(0.0, 10.0).unwrap();
        assert_eq!(
            acc.push(1.0, 0.0, &[0.0, 0.0]),
            Err(IntervalError::InvalidTimeStep { sample: 0, dt: 0.0 })
        );
        acc.push(1.0, 0.1, &[0.0, 0.0]).unwrap();
        assert!(matches!(
            acc.push(2.0, 0.1, &[0.0, f64::NAN]),
            Err(IntervalError::NonFiniteValue {
                sample: 1,
                channel: 1,
                ..
            })
        ));
        for infinite in [f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                acc.push(2.0, 0.1, &[infinite, -1.0]),
                Err(IntervalError::NonFiniteValue {
                    sample: 1,
                    channel: 0,
                    ..
                })
            ));
        }
        assert!(matches!(
            acc.push(0.5, 0.1, &[0.0, 0.0]),
            Err(IntervalError::PositionDecreased { sample: 1, .. })
        ));
    }

    /// (position, dt, values) of one pushed sample.
    type Sample = (f64, f64, [f64; 2]);

    /// Vehicle at varying speed from 3.5 m over 10 m intervals with two channels.
    fn drive() -> (Vec<IntervalReport<2>>, Vec<Sample>) {
        let mut acc = IntervalAccumulator::<2>::new(0.0, 10.0).unwrap();
        let mut samples = Vec::new();
        let mut reports = Vec::new();
        let (mut x, mut t) = (3.5, 0.0);
        while x < 47.0 {
            let dt = 0.01 + 0.005 * (t * 0.7_f64).sin().abs();
            let v = [(3.0 * t).sin() + 0.2, -2.0 * (1.3 * t).cos()];
            samples.push((x, dt, v));
            if let Some(r) = acc.push(x, dt, &v).unwrap() {
                reports.push(r);
            }
            x += dt * (12.0 + 4.0 * (0.5 * t).sin());
            t += dt;
        }
        reports.extend(acc.finish(x).unwrap());
        (reports, samples)
    }

    #[test]
    fn interval_mean_squares_recombine_to_the_whole_run() {
        let (reports, samples) = drive();
        let duration: f64 = samples.iter().map(|s| s.1).sum();
        for c in 0..2 {
            let run_ms = samples.iter().map(|s| s.2[c] * s.2[c] * s.1).sum::<f64>() / duration;
            let recombined = reports
                .iter()
                .map(|r| r.channels[c].mean_square * r.moments.duration)
                .sum::<f64>()
                / duration;
            assert!((recombined - run_ms).abs() <= 1e-12 * run_ms);
            let run_max = samples.iter().map(|s| s.2[c].abs()).fold(0.0, f64::max);
            let interval_max = reports
                .iter()
                .map(|r| r.channels[c].max_abs)
                .fold(0.0, f64::max);
            assert_eq!(run_max, interval_max);
        }
        let counted: usize = reports.iter().map(|r| r.moments.samples).sum();
        assert_eq!(counted, samples.len());
    }

    #[test]
    fn first_and_last_intervals_are_partial() {
        let (reports, samples) = drive();
        // Starts at 3.5 m, ends at 47 m or a little beyond: [0,10) … [40,50).
        assert_eq!(reports.len(), 5);
        for (i, r) in reports.iter().enumerate() {
            assert_eq!(r.index, i as i64);
            assert_eq!(r.start, 10.0 * i as f64);
            assert_eq!(r.end, 10.0 * (i + 1) as f64);
            assert!(r.first_position >= r.start && r.last_position < r.end);
            assert_eq!(r.complete, i != 0 && i != 4);
        }
        assert_eq!(reports[0].first_position, 3.5);
        assert_eq!(reports[4].last_position, samples.last().unwrap().0);
        // Statistics of each interval are those of exactly its own samples.
        for r in &reports {
            let own: Vec<_> = samples
                .iter()
                .filter(|s| s.0 >= r.start && s.0 < r.end)
                .collect();
            let d: f64 = own.iter().map(|s| s.1).sum();
            let ms = own.iter().map(|s| s.2[1] * s.2[1] * s.1).sum::<f64>() / d;
            let ma = own.iter().map(|s| s.2[1].abs() * s.1).sum::<f64>() / d;
            assert_eq!(r.moments.samples, own.len());
            assert!((r.moments.duration - d).abs() <= 1e-12 * d);
            assert!((r.channels[1].mean_square - ms).abs() <= 1e-12 * ms);
            assert!((r.channels[1].rms - ms.sqrt()).abs() <= 1e-12 * ms.sqrt());
            assert!((r.channels[1].mean_abs - ma).abs() <= 1e-12 * ma);
        }
    }

    #[test]
    fn boundaries_are_half_open() {
        let mut acc = IntervalAccumulator::<1>::new(-5.0, 10.0).unwrap();
        // -5 is the start of interval 0: entered at its start.
        assert_eq!(acc.push(-5.0, 1.0, &[1.0]).unwrap(), None);
        assert_eq!(acc.push(4.999_999, 1.0, &[3.0]).unwrap(), None);
        // 5.0 is the end of [-5, 5) and so the start of [5, 15).
        let first = acc.push(5.0, 1.0, &[-7.0]).unwrap().unwrap();
        assert_eq!((first.index, first.start, first.end), (0, -5.0, 5.0));
        assert!(first.complete);
        assert_eq!(first.moments.samples, 2);
        assert_eq!(first.channels[0].mean_square, 5.0);
        assert_eq!(first.channels[0].max_abs, 3.0);
        // A jump over [15, 25) closes [5, 15); the empty interval is not emitted.
        let second = acc.push(26.0, 2.0, &[1.0]).unwrap().unwrap();
        assert_eq!((second.index, second.channels[0].max_abs), (1, 7.0));
        assert_eq!(acc.total().samples, 4);
        assert_eq!(acc.total().duration, 5.0);
        let last = acc.finish(35.0).unwrap().unwrap();
        assert_eq!((last.index, last.start, last.end), (3, 25.0, 35.0));
        // The run ended exactly on the nominal end: complete.
        assert!(last.complete);
    }

    #[test]
    fn a_run_before_the_origin_opens_a_negative_interval() {
        let mut acc = IntervalAccumulator::<1>::new(100.0, 50.0).unwrap();
        acc.push(80.0, 1.0, &[2.0]).unwrap();
        let before = acc.push(100.0, 1.0, &[2.0]).unwrap().unwrap();
        assert_eq!((before.index, before.start, before.end), (-1, 50.0, 100.0));
        assert!(!before.complete);
        let last = acc.finish(120.0).unwrap().unwrap();
        assert!(!last.complete);
        assert_eq!(last.last_position, 100.0);
        let mut empty = IntervalAccumulator::<1>::new(0.0, 1.0).unwrap();
        assert_eq!(empty.finish(0.0).unwrap(), None);
        empty = IntervalAccumulator::<1>::new(0.0, 1.0).unwrap();
        empty.push(0.5, 1.0, &[0.0]).unwrap();
        assert!(empty.finish(0.4).is_err());
    }

    #[test]
    fn rounding_just_below_a_boundary_counts_as_on_it() {
        let mut acc = IntervalAccumulator::<1>::new(0.0, 0.3).unwrap();
        acc.push(0.0, 1.0, &[1.0]).unwrap();
        // A station computed as x0 + j·dx can come out a few ulps short of the
        // boundary it is meant to sit on; it must still open the next interval.
        let closed = acc.push(0.3 - 1e-15, 1.0, &[2.0]).unwrap().unwrap();
        assert_eq!(closed.index, 0);
        assert_eq!(closed.moments.samples, 1);
    }
}
