//! Measured files as read: a distance column and any number of named height channels, before the
//! wheel paths are chosen. Every reader checks what a hand-edited or exported file gets wrong and
//! names the file, line and rule.

use crate::error::InputError;
use std::path::Path;

/// Largest size of a height read from a profile file, m. 10 km holds any road on Earth even as an
/// absolute elevation (`datum = "file"`), so a cell beyond it is a corrupt or mis-scaled file; and
/// it keeps what the models form from heights (squares in RMS and IRI sums, tyre forces) finite,
/// where a 1e308 cell came out as NaN many samples later.
pub const MAX_HEIGHT: f64 = 1e4;

/// Largest size of a distance read from a profile file, m: 10 000 km, longer than any road
/// survey, and small enough that times (distance over speed) and sample counts stay printable.
pub const MAX_DISTANCE: f64 = 1e7;

/// Largest step between rows, in multiples of the profile's first step. Between rows the road is
/// interpolated linearly; over a few missing samples that is a fair repair, over a gap of this
/// many spacings (2.5 m at a 25 mm spacing) it would invent road that was never measured.
pub const MAX_GAP_STEPS: f64 = 100.0;

/// Metres per file unit of the distance column and of the height columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Metres per unit of the distance column.
    pub distance: f64,
    /// Metres per unit of the height columns.
    pub height: f64,
}

impl Scales {
    /// A file in metres.
    pub const METRES: Scales = Scales {
        distance: 1.0,
        height: 1.0,
    };
}

/// A cell or row of a profile file that breaks a rule of every profile reader.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub(crate) enum CellError {
    #[error(
        "height `{text}` ({metres:e} m) is beyond ±{MAX_HEIGHT} m, the most a road profile \
         can hold (check the file and its units)"
    )]
    Height { text: String, metres: f64 },
    #[error(
        "distance `{text}` ({metres:e} m) is beyond ±{MAX_DISTANCE:e} m, the most a road \
         profile can span (check the file and its units)"
    )]
    Distance { text: String, metres: f64 },
    #[error("distance {0} repeats the previous row's; distances must increase")]
    Repeated(f64),
    #[error("distances must increase: {x} follows {previous}")]
    Decreasing { x: f64, previous: f64 },
    #[error(
        "a gap of {gap} m after distance {previous}, more than {MAX_GAP_STEPS} times the \
         profile's first step ({first_step} m): the road between was not measured, and \
         interpolating it would invent it; split the file at the gap"
    )]
    Gap {
        gap: f64,
        previous: f64,
        first_step: f64,
    },
    #[error("cell is not valid UTF-8 text")]
    NotUtf8,
    #[error("blank cell; every cell needs a number")]
    Blank,
    #[error("`{0}` is not a number")]
    NotANumber(String),
    #[error("must be a finite number, got `{0}`")]
    NotFinite(String),
}

/// A cell's text as the file has it, for a message.
fn cell_text(cell: &[u8]) -> String {
    String::from_utf8_lossy(cell).trim().to_string()
}

/// A height cell in metres (`cell` as the file has it, read only for the message), or the rule it
/// breaks.
pub(crate) fn height_in_domain(cell: &[u8], metres: f64) -> Result<f64, CellError> {
    if metres.abs() <= MAX_HEIGHT {
        Ok(metres)
    } else {
        Err(CellError::Height {
            text: cell_text(cell),
            metres,
        })
    }
}

/// A distance cell in metres (`cell` as the file has it, read only for the message), or the rule
/// it breaks.
pub(crate) fn distance_in_domain(cell: &[u8], metres: f64) -> Result<f64, CellError> {
    if metres.abs() <= MAX_DISTANCE {
        Ok(metres)
    } else {
        Err(CellError::Distance {
            text: cell_text(cell),
            metres,
        })
    }
}

/// The rules for the next distance of a profile after `previous` (m), given the profile's first
/// step `first_step` once known: distances increase, and no step is a gap of more than
/// [`MAX_GAP_STEPS`] first steps. Every profile reader calls it, so all refuse the same files.
pub(crate) fn next_distance(
    previous: f64,
    x: f64,
    first_step: Option<f64>,
) -> Result<(), CellError> {
    if x == previous {
        return Err(CellError::Repeated(x));
    }
    if x < previous {
        return Err(CellError::Decreasing { x, previous });
    }
    match first_step {
        Some(dx) if x - previous > MAX_GAP_STEPS * dx => Err(CellError::Gap {
            gap: x - previous,
            previous,
            first_step: dx,
        }),
        _ => Ok(()),
    }
}

