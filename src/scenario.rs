//! Scenario files: which car, over which road, at what speed, through which builds, compared how.

use crate::compare::Tolerances;
use crate::engine::registry::{Catalogue, Overrides, SettingsError};
use crate::engine::{BuildError, Engine};
use crate::error::{toml_error, InputError};
use crate::limits;
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    #[serde(default)]
    description: String,
    vehicle: PathBuf,
    #[serde(default)]
    linearise: bool,
    road: RoadRef,
    speed: String,
    duration: Option<f64>,
    dt: Option<f64>,
    builds: Vec<String>,
    channels: Option<Vec<String>>,
    #[serde(default)]
    tolerance: Tolerances,
    convergence: Option<ConvergenceSpec>,
}

/// A road given by its file or written inline in the scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RoadRef {
    /// A road file, resolved against the scenario's folder.
    File(PathBuf),
    /// A `[road]` table written in the scenario.
    Inline(toml::Table),
}

/// What `twincar converge` requires of this scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Accepted band of the observed order of the multibody error in h_sub.
    pub order: [f64; 2],
    /// Substep counts to run (at least five, i.e. four halvings); default 10, 20, 40, 80, 160.
    pub substeps: Option<Vec<u32>>,
}

/// One scenario: a vehicle driven over a road at a speed by two or more builds, and how their traces are judged.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario file it was read from.
    pub file: PathBuf,
    /// Name shown in reports (the file stem unless set).
    pub name: String,
    /// One line on what the scenario exercises.
    pub description: String,
    /// The vehicle file, resolved against the scenario's folder.
    pub vehicle: PathBuf,
    /// Whether every build runs the car linearised at static equilibrium
    /// ([`Vehicle::linearised`]): the scenario checks the linear equations, whatever parts the
    /// vehicle file gives.
    pub linearise: bool,
    /// The road the vehicle drives over.
    pub road: RoadRef,
    /// m/s.
    pub speed: f64,
    /// Run length, s; `None` runs until the front axle reaches the road's end.
    pub duration: Option<f64>,
    /// Output step, s: the common time grid of inputs and outputs.
    pub dt: f64,
    /// Build names, the first the reference.
    pub builds: Vec<String>,
    /// Channels compared, by name.
    pub channels: Vec<String>,
    /// Every build the scenario could name, with its settings (`[multibody]`, `[external.NAME]`,
    /// … as the build registry reads them).
    pub catalogue: Catalogue,
    /// Tolerances the compared channels are judged by.
    pub tolerance: Tolerances,
    /// Convergence requirement for `twincar converge`, if any.
    pub convergence: Option<ConvergenceSpec>,
}

/// Output step when a scenario names none: fine enough for wheel hop (12 Hz: 80 samples a cycle)
/// and equal to the multibody default step, so no interpolation enters the comparison.
pub(crate) const DEFAULT_DT: f64 = 1e-3;

