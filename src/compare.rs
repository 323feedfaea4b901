//! Agreement metrics between two builds' traces of the same channel, and the verdicts built from
//! them. The reference is the first build, the candidate the second; the candidate is linearly
//! interpolated onto the reference grid over the span both builds cover. Reference samples
//! outside that common span are not compared (never extrapolated); the verdict records the span
//! and warns when it is shorter than either build's own. The metric definitions and the reasoning
//! behind every default tolerance are in docs/metrics.md.

use crate::warning::BuildWarning;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::{BTreeMap, VecDeque};
use std::fmt;

/// Relative amplitude error budget of the multibody build that is not due to its substep:
/// linearisation of the analytic model, output interpolation, constraint softness.
pub const EPSILON_BASE: f64 = 0.03;
/// Slowest-decaying mode frequency that a channel can be dominated by: wheel hop, 12 Hz.
pub const OMEGA_MAX: f64 = 2.0 * std::f64::consts::PI * 12.0;
/// Lightest modal damping ratio of a passenger car's body and wheel-hop modes.
pub const ZETA_MIN: f64 = 0.25;
/// The compared span may be this much shorter than a build's span before a warning is raised.
const SPAN_WARNING_FRACTION: f64 = 0.99;
/// Default half-width of the cross-correlation lag search: half a wheel-hop period at 12 Hz, so
/// the search cannot jump to a neighbouring wheel-hop cycle.
const DEFAULT_LAG_WINDOW: f64 = 0.04;

/// One channel of one build: `values[i]` sampled at `time[i]`.
#[derive(Debug, Clone, Copy)]
pub struct Signal<'a> {
    pub time: &'a [f64],
    pub values: &'a [f64],
}

/// One build's recorded output: its time grid and each channel's samples on it.
#[derive(Debug, Clone)]
pub struct Trace<'a> {
    pub time: &'a [f64],
    pub channels: Vec<(&'a str, &'a [f64])>,
}

impl<'a> Trace<'a> {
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
    pub name: &'a str,
    pub outcome: Result<Trace<'a>, String>,
}

/// Tolerances for one channel, every field optional; the defaults and their reasoning are in
/// docs/metrics.md and [`Tolerances::resolve`]. In TOML, `[all]` sets fields for every channel and
/// `[channels.roll]` for one (nested under whatever table holds the tolerances).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelTolerances {
    /// Absolute floor in channel units for the NRMSE normaliser, the peak-error normaliser and the
    /// tube's absolute half-height. A reference whose range stays within it is a zero channel
    /// (zero by symmetry, say), judged only by the candidate staying within it too.
    pub floor: Option<f64>,
    /// Largest NRMSE (RMSE over the reference range).
    pub nrmse: Option<f64>,
    /// Largest absolute error in channel units.
    pub max_abs_error: Option<f64>,
    /// Largest error at the reference peak, relative to the peak magnitude.
    pub peak_error: Option<f64>,
    /// Largest |peak time shift| in seconds.
    pub peak_time_shift: Option<f64>,
    /// Smallest Pearson correlation.
    pub correlation: Option<f64>,
    /// Largest |cross-correlation lag| in seconds.
    pub lag: Option<f64>,
    /// Half-width of the lag search in seconds.
    pub lag_window: Option<f64>,
    /// Tube half-height relative to the reference range.
    pub tube_rel: Option<f64>,
    /// Tube half-height added in channel units.
    pub tube_abs: Option<f64>,
    /// Tube widening in time, seconds each side.
    pub tube_slack: Option<f64>,
    /// Largest fraction of candidate samples outside the tube.
    pub tube_max_outside: Option<f64>,
}

/// Tolerances of a comparison: `all` applies to every channel, `channels` overrides field by
/// field for a named channel.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    #[serde(default)]
    pub all: ChannelTolerances,
    #[serde(default)]
    pub channels: BTreeMap<String, ChannelTolerances>,
}

/// A tolerance that cannot be used, named by its path in the tolerance table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToleranceError {
    #[error("tolerances.{field}: {rule}, got {value}")]
    Invalid {
        field: String,
        rule: &'static str,
        value: f64,
    },
    #[error("tolerances.channels.{0}: no such channel in this comparison")]
    UnknownChannel(String),
}