/// A measured file: strictly increasing distances (m) and channels of heights (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Distance of each row, m, strictly increasing.
    pub distance: Vec<f64>,
    /// Header name of each height channel.
    pub names: Vec<String>,
    /// Height channels, m, each as long as `distance`.
    pub channels: Vec<Vec<f64>>,
}

/// Metres per unit for the length units that profile files use.
pub(crate) fn metres_per(unit: &str) -> Option<f64> {
    Some(match unit.trim().to_ascii_lowercase().as_str() {
        "m" => 1.0,
        "mm" => 1e-3,
        "cm" => 1e-2,
        "km" => 1e3,
        "in" => 0.0254,
        "ft" => 0.3048,
        "mi" => 1609.344,
        _ => return None,
    })
}

/// The text of a file without its UTF-8 byte-order mark, which editors on Windows write and which
/// the CSV and TOML readers already skip: a text reader of ours must accept the same files.
pub(crate) fn without_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// A unit named by a user (road-file key or file header), or the error naming where it was.
pub(crate) fn unit_scale(
    file: &Path,
    location: impl Into<String>,
    unit: &str,
) -> Result<f64, InputError> {
    metres_per(unit).ok_or_else(|| {
        InputError::new(
            file,
            location,
            format!("unknown length unit `{unit}` (known: m, mm, cm, km, in, ft, mi)"),
        )
    })
}

impl Table {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.distance.len()
    }

    /// Whether the table has no row.
    pub fn is_empty(&self) -> bool {
        self.distance.is_empty()
    }

    /// Index of a channel by name (exact) or by 1-based number among the height channels.
    pub(crate) fn channel_index(&self, column: &Column) -> Option<usize> {
        match column {
            Column::Number(k) => (*k >= 1 && *k <= self.channels.len()).then(|| k - 1),
            Column::Name(name) => self.names.iter().position(|n| n == name),
        }
    }

    /// Reads a CSV whose header names `distance` first and then the height channels, in the
    /// units of `scales`.
    pub fn read_csv(path: &Path, scales: Scales) -> Result<Table, InputError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_path(path)
            .map_err(|e| InputError::whole_file(path, format!("cannot read: {e}")))?;
        let header = reader
            .headers()
            .map_err(|e| InputError::new(path, "line 1", format!("bad header: {e}")))?
            .clone();
        if header.len() < 2 || &header[0] != "distance" {
            return Err(InputError::new(
                path,
                "line 1",
                format!(
                    "header must start with `distance` and name at least one height column \
                     (e.g. `distance,left,right` or `distance,elevation`), got `{}`",
                    header.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        }
        let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
        if let Some(blank) = names.iter().position(String::is_empty) {
            return Err(InputError::new(
                path,
                "line 1",
                format!("column {} has no name", blank + 2),
            ));
        }
        let mut builder = Builder::new(path, names, scales);
        let mut record = csv::ByteRecord::new();
        loop {
            match reader.read_byte_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => {
                    let line = e.position().map_or(0, |p| p.line());
                    return Err(InputError::new(path, format!("line {line}"), e.to_string()));
                }
            }
            let line = record.position().map_or(0, |p| p.line());
            builder.row(line, record.iter())?;
        }
        builder.finish("a header but no data rows")
    }

    /// Reads whitespace-separated columns without a header: distance then the height channels
    /// (named `1`, `2`, …), in the units of `scales`. Blank lines and lines starting with `#` are
    /// skipped.
    pub fn read_columns(path: &Path, scales: Scales) -> Result<Table, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        let mut builder: Option<Builder> = None;
        for (i, line) in without_bom(&text).lines().enumerate() {
            let trimmed = line.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let b = builder.get_or_insert_with(|| {
                let width = trimmed.split_whitespace().count();
                Builder::new(
                    path,
                    (1..width.max(2)).map(|k| k.to_string()).collect(),
                    scales,
                )
            });
            b.row(i as u64 + 1, trimmed.split_whitespace().map(str::as_bytes))?;
        }
        match builder {
            Some(b) => b.finish("no data rows"),
            None => Err(InputError::whole_file(path, "no data rows")),
        }
    }
}

