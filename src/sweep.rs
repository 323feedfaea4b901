//! Parameter sweeps: one scenario run over a grid (or a zipped list) of vehicle parameter values,
//! a table of per-point figures and agreement, and shards of that table that a cluster scheduler
//! can spread and `merge` joins back.
//!
//! A sweep file:
//!
//! ```toml
//! scenario = "../sedan-bump-left.toml"
//! mode = "grid"                 # or "zip": entries advance together
//! [run]                         # optional
//! builds = ["analytic"]         # default: the scenario's builds; the first is the reference
//! plot = "rms_heave_acc"        # the figure plotted against the first varied key
//! [[vary]]
//! key = "front.damping"
//! scale = { from = 0.6, to = 1.4, steps = 9 }   # or factors = [...], range = {...}, values = [...]
//! ```
//!
//! The table is a plain CSV, its headers carrying units; beside it a JSON sidecar (same name,
//! `.json`) names the sweep, its point count, a SHA-256 of every file it depends on, the shard, and
//! a SHA-256 of the table itself. Merging refuses shards whose inputs differ or whose table no
//! longer matches its sidecar.

use crate::channels::{self, Traces};
use crate::compare::Status;
use crate::error::{toml_error, InputError};
use crate::harness::{self, Outcome, Overrides};
use crate::limits::MAX_SWEEP_POINTS;
use crate::model::Model;
use crate::modes::{self, modes};
use crate::road::Road;
use crate::scenario::{RoadRef, Scenario};
use crate::vehicle::fields::{self, UnknownKey};
use crate::vehicle::{Corner, Vehicle};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    scenario: PathBuf,
    #[serde(default)]
    description: String,
    #[serde(default)]
    mode: Combine,
    #[serde(default)]
    run: RawRun,
    vary: Vec<RawVary>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRun {
    builds: Option<Vec<String>>,
    plot: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    key: String,
    values: Option<Vec<f64>>,
    range: Option<Steps>,
    factors: Option<Vec<f64>>,
    scale: Option<Steps>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Steps {
    from: f64,
    to: f64,
    steps: usize,
}

/// How several `[[vary]]` entries combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination; the last entry varies fastest.
    #[default]
    Grid,
    /// The i-th point takes the i-th level of every entry (all entries equally long).
    Zip,
}

/// What one level does to a vehicle key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Level {
    /// Sets the key to this value.
    Set(f64),
    /// Multiplies the key's value (at every corner it names) by this factor.
    Scale(f64),
}

/// One `[[vary]]` entry: a vehicle key and the levels it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The dotted vehicle key (`front.damping`, `body.mass`, …).
    pub key: String,
    /// The levels, in the order the points take them.
    pub levels: Vec<Level>,
}

impl Vary {
    /// The table column: the key with its unit for set values, `key/base` for factors.
    pub fn column(&self) -> String {
        match self.levels.first() {
            Some(Level::Scale(_)) => format!("{}/base", self.key),
            _ => {
                let unit =
                    fields::resolve(&self.key).map_or(String::new(), |(f, _)| f.column_unit());
                channels::column_header(&self.key, &unit)
            }
        }
    }
}

/// A sweep file, checked: one scenario run over many vehicles.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub file: PathBuf,
    /// Name of the sweep (and of its outputs).
    pub name: String,
    /// One line on what it varies.
    pub description: String,
    /// The scenario with the sweep's builds in place of its own.
    pub scenario: Scenario,
    /// How the entries' levels combine into points.
    pub mode: Combine,
    /// The `[[vary]]` entries, in file order.
    pub vary: Vec<Vary>,
    /// The figure plotted against the first varied key.
    pub plot: String,
    /// SHA-256 of the twincar version and of the sweep, scenario, vehicle and road files, as hex.
    pub hash: String,
}

/// The figures every point reports, in table order; the modes' columns follow.
pub(crate) const FIGURES: [&str; 5] = [
    "rms_heave_acc",
    "rms_roll_acc",
    "rms_pitch_acc",
    "peak_tyre_load",
    "min_tyre_load",
];

