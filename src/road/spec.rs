//! Road files: TOML describing a road as a list of layers summed (shapes, random roads, measured
//! files), with flat lead-in and lead-out. Format and examples: docs/roads.md.

use super::crg::CrgSurface;
use super::erd::Erd;
use super::filter::{self, Filter};
use super::inputs::{Road, Side};
use super::iso8608::{self, Coherence, Iso8608, PathRelation};
use super::profile::Profile;
use super::shapes::{Bump, BumpShape, Sine, Sweep, WheelPaths};
use super::table::{unit_scale, Column, Scales, Table};
use crate::error::{toml_error, InputError};
use crate::limits::road::{self as road_limits, DISTANCE, HEIGHT};
use crate::limits::{self, Domain};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoad {
    name: Option<String>,
    #[serde(default)]
    lead_in: f64,
    #[serde(default)]
    lead_out: f64,
    #[serde(default)]
    layer: Vec<RawLayer>,
}

#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum RawLayer {
    Bump {
        shape: BumpShape,
        height: f64,
        length: f64,
        #[serde(default)]
        start: f64,
        path: WheelPaths,
    },
    Sine {
        amplitude: f64,
        wavelength: f64,
        length: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        start: f64,
        #[serde(default)]
        fade_in: f64,
        #[serde(default)]
        fade_out: f64,
    },
    SweptSine {
        amplitude: f64,
        /// [start, end] wavelengths, m.
        wavelengths: [f64; 2],
        length: f64,
        #[serde(default)]
        sweep: SweepLaw,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        start: f64,
        #[serde(default)]
        fade_in: f64,
        #[serde(default)]
        fade_out: f64,
    },
    Iso8608 {
        class: Option<String>,
        gd_n0: Option<f64>,
        #[serde(default = "two")]
        waviness: f64,
        length: f64,
        #[serde(default = "default_spacing")]
        spacing: f64,
        #[serde(default)]
        seed: u64,
        band: Option<[f64; 2]>,
        #[serde(default)]
        paths: RawPaths,
        track: Option<f64>,
        decay: Option<f64>,
        #[serde(default)]
        start: f64,
    },
    Measured(RawMeasured),
}

fn two() -> f64 {
    2.0
}

fn default_spacing() -> f64 {
    0.05
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(rename_all = "kebab-case")]
enum SweepLaw {
    #[default]
    Log,
    Linear,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum RawPaths {
    #[default]
    Identical,
    Independent,
    Isotropic,
    Exponential,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct RawMeasured {
    file: PathBuf,
    format: Option<Format>,
    units: Option<String>,
    distance_units: Option<String>,
    left: Option<Columns>,
    right: Option<Columns>,
    track: Option<f64>,
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    datum: Datum,
    spacing: Option<f64>,
    #[serde(default)]
    filters: Vec<RawFilter>,
    #[serde(default)]
    start: f64,
}

/// Measured-file formats.
#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// CSV with a header: `distance` then height columns.
    Csv,
    /// Whitespace-separated `distance height…` rows without a header.
    Columns,
    /// An ERD file (RPC/nCode), channels as profiles.
    Erd,
    /// An OpenCRG road surface, wheel paths cut across it.
    Crg,
}

impl Format {
    /// The format a file's extension implies: .csv, .erd, .crg, anything else columns.
    pub fn of(path: &Path) -> Format {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => Format::Csv,
            Some("erd") => Format::Erd,
            Some("crg") => Format::Crg,
            _ => Format::Columns,
        }
    }
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum Columns {
    One(Column),
    Many(Vec<Column>),
}

impl Columns {
    fn list(&self) -> Vec<Column> {
        match self {
            Columns::One(c) => vec![c.clone()],
            Columns::Many(v) => v.clone(),
        }
    }
}

/// Where heights are measured from.
#[derive(Deserialize, Default, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "kebab-case")]
pub enum Datum {
    /// Each path shifted to start at height 0, so that the lead-in is level with the static car.
    #[default]
    Start,
    /// Heights as in the file.
    File,
}

#[derive(Deserialize, Clone)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum RawFilter {
    HighPass {
        wavelength: f64,
        #[serde(default = "default_order")]
        order: usize,
    },
    LowPass {
        wavelength: f64,
        #[serde(default = "default_order")]
        order: usize,
    },
    BandPass {
        long_wavelength: f64,
        short_wavelength: f64,
        #[serde(default = "default_order")]
        order: usize,
    },
    MovingAverage {
        #[serde(default = "quarter_metre")]
        length: f64,
    },
}

