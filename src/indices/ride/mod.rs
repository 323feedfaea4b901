//! The RIDE model's indices along a road: the 7-DOF car driven over a measured lane (wheel paths
//! from the profile's columns, rear wheels a wheelbase behind, start in static equilibrium) gives
//! body vertical, roll, pitch and combined vertical acceleration, summarised per reporting
//! interval of the CG's position, beside the IRI of both wheel paths.
//!
//! The road is streamed: a reader thread parses and resamples the profile in blocks and runs the
//! IRI on them, one thread per vehicle/speed pair drives the exact analytic recurrence, and the
//! caller's thread writes each interval's row as soon as every consumer has finished it. Memory is
//! bounded by the block queue and the rear-wheel delay buffer, whatever the road's length.
//! Interval rules and the treatment of partial intervals are in `docs/indices.md`.

pub mod check;
pub mod plot;
pub mod runs;
pub mod stream;

use crate::error::InputError;
use crate::indices::comfort::{WeightingBank, WeightingCurve};
use crate::indices::interval::IntervalAccumulator;
use crate::indices::iri::{IriError, IriStream};
use crate::linear::{Discretisation, FusedStepper, LinearSystem, OutputMap};
use crate::road::behind_front_axle;
use crate::road::filter::{Filter, FilterError};
use crate::road::spec::{profile_of, Format};
use crate::vehicle::{Corner, Vehicle};
use std::path::{Path, PathBuf};
use stream::Row;

/// The four body accelerations the indices are built from, in column order.
pub(crate) const SIGNALS: [&str; 4] = ["heave_acc", "roll_acc", "pitch_acc", "combined_acc"];

/// ISO 2631-1 weighting of each signal: Wk for vertical, We for rotations.
const WEIGHTINGS: [WeightingCurve; 4] = [
    WeightingCurve::Wk,
    WeightingCurve::We,
    WeightingCurve::We,
    WeightingCurve::Wk,
];

/// Per-interval statistics of each signal, in column order after `start,end`.
pub const STATISTICS: [&str; 4] = ["rms", "max", "wrms", "vdv"];

/// Number of index values per pair and interval.
pub const N_INDICES: usize = SIGNALS.len() * STATISTICS.len();

/// One vehicle driven at one speed.
#[derive(Debug, Clone)]
pub struct Pair {
    /// Suffix of the pair's columns when a run drives several (`heave_acc_rms@sedan_80kmh`).
    pub label: String,
    /// The vehicle driven.
    pub vehicle: Vehicle,
    /// m/s.
    pub speed: f64,
}

impl Pair {
    /// A pair labelled `{stem}_{speed in km/h}kmh`, e.g. `sedan_80kmh` for `sedan.toml` at 80 km/h.
    pub fn new(stem: &str, vehicle: Vehicle, speed: f64) -> Pair {
        let kmh = (speed * 3.6 * 100.0).round() / 100.0;
        Pair {
            label: format!("{stem}_{kmh}kmh"),
            vehicle,
            speed,
        }
    }
}

/// Column names of the ride indices, in the order of [`RideInterval::values`] re-grouped by
/// statistic: every signal's RMS, then every maximum, weighted RMS and VDV.
pub(crate) fn index_names() -> Vec<String> {
    STATISTICS
        .iter()
        .flat_map(|t| SIGNALS.iter().map(move |s| format!("{s}_{t}")))
        .collect()
}

/// Position in [`RideInterval::values`] of the `n`-th name of [`index_names`].
pub(crate) fn value_of_name(n: usize) -> usize {
    let (t, s) = (n / SIGNALS.len(), n % SIGNALS.len());
    s * STATISTICS.len() + t
}

/// Settings shared by every pair of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Reporting interval along the road, m.
    pub interval: f64,
    /// Point of the combined vertical acceleration in vehicle axes (x forward, y left), m.
    pub point: [f64; 2],
    /// Slowest rate the car is stepped and the weighting filters are run at, Hz; they also
    /// always run above twice their band limit ([`Settings::steps_per_sample`]).
    pub min_rate: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            interval: 10.0,
            point: [0.0, 0.4],
            // The filters' own bound: a 0.1 m profile at 80 km/h (222 Hz) runs one step per
            // sample. docs/indices.md measures what a higher rate changes (≤ 0.25 % on the
            // weighted RMS, ≤ 1.3 % on the maxima at 222 Hz against 2.7 kHz).
            min_rate: filter_rate_bound(),
        }
    }
}

/// The rate the weighting filters must exceed, Hz (200: twice their 100 Hz band limit).
fn filter_rate_bound() -> f64 {
    WEIGHTINGS
        .iter()
        .map(|c| c.rate_bound())
        .fold(0.0, f64::max)
}

