//! `twincar check [PATHS…]`: every scenario through its builds, a verdict table, a report, and the
//! exit code CI gates on.

use super::{progress, Outcome};
use crate::compare::{Check, Counts, Status};
use crate::engine::external::ExternalSettings;
use crate::harness::{self, Overrides};
use crate::report::{self, ScenarioReport};
use crate::scenario::{self, Scenario};
use crate::warning::{self, BuildWarning};
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario files or folders to search for them.
    #[arg(default_value = "scenarios")]
    pub paths: Vec<PathBuf>,
    /// Where the report folder goes. It replaces a folder only if that is empty or an earlier
    /// report (which holds the marker `.twincar-report`); any other folder is refused.
    #[arg(long, default_value = "reports/check")]
    pub out: PathBuf,
    /// What each scenario's traces.csv holds: `compact` (250 evenly spaced rows plus every
    /// column's extremes) or `full` (every sample).
    #[arg(long, value_enum, default_value_t = report::TracesMode::Compact)]
    pub traces: report::TracesMode,
    /// Scenarios run at once (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No report folder, only the verdict table and the exit code.
    #[arg(long)]
    pub(crate) no_report: bool,
    /// Also run the external commands of scenarios found by searching a folder (those of
    /// scenario files named on the command line always run).
    #[arg(long)]
    pub(crate) allow_external: bool,
    /// Keep each external build's work folder (inputs, traces, stderr.txt) under
    /// DIR/<scenario>/ instead of deleting it.
    #[arg(long, value_name = "DIR")]
    pub keep_work: Option<PathBuf>,
}

