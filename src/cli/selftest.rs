//! `twincar selftest [PATHS…]`: the mutation self-test. Each known fault is injected into the
//! build it names (the analytic build's equations, the nonlinear build's parts) and the shipped
//! scenarios must catch every one, while the correct builds pass them all; otherwise the
//! comparison is too lax (or too strict) to trust.

use super::Outcome;
use crate::compare::format_value;
use crate::report::text::table;
use crate::study::{self, sensitivity, FaultResult, FAULTS};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario files or folders to search for them.
    #[arg(default_value = "scenarios")]
    pub paths: Vec<PathBuf>,
    /// Only the scenarios whose run lasts at most 6 s (the bumps; no long sines or measured
    /// roads), for a fast check while editing.
    #[arg(long)]
    pub quick: bool,
    /// Also list every scenario that caught each fault with all its failed channels.
    #[arg(long)]
    pub verbose: bool,
    /// Instead of the faults: for each vehicle parameter, the smallest relative error injected
    /// into the analytic build that the scenarios catch, each sign, by bisection.
    #[arg(long)]
    pub sensitivity: bool,
    /// With --sensitivity: only these parameters (dotted keys, comma-separated:
    /// body.mass,front.damping).
    #[arg(long, value_delimiter = ',', requires = "sensitivity")]
    pub parameters: Vec<String>,
    /// Threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// Longest scenario run `--quick` keeps, s: the bump scenarios (5 s) and nothing of the long sines
/// and measured roads.
const QUICK_DURATION: f64 = 6.0;

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let scenarios = super::check::load_all(&args.paths)?;
    let (mut scenarios, skipped) = study::selftest_scenarios(scenarios);
    for s in &skipped {
        println!("skipped {s}");
    }
    if args.quick {
        let mut long = Vec::new();
        for s in std::mem::take(&mut scenarios) {
            let (_, inputs) = study::prepare(&s)?;
            if inputs.time(inputs.len().saturating_sub(1)) <= QUICK_DURATION {
                scenarios.push(s);
            } else {
                long.push(s.name);
            }
        }
        if !long.is_empty() {
            println!(
                "--quick: left out {} (longer than {QUICK_DURATION} s)",
                long.join(", ")
            );
        }
    }
    anyhow::ensure!(
        !scenarios.is_empty(),
        "no scenario under {:?} compares two internal builds",
        args.paths
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    if args.sensitivity {
        return pool.install(|| sensitivity(&scenarios, &args.parameters));
    }
    let runs = scenarios.len() * (1 + FAULTS.len());
    let bar = super::progress::bar(runs as u64, super::progress::RUNS);
    bar.set_prefix("selftest");
    let result = pool.install(|| study::selftest(&scenarios, &FAULTS, || bar.inc(1)));
    bar.finish_and_clear();
    let result = result?;

    let mut rows = vec![[
        "fault",
        "build",
        "caught?",
        "scenarios",
        "channels failed most often",
    ]
    .map(String::from)
    .to_vec()];
    let all = || std::iter::once(&result.correct).chain(&result.faults);
    rows.extend(all().map(row));
    print!("{}", table(&rows));
    if args.verbose {
        all().for_each(|f| print!("{}", details(f)));
    }
    let caught = result.faults.iter().filter(|f| f.caught()).count();
    println!(
        "{caught}/{} faults caught over {} scenarios; correct model: {}",
        result.faults.len(),
        scenarios.len(),
        correct_model(&result.correct.judgements)
    );
    Ok(if result.passed() {
        Outcome::Success
    } else {
        Outcome::Disagreement
    })
}

/// The fault, whether it was caught, by how many scenarios, and the channels that failed most
/// often (build errors counted as the channel `error`).
fn row(f: &FaultResult) -> Vec<String> {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for j in f.caught_by() {
        for failed in &j.failed {
            let name = if failed.starts_with("error") {
                "error"
            } else {
                failed.as_str()
            };
            match counts.iter_mut().find(|(c, _)| c == name) {
                Some((_, n)) => *n += 1,
                None => counts.push((name.to_string(), 1)),
            }
        }
    }
    // Stable: equally frequent channels keep the channel order.
    counts.sort_by_key(|(_, n)| std::cmp::Reverse(*n));
    let mut channels: Vec<String> = counts.iter().take(4).map(|(c, _)| c.clone()).collect();
    if counts.len() > 4 {
        channels.push(format!("+{}", counts.len() - 4));
    }
    let caught = match (f.fault, f.caught()) {
        // For the correct model "caught" is a false alarm.
        (None, true) => "FALSE ALARM",
        (None, false) => "-",
        (Some(_), true) => "yes",
        (Some(_), false) => "NO",
    };
    vec![
        study::fault_label(f.fault),
        f.fault.map_or("-", |fault| fault.build()).into(),
        caught.into(),
        format!("{}/{}", f.caught_by().count(), f.judgements.len()),
        channels.join(" "),
    ]
}