impl Scenario {
    /// Reads and checks the scenario file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, InputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        Scenario::from_toml(&text, path)
    }

    /// Reads and checks a scenario from its TOML `text`, with `path` naming it in errors and anchoring relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario, InputError> {
        let toml = |e: toml::de::Error| toml_error(path, text, &e);
        // The builds' tables are read by each build's registry entry; the rest is the scenario's.
        let mut doc = toml::de::DeTable::parse(text).map_err(toml)?;
        let catalogue =
            Catalogue::read(doc.get_mut(), crate::engine::BUILDS).map_err(|e| match e {
                SettingsError::Toml(e) => toml(e),
                SettingsError::Rule { key, rule } => {
                    InputError::new(path, format!("key `{key}`"), rule)
                }
            })?;
        let raw = RawScenario::deserialize(toml::de::Deserializer::from(doc)).map_err(toml)?;
        if let RoadRef::Inline(_) = raw.road {
            // Checked here, where the scenario's text gives every error its line.
            crate::road::RoadSpec::from_scenario_toml(text, path)?;
        }
        let err = |key: &str, rule: String| InputError::new(path, format!("key `{key}`"), rule);
        let dir = folder_of(path);
        let speed = parse_speed(&raw.speed).map_err(|e| err("speed", e.to_string()))?;
        let dt = limits::TIME_STEP
            .check(raw.dt.unwrap_or(DEFAULT_DT))
            .map_err(|rule| err("dt", rule.to_string()))?;
        if let Some(d) = raw.duration {
            // At least one step, so that every build has a step to take; at most the samples a
            // run may hold (a duration taken from the road is checked when the road is read).
            if !(d.is_finite() && d >= dt) {
                return Err(err(
                    "duration",
                    format!(
                        "must be at least one step (dt = {dt} s), got {}",
                        limits::number(d)
                    ),
                ));
            }
            limits::samples_over(d, dt, limits::MAX_SAMPLES)
                .map_err(|rule| err("duration", format!("{d} s at a step of {dt} s {rule}")))?;
        }
        if raw.builds.len() < 2 {
            return Err(err(
                "builds",
                "name at least two builds to compare (the first is the reference)".into(),
            ));
        }
        catalogue
            .check_builds(&raw.builds)
            .map_err(|rule| err("builds", rule.to_string()))?;
        catalogue
            .check_step(&raw.builds, dt)
            .map_err(|rule| err("dt", rule.to_string()))?;
        let channels = match raw.channels {
            None => crate::channels::NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            Some(list) => {
                if list.is_empty() {
                    return Err(err(
                        "channels",
                        "name at least one channel to compare, or leave the key out for all of them"
                            .into(),
                    ));
                }
                for c in &list {
                    if crate::channels::index_of(c).is_none() {
                        return Err(err(
                            "channels",
                            format!(
                                "unknown channel `{c}`; the channels are {}",
                                crate::channels::NAMES.join(", ")
                            ),
                        ));
                    }
                }
                list
            }
        };
        let names: Vec<&str> = channels.iter().map(String::as_str).collect();
        raw.tolerance
            .check(&names)
            .map_err(|e| InputError::new(path, "table `tolerance`", e.to_string()))?;
        if let Some(conv) = &raw.convergence {
            if !conv.order.iter().all(|v| v.is_finite()) || conv.order[0] >= conv.order[1] {
                return Err(err(
                    "convergence.order",
                    format!("must be [low, high] with low < high, got {:?}", conv.order),
                ));
            }
            if let Some(s) = &conv.substeps {
                let most = crate::engine::multibody::MAX_SUBSTEPS;
                if s.len() < 5
                    || s.windows(2).any(|w| w[1] <= w[0])
                    || s[0] == 0
                    || s.iter().any(|&n| n as usize > most)
                {
                    return Err(err(
                        "convergence.substeps",
                        format!("needs at least five increasing positive substep counts (four refinements), each at most {most}"),
                    ));
                }
            }
        }
        let named = raw.name.is_some();
        let name = raw.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into())
        });
        // The name becomes the scenario's report folder: refused here, before any build runs.
        crate::report::check_folder_name(&name).map_err(|rule| {
            let location = if named {
                "key `name`"
            } else {
                "file name (no key `name`)"
            };
            InputError::new(path, location, rule)
        })?;
        if raw.builds.len() > 2 {
            for (i, a) in raw.builds.iter().enumerate() {
                for b in &raw.builds[i + 1..] {
                    crate::report::check_folder_name(&format!("{a}-vs-{b}"))
                        .map_err(|rule| err("builds", rule.to_string()))?;
                }
            }
        }
        Ok(Scenario {
            file: path.to_path_buf(),
            name,
            description: raw.description,
            vehicle: dir.join(raw.vehicle),
            linearise: raw.linearise,
            road: match raw.road {
                RoadRef::File(p) => RoadRef::File(dir.join(p)),
                inline => inline,
            },
            speed,
            duration: raw.duration,
            dt,
            builds: raw.builds,
            channels,
            catalogue,
            tolerance: raw.tolerance,
            convergence: raw.convergence,
        })
    }

    /// The scenario's car as its builds run it: the vehicle file, linearised if the scenario
    /// says so.
    pub fn load_vehicle(&self) -> Result<Vehicle, InputError> {
        let vehicle = Vehicle::load(&self.vehicle)?;
        Ok(if self.linearise {
            vehicle.linearised()
        } else {
            vehicle
        })
    }

    /// The scenario as run, for reports.
    pub(crate) fn settings_json(&self) -> serde_json::Value {
        let mut json = serde_json::json!({
            "file": self.file,
            "description": self.description,
            "vehicle": self.vehicle,
            "linearise": self.linearise,
            "road": match &self.road {
                RoadRef::File(p) => serde_json::json!(p),
                RoadRef::Inline(t) => serde_json::to_value(t).unwrap_or_default(),
            },
            "speed_m_per_s": self.speed,
            "duration_s": self.duration,
            "dt_s": self.dt,
            "builds": self.builds,
            "tolerance": self.tolerance,
        });
        if let Some(map) = json.as_object_mut() {
            // The car's parameters as the builds run it (the vehicle file's form).
            let parameters = self
                .load_vehicle()
                .ok()
                .and_then(|v| toml::from_str::<serde_json::Value>(&v.to_toml()).ok());
            if let Some(parameters) = parameters {
                map.insert("vehicle_parameters".into(), parameters);
            }
            map.extend(self.catalogue.json());
        }
        json
    }

    /// The build `name` as this scenario configures it, `overrides` applied.
    pub fn engine(&self, name: &str, overrides: &Overrides) -> Result<Box<dyn Engine>, BuildError> {
        self.catalogue.engine(name, self.dir(), overrides)
    }

    /// The folder relative paths in this scenario resolve against.
    pub fn dir(&self) -> &Path {
        folder_of(&self.file)
    }
}

