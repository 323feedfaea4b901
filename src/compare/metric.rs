//! The metrics a channel is judged by, as one list: each metric's name, unit, value, limit, how
//! it is held to the limit and how it is shown. The judging, the HTML verdict table and the JUnit
//! failure text all read `METRICS`; adding a metric is a descriptor here, its computation in
//! `measure.rs` and its tolerance in `tolerances.rs`.

use super::{Limits, Metrics};

/// The unit a metric is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unit {
    /// A ratio or a fraction: no unit.
    Ratio,
    /// The channel's own unit.
    Channel,
    /// Seconds.
    Seconds,
}

impl Unit {
    /// The unit as a column heading's suffix: ` [s]`, or nothing when the unit is none or the
    /// channel's (which differs between the rows of a table).
    pub fn suffix(self) -> &'static str {
        match self {
            Unit::Seconds => " [s]",
            Unit::Ratio | Unit::Channel => "",
        }
    }
}

/// How a metric is held to its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The value must not exceed the limit.
    AtMost,
    /// The value must not fall below the limit.
    AtLeast,
}

impl Bound {
    /// Whether `value` keeps `limit`; NaN never does.
    pub fn holds(self, value: f64, limit: f64) -> bool {
        match self {
            Bound::AtMost => value <= limit,
            Bound::AtLeast => value >= limit,
        }
    }

    /// The comparison a failure reason shows: the value breaks the limit this way.
    pub fn broken(self) -> &'static str {
        match self {
            Bound::AtMost => ">",
            Bound::AtLeast => "<",
        }
    }

    /// The limit as a table shows it: exactly, to up to seven significant digits
    /// ([`format_limit`]), so that 0.99955 never shows as `≥ 1`.
    pub(crate) fn limit_text(self, limit: f64) -> String {
        match self {
            Bound::AtMost => format!("≤ {}", format_limit(limit)),
            Bound::AtLeast => format!("≥ {}", format_limit(limit)),
        }
    }
}

/// When a metric is judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Judged {
    /// Always, a zero channel included (an absolute error means something at any size).
    Always,
    /// Unless the channel is a zero channel; in the first pass, with the amplitude.
    Amplitude,
    /// Unless the channel is a zero channel; in the second pass, after the amplitude, whose
    /// failure usually explains a timing one.
    Timing,
}

/// One metric of a channel verdict.
pub(crate) struct Metric {
    /// Its name in failures and in the tolerance table.
    pub name: &'static str,
    /// The [`Metrics`] field it shows, as in summary.json and the JUnit failure text.
    pub field: &'static str,
    /// Its column heading in the HTML verdict table, before the unit.
    pub heading: &'static str,
    pub unit: Unit,
    /// The value; `None` when it is undefined (a constant series has no correlation).
    pub value: fn(&Metrics) -> Option<f64>,
    /// Signed (a shift, a lag): its magnitude is held to the limit.
    pub signed: bool,
    /// The limit it is held to; `None` is a check that is not made.
    pub limit: fn(&Limits) -> Option<f64>,
    pub bound: Bound,
    pub when: Judged,
    /// What a table shows after the value, such as the counts behind a fraction.
    pub(crate) detail: fn(&Metrics) -> Option<String>,
    /// Other failures that a table marks in this metric's column.
    pub related: &'static [&'static str],
}

impl Metric {
    /// The column heading with its unit.
    pub fn heading(&self) -> String {
        format!("{}{}", self.heading, self.unit.suffix())
    }

    /// The value held to the limit.
    pub fn judged(&self, metrics: &Metrics) -> Option<f64> {
        let value = (self.value)(metrics);
        if self.signed {
            value.map(f64::abs)
        } else {
            value
        }
    }

    /// The value as the report pages show it beside its limit ([`format_against`]), or
    /// `undefined`.
    pub fn shown_against(&self, metrics: &Metrics, limits: &Limits) -> String {
        (self.value)(metrics).map_or("undefined".into(), |v| {
            format_against(v, (self.limit)(limits))
        })
    }

    /// The value as shown: three significant digits, or `undefined`.
    pub fn shown(&self, metrics: &Metrics) -> String {
        (self.value)(metrics).map_or("undefined".into(), format_value)
    }

    /// Whether a failure of `failure` (a [`super::Failure::metric`]) belongs to this metric.
    pub(crate) fn owns(&self, failure: &str) -> bool {
        failure == self.name || self.related.contains(&failure)
    }
}