/// Loads every scenario first, so a bad file stops the run before any build is started; each
/// with whether the user named its file.
pub(crate) fn load_found(paths: &[PathBuf]) -> anyhow::Result<Vec<(Scenario, bool)>> {
    let files = scenario::discover(paths)?;
    anyhow::ensure!(!files.is_empty(), "no scenario files under {:?}", paths);
    let scenarios = files
        .iter()
        .map(|f| Scenario::load(&f.path).map(|s| (s, f.named)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(scenarios)
}

/// [`load_found`] for commands that run no external build.
pub(crate) fn load_all(paths: &[PathBuf]) -> anyhow::Result<Vec<Scenario>> {
    Ok(load_found(paths)?.into_iter().map(|(s, _)| s).collect())
}

/// The consent rule applied before any build starts: refused commands stop the run (exit 2)
/// naming each with its file; granted ones are printed before they run.
pub(crate) fn consent_to_external<'a>(
    scenarios: impl IntoIterator<Item = (&'a Scenario, bool)>,
    allow: bool,
) -> anyhow::Result<()> {
    for request in crate::engine::external::consent(scenarios, allow)? {
        println!("running external command {request}");
    }
    Ok(())
}

/// Runs the scenarios in parallel with a progress bar; outcomes keep the scenarios' order.
pub(crate) fn run_all(
    scenarios: &[Scenario],
    overrides: &Overrides,
    jobs: Option<usize>,
    label: &str,
) -> anyhow::Result<Vec<harness::Outcome>> {
    let bar = progress::bar(scenarios.len() as u64, progress::RUNS);
    bar.set_prefix(label.to_string());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()?;
    let outcomes = pool.install(|| {
        scenarios
            .par_iter()
            .map(|s| {
                bar.set_message(s.name.clone());
                let outcome = harness::run(s, overrides);
                bar.inc(1);
                outcome
            })
            .collect::<Result<Vec<_>, _>>()
    });
    bar.finish_and_clear();
    Ok(outcomes?)
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let found = load_found(&args.paths)?;
    consent_to_external(
        found.iter().map(|(s, named)| (s, *named)),
        args.allow_external,
    )?;
    let mut scenarios: Vec<Scenario> = found.into_iter().map(|(s, _)| s).collect();
    if let Some(keep) = &args.keep_work {
        for s in &mut scenarios {
            let folder = keep.join(&s.name);
            s.catalogue
                .settings_mut::<ExternalSettings>()
                .for_each(|e| e.keep_work = Some(folder.clone()));
        }
    }
    // Refused before any build runs.
    let out = (!args.no_report)
        .then(|| crate::io::Output::folder(&args.out))
        .transpose()?;
    let outcomes = run_all(&scenarios, &Overrides::default(), args.jobs, "check")?;
    print!("{}", verdict_table(&outcomes));
    if let Some(out) = out {
        write_reports(out, &outcomes, args.traces)?;
        println!("report: {}", args.out.join("index.html").display());
    }
    Ok(exit_outcome(&outcomes))
}

/// 2 (an error) beats 1 (a disagreement) beats 0.
pub(crate) fn exit_outcome(outcomes: &[harness::Outcome]) -> Outcome {
    let statuses: Vec<Status> = outcomes.iter().map(harness::Outcome::status).collect();
    if statuses.iter().any(|s| matches!(s, Status::Error(_))) {
        Outcome::Error
    } else if statuses.contains(&Status::Fail) {
        Outcome::Disagreement
    } else {
        Outcome::Success
    }
}

/// One line per compared pair: verdict, validity flags, the worst NRMSE and its channel, what
/// failed; then the counts, and one line per warning (the same excursion seen by several builds
/// and corners merged into one, `warning::merge`) with each flag's meaning once.
pub(crate) fn verdict_table(outcomes: &[harness::Outcome]) -> String {
    let mut rows = vec![[
        "scenario".to_string(),
        "builds".to_string(),
        "verdict".to_string(),
        "warning".to_string(),
        "worst nrmse".to_string(),
        "failed".to_string(),
    ]];
    for o in outcomes {
        for v in &o.verdicts {
            let worst = v
                .channels
                .iter()
                // Zero channels are judged by their floor, not by NRMSE (docs/metrics.md).
                .filter_map(|c| {
                    c.metrics
                        .as_ref()
                        .filter(|m| m.reference_range > c.limits.floor)
                        .map(|m| (m.nrmse, &c.channel))
                })
                .fold(None, |acc: Option<(f64, &String)>, (x, c)| match acc {
                    Some((y, _)) if y >= x => acc,
                    _ => Some((x, c)),
                });
            let failed: Vec<String> = v
                .channels
                .iter()
                .filter(|c| c.status != Status::Pass)
                .map(|c| match c.failures.first() {
                    Some(f) => format!("{} ({})", c.channel, f.reason),
                    None => c.channel.clone(),
                })
                .collect();
            let detail = match (&v.status, v.linearisation_reading()) {
                (Status::Error(message), _) => message.clone(),
                (_, Some(reading)) => format!("{} check: {reading}", v.check.label()),
                _ if failed.len() > 3 => {
                    format!("{}, … {} channels", failed[..3].join(", "), failed.len())
                }
                _ => failed.join(", "),
            };
            let flag = warning::flag(&v.validity);
            rows.push([
                o.scenario.name.clone(),
                format!("{} vs {}", v.reference, v.candidate),
                v.label().to_uppercase(),
                if flag.is_empty() { "-".into() } else { flag },
                worst.map_or("-".into(), |(x, c)| {
                    format!("{} {c}", crate::compare::format_value(x))
                }),
                detail,
            ]);
        }
    }
    let mut out = crate::report::text::table(&rows);
    let counts = Counts::of(outcomes.iter().flat_map(|o| &o.verdicts));
    out.push_str(&format!("{counts}\n"));
    for (o, a) in outcomes.iter().filter_map(|o| Some((o, o.attribution()?))) {
        out.push_str(&format!("cause: {}: {}\n", o.scenario.name, a.text));
    }
    let all: Vec<BuildWarning> = outcomes.iter().flat_map(|o| o.warnings.clone()).collect();
    let mut lines = Vec::new();
    for o in outcomes {
        lines.extend(
            warning::merge(&o.warnings)
                .iter()
                .map(|m| format!("  {}: {m}", o.scenario.name)),
        );
        for v in &o.verdicts {
            lines.extend(v.warnings.iter().map(|w| format!("  {}: {w}", v.scenario)));
        }
        if !o.verdicts.is_empty() && o.verdicts.iter().all(|v| v.check == Check::Linearisation) {
            lines.push(format!(
                "  {}: no equation check: every comparison is a linearisation check, so nothing \
                 in this scenario guards the equations (add a second exact build, or set \
                 `linearise = true`)",
                o.scenario.name
            ));
        }
    }
    if !lines.is_empty() {
        out.push_str(
            "warnings (they do not change a verdict: docs/metrics.md, \"Validity warnings\"):\n",
        );
        for kind in warning::kinds(&all) {
            out.push_str(&format!("  {}: {}\n", kind.label(), kind.meaning()));
        }
        for line in lines {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

/// The report folder of these outcomes, written into `out` and put in place.
pub(crate) fn write_reports(
    out: crate::io::Output,
    outcomes: &[harness::Outcome],
    traces: report::TracesMode,
) -> anyhow::Result<()> {
    let builds: Vec<Vec<crate::compare::Build>> = outcomes
        .iter()
        .map(|o| {
            o.runs
                .iter()
                .map(|(n, t)| harness::as_build(n, t))
                .collect()
        })
        .collect();
    let settings: Vec<serde_json::Value> = outcomes
        .iter()
        .map(|o| o.scenario.settings_json())
        .collect();
    let mut reports = Vec::new();
    for (k, o) in outcomes.iter().enumerate() {
        let excitation = harness::excitation_frequency(&o.scenario);
        for (v, (i, j)) in o.verdicts.iter().zip(harness::pairs(o.runs.len())) {
            let pair = (o.runs.len() > 2).then(|| (o.runs[i].0.as_str(), o.runs[j].0.as_str()));
            reports.push(ScenarioReport {
                folder: report::report_folder(&o.scenario.name, pair),
                verdict: v,
                reference: &builds[k][i],
                candidate: &builds[k][j],
                settings: &settings[k],
                // The runs' validity warnings are already in each verdict (harness::compare_runs).
                warnings: &[],
                excitation,
            });
        }
    }
    report::write_report(out, &reports, traces)?;
    Ok(())
}