/// `hz_<mode>` and `zeta_<mode>` for the seven modes, with spaces as underscores.
pub(crate) fn mode_columns() -> Vec<String> {
    let names: Vec<String> = modes::NAMES.iter().map(|n| n.replace(' ', "_")).collect();
    names
        .iter()
        .map(|n| format!("hz_{n}"))
        .chain(names.iter().map(|n| format!("zeta_{n}")))
        .collect()
}

/// The SI unit of each of [`FIGURES`]: that of the channel it is taken from (a tyre load's from
/// any tyre: they share one).
fn figure_units() -> [&'static str; 5] {
    let tyre = channels::tyre(Corner::FrontLeft);
    [
        channels::HEAVE_ACC,
        channels::ROLL_ACC,
        channels::PITCH_ACC,
        tyre,
        tyre,
    ]
    .map(|c| channels::unit_of(channels::NAMES[c]).expect("a channel of channels::NAMES"))
}

/// The figures' names (what `run.plot` names), without units.
fn figure_columns() -> Vec<String> {
    FIGURES
        .iter()
        .map(|s| s.to_string())
        .chain(mode_columns())
        .collect()
}

/// The figures' table headers, with units: frequencies in Hz, damping ratios bare.
fn figure_headers() -> Vec<String> {
    let figures = FIGURES
        .iter()
        .zip(figure_units())
        .map(|(f, u)| channels::column_header(f, u));
    let modes = mode_columns().into_iter().map(|m| {
        let unit = if m.starts_with("hz_") { "Hz" } else { "" };
        channels::column_header(&m, unit)
    });
    figures.chain(modes).collect()
}

