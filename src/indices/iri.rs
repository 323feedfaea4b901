//! International Roughness Index (IRI) of a longitudinal road profile.
//!
//! The IRI is the average rectified suspension velocity of the standard quarter
//! car ("golden car") driven over the profile at 80 km/h, divided by the speed:
//! `IRI = mean |ż_s − ż_u| / v`, in m/m, reported ×1000 as m/km (= mm/m).
//! Constants, start-up and smoothing follow World Bank Technical Paper 46
//! (Sayers, Gillespie, Paterson 1986, pp. 41–42) and ASTM E1926:
//!
//! * golden car per unit sprung mass: tyre stiffness `k1 = 653 s⁻²`,
//!   suspension stiffness `k2 = 63.3 s⁻²`, damping `c = 6.0 s⁻¹`,
//!   unsprung/sprung mass ratio `mu = 0.15`;
//! * the input is the profile slope, held constant over each sample step
//!   (the profile is linear between samples), and the state is advanced by the
//!   exact state-transition matrix for the step time `dx / v` (matrix
//!   exponential, so no integration error whatever the spacing);
//! * below 0.25 m spacing the profile is first smoothed by a moving average of
//!   `k = round(0.25 m / dx)` samples (E1926); the slope of the smoothed profile
//!   is `(y[j+k] − y[j]) / (k·dx)`, which is what is computed;
//! * start-up: body and wheel start moving with the profile slope over the first
//!   11 m, `(y(11 m) − y(0)) / 11 m`, with zero relative motion (TP46). With
//!   `n = round(11 m / dx)` the slope used is `(y[n] − y[0]) / (n·dx)`.
//!
//! # Streaming and intervals
//!
//! [`IriStream`] takes one elevation at a time at uniform spacing and keeps the
//! quarter-car state across reporting intervals, so the whole road is one pass
//! and memory is bounded by the 11 m start-up buffer. Intervals are half-open
//! `[x0 + i·L, x0 + (i+1)·L)` counted from the first station `x0`; step `j`
//! (from station `x_j` to `x_{j+1}`, or to `x_{j+k}` for the smoothed slope)
//! belongs to the interval containing `x_j`, as the per-section sums of E1926
//! do. Interval rules are those of [`crate::indices::interval`].
//!
//! Nothing is computed until the first 11 m have arrived (the start-up needs
//! `y(11 m)`); the intervals completed by then are emitted at once. A profile
//! shorter than 11 m has no IRI: [`IriStream::finish`] returns
//! [`IriError::ProfileTooShort`].
//!
//! The last step ends at station `x_{N−k}` for `N` samples: with smoothing the
//! final `(k−1)·dx` of the profile only feeds the look-ahead of the moving
//! average. The final interval is emitted by `finish`; if the last step does not
//! reach its nominal end it is reported with `complete = false` and its true end
//! (`x_{N−k}`) as `end`.

use crate::indices::interval::{IntervalAccumulator, IntervalError, IntervalReport};
use nalgebra::Matrix5;
use thiserror::Error;

/// Tyre stiffness per unit sprung mass, `k_t / m_s` (s⁻²), TP46 / E1926.
pub const K1: f64 = 653.0;
/// Suspension stiffness per unit sprung mass, `k_s / m_s` (s⁻²).
pub const K2: f64 = 63.3;
/// Suspension damping per unit sprung mass, `c_s / m_s` (s⁻¹).
pub const C: f64 = 6.0;
/// Unsprung to sprung mass ratio, `m_u / m_s`.
pub const MU: f64 = 0.15;
/// Simulated speed, 80 km/h, in m/s.
pub const SPEED: f64 = 80.0 / 3.6;
/// Base length of the E1926 moving average (m).
pub const BASE_LENGTH: f64 = 0.25;
/// Length of profile whose slope initialises the quarter car (m).
pub(crate) const STARTUP_LENGTH: f64 = 11.0;

/// A station may sit this fraction of a spacing off the uniform grid (decimal
/// rounding in files) before it counts as non-uniform spacing.
pub(crate) const STATION_TOLERANCE: f64 = 0.01;

/// The finest spacing the start-up buffer of [`STARTUP_LENGTH`] can hold within
/// [`crate::limits::MAX_SAMPLES`].
pub(crate) const MIN_SPACING: f64 = STARTUP_LENGTH / crate::limits::MAX_SAMPLES as f64;

