//! The report folder of a comparison run:
//!
//! ```text
//! <target>/summary.json          the counts and every ScenarioVerdict
//! <target>/junit.xml             one testsuite per scenario, one testcase per channel
//! <target>/index.html            one row per comparison, linking to its report
//! <target>/.twincar-report       the marker: twincar wrote this folder and may replace it
//! <target>/assets/               the pages' style and scripts (uPlot, page.js), once
//! <target>/<scenario>/traces.csv every build's traces on one grid, each build once
//! <target>/<scenario>/builds/<build>.js   a build's plotted traces and PSDs, once
//! <target>/<scenario>/report.html         the comparison: its verdict and its difference
//! <target>/<scenario>/<reference>-vs-<candidate>/report.html   instead, for three builds or more
//! ```
//!
//! A build's traces are stored once per scenario however many pairs it takes part in; each pair's
//! page carries only its own difference (computed from the full traces, then decimated).
//!
//! The folder is written whole by [`crate::io::Output`]: staged beside the target and swapped in
//! at the end, so a run that fails midway leaves the previous report, or nothing, but never half
//! of one, and never replaces a folder twincar did not write.

pub mod html;
pub mod junit;
mod live;
pub mod plot;
pub mod provenance;
pub mod sine;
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
    /// The frequency a sine road excites the car at, Hz
    /// ([`crate::harness::excitation_frequency`]): the page gives each channel's gain and phase
    /// there.
    pub excitation: Option<f64>,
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

/// Evenly spaced rows a compact traces.csv keeps (besides each column's and each pair's
/// difference's extremes): a scenario of three builds (55 columns) takes 0.28–0.42 MB, against up
/// to 57 MB in full.
pub const COMPACT_ROWS: usize = 250;

/// Names a report keeps for its own files, which no scenario's folder may take.
pub(crate) const RESERVED_NAMES: [&str; 5] = [
    "index.html",
    "summary.json",
    "junit.xml",
    ASSETS,
    crate::io::MARKER,
];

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
    let assets = dir.join(ASSETS);
    fs::create_dir_all(&assets).map_err(io_error(&assets))?;
    for (name, contents) in live::ASSET_FILES {
        write_file(&assets.join(name), contents)?;
    }
    write_file(&dir.join("index.html"), html::index_html(&rows))?;
    for s in scenarios {
        let sub = dir.join(&s.folder);
        fs::create_dir_all(&sub).map_err(io_error(&sub))?;
        write_file(&sub.join("report.html"), html::scenario_html(s))?;
    }
    for pairs in by_scenario(scenarios) {
        let sub = dir.join(scenario_folder(&pairs[0].folder));
        write_traces_csv(&sub.join("traces.csv"), &pairs, traces)?;
        let Some(columns) = Columns::of_scenario(&pairs) else {
            continue;
        };
        let builds = sub.join(BUILDS);
        fs::create_dir_all(&builds).map_err(io_error(&builds))?;
        for (k, name) in columns.builds.iter().enumerate() {
            write_file(
                &builds.join(build_script(name)),
                live::build_script(&columns, k),
            )?;
        }
    }
    Ok(out.commit()?)
}

/// The report's folder of the page scripts and styles every page loads (uPlot, the page's
/// script), written once rather than into each of 47 pages (60 kB each).
pub(crate) const ASSETS: &str = "assets";

/// A scenario folder's folder of its builds' plotted traces, one script per build, which each of
/// the scenario's pair pages loads: a build's traces are stored once however many pairs it is in.
pub(crate) const BUILDS: &str = "builds";

/// The file name of a build's plotted traces in [`BUILDS`].
pub(crate) fn build_script(build: &str) -> String {
    format!("{}.js", folder_name(build))
}

/// The scenario's folder of a page's folder (from [`report_folder`]): its first component.
pub(crate) fn scenario_folder(folder: &str) -> &str {
    folder.split('/').next().unwrap_or(folder)
}

/// The reports grouped by scenario folder, in their order: the pairs of one scenario together.
fn by_scenario<'r, 'a>(scenarios: &'r [ScenarioReport<'a>]) -> Vec<Vec<&'r ScenarioReport<'a>>> {
    let mut groups: Vec<Vec<&ScenarioReport>> = Vec::new();
    for s in scenarios {
        let folder = scenario_folder(&s.folder);
        match groups
            .iter_mut()
            .find(|g| scenario_folder(&g[0].folder) == folder)
        {
            Some(group) => group.push(s),
            None => groups.push(vec![s]),
        }
    }
    groups
}