impl ChannelTolerances {
    fn check(&self, path: &str) -> Result<(), ToleranceError> {
        let non_negative = [
            ("floor", self.floor),
            ("nrmse", self.nrmse),
            ("max_abs_error", self.max_abs_error),
            ("peak_error", self.peak_error),
            ("peak_time_shift", self.peak_time_shift),
            ("lag", self.lag),
            ("tube_rel", self.tube_rel),
            ("tube_abs", self.tube_abs),
            ("tube_slack", self.tube_slack),
        ];
        let invalid = |name: &str, rule, value| ToleranceError::Invalid {
            field: format!("{path}.{name}"),
            rule,
            value,
        };
        for (name, value) in non_negative {
            if let Some(v) = value {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(invalid(name, "must be finite and >= 0", v));
                }
            }
        }
        if let Some(v) = self.lag_window {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid("lag_window", "must be finite and > 0", v));
            }
        }
        if let Some(v) = self.correlation {
            if !(-1.0..=1.0).contains(&v) {
                return Err(invalid("correlation", "must lie in [-1, 1]", v));
            }
        }
        if let Some(v) = self.tube_max_outside {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid("tube_max_outside", "must lie in [0, 1]", v));
            }
        }
        Ok(())
    }

    /// Fields set here win over those of `base`.
    fn over(&self, base: &ChannelTolerances) -> ChannelTolerances {
        ChannelTolerances {
            floor: self.floor.or(base.floor),
            nrmse: self.nrmse.or(base.nrmse),
            max_abs_error: self.max_abs_error.or(base.max_abs_error),
            peak_error: self.peak_error.or(base.peak_error),
            peak_time_shift: self.peak_time_shift.or(base.peak_time_shift),
            correlation: self.correlation.or(base.correlation),
            lag: self.lag.or(base.lag),
            lag_window: self.lag_window.or(base.lag_window),
            tube_rel: self.tube_rel.or(base.tube_rel),
            tube_abs: self.tube_abs.or(base.tube_abs),
            tube_slack: self.tube_slack.or(base.tube_slack),
            tube_max_outside: self.tube_max_outside.or(base.tube_max_outside),
        }
    }
}

impl Tolerances {
    /// Checks every value and that every overridden channel is one of `channels`.
    pub fn check(&self, channels: &[&str]) -> Result<(), ToleranceError> {
        self.all.check("all")?;
        for (name, tol) in &self.channels {
            if !channels.contains(&name.as_str()) {
                return Err(ToleranceError::UnknownChannel(name.clone()));
            }
            tol.check(&format!("channels.{name}"))?;
        }
        Ok(())
    }

    /// The limits for `channel` given the multibody substep `h_sub` (0 when neither build has
    /// one) and the reference output step `dt_out`, both in seconds.
    pub fn resolve(&self, channel: &str, h_sub: f64, dt_out: f64) -> Limits {
        let tol = match self.channels.get(channel) {
            Some(own) => own.over(&self.all),
            None => self.all.clone(),
        };
        let epsilon = error_budget(h_sub);
        let floor = tol.floor.unwrap_or_else(|| default_floor(channel));
        let lag = tol.lag.unwrap_or(dt_out + h_sub / (2.0 * ZETA_MIN));
        Limits {
            floor,
            nrmse: Some(
                tol.nrmse
                    .unwrap_or(epsilon / (2.0 * std::f64::consts::SQRT_2)),
            ),
            max_abs_error: tol.max_abs_error,
            peak_error: Some(tol.peak_error.unwrap_or(epsilon)),
            peak_time_shift: tol.peak_time_shift,
            correlation: Some(tol.correlation.unwrap_or(1.0 - epsilon * epsilon / 2.0)),
            lag: Some(lag),
            lag_window: tol.lag_window.unwrap_or(DEFAULT_LAG_WINDOW.max(4.0 * lag)),
            tube_rel: tol.tube_rel.unwrap_or(epsilon / 2.0),
            tube_abs: tol.tube_abs.unwrap_or(floor),
            tube_slack: tol.tube_slack.unwrap_or(dt_out),
            tube_max_outside: Some(tol.tube_max_outside.unwrap_or(0.0)),
        }
    }
}

/// Relative amplitude error the multibody build may show at substep `h_sub`: the substep adds a
/// numerical damping ratio of about ω·h_sub/2, which changes a mode's response by at most
/// Δζ/ζ relative (worst at resonance). Derivation in docs/metrics.md.
pub fn error_budget(h_sub: f64) -> f64 {
    EPSILON_BASE + OMEGA_MAX / (2.0 * ZETA_MIN) * h_sub
}

/// Default absolute floor for a channel, chosen by the quantity its name denotes (the project's
/// channel naming convention). The floor is about a thousandth of the response to a 10 mm road
/// input, so it only matters for channels that are zero by symmetry.
pub fn default_floor(channel: &str) -> f64 {
    let quantity = channel.split('_').next().unwrap_or(channel);
    let is_acc = channel.ends_with("_acc");
    match (quantity, is_acc) {
        // m and rad: a 10 mm input moves the body ~10 mm and rolls it ~7 mrad on a 1.5 m track.
        ("heave" | "wheel" | "susp" | "roll" | "pitch", false) => 1e-5,
        // m/s² and rad/s²: a 10 mm bump at road speed accelerates the body by ~1 m/s².
        ("heave" | "roll" | "pitch", true) => 1e-3,
        // N: a 10 mm tyre deflection changes the load by ~2 kN.
        ("tyre", false) => 1.0,
        // Unknown quantity: only guards the division.
        _ => 1e-12,
    }
}