impl Sweep {
    /// Reads and checks the sweep file at `path` and the scenario it names.
    pub fn load(path: impl AsRef<Path>) -> Result<Sweep, InputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        Sweep::from_toml(&text, path)
    }

    /// Reads and checks a sweep from its TOML `text`, with `path` naming it in errors and
    /// anchoring relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Sweep, InputError> {
        let raw: RawSweep = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut scenario = Scenario::load(dir.join(&raw.scenario))?;
        let err = |at: String, rule: String| InputError::new(path, at, rule);
        if let Some(builds) = raw.run.builds {
            if builds.is_empty() {
                return Err(err(
                    "key `run.builds`".into(),
                    "name at least one build".into(),
                ));
            }
            scenario
                .catalogue
                .check_builds(&builds)
                .map_err(|rule| err("key `run.builds`".into(), rule.to_string()))?;
            scenario.builds = builds;
        }
        let plot = raw.run.plot.unwrap_or_else(|| FIGURES[0].to_string());
        let columns = figure_columns();
        if !columns.contains(&plot) {
            return Err(err(
                "key `run.plot`".into(),
                format!(
                    "unknown figure `{plot}`; the figures are {}",
                    columns.join(", ")
                ),
            ));
        }
        if raw.vary.is_empty() {
            return Err(err("".into(), "needs at least one [[vary]] entry".into()));
        }
        let base = scenario.load_vehicle()?;
        let mut vary: Vec<Vary> = Vec::new();
        for (i, v) in raw.vary.into_iter().enumerate() {
            let at = format!("[[vary]] entry {} (key `{}`)", i + 1, v.key);
            // Probe the key on the base vehicle: an unknown key fails here, before any run.
            apply(&base, &v.key, Level::Scale(1.0)).map_err(|e| err(at.clone(), e.to_string()))?;
            if vary.iter().any(|w| w.key == v.key) {
                return Err(err(at, "the key is varied twice".into()));
            }
            let levels = levels(&v).map_err(|e| err(at.clone(), e.to_string()))?;
            vary.push(Vary { key: v.key, levels });
        }
        // The grid's size before anything is allocated for it (a product of counts overflows).
        let points: f64 = match raw.mode {
            Combine::Grid => vary.iter().map(|v| v.levels.len() as f64).product(),
            Combine::Zip => vary[0].levels.len() as f64,
        };
        if points > MAX_SWEEP_POINTS as f64 {
            return Err(err(
                "key `vary`".into(),
                format!("the sweep has {points} points, more than the limit of {MAX_SWEEP_POINTS}"),
            ));
        }
        if raw.mode == Combine::Zip {
            let n = vary[0].levels.len();
            if let Some(v) = vary.iter().find(|v| v.levels.len() != n) {
                return Err(err(
                    "key `mode`".into(),
                    format!(
                        "zip needs equally many levels in every entry: `{}` has {n}, `{}` has {}",
                        vary[0].key,
                        v.key,
                        v.levels.len()
                    ),
                ));
            }
        }
        let mut hashed = vec![
            env!("CARGO_PKG_VERSION").as_bytes().to_vec(),
            text.as_bytes().to_vec(),
        ];
        let mut files = vec![scenario.file.clone(), scenario.vehicle.clone()];
        if let RoadRef::File(road) = &scenario.road {
            files.push(road.clone());
        }
        for f in &files {
            hashed.push(std::fs::read(f).map_err(|e| InputError::io(f, &e))?);
        }
        let sweep = Sweep {
            file: path.to_path_buf(),
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into()),
            description: raw.description,
            scenario,
            mode: raw.mode,
            vary,
            plot,
            hash: sha256_of_parts(&hashed),
        };
        // Every point's vehicle is valid and sampled by the scenario's step, or the sweep is
        // refused before anything runs.
        for p in 0..sweep.len() {
            let vehicle = sweep
                .vehicle(&base, p)
                .map_err(|e| err(format!("point {p}"), e.to_string()))?;
            harness::check_vehicle(&sweep.scenario, &vehicle)
                .map_err(|e| err(format!("point {p}"), e.to_string()))?;
        }
        Ok(sweep)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        match self.mode {
            Combine::Grid => self.vary.iter().map(|v| v.levels.len()).product(),
            Combine::Zip => self.vary[0].levels.len(),
        }
    }

    /// Whether the sweep has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The level of every entry at point `index` (< [`Sweep::len`]).
    pub fn point(&self, index: usize) -> Vec<Level> {
        match self.mode {
            Combine::Zip => self.vary.iter().map(|v| v.levels[index]).collect(),
            Combine::Grid => {
                let mut rest = index;
                let mut out: Vec<Level> = self
                    .vary
                    .iter()
                    .rev()
                    .map(|v| {
                        let l = v.levels[rest % v.levels.len()];
                        rest /= v.levels.len();
                        l
                    })
                    .collect();
                out.reverse();
                out
            }
        }
    }

    /// The base vehicle with point `index`'s levels applied in entry order.
    pub fn vehicle(&self, base: &Vehicle, index: usize) -> Result<Vehicle, VaryError> {
        let mut v = base.clone();
        for (vary, level) in self.vary.iter().zip(self.point(index)) {
            v = apply(&v, &vary.key, level)?;
        }
        Ok(v)
    }

    /// The table header: point, the varied columns, agreement, figures, error.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["point".to_string()];
        h.extend(self.vary.iter().map(Vary::column));
        h.extend(["verdict", "worst_nrmse", "worst_channel"].map(String::from));
        h.extend(figure_headers());
        h.push("error".into());
        h
    }

    /// What the sidecar of every table of this sweep says.
    pub(crate) fn meta(&self, shard: Option<Shard>) -> Meta {
        Meta {
            sweep: self.name.clone(),
            mode: self.mode,
            points: self.len(),
            hash: self.hash.clone(),
            plot: self.plot.clone(),
            shard,
        }
    }
}