fn default_order() -> usize {
    2
}

fn quarter_metre() -> f64 {
    0.25
}

/// A measured layer, checked, with its file resolved against the road file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The measured file.
    pub file: PathBuf,
    /// Its format, as given or by extension.
    pub format: Format,
    /// Unit of the heights; `None` is m (or the ERD file's `UNITSNAM`).
    pub units: Option<String>,
    /// Unit of the distances; `None` is m (or the ERD file's `XUNITS`).
    pub distance_units: Option<String>,
    /// Channels averaged into the left path; `None` takes the file's default.
    pub left: Option<Vec<Column>>,
    /// Channels averaged into the right path; `None` takes the file's default.
    pub right: Option<Vec<Column>>,
    /// OpenCRG only: distance between the wheel paths, m.
    pub track: Option<f64>,
    /// OpenCRG only: lateral offset of the paths' centre line, m (positive to the left).
    pub offset: f64,
    /// Where the heights' zero is.
    pub datum: Datum,
    /// Uniform spacing to resample to, m; `None` keeps the file's samples.
    pub spacing: Option<f64>,
    /// Filters applied in order to both paths.
    pub filters: Vec<Filter>,
    /// Distance at which the first sample is laid, m.
    pub start: f64,
}

/// One layer of a road file, checked.
#[derive(Debug, Clone, PartialEq)]
pub enum LayerSpec {
    /// A bump.
    Bump(Bump),
    /// A sine or swept sine.
    Sine(Sine),
    /// A generated ISO 8608 road.
    Iso8608 {
        /// What to generate.
        road: Iso8608,
        /// Distance at which its first sample is laid, m.
        start: f64,
    },
    /// A measured file.
    Measured(Measured),
}

/// A road file, checked; [`RoadSpec::build`] reads its files and makes the road.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    /// The road file.
    pub file: PathBuf,
    /// Name shown in reports.
    pub name: String,
    /// Flat road before the layers' start, m.
    pub lead_in: f64,
    /// Flat road after the layers' end, m.
    pub lead_out: f64,
    /// The layers, summed.
    pub layers: Vec<LayerSpec>,
}

/// The sum of a road file's layers, with flat lead-in and lead-out: each layer keeps its own
/// rule outside its extent (shapes are 0, sampled roads hold their end heights).
pub struct Layered {
    /// Name shown in reports.
    pub name: String,
    layers: Vec<Box<dyn Road>>,
    extent: (f64, f64),
}

impl Road for Layered {
    fn height(&self, side: Side, x: f64) -> f64 {
        self.layers.iter().map(|l| l.height(side, x)).sum()
    }

    fn slope(&self, side: Side, x: f64) -> f64 {
        self.layers.iter().map(|l| l.slope(side, x)).sum()
    }

    fn extent(&self) -> (f64, f64) {
        self.extent
    }
}

/// Reads a road file and builds its road (the function `simulate --road` calls).
pub fn load(path: impl AsRef<Path>) -> Result<Box<dyn Road>, InputError> {
    Ok(Box::new(RoadSpec::load(path)?.build()?))
}

/// Checks a value of a key: finite and satisfying `ok`, else the rule.
struct Check<'a> {
    file: &'a Path,
    layer: usize,
}