/// Settings or a profile the indices cannot be computed from. The settings are named as the
/// `ride` command's options, the one way they are given.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RideError {
    /// A profile or vehicle that cannot be read.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A `--min-rate` outside its domain.
    #[error("--min-rate {0}")]
    MinRate(crate::limits::LimitError),
    /// An `--interval` (m) that is not positive and finite.
    #[error("--interval must be positive and finite, got {0}")]
    Interval(f64),
    /// A `--spacing` (m) that is not positive and finite.
    #[error("--spacing must be positive and finite, got {0}")]
    Spacing(f64),
    /// A profile file with fewer than two rows.
    #[error("{}: the profile needs at least two rows", .0.display())]
    TooFewRows(PathBuf),
    /// A `--prefilter` the profile file cannot take.
    #[error("{}: --prefilter: {rule}", file.display())]
    Prefilter {
        /// The profile file.
        file: PathBuf,
        /// Why the filter cannot be applied.
        rule: FilterError,
    },
    /// No vehicle and speed to drive the profile with.
    #[error("no vehicle/speed pair to drive")]
    NoPairs,
    /// A source handed to [`run`] without rows; [`Source::open`] names the file instead.
    #[error("the profile has no rows")]
    NoRows,
    /// A source handed to [`run`] with one row.
    #[error("the profile needs at least two rows")]
    OneRow,
    /// A source's spacing (m) that is not positive and finite.
    #[error("spacing must be positive and finite, got {0}")]
    RunSpacing(f64),
    /// A profile spacing longer than a vehicle's wheelbase, which the rear-wheel ring cannot delay.
    #[error("profile spacing {spacing} m exceeds the wheelbase of {vehicle} ({wheelbase} m)")]
    SpacingOverWheelbase {
        /// The profile's spacing, m.
        spacing: f64,
        /// The vehicle's name.
        vehicle: String,
        /// Its wheelbase a + b, m.
        wheelbase: f64,
    },
    /// A rear-wheel delay whose ring of steps would exceed the sample limit.
    #[error("the rear-wheel delay of {vehicle} at a step of {step} m {rule}")]
    RearDelay {
        /// The vehicle's name.
        vehicle: String,
        /// The stepping distance, m.
        step: f64,
        /// The sample limit the ring breaks.
        rule: crate::limits::LimitError,
    },
    /// The ISO 2631-1 weighting filters at this sample rate.
    #[error(transparent)]
    Weighting(#[from] crate::indices::comfort::ComfortError),
    /// The reporting intervals' settings.
    #[error(transparent)]
    Accumulator(#[from] crate::indices::interval::IntervalError),
    /// The IRI's settings (its spacing and interval).
    #[error(transparent)]
    IriSettings(#[from] IriError),
    /// The IRI of a wheel path along the run.
    #[error("IRI")]
    Iri(#[source] IriError),
    /// What went wrong in one vehicle/speed pair, with the pair's label.
    #[error("pair `{label}`")]
    Pair {
        /// The pair's label (`vehicle@speed`).
        label: String,
        #[source]
        /// What went wrong in it.
        source: Box<RideError>,
    },
    /// The thread reading the profile ended in a panic.
    #[error("the profile reader panicked")]
    ReaderPanicked,
    /// Writing a finished row failed.
    #[error(transparent)]
    Write(std::io::Error),
    /// Traces handed to the check without a channel the indices need.
    #[error("the traces have no `{0}`")]
    NoChannel(String),
    /// Traces handed to the check with fewer than two samples.
    #[error("the traces need at least two samples")]
    ShortTraces,
    /// A checked stretch whose ends (m) are not finite and in order.
    #[error("--from {from} must be before --to {to}")]
    StretchOrder {
        /// Start of the stretch, m.
        from: f64,
        /// End of the stretch, m.
        to: f64,
    },
    /// A checked stretch reaching outside the profile.
    #[error(
        "the checked stretch [{from}, {to}) m must lie within the profile [{first}, {last}] m"
    )]
    StretchOutside {
        /// Start of the stretch, m.
        from: f64,
        /// End of the stretch, m.
        to: f64,
        /// The profile's first distance, m.
        first: f64,
        /// The profile's last distance, m.
        last: f64,
    },
    /// A checked stretch with fewer than two profile rows.
    #[error("the checked stretch holds fewer than two profile rows")]
    StretchRows,
    /// A checked stretch whose run would exceed the sample limit.
    #[error("the checked stretch, {duration} s at {dt} s, {rule}")]
    StretchSamples {
        /// The stretch's duration, s.
        duration: f64,
        /// The build's output step, s.
        dt: f64,
        /// The sample limit it breaks.
        rule: crate::limits::LimitError,
    },
    /// A build that failed on the checked stretch.
    #[error(transparent)]
    Build(#[from] crate::engine::BuildError),
}

impl RideError {
    /// Whether the message names its file already (a refused row of a profile is an
    /// [`InputError`], which does), so that a caller adds the profile's name to the others only.
    pub fn names_file(&self) -> bool {
        match self {
            RideError::Input(_) | RideError::TooFewRows(_) | RideError::Prefilter { .. } => true,
            RideError::Pair { source, .. } => source.names_file(),
            _ => false,
        }
    }
}

/// A resampling spacing, m: positive and finite when given.
pub(crate) fn check_spacing(spacing: Option<f64>) -> Result<(), RideError> {
    match spacing {
        Some(dx) if !(dx.is_finite() && dx > 0.0) => Err(RideError::Spacing(dx)),
        _ => Ok(()),
    }
}

impl Settings {
    /// The step rate within `crate::limits::STEP_RATE`, the interval positive and finite.
    pub fn check(&self) -> Result<(), RideError> {
        crate::limits::STEP_RATE
            .check(self.min_rate)
            .map_err(RideError::MinRate)?;
        if !(self.interval.is_finite() && self.interval > 0.0) {
            return Err(RideError::Interval(self.interval));
        }
        Ok(())
    }

    /// Steps per profile sample at `sample_rate` Hz: the fewest that reach `min_rate` and exceed
    /// twice the weightings' 100 Hz band limit, below which the filters cannot be built.
    /// Sub-stepping is exact, not an approximation: between samples the road is linear, and the
    /// first-order-hold recurrence is exact for a linear road.
    pub fn steps_per_sample(&self, sample_rate: f64) -> usize {
        let to_reach = (self.min_rate / sample_rate).ceil();
        let to_exceed = (filter_rate_bound() / sample_rate).floor() + 1.0;
        to_reach.max(to_exceed) as usize
    }
}

/// The indices of one pair over one interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideInterval {
    /// The interval's number, counted from the run's origin.
    pub index: i64,
    /// Where it starts, m along the profile.
    pub start: f64,
    /// Where it ends, m along the profile.
    pub end: f64,
    /// Whether the run covered its whole length.
    pub complete: bool,
    /// Time the CG spent in the interval, s: the weight of its mean squares in a longer average.
    pub duration: f64,
    /// `values[s * STATISTICS.len() + t]`: statistic t of signal s.
    pub values: [f64; N_INDICES],
}

/// Turns body accelerations, sample by sample, into interval indices: raw RMS and maximum, ISO
/// 2631-1 weighted RMS and VDV. The same indexer serves the streamed analytic run and the traces of
/// any build (the `--check-with` comparison), so both are indexed identically.
pub struct Indexer {
    point: [f64; 2],
    /// Checks nothing: a non-finite acceleration reaches the interval accumulator, raw and
    /// weighted, and is reported there.
    filters: WeightingBank,
    /// Raw signals, then weighted signals.
    intervals: IntervalAccumulator<8>,
    /// ∫a_w⁴ dt of each weighted signal over the open interval, the VDV's integral; kept here
    /// rather than as four more accumulator channels whose RMS, mean and maximum nobody reads.
    fourth: [f64; 4],
    dt: f64,
}

impl Indexer {
    /// An indexer of `settings` for samples at `sample_rate` Hz, its intervals counted from
    /// `origin` m.
    pub fn new(settings: &Settings, origin: f64, sample_rate: f64) -> Result<Indexer, RideError> {
        Ok(Indexer {
            point: settings.point,
            filters: WeightingBank::new(WEIGHTINGS, sample_rate)?,
            intervals: IntervalAccumulator::new(origin, settings.interval)?,
            fourth: [0.0; 4],
            dt: 1.0 / sample_rate,
        })
    }

    /// Body vertical acceleration at the chosen point: z̈ + y·φ̈ − x·θ̈ (positive roll lifts the
    /// left side, positive pitch lowers the nose).
    pub fn combined(&self, heave: f64, roll: f64, pitch: f64) -> f64 {
        heave + self.point[1] * roll - self.point[0] * pitch
    }

    /// One sample at CG position `x_cg`; returns the interval it closed. Intervals before the
    /// origin (the car rolling onto the profile) are dropped.
    #[inline]
    pub fn push(
        &mut self,
        x_cg: f64,
        heave: f64,
        roll: f64,
        pitch: f64,
    ) -> Result<Option<RideInterval>, RideError> {
        let raw = [heave, roll, pitch, self.combined(heave, roll, pitch)];
        let weighted = self.filters.push(raw);
        let values: [f64; 8] =
            std::array::from_fn(|i| if i < 4 { raw[i] } else { weighted[i - 4] });
        let fourth: [f64; 4] = std::array::from_fn(|i| {
            let w2 = weighted[i] * weighted[i];
            w2 * w2 * self.dt
        });
        let closed = self.intervals.push(x_cg, self.dt, &values)?;
        match closed {
            // This sample opened the next interval.
            Some(report) => {
                let done = std::mem::replace(&mut self.fourth, fourth);
                Ok(to_ride_interval(report, done))
            }
            None => {
                for (sum, v) in self.fourth.iter_mut().zip(fourth) {
                    *sum += v;
                }
                Ok(None)
            }
        }
    }

    /// Ends the run with the CG at `x_cg_end`; returns the last interval.
    pub fn finish(self, x_cg_end: f64) -> Result<Option<RideInterval>, RideError> {
        let fourth = self.fourth;
        Ok(self
            .intervals
            .finish(x_cg_end)?
            .and_then(|r| to_ride_interval(r, fourth))
            .map(|i| RideInterval {
                // A partial last interval ends where the CG stopped.
                end: i.end.min(x_cg_end),
                ..i
            }))
    }
}

fn to_ride_interval(
    report: crate::indices::interval::IntervalReport<8>,
    fourth: [f64; 4],
) -> Option<RideInterval> {
    if report.index < 0 {
        return None;
    }
    let mut values = [0.0; N_INDICES];
    for s in 0..4 {
        let (raw, weighted) = (report.channels[s], report.channels[4 + s]);
        let v = &mut values[s * 4..s * 4 + 4];
        v[0] = raw.rms;
        v[1] = raw.max_abs;
        v[2] = weighted.rms;
        v[3] = fourth[s].powf(0.25);
    }
    Some(RideInterval {
        index: report.index,
        start: report.start,
        end: report.end,
        complete: report.complete,
        duration: report.moments.duration,
        values,
    })
}

/// Rows per block handed from the reader to the consumers: large enough that the hand-over costs
/// nothing per sample, small enough that the queue stays a few megabytes.
const BLOCK: usize = 1 << 15;
/// Blocks each consumer may have queued before the reader waits.
const QUEUE: usize = 4;

type Block = std::sync::Arc<Vec<Row>>;

/// What the consumers report to the writer.
enum Message {
    Ride(usize, RideInterval),
    Iri(usize, crate::indices::iri::IriInterval),
    Failed(RideError),
}

/// Where the profile comes from.
pub enum Source {
    /// A CSV streamed from disk.
    Csv(stream::CsvRows),
    /// Rows already in memory (pre-filtered profiles, other formats).
    Rows(Vec<Row>),
}

impl Source {
    /// The profile as rows: a two-path or one-path CSV streamed from disk; anything else, or a
    /// profile to pre-filter or check (`in_memory`), loaded whole.
    pub fn open(
        path: &Path,
        columns: &stream::Columns,
        spacing: Option<f64>,
        prefilter: &[Filter],
        in_memory: bool,
    ) -> Result<Source, RideError> {
        let in_memory = in_memory || !prefilter.is_empty() || Format::of(path) != Format::Csv;
        if !in_memory {
            return Ok(Source::Csv(stream::CsvRows::open(path, columns)?));
        }
        let mut rows = if Format::of(path) == Format::Csv {
            let mut csv = stream::CsvRows::open(path, columns)?;
            let mut rows = Vec::new();
            while let Some(row) = csv.next_row()? {
                rows.push(row);
            }
            rows
        } else {
            let p = profile_of(path, None)?;
            (0..p.len())
                .map(|i| Row {
                    distance: p.distance[i],
                    left: p.left[i],
                    right: p.right[i],
                })
                .collect()
        };
        if rows.len() < 2 {
            return Err(RideError::TooFewRows(path.to_path_buf()));
        }
        let dx = spacing.unwrap_or(rows[1].distance - rows[0].distance);
        let mut uniform = stream::Uniform::new(dx);
        let mut grid = Vec::with_capacity(rows.len());
        for row in rows.drain(..) {
            uniform.push(row, &mut grid);
        }
        for filter in prefilter {
            let distance: Vec<f64> = grid.iter().map(|r| r.distance).collect();
            for side in 0..2 {
                let z: Vec<f64> = grid
                    .iter()
                    .map(|r| if side == 0 { r.left } else { r.right })
                    .collect();
                let filtered =
                    filter
                        .apply(&distance, &z, dx)
                        .map_err(|rule| RideError::Prefilter {
                            file: path.to_path_buf(),
                            rule,
                        })?;
                for (r, v) in grid.iter_mut().zip(filtered) {
                    if side == 0 {
                        r.left = v;
                    } else {
                        r.right = v;
                    }
                }
            }
        }
        Ok(Source::Rows(grid))
    }
}

/// The whole run's figures, for the command's summary line.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Rows written.
    pub intervals: usize,
    /// Profile samples read.
    pub samples: u64,
    pub(crate) first_distance: f64,
    pub(crate) last_distance: f64,
}