/// Bad input to the IRI computation; `sample` is the 0-based profile sample.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IriError {
    #[error(
        "profile spacing must be at least {MIN_SPACING:e} m and at most {STARTUP_LENGTH} m, got {spacing} m"
    )]
    /// A spacing outside the range the IRI filter accepts.
    InvalidSpacing {
        /// The spacing given, m.
        spacing: f64,
    },
    /// A NaN or infinite elevation.
    #[error("sample {sample} at station {station} m: elevation {elevation} is not finite")]
    NonFiniteElevation {
        /// The profile sample's index, from 0.
        sample: usize,
        /// Its station, m.
        station: f64,
        /// The elevation given, m.
        elevation: f64,
    },
    #[error(
        "sample {sample}: station {station} m is off the uniform {spacing} m grid (expected {expected} m)"
    )]
    /// A station off the uniform grid origin + k·spacing.
    NonUniformSpacing {
        /// The profile sample's index, from 0.
        sample: usize,
        /// Its station, m.
        station: f64,
        /// Where the grid puts it, m.
        expected: f64,
        /// The grid's spacing, m.
        spacing: f64,
    },
    #[error(
        "profile is {length} m long ({samples} samples); the IRI start-up needs the first {required} m"
    )]
    /// A profile no longer than the IRI start-up length.
    ProfileTooShort {
        /// Samples in the profile.
        samples: usize,
        /// Its length, m.
        length: f64,
        /// The start-up length it needs, m.
        required: f64,
    },
    /// Station and elevation lists of different lengths.
    #[error("{stations} stations but {elevations} elevations")]
    LengthMismatch {
        /// Stations given.
        stations: usize,
        /// Elevations given.
        elevations: usize,
    },
    /// Bad input to the reporting intervals.
    #[error(transparent)]
    Interval(#[from] IntervalError),
}

/// IRI over one reporting interval (or, from [`IriStream::finish`], the whole
/// profile).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IriInterval {
    /// Start station (m), inclusive.
    pub start: f64,
    /// End station (m), exclusive: the nominal end, or the end of the last step
    /// for an incomplete final interval.
    pub end: f64,
    /// IRI (m/km).
    pub iri: f64,
    /// Number of profile steps averaged.
    pub steps: usize,
    /// False for a final interval the profile does not cover to its nominal end.
    pub complete: bool,
}

/// Exact discrete golden car for one step of `dx` at 80 km/h: state
/// `[z_s, ż_s, z_u, ż_u]` in slope units, `x ← Φ·x + Γ·slope`.
fn golden_car_transition(dx: f64) -> ([[f64; 4]; 4], [f64; 4]) {
    let dt = dx / SPEED;
    // exp([[A, B], [0, 0]]·dt) = [[Φ, Γ], [0, 1]] gives the zero-order-hold input
    // matrix Γ = ∫ e^{Aτ} dτ · B without inverting A.
    #[rustfmt::skip]
    let m = Matrix5::new(
        0.0,      1.0,     0.0,              0.0,      0.0,
        -K2,      -C,      K2,               C,        0.0,
        0.0,      0.0,     0.0,              1.0,      0.0,
        K2 / MU,  C / MU,  -(K1 + K2) / MU,  -C / MU,  K1 / MU,
        0.0,      0.0,     0.0,              0.0,      0.0,
    ) * dt;
    let e = m.exp();
    let phi = std::array::from_fn(|r| std::array::from_fn(|c| e[(r, c)]));
    let gamma = std::array::from_fn(|r| e[(r, 4)]);
    (phi, gamma)
}

/// Streaming IRI over a uniformly spaced profile; see the module docs.
#[derive(Debug, Clone)]
pub struct IriStream {
    origin: f64,
    spacing: f64,
    /// Moving-average length `k` in samples (1: no smoothing).
    base: usize,
    inv_base_length: f64,
    /// Sample index of the 11 m start-up station.
    startup: usize,
    pushed: usize,
    steps: usize,
    phi: [[f64; 4]; 4],
    gamma: [f64; 4],
    state: [f64; 4],
    /// The first `startup + 1` samples, until the start-up has run.
    pending: Vec<f64>,
    /// The last `base` samples once running; `ring[head]` is the oldest.
    ring: Vec<f64>,
    head: usize,
    intervals: IntervalAccumulator<1>,
}