/// What is wrong with a `[[vary]]` entry's levels or with the vehicle a level gives; the sweep
/// file's error adds the file and the entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VaryError {
    /// A key that names no vehicle parameter.
    #[error(transparent)]
    UnknownKey(#[from] UnknownKey),
    /// A level that puts a vehicle value outside its domain.
    #[error("{} gives an invalid vehicle: {rule}", described(.key, *.level))]
    InvalidVehicle {
        /// The dotted key.
        key: String,
        /// The level applied.
        level: Level,
        /// The rule the vehicle breaks.
        rule: String,
    },
    /// None or several of the level forms given.
    #[error("give exactly one of `values`, `range`, `factors`, `scale`")]
    LevelForms,
    /// A `range` or `scale` (the form named) with a non-finite end.
    #[error("`{0}` needs finite `from` and `to`")]
    InfiniteSpan(&'static str),
    /// More steps than a sweep may have points.
    #[error("`{form}.steps` = {steps} is more than the {max} points a sweep may have", max = MAX_SWEEP_POINTS)]
    TooManySteps {
        /// `range` or `scale`.
        form: &'static str,
        /// The steps given.
        steps: usize,
    },
    /// Zero steps (in the form named).
    #[error("`{0}.steps` must be at least 1")]
    NoSteps(&'static str),
    /// One step over a span with different ends (in the form named).
    #[error("`{0}` with one step needs `from` = `to`")]
    OneStepSpan(&'static str),
    /// An empty list of levels.
    #[error("needs at least one level")]
    NoLevels,
    /// A NaN or infinite level (the value given).
    #[error("levels must be finite, got {0}")]
    InfiniteLevel(f64),
}

/// A level as the user wrote it: `key `front.damping` = 900`, `… scaled by 0.5`.
fn described(key: &str, level: Level) -> String {
    match level {
        Level::Set(x) => format!("key `{key}` = {}", crate::limits::number(x)),
        Level::Scale(s) => format!("key `{key}` scaled by {}", crate::limits::number(s)),
    }
}

fn levels(v: &RawVary) -> Result<Vec<Level>, VaryError> {
    let given = [
        v.values.is_some(),
        v.range.is_some(),
        v.factors.is_some(),
        v.scale.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(VaryError::LevelForms);
    }
    let spread = |s: &Steps, name: &'static str| -> Result<Vec<f64>, VaryError> {
        if !(s.from.is_finite() && s.to.is_finite()) {
            return Err(VaryError::InfiniteSpan(name));
        }
        if s.steps > MAX_SWEEP_POINTS {
            return Err(VaryError::TooManySteps {
                form: name,
                steps: s.steps,
            });
        }
        match s.steps {
            0 => Err(VaryError::NoSteps(name)),
            1 if s.from != s.to => Err(VaryError::OneStepSpan(name)),
            1 => Ok(vec![s.from]),
            // Rounded to 12 significant digits, so that the table shows 0.8 rather than the
            // 0.7999999999999999 of the spacing arithmetic; no parameter is known that finely.
            n => Ok((0..n)
                .map(|i| {
                    let x = s.from + (s.to - s.from) * i as f64 / (n - 1) as f64;
                    format!("{x:.11e}").parse().expect("formatted f64 parses")
                })
                .collect()),
        }
    };
    let (list, scale) = match (&v.values, &v.range, &v.factors, &v.scale) {
        (Some(l), ..) => (l.clone(), false),
        (_, Some(s), ..) => (spread(s, "range")?, false),
        (_, _, Some(l), _) => (l.clone(), true),
        (.., Some(s)) => (spread(s, "scale")?, true),
        _ => unreachable!("exactly one is given"),
    };
    if list.is_empty() {
        return Err(VaryError::NoLevels);
    }
    if let Some(x) = list.iter().find(|x| !x.is_finite()) {
        return Err(VaryError::InfiniteLevel(*x));
    }
    Ok(list
        .into_iter()
        .map(|x| {
            if scale {
                Level::Scale(x)
            } else {
                Level::Set(x)
            }
        })
        .collect())
}

/// The vehicle with one key changed: `gravity`, `body.<key>`, `front.<key>` / `rear.<key>` (both
/// corners of the axle), `corners.<front_left|…>.<key>` ([`fields::resolve`]). The result is
/// validated by the vehicle loader's own rules (a round trip through the file format).
pub fn apply(vehicle: &Vehicle, key: &str, level: Level) -> Result<Vehicle, VaryError> {
    let mut v = vehicle.clone();
    for f in fields::values_mut(&mut v, key)? {
        *f = match level {
            Level::Set(x) => x,
            Level::Scale(s) => *f * s,
        };
    }
    Vehicle::from_toml(&v.to_toml(), "swept vehicle").map_err(|e| VaryError::InvalidVehicle {
        key: key.to_string(),
        level,
        rule: e.rule,
    })
}

/// Which points a shard runs: those with index ≡ `index` (mod `count`), so that every shard gets
/// points from the whole grid and the work evens out even when cost varies along it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard's index, from 0.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

/// A shard that is not `i/n` with 0 <= i < n, as written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("shard must be i/n with 0 <= i < n, got `{0}`")]
pub struct ShardError(pub String);

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The indices of the points this shard runs, out of `total`.
    pub fn points(&self, total: usize) -> Vec<usize> {
        (self.index..total).step_by(self.count).collect()
    }
}

/// What a table's sidecar says of it (besides the table's own hash).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Meta {
    pub sweep: String,
    pub mode: Combine,
    pub points: usize,
    pub hash: String,
    pub plot: String,
    pub shard: Option<Shard>,
}