/// One output row: the ride indices of every pair and the IRI of both paths, for one interval.
#[derive(Debug, Clone, PartialEq)]
pub struct RideRow {
    /// Where the interval starts, m along the profile.
    pub start: f64,
    /// Where it ends, m along the profile.
    pub end: f64,
    /// Whether the profile covered its whole length.
    pub complete: bool,
    /// Each pair's indices, in the run's order; `None` where a pair has none for the interval.
    pub pairs: Vec<Option<RideInterval>>,
    /// IRI of the left and right paths, m/km; `None` when not computed for the interval.
    pub iri: [Option<f64>; 2],
}

impl RideRow {
    fn new(pairs: usize) -> RideRow {
        RideRow {
            start: f64::NAN,
            end: f64::NAN,
            complete: true,
            pairs: vec![None; pairs],
            iri: [None, None],
        }
    }

    fn is_full(&self) -> bool {
        self.pairs.iter().all(Option::is_some) && self.iri.iter().all(Option::is_some)
    }
}

/// Streams `source` through every pair and the IRI, calling `emit` with each finished row in
/// order of distance. `progress` is told how many bytes of the source have been read.
pub fn run(
    source: Source,
    spacing: Option<f64>,
    pairs: &[Pair],
    settings: &Settings,
    mut emit: impl FnMut(&RideRow) -> std::io::Result<()>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunSummary, RideError> {
    use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
    if pairs.is_empty() {
        return Err(RideError::NoPairs);
    }
    let (first, second, spacing, mut source) = open(source, spacing)?;
    let origin = first.distance;
    let consumers = pairs.len();
    let (report_tx, report_rx) = sync_channel::<Message>(1024);
    std::thread::scope(|scope| -> Result<RunSummary, RideError> {
        let mut block_txs: Vec<SyncSender<Block>> = Vec::with_capacity(consumers);
        let mut block_rxs: Vec<Receiver<Block>> = Vec::with_capacity(consumers);
        for _ in 0..consumers {
            let (tx, rx) = sync_channel::<Block>(QUEUE);
            block_txs.push(tx);
            block_rxs.push(rx);
        }
        let mut rxs = block_rxs.into_iter();
        for (p, pair) in pairs.iter().enumerate() {
            let (rx, tx) = (
                rxs.next().expect("one receiver per consumer"),
                report_tx.clone(),
            );
            scope.spawn(move || {
                let sink = |i: RideInterval| tx.send(Message::Ride(p, i)).is_ok();
                if let Err(e) = drive(pair, settings, first, spacing, rows(rx), sink) {
                    let _ = tx.send(Message::Failed(RideError::Pair {
                        label: pair.label.clone(),
                        source: Box::new(e),
                    }));
                }
            });
        }
        // The IRI runs in the reader's thread, on each block before it is handed on: it costs a
        // few percent of the reading, and a thread of its own would compete for the cores with
        // the pairs.
        let iri_tx = report_tx;
        let reader = scope.spawn(move || -> Result<(u64, f64), RideError> {
            let mut iri = IriPaths::new(settings, first, spacing)?;
            let mut uniform = stream::Uniform::new(spacing);
            let mut block = Vec::with_capacity(BLOCK);
            let mut samples = 0u64;
            let mut last = first.distance;
            // Blocks go round: one every consumer has finished is refilled rather than freed, so
            // the run allocates a fixed handful of blocks, however long the road.
            let mut sent: std::collections::VecDeque<Block> = Default::default();
            let mut send = |block: &mut Vec<Row>| -> Result<bool, RideError> {
                iri.push(block, &iri_tx).map_err(RideError::Iri)?;
                let reuse = match sent.front_mut().map(std::sync::Arc::get_mut) {
                    Some(Some(_)) => sent.pop_front(),
                    _ => None,
                };
                let fresh = match reuse.map(std::sync::Arc::try_unwrap) {
                    Some(Ok(mut v)) => {
                        v.clear();
                        v
                    }
                    _ => Vec::with_capacity(BLOCK),
                };
                let shared: Block = std::sync::Arc::new(std::mem::replace(block, fresh));
                sent.push_back(shared.clone());
                Ok(block_txs.iter().all(|tx| tx.send(shared.clone()).is_ok()))
            };
            uniform.push(first, &mut block);
            uniform.push(second, &mut block);
            while let Some(row) = source.next_row()? {
                uniform.push(row, &mut block);
                if block.len() >= BLOCK {
                    samples += block.len() as u64;
                    last = block[block.len() - 1].distance;
                    if !send(&mut block)? {
                        return Ok((samples, last));
                    }
                    progress(source.position());
                }
            }
            if !block.is_empty() {
                samples += block.len() as u64;
                last = block[block.len() - 1].distance;
                send(&mut block)?;
            }
            // The blocks' senders go before the IRI's last intervals are reported, so the pairs
            // finish while the IRI does.
            drop(block_txs);
            iri.finish(&iri_tx).map_err(RideError::Iri)?;
            progress(source.position());
            Ok((samples, last))
        });
        let mut pending: std::collections::BTreeMap<i64, RideRow> = Default::default();
        let mut written = 0usize;
        let mut failure = None;
        let mut next_index = 0i64;
        for message in report_rx {
            match message {
                Message::Failed(e) => {
                    failure = Some(e);
                    break;
                }
                Message::Ride(p, interval) => {
                    let row = pending
                        .entry(interval.index)
                        .or_insert_with(|| RideRow::new(pairs.len()));
                    row.start = interval.start;
                    row.end = if row.end.is_nan() {
                        interval.end
                    } else {
                        row.end.min(interval.end)
                    };
                    row.complete &= interval.complete;
                    row.pairs[p] = Some(interval);
                }
                Message::Iri(side, interval) => {
                    let index = ((interval.start - origin) / settings.interval).round() as i64;
                    let row = pending
                        .entry(index)
                        .or_insert_with(|| RideRow::new(pairs.len()));
                    row.iri[side] = Some(interval.iri);
                }
            }
            while let Some(entry) = pending.first_entry() {
                if *entry.key() != next_index || !entry.get().is_full() {
                    break;
                }
                emit(&entry.remove()).map_err(RideError::Write)?;
                written += 1;
                next_index += 1;
            }
        }
        let read = reader.join().map_err(|_| RideError::ReaderPanicked)?;
        // A bad row ends the stream early, which the consumers may report first as a short road:
        // the row is the cause.
        let (samples, last_distance) = read?;
        if let Some(e) = failure {
            return Err(e);
        }
        // What is left lacks a part only where the road ran out for it: the CG's last interval has
        // no IRI when the IRI's own intervals ended earlier, and IRI intervals past the CG's reach
        // have no ride indices. Rows with ride indices are written; the others are not rows.
        for (_, mut row) in pending {
            if row.pairs.iter().any(Option::is_some) {
                // A pair whose CG never reached this interval (a longer front overhang of the CG
                // than another pair's) leaves its cells empty, and the row is not complete.
                row.complete &= row.pairs.iter().all(Option::is_some);
                emit(&row).map_err(RideError::Write)?;
                written += 1;
            }
        }
        Ok(RunSummary {
            intervals: written,
            samples,
            first_distance: origin,
            last_distance,
        })
    })
}

/// The SI unit of the `n`-th index of [`index_names`]: its signal's acceleration unit, or for the
/// VDV (the fourth root of the time integral of a⁴) that unit times s^0.25.
pub(crate) fn index_unit(n: usize) -> &'static str {
    let (t, s) = (n / SIGNALS.len(), n % SIGNALS.len());
    let angular = SIGNALS[s] == "roll_acc" || SIGNALS[s] == "pitch_acc";
    match (STATISTICS[t] == "vdv", angular) {
        (false, false) => "m/s^2",
        (false, true) => "rad/s^2",
        (true, false) => "m/s^1.75",
        (true, true) => "rad/s^1.75",
    }
}

