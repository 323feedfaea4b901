//! The verdicts: one channel compared and judged, and a scenario's pair of builds compared over
//! its channels, with every way the comparison can be impossible made an error, never agreement.

use super::judge::{failure, judge, Failure};
use super::metric::format_value;
use super::signal::{check_signal, check_time, median_step, non_finite};
use super::{metrics, Budget, Build, Limits, Metrics, Signal, Tolerances};
use crate::engine::BuildError;
use crate::warning::BuildWarning;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The compared span may be this much shorter than a build's span before a warning is raised.
const SPAN_WARNING_FRACTION: f64 = 0.99;

/// How a comparison (of a channel or of a whole pair of builds) ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", content = "message", rename_all = "snake_case")]
pub enum Status {
    /// Within every limit: the builds agree.
    Pass,
    /// Outside at least one limit: the builds disagree.
    Fail,
    /// The comparison could not be made; the message says why.
    Error(String),
}

impl Status {
    /// The short name shown in tables and JSON: pass, fail, error.
    pub fn label(&self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Error(_) => "error",
        }
    }

    /// The comparison's ending in the words of `Counts`: agree, disagree, error.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Pass => "agree",
            Status::Fail => "disagree",
            Status::Error(_) => "error",
        }
    }
}

/// What a comparison checks: the kind decides whether a disagreement fails the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Both builds carry the same car exactly: a disagreement is an error in a build's
    /// equations, and fails the run.
    #[default]
    Equation,
    /// One build runs the car linearised at static equilibrium and the car has nonlinear parts
    /// (damper curves, stops, tyre lift-off): the comparison measures where the linear model
    /// holds. A departure is the car's physics, not an error, and does not fail the run.
    Linearisation,
}

impl Check {
    /// The name shown in tables, JSON and JUnit: `equation` or `linearisation`.
    pub fn label(self) -> &'static str {
        match self {
            Check::Equation => "equation",
            Check::Linearisation => "linearisation",
        }
    }
}

/// The judgement of one channel of one pair of builds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelVerdict {
    /// The channel's name.
    pub channel: String,
    /// How the channel's comparison ended.
    #[serde(flatten)]
    pub status: Status,
    /// The metrics measured; `None` when the comparison could not be made.
    pub metrics: Option<Metrics>,
    /// The limits the metrics were judged against.
    pub limits: Limits,
    /// Every limit broken (empty on a pass).
    pub failures: Vec<Failure>,
    /// Checks that were skipped and why.
    pub notes: Vec<String>,
}

/// The judgement of one pair of builds over one scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioVerdict {
    /// The comparison's name: the scenario's, with the pair when the scenario has three or more
    /// builds (`harness::verdict_name`).
    pub scenario: String,
    /// The scenario the comparison belongs to: the unit that `Counts` calls a scenario.
    pub group: String,
    /// The reference build (the scenario's first).
    pub reference: String,
    /// The candidate build.
    pub candidate: String,
    /// The multibody substep h_sub, s, the default limits were sized for (0 without multibody).
    pub h_sub: f64,
    /// Whether the comparison is an equation check or a linearisation check.
    #[serde(default)]
    pub check: Check,
    /// Fail if any channel fails, error if the comparison could not be made. A linearisation
    /// check judges the same limits; [`ScenarioVerdict::gate`] is what the run's exit code reads.
    #[serde(flatten)]
    pub status: Status,
    /// One verdict per compared channel, in the scenario's order.
    pub channels: Vec<ChannelVerdict>,
    /// Warnings of the comparison itself (a compared span shorter than a build's).
    pub warnings: Vec<String>,
    /// Where either build's run left the model's validity. They do not change the status: both
    /// builds may agree on the same idealisation (docs/metrics.md), but every display flags them.
    pub validity: Vec<BuildWarning>,
    /// The builds that produced no trace, each with its kind of failure (diverged, with where
    /// and when, or failed): the status's message says the same in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub build_errors: Vec<BuildError>,
}
impl ScenarioVerdict {
    /// The status as the run's exit code reads it: an equation check's own; for a linearisation
    /// check an error stays an error (a build that failed is a failed build) but a departure
    /// passes, since a nonlinear car leaving its linearisation is physics.
    pub fn gate(&self) -> Status {
        match (self.check, &self.status) {
            (Check::Linearisation, Status::Fail) => Status::Pass,
            (_, status) => status.clone(),
        }
    }