/// The sidecar as written: JSON, so that the CSV stays a plain table every reader takes.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Sidecar {
    sweep: String,
    mode: Combine,
    points: usize,
    /// SHA-256 of the twincar version and every input file of the sweep.
    inputs_sha256: String,
    plot: String,
    /// `i/n`, or none for a whole table.
    shard: Option<String>,
    /// SHA-256 of the CSV's bytes: a table edited after it was written is refused by `merge`.
    table_sha256: String,
}

/// One table: what its sidecar says, the header and one row per point, in point order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub(crate) meta: Meta,
    /// Column headers, with units.
    pub header: Vec<String>,
    /// One row of cells per point.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The table as CSV: the header, then one row per point.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).expect("writing to memory");
        for r in &self.rows {
            w.write_record(r).expect("writing to memory");
        }
        String::from_utf8(w.into_inner().expect("writing to memory")).expect("the table is UTF-8")
    }

    /// The sidecar of the table whose CSV text is `csv` ([`Table::to_csv`]).
    pub fn sidecar(&self, csv: &str) -> String {
        let m = &self.meta;
        let sidecar = Sidecar {
            sweep: m.sweep.clone(),
            mode: m.mode,
            points: m.points,
            inputs_sha256: m.hash.clone(),
            plot: m.plot.clone(),
            shard: m.shard.map(|s| format!("{}/{}", s.index, s.count)),
            table_sha256: sha256_of_parts(&[csv.as_bytes().to_vec()]),
        };
        serde_json::to_string_pretty(&sidecar).expect("a sidecar serialises") + "\n"
    }

    /// Where the sidecar of the table at `csv` is: beside it, with the extension `.json`.
    pub fn sidecar_path(csv: &Path) -> PathBuf {
        csv.with_extension("json")
    }

    /// Reads a table and its sidecar, refusing a table that no longer matches the sidecar's hash.
    pub fn read(path: &Path) -> Result<Table, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        let side_path = Table::sidecar_path(path);
        let side_text = std::fs::read_to_string(&side_path).map_err(|e| {
            InputError::whole_file(
                path,
                format!(
                    "not a twincar sweep table: its sidecar {} cannot be read ({e})",
                    side_path.display()
                ),
            )
        })?;
        let side: Sidecar = serde_json::from_str(&side_text).map_err(|e| {
            InputError::new(&side_path, format!("line {}", e.line()), e.to_string())
        })?;
        let found = sha256_of_parts(&[text.as_bytes().to_vec()]);
        if found != side.table_sha256 {
            return Err(InputError::whole_file(
                path,
                format!(
                    "the table's SHA-256 ({found}) is not the one twincar recorded in {} ({}): \
                     it was edited after it was written; rerun the shard",
                    side_path.display(),
                    side.table_sha256
                ),
            ));
        }
        let shard = match &side.shard {
            Some(s) => Some(
                s.parse()
                    .map_err(|rule| InputError::new(&side_path, "key `shard`", rule))?,
            ),
            None => None,
        };
        let meta = Meta {
            sweep: side.sweep,
            mode: side.mode,
            points: side.points,
            hash: side.inputs_sha256,
            plot: side.plot,
            shard,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        let mut records = Vec::new();
        for (i, r) in reader.records().enumerate() {
            let r =
                r.map_err(|e| InputError::new(path, format!("line {}", i + 1), e.to_string()))?;
            records.push(r.iter().map(String::from).collect::<Vec<_>>());
        }
        if records.is_empty() {
            return Err(InputError::new(path, "line 1", "missing the header"));
        }
        let header = records.remove(0);
        for column in ["point", "verdict", meta.plot.as_str()] {
            if column_of(&header, column).is_none() {
                return Err(InputError::new(
                    path,
                    "line 1",
                    format!("the header lacks the column `{column}`"),
                ));
            }
        }
        Ok(Table {
            meta,
            header,
            rows: records,
        })
    }
}

