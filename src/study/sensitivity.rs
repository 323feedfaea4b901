//! The sensitivity self-test: for each vehicle parameter, the smallest relative error injected
//! into the analytic build ([`Fault::Parameter`]) that the scenarios catch at their default
//! tolerances, found by bisection on the error's size for each sign. The reference builds do not
//! change with the error, so they run once per scenario ([`super::prepare_runs`]); each bisection
//! step re-runs the analytic build alone.

use super::{judge, judge_fault, prepare_runs, Judgement, Prepared, StudyError};
use crate::engine::analytic::{self, Fault, ParameterError};
use crate::scenario::Scenario;
use crate::vehicle::fields::{Place, FIELDS};
use rayon::prelude::*;
use std::time::Instant;

/// The sizes a bisection searches between and how finely.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// The smallest relative error tried: a threshold at or below it reads as this size.
    pub smallest: f64,
    /// The largest relative error tried: a parameter not caught here is reported as missed.
    pub largest: f64,
    /// The bisection stops when the caught size is within this factor of the largest size
    /// missed: the threshold's resolution.
    pub resolution: f64,
}

/// 0.01 % to 50 %, to within 10 %: 7 bisection steps (log2(ln 5000 / ln 1.1) = 6.5).
pub const DEFAULT_BRACKET: Bracket = Bracket {
    smallest: 1e-4,
    largest: 0.5,
    resolution: 1.1,
};

/// Every parameter a sensitivity study varies, from the parameter table: the body's keys, and
/// each axle's for the keys written per axle (gravity is not a parameter of the car).
pub fn parameters() -> Vec<(&'static str, &'static str)> {
    FIELDS
        .iter()
        .flat_map(|f| match f.place {
            Place::Top(_) => vec![],
            Place::Body(_) => vec![("body", f.key)],
            Place::Corner(_) | Place::Axle(_) => vec![("front", f.key), ("rear", f.key)],
        })
        .collect()
}

/// The smallest error of one sign that was caught, and the scenario that caught it.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The smallest relative size caught (the bisection's upper end), > 0.
    pub size: f64,
    /// The scenario that caught it: of the scenarios with the smallest threshold, the first.
    pub scenario: String,
}

/// One parameter's thresholds.
#[derive(Debug, Clone)]
pub struct Row {
    /// The parameter's dotted key.
    pub key: String,
    /// Whether the parameter enters the linear model of any searched scenario's car: an error of
    /// [`Bracket::largest`] changes its matrices ([`enters_model`]). A parameter that does not
    /// (the yaw inertia: the 7-DOF model has no yaw freedom) has no threshold to search for, and
    /// no scenario is run for it.
    pub in_model: bool,
    /// The parameter too small (negative error); `None`: not caught at [`Bracket::largest`].
    pub minus: Option<Detection>,
    /// The parameter too large (positive error).
    pub plus: Option<Detection>,
    /// The analytic runs the two searches made.
    pub runs: usize,
    /// Wall time of the two searches, s.
    pub seconds: f64,
}

/// The sensitivity study's result.
#[derive(Debug, Clone)]
pub struct Sensitivity {
    /// How the correct model fared in each scenario; a scenario it fails is left out of the
    /// searches (it would catch every error).
    pub correct: Vec<Judgement>,
    /// The scenarios the searches used: those that run the analytic build and pass with the
    /// correct model.
    pub searched: Vec<String>,
    /// One per parameter, in the order asked for.
    pub rows: Vec<Row>,
}

/// Whether an error of `size` in `parameter` changes the linear model of `p`'s car: its mass,
/// damping, stiffness and road matrices, gravity forces or corner arms. A parameter the matrices
/// do not read (the yaw inertia; a tyre damping of 0, which no relative error changes) cannot be
/// caught through the analytic build, whatever the scenario.
fn enters_model(p: &Prepared, (section, key): (&'static str, &'static str), size: f64) -> bool {
    let fault = Fault::Parameter(ParameterError {
        section,
        key,
        relative: size,
    });
    fault.apply(&p.vehicle).1 != crate::model::Model::new(&p.vehicle)
}

/// Whether scenario `s` catches `fault`: a pair with the analytic build does not pass.
fn caught(s: &Scenario, p: &Prepared, fault: Fault) -> bool {
    judge_fault(s, p, fault).is_some_and(|j| !j.failed.is_empty())
}

