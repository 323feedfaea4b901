//! Profiles read as a stream, so that a road of any length is rated in bounded memory: rows are
//! read, checked and resampled onto a uniform grid in blocks, never held whole.

use crate::error::InputError;
use crate::road::profile::AT_KNOT;
use crate::road::table::{
    distance_in_domain, height_in_domain, next_distance, parse_cell, Column, Scales,
};
use std::path::{Path, PathBuf};

/// One row of a two-path profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Distance along the profile, m.
    pub distance: f64,
    /// Left path height, m.
    pub left: f64,
    /// Right path height, m.
    pub right: f64,
}

/// Which columns of a CSV make the profile, and their units: by default `distance,left,right` or
/// `distance,elevation` in metres; otherwise a named distance column and height columns picked by
/// name or by channel number (1 = the first column besides the distance), as in a road file's
/// `measured` layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// Header of the distance column.
    pub distance: String,
    /// The left path's column; None: the header decides (`left,right` or `elevation`).
    pub left: Option<Column>,
    /// The right path's column; None: the left one (one path under both wheels).
    pub right: Option<Column>,
    /// Metres per file unit of the distances and of the heights.
    pub scales: Scales,
}

impl Default for Columns {
    fn default() -> Self {
        Columns {
            distance: "distance".to_string(),
            left: None,
            right: None,
            scales: Scales::METRES,
        }
    }
}

/// Reads the chosen columns of a CSV one row at a time, with the same rules and messages as the
/// in-memory reader: a header, numbers in the profile's domain, increasing distances without gaps.
pub struct CsvRows {
    path: PathBuf,
    reader: csv::Reader<std::fs::File>,
    record: csv::ByteRecord,
    /// Field index and header name of the distance, left and right columns.
    fields: [(usize, String); 3],
    two_paths: bool,
    scales: Scales,
    line: u64,
    previous: Option<f64>,
    first_step: Option<f64>,
    size: u64,
}

impl CsvRows {
    /// Opens the profile CSV at `path`, checking its header against `columns`.
    pub fn open(path: impl AsRef<Path>, columns: &Columns) -> Result<CsvRows, InputError> {
        let path = path.as_ref().to_path_buf();
        let file = std::fs::File::open(&path).map_err(|e| InputError::io(&path, &e))?;
        let size = file.metadata().map_or(0, |m| m.len());
        // Fields are trimmed where they are parsed: the reader's own trimming builds a new
        // record for every row.
        let mut reader = csv::ReaderBuilder::new()
            .buffer_capacity(1 << 20)
            .from_reader(file);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| InputError::new(&path, "line 1", format!("bad header: {e}")))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let fields = select(&path, &header, columns)?;
        let two_paths = fields[1].0 != fields[2].0;
        Ok(CsvRows {
            path,
            reader,
            record: csv::ByteRecord::new(),
            fields,
            two_paths,
            scales: columns.scales,
            line: 1,
            previous: None,
            first_step: None,
            size,
        })
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the file has two wheel paths (different left and right columns).
    pub(crate) fn two_paths(&self) -> bool {
        self.two_paths
    }

    /// Size of the file in bytes (0 if unknown), for progress.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Bytes of the file read so far, for progress.
    pub fn position(&self) -> u64 {
        self.reader.position().byte()
    }

    fn error(&self, column: &str, rule: impl std::fmt::Display) -> InputError {
        let location = if column.is_empty() {
            format!("line {}", self.line)
        } else {
            format!("line {}, column `{column}`", self.line)
        };
        InputError::new(&self.path, location, rule)
    }

    /// The number in column `k` of [`CsvRows::fields`], in metres and in its domain.
    fn number(&self, k: usize) -> Result<f64, InputError> {
        let (field, name) = &self.fields[k];
        let bytes = &self.record[*field];
        let checked = parse_cell(bytes).and_then(|v| {
            if k == 0 {
                distance_in_domain(bytes, v * self.scales.distance)
            } else {
                height_in_domain(bytes, v * self.scales.height)
            }
        });
        checked.map_err(|rule| self.error(name, rule))
    }

