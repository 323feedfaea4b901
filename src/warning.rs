//! Warnings a run raises when it leaves the model's validity: the builds can still compute, and
//! may still agree, but both follow an idealisation the real car does not (a linear tyre that
//! pulls the wheel down instead of letting it leave the road). Such a run keeps its verdict (both
//! builds agree on the same idealisation, docs/metrics.md) and is flagged wherever the verdict is
//! shown: the terminal table, index.html, the scenario's page and junit.xml. The analytic build
//! also says when its own run leaves the region where its linearisation of a car with nonlinear
//! parts holds (a stop's clearance, a damper curve's first knee, an unloaded tyre that could
//! lift): past that, the linear model answers for a car that is not the one in the file.
//!
//! A warning is data — kind, channel, first time, extreme value, sample count — recorded per
//! run; [`merge`] folds the same excursion seen by several builds and corners into one line.

use crate::compare::format_value;
use serde::{Deserialize, Serialize};
use std::fmt;

/// What kind of validity limit a run went past.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// A total tyre load below zero: the wheel would leave the road, which the linear tyre cannot
    /// represent (it pulls the wheel down instead).
    LiftOff,
    /// The analytic build's run compressing a suspension past its bump stop's clearance: its
    /// linearisation at static equilibrium has no stop.
    BumpStop,
    /// The analytic build's run extending a suspension past its rebound stop's clearance.
    ReboundStop,
    /// The analytic build's run driving a damper faster in bump than the first knee of its
    /// curve above rest: past it the curve's slope is no longer the slope at rest the
    /// linearisation uses.
    DamperBumpKnee,
    /// The same past the first knee below rest, in rebound.
    DamperReboundKnee,
    /// The analytic build's run unloading a tyre (total load at or below zero) on a car whose
    /// tyres can leave the road: its linearised tyre is bilateral and holds the wheel down.
    TyreUnloaded,
}

impl WarningKind {
    /// The short name shown in flag columns.
    pub fn label(self) -> &'static str {
        match self {
            WarningKind::LiftOff => "lift-off",
            WarningKind::BumpStop => "bump stop",
            WarningKind::ReboundStop => "rebound stop",
            WarningKind::DamperBumpKnee => "damper bump knee",
            WarningKind::DamperReboundKnee => "damper rebound knee",
            WarningKind::TyreUnloaded => "tyre unloaded",
        }
    }

    /// What the excursion means, for the warning's line.
    pub fn meaning(self) -> &'static str {
        match self {
            WarningKind::LiftOff => {
                "tyre load below zero: the wheel would leave the road, which the linear tyre \
                 cannot represent"
            }
            WarningKind::BumpStop => {
                "suspension compressed past the bump stop's clearance, which the analytic \
                 build's linearisation (stops inactive) does not feel"
            }
            WarningKind::ReboundStop => {
                "suspension extended past the rebound stop's clearance, which the analytic \
                 build's linearisation (stops inactive) does not feel"
            }
            WarningKind::DamperBumpKnee => {
                "suspension velocity past the damper curve's first knee in bump, where the \
                 analytic build's damper (the curve's slope at rest) leaves the curve"
            }
            WarningKind::DamperReboundKnee => {
                "suspension velocity past the damper curve's first knee in rebound, where the \
                 analytic build's damper (the curve's slope at rest) leaves the curve"
            }
            WarningKind::TyreUnloaded => {
                "tyre load at or below zero on a car whose tyres leave the road, which the \
                 analytic build's bilateral tyre does not let them"
            }
        }
    }

    /// The name of the extreme value in the warning's line.
    fn extreme_name(self) -> &'static str {
        match self {
            WarningKind::LiftOff
            | WarningKind::ReboundStop
            | WarningKind::DamperReboundKnee
            | WarningKind::TyreUnloaded => "min",
            WarningKind::BumpStop | WarningKind::DamperBumpKnee => "max",
        }
    }

    /// The unit of the extreme on `channel`: the channel's own, except for the damper's, which
    /// are the rate of the suspension channel they name.
    fn unit(self, channel: &str) -> Option<&'static str> {
        match self {
            WarningKind::DamperBumpKnee | WarningKind::DamperReboundKnee => Some("m/s"),
            _ => crate::channels::unit_of(channel),
        }
    }
}

