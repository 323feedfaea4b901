//! ERD files (UMTRI Engineering Research Division format, as exchanged by ProVAL and RoadRuf), text
//! form. What this reader implements:
//!
//! - line 1: `ERDFILEV2.00`;
//! - line 2: comma-separated numbers; the 1st is the number of channels, the 2nd the number of
//!   samples per channel, the 6th the sample interval (in `XUNITS`). The 3rd, 4th, 5th and 7th
//!   describe the storage layout and are not interpreted (the data rows are read as text);
//! - keyword lines until `END`: the keyword fills columns 1–8, its value follows. Honoured:
//!   `UNITSNAM` (one unit per channel), `XUNITS`, `SHORTNAM` (channel names), `TITLE`; others
//!   are kept out of the way;
//! - after `END`, one row per sample with one number per channel (whitespace or commas between).
//!
//! The first sample is at distance 0. The binary form (header file plus a `.bin` data file) is
//! not read.

use super::profile::Profile;
use super::table::{
    distance_in_domain, height_in_domain, parse_cell, unit_scale, without_bom, Table, MAX_HEIGHT,
};
use crate::error::InputError;
use std::io::Write;
use std::path::Path;

/// An ERD file's channels in their stated units, with the header fields a profile needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Erd {
    /// The `TITLE` header field, when present.
    pub title: Option<String>,
    /// Channel names (`SHORTNAM`), one per channel.
    pub names: Vec<String>,
    /// Per channel, when `UNITSNAM` is present.
    pub units: Option<Vec<String>>,
    pub(crate) x_units: Option<String>,
    /// Sample interval in `x_units`.
    pub interval: f64,
    /// Samples per channel, in the channel's stated unit.
    pub channels: Vec<Vec<f64>>,
    /// The file line of each sample, for errors found once the units are known.
    pub lines: Vec<usize>,
}