impl Check<'_> {
    fn at(&self, key: &str) -> String {
        format!("layer {}, key `{key}`", self.layer + 1)
    }

    fn err(&self, key: &str, rule: impl std::fmt::Display) -> InputError {
        InputError::new(self.file, self.at(key), rule)
    }

    /// A length, spacing, wavelength or track: positive, at most [`limits::DISTANCE`]'s bound.
    fn positive(&self, key: &str, v: f64) -> Result<f64, InputError> {
        if v > 0.0 && v <= DISTANCE.high {
            Ok(v)
        } else {
            Err(self.err(
                key,
                format!(
                    "must be a positive number of metres up to {:e}, got {v:e}",
                    DISTANCE.high
                ),
            ))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<f64, InputError> {
        if v >= 0.0 && v <= DISTANCE.high {
            Ok(v)
        } else {
            Err(self.err(
                key,
                format!(
                    "must be zero or more metres up to {:e}, got {v:e}",
                    DISTANCE.high
                ),
            ))
        }
    }

    /// A position along the road (a start, an offset).
    fn distance(&self, key: &str, v: f64) -> Result<f64, InputError> {
        self.within(key, v, DISTANCE)
    }

    /// A shape's height or amplitude.
    fn height(&self, key: &str, v: f64) -> Result<f64, InputError> {
        self.within(key, v, HEIGHT)
    }

    fn within(&self, key: &str, v: f64, domain: Domain) -> Result<f64, InputError> {
        domain.check(v).map_err(|rule| self.err(key, rule))
    }

    fn finite(&self, key: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("must be finite, got {v}")))
        }
    }

    fn fades(&self, length: f64, fade_in: f64, fade_out: f64) -> Result<(f64, f64), InputError> {
        let fi = self.non_negative("fade_in", fade_in)?;
        let fo = self.non_negative("fade_out", fade_out)?;
        if fi + fo > length {
            return Err(self.err(
                "fade_in",
                format!(
                    "fade_in + fade_out ({}) exceed the length ({length})",
                    fi + fo
                ),
            ));
        }
        Ok((fi, fo))
    }
}

impl RoadSpec {
    /// The wavelength of a road of one sine of fixed wavelength, m (a scenario's report gives
    /// each channel's gain and phase at the frequency it excites); `None` for any other road.
    pub fn wavelength(&self) -> Option<f64> {
        match self.layers.as_slice() {
            [LayerSpec::Sine(Sine {
                sweep: Sweep::Fixed { wavelength },
                ..
            })] => Some(*wavelength),
            _ => None,
        }
    }