/// The index of the column named `name` (its unit aside) in a table header.
fn column_of(header: &[String], name: &str) -> Option<usize> {
    header.iter().position(|h| channels::header_name(h) == name)
}

/// What went wrong joining shards; every message names the files.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A shard table or sidecar that cannot be read.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Two shards from different sweeps or inputs.
    #[error("{} and {} come from different sweeps ({}) — rerun every shard from the same sweep file and inputs", first.display(), other.display(), what)]
    Mismatch {
        /// The first shard's table.
        first: PathBuf,
        /// The shard that differs.
        other: PathBuf,
        /// What differs.
        what: String,
    },
    /// A point present in two shards.
    #[error("point {point} is in both {} and {}", first.display(), other.display())]
    Duplicate {
        /// The point's index.
        point: usize,
        /// The first shard holding it.
        first: PathBuf,
        /// The second shard holding it.
        other: PathBuf,
    },
    /// A row whose point index is not a point of the sweep.
    #[error("{}: row {row}: bad point index `{value}` (the sweep has {points} points)", file.display())]
    BadPoint {
        /// The shard's table.
        file: PathBuf,
        /// The row, from 1.
        row: usize,
        /// The index cell as written.
        value: String,
        /// Points in the sweep.
        points: usize,
    },
    /// Points no shard holds.
    #[error("{missing} of {points} points missing from the shards, first {first:?}")]
    Missing {
        /// How many are missing.
        missing: usize,
        /// Points in the sweep.
        points: usize,
        /// The first missing indices.
        first: Vec<usize>,
    },
    /// No shard given.
    #[error("no shard files given")]
    Empty,
}

/// Joins shard tables into the table an unsharded run writes.
pub fn merge(shards: &[(PathBuf, Table)]) -> Result<Table, MergeError> {
    let (first_path, first) = shards.first().ok_or(MergeError::Empty)?;
    let mismatch = |other: &Path, what: String| MergeError::Mismatch {
        first: first_path.clone(),
        other: other.to_path_buf(),
        what,
    };
    let mut rows: Vec<Option<(usize, Vec<String>)>> = vec![None; first.meta.points];
    for (k, (path, t)) in shards.iter().enumerate() {
        let (a, b) = (&first.meta, &t.meta);
        if a.hash != b.hash || a.sweep != b.sweep || a.points != b.points {
            return Err(mismatch(
                path,
                format!(
                    "sweep {} hash {} vs sweep {} hash {}",
                    a.sweep, a.hash, b.sweep, b.hash
                ),
            ));
        }
        if t.header != first.header {
            return Err(mismatch(path, "different columns".into()));
        }
        for (r, row) in t.rows.iter().enumerate() {
            let bad = || MergeError::BadPoint {
                file: path.clone(),
                row: r + 1,
                value: row.first().cloned().unwrap_or_default(),
                points: a.points,
            };
            let point: usize = row.first().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
            let slot = rows.get_mut(point).ok_or_else(bad)?;
            if let Some((j, _)) = slot {
                return Err(MergeError::Duplicate {
                    point,
                    first: shards[*j].0.clone(),
                    other: path.clone(),
                });
            }
            *slot = Some((k, row.clone()));
        }
    }
    let missing: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].is_none()).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing {
            missing: missing.len(),
            points: rows.len(),
            first: missing.into_iter().take(10).collect(),
        });
    }
    Ok(Table {
        meta: Meta {
            shard: None,
            ..first.meta.clone()
        },
        header: first.header.clone(),
        rows: rows.into_iter().map(|r| r.expect("checked").1).collect(),
    })
}

