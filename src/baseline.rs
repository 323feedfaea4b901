//! Regression baselines of the analytic build: its key figures and a decimated copy of its traces,
//! stored in text a reviewer can read in a diff, and the check that a later run still produces
//! them.
//!
//! A baseline of scenario `S` lives in `<dir>/<S>/` (the folder name as in reports):
//!
//! ```text
//! figures.toml   per channel RMS, max, min and time of max; the modes' natural frequencies and
//!                damping ratios; the static tyre loads
//! traces.csv     every channel at BASELINE_INSTANTS fixed samples of the record
//! ```
//!
//! Numbers are stored with ten significant digits, so that re-saving on another machine changes no
//! digit unless the result moved by more than rounding (see [`TOLERANCE`]).

use crate::channels::{Traces, NAMES, N_CHANNELS};
use crate::compare::{default_floor, interpolate};
use crate::engine::analytic::linear_system;
use crate::engine::BuildError;
use crate::error::{toml_error, InputError};
use crate::harness::{self, Overrides};
use crate::modes::modes;
use crate::report::text::{self, Align};
use crate::scenario::Scenario;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The build a baseline records: the one that is deterministic to rounding.
pub const BUILD: &str = crate::engine::analytic::NAME;

/// Samples of the record kept in `traces.csv`: enough to see a 12 Hz wheel hop's envelope on a
/// few-second record and small enough to review.
pub const BASELINE_INSTANTS: usize = 401;

/// Largest accepted change of a figure, relative to its scale (see [`Change::relative`]).
///
/// The analytic build is a fixed sequence of floating-point operations: a stable recurrence
/// x ← Φx + Γ₀d + Γ₁d' whose rounding errors do not grow, a Padé matrix exponential and library
/// `sin`/`cos`/`exp` in the road. Fused multiply-add, a different summation order or a libm that
/// differs by one ulp change results by ~1e-16 per operation and, over 10⁴–10⁵ steps of a damped
/// recurrence, by ~1e-13–1e-12 of a channel's peak. Storing ten significant digits adds at most
/// 5e-10. An equation change an engineer cares about moves figures by 1e-3 or more (a 10 % roll
/// inertia error moves the roll acceleration by several per cent). 1e-6 sits five orders above the
/// noise and three below the smallest meaningful change.
pub const TOLERANCE: f64 = 1e-6;

/// Scale of a damping ratio below which it counts as zero: a mode with ζ < 1e-3 is undamped for
/// any ride purpose, and relative changes of a ratio near zero would be noise.
const ZETA_FLOOR: f64 = 1e-3;

/// Why a baseline could not be computed, saved or checked.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// Bad scenario, vehicle, road or stored baseline file.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The baseline folder could not be written.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// The analytic build failed.
    #[error("{scenario}: {source}")]
    Build {
        /// The scenario's name.
        scenario: String,
        /// How the build failed.
        source: BuildError,
    },
    /// A scenario without the analytic build, which baselines record.
    #[error("{}: scenario {scenario:?} has no analytic build, so it has no baseline", file.display())]
    NoAnalytic {
        /// The scenario's name.
        scenario: String,
        /// The scenario file.
        file: PathBuf,
    },
    #[error("no baseline of scenario {scenario:?} in {}: create it with `twincar baseline save {}{}`",
        dir.display(), file.display(), dir_hint)]
    /// No stored baseline for the scenario.
    Missing {
        /// The scenario's name.
        scenario: String,
        /// The scenario file.
        file: PathBuf,
        /// The baseline folder searched.
        dir: PathBuf,
        /// The `--dir` argument to repeat in the hint (empty for the default folder).
        dir_hint: String,
    },
}

/// The figures of one channel over the whole record.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelFigures {
    /// The channel's name.
    pub name: String,
    /// Root mean square over the record, channel unit.
    pub rms: f64,
    /// Largest value, channel unit.
    pub max: f64,
    /// Smallest value, channel unit.
    pub min: f64,
    /// First instant at which the channel takes its maximum, s.
    pub time_of_max: f64,
}