/// The folder a file is in: `.` for a bare file name, whose parent is the empty path (which
/// cannot be made absolute, so an external build's relative program would not be found).
fn folder_of(file: &Path) -> &Path {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A scenario file found under the paths given, and whether the user named it (rather than a
/// folder it was found in): only a named scenario runs external commands unasked
/// (`engine::external::consent`).
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The scenario file.
    pub path: PathBuf,
    /// Whether the user named this file rather than a folder holding it.
    pub named: bool,
}

/// Scenario files under the given paths: files as given, folders searched recursively for
/// `*.toml` files that hold a `builds` key (vehicles and roads live beside scenarios). A file
/// reached twice (named and found, or through a symbolic link) is listed once.
pub fn discover(paths: &[PathBuf]) -> Result<Vec<Found>, InputError> {
    let mut found = Vec::new();
    let mut visited = std::collections::HashSet::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut visited, &mut found)?;
        } else if p.is_file() {
            found.push(Found {
                path: p.clone(),
                named: true,
            });
        } else {
            return Err(InputError::whole_file(p, "no such file or folder"));
        }
    }
    found.sort_by(|a, b| a.path.cmp(&b.path));
    let mut unique: Vec<(PathBuf, Found)> = Vec::new();
    for f in found {
        let real = std::fs::canonicalize(&f.path).map_err(|e| InputError::io(&f.path, &e))?;
        match unique.iter_mut().find(|(r, _)| *r == real) {
            Some((_, first)) => first.named |= f.named,
            None => unique.push((real, f)),
        }
    }
    Ok(unique.into_iter().map(|(_, f)| f).collect())
}

/// Searches `dir`, entering each folder once by its real path: a symbolic link back up the tree
/// (`ln -s . self`) would otherwise be followed until the path grew too long.
fn walk(
    dir: &Path,
    visited: &mut std::collections::HashSet<PathBuf>,
    found: &mut Vec<Found>,
) -> Result<(), InputError> {
    let real = std::fs::canonicalize(dir).map_err(|e| InputError::io(dir, &e))?;
    if !visited.insert(real) {
        return Ok(());
    }
    let mut entries = std::fs::read_dir(dir)
        .map_err(|e| InputError::io(dir, &e))?
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| InputError::io(dir, &e))?;
    // Sorted, so that of two routes to one folder the same one is kept on every machine.
    entries.sort();
    for path in entries {
        if path.is_dir() {
            walk(&path, visited, found)?;
        } else if path.extension().is_some_and(|e| e == "toml") && is_scenario(&path)? {
            found.push(Found { path, named: false });
        }
    }
    Ok(())
}

fn is_scenario(path: &Path) -> Result<bool, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
    Ok(text
        .parse::<toml::Table>()
        .map(|t| t.contains_key("builds"))
        .unwrap_or(true))
}
