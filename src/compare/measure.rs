//! Every metric of one channel, computed from the two signals on the reference grid. The
//! definitions and why each is computed as it is are in docs/metrics.md.

use super::signal::{check_signal, compared_range, interpolate, median_step, resample};
use super::{Aligned, CompareError, Limits, Signal};
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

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
    /// Standard deviation of the reference over the compared samples, channel unit: what the
    /// default correlation limit is sized by ([`Limits::measured`]).
    #[serde(default)]
    pub reference_std: f64,
    /// Root-mean-square error of the candidate against the reference, channel unit.
    pub rmse: f64,
    /// RMSE over `normaliser`.
    pub nrmse: f64,
    /// Largest |candidate − reference|, channel unit.
    pub max_abs_error: f64,
    pub(crate) max_abs_error_time: f64,
    /// Reference value where |reference| is largest, and when.
    pub(crate) reference_peak: f64,
    /// When |reference| is largest, s.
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
    /// Reference samples tested against the tube.
    pub tube_tested: usize,
    /// Candidate samples outside the tube.
    pub tube_outside: usize,
    /// `tube_outside` over `tube_tested`.
    pub tube_outside_fraction: f64,
    /// The first candidate sample outside the tube, s: where a departure starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tube_first_outside: Option<f64>,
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
/// flag the very shift the slack is meant to allow. Returns (tested, outside, the first time
/// outside).
fn tube_test(
    reference: Signal,
    candidate: Signal,
    span: (f64, f64),
    delta: f64,
    slack: f64,
) -> (usize, usize, Option<f64>) {
    let (rt, rv) = (reference.time, reference.values);
    let (mut lo_deque, mut hi_deque) = (VecDeque::<usize>::new(), VecDeque::<usize>::new());
    let mut next = 0;
    let (mut tested, mut outside, mut first) = (0, 0, None);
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
            first = first.or(Some(t));
        }
    }
    (tested, outside, first)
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
    let aligned = Aligned::of(reference, candidate).ok_or(CompareError::NoOverlap)?;
    let (grid, r, c, r_range) = (
        aligned.grid,
        aligned.reference,
        &aligned.candidate,
        &aligned.range,
    );
    let c_range = compared_range(ct, rt);
    let n = grid.len();

    let (r_min, r_max) = r
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let reference_range = r_max - r_min;
    let r_mean = r.iter().sum::<f64>() / n as f64;
    let reference_std = (r.iter().map(|v| (v - r_mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let normaliser = reference_range.max(limits.floor);
    let errors = aligned.difference();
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

    let correlation = pearson(r, c);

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
    let (tube_tested, tube_outside, tube_first_outside) = tube_test(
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
        reference_std,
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
        tube_first_outside,
    })
}
