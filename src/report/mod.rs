//! The report folder of a comparison run:
//!
//! ```text
//! <target>/summary.json          the counts and every ScenarioVerdict
//! <target>/junit.xml             one testsuite per scenario, one testcase per channel
//! <target>/index.html            one row per scenario, linking to its report
//! <target>/.twincar-report       the marker: twincar wrote this folder and may replace it
//! <target>/<scenario>/report.html
//! <target>/<scenario>/traces.csv
//! <target>/<scenario>/<reference>-vs-<candidate>/…   instead, for scenarios of three or more builds
//! ```
//!
//! The folder is written whole by [`crate::io::Output`]: staged beside the target and swapped in
//! at the end, so a run that fails midway leaves the previous report, or nothing, but never half
//! of one, and never replaces a folder twincar did not write.

pub mod html;
pub mod junit;
mod live;
pub mod plot;
pub mod provenance;
pub mod text;

use crate::channels::format_number;
use crate::compare::{compared_range, resample, Build, Counts, ScenarioVerdict, Trace};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Reading or writing a report file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A CSV file of the report could not be written.
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV writer's error.
        source: csv::Error,
    },
    /// A value could not be turned into JSON.
    #[error("serialising {what}: {message}")]
    Serialise {
        /// What was being serialised.
        what: &'static str,
        /// The serialiser's message.
        message: String,
    },
    /// Two scenarios (by name) whose report folders would have the same name (the third).
    #[error("scenarios {0:?} and {1:?} would share the report folder {2:?}")]
    FolderCollision(String, String, String),
    /// The report folder could not be staged or put in place.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `contents` to `path`, naming the path in any error.
pub(crate) fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), ReportError> {
    fs::write(path, contents).map_err(io_error(path))
}

/// A small table rendered as CSV in memory, to be written with the rest of a report; `path` is
/// where it is going, for the error.
pub(crate) fn csv_text(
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
    /// The comparison's verdict.
    pub verdict: &'a ScenarioVerdict,
    /// The reference build's outcome.
    pub reference: &'a Build<'a>,
    /// The candidate build's outcome.
    pub candidate: &'a Build<'a>,
    /// The scenario's settings as run (any serialisable struct through `serde_json::to_value`);
    /// shown as a flat table of dotted keys.
    pub settings: &'a serde_json::Value,
    /// Warnings of the runner, shown with those of the comparison.
    pub warnings: &'a [String],
    /// Its folder inside the report, from [`report_folder`].
    pub folder: String,
}

/// What traces.csv of each scenario holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum TracesMode {
    /// At most [`COMPACT_ROWS`] evenly spaced rows plus every row where a column reaches its
    /// largest or smallest value, so that no peak is lost: what a CI keeps.
    #[default]
    Compact,
    /// Every sample of the compared span.
    Full,
}

/// Evenly spaced rows a compact traces.csv keeps (besides each column's extremes): at 55 columns
/// about 0.3 MB a scenario, against up to 57 MB in full.
pub const COMPACT_ROWS: usize = 250;

/// Names a report keeps for its own files, which no scenario's folder may take.
pub(crate) const RESERVED_NAMES: [&str; 4] =
    ["index.html", "summary.json", "junit.xml", crate::io::MARKER];

/// The longest file name most file systems take, in bytes.
pub(crate) const NAME_MAX: usize = 255;

/// The folder of one compared pair inside the report: `<scenario>/`, or with three builds or more
/// `<scenario>/<reference>-vs-<candidate>/`.
pub fn report_folder(scenario: &str, pair: Option<(&str, &str)>) -> String {
    match pair {
        None => folder_name(scenario),
        Some((r, c)) => format!(
            "{}/{}",
            folder_name(scenario),
            folder_name(&format!("{r}-vs-{c}"))
        ),
    }
}