/// One vibration mode of the vehicle, as the baseline records it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeFigures {
    /// The motion that dominates the mode.
    pub name: String,
    /// Natural frequency |λ|/2π, Hz.
    pub natural_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

/// Everything `figures.toml` holds.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figures {
    /// The scenario's name.
    pub scenario: String,
    /// The build recorded (the analytic one).
    pub build: String,
    /// Samples in the record.
    pub samples: usize,
    /// Output step, s.
    pub dt: f64,
    /// Total tyre loads at rest on the road's first heights, N, FL FR RL RR.
    pub static_tyre_load: [f64; 4],
    /// The vehicle's modes.
    pub mode: Vec<ModeFigures>,
    /// One per channel, in [`NAMES`] order.
    pub channel: Vec<ChannelFigures>,
}

/// The stored baseline: figures and the decimated traces.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// The figures (`figures.toml`).
    pub figures: Figures,
    /// The instants kept, s.
    pub time: Vec<f64>,
    /// Per channel in [`NAMES`] order, the values at `time`.
    pub columns: Vec<Vec<f64>>,
}

/// A run of the analytic build: its baseline and the full traces it came from.
pub struct Run {
    /// What would be stored.
    pub baseline: Baseline,
    /// Every sample of the run.
    pub traces: Traces,
}

/// Ten significant digits, in a form both TOML and CSV read back.
fn fmt(x: f64) -> String {
    format!("{x:.9e}")
}

/// Rounds to what the files store, so that a computed baseline equals the one read back.
fn stored(x: f64) -> f64 {
    fmt(x).parse().expect("formatted f64 parses")
}

/// Sample indices kept in `traces.csv`: evenly spread over the record, first and last included.
pub(crate) fn kept_samples(n: usize) -> Vec<usize> {
    if n <= BASELINE_INSTANTS {
        return (0..n).collect();
    }
    let last = (BASELINE_INSTANTS - 1) as f64;
    (0..BASELINE_INSTANTS)
        .map(|i| (i as f64 * (n - 1) as f64 / last).round() as usize)
        .collect()
}

/// Runs the scenario's analytic build (with `overrides`, for self-tests) and takes its figures.
pub fn compute(scenario: &Scenario, overrides: &Overrides) -> Result<Run, BaselineError> {
    if !scenario.builds.iter().any(|b| b == BUILD) {
        return Err(BaselineError::NoAnalytic {
            scenario: scenario.name.clone(),
            file: scenario.file.clone(),
        });
    }
    let (vehicle, road) = harness::load_inputs(scenario)?;
    let inputs = harness::wheel_inputs(scenario, &vehicle, road.as_ref())?;
    let build_error = |source| BaselineError::Build {
        scenario: scenario.name.clone(),
        source,
    };
    let traces = scenario
        .engine(BUILD, overrides)
        .and_then(|e| e.run(&vehicle, &inputs))
        .map_err(build_error)?;
    // The same equations the build stepped, fault included, so modes and statics move with them.
    let system = linear_system(&vehicle, overrides.fault);
    let heights = std::array::from_fn(|c| inputs.height[c][0]);
    let statics = system.static_state(heights);
    let figures = Figures {
        scenario: scenario.name.clone(),
        build: BUILD.into(),
        samples: traces.len(),
        dt: stored(scenario.dt),
        static_tyre_load: statics.tyre_loads().map(stored),
        mode: modes(&system.model)
            .map_err(|e| {
                build_error(BuildError::Failed {
                    build: BUILD.into(),
                    message: e.to_string(),
                })
            })?
            .into_iter()
            .map(|m| ModeFigures {
                name: m.name.into(),
                natural_hz: stored(m.natural_hz),
                damping_ratio: stored(m.damping_ratio),
            })
            .collect(),
        channel: NAMES
            .iter()
            .zip(&traces.columns)
            .map(|(name, col)| channel_figures(name, &traces.time, col))
            .collect(),
    };
    let kept = kept_samples(traces.len());
    let baseline = Baseline {
        figures,
        time: kept.iter().map(|&k| stored(traces.time[k])).collect(),
        columns: traces
            .columns
            .iter()
            .map(|c| kept.iter().map(|&k| stored(c[k])).collect())
            .collect(),
    };
    Ok(Run { baseline, traces })
}

