//! Judging a channel's metrics against its limits: each metric of [`METRICS`] held to its limit
//! its own way, plus the checks that belong to no single metric (a zero channel, an untested
//! tube, a lag search at the edge of its window).

use super::metric::{format_value, Bound, Judged, Metric, METRICS};
use super::{Limits, Metrics};
use serde::{Deserialize, Serialize};

/// Which limits a channel broke, with a readable reason such as "nrmse 0.034 > 0.02".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The metric's name, as in the tolerance table (`nrmse`, `lag`, …).
    pub metric: String,
    /// The measured value.
    pub value: f64,
    /// The limit it broke.
    pub limit: f64,
    /// Readable reason, such as "nrmse 0.034 > 0.02".
    pub reason: String,
}

pub(crate) fn failure(metric: &str, value: f64, limit: f64, reason: String) -> Failure {
    Failure {
        metric: metric.to_string(),
        value,
        limit,
        reason,
    }
}

/// A failure when `metric` breaks its limit, is NaN, or is undefined while it has a limit.
fn held(metric: &Metric, metrics: &Metrics, limits: &Limits) -> Option<Failure> {
    let limit = (metric.limit)(limits)?;
    let name = metric.name;
    let Some(value) = metric.judged(metrics) else {
        let reason = format!("{name} undefined: the candidate is constant");
        return Some(failure(name, f64::NAN, limit, reason));
    };
    (!metric.bound.holds(value, limit)).then(|| {
        let reason = format!(
            "{name} {} {} {}",
            format_value(value),
            metric.bound.broken(),
            format_value(limit)
        );
        failure(name, value, limit, reason)
    })
}

/// Failures of the metrics judged `when`, in the order of [`METRICS`].
fn held_when<'a>(
    when: &'a [Judged],
    metrics: &'a Metrics,
    limits: &'a Limits,
) -> impl Iterator<Item = Failure> + 'a {
    METRICS
        .iter()
        .filter(|m| when.contains(&m.when))
        .filter_map(move |m| held(m, metrics, limits))
}

pub(crate) fn judge(metrics: &Metrics, limits: &Limits) -> (Vec<Failure>, Vec<String>) {
    // A reference that stays within the floor is a channel that is zero (by symmetry, say):
    // relative errors, peak time, correlation and lag of rounding noise mean nothing, so the
    // channel is judged by the one thing that does — the candidate must stay within the floor
    // of it too.
    if metrics.reference_range <= limits.floor {
        let mut failures: Vec<Failure> = held_when(&[Judged::Always], metrics, limits).collect();
        if !Bound::AtMost.holds(metrics.max_abs_error, limits.floor) {
            let reason = format!(
                "the reference stays within its floor {} but the candidate departs by {}",
                format_value(limits.floor),
                format_value(metrics.max_abs_error)
            );
            failures.push(failure(
                "zero_channel",
                metrics.max_abs_error,
                limits.floor,
                reason,
            ));
        }
        let note = format!(
            "reference range {} is within the floor {}: judged as a zero channel (the candidate \
             must stay within the floor); relative errors, peak time, correlation and lag not judged",
            format_value(metrics.reference_range),
            format_value(limits.floor)
        );
        return (failures, vec![note]);
    }
    let mut failures: Vec<Failure> =
        held_when(&[Judged::Always, Judged::Amplitude], metrics, limits).collect();
    if metrics.tube_tested == 0 {
        if let Some(limit) = limits.tube_max_outside {
            let reason = format!(
                "tube tested no sample: the common span is not longer than twice the {} s slack",
                format_value(limits.tube_slack)
            );
            failures.push(failure("tube_outside_fraction", f64::NAN, limit, reason));
        }
    }
    failures.extend(held_when(&[Judged::Timing], metrics, limits));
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