/// Runs the given points of the sweep, calling `progress` after each; rows come in point order.
/// Points run in parallel on the current rayon pool.
pub(crate) fn run_points(
    sweep: &Sweep,
    points: &[usize],
    progress: impl Fn() + Sync,
) -> Result<Vec<Vec<String>>, InputError> {
    use rayon::prelude::*;
    let (base, road) = harness::load_inputs(&sweep.scenario)?;
    points
        .par_iter()
        .map(|&p| {
            let vehicle = sweep
                .vehicle(&base, p)
                .map_err(|e| InputError::new(&sweep.file, format!("point {p}"), e.to_string()))?;
            let row = row(sweep, p, &vehicle, road.as_ref())?;
            progress();
            Ok(row)
        })
        .collect()
}

fn row(
    sweep: &Sweep,
    point: usize,
    vehicle: &Vehicle,
    road: &dyn Road,
) -> Result<Vec<String>, InputError> {
    let outcome = harness::run_vehicle(&sweep.scenario, vehicle, road, &Overrides::default())?;
    let num = |x: f64| channels::format_number(x);
    let mut row = vec![point.to_string()];
    for level in sweep.point(point) {
        // The column shows the level as written: a factor for scaled keys, else the value.
        row.push(num(match level {
            Level::Set(x) | Level::Scale(x) => x,
        }));
    }
    let (verdict, worst) = agreement(&outcome);
    row.push(verdict);
    match worst {
        Some((x, c)) => row.extend([num(x), c]),
        None => row.extend([String::new(), String::new()]),
    }
    let mut errors: Vec<String> = outcome
        .runs
        .iter()
        .filter_map(|(_, r)| r.as_ref().err().map(|e| e.to_string()))
        .collect();
    match &outcome.runs[0].1 {
        Ok(traces) => row.extend(figures(traces).map(num)),
        Err(_) => row.extend(FIGURES.map(|_| String::new())),
    }
    // Loading checked that every point's model can be analysed; a point that still cannot shows
    // empty mode columns and the reason.
    let m = modes(&Model::new(vehicle)).unwrap_or_else(|e| {
        errors.push(e.to_string());
        Vec::new()
    });
    let by_name = |n: &str| m.iter().find(|x| x.name == n);
    for n in modes::NAMES {
        row.push(by_name(n).map_or(String::new(), |x| num(x.natural_hz)));
    }
    for n in modes::NAMES {
        row.push(by_name(n).map_or(String::new(), |x| num(x.damping_ratio)));
    }
    if let Status::Error(e) = outcome.status() {
        if !errors.contains(&e) {
            errors.push(e);
        }
    }
    row.push(errors.join("; "));
    Ok(row)
}

/// The verdict over all compared pairs and the worst NRMSE with its channel. Channels whose
/// reference stays within its floor are judged by the floor, not NRMSE (docs/metrics.md), so
/// they do not count as the worst.
fn agreement(outcome: &Outcome) -> (String, Option<(f64, String)>) {
    if outcome.verdicts.is_empty() {
        return ("-".into(), None);
    }
    let worst = outcome
        .verdicts
        .iter()
        .flat_map(|v| &v.channels)
        .filter_map(|c| {
            c.metrics
                .as_ref()
                .filter(|m| m.reference_range > c.limits.floor)
                .map(|m| (m.nrmse, c.channel.clone()))
        })
        .fold(None, |acc: Option<(f64, String)>, (x, c)| match acc {
            Some((y, _)) if y >= x => acc,
            _ => Some((x, c)),
        });
    (outcome.status().label().to_string(), worst)
}