impl IriStream {
    /// Profile starting at station `first_station` (m) with samples every
    /// `spacing` m, reported over intervals of `interval_length` m.
    pub fn new(first_station: f64, spacing: f64, interval_length: f64) -> Result<Self, IriError> {
        // At least the spacing that keeps the start-up buffer within the sample limit.
        if !(spacing >= MIN_SPACING && spacing <= STARTUP_LENGTH) {
            return Err(IriError::InvalidSpacing { spacing });
        }
        let intervals = IntervalAccumulator::new(first_station, interval_length)?;
        let base = ((BASE_LENGTH / spacing).round() as usize).max(1);
        let startup = ((STARTUP_LENGTH / spacing).round() as usize).max(base);
        let (phi, gamma) = golden_car_transition(spacing);
        Ok(Self {
            origin: first_station,
            spacing,
            base,
            inv_base_length: 1.0 / (base as f64 * spacing),
            startup,
            pushed: 0,
            steps: 0,
            phi,
            gamma,
            state: [0.0; 4],
            pending: Vec::with_capacity(startup + 1),
            ring: Vec::new(),
            head: 0,
            intervals,
        })
    }

    /// Sample spacing (m).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Moving-average length in samples (1 when the spacing is 0.25 m or more).
    pub fn moving_average_samples(&self) -> usize {
        self.base
    }

    /// Station of the next sample to push (m).
    pub(crate) fn next_station(&self) -> f64 {
        self.origin + self.pushed as f64 * self.spacing
    }

    /// Adds the next elevation (m); completed intervals go to `sink`.
    #[inline]
    pub fn push<F: FnMut(IriInterval)>(
        &mut self,
        elevation: f64,
        sink: &mut F,
    ) -> Result<(), IriError> {
        if !elevation.is_finite() {
            return Err(IriError::NonFiniteElevation {
                sample: self.pushed,
                station: self.next_station(),
                elevation,
            });
        }
        self.pushed += 1;
        if self.ring.is_empty() {
            self.pending.push(elevation);
            if self.pending.len() > self.startup {
                self.start(sink)?;
            }
            return Ok(());
        }
        let oldest = std::mem::replace(&mut self.ring[self.head], elevation);
        self.head += 1;
        if self.head == self.base {
            self.head = 0;
        }
        self.advance((elevation - oldest) * self.inv_base_length, sink)
    }

    /// Like [`push`](Self::push), checking that `station` (m) is the next point
    /// of the uniform grid to within `STATION_TOLERANCE` of a spacing.
    pub fn push_at<F: FnMut(IriInterval)>(
        &mut self,
        station: f64,
        elevation: f64,
        sink: &mut F,
    ) -> Result<(), IriError> {
        let expected = self.next_station();
        let off = (station - expected).abs();
        if off.is_nan() || off > STATION_TOLERANCE * self.spacing {
            return Err(IriError::NonUniformSpacing {
                sample: self.pushed,
                station,
                expected,
                spacing: self.spacing,
            });
        }
        self.push(elevation, sink)
    }

    /// Start-up once `y(11 m)` is known: set the initial state and run the
    /// buffered steps.
    fn start<F: FnMut(IriInterval)>(&mut self, sink: &mut F) -> Result<(), IriError> {
        let pending = std::mem::take(&mut self.pending);
        let n = self.startup;
        let slope0 = (pending[n] - pending[0]) / (n as f64 * self.spacing);
        self.state = [slope0, 0.0, slope0, 0.0];
        let k = self.base;
        for j in 0..=n - k {
            self.advance((pending[j + k] - pending[j]) * self.inv_base_length, sink)?;
        }
        self.ring = pending[n + 1 - k..].to_vec();
        self.head = 0;
        Ok(())
    }

