//! The one count of a run that the terminal, index.html, summary.json and junit.xml all give.

use super::{Check, ScenarioVerdict, Status};
use serde::{Deserialize, Serialize};
use std::fmt;
/// How many scenarios and comparisons a run had, and how the comparisons ended: the one count
/// the terminal, index.html, summary.json and junit.xml all give.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Scenarios run (a scenario with three builds counts once).
    pub scenarios: usize,
    /// Build pairs compared.
    pub comparisons: usize,
    /// Equation checks whose builds agree.
    pub agree: usize,
    /// Equation checks whose builds disagree: what fails a run.
    pub disagree: usize,
    /// Comparisons of either kind that ended in an error (a build failed or diverged).
    pub errors: usize,
    /// Linearisation checks within the limits: the linear model holds.
    #[serde(default)]
    pub holds: usize,
    /// Linearisation checks outside them: the linear model departs (the car's physics; not a
    /// failure of the run).
    #[serde(default)]
    pub departs: usize,
    /// Scenarios with at least one validity warning.
    pub warned: usize,
}

impl Counts {
    /// The count of the verdicts of one run.
    pub fn of<'a>(verdicts: impl IntoIterator<Item = &'a ScenarioVerdict>) -> Counts {
        let mut counts = Counts::default();
        let mut groups: Vec<(&str, bool)> = Vec::new();
        for v in verdicts {
            counts.comparisons += 1;
            match (v.check, &v.status) {
                (_, Status::Error(_)) => counts.errors += 1,
                (Check::Equation, Status::Pass) => counts.agree += 1,
                (Check::Equation, Status::Fail) => counts.disagree += 1,
                (Check::Linearisation, Status::Pass) => counts.holds += 1,
                (Check::Linearisation, Status::Fail) => counts.departs += 1,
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
            "{} scenarios, {} comparisons: {} agree, {} disagree, {} errors; ",
            self.scenarios, self.comparisons, self.agree, self.disagree, self.errors
        )?;
        // Said only when there are any, so that a run of linear cars reads as it always has.
        if self.holds + self.departs > 0 {
            write!(
                f,
                "{} linearisation checks: linear model holds in {}, departs in {} (not failures); ",
                self.holds + self.departs,
                self.holds,
                self.departs
            )?;
        }
        write!(f, "{} scenarios with warnings", self.warned)
    }
}