/// The resolved limits of one channel; `None` is a check that is not made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    pub floor: f64,
    pub nrmse: Option<f64>,
    pub max_abs_error: Option<f64>,
    pub peak_error: Option<f64>,
    pub peak_time_shift: Option<f64>,
    pub correlation: Option<f64>,
    pub lag: Option<f64>,
    pub lag_window: f64,
    pub tube_rel: f64,
    pub tube_abs: f64,
    pub tube_slack: f64,
    pub tube_max_outside: Option<f64>,
}

/// Every metric of one channel. Times are in seconds, errors in channel units unless relative.
/// Signs: errors are candidate − reference; a positive shift or lag means the candidate is late.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Common span \[start, end\] over which the builds were compared.
    pub span: [f64; 2],
    /// Reference samples compared.
    pub samples: usize,
    /// max − min of the reference over the span.
    pub reference_range: f64,
    /// max(reference_range, floor): divides the RMSE.
    pub normaliser: f64,
    pub rmse: f64,
    pub nrmse: f64,
    pub max_abs_error: f64,
    pub max_abs_error_time: f64,
    /// Reference value where |reference| is largest, and when.
    pub reference_peak: f64,
    pub reference_peak_time: f64,
    /// Candidate − reference at the reference peak.
    pub peak_error: f64,
    /// |peak_error| / max(|reference_peak|, floor).
    pub peak_error_rel: f64,
    /// Time of |candidate| max − time of |reference| max, sub-sample.
    pub peak_time_shift: f64,
    /// Pearson correlation; `None` when either series is constant.
    pub correlation: Option<f64>,
    /// Lag maximising the normalised cross-correlation; `None` when either series is constant.
    pub lag: Option<f64>,
    /// The lag search maximum lay on the edge of its window: the true lag may be larger.
    pub lag_at_window_edge: bool,
    /// Tube half-height: tube_rel · reference_range + tube_abs.
    pub tube_half_height: f64,
    pub tube_tested: usize,
    pub tube_outside: usize,
    pub tube_outside_fraction: f64,
}

/// Why a channel could not be compared at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    #[error("{build}: {len_t} time samples but {len_v} values")]
    LengthMismatch {
        build: &'static str,
        len_t: usize,
        len_v: usize,
    },
    #[error("{build}: needs at least 2 samples, has {len}")]
    TooShort { build: &'static str, len: usize },
    #[error("{build}: time is not finite and strictly increasing at sample {index}")]
    BadTime { build: &'static str, index: usize },
    #[error("the builds' time spans do not overlap in at least 2 reference samples")]
    NoOverlap,
}

/// Which limits a channel broke, with a readable reason such as "nrmse 0.034 > 0.02".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    pub metric: String,
    pub value: f64,
    pub limit: f64,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", content = "message", rename_all = "snake_case")]
pub enum Status {
    Pass,
    Fail,
    /// The comparison could not be made; the message says why.
    Error(String),
}

impl Status {
    pub fn label(&self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Error(_) => "error",
        }
    }

    /// The comparison's ending in the words of [`Counts`]: agree, disagree, error.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Pass => "agree",
            Status::Fail => "disagree",
            Status::Error(_) => "error",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelVerdict {
    pub channel: String,
    #[serde(flatten)]
    pub status: Status,
    pub metrics: Option<Metrics>,
    pub limits: Limits,
    pub failures: Vec<Failure>,
    /// Checks that were skipped and why.
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioVerdict {
    /// The comparison's name: the scenario's, with the pair when the scenario has three or more
    /// builds (`harness::verdict_name`).
    pub scenario: String,
    /// The scenario the comparison belongs to: the unit that [`Counts`] calls a scenario.
    pub group: String,
    pub reference: String,
    pub candidate: String,
    pub h_sub: f64,
    #[serde(flatten)]
    pub status: Status,
    pub channels: Vec<ChannelVerdict>,
    /// Warnings of the comparison itself (a compared span shorter than a build's).
    pub warnings: Vec<String>,
    /// Where either build's run left the model's validity. They do not change the status: both
    /// builds may agree on the same idealisation (docs/metrics.md), but every display flags them.
    pub validity: Vec<BuildWarning>,
}

/// How many scenarios and comparisons a run had, and how the comparisons ended: the one count
/// the terminal, index.html, summary.json and junit.xml all give.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    pub scenarios: usize,
    pub comparisons: usize,
    pub agree: usize,
    pub disagree: usize,
    pub errors: usize,
    /// Scenarios with at least one validity warning.
    pub warned: usize,
}

impl Counts {
    pub fn of<'a>(verdicts: impl IntoIterator<Item = &'a ScenarioVerdict>) -> Counts {
        let mut counts = Counts::default();
        let mut groups: Vec<(&str, bool)> = Vec::new();
        for v in verdicts {
            counts.comparisons += 1;
            match v.status {
                Status::Pass => counts.agree += 1,
                Status::Fail => counts.disagree += 1,
                Status::Error(_) => counts.errors += 1,
            }
            match groups.iter_mut().find(|(g, _)| *g == v.group) {
                Some((_, warned)) => *warned |= !v.validity.is_empty(),
                None => groups.push((&v.group, !v.validity.is_empty())),
            }
        }
        counts.scenarios = groups.len();
        counts.warned = groups.iter().filter(|(_, w)| *w).count();
        counts
    }
}