/// One run's excursion on one channel: where it starts, how far it goes and for how long.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Warning {
    /// What kind of excursion this is.
    pub kind: WarningKind,
    /// The channel it happened on, by its name in [`crate::channels`].
    pub channel: String,
    /// The first sample outside, s.
    pub time: f64,
    /// The value furthest outside, in the channel's unit.
    pub extreme: f64,
    /// Samples outside.
    pub samples: usize,
}

impl Warning {
    /// The warning of `kind` on `channel` if any sample of `values` (at `time`) is `outside`;
    /// the extreme is the outside value of largest magnitude.
    pub(crate) fn scan(
        kind: WarningKind,
        channel: &str,
        time: &[f64],
        values: &[f64],
        outside: impl Fn(f64) -> bool,
    ) -> Option<Warning> {
        let mut scanner = Scanner::new(kind, channel);
        for (&t, &v) in time.iter().zip(values) {
            scanner.push(t, v, outside(v));
        }
        scanner.finish()
    }
}

/// [`Warning::scan`] one sample at a time, for a run streamed rather than held.
#[derive(Debug, Clone)]
pub(crate) struct Scanner {
    kind: WarningKind,
    channel: String,
    found: Option<Warning>,
}

impl Scanner {
    pub fn new(kind: WarningKind, channel: &str) -> Scanner {
        Scanner {
            kind,
            channel: channel.to_string(),
            found: None,
        }
    }

    /// The sample `v` at `t`, and whether it is outside.
    pub fn push(&mut self, t: f64, v: f64, outside: bool) {
        if !outside {
            return;
        }
        let w = self.found.get_or_insert_with(|| Warning {
            kind: self.kind,
            channel: self.channel.clone(),
            time: t,
            extreme: v,
            samples: 0,
        });
        w.samples += 1;
        if v.abs() > w.extreme.abs() {
            w.extreme = v;
        }
    }

    pub fn finish(self) -> Option<Warning> {
        self.found
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} at {}: {} from t = {:.3} s, {} {}, {} samples",
            self.kind.label(),
            self.channel,
            self.kind.meaning(),
            self.time,
            self.kind.extreme_name(),
            with_unit(self.kind, self.extreme, &self.channel),
            self.samples
        )
    }
}

fn with_unit(kind: WarningKind, value: f64, channel: &str) -> String {
    match kind.unit(channel) {
        Some(unit) if !unit.is_empty() => format!("{} {unit}", format_value(value)),
        _ => format_value(value),
    }
}

/// A warning of one named build.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildWarning {
    /// The build that raised it, by its registry name.
    pub build: String,
    /// The warning itself.
    #[serde(flatten)]
    pub warning: Warning,
}

/// The warnings of one kind that the same builds raised, over all their channels: what one line
/// of a table or page shows (with the kind's [`WarningKind::meaning`] given once beside it).
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// What kind of excursion these are.
    pub kind: WarningKind,
    /// The builds that raised them, by registry name.
    pub builds: Vec<String>,
    /// The channels they happened on.
    pub channels: Vec<String>,
    /// The earliest first time, s.
    pub time: f64,
    /// The extreme of largest magnitude.
    pub extreme: f64,
    /// The most samples any build had outside on any channel.
    pub samples: usize,
}

impl fmt::Display for Merged {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        // The extreme's unit: every channel of one kind shares it (tyre loads, N; travel, m).
        let unit_channel = self.channels.first().map_or("", String::as_str);
        write!(
            f,
            "{} at {} ({}) from t = {:.3} s, {} {}, up to {} samples",
            self.kind.label(),
            self.channels.join(", "),
            self.builds.join(", "),
            self.time,
            self.kind.extreme_name(),
            with_unit(self.kind, self.extreme, unit_channel),
            self.samples
        )
    }
}