/// Whether `name` (a scenario's, or a pair's `<reference>-vs-<candidate>`) can be a folder of the
/// report: not one of the report's own files, and short enough for a file name.
pub(crate) fn check_folder_name(name: &str) -> Result<(), FolderNameError> {
    let folder = folder_name(name);
    if RESERVED_NAMES.contains(&folder.as_str()) {
        return Err(FolderNameError::Reserved {
            name: name.to_string(),
            folder,
        });
    }
    if folder.len() > NAME_MAX {
        return Err(FolderNameError::TooLong {
            name: name.to_string(),
            bytes: folder.len(),
        });
    }
    Ok(())
}

/// A name that cannot be a folder of the report.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub(crate) enum FolderNameError {
    #[error(
        "`{name}` would be the folder `{folder}` of the report, a name the report keeps for its \
         own file; choose another name"
    )]
    Reserved { name: String, folder: String },
    #[error("`{name}` is {bytes} bytes as a folder name; file names are limited to {NAME_MAX}")]
    TooLong { name: String, bytes: usize },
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

/// The whole report folder for `scenarios`, written into `out` and put in place.
pub fn write_report(
    out: crate::io::Output,
    scenarios: &[ScenarioReport],
    traces: TracesMode,
) -> Result<(), ReportError> {
    let mut folders: BTreeMap<&str, &str> = BTreeMap::new();
    for s in scenarios {
        if let Some(other) = folders.insert(&s.folder, &s.verdict.scenario) {
            return Err(ReportError::FolderCollision(
                other.to_string(),
                s.verdict.scenario.clone(),
                s.folder.clone(),
            ));
        }
    }
    let dir = out.dir();
    let verdicts: Vec<&ScenarioVerdict> = scenarios.iter().map(|s| s.verdict).collect();
    let summary = Summary {
        counts: Counts::of(verdicts.iter().copied()),
        comparisons: verdicts.clone(),
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| serialise_error("summary.json")(e.to_string()))?;
    write_file(&dir.join("summary.json"), json)?;
    let owned: Vec<ScenarioVerdict> = verdicts.iter().map(|v| (*v).clone()).collect();
    let xml = junit::junit_xml(&owned).map_err(|e| serialise_error("junit.xml")(e.to_string()))?;
    write_file(&dir.join("junit.xml"), xml)?;
    let rows: Vec<(&ScenarioVerdict, String)> = scenarios
        .iter()
        .map(|s| (s.verdict, format!("{}/report.html", s.folder)))
        .collect();
    write_file(&dir.join("index.html"), html::index_html(&rows))?;
    for s in scenarios {
        let sub = dir.join(&s.folder);
        fs::create_dir_all(&sub).map_err(io_error(&sub))?;
        write_file(&sub.join("report.html"), html::scenario_html(s))?;
        write_traces_csv(&sub.join("traces.csv"), s, traces)?;
    }
    Ok(out.commit()?)
}

/// Every compared channel of a scenario on one time grid: the reference grid over the span both
/// builds cover (the candidate linearly interpolated onto it), or the one build's own grid when
/// only one has a trace. traces.csv and the page's plots read it, so they show the same samples.
pub(crate) struct Columns<'a> {
    /// The builds that have a trace, reference first.
    pub builds: Vec<&'a str>,
    /// The common time grid, s.
    pub grid: Vec<f64>,
    /// Per channel (in the verdict's order): its name, its unit, each build's values on the grid
    /// (`None` when that build lacks the channel) and, with two builds, candidate − reference.
    pub channels: Vec<Column<'a>>,
}

/// One channel of [`Columns`].
pub(crate) struct Column<'a> {
    pub name: &'a str,
    pub unit: &'static str,
    pub per_build: Vec<Option<Vec<f64>>>,
    pub diff: Option<Vec<f64>>,
}