/// The header of `ride.csv`: `start,end,complete`, the indices of each pair (suffixed
/// `@label` when there are several), then `iri_left,iri_right,iri_mean`, each with its unit.
pub fn csv_header(pairs: &[Pair]) -> Vec<String> {
    use crate::channels::column_header;
    let mut header = vec![
        column_header("start", "m"),
        column_header("end", "m"),
        column_header("complete", ""),
    ];
    for pair in pairs {
        for (n, name) in index_names().into_iter().enumerate() {
            let name = if pairs.len() > 1 {
                format!("{name}@{}", pair.label)
            } else {
                name
            };
            header.push(column_header(&name, index_unit(n)));
        }
    }
    header.extend(["iri_left", "iri_right", "iri_mean"].map(|n| column_header(n, "m/km")));
    header
}

/// One row of `ride.csv`, cells in the order of [`csv_header`]; a value the row lacks is empty.
pub fn csv_record(row: &RideRow) -> Vec<String> {
    use crate::channels::format_number;
    let mut cells = vec![
        format_number(row.start),
        format_number(row.end),
        row.complete.to_string(),
    ];
    for pair in &row.pairs {
        for n in 0..N_INDICES {
            cells.push(pair.map_or(String::new(), |i| format_number(i.values[value_of_name(n)])));
        }
    }
    let iri = |v: Option<f64>| v.map_or(String::new(), format_number);
    cells.push(iri(row.iri[0]));
    cells.push(iri(row.iri[1]));
    cells.push(iri(match row.iri {
        [Some(l), Some(r)] => Some(0.5 * (l + r)),
        _ => None,
    }));
    cells
}