fn channel_figures(name: &str, time: &[f64], values: &[f64]) -> ChannelFigures {
    let (mut k_max, mut min) = (0, f64::INFINITY);
    for (k, &v) in values.iter().enumerate() {
        if v > values[k_max] {
            k_max = k;
        }
        min = min.min(v);
    }
    let mean_square = values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64;
    ChannelFigures {
        name: name.into(),
        rms: stored(mean_square.sqrt()),
        max: stored(values[k_max]),
        min: stored(min),
        time_of_max: stored(time[k_max]),
    }
}

/// The folder of one scenario's baseline under `dir`.
pub fn folder(dir: &Path, scenario: &str) -> PathBuf {
    dir.join(crate::report::folder_name(scenario))
}

impl Baseline {
    pub(crate) fn figures_toml(&self) -> String {
        let f = &self.figures;
        let mut out = format!(
            "# Baseline of the analytic build; written by `twincar baseline save`, compared by\n\
             # `twincar baseline check` (docs/baseline.md).\nscenario = {:?}\nbuild = {:?}\n\
             samples = {}\ndt = {}\n# FL, FR, RL, RR, N\nstatic_tyre_load = [{}]\n",
            f.scenario,
            f.build,
            f.samples,
            fmt(f.dt),
            f.static_tyre_load.map(fmt).join(", ")
        );
        for m in &f.mode {
            let _ = write!(
                out,
                "\n[[mode]]\nname = {:?}\nnatural_hz = {}\ndamping_ratio = {}\n",
                m.name,
                fmt(m.natural_hz),
                fmt(m.damping_ratio)
            );
        }
        for c in &f.channel {
            let _ = write!(
                out,
                "\n[[channel]]\nname = {:?}\nrms = {}\nmax = {}\nmin = {}\ntime_of_max = {}\n",
                c.name,
                fmt(c.rms),
                fmt(c.max),
                fmt(c.min),
                fmt(c.time_of_max)
            );
        }
        out
    }

    pub(crate) fn traces_csv(&self) -> String {
        let mut out = String::from("time");
        for n in NAMES {
            out.push(',');
            out.push_str(n);
        }
        out.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            out.push_str(&fmt(*t));
            for c in &self.columns {
                out.push(',');
                out.push_str(&fmt(c[k]));
            }
            out.push('\n');
        }
        out
    }

    /// Writes `figures.toml` and `traces.csv` into `folder`, creating it; both are put in place
    /// together, or neither.
    pub fn save(&self, folder: &Path) -> Result<(), BaselineError> {
        let (figures, traces) = (folder.join("figures.toml"), folder.join("traces.csv"));
        let out = crate::io::Output::files(&[figures.clone(), traces.clone()])?;
        out.write(&figures, |f| {
            std::io::Write::write_all(f, self.figures_toml().as_bytes())
        })?;
        out.write(&traces, |f| {
            std::io::Write::write_all(f, self.traces_csv().as_bytes())
        })?;
        Ok(out.commit()?)
    }

    /// Reads a baseline folder; every error names the file and where in it.
    pub fn load(folder: &Path) -> Result<Baseline, InputError> {
        let path = folder.join("figures.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| InputError::io(&path, &e))?;
        let figures: Figures = toml::from_str(&text).map_err(|e| toml_error(&path, &text, &e))?;
        for (i, c) in figures.channel.iter().enumerate() {
            if crate::channels::index_of(&c.name).is_none() {
                return Err(InputError::new(
                    &path,
                    format!("[[channel]] entry {}", i + 1),
                    format!("unknown channel `{}`", c.name),
                ));
            }
        }
        let path = folder.join("traces.csv");
        let mut reader = csv::Reader::from_path(&path).map_err(|e| csv_error(&path, e))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| csv_error(&path, e))?
            .iter()
            .map(String::from)
            .collect();
        let expected: Vec<&str> = std::iter::once("time").chain(NAMES).collect();
        if header != expected {
            return Err(InputError::new(
                &path,
                "line 1",
                format!("header must be {}", expected.join(",")),
            ));
        }
        let (mut time, mut columns) = (Vec::new(), vec![Vec::new(); N_CHANNELS]);
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| csv_error(&path, e))?;
            let line = format!("line {}", i + 2);
            let values = record
                .iter()
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| InputError::new(&path, &line, format!("not a number: {e}")))?;
            if values.len() != N_CHANNELS + 1 {
                return Err(InputError::new(&path, &line, "wrong number of fields"));
            }
            time.push(values[0]);
            for (col, v) in columns.iter_mut().zip(&values[1..]) {
                col.push(*v);
            }
        }
        if time.len() < 2 {
            return Err(InputError::whole_file(&path, "needs at least two instants"));
        }
        Ok(Baseline {
            figures,
            time,
            columns,
        })
    }
}