/// One line per scenario that caught the fault, with every failed channel.
fn details(f: &FaultResult) -> String {
    f.caught_by()
        .map(|j| {
            format!(
                "  {}: {}: {}\n",
                study::fault_label(f.fault),
                j.scenario,
                j.failed.join(" ")
            )
        })
        .collect()
}

/// `--sensitivity`: the table of detection thresholds, parameter by parameter.
fn sensitivity(
    scenarios: &[crate::scenario::Scenario],
    only: &[String],
) -> anyhow::Result<Outcome> {
    let all = sensitivity::parameters();
    let keys: Vec<(&str, &str)> = if only.is_empty() {
        all
    } else {
        only.iter()
            .map(|k| {
                all.iter()
                    .find(|(s, f)| format!("{s}.{f}") == *k)
                    .copied()
                    .ok_or_else(|| {
                        let names: Vec<String> =
                            all.iter().map(|(s, f)| format!("{s}.{f}")).collect();
                        anyhow::anyhow!(
                            "--parameters: unknown parameter `{k}`: use one of {}",
                            names.join(", ")
                        )
                    })
            })
            .collect::<anyhow::Result<_>>()?
    };
    let bar = super::progress::bar((scenarios.len() + keys.len()) as u64, super::progress::RUNS);
    bar.set_prefix("sensitivity");
    let bracket = sensitivity::DEFAULT_BRACKET;
    let result = sensitivity::sensitivity(scenarios, &keys, bracket, || bar.inc(1));
    bar.finish_and_clear();
    let result = result?;
    let percent = |d: &Option<sensitivity::Detection>| match d {
        Some(d) if d.size <= bracket.smallest * bracket.resolution => {
            format!("<= {} %", format_value(100.0 * d.size))
        }
        Some(d) => format!("{} %", format_value(100.0 * d.size)),
        None => format!("> {} %", format_value(100.0 * bracket.largest)),
    };
    let by =
        |d: &Option<sensitivity::Detection>| d.as_ref().map_or("-".into(), |d| d.scenario.clone());
    let mut rows = vec![[
        "parameter",
        "-error",
        "caught by",
        "+error",
        "caught by",
        "runs",
        "time",
    ]
    .map(String::from)
    .to_vec()];
    rows.extend(result.rows.iter().map(|r| {
        let threshold = |d| {
            if r.in_model {
                percent(d)
            } else {
                "not in the model".into()
            }
        };
        vec![
            r.key.clone(),
            threshold(&r.minus),
            by(&r.minus),
            threshold(&r.plus),
            by(&r.plus),
            r.runs.to_string(),
            format!("{:.1} s", r.seconds),
        ]
    }));
    print!("{}", table(&rows));
    let worst = result
        .rows
        .iter()
        .filter(|r| r.in_model)
        .flat_map(|r| [(&r.minus, r), (&r.plus, r)])
        .map(|(d, r)| (d.as_ref().map_or(f64::INFINITY, |d| d.size), &r.key))
        .fold(None, |acc: Option<(f64, &String)>, x| match acc {
            Some(a) if a.0 >= x.0 => Some(a),
            _ => Some(x),
        });
    if let Some((size, key)) = worst {
        let size = if size.is_finite() {
            format!("{} %", format_value(100.0 * size))
        } else {
            format!("> {} %", format_value(100.0 * bracket.largest))
        };
        println!(
            "{} parameters over {} scenarios with the analytic build: largest threshold {size} ({key}); \
             resolution {} %; correct model: {}",
            result.rows.len(),
            result.searched.len(),
            format_value(100.0 * (bracket.resolution - 1.0)),
            correct_model(&result.correct)
        );
    }
    let absent: Vec<&str> = result
        .rows
        .iter()
        .filter(|r| !r.in_model)
        .map(|r| r.key.as_str())
        .collect();
    if !absent.is_empty() {
        println!(
            "not in the model: {}: an error of {} % leaves the linear model's matrices of every \
             scenario's car unchanged, so no scenario can catch it",
            absent.join(", "),
            format_value(100.0 * bracket.largest)
        );
    }
    Ok(if result.correct.iter().all(|j| j.passed) {
        Outcome::Success
    } else {
        Outcome::Disagreement
    })
}

/// How the correct model fared: `passes all`, or `FAILS` and the scenarios it fails.
fn correct_model(judgements: &[study::Judgement]) -> String {
    let failing: Vec<&str> = judgements
        .iter()
        .filter(|j| !j.passed)
        .map(|j| j.scenario.as_str())
        .collect();
    if failing.is_empty() {
        "passes all".to_string()
    } else {
        format!("FAILS {}", failing.join(", "))
    }
}