impl<'a> Columns<'a> {
    /// The columns of `scenario`; `None` when neither build has a trace.
    pub(crate) fn of(scenario: &ScenarioReport<'a>) -> Option<Self> {
        let builds: Vec<(&str, &Trace)> = [scenario.reference, scenario.candidate]
            .into_iter()
            .filter_map(|b| b.outcome.as_ref().ok().map(|t| (b.name, t)))
            .collect();
        let &(_, first) = builds.first()?;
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
        let channels = scenario
            .verdict
            .channels
            .iter()
            .map(|c| {
                let name = c.channel.as_str();
                let per_build: Vec<Option<Vec<f64>>> =
                    builds.iter().map(|(_, t)| on_grid(t, name)).collect();
                let diff = match per_build.as_slice() {
                    [Some(r), Some(c)] => Some(c.iter().zip(r).map(|(c, r)| c - r).collect()),
                    _ => None,
                };
                Column {
                    name,
                    unit: crate::channels::unit_of(name).unwrap_or(""),
                    per_build,
                    diff,
                }
            })
            .collect();
        Some(Columns {
            builds: builds.iter().map(|(n, _)| *n).collect(),
            grid,
            channels,
        })
    }
}

/// Writes traces.csv: `time`, then for every channel `<channel>_<reference>`,
/// `<channel>_<candidate>` and `<channel>_diff` (candidate − reference), on the grid of
/// [`Columns`]. When neither build has a trace, no file is written. A channel missing from a
/// build gets empty cells. Headers carry units (`roll_acc_analytic [rad/s^2]`); `traces` picks
/// every row or the compact selection.
pub fn write_traces_csv(
    path: &Path,
    scenario: &ScenarioReport,
    traces: TracesMode,
) -> Result<(), ReportError> {
    let Some(all) = Columns::of(scenario) else {
        return Ok(());
    };
    let mut header = vec![crate::channels::column_header("time", "s")];
    let mut columns: Vec<&Option<Vec<f64>>> = Vec::new();
    for c in &all.channels {
        for (name, values) in all.builds.iter().zip(&c.per_build) {
            header.push(crate::channels::column_header(
                &format!("{}_{name}", c.name),
                c.unit,
            ));
            columns.push(values);
        }
        if all.builds.len() == 2 {
            header.push(crate::channels::column_header(
                &format!("{}_diff", c.name),
                c.unit,
            ));
            columns.push(&c.diff);
        }
    }
    let grid = &all.grid;
    let rows = match traces {
        TracesMode::Full => (0..grid.len()).collect(),
        TracesMode::Compact => compact_rows(grid.len(), columns.iter().copied().flatten()),
    };
    let csv_error = |source| ReportError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let file = fs::File::create(path).map_err(io_error(path))?;
    let mut writer = csv::Writer::from_writer(std::io::BufWriter::with_capacity(1 << 16, file));
    writer.write_record(&header).map_err(csv_error)?;
    let mut record = Vec::with_capacity(header.len());
    for i in rows {
        record.clear();
        record.push(format_number(grid[i]));
        for column in &columns {
            record.push(
                column
                    .as_ref()
                    .map_or(String::new(), |c| format_number(c[i])),
            );
        }
        writer.write_record(&record).map_err(csv_error)?;
    }
    writer.flush().map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The rows of a compact table of `len` rows: [`COMPACT_ROWS`] evenly spaced ones, the first and
/// last, and for every column the rows of its largest and smallest value, in order.
pub fn compact_rows<'a>(len: usize, columns: impl IntoIterator<Item = &'a Vec<f64>>) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    let stride = len.div_ceil(COMPACT_ROWS).max(1);
    let mut rows: Vec<usize> = (0..len).step_by(stride).chain([len - 1]).collect();
    for column in columns {
        let by_value = |a: &(usize, &f64), b: &(usize, &f64)| a.1.total_cmp(b.1);
        let finite = || column.iter().enumerate().filter(|(_, v)| v.is_finite());
        rows.extend(finite().max_by(by_value).map(|(i, _)| i));
        rows.extend(finite().min_by(by_value).map(|(i, _)| i));
    }
    rows.sort_unstable();
    rows.dedup();
    rows
}