fn csv_error(path: &Path, e: csv::Error) -> InputError {
    let location = e
        .position()
        .map(|p| format!("line {}", p.line()))
        .unwrap_or_default();
    InputError::new(path, location, e.to_string())
}

/// One figure that moved beyond [`TOLERANCE`].
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// What moved: `channel heave_acc rms`, `mode bounce damping_ratio`, `trace roll at t = 1.2 s` …
    pub what: String,
    /// The stored value.
    pub old: f64,
    /// The value now.
    pub new: f64,
    /// What the change is measured against: a channel figure or trace value against the
    /// channel's peak magnitude (at least its noise floor, [`default_floor`]), a time against the
    /// record's duration, anything else against its own old value.
    pub scale: f64,
}

impl Change {
    /// (new − old) / scale.
    pub fn relative(&self) -> f64 {
        (self.new - self.old) / self.scale
    }
}

/// Compares a fresh run against a stored baseline: the changes beyond tolerance, largest first.
pub fn compare(old: &Baseline, new: &Run) -> Vec<Change> {
    let (f_old, f_new) = (&old.figures, &new.baseline.figures);
    let mut changes = Vec::new();
    // Keeps a change beyond `limit`; NaN (a figure gone) always counts.
    let mut push = |what: String, old: f64, new: f64, scale: f64, limit: f64| {
        let c = Change {
            what,
            old,
            new,
            scale,
        };
        let r = c.relative().abs();
        if r.is_nan() || r > limit {
            changes.push(c);
        }
    };
    const TOL: f64 = TOLERANCE;
    push(
        "sample count".into(),
        f_old.samples as f64,
        f_new.samples as f64,
        f_old.samples as f64,
        TOL,
    );
    push("dt".into(), f_old.dt, f_new.dt, f_old.dt, TOL);
    for (k, (a, b)) in f_old
        .static_tyre_load
        .iter()
        .zip(&f_new.static_tyre_load)
        .enumerate()
    {
        let name = NAMES[crate::channels::tyre(crate::vehicle::Corner::ALL[k])];
        push(
            format!("static {name}"),
            *a,
            *b,
            a.abs().max(default_floor(name)),
            TOL,
        );
    }
    for m in &f_old.mode {
        match f_new.mode.iter().find(|n| n.name == m.name) {
            Some(n) => {
                let what = |q: &str| format!("mode {} {q}", m.name);
                push(
                    what("natural_hz"),
                    m.natural_hz,
                    n.natural_hz,
                    m.natural_hz.abs(),
                    TOL,
                );
                push(
                    what("damping_ratio"),
                    m.damping_ratio,
                    n.damping_ratio,
                    m.damping_ratio.abs().max(ZETA_FLOOR),
                    TOL,
                );
            }
            None => push(
                format!("mode {} (gone)", m.name),
                m.natural_hz,
                f64::NAN,
                1.0,
                TOL,
            ),
        }
    }
    let duration = new.traces.time.last().copied().unwrap_or(0.0) - new.traces.time[0];
    for co in &f_old.channel {
        let c = crate::channels::index_of(&co.name).expect("Baseline::load checks the names");
        let Some(cn) = f_new.channel.iter().find(|x| x.name == co.name) else {
            push(
                format!("channel {} (gone)", co.name),
                co.rms,
                f64::NAN,
                1.0,
                TOL,
            );
            continue;
        };
        let full = &new.traces.columns[c];
        let peak = old.columns[c]
            .iter()
            .fold(co.max.abs().max(co.min.abs()), |m, v| m.max(v.abs()));
        let scale = peak.max(default_floor(&co.name));
        let what = |q: &str| format!("channel {} {q}", co.name);
        push(what("rms"), co.rms, cn.rms, scale, TOL);
        push(what("max"), co.max, cn.max, scale, TOL);
        push(what("min"), co.min, cn.min, scale, TOL);
        // The time of a maximum is fragile where two peaks are equal to rounding (a steady
        // sine); it moved only if the old instant is no longer a maximum within tolerance.
        let shifted = (cn.time_of_max - co.time_of_max).abs() > 0.5 * f_old.dt;
        let value_there = interpolate(&new.traces.time, full, co.time_of_max);
        if shifted && (cn.max - value_there) > TOLERANCE * scale {
            // Measured against the record's length; the test above decided that it moved.
            push(
                what("time_of_max"),
                co.time_of_max,
                cn.time_of_max,
                duration.max(f_old.dt),
                0.0,
            );
        }
        // The trace at the stored instants: the largest departure stands for the channel.
        let worst = old
            .time
            .iter()
            .zip(&old.columns[c])
            .map(|(&t, &v)| (t, v, interpolate(&new.traces.time, full, t)))
            .max_by(|a, b| (a.2 - a.1).abs().total_cmp(&(b.2 - b.1).abs()));
        if let Some((t, v, w)) = worst {
            push(format!("trace {} at t = {t} s", co.name), v, w, scale, TOL);
        }
    }
    changes.sort_by(|a, b| b.relative().abs().total_cmp(&a.relative().abs()));
    changes
}

