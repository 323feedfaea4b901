//! The report folder of a comparison run:
//!
//! ```text
//! <target>/summary.json          the counts and every ScenarioVerdict
//! <target>/junit.xml             one testsuite per scenario, one testcase per channel
//! <target>/index.html            one row per scenario, linking to its report
//! <target>/<scenario>/report.html
//! <target>/<scenario>/traces.csv
//! ```
//!
//! The folder is written whole into a temporary directory beside the target and renamed into
//! place at the end, so a run that fails midway leaves the previous report, or nothing, but never
//! half of one.

pub mod html;
pub mod junit;
pub mod plot;

use crate::compare::{compared_range, resample, Build, Counts, ScenarioVerdict, Trace};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Csv { path: PathBuf, source: csv::Error },
    #[error("serialising {what}: {message}")]
    Serialise { what: &'static str, message: String },
    #[error("scenarios {0:?} and {1:?} would share the report folder {2:?}")]
    FolderCollision(String, String, String),
    #[error("{0}: exists and is not a directory")]
    NotADirectory(PathBuf),
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `contents` to `path`, naming the path in any error.
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), ReportError> {
    fs::write(path, contents).map_err(io_error(path))
}

/// A small table rendered as CSV in memory, to be written with the rest of a report; `path` is
/// where it is going, for the error.
pub fn csv_text(
    path: &Path,
    header: &[String],
    records: impl IntoIterator<Item = Vec<String>>,
) -> Result<Vec<u8>, ReportError> {
    let csv_error = |source| ReportError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(header).map_err(csv_error)?;
    for record in records {
        csv.write_record(&record).map_err(csv_error)?;
    }
    csv.into_inner()
        .map_err(|e| csv_error(e.into_error().into()))
}

/// Everything the report of one scenario shows.
pub struct ScenarioReport<'a> {
    pub verdict: &'a ScenarioVerdict,
    pub reference: &'a Build<'a>,
    pub candidate: &'a Build<'a>,
    /// The scenario's settings as run (any serialisable struct through `serde_json::to_value`);
    /// shown as a flat table of dotted keys.
    pub settings: &'a serde_json::Value,
    /// Warnings of the runner, shown with those of the comparison.
    pub warnings: &'a [String],
}

/// Runs `fill` on a fresh temporary directory beside `target`, then puts that directory in
/// `target`'s place. If `fill` fails, or the swap does, the temporary directory is removed and
/// an existing `target` is left as it was.
pub fn write_atomically<F>(target: &Path, fill: F) -> Result<(), ReportError>
where
    F: FnOnce(&Path) -> Result<(), ReportError>,
{
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if target.exists() && !target.is_dir() {
        return Err(ReportError::NotADirectory(target.to_path_buf()));
    }
    fs::create_dir_all(&parent).map_err(io_error(&parent))?;
    let temp = |prefix: &str| {
        tempfile::Builder::new()
            .prefix(prefix)
            .tempdir_in(&parent)
            .map_err(io_error(&parent))
    };
    let staged = temp(".twincar-report-")?;
    fill(staged.path())?;
    if !target.exists() {
        fs::rename(staged.path(), target).map_err(io_error(target))?;
        // The directory now lives at `target`; only forget the temporary handle.
        let _ = staged.keep();
        return Ok(());
    }
    // A directory cannot be renamed over a non-empty one: move the old report into an empty
    // temporary slot (rename onto an empty directory is allowed), the new one into place, and let
    // the slot's drop delete the old report.
    let old = temp(".twincar-old-")?;
    fs::rename(target, old.path()).map_err(io_error(target))?;
    if let Err(e) = fs::rename(staged.path(), target) {
        // Put the old report back; if even that fails the old report is in `old`, which is kept
        // and named in the error.
        return match fs::rename(old.path(), target) {
            Ok(()) => {
                let _ = old.keep();
                Err(io_error(target)(e))
            }
            Err(_) => {
                let kept = old.keep();
                Err(io_error(&kept)(e))
            }
        };
    }
    let _ = staged.keep();
    Ok(())
}

/// A scenario name as a folder name: characters other than ASCII letters, digits, '-', '_' and
/// '.' become '_', and a name made only of dots gets a leading '_'.
pub fn folder_name(scenario: &str) -> String {
    let name: String = scenario
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() || name.chars().all(|c| c == '.') {
        format!("_{name}")
    } else {
        name
    }
}

/// Counts and verdicts for summary.json: the counts of scenarios and of comparisons (pairs of
/// builds) kept apart, as on the terminal and in index.html.
#[derive(Serialize)]
struct Summary<'a> {
    counts: Counts,
    comparisons: Vec<&'a ScenarioVerdict>,
}