    /// The verdict in words: `agree`, `disagree` or `error` for an equation check ([`Status::word`]),
    /// `holds` or `departs` (the linear model) for a linearisation check.
    pub fn word(&self) -> &'static str {
        match (self.check, &self.status) {
            (Check::Linearisation, Status::Pass) => "holds",
            (Check::Linearisation, Status::Fail) => "departs",
            (_, status) => status.word(),
        }
    }

    /// The verdict's short name in tables: `pass`, `fail` or `error` for an equation check;
    /// `holds`, `departs` or `error` for a linearisation check, which never reads pass or fail
    /// since it does not gate.
    pub fn label(&self) -> &'static str {
        match self.check {
            Check::Equation => self.status.label(),
            Check::Linearisation => self.word(),
        }
    }

    /// A linearisation check's reading: "linear model holds", or "linear model departs" with the
    /// worst channel by NRMSE among those that broke a limit, its NRMSE against its limit and the
    /// first time the candidate left the tube. `None` for an equation check or an error.
    pub fn linearisation_reading(&self) -> Option<String> {
        if self.check != Check::Linearisation {
            return None;
        }
        match self.status {
            Status::Pass => Some("linear model holds".into()),
            Status::Fail => {
                let worst = self
                    .channels
                    .iter()
                    .filter(|c| c.status == Status::Fail)
                    .filter_map(|c| Some((c, c.metrics.as_ref()?)))
                    .max_by(|a, b| a.1.nrmse.total_cmp(&b.1.nrmse));
                Some(match worst {
                    Some((c, m)) => {
                        let limit = c.limits.nrmse.map_or("-".into(), format_value);
                        let from = m
                            .tube_first_outside
                            .map_or(String::new(), |t| format!(", from t = {t:.3} s"));
                        format!(
                            "linear model departs ({}, nrmse {} vs {limit}{from})",
                            c.channel,
                            format_value(m.nrmse)
                        )
                    }
                    None => "linear model departs".into(),
                })
            }
            Status::Error(_) => None,
        }
    }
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
            let limits = limits.measured(&m);
            let (failures, notes) = judge(&m, &limits);
            let status = if failures.is_empty() {
                Status::Pass
            } else {
                Status::Fail
            };
            ChannelVerdict {
                limits,
                ..verdict(status, Some(m), failures, notes)
            }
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
/// (0 when neither build has one), `numerical_error` the two builds' numerical error as an NRMSE
/// ([`Tolerances::resolve`]); tolerances must have passed [`Tolerances::check`].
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
    numerical_error: f64,
    tolerances: &Tolerances,
) -> ScenarioVerdict {
    let budget = Budget::numerical(h_sub, numerical_error);
    compare_pair(
        scenario, channels, reference, candidate, &budget, tolerances,
    )
}

/// [`compare_scenario`] with the default limits sized for the pair's own error `budget`.
pub fn compare_pair(
    scenario: &str,
    channels: &[&str],
    reference: &Build,
    candidate: &Build,
    budget: &Budget,
    tolerances: &Tolerances,
) -> ScenarioVerdict {
    let h_sub = budget.h_sub;
    let mut errors = Vec::new();
    let mut warnings = Vec::new();
    let mut build_errors = Vec::new();
    for build in [reference, candidate] {
        match &build.outcome {
            Err(e) => {
                errors.push(format!("build {} failed: {e}", build.name));
                build_errors.push(e.clone());
            }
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
    for (term, value) in [
        ("rotation", budget.rotation),
        ("second-order heave", budget.second_order.heave),
        (
            "second-order heave acceleration",
            budget.second_order.heave_acc,
        ),
        ("second-order pitch", budget.second_order.pitch),
        ("numerical", budget.numerical),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            errors.push(format!(
                "the error budget's {term} must be finite and >= 0, got {value}"
            ));
        }
    }
    let traces = match (&reference.outcome, &candidate.outcome) {
        (Ok(r), Ok(c)) if errors.is_empty() => Some((r, c)),
        _ => None,
    };
    let dt_out = traces.map_or(0.0, |(r, _)| median_step(r.time));
    let mut verdicts = Vec::with_capacity(channels.len());
    for &channel in channels {
        let limits = tolerances.resolve_budget(channel, budget, dt_out);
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
        check: Check::Equation,
        status,
        channels: verdicts,
        warnings,
        validity: Vec::new(),
        build_errors,
    }
}