/// Which column a wheel path comes from: a header name or a 1-based channel number.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum Column {
    /// The channel with this 1-based number among the height channels.
    Number(usize),
    /// The channel with this header name.
    Name(String),
}

impl std::str::FromStr for Column {
    type Err = std::convert::Infallible;
    /// A whole number is a channel number, anything else a header name.
    fn from_str(s: &str) -> Result<Column, Self::Err> {
        Ok(match s.trim().parse::<usize>() {
            Ok(k) => Column::Number(k),
            Err(_) => Column::Name(s.trim().to_string()),
        })
    }
}

impl std::fmt::Display for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Column::Number(k) => write!(f, "{k}"),
            Column::Name(n) => write!(f, "`{n}`"),
        }
    }
}

/// Accumulates checked rows; shared by the text readers so they enforce the same rules.
pub(crate) struct Builder<'a> {
    path: &'a Path,
    table: Table,
    scales: Scales,
    first_line: Option<u64>,
}

impl<'a> Builder<'a> {
    pub(crate) fn new(path: &'a Path, names: Vec<String>, scales: Scales) -> Self {
        let channels = vec![Vec::new(); names.len()];
        Builder {
            path,
            table: Table {
                distance: Vec::new(),
                names,
                channels,
            },
            scales,
            first_line: None,
        }
    }

    fn column_name(&self, j: usize) -> String {
        if j == 0 {
            "distance".to_string()
        } else {
            self.table.names[j - 1].clone()
        }
    }

    pub(crate) fn row<'c>(
        &mut self,
        line: u64,
        cells: impl Iterator<Item = &'c [u8]>,
    ) -> Result<(), InputError> {
        let width = self.table.channels.len() + 1;
        self.first_line.get_or_insert(line);
        let mut n = 0;
        for (j, cell) in cells.enumerate() {
            if j >= width {
                n = j + 1;
                continue;
            }
            n = j + 1;
            let at = || format!("line {line}, column `{}`", self.column_name(j));
            let v = parse_cell(cell)
                .and_then(|v| {
                    if j == 0 {
                        distance_in_domain(cell, v * self.scales.distance)
                    } else {
                        height_in_domain(cell, v * self.scales.height)
                    }
                })
                .map_err(|rule| InputError::new(self.path, at(), rule))?;
            if j == 0 {
                let d = &self.table.distance;
                if let Some(&prev) = d.last() {
                    let first_step = (d.len() >= 2).then(|| d[1] - d[0]);
                    next_distance(prev, v, first_step)
                        .map_err(|rule| InputError::new(self.path, at(), rule))?;
                }
                self.table.distance.push(v);
            } else {
                self.table.channels[j - 1].push(v);
            }
        }
        if n != width {
            return Err(InputError::new(
                self.path,
                format!("line {line}"),
                format!("expected {width} columns, found {n}"),
            ));
        }
        Ok(())
    }

    pub(crate) fn finish(self, empty_rule: &str) -> Result<Table, InputError> {
        match self.table.len() {
            0 => Err(InputError::whole_file(self.path, empty_rule)),
            1 => Err(InputError::new(
                self.path,
                format!("line {}", self.first_line.unwrap_or(1)),
                "a profile needs at least two rows of data",
            )),
            _ => Ok(self.table),
        }
    }
}

/// A number cell: not blank, a number, finite.
pub(crate) fn parse_cell(cell: &[u8]) -> Result<f64, CellError> {
    let text = std::str::from_utf8(cell)
        .map_err(|_| CellError::NotUtf8)?
        .trim();
    if text.is_empty() {
        return Err(CellError::Blank);
    }
    let v: f64 = text
        .parse()
        .map_err(|_| CellError::NotANumber(text.to_string()))?;
    if !v.is_finite() {
        return Err(CellError::NotFinite(text.to_string()));
    }
    Ok(v)
}