/// Every metric, in the order the verdict table and the JUnit failure text show them.
pub(crate) const METRICS: [Metric; 7] = [
    Metric {
        name: "nrmse",
        field: "nrmse",
        heading: "NRMSE",
        unit: Unit::Ratio,
        value: |m| Some(m.nrmse),
        signed: false,
        limit: |l| l.nrmse,
        bound: Bound::AtMost,
        when: Judged::Amplitude,
        detail: |_| None,
        related: &[],
    },
    Metric {
        name: "max_abs_error",
        field: "max_abs_error",
        heading: "max |error|",
        unit: Unit::Channel,
        value: |m| Some(m.max_abs_error),
        signed: false,
        limit: |l| l.max_abs_error,
        bound: Bound::AtMost,
        when: Judged::Always,
        detail: |_| None,
        related: &[],
    },
    Metric {
        name: "peak_error",
        field: "peak_error_rel",
        heading: "peak error (rel.)",
        unit: Unit::Ratio,
        value: |m| Some(m.peak_error_rel),
        signed: false,
        limit: |l| l.peak_error,
        bound: Bound::AtMost,
        when: Judged::Amplitude,
        detail: |_| None,
        related: &[],
    },
    Metric {
        name: "peak_time_shift",
        field: "peak_time_shift",
        heading: "peak shift",
        unit: Unit::Seconds,
        value: |m| Some(m.peak_time_shift),
        signed: true,
        limit: |l| l.peak_time_shift,
        bound: Bound::AtMost,
        when: Judged::Timing,
        detail: |_| None,
        related: &[],
    },
    Metric {
        name: "correlation",
        field: "correlation",
        heading: "correlation",
        unit: Unit::Ratio,
        value: |m| m.correlation,
        signed: false,
        limit: |l| l.correlation,
        bound: Bound::AtLeast,
        when: Judged::Timing,
        detail: |_| None,
        related: &[],
    },
    Metric {
        name: "lag",
        field: "lag",
        heading: "lag",
        unit: Unit::Seconds,
        value: |m| m.lag,
        signed: true,
        limit: |l| l.lag,
        bound: Bound::AtMost,
        when: Judged::Timing,
        detail: |_| None,
        related: &["lag_window"],
    },
    Metric {
        name: "tube_outside_fraction",
        field: "tube_outside_fraction",
        heading: "tube outside",
        unit: Unit::Ratio,
        value: |m| Some(m.tube_outside_fraction),
        signed: false,
        limit: |l| l.tube_max_outside,
        bound: Bound::AtMost,
        when: Judged::Amplitude,
        detail: |m| Some(format!("({}/{})", m.tube_outside, m.tube_tested)),
        related: &[],
    },
];

/// `x` to `digits` significant digits; trailing zeros are dropped only when what remains is `x`
/// exactly, so that 0.99999 at four digits reads `1.000`, never `1`.
fn format_sig(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    let s = if (-3.0..5.0).contains(&magnitude) {
        let decimals = (digits as f64 - 1.0 - magnitude).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", digits - 1)
    };
    let (mantissa, exponent) = s.split_once('e').map_or((s.as_str(), ""), |(m, e)| (m, e));
    let trimmed = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    let short = if exponent.is_empty() {
        trimmed.to_string()
    } else {
        format!("{trimmed}e{exponent}")
    };
    if short.parse::<f64>() == Ok(x) {
        short
    } else {
        s
    }
}

/// A limit as the report pages show it: the fewest significant digits, from three to seven,
/// that give it exactly.
pub fn format_limit(limit: f64) -> String {
    (3..=7)
        .map(|d| format_sig(limit, d))
        .find(|s| s.parse::<f64>() == Ok(limit))
        .unwrap_or_else(|| format_sig(limit, 7))
}

/// A metric's value as the report pages show it beside its limit: with the significant digits
/// that show its distance from the limit to two digits (at least three, at most seven), so that
/// a correlation of 0.99955 against 0.9995 reads 0.99955, not 1. The one rule every page uses.
pub fn format_against(value: f64, limit: Option<f64>) -> String {
    let digits = match limit {
        Some(l) if value != l && value.is_finite() && l.is_finite() && value != 0.0 => {
            ((value.abs() / (value - l).abs()).log10().ceil() as i64 + 2).clamp(3, 7) as usize
        }
        _ => 3,
    };
    format_sig(value, digits)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_near_its_limit_shows_the_digits_that_tell_them_apart() {
        // The case a user saw: 0.99955 against a 0.9995 floor showed as "1" and "≥ 1".
        assert_eq!(format_against(0.99955, Some(0.9995)), "0.99955");
        assert_eq!(format_limit(0.9995), "0.9995");
        assert_eq!(Bound::AtLeast.limit_text(0.99955), "≥ 0.99955");
        // Far from its limit: three digits, zeros dropped only when exact.
        assert_eq!(format_against(0.012, Some(0.05)), "0.012");
        assert_eq!(format_against(0.99999, Some(0.99)), "0.99999");
        assert_eq!(format_against(0.99999, Some(0.5)), "1.000");
        assert_eq!(format_against(2.5e-7, Some(1e-3)), "2.5e-7");
        assert_eq!(format_limit(1e-5), "1e-5");
        assert_eq!(format_limit(0.05), "0.05");
    }
}