/// Folds `warnings` into one [`Merged`] per kind and set of builds that saw it on a channel:
/// the same lift-off seen by both builds at two corners is one line naming both builds and both
/// corners. Kinds in their declared order, channels in the order first seen.
pub fn merge(warnings: &[BuildWarning]) -> Vec<Merged> {
    // First, which builds saw each (kind, channel).
    let mut per_channel: Vec<(WarningKind, &str, Vec<&BuildWarning>)> = Vec::new();
    for w in warnings {
        let key = (w.warning.kind, w.warning.channel.as_str());
        match per_channel.iter_mut().find(|(k, c, _)| (*k, *c) == key) {
            Some((_, _, seen)) => seen.push(w),
            None => per_channel.push((key.0, key.1, vec![w])),
        }
    }
    let mut merged: Vec<Merged> = Vec::new();
    for (kind, channel, seen) in per_channel {
        let mut builds: Vec<String> = Vec::new();
        for w in &seen {
            if !builds.contains(&w.build) {
                builds.push(w.build.clone());
            }
        }
        let m = match merged
            .iter_mut()
            .find(|m| m.kind == kind && m.builds == builds)
        {
            Some(m) => m,
            None => {
                merged.push(Merged {
                    kind,
                    builds,
                    channels: Vec::new(),
                    time: f64::INFINITY,
                    extreme: 0.0,
                    samples: 0,
                });
                merged.last_mut().expect("just pushed")
            }
        };
        m.channels.push(channel.to_string());
        for w in seen {
            m.time = m.time.min(w.warning.time);
            if w.warning.extreme.abs() > m.extreme.abs() {
                m.extreme = w.warning.extreme;
            }
            m.samples = m.samples.max(w.warning.samples);
        }
    }
    merged.sort_by_key(|m| m.kind);
    merged
}

/// The kinds among `warnings`, each once, in their declared order.
pub(crate) fn kinds(warnings: &[BuildWarning]) -> Vec<WarningKind> {
    let mut kinds: Vec<WarningKind> = warnings.iter().map(|w| w.warning.kind).collect();
    kinds.sort();
    kinds.dedup();
    kinds
}

/// The flag of a set of warnings: the labels of their kinds, or "" when there are none.
pub fn flag(warnings: &[BuildWarning]) -> String {
    kinds(warnings)
        .iter()
        .map(|k| k.label())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lift_off(
        build: &str,
        channel: &str,
        time: f64,
        extreme: f64,
        samples: usize,
    ) -> BuildWarning {
        BuildWarning {
            build: build.into(),
            warning: Warning {
                kind: WarningKind::LiftOff,
                channel: channel.into(),
                time,
                extreme,
                samples,
            },
        }
    }

    #[test]
    fn merge_folds_builds_and_corners_but_keeps_distinct_build_sets_apart() {
        let merged = merge(&[
            lift_off("analytic", "tyre_fl", 2.04, -5692.0, 26),
            lift_off("analytic", "tyre_rl", 2.31, -6752.0, 26),
            lift_off("multibody", "tyre_fl", 2.05, -5637.0, 25),
            lift_off("multibody", "tyre_rl", 2.31, -6686.0, 27),
            // Only one build lifts a third wheel: a line of its own, not hidden in the other.
            lift_off("multibody", "tyre_fr", 3.0, -10.0, 1),
        ]);
        assert_eq!(merged.len(), 2, "{merged:?}");
        assert_eq!(merged[0].builds, ["analytic", "multibody"]);
        assert_eq!(merged[0].channels, ["tyre_fl", "tyre_rl"]);
        assert_eq!(
            (merged[0].time, merged[0].extreme, merged[0].samples),
            (2.04, -6752.0, 27)
        );
        assert_eq!(merged[1].builds, ["multibody"]);
        assert_eq!(merged[1].channels, ["tyre_fr"]);
        assert_eq!(
            merged[0].to_string(),
            "lift-off at tyre_fl, tyre_rl (analytic, multibody) from t = 2.040 s, min -6752 N, \
             up to 27 samples"
        );
    }

    #[test]
    fn scan_finds_first_time_extreme_and_count() {
        let time = [0.0, 0.1, 0.2, 0.3, 0.4];
        let load = [100.0, -5.0, -20.0, 10.0, -1.0];
        let w = Warning::scan(WarningKind::LiftOff, "tyre_fl", &time, &load, |v| v < 0.0).unwrap();
        assert_eq!((w.time, w.extreme, w.samples), (0.1, -20.0, 3));
        assert!(
            Warning::scan(WarningKind::LiftOff, "tyre_fl", &time, &[1.0; 5], |v| v
                < 0.0)
            .is_none()
        );
    }
}