impl Source {
    fn next_row(&mut self) -> Result<Option<Row>, InputError> {
        match self {
            Source::Csv(rows) => Ok(rows.next_row()?),
            Source::Rows(rows) => Ok(rows.pop()),
        }
    }

    /// How far the source has been read, in units of [`Source::total`].
    fn position(&self) -> u64 {
        match self {
            Source::Csv(rows) => rows.position(),
            Source::Rows(rows) => rows.capacity().saturating_sub(rows.len()) as u64,
        }
    }

    /// Size of the source for a progress bar: bytes of a file, rows in memory.
    pub fn total(&self) -> u64 {
        match self {
            Source::Csv(rows) => rows.size(),
            Source::Rows(rows) => rows.capacity() as u64,
        }
    }
}

/// Reads the first two rows and settles the spacing: the given one, or the profile's first step.
fn open(source: Source, spacing: Option<f64>) -> Result<(Row, Row, f64, Source), RideError> {
    let mut source = match source {
        // Popped from the back: reverse once so rows come out in order.
        Source::Rows(mut rows) => {
            rows.reverse();
            Source::Rows(rows)
        }
        csv => csv,
    };
    let first = source.next_row()?.ok_or(RideError::NoRows)?;
    let second = source.next_row()?.ok_or(RideError::OneRow)?;
    let spacing = spacing.unwrap_or(second.distance - first.distance);
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(RideError::RunSpacing(spacing));
    }
    Ok((first, second, spacing, source))
}