/// The changes as an aligned table, largest first.
pub fn changes_table(changes: &[Change]) -> String {
    let rows: Vec<[String; 4]> = changes
        .iter()
        .map(|c| {
            [
                c.what.clone(),
                fmt_short(c.old),
                fmt_short(c.new),
                format!("{:+.3e}", c.relative()),
            ]
        })
        .collect();
    let header = [
        "what".to_string(),
        "old".into(),
        "new".into(),
        "change/scale".into(),
    ];
    let right = [Align::Left, Align::Right, Align::Right, Align::Right];
    text::aligned(
        &std::iter::once(header).chain(rows).collect::<Vec<_>>(),
        "  ",
        &right,
    )
}

fn fmt_short(x: f64) -> String {
    format!("{x:.6e}")
}

/// Recomputes one scenario's baseline and compares it with the one stored under `dir`.
pub fn check(
    scenario: &Scenario,
    dir: &Path,
    overrides: &Overrides,
) -> Result<Vec<Change>, BaselineError> {
    let folder = folder(dir, &scenario.name);
    if !folder.join("figures.toml").exists() {
        return Err(BaselineError::Missing {
            scenario: scenario.name.clone(),
            file: scenario.file.clone(),
            dir: folder,
            dir_hint: if dir == Path::new(DEFAULT_DIR) {
                String::new()
            } else {
                format!(" --dir {}", dir.display())
            },
        });
    }
    let old = Baseline::load(&folder)?;
    let new = compute(scenario, overrides)?;
    Ok(compare(&old, &new))
}

/// Where the shipped scenarios' baselines live.
pub const DEFAULT_DIR: &str = "scenarios/baselines";