impl Erd {
    /// Reads and parses the ERD file at `path`.
    pub fn read(path: &Path) -> Result<Erd, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        Erd::parse(&text, path)
    }

    /// Parses ERD `text`, with `path` naming the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Erd, InputError> {
        let mut lines = without_bom(text)
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l));
        let err = |line: usize, rule: String| InputError::new(path, format!("line {line}"), rule);
        match lines.next() {
            Some((_, l)) if l.trim_end().starts_with("ERDFILEV2") => {}
            _ => return Err(err(1, "an ERD file starts with `ERDFILEV2.00`".to_string())),
        }
        let Some((_, layout)) = lines.next() else {
            return Err(err(
                2,
                "missing the layout line (channels, samples, …)".into(),
            ));
        };
        let fields: Vec<&str> = layout
            .split(',')
            .map(str::trim)
            .filter(|f| !f.is_empty())
            .collect();
        if fields.len() < 6 {
            return Err(err(
                2,
                format!(
                    "the layout line needs at least 6 comma-separated numbers, found {}",
                    fields.len()
                ),
            ));
        }
        let count = |k: usize, what: &str| -> Result<usize, InputError> {
            fields[k]
                .parse::<usize>()
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(|| {
                    err(
                        2,
                        format!(
                            "field {} ({what}) must be a positive whole number, got `{}`",
                            k + 1,
                            fields[k]
                        ),
                    )
                })
        };
        let n_channels = count(0, "number of channels")?;
        let n_samples = count(1, "samples per channel")?;
        // Checked before the channels are allocated: a damaged count would ask for more memory
        // than the machine has.
        crate::limits::sample_count(
            n_samples as f64 * n_channels as f64,
            crate::limits::MAX_SAMPLES,
        )
        .map_err(|rule| {
            err(
                2,
                format!("{n_channels} channels of {n_samples} samples {rule}"),
            )
        })?;
        let interval: f64 = fields[5]
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v > 0.0)
            .ok_or_else(|| {
                err(
                    2,
                    format!(
                        "field 6 (sample interval) must be a positive number, got `{}`",
                        fields[5]
                    ),
                )
            })?;
        let mut erd = Erd {
            title: None,
            names: (1..=n_channels).map(|k| k.to_string()).collect(),
            units: None,
            x_units: None,
            interval,
            channels: vec![Vec::with_capacity(n_samples); n_channels],
            lines: Vec::with_capacity(n_samples),
        };
        let per_channel =
            |line: usize, key: &str, value: &str| -> Result<Vec<String>, InputError> {
                let items: Vec<String> = value.split_whitespace().map(str::to_string).collect();
                if items.len() != n_channels {
                    return Err(err(
                        line,
                        format!(
                            "`{key}` lists {} entries for {n_channels} channels",
                            items.len()
                        ),
                    ));
                }
                Ok(items)
            };
        let mut ended = false;
        for (line, l) in lines.by_ref() {
            let split = l.char_indices().nth(8).map_or(l.len(), |(i, _)| i);
            let (key, value) = l.split_at(split);
            match key.trim() {
                "END" => {
                    ended = true;
                    break;
                }
                "TITLE" => erd.title = Some(value.trim().to_string()),
                "SHORTNAM" => erd.names = per_channel(line, "SHORTNAM", value)?,
                "UNITSNAM" => erd.units = Some(per_channel(line, "UNITSNAM", value)?),
                "XUNITS" => erd.x_units = Some(value.trim().to_string()),
                _ => {}
            }
        }
        if !ended {
            return Err(InputError::whole_file(
                path,
                "no `END` line after the header",
            ));
        }
        let mut rows = 0;
        for (line, l) in lines {
            let cells: Vec<&str> = l
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|c| !c.is_empty())
                .collect();
            if cells.is_empty() {
                continue;
            }
            if cells.len() != n_channels {
                return Err(err(
                    line,
                    format!(
                        "expected {n_channels} values (one per channel), found {}",
                        cells.len()
                    ),
                ));
            }
            if rows == n_samples {
                return Err(err(
                    line,
                    format!("the header (line 2) declares {n_samples} samples per channel, but the file has more"),
                ));
            }
            for (j, cell) in cells.iter().enumerate() {
                let v = parse_cell(cell.as_bytes()).map_err(|rule| {
                    InputError::new(path, format!("line {line}, channel {}", j + 1), rule)
                })?;
                erd.channels[j].push(v);
            }
            erd.lines.push(line);
            rows += 1;
        }
        if rows != n_samples {
            return Err(InputError::whole_file(
                path,
                format!(
                    "the header (line 2) declares {n_samples} samples per channel, but the file has {rows}"
                ),
            ));
        }
        if rows < 2 {
            return Err(InputError::whole_file(
                path,
                "a profile needs at least two samples",
            ));
        }
        Ok(erd)
    }

    /// The channels as a table in metres. The file's `UNITSNAM` and `XUNITS` rule; `units` and
    /// `x_units` (from the road file) apply only where the file states none.
    pub fn to_table(
        &self,
        path: &Path,
        units: Option<&str>,
        x_units: Option<&str>,
    ) -> Result<Table, InputError> {
        let x_scale = match (&self.x_units, x_units) {
            (Some(f), _) => unit_scale(path, "XUNITS", f)?,
            (None, Some(k)) => unit_scale(path, "key distance_units", k)?,
            (None, None) => {
                return Err(InputError::whole_file(
                    path,
                    "the file has no `XUNITS` line; give `distance_units` in the road file",
                ))
            }
        };
        let scales: Vec<f64> = match (&self.units, units) {
            (Some(list), _) => list
                .iter()
                .map(|u| unit_scale(path, "UNITSNAM", u))
                .collect::<Result<_, _>>()?,
            (None, Some(k)) => vec![unit_scale(path, "key units", k)?; self.channels.len()],
            (None, None) => {
                return Err(InputError::whole_file(
                    path,
                    "the file has no `UNITSNAM` line; give `units` in the road file",
                ))
            }
        };
        let dx = self.interval * x_scale;
        let n = self.channels[0].len();
        let last = (n - 1) as f64 * dx;
        distance_in_domain(format!("{last}").as_bytes(), last).map_err(|rule| {
            InputError::new(
                path,
                "line 2",
                format!("{n} samples at the interval of field 6: the last sample's {rule}"),
            )
        })?;
        for (j, (channel, scale)) in self.channels.iter().zip(&scales).enumerate() {
            if let Some(k) = channel.iter().position(|v| (v * scale).abs() > MAX_HEIGHT) {
                let text = format!("{:?}", channel[k]);
                let rule = height_in_domain(text.as_bytes(), channel[k] * scale).unwrap_err();
                return Err(InputError::new(
                    path,
                    format!("line {}, channel {}", self.lines[k], j + 1),
                    rule,
                ));
            }
        }
        Ok(Table {
            distance: (0..n).map(|k| k as f64 * dx).collect(),
            names: self.names.clone(),
            channels: self
                .channels
                .iter()
                .zip(&scales)
                .map(|(c, s)| c.iter().map(|v| v * s).collect())
                .collect(),
        })
    }
}

/// Writes a uniformly spaced profile as a two-channel ERD text file (`left`, `right`, metres).
/// The layout fields ERD readers do not need from us are written as ProVAL exports have them.
pub fn write(profile: &Profile, spacing: f64, title: &str, path: &Path) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "ERDFILEV2.00")?;
    writeln!(
        out,
        "{:>6},{:>7},{:>7},{:>7},{:>7},{:>13},{:>7},",
        2,
        profile.len(),
        -1,
        1,
        5,
        format!("{spacing:?}"),
        -1
    )?;
    writeln!(out, "TITLE   {title}")?;
    writeln!(out, "SHORTNAMleft    right")?;
    writeln!(out, "UNITSNAMm       m")?;
    writeln!(out, "XUNITS  m")?;
    writeln!(out, "END")?;
    for (l, r) in profile.left.iter().zip(&profile.right) {
        writeln!(out, "{l:?} {r:?}")?;
    }
    out.flush()
}