/// Blocks from the reader as one stream of rows.
fn rows(rx: std::sync::mpsc::Receiver<Block>) -> impl Iterator<Item = Row> {
    rx.into_iter()
        .flat_map(|block| (0..block.len()).map(move |i| block[i]))
}

/// Drives one pair with the exact recurrence over `rows` (uniformly spaced at `spacing`, the first
/// being `first`) and hands each finished interval to `sink`, which returns false to stop.
///
/// The car takes [`Settings::steps_per_sample`] steps per sample. The rear
/// wheels see the front wheels' heights (a+b)/v later (the delay rule of
/// `crate::road::inputs::behind_front_axle`, in its streaming form): a ring of the front heights at every
/// step, interpolated linearly between the two steps the delay falls between, which is exact
/// because profile samples lie on the step grid. Before the profile starts they see its first
/// height (the road's rule in `road::Profile`).
pub fn drive(
    pair: &Pair,
    settings: &Settings,
    first: Row,
    spacing: f64,
    rows: impl Iterator<Item = Row>,
    sink: impl FnMut(RideInterval) -> bool,
) -> Result<(), RideError> {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU reports AVX2.
        return unsafe { drive_avx2(pair, settings, first, spacing, rows, sink) };
    }
    drive_with(pair, settings, first, spacing, rows, sink)
}

