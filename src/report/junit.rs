//! JUnit XML for CI dashboards: one testsuite per scenario, one testcase per channel.

use crate::compare::{ChannelVerdict, Check, ScenarioVerdict, Status, METRICS};
use crate::warning;
use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};

/// The metric values of a channel, one per line, as the failure's text.
fn metric_lines(channel: &ChannelVerdict) -> String {
    let Some(m) = &channel.metrics else {
        return String::new();
    };
    METRICS
        .iter()
        .map(|metric| format!("{} = {}\n", metric.field, metric.shown(m)))
        .collect()
}

/// A channel's testcase. In a linearisation check a channel outside its limits is the linear
/// model departing, which does not fail the run: the testcase passes, saying so in system-out.
fn test_case(suite: &str, check: Check, channel: &ChannelVerdict) -> TestCase {
    let status = match (&channel.status, check) {
        (Status::Pass, _) | (Status::Fail, Check::Linearisation) => TestCaseStatus::success(),
        (Status::Fail, Check::Equation) => {
            let reasons: Vec<&str> = channel.failures.iter().map(|f| f.reason.as_str()).collect();
            let mut status = TestCaseStatus::non_success(NonSuccessKind::Failure);
            status
                .set_message(reasons.join("; "))
                .set_type("tolerance")
                .set_description(metric_lines(channel));
            status
        }
        (Status::Error(message), _) => {
            let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
            status.set_message(message.as_str()).set_type("build");
            status
        }
    };
    let mut case = TestCase::new(channel.channel.as_str(), status);
    case.set_classname(suite);
    case
}

/// What a linearisation check's channel outside its limits says instead of failing.
fn departure(check: Check, channel: &ChannelVerdict) -> Option<String> {
    (check, &channel.status)
        .eq(&(Check::Linearisation, &Status::Fail))
        .then(|| {
            let reasons: Vec<&str> = channel.failures.iter().map(|f| f.reason.as_str()).collect();
            format!(
                "linear model departs (linearisation check, not a failure): {}",
                reasons.join("; ")
            )
        })
}

/// A merged validity warning with its meaning.
fn warning_text(w: &warning::Merged) -> String {
    format!("{w}: {}", w.kind.meaning())
}

/// The JUnit XML document for a run of scenarios: one testsuite per comparison, with properties
/// naming its scenario (so that suites counted by distinct `scenario` give the scenarios of
/// [`Counts`](crate::compare::Counts)), its `check` (`equation` or `linearisation`), its verdict
/// (`agree`, `disagree`, `error`; `holds` or `departs` for a linearisation check), and one `warning` per merged validity warning,
/// which the testcase of each channel concerned also carries as system-out. A scenario error
/// that no channel shows (no channels at all, say) gets a testcase of its own named `scenario`,
/// so it cannot pass unseen.
pub fn junit_xml(verdicts: &[ScenarioVerdict]) -> Result<String, quick_junit::SerializeError> {
    let mut report = Report::new("twincar");
    for verdict in verdicts {
        let mut suite = TestSuite::new(verdict.scenario.as_str());
        suite.add_properties([
            Property::new("reference", verdict.reference.as_str()),
            Property::new("candidate", verdict.candidate.as_str()),
            Property::new("h_sub", verdict.h_sub.to_string()),
        ]);
        suite.add_properties([
            Property::new("scenario", verdict.group.as_str()),
            Property::new("check", verdict.check.label()),
            Property::new("verdict", verdict.word()),
        ]);
        // Each build error as data: `build_error.<build>.kind` = diverged, `….time`, ….
        suite.add_properties(verdict.build_errors.iter().flat_map(|e| {
            e.fields().into_iter().map(|(field, value)| {
                Property::new(format!("build_error.{}.{field}", e.build()), value)
            })
        }));
        let warnings = warning::merge(&verdict.validity);
        suite.add_properties(
            warnings
                .iter()
                .map(|w| Property::new("warning", warning_text(w))),
        );
        suite.add_test_cases(verdict.channels.iter().map(|c| {
            let mut case = test_case(&verdict.scenario, verdict.check, c);
            let mut lines: Vec<String> = departure(verdict.check, c).into_iter().collect();
            lines.extend(
                warnings
                    .iter()
                    .filter(|w| w.channels.contains(&c.channel))
                    .map(warning_text),
            );
            if !lines.is_empty() {
                case.set_system_out(lines.join("\n"));
            }
            case
        }));
        if let Status::Error(message) = &verdict.status {
            if !verdict
                .channels
                .iter()
                .any(|c| matches!(c.status, Status::Error(_)))
            {
                let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
                status.set_message(message.as_str()).set_type("build");
                let mut case = TestCase::new("scenario", status);
                case.set_classname(verdict.scenario.as_str());
                suite.add_test_case(case);
            }
        }
        if !verdict.warnings.is_empty() {
            suite.set_system_err(verdict.warnings.join("\n"));
        }
        report.add_test_suite(suite);
    }
    report.to_string()
}