/// Compared channels of builds on one time grid: the first build's grid over the span every
/// build covers (the others linearly interpolated onto it). A pair's columns ([`Columns::of`])
/// give its difference and its page's read-out; a scenario's ([`Columns::of_scenario`]) give
/// traces.csv and each build's plotted traces.
pub(crate) struct Columns<'a> {
    /// The builds that have a trace, in order (a pair's reference first).
    pub builds: Vec<&'a str>,
    /// The common time grid, s.
    pub grid: Vec<f64>,
    /// Per channel (in the verdict's order): its name, its unit, each build's values on the grid
    /// (`None` when that build lacks the channel) and, for a pair, candidate − reference.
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
    /// The columns of one compared pair, with its difference computed from the full traces;
    /// `None` when neither build has a trace or they share no span.
    pub(crate) fn of(pair: &ScenarioReport<'a>) -> Option<Self> {
        let mut columns = Self::on_grid(&[pair.reference, pair.candidate], pair.verdict)?;
        for c in &mut columns.channels {
            c.diff = match c.per_build.as_slice() {
                [Some(r), Some(c)] => Some(c.iter().zip(r).map(|(c, r)| c - r).collect()),
                _ => None,
            };
        }
        Some(columns)
    }

    /// The columns of every build of a scenario's `pairs`, each build once, in the order the
    /// pairs name them.
    pub(crate) fn of_scenario(pairs: &[&ScenarioReport<'a>]) -> Option<Self> {
        let mut builds: Vec<&Build> = Vec::new();
        for p in pairs {
            for b in [p.reference, p.candidate] {
                if !builds.iter().any(|k| k.name == b.name) {
                    builds.push(b);
                }
            }
        }
        Self::on_grid(&builds, pairs.first()?.verdict)
    }

    fn on_grid(builds: &[&Build<'a>], verdict: &'a ScenarioVerdict) -> Option<Self> {
        let builds: Vec<(&str, &Trace)> = builds
            .iter()
            .filter_map(|b| b.outcome.as_ref().ok().map(|t| (b.name, t)))
            .collect();
        let &(_, first) = builds.first()?;
        let span = builds.iter().fold(0..first.time.len(), |span, (_, t)| {
            let r = compared_range(first.time, t.time);
            span.start.max(r.start)..span.end.min(r.end)
        });
        let grid: Vec<f64> = first.time.get(span)?.to_vec();
        if grid.is_empty() {
            return None;
        }
        let on_grid = |trace: &Trace, channel: &str| -> Option<Vec<f64>> {
            let s = trace.signal(channel)?;
            if s.time.len() != s.values.len() || s.time.is_empty() {
                return None;
            }
            Some(resample(s, &grid))
        };
        let channels = verdict
            .channels
            .iter()
            .map(|c| {
                let name = c.channel.as_str();
                Column {
                    name,
                    unit: crate::channels::unit_of(name).unwrap_or(""),
                    per_build: builds.iter().map(|(_, t)| on_grid(t, name)).collect(),
                    diff: None,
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

/// Writes a scenario's traces.csv: `time`, then for every channel `<channel>_<build>` of each
/// build of its `pairs` (each once), on the grid of [`Columns::of_scenario`]. The difference of
/// two builds is the difference of their columns (every value is written to the last digit); the
/// compact rows keep the rows of each pair's largest and smallest difference besides each
/// column's extremes. When no build has a trace, no file is written. A channel missing from a
/// build gets empty cells. Headers carry units (`roll_acc_analytic [rad/s^2]`); `traces` picks
/// every row or the compact selection.
pub fn write_traces_csv(
    path: &Path,
    pairs: &[&ScenarioReport],
    traces: TracesMode,
) -> Result<(), ReportError> {
    let Some(all) = Columns::of_scenario(pairs) else {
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
    }
    let grid = &all.grid;
    let rows = match traces {
        TracesMode::Full => (0..grid.len()).collect(),
        TracesMode::Compact => {
            let index = |name: &str| all.builds.iter().position(|b| *b == name);
            let differences: Vec<Vec<f64>> = pairs
                .iter()
                .filter_map(|p| Some((index(p.reference.name)?, index(p.candidate.name)?)))
                .flat_map(|(r, c)| {
                    all.channels.iter().filter_map(move |k| {
                        let (r, c) = (k.per_build[r].as_ref()?, k.per_build[c].as_ref()?);
                        Some(c.iter().zip(r).map(|(c, r)| c - r).collect())
                    })
                })
                .collect();
            compact_rows(
                grid.len(),
                columns.iter().copied().flatten().chain(&differences),
            )
        }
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