    /// Reads and checks the road file at `path` without reading the files it names.
    pub fn load(path: impl AsRef<Path>) -> Result<RoadSpec, InputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        RoadSpec::from_toml(&text, path)
    }

    /// Parses and checks road TOML; `file` names the source in errors and measured files are
    /// found relative to its folder.
    pub fn from_toml(text: &str, file: impl AsRef<Path>) -> Result<RoadSpec, InputError> {
        let file = file.as_ref();
        let raw: RawRoad = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        RoadSpec::from_raw(raw, file)
    }

    /// Parses and checks the inline `[road]` table of a scenario file's `text`, read in place so
    /// that errors name the scenario's own lines (a re-serialised copy of the table numbered
    /// its lines from 1).
    pub(crate) fn from_scenario_toml(
        text: &str,
        file: impl AsRef<Path>,
    ) -> Result<RoadSpec, InputError> {
        /// The scenario's other keys are the scenario's to check.
        #[derive(Deserialize)]
        struct WithRoad {
            road: RawRoad,
        }
        let file = file.as_ref();
        let raw: WithRoad = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        RoadSpec::from_raw(raw.road, file).map_err(|e| {
            if e.location.starts_with("line") {
                e
            } else {
                let location = format!("table `road`, {}", e.location);
                InputError::new(&e.file, location.trim_end_matches(", "), e.rule)
            }
        })
    }

    fn from_raw(raw: RawRoad, file: &Path) -> Result<RoadSpec, InputError> {
        let whole = |key: &str, rule: String| InputError::new(file, format!("key `{key}`"), rule);
        for (key, v) in [("lead_in", raw.lead_in), ("lead_out", raw.lead_out)] {
            if !(v >= 0.0 && v <= DISTANCE.high) {
                return Err(whole(
                    key,
                    format!(
                        "must be zero or more metres up to {:e}, got {v:e}",
                        DISTANCE.high
                    ),
                ));
            }
        }
        if raw.layer.is_empty() {
            return Err(InputError::whole_file(
                file,
                "a road needs at least one [[layer]] (bump, sine, swept-sine, iso8608 or measured)",
            ));
        }
        let base = file.parent().unwrap_or(Path::new("."));
        let layers = raw
            .layer
            .into_iter()
            .enumerate()
            .map(|(i, l)| check_layer(l, &Check { file, layer: i }, base))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(RoadSpec {
            file: file.to_path_buf(),
            name: raw.name.unwrap_or_else(|| {
                file.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            lead_in: raw.lead_in,
            lead_out: raw.lead_out,
            layers,
        })
    }

    /// The spacing to sample the road at: `given`, else the finest `spacing` a layer states (an
    /// ISO 8608 road's, or the resampling of a measured file), else [`DEFAULT_SPACING`], so that a
    /// road generated or shown from the file keeps the detail its layers have.
    pub(crate) fn sampling_spacing(&self, given: Option<f64>) -> f64 {
        let stated = self.layers.iter().filter_map(|l| match l {
            LayerSpec::Iso8608 { road, .. } => Some(road.spacing),
            LayerSpec::Measured(m) => m.spacing,
            LayerSpec::Bump(_) | LayerSpec::Sine(_) => None,
        });
        given
            .or_else(|| stated.reduce(f64::min))
            .unwrap_or(DEFAULT_SPACING)
    }

    /// Reads the measured files, generates the random roads, and sums the layers.
    pub fn build(&self) -> Result<Layered, InputError> {
        let mut layers: Vec<Box<dyn Road>> = Vec::with_capacity(self.layers.len());
        for (i, layer) in self.layers.iter().enumerate() {
            layers.push(match layer {
                LayerSpec::Bump(b) => Box::new(*b),
                LayerSpec::Sine(s) => Box::new(*s),
                LayerSpec::Iso8608 { road, start } => {
                    let mut p = road.generate();
                    p.distance.iter_mut().for_each(|x| *x += start);
                    Box::new(p)
                }
                LayerSpec::Measured(m) => Box::new(m.read(&self.file, i)?),
            });
        }
        let lo = layers
            .iter()
            .map(|l| l.extent().0)
            .fold(f64::INFINITY, f64::min);
        let hi = layers
            .iter()
            .map(|l| l.extent().1)
            .fold(f64::NEG_INFINITY, f64::max);
        Ok(Layered {
            name: self.name.clone(),
            layers,
            extent: (lo - self.lead_in, hi + self.lead_out),
        })
    }
}

fn check_layer(raw: RawLayer, c: &Check, base: &Path) -> Result<LayerSpec, InputError> {
    Ok(match raw {
        RawLayer::Bump {
            shape,
            height,
            length,
            start,
            path,
        } => LayerSpec::Bump(Bump {
            shape,
            height: c.height("height", height)?,
            length: c.positive("length", length)?,
            start: c.distance("start", start)?,
            paths: path,
        }),
        RawLayer::Sine {
            amplitude,
            wavelength,
            length,
            phase,
            start,
            fade_in,
            fade_out,
        } => {
            let length = c.positive("length", length)?;
            let (fade_in, fade_out) = c.fades(length, fade_in, fade_out)?;
            LayerSpec::Sine(Sine {
                amplitude: c.height("amplitude", amplitude)?,
                sweep: Sweep::Fixed {
                    wavelength: c.positive("wavelength", wavelength)?,
                },
                phase: c.finite("phase", phase)?.to_radians(),
                start: c.distance("start", start)?,
                length,
                fade_in,
                fade_out,
            })
        }
        RawLayer::SweptSine {
            amplitude,
            wavelengths,
            length,
            sweep,
            phase,
            start,
            fade_in,
            fade_out,
        } => {
            let length = c.positive("length", length)?;
            let (fade_in, fade_out) = c.fades(length, fade_in, fade_out)?;
            let n1 = 1.0 / c.positive("wavelengths", wavelengths[0])?;
            let n2 = 1.0 / c.positive("wavelengths", wavelengths[1])?;
            LayerSpec::Sine(Sine {
                amplitude: c.height("amplitude", amplitude)?,
                sweep: match sweep {
                    SweepLaw::Log => Sweep::Log { n1, n2 },
                    SweepLaw::Linear => Sweep::Linear { n1, n2 },
                },
                phase: c.finite("phase", phase)?.to_radians(),
                start: c.distance("start", start)?,
                length,
                fade_in,
                fade_out,
            })
        }
        RawLayer::Iso8608 {
            class,
            gd_n0,
            waviness,
            length,
            spacing,
            seed,
            band,
            paths,
            track,
            decay,
            start,
        } => {
            let gd_n0 = match (class, gd_n0) {
                (Some(k), None) => {
                    iso8608::class_named(&k)
                        .ok_or_else(|| c.err("class", format!("must be one of A–H, got `{k}`")))?
                        .mean
                }
                (None, Some(g)) => c.within("gd_n0", g, road_limits::GD_N0)?,
                _ => {
                    return Err(c.err(
                        "class",
                        "give exactly one of `class` (A–H) and `gd_n0` (m³)",
                    ))
                }
            };
            c.within("waviness", waviness, road_limits::WAVINESS)?;
            let length = c.positive("length", length)?;
            let spacing = c.positive("spacing", spacing)?;
            if length < 4.0 * spacing {
                return Err(c.err("length", "must be at least four spacings"));
            }
            limits::sample_count((length / spacing).round(), limits::MAX_SAMPLES).map_err(
                |rule| {
                    c.err(
                        "spacing",
                        format!("a length of {length} m at a spacing of {spacing} m {rule}"),
                    )
                },
            )?;
            let band = match band {
                Some([lo, hi]) if lo > 0.0 && hi > lo && hi.is_finite() => (lo, hi),
                Some([lo, hi]) => {
                    return Err(c.err(
                        "band",
                        format!("needs 0 < low < high cycles/m, got [{lo}, {hi}]"),
                    ))
                }
                None => iso8608::BAND,
            };
            if band.0 >= 0.5 / spacing {
                return Err(c.err(
                    "band",
                    format!("starts at {} cycles/m, above the Nyquist frequency of the spacing ({} cycles/m)", band.0, 0.5 / spacing),
                ));
            }
            let need_track = |c: &Check| -> Result<f64, InputError> {
                c.positive(
                    "track",
                    track.ok_or_else(|| {
                        c.err("track", "coherent paths need the `track` (m) between them")
                    })?,
                )
            };
            let relation = match paths {
                RawPaths::Identical => PathRelation::Identical,
                RawPaths::Independent => PathRelation::Independent,
                RawPaths::Isotropic => PathRelation::Coherent {
                    track: need_track(c)?,
                    model: Coherence::Isotropic,
                },
                RawPaths::Exponential => PathRelation::Coherent {
                    track: need_track(c)?,
                    model: Coherence::Exponential {
                        decay: c.positive(
                            "decay",
                            decay.ok_or_else(|| {
                                c.err("decay", "the exponential coherence needs `decay`")
                            })?,
                        )?,
                    },
                },
            };
            if track.is_some() && matches!(paths, RawPaths::Identical | RawPaths::Independent) {
                return Err(c.err(
                    "track",
                    "only coherent paths (`isotropic`, `exponential`) use a track",
                ));
            }
            if decay.is_some() && paths != RawPaths::Exponential {
                return Err(c.err("decay", "only `paths = \"exponential\"` uses a decay"));
            }
            LayerSpec::Iso8608 {
                road: Iso8608 {
                    gd_n0,
                    waviness,
                    length,
                    spacing,
                    seed,
                    band,
                    paths: relation,
                },
                start: c.distance("start", start)?,
            }
        }
        RawLayer::Measured(m) => LayerSpec::Measured(check_measured(m, c, base)?),
    })
}

fn check_measured(m: RawMeasured, c: &Check, base: &Path) -> Result<Measured, InputError> {
    let file = base.join(&m.file);
    let format = m.format.unwrap_or_else(|| Format::of(&file));
    if let Some(s) = m.spacing {
        c.positive("spacing", s)?;
    }
    if format == Format::Crg {
        for (key, given) in [
            ("units", m.units.is_some()),
            ("distance_units", m.distance_units.is_some()),
            ("left", m.left.is_some()),
            ("right", m.right.is_some()),
        ] {
            if given {
                return Err(c.err(
                    key,
                    "an OpenCRG file states its own grid; use `track` and `offset`",
                ));
            }
        }
        c.positive(
            "track",
            m.track.ok_or_else(|| {
                c.err(
                    "track",
                    "an OpenCRG layer needs the `track` (m) between the wheel paths",
                )
            })?,
        )?;
    } else if m.track.is_some() {
        return Err(c.err("track", "only OpenCRG layers take a track"));
    }
    for (key, unit) in [("units", &m.units), ("distance_units", &m.distance_units)] {
        if let Some(u) = unit {
            unit_scale(c.file, c.at(key), u)?;
        }
    }
    let filters = m
        .filters
        .iter()
        .map(|f| {
            Ok(match *f {
                RawFilter::HighPass { wavelength, order } => Filter::HighPass {
                    wavelength: c.positive("filters.wavelength", wavelength)?,
                    order: check_order(c, order)?,
                },
                RawFilter::LowPass { wavelength, order } => Filter::LowPass {
                    wavelength: c.positive("filters.wavelength", wavelength)?,
                    order: check_order(c, order)?,
                },
                RawFilter::BandPass {
                    long_wavelength,
                    short_wavelength,
                    order,
                } => {
                    let long = c.positive("filters.long_wavelength", long_wavelength)?;
                    let short = c.positive("filters.short_wavelength", short_wavelength)?;
                    filter::band(long, short)
                        .map_err(|rule| c.err("filters.short_wavelength", rule.to_string()))?;
                    Filter::BandPass {
                        long,
                        short,
                        order: check_order(c, order)?,
                    }
                }
                RawFilter::MovingAverage { length } => Filter::MovingAverage {
                    length: c.positive("filters.length", length)?,
                },
            })
        })
        .collect::<Result<Vec<_>, InputError>>()?;
    Ok(Measured {
        file,
        format,
        units: m.units,
        distance_units: m.distance_units,
        left: m.left.map(|l| l.list()),
        right: m.right.map(|r| r.list()),
        track: m.track,
        offset: c.distance("offset", m.offset)?,
        datum: m.datum,
        spacing: m.spacing,
        filters,
        start: c.distance("start", m.start)?,
    })
}

fn check_order(c: &Check, order: usize) -> Result<usize, InputError> {
    filter::order(order as f64).map_err(|rule| c.err("filters.order", rule.to_string()))
}

impl Measured {
    /// A measured file with the defaults: the format from the extension, metres, the wheel paths
    /// by the usual column names, heights from the first sample, no filters.
    pub fn plain(file: impl Into<PathBuf>) -> Measured {
        let file = file.into();
        Measured {
            format: Format::of(&file),
            file,
            units: None,
            distance_units: None,
            left: None,
            right: None,
            track: None,
            offset: 0.0,
            datum: Datum::Start,
            spacing: None,
            filters: Vec::new(),
            start: 0.0,
        }
    }

    /// Reads and prepares the file: units, wheel paths (the mean of the listed channels),
    /// resampling, filters, datum, and the shift to `start`. Errors about the layer's keys name
    /// `road_file` and the layer (0-based `layer`).
    pub fn read(&self, road_file: &Path, layer: usize) -> Result<Profile, InputError> {
        let c = Check {
            file: road_file,
            layer,
        };
        let path = self.file.as_path();
        let mut profile = match self.format {
            Format::Crg => {
                let track = self.track.ok_or_else(|| {
                    InputError::whole_file(
                        path,
                        "an OpenCRG surface needs the track between the wheel paths: read it through a road file with `track`",
                    )
                })?;
                CrgSurface::read(path)?.wheel_paths(track, self.offset)
            }
            Format::Erd => {
                let table = Erd::read(path)?.to_table(
                    path,
                    self.units.as_deref(),
                    self.distance_units.as_deref(),
                )?;
                self.select(table, &c)?
            }
            Format::Csv | Format::Columns => {
                let scales = Scales {
                    distance: unit_scale(
                        road_file,
                        c.at("distance_units"),
                        self.distance_units.as_deref().unwrap_or("m"),
                    )?,
                    height: unit_scale(
                        road_file,
                        c.at("units"),
                        self.units.as_deref().unwrap_or("m"),
                    )?,
                };
                let table = if self.format == Format::Csv {
                    Table::read_csv(path, scales)?
                } else {
                    Table::read_columns(path, scales)?
                };
                self.select(table, &c)?
            }
        };
        if let Some(dx) = self.spacing {
            let (a, b) = profile.extent();
            if dx >= b - a {
                return Err(c.err(
                    "spacing",
                    format!("{dx} m is not shorter than the profile ({} m)", b - a),
                ));
            }
            profile = profile
                .resampled(dx)
                .map_err(|rule| c.err("spacing", rule))?;
        }
        if !self.filters.is_empty() {
            let dx = profile.uniform_spacing().ok_or_else(|| {
                InputError::whole_file(path, "samples are not evenly spaced, which the filters need; give `spacing` to resample")
            })?;
            for f in &self.filters {
                for side in [Side::Left, Side::Right] {
                    let filtered = f
                        .apply(&profile.distance, profile.path(side), dx)
                        .map_err(|rule| c.err("filters", rule.to_string()))?;
                    *profile.path_mut(side) = filtered;
                }
            }
        }
        if self.datum == Datum::Start {
            for side in [Side::Left, Side::Right] {
                let z = profile.path_mut(side);
                let z0 = z[0];
                z.iter_mut().for_each(|v| *v -= z0);
            }
        }
        let shift = self.start - profile.distance[0];
        profile.distance.iter_mut().for_each(|d| *d += shift);
        Ok(profile)
    }

    /// The wheel paths from a table: the listed channels' mean, or the defaults (`left`/`right`
    /// by name, one channel on both paths, or channels 1 and 2).
    /// Takes the wheel paths out of `table`: a path that is one channel of its own is moved, not
    /// copied, so a long profile is held once.
    fn select(&self, mut table: Table, c: &Check) -> Result<Profile, InputError> {
        let names = |k: &[&str]| {
            table.names.len() == k.len() && table.names.iter().zip(k).all(|(a, b)| a == b)
        };
        let (left, right) = match (&self.left, &self.right) {
            (Some(l), Some(r)) => (l.clone(), r.clone()),
            (Some(l), None) => (l.clone(), l.clone()),
            (None, Some(_)) => return Err(c.err("left", "give `left` as well as `right`")),
            (None, None) if names(&["left", "right"]) || table.channels.len() == 2 => {
                (vec![Column::Number(1)], vec![Column::Number(2)])
            }
            (None, None) if table.channels.len() == 1 => (vec![Column::Number(1)], vec![Column::Number(1)]),
            (None, None) => {
                return Err(c.err(
                    "left",
                    format!(
                        "the file has {} height channels ({}); say which make the `left` and `right` paths",
                        table.channels.len(),
                        table.names.join(", ")
                    ),
                ))
            }
        };
        let indices = |key: &str, cols: &[Column]| -> Result<Vec<usize>, InputError> {
            if cols.is_empty() {
                return Err(c.err(key, "lists no channels"));
            }
            cols.iter()
                .map(|col| {
                    table.channel_index(col).ok_or_else(|| {
                        c.err(
                            key,
                            format!(
                                "no channel {col} in {} (channels: {})",
                                self.file.display(),
                                table.names.join(", ")
                            ),
                        )
                    })
                })
                .collect()
        };
        let (left, right) = (indices("left", &left)?, indices("right", &right)?);
        let mut path = |idx: &[usize], others: &[usize]| -> Vec<f64> {
            if let [j] = idx {
                if !others.contains(j) {
                    return std::mem::take(&mut table.channels[*j]);
                }
            }
            let w = 1.0 / idx.len() as f64;
            (0..table.distance.len())
                .map(|r| idx.iter().map(|&j| table.channels[j][r]).sum::<f64>() * w)
                .collect()
        };
        let left_path = path(&left, &right);
        let right_path = path(&right, &[]);
        Ok(Profile {
            distance: table.distance,
            left: left_path,
            right: right_path,
        })
    }
}

/// Spacing a road of shapes alone is sampled at, m.
pub(crate) const DEFAULT_SPACING: f64 = 0.05;

/// A profile from either a road file (`.toml`, sampled at `RoadSpec::sampling_spacing`) or a
/// measured file read with the defaults of [`Measured::plain`].
pub fn profile_of(path: &Path, spacing: Option<f64>) -> Result<Profile, InputError> {
    let is_toml = path.extension().and_then(|e| e.to_str()) == Some("toml");
    if is_toml {
        let spec = RoadSpec::load(path)?;
        let road = spec.build()?;
        let (a, b) = road.extent();
        Profile::sample(&road, a, b, spec.sampling_spacing(spacing))
            .map_err(|rule| InputError::whole_file(path, format!("sampled, the road's {rule}")))
    } else {
        let p = Measured::plain(path).read(path, 0)?;
        match spacing {
            Some(dx) => p.resampled(dx).map_err(|rule| {
                InputError::whole_file(path, format!("resampled, the profile's {rule}"))
            }),
            None => Ok(p),
        }
    }
}