impl fmt::Display for Counts {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} scenarios, {} comparisons: {} agree, {} disagree, {} errors; {} scenarios with \
             warnings",
            self.scenarios, self.comparisons, self.agree, self.disagree, self.errors, self.warned
        )
    }
}

/// Formats a metric value to three significant digits, as in failure reasons.
pub fn format_value(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if !(-3.0..5.0).contains(&magnitude) {
        return format!("{x:.2e}");
    }
    let decimals = (2.0 - magnitude).max(0.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Linear interpolation of a sampled signal at `t`, clamped to its end values outside its span.
/// Returns the sample itself when `t` is a sample time.
pub fn interpolate(time: &[f64], values: &[f64], t: f64) -> f64 {
    let n = time.len();
    let upper = time.partition_point(|&ti| ti < t);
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

/// Samples `signal` at every time of the ascending `grid` by linear interpolation, clamped to
/// its end values outside its span.
pub fn resample(signal: Signal, grid: &[f64]) -> Vec<f64> {
    let (time, values) = (signal.time, signal.values);
    let n = time.len();
    let mut upper = 0;
    grid.iter()
        .map(|&t| {
            while upper < n && time[upper] < t {
                upper += 1;
            }
            if upper == 0 {
                values[0]
            } else if upper == n {
                values[n - 1]
            } else if time[upper] == t {
                values[upper]
            } else {
                let (t0, t1) = (time[upper - 1], time[upper]);
                let (v0, v1) = (values[upper - 1], values[upper]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        })
        .collect()
}

/// The median step of a time grid with at least 2 samples.
pub fn median_step(time: &[f64]) -> f64 {
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

fn check_time(build: &'static str, time: &[f64]) -> Result<(), CompareError> {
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

fn check_signal(build: &'static str, s: Signal) -> Result<(), CompareError> {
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
pub fn compared_range(reference: &[f64], candidate: &[f64]) -> std::ops::Range<usize> {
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

/// Time of the vertex of the parabola through three points, or `x1` when they are collinear.
fn parabola_vertex(x: [f64; 3], y: [f64; 3]) -> f64 {
    let (a, b) = (x[1] - x[0], x[1] - x[2]);
    let (fa, fb) = (y[1] - y[2], y[1] - y[0]);
    let den = a * fa - b * fb;
    if den == 0.0 {
        return x[1];
    }
    x[1] - 0.5 * (a * a * fa - b * b * fb) / den
}

/// Sub-sample time of the largest |value| among `range`, refined by a parabola through the
/// neighbouring samples when both lie in the range.
fn peak_time(time: &[f64], values: &[f64], range: std::ops::Range<usize>) -> (usize, f64) {
    let start = range.start;
    let i = range
        .clone()
        .max_by(|&a, &b| values[a].abs().total_cmp(&values[b].abs()).then(b.cmp(&a)))
        .unwrap_or(start);
    if i == start || i + 1 >= range.end {
        return (i, time[i]);
    }
    let x = [time[i - 1], time[i], time[i + 1]];
    let y = [values[i - 1].abs(), values[i].abs(), values[i + 1].abs()];
    (i, parabola_vertex(x, y))
}

/// Whether a series is constant up to rounding: its spread is within 1e-12 of its magnitude.
/// (Subtracting the mean of a constant series leaves rounding residue, which must not count as
/// variation.)
fn is_constant(v: &[f64]) -> bool {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    hi - lo <= 1e-12 * lo.abs().max(hi.abs())
}

fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if is_constant(x) || is_constant(y) {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return None;
    }
    Some((sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0))
}

/// Lag (in samples, sub-sample) maximising the Pearson correlation of x\[i\] with y\[i + k\] over
/// their overlap, for |k| ≤ `max_lag`. Normalising each lag by its own overlap keeps the estimate
/// unbiased for transient and stationary signals alike (a plain or length-normalised sum tilts
/// the peak toward or away from zero lag). The cross sums come from one FFT, the overlap means and
/// energies from prefix sums. Returns the lag and whether it lay on the window edge.
fn correlation_lag(x: &[f64], y: &[f64], max_lag: usize) -> Option<(f64, bool)> {
    if is_constant(x) || is_constant(y) {
        return None;
    }
    let n = x.len();
    // Removing the global means first keeps the per-overlap sums well conditioned.
    let centre = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / n as f64;
        v.iter().map(|a| a - m).collect::<Vec<f64>>()
    };
    let (x, y) = (centre(x), centre(y));
    let m = (2 * n).next_power_of_two();
    let mut planner = FftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(m);
    let inverse = planner.plan_fft_inverse(m);
    let padded = |v: &[f64]| {
        let mut buf: Vec<Complex<f64>> = v.iter().map(|&a| Complex::new(a, 0.0)).collect();
        buf.resize(m, Complex::new(0.0, 0.0));
        buf
    };
    let (mut fx, mut fy) = (padded(&x), padded(&y));
    forward.process(&mut fx);
    forward.process(&mut fy);
    let mut cross: Vec<Complex<f64>> = fx.iter().zip(&fy).map(|(a, b)| a.conj() * b).collect();
    inverse.process(&mut cross);
    let prefix = |v: &[f64], square: bool| {
        let mut p = vec![0.0; n + 1];
        for (i, a) in v.iter().enumerate() {
            p[i + 1] = p[i] + if square { a * a } else { *a };
        }
        p
    };
    let (px, pxx, py, pyy) = (
        prefix(&x, false),
        prefix(&x, true),
        prefix(&y, false),
        prefix(&y, true),
    );
    let ncc = |k: isize| -> Option<f64> {
        let (x0, y0, len) = if k >= 0 {
            (0, k as usize, n - k as usize)
        } else {
            ((-k) as usize, 0, n - (-k) as usize)
        };
        let sxy = cross[k.rem_euclid(m as isize) as usize].re / m as f64;
        let l = len as f64;
        let sx = px[x0 + len] - px[x0];
        let sy = py[y0 + len] - py[y0];
        let vx = pxx[x0 + len] - pxx[x0] - sx * sx / l;
        let vy = pyy[y0 + len] - pyy[y0] - sy * sy / l;
        if vx <= 0.0 || vy <= 0.0 {
            return None;
        }
        Some((sxy - sx * sy / l) / (vx * vy).sqrt())
    };
    let k_max = max_lag.min((n - 1) / 2) as isize;
    let values: Vec<(isize, f64)> = (-k_max..=k_max)
        .filter_map(|k| ncc(k).map(|c| (k, c)))
        .collect();
    let &(k, c0) = values.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    if k.abs() == k_max {
        return Some((k as f64, true));
    }
    match (ncc(k - 1), ncc(k + 1)) {
        (Some(cm), Some(cp)) => {
            let x = [(k - 1) as f64, k as f64, (k + 1) as f64];
            Some((parabola_vertex(x, [cm, c0, cp]), false))
        }
        _ => Some((k as f64, false)),
    }
}

/// Fraction of candidate samples outside the tube around the reference: at candidate time t the
/// tube is \[min r − δ, max r + δ\] over \[t − slack, t + slack\], r taken piecewise linear so the
/// extremes are at samples inside the window or at its ends. Candidate samples within `slack` of
/// either end of the common span are not tested: there the window would be one-sided and would
/// flag the very shift the slack is meant to allow. Returns (tested, outside).
fn tube_test(
    reference: Signal,
    candidate: Signal,
    span: (f64, f64),
    delta: f64,
    slack: f64,
) -> (usize, usize) {
    let (rt, rv) = (reference.time, reference.values);
    let (mut lo_deque, mut hi_deque) = (VecDeque::<usize>::new(), VecDeque::<usize>::new());
    let mut next = 0;
    let (mut tested, mut outside) = (0, 0);
    for (&t, &c) in candidate.time.iter().zip(candidate.values) {
        if t < span.0 + slack || t > span.1 - slack {
            continue;
        }
        let (a, b) = (t - slack, t + slack);
        while next < rt.len() && rt[next] <= b {
            while hi_deque.back().is_some_and(|&j| rv[j] <= rv[next]) {
                hi_deque.pop_back();
            }
            hi_deque.push_back(next);
            while lo_deque.back().is_some_and(|&j| rv[j] >= rv[next]) {
                lo_deque.pop_back();
            }
            lo_deque.push_back(next);
            next += 1;
        }
        for deque in [&mut hi_deque, &mut lo_deque] {
            while deque.front().is_some_and(|&j| rt[j] < a) {
                deque.pop_front();
            }
        }
        let (ra, rb) = (interpolate(rt, rv, a), interpolate(rt, rv, b));
        let mut upper = ra.max(rb);
        let mut lower = ra.min(rb);
        if let Some(&j) = hi_deque.front() {
            upper = upper.max(rv[j]);
        }
        if let Some(&j) = lo_deque.front() {
            lower = lower.min(rv[j]);
        }
        tested += 1;
        if c > upper + delta || c < lower - delta {
            outside += 1;
        }
    }
    (tested, outside)
}

/// Every metric of one channel. Both signals must have finite values; the caller checks that.
pub fn metrics(
    reference: Signal,
    candidate: Signal,
    limits: &Limits,
) -> Result<Metrics, CompareError> {
    check_signal("reference", reference)?;
    check_signal("candidate", candidate)?;
    let (rt, rv) = (reference.time, reference.values);
    let (ct, cv) = (candidate.time, candidate.values);
    let lo = rt[0].max(ct[0]);
    let hi = rt[rt.len() - 1].min(ct[ct.len() - 1]);
    if hi <= lo {
        return Err(CompareError::NoOverlap);
    }
    let r_range = compared_range(rt, ct);
    if r_range.len() < 2 {
        return Err(CompareError::NoOverlap);
    }
    let c_range = compared_range(ct, rt);
    let grid = &rt[r_range.clone()];
    let r = &rv[r_range.clone()];
    let c = resample(candidate, grid);
    let n = grid.len();

    let (r_min, r_max) = r
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let reference_range = r_max - r_min;
    let normaliser = reference_range.max(limits.floor);
    let errors: Vec<f64> = c.iter().zip(r).map(|(a, b)| a - b).collect();
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
    let nrmse = if normaliser > 0.0 {
        rmse / normaliser
    } else if rmse == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let (i_max_err, max_abs_error) =
        errors
            .iter()
            .map(|e| e.abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (i, e)| if e > best.1 { (i, e) } else { best },
            );

    let (i_peak, ref_peak_time) = peak_time(rt, rv, r_range.clone());
    let reference_peak = rv[i_peak];
    let peak_error = errors[i_peak - r_range.start];
    let peak_norm = reference_peak.abs().max(limits.floor);
    let peak_error_rel = if peak_norm > 0.0 {
        peak_error.abs() / peak_norm
    } else if peak_error == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let cand_peak_time = if c_range.is_empty() {
        ref_peak_time
    } else {
        peak_time(ct, cv, c_range).1
    };

    let correlation = pearson(r, &c);

    // The reference's median step, but no finer than a quarter of its mean step, so that a few
    // tiny steps cannot blow up the uniform grid.
    let step = median_step(grid).max((hi - lo) / (4 * n) as f64);
    let n_uniform = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    let uniform: Vec<f64> = (0..n_uniform).map(|i| lo + i as f64 * step).collect();
    let ru = resample(reference, &uniform);
    let cu = resample(candidate, &uniform);
    let max_lag = (limits.lag_window / step).round().max(1.0) as usize;
    let lag = if n_uniform >= 3 {
        correlation_lag(&ru, &cu, max_lag)
    } else {
        None
    };

    let tube_half_height = limits.tube_rel * reference_range + limits.tube_abs;
    let (tube_tested, tube_outside) = tube_test(
        reference,
        candidate,
        (lo, hi),
        tube_half_height,
        limits.tube_slack,
    );

    Ok(Metrics {
        span: [lo, hi],
        samples: n,
        reference_range,
        normaliser,
        rmse,
        nrmse,
        max_abs_error,
        max_abs_error_time: grid[i_max_err],
        reference_peak,
        reference_peak_time: ref_peak_time,
        peak_error,
        peak_error_rel,
        peak_time_shift: cand_peak_time - ref_peak_time,
        correlation,
        lag: lag.map(|(k, _)| k * step),
        lag_at_window_edge: lag.is_some_and(|(_, edge)| edge),
        tube_half_height,
        tube_tested,
        tube_outside,
        tube_outside_fraction: if tube_tested == 0 {
            0.0
        } else {
            tube_outside as f64 / tube_tested as f64
        },
    })
}

/// Non-finite samples of a channel: how many, and the time of the first.
fn non_finite(signal: Signal) -> Option<(usize, f64)> {
    let bad: Vec<usize> = (0..signal.values.len())
        .filter(|&i| !signal.values[i].is_finite())
        .collect();
    let first = *bad.first()?;
    Some((
        bad.len(),
        signal.time.get(first).copied().unwrap_or(f64::NAN),
    ))
}

fn failure(metric: &str, value: f64, limit: f64, reason: String) -> Failure {
    Failure {
        metric: metric.to_string(),
        value,
        limit,
        reason,
    }
}

/// A failure when `value` exceeds `limit`, or is NaN.
fn above(metric: &str, value: f64, limit: Option<f64>) -> Option<Failure> {
    let limit = limit?;
    let within = matches!(
        value.partial_cmp(&limit),
        Some(Ordering::Less | Ordering::Equal)
    );
    (!within).then(|| {
        let reason = format!("{metric} {} > {}", format_value(value), format_value(limit));
        failure(metric, value, limit, reason)
    })
}

fn judge(metrics: &Metrics, limits: &Limits) -> (Vec<Failure>, Vec<String>) {
    // A reference that stays within the floor is a channel that is zero (by symmetry, say):
    // relative errors, peak time, correlation and lag of rounding noise mean nothing, so the
    // channel is judged by the one thing that does — the candidate must stay within the floor
    // of it too.
    let zero = metrics.reference_range <= limits.floor;
    let mut failures: Vec<Failure> = if zero {
        vec![
            above("max_abs_error", metrics.max_abs_error, limits.max_abs_error),
            above("zero_channel", metrics.max_abs_error, Some(limits.floor)).map(|mut f| {
                f.reason = format!(
                    "the reference stays within its floor {} but the candidate departs by {}",
                    format_value(limits.floor),
                    format_value(metrics.max_abs_error)
                );
                f
            }),
        ]
    } else {
        vec![
            above("nrmse", metrics.nrmse, limits.nrmse),
            above("max_abs_error", metrics.max_abs_error, limits.max_abs_error),
            above("peak_error", metrics.peak_error_rel, limits.peak_error),
            above(
                "tube_outside_fraction",
                metrics.tube_outside_fraction,
                limits.tube_max_outside,
            ),
        ]
    }
    .into_iter()
    .flatten()
    .collect();
    if metrics.tube_tested == 0 && !zero {
        if let Some(limit) = limits.tube_max_outside {
            let reason = format!(
                "tube tested no sample: the common span is not longer than twice the {} s slack",
                format_value(limits.tube_slack)
            );
            failures.push(failure("tube_outside_fraction", f64::NAN, limit, reason));
        }
    }
    if zero {
        let note = format!(
            "reference range {} is within the floor {}: judged as a zero channel (the candidate \
             must stay within the floor); relative errors, peak time, correlation and lag not judged",
            format_value(metrics.reference_range),
            format_value(limits.floor)
        );
        return (failures, vec![note]);
    }
    let undefined = |metric: &str, limit: f64| {
        let reason = format!("{metric} undefined: the candidate is constant");
        failure(metric, f64::NAN, limit, reason)
    };
    failures.extend(above(
        "peak_time_shift",
        metrics.peak_time_shift.abs(),
        limits.peak_time_shift,
    ));
    match (metrics.lag, limits.lag) {
        (Some(lag), limit) => failures.extend(above("lag", lag.abs(), limit)),
        (None, Some(limit)) => failures.push(undefined("lag", limit)),
        (None, None) => {}
    }
    match (metrics.correlation, limits.correlation) {
        (Some(value), Some(min))
            if !matches!(
                value.partial_cmp(&min),
                Some(Ordering::Greater | Ordering::Equal)
            ) =>
        {
            let reason = format!(
                "correlation {} < {}",
                format_value(value),
                format_value(min)
            );
            failures.push(failure("correlation", value, min, reason));
        }
        (None, Some(min)) => failures.push(undefined("correlation", min)),
        _ => {}
    }
    if metrics.lag_at_window_edge {
        let reason = format!(
            "lag search hit the edge of its ±{} s window",
            format_value(limits.lag_window)
        );
        let value = metrics.lag.unwrap_or(f64::NAN);
        failures.push(failure("lag_window", value, limits.lag_window, reason));
    }
    (failures, Vec::new())
}

/// Compares one channel. A non-finite candidate sample fails the channel; a non-finite reference
/// sample makes the comparison impossible (an error). The time grids are checked here too.
pub fn compare_channel(
    channel: &str,
    reference: Signal,
    candidate: Signal,
    limits: Limits,
) -> ChannelVerdict {
    let verdict = |status, metrics, failures, notes| ChannelVerdict {
        channel: channel.to_string(),
        status,
        metrics,
        limits: limits.clone(),
        failures,
        notes,
    };
    let checked = check_signal("reference", reference).and(check_signal("candidate", candidate));
    if let Err(e) = checked {
        return verdict(Status::Error(e.to_string()), None, vec![], vec![]);
    }
    if let Some((count, t)) = non_finite(reference) {
        let message = format!("reference has {count} non-finite samples, the first at t = {t} s");
        return verdict(Status::Error(message), None, vec![], vec![]);
    }
    if let Some((count, t)) = non_finite(candidate) {
        let reason = format!("candidate has {count} non-finite samples, the first at t = {t} s");
        let failed = failure("finite", count as f64, 0.0, reason);
        return verdict(Status::Fail, None, vec![failed], vec![]);
    }
    match metrics(reference, candidate, &limits) {
        Err(e) => verdict(Status::Error(e.to_string()), None, vec![], vec![]),
        Ok(m) => {
            let (failures, notes) = judge(&m, &limits);
            let status = if failures.is_empty() {
                Status::Pass
            } else {
                Status::Fail
            };
            verdict(status, Some(m), failures, notes)
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Status::Error(message) => write!(f, "error: {message}"),
            other => f.write_str(other.label()),
        }
    }
}

/// Compares `channels` of two builds of `scenario`. `h_sub` is the multibody substep in seconds
/// (0 when neither build has one); tolerances must have passed [`Tolerances::check`].
///
/// A failed build, a bad time grid, a channel missing from a build or non-finite values in a
/// build make the scenario an error naming that build, never agreement; the channels still get
/// verdicts (non-finite candidate channels fail) so the report shows where.
pub fn compare_scenario(
    scenario: &str,
    channels: &[&str],
    reference: &Build,
    candidate: &Build,
    h_sub: f64,
    tolerances: &Tolerances,
) -> ScenarioVerdict {
    let mut errors = Vec::new();
    let mut warnings = Vec::new();
    for build in [reference, candidate] {
        match &build.outcome {
            Err(message) => errors.push(format!("build {} failed: {message}", build.name)),
            Ok(trace) => {
                if let Err(e) = check_time("time", trace.time) {
                    errors.push(format!("build {}: {e}", build.name));
                }
            }
        }
    }
    if channels.is_empty() {
        errors.push("no channels to compare".to_string());
    }
    if !(h_sub.is_finite() && h_sub >= 0.0) {
        errors.push(format!("h_sub must be finite and >= 0, got {h_sub}"));
    }
    let traces = match (&reference.outcome, &candidate.outcome) {
        (Ok(r), Ok(c)) if errors.is_empty() => Some((r, c)),
        _ => None,
    };
    let dt_out = traces.map_or(0.0, |(r, _)| median_step(r.time));
    let mut verdicts = Vec::with_capacity(channels.len());
    for &channel in channels {
        let limits = tolerances.resolve(channel, h_sub, dt_out);
        let Some((r, c)) = traces else {
            verdicts.push(ChannelVerdict {
                channel: channel.to_string(),
                status: Status::Error("not compared: a build has no usable trace".into()),
                metrics: None,
                limits,
                failures: vec![],
                notes: vec![],
            });
            continue;
        };
        let missing: Vec<&str> = [(reference.name, r), (candidate.name, c)]
            .iter()
            .filter(|(_, t)| t.signal(channel).is_none())
            .map(|(name, _)| *name)
            .collect();
        if !missing.is_empty() {
            let message = format!(
                "channel {channel} missing from build {}",
                missing.join(", ")
            );
            errors.push(message.clone());
            verdicts.push(ChannelVerdict {
                channel: channel.to_string(),
                status: Status::Error(message),
                metrics: None,
                limits,
                failures: vec![],
                notes: vec![],
            });
            continue;
        }
        let (rs, cs) = (
            r.signal(channel).expect("checked above"),
            c.signal(channel).expect("checked above"),
        );
        let mut finite = true;
        for (name, s) in [(reference.name, rs), (candidate.name, cs)] {
            if let Some((count, t)) = non_finite(s) {
                finite = false;
                errors.push(format!(
                    "build {name} produced {count} non-finite {channel} samples, the first at t = {t} s"
                ));
            }
        }
        let verdict = compare_channel(channel, rs, cs, limits);
        if let (Status::Error(message), true) = (&verdict.status, finite) {
            errors.push(format!("{channel}: {message}"));
        }
        verdicts.push(verdict);
    }
    if let Some((r, c)) = traces {
        let span = |t: &[f64]| t[t.len() - 1] - t[0];
        if let Some(m) = verdicts.iter().find_map(|v| v.metrics.as_ref()) {
            let common = m.span[1] - m.span[0];
            for (name, t) in [(reference.name, r.time), (candidate.name, c.time)] {
                if common < SPAN_WARNING_FRACTION * span(t) {
                    warnings.push(format!(
                        "compared over [{}, {}] s only; build {name} covers [{}, {}] s",
                        format_value(m.span[0]),
                        format_value(m.span[1]),
                        format_value(t[0]),
                        format_value(t[t.len() - 1])
                    ));
                }
            }
        }
    }
    let status = if !errors.is_empty() {
        Status::Error(errors.join("; "))
    } else if verdicts.iter().any(|v| v.status != Status::Pass) {
        Status::Fail
    } else {
        Status::Pass
    };
    ScenarioVerdict {
        scenario: scenario.to_string(),
        group: scenario.to_string(),
        reference: reference.name.to_string(),
        candidate: candidate.name.to_string(),
        h_sub,
        status,
        channels: verdicts,
        warnings,
        validity: Vec::new(),
    }
}