/// The smallest size that `caught` accepts between `lo` (taken as missed) and `up` (caught), to
/// within the factor `resolution`: bisection in the logarithm of the size, assuming a larger
/// error is caught whenever a smaller one is. Returns the smallest size caught.
pub fn bisect(
    mut lo: f64,
    mut up: f64,
    resolution: f64,
    mut caught: impl FnMut(f64) -> bool,
) -> f64 {
    while up / lo > resolution {
        let mid = (lo * up).sqrt();
        if caught(mid) {
            up = mid;
        } else {
            lo = mid;
        }
    }
    up
}

/// The smallest error of sign `sign` in parameter (`section`, `key`) that some scenario of
/// `cases` catches. Each scenario in turn is asked only whether it beats the best found so far
/// (caught at the best size over the resolution); if so its own threshold is bisected (in the
/// logarithm of the size) between the bracket's smallest size and that one. Counts the analytic
/// runs in `runs`.
fn search(
    cases: &[(&Scenario, &Prepared)],
    (section, key): (&'static str, &'static str),
    sign: f64,
    bracket: Bracket,
    runs: &mut usize,
) -> Option<Detection> {
    let fault = |size: f64| {
        Fault::Parameter(ParameterError {
            section,
            key,
            relative: sign * size,
        })
    };
    let mut best: Option<(f64, &Scenario)> = None;
    for &(s, p) in cases {
        let up = best.map_or(bracket.largest, |(b, _)| b / bracket.resolution);
        if up < bracket.smallest {
            break;
        }
        *runs += 1;
        if !caught(s, p, fault(up)) {
            continue;
        }
        let up = bisect(bracket.smallest, up, bracket.resolution, |size| {
            *runs += 1;
            caught(s, p, fault(size))
        });
        best = Some((up, s));
    }
    best.map(|(size, s)| Detection {
        size,
        scenario: s.name.clone(),
    })
}

/// Runs every scenario's builds once with the correct model, then for each parameter of `keys`
/// (rayon over parameters) the two bisections of [`search`]. `tick` is called after each
/// scenario's correct runs and after each parameter: `scenarios.len() + keys.len()` times.
pub fn sensitivity(
    scenarios: &[Scenario],
    keys: &[(&'static str, &'static str)],
    bracket: Bracket,
    tick: impl Fn() + Sync,
) -> Result<Sensitivity, StudyError> {
    let prepared = prepare_runs(scenarios, &tick)?;
    let correct: Vec<Judgement> = scenarios
        .iter()
        .zip(&prepared)
        .map(|(s, p)| judge(s, &p.vehicle, &p.runs, None))
        .collect();
    let cases: Vec<(&Scenario, &Prepared)> = scenarios
        .iter()
        .zip(&prepared)
        .zip(&correct)
        .filter(|((s, _), j)| j.passed && s.builds.iter().any(|b| b == analytic::NAME))
        .map(|(case, _)| case)
        .collect();
    let rows = keys
        .par_iter()
        .map(|&parameter| {
            let start = Instant::now();
            let mut runs = 0;
            // Only the scenarios whose car's model the parameter enters can catch its error.
            let cases: Vec<(&Scenario, &Prepared)> = cases
                .iter()
                .filter(|(_, p)| enters_model(p, parameter, bracket.largest))
                .copied()
                .collect();
            let minus = search(&cases, parameter, -1.0, bracket, &mut runs);
            let plus = search(&cases, parameter, 1.0, bracket, &mut runs);
            tick();
            Row {
                key: format!("{}.{}", parameter.0, parameter.1),
                in_model: !cases.is_empty(),
                minus,
                plus,
                runs,
                seconds: start.elapsed().as_secs_f64(),
            }
        })
        .collect();
    Ok(Sensitivity {
        searched: cases.iter().map(|(s, _)| s.name.clone()).collect(),
        correct,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_brackets_a_known_threshold_within_its_resolution() {
        // A detector that catches every error of at least 0.37 %: the search must return a
        // size caught, within one resolution step above the threshold.
        let threshold = 3.7e-3;
        let mut calls = 0;
        let found = bisect(1e-4, 0.5, 1.1, |size| {
            calls += 1;
            size >= threshold
        });
        assert!(found >= threshold && found <= threshold * 1.1, "{found}");
        // log2(ln(5000) / ln(1.1)) = 6.5: seven halvings of the log-bracket.
        assert_eq!(calls, 7);
    }

    #[test]
    fn the_parameters_are_the_tables_body_and_axle_keys() {
        let keys = parameters();
        assert!(keys.contains(&("body", "mass")));
        assert!(keys.contains(&("rear", "anti_roll_stiffness")));
        assert!(!keys.iter().any(|(_, k)| *k == "gravity"));
        // 8 body keys, 6 per-axle keys on each axle.
        assert_eq!(keys.len(), 8 + 2 * 6);
    }
}