    /// The next row, or None at the end of the file.
    pub(crate) fn next_row(&mut self) -> Result<Option<Row>, InputError> {
        let more = self
            .reader
            .read_byte_record(&mut self.record)
            .map_err(|e| {
                // The error is about the record being read, not the last one read.
                if let Some(p) = e.position() {
                    self.line = p.line();
                }
                self.error("", e.to_string())
            })?;
        if !more {
            return Ok(None);
        }
        self.line = self.record.position().map_or(self.line + 1, |p| p.line());
        let distance = self.number(0)?;
        if let Some(prev) = self.previous {
            next_distance(prev, distance, self.first_step)
                .map_err(|rule| self.error(&self.fields[0].1, rule))?;
            self.first_step.get_or_insert(distance - prev);
        }
        self.previous = Some(distance);
        let left = self.number(1)?;
        let right = if self.two_paths {
            self.number(2)?
        } else {
            left
        };
        Ok(Some(Row {
            distance,
            left,
            right,
        }))
    }
}

/// How a user picks other columns, for the messages about a header.
pub(crate) const PICK: &str =
    "`iri` and `ride` take other columns with --distance, --left and --right, \
                        and so does a road file's `measured` layer";

/// The field indices and names of the distance, left and right columns of a CSV header.
fn select(
    path: &Path,
    header: &[String],
    columns: &Columns,
) -> Result<[(usize, String); 3], InputError> {
    let listed = || header.join(",");
    let distance = header
        .iter()
        .position(|h| *h == columns.distance)
        .ok_or_else(|| {
            InputError::new(
                path,
                "line 1",
                format!(
                    "no distance column `{}` in the header `{}` ({PICK})",
                    columns.distance,
                    listed()
                ),
            )
        })?;
    // The height channels: every column but the distance, in file order.
    let channels: Vec<usize> = (0..header.len()).filter(|&i| i != distance).collect();
    let pick = |column: &Column| -> Result<usize, InputError> {
        let found = match column {
            Column::Number(k) => (*k >= 1).then(|| channels.get(k - 1)).flatten().copied(),
            Column::Name(n) => channels.iter().copied().find(|&i| header[i] == *n),
        };
        found.ok_or_else(|| {
            InputError::new(
                path,
                "line 1",
                format!(
                    "no height column {column} in the header `{}` (numbers count from 1 over \
                     the columns besides the distance)",
                    listed()
                ),
            )
        })
    };
    let (left, right) = match (&columns.left, &columns.right) {
        (Some(l), r) => {
            let left = pick(l)?;
            (left, r.as_ref().map_or(Ok(left), pick)?)
        }
        (None, Some(_)) => {
            return Err(InputError::new(
                path,
                "line 1",
                "a right column needs a left one as well",
            ))
        }
        (None, None) => {
            let mut names = vec!["distance"];
            names.extend(channels.iter().map(|&i| header[i].as_str()));
            if crate::road::profile::profile_header(path, &names)? {
                (channels[0], channels[1])
            } else {
                (channels[0], channels[0])
            }
        }
    };
    let named = |i: usize| (i, header[i].clone());
    Ok([named(distance), named(left), named(right)])
}

/// Linear resampling of a row stream onto distances x₀ + k·spacing, so the exact discretisation
/// can use one constant step. Rows already on the grid pass through unchanged.
pub(crate) struct Uniform {
    spacing: f64,
    origin: f64,
    next_k: u64,
    previous: Option<Row>,
}

impl Uniform {
    pub fn new(spacing: f64) -> Uniform {
        Uniform {
            spacing,
            origin: 0.0,
            next_k: 0,
            previous: None,
        }
    }

    /// Feeds one input row and appends every grid sample it completes to `out`.
    pub fn push(&mut self, row: Row, out: &mut Vec<Row>) {
        let Some(prev) = self.previous else {
            self.origin = row.distance;
            self.next_k = 1;
            self.previous = Some(row);
            out.push(row);
            return;
        };
        loop {
            let x = self.origin + self.next_k as f64 * self.spacing;
            // A grid point within rounding of the row is the row itself: no interpolation noise.
            if (x - row.distance).abs() <= AT_KNOT * self.spacing {
                out.push(Row { distance: x, ..row });
                self.next_k += 1;
                break;
            }
            if x > row.distance {
                break;
            }
            let s = (x - prev.distance) / (row.distance - prev.distance);
            out.push(Row {
                distance: x,
                left: prev.left + s * (row.left - prev.left),
                right: prev.right + s * (row.right - prev.right),
            });
            self.next_k += 1;
        }
        self.previous = Some(row);
    }
}