fn serialise_error(what: &'static str) -> impl FnOnce(String) -> ReportError {
    move |message| ReportError::Serialise { what, message }
}

/// The whole report folder for `scenarios`, written atomically to `target`.
pub fn write_report(target: &Path, scenarios: &[ScenarioReport]) -> Result<(), ReportError> {
    let mut folders: BTreeMap<String, &str> = BTreeMap::new();
    for s in scenarios {
        let folder = folder_name(&s.verdict.scenario);
        if let Some(other) = folders.insert(folder.clone(), &s.verdict.scenario) {
            return Err(ReportError::FolderCollision(
                other.to_string(),
                s.verdict.scenario.clone(),
                folder,
            ));
        }
    }
    write_atomically(target, |dir| {
        let verdicts: Vec<&ScenarioVerdict> = scenarios.iter().map(|s| s.verdict).collect();
        let summary = Summary {
            counts: Counts::of(verdicts.iter().copied()),
            comparisons: verdicts.clone(),
        };
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| serialise_error("summary.json")(e.to_string()))?;
        write_file(&dir.join("summary.json"), json)?;
        let owned: Vec<ScenarioVerdict> = verdicts.iter().map(|v| (*v).clone()).collect();
        let xml =
            junit::junit_xml(&owned).map_err(|e| serialise_error("junit.xml")(e.to_string()))?;
        write_file(&dir.join("junit.xml"), xml)?;
        let rows: Vec<(&ScenarioVerdict, String)> = scenarios
            .iter()
            .map(|s| {
                let folder = folder_name(&s.verdict.scenario);
                (s.verdict, format!("{folder}/report.html"))
            })
            .collect();
        write_file(&dir.join("index.html"), html::index_html(&rows))?;
        for s in scenarios {
            let sub = dir.join(folder_name(&s.verdict.scenario));
            fs::create_dir(&sub).map_err(io_error(&sub))?;
            write_file(&sub.join("report.html"), html::scenario_html(s))?;
            write_traces_csv(&sub.join("traces.csv"), s)?;
        }
        Ok(())
    })
}

/// Writes traces.csv: `time`, then for every channel `<channel>_<reference>`,
/// `<channel>_<candidate>` and `<channel>_diff` (candidate − reference). The time is the
/// reference grid over the span both builds cover, the candidate linearly interpolated onto it.
/// When only one build has a trace, its own grid and columns are written; when neither has one,
/// no file is written. A channel missing from a build gets empty cells.
pub fn write_traces_csv(path: &Path, scenario: &ScenarioReport) -> Result<(), ReportError> {
    let channels: Vec<&str> = scenario
        .verdict
        .channels
        .iter()
        .map(|c| c.channel.as_str())
        .collect();
    let builds: Vec<(&str, &Trace)> = [scenario.reference, scenario.candidate]
        .iter()
        .filter_map(|b| b.outcome.as_ref().ok().map(|t| (b.name, t)))
        .collect();
    let Some(&(_, first)) = builds.first() else {
        return Ok(());
    };
    let grid: Vec<f64> = match builds.get(1) {
        Some((_, second)) => first.time[compared_range(first.time, second.time)].to_vec(),
        None => first.time.to_vec(),
    };
    let on_grid = |trace: &Trace, channel: &str| -> Option<Vec<f64>> {
        let s = trace.signal(channel)?;
        if s.time.len() != s.values.len() || s.time.is_empty() {
            return None;
        }
        Some(resample(s, &grid))
    };
    let mut header = vec!["time".to_string()];
    let mut columns: Vec<Option<Vec<f64>>> = Vec::new();
    for channel in &channels {
        let mut per_build = Vec::new();
        for (name, trace) in &builds {
            header.push(format!("{channel}_{name}"));
            per_build.push(on_grid(trace, channel));
        }
        let diff = match per_build.as_slice() {
            [Some(r), Some(c)] => Some(c.iter().zip(r).map(|(c, r)| c - r).collect()),
            _ => None,
        };
        columns.extend(per_build);
        if builds.len() == 2 {
            header.push(format!("{channel}_diff"));
            columns.push(diff);
        }
    }
    let csv_error = |source| ReportError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut writer = csv::Writer::from_path(path).map_err(csv_error)?;
    writer.write_record(&header).map_err(csv_error)?;
    let mut record = Vec::with_capacity(header.len());
    for (i, t) in grid.iter().enumerate() {
        record.clear();
        record.push(t.to_string());
        for column in &columns {
            record.push(column.as_ref().map_or(String::new(), |c| c[i].to_string()));
        }
        writer.write_record(&record).map_err(csv_error)?;
    }
    writer.flush().map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}