/// `FIGURES` of the reference build's traces.
pub fn figures(t: &Traces) -> [f64; 5] {
    let rms = |c: usize| {
        let col = &t.columns[c];
        (col.iter().map(|v| v * v).sum::<f64>() / col.len() as f64).sqrt()
    };
    let tyres = Corner::ALL.map(|c| &t.columns[channels::tyre(c)]);
    let peak = tyres
        .iter()
        .flat_map(|c| c.iter())
        .fold(f64::NEG_INFINITY, |m, v| m.max(*v));
    let min = tyres
        .iter()
        .flat_map(|c| c.iter())
        .fold(f64::INFINITY, |m, v| m.min(*v));
    [
        rms(channels::HEAVE_ACC),
        rms(channels::ROLL_ACC),
        rms(channels::PITCH_ACC),
        peak,
        min,
    ]
}

/// The whole table of the given points (all of them, or one shard's).
pub fn table(
    sweep: &Sweep,
    shard: Option<Shard>,
    progress: impl Fn() + Sync,
) -> Result<Table, InputError> {
    let points = match shard {
        Some(s) => s.points(sweep.len()),
        None => (0..sweep.len()).collect(),
    };
    Ok(Table {
        meta: sweep.meta(shard),
        header: sweep.header(),
        rows: run_points(sweep, &points, progress)?,
    })
}

/// The plotted figure against the first varied column: one series per combination of the other
/// varied columns in a grid, a single series when the entries advance together (zip). Points
/// without the figure (a failed build) are left out.
pub fn plot(table: &Table, varied: usize) -> Result<String, crate::report::plot::PlotError> {
    use crate::report::plot::{line_chart, Axes, Series};
    let y_col = column_of(&table.header, &table.meta.plot)
        .expect("a table names its plotted column (Table::read)");
    let mut groups: BTreeMap<Vec<String>, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for r in &table.rows {
        let (Ok(x), Ok(y)) = (r[1].parse::<f64>(), r[y_col].parse::<f64>()) else {
            continue;
        };
        let others = match table.meta.mode {
            Combine::Grid => 2..1 + varied,
            Combine::Zip => 0..0,
        };
        let key: Vec<String> = others
            .map(|i| format!("{} = {}", table.header[i], r[i]))
            .collect();
        let g = groups.entry(key).or_default();
        g.0.push(x);
        g.1.push(y);
    }
    let labels: Vec<String> = groups.keys().map(|k| k.join(", ")).collect();
    let mut series: Vec<Series> = Vec::new();
    for ((_, (x, y)), label) in groups.iter().zip(&labels) {
        series.push(Series {
            label: if label.is_empty() {
                &table.meta.plot
            } else {
                label
            },
            x,
            y,
        });
    }
    let title = format!(
        "{}: {} vs {}",
        table.meta.sweep, table.meta.plot, table.header[1]
    );
    // A column without a unit (a scale factor, an agreement metric) is a ratio: [-].
    let labelled = |h: &str| {
        if channels::header_name(h) == h {
            format!("{h} [-]")
        } else {
            h.to_string()
        }
    };
    line_chart(
        &Axes {
            title: &title,
            x_label: &labelled(&table.header[1]),
            y_label: &labelled(&table.header[y_col]),
            log_x: false,
            log_y: false,
        },
        &series,
    )
}

/// Number of varied columns of a table: those between `point` and `verdict`.
pub(crate) fn varied_columns(table: &Table) -> usize {
    column_of(&table.header, "verdict").map_or(0, |i| i - 1)
}

/// SHA-256 over the parts, each followed by its length so that part boundaries count, as hex.
pub(crate) fn sha256_of_parts(parts: &[Vec<u8>]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p);
        h.update((p.len() as u64).to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