    #[inline(always)]
    fn advance<F: FnMut(IriInterval)>(&mut self, slope: f64, sink: &mut F) -> Result<(), IriError> {
        let x = self.state;
        let p = &self.phi;
        let g = &self.gamma;
        let next: [f64; 4] = std::array::from_fn(|r| {
            p[r][0] * x[0] + p[r][1] * x[1] + p[r][2] * x[2] + p[r][3] * x[3] + g[r] * slope
        });
        self.state = next;
        // Sprung minus unsprung slope is relative velocity / v; ×1000 for m/km.
        let rectified = 1000.0 * (next[0] - next[2]).abs();
        let station = self.origin + self.steps as f64 * self.spacing;
        self.steps += 1;
        if let Some(report) = self.intervals.push(station, self.spacing, &[rectified])? {
            sink(to_iri(&report, self.spacing));
        }
        Ok(())
    }

    /// Ends the profile: emits the final interval to `sink` and returns the IRI
    /// of the whole profile (first station to the end of the last step, with
    /// `complete = true`).
    pub fn finish<F: FnMut(IriInterval)>(self, sink: &mut F) -> Result<IriInterval, IriError> {
        if self.ring.is_empty() {
            return Err(IriError::ProfileTooShort {
                samples: self.pushed,
                length: self.pushed.saturating_sub(1) as f64 * self.spacing,
                required: self.startup as f64 * self.spacing,
            });
        }
        let end = self.origin + self.steps as f64 * self.spacing;
        let total = *self.intervals.total();
        let overall = IriInterval {
            start: self.origin,
            end,
            iri: total.stats()[0].mean_abs,
            steps: total.samples,
            complete: true,
        };
        let spacing = self.spacing;
        if let Some(report) = self.intervals.finish(end)? {
            sink(to_iri(&report, spacing));
        }
        Ok(overall)
    }
}

/// An interval report of the rectified relative slope as an IRI interval; an
/// incomplete (final) interval ends where its last step of `spacing` ends.
fn to_iri(report: &IntervalReport<1>, spacing: f64) -> IriInterval {
    IriInterval {
        start: report.start,
        end: if report.complete {
            report.end
        } else {
            report.last_position + spacing
        },
        iri: report.channels[0].mean_abs,
        steps: report.moments.samples,
        complete: report.complete,
    }
}

/// IRI per interval and overall for a whole profile in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct IriProfile {
    /// IRI of each reporting interval, in order along the profile.
    pub intervals: Vec<IriInterval>,
    /// IRI over the whole profile.
    pub overall: IriInterval,
}

/// IRI of a profile given as stations (m, uniformly spaced, increasing) and
/// elevations (m), over intervals of `interval_length` m from the first station.
pub fn iri_profile(
    stations: &[f64],
    elevations: &[f64],
    interval_length: f64,
) -> Result<IriProfile, IriError> {
    if stations.len() != elevations.len() {
        return Err(IriError::LengthMismatch {
            stations: stations.len(),
            elevations: elevations.len(),
        });
    }
    let n = stations.len();
    if n < 2 {
        return Err(IriError::ProfileTooShort {
            samples: n,
            length: 0.0,
            required: STARTUP_LENGTH,
        });
    }
    // Step by step against the median step first, so a gap is reported at the
    // sample where it is, whatever else the profile holds.
    let mut steps: Vec<f64> = stations.windows(2).map(|p| p[1] - p[0]).collect();
    let middle = steps.len() / 2;
    let typical = *steps.select_nth_unstable_by(middle, f64::total_cmp).1;
    for (j, pair) in stations.windows(2).enumerate() {
        let off = (pair[1] - pair[0] - typical).abs();
        if off.is_nan() || off > STATION_TOLERANCE * typical {
            return Err(IriError::NonUniformSpacing {
                sample: j + 1,
                station: pair[1],
                expected: pair[0] + typical,
                spacing: typical,
            });
        }
    }
    // The stream then holds every station to the grid of the end-to-end mean
    // spacing (immune to per-station decimal rounding), which catches drift.
    let spacing = (stations[n - 1] - stations[0]) / (n - 1) as f64;
    let mut stream = IriStream::new(stations[0], spacing, interval_length)?;
    let mut intervals = Vec::new();
    let mut sink = |i: IriInterval| intervals.push(i);
    for (&x, &y) in stations.iter().zip(elevations) {
        stream.push_at(x, y, &mut sink)?;
    }
    let overall = stream.finish(&mut sink)?;
    Ok(IriProfile { intervals, overall })
}