/// [`drive`] compiled for AVX2, so the weighting bank's four lanes and the accumulator's eight
/// channels take one or two vector operations. No multiply-add is fused (Rust never contracts
/// `a * b + c`), so both copies give the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn drive_avx2(
    pair: &Pair,
    settings: &Settings,
    first: Row,
    spacing: f64,
    rows: impl Iterator<Item = Row>,
    sink: impl FnMut(RideInterval) -> bool,
) -> Result<(), RideError> {
    drive_with(pair, settings, first, spacing, rows, sink)
}

#[inline(always)]
fn drive_with(
    pair: &Pair,
    settings: &Settings,
    first: Row,
    spacing: f64,
    rows: impl Iterator<Item = Row>,
    mut sink: impl FnMut(RideInterval) -> bool,
) -> Result<(), RideError> {
    let v = &pair.vehicle;
    let dt_sample = spacing / pair.speed;
    let substeps = settings.steps_per_sample(1.0 / dt_sample);
    let dt = dt_sample / substeps as f64;
    let step_length = spacing / substeps as f64;
    let system = LinearSystem::new(v);
    let disc = Discretisation::exact(&system.state_space, dt);
    let start = [first.left, first.right, first.left, first.right];
    let outputs = OutputMap::new(&system, &system.static_state(start));
    let acc = outputs.rows([
        crate::channels::HEAVE_ACC,
        crate::channels::ROLL_ACC,
        crate::channels::PITCH_ACC,
    ]);
    let mut stepper = FusedStepper::new(&system, &disc, &acc, start);
    let mut indexer = Indexer::new(settings, first.distance, 1.0 / dt)?;
    // Rear-wheel delay in steps (the road's rule, `road::behind_front_axle`): whole steps `lag`
    // plus the fraction `frac` of one more.
    let delay = behind_front_axle(v, Corner::RearLeft) / step_length;
    if delay < 1.0 {
        return Err(RideError::SpacingOverWheelbase {
            spacing,
            vehicle: v.name.clone(),
            wheelbase: v.wheelbase(),
        });
    }
    // The ring below holds the delay's steps: counted before it is allocated.
    let lag =
        crate::limits::sample_count(delay.floor(), crate::limits::MAX_SAMPLES).map_err(|rule| {
            RideError::RearDelay {
                vehicle: v.name.clone(),
                step: step_length,
                rule,
            }
        })?;
    let frac = delay - lag as f64;
    // Front heights of the last `lag + 1` steps and the current one; a power of two so the ring
    // index wraps with a mask.
    let ring_len = (lag + 2).next_power_of_two();
    let mask = ring_len - 1;
    let mut ring = vec![[first.left, first.right]; ring_len];
    let cg_behind = v.body.cg_to_front_axle;
    let inv_substeps = 1.0 / substeps as f64;
    let mut k: u64 = 0;
    let mut previous = first;
    for row in rows.skip(1) {
        for s in 1..=substeps {
            let f = s as f64 * inv_substeps;
            let front = [
                previous.left + f * (row.left - previous.left),
                previous.right + f * (row.right - previous.right),
            ];
            let head = (k as usize + 1) & mask;
            ring[head] = front;
            // The rear wheel is `delay` steps behind step k + 1: between the front's heights at
            // steps k + 1 − lag − 1 and k + 1 − lag. Ring slots not yet written hold the first
            // height, the road before the profile.
            let (late, early) = (
                ring[head.wrapping_sub(lag) & mask],
                ring[head.wrapping_sub(lag + 1) & mask],
            );
            let rear = [
                late[0] + frac * (early[0] - late[0]),
                late[1] + frac * (early[1] - late[1]),
            ];
            let next = [front[0], front[1], rear[0], rear[1]];
            // Advances the car and gives the outputs at the current instant with the road rate of
            // the step ahead (the right-hand rate, as `Road::slope` gives the other builds).
            let [h, r, p] = stepper.step(next);
            let x_cg = first.distance + k as f64 * step_length - cg_behind;
            if let Some(closed) = indexer.push(x_cg, h, r, p)? {
                if !sink(closed) {
                    return Ok(());
                }
            }
            k += 1;
        }
        previous = row;
    }
    let x_cg = first.distance + k as f64 * step_length - cg_behind;
    // The last instant has no step ahead: it is the end of the run, not a sample of it.
    if let Some(closed) = indexer.finish(x_cg)? {
        sink(closed);
    }
    Ok(())
}

/// The IRI of both wheel paths, one pass with the state carried across intervals.
struct IriPaths {
    streams: [IriStream; 2],
}

impl IriPaths {
    fn new(settings: &Settings, first: Row, spacing: f64) -> Result<IriPaths, IriError> {
        let stream = IriStream::new(first.distance, spacing, settings.interval)?;
        Ok(IriPaths {
            streams: [stream.clone(), stream],
        })
    }

    fn push(
        &mut self,
        block: &[Row],
        tx: &std::sync::mpsc::SyncSender<Message>,
    ) -> Result<(), IriError> {
        for (side, stream) in self.streams.iter_mut().enumerate() {
            let mut sink = |i| {
                let _ = tx.send(Message::Iri(side, i));
            };
            for row in block {
                stream.push(if side == 0 { row.left } else { row.right }, &mut sink)?;
            }
        }
        Ok(())
    }

    fn finish(self, tx: &std::sync::mpsc::SyncSender<Message>) -> Result<(), IriError> {
        for (side, stream) in self.streams.into_iter().enumerate() {
            stream.finish(&mut |i| {
                let _ = tx.send(Message::Iri(side, i));
            })?;
        }
        Ok(())
    }
}
