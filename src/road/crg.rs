//! OpenCRG road surfaces (ASAM), evaluated as the ASAM C library does with its default options:
//! a grid z(u, v) along a reference line (u) and across it (v, positive to the left); NaN cells
//! filled per record (same u) from the neighbouring valid cell, first sweeping towards +v (a NaN
//! takes the value on its right), then towards −v (NaNs at the right edge take the first valid
//! value); z relative to z(u_start, v = 0); bilinear interpolation, u and v clamped to the grid.
//!
//! Data formats (`#:` line of `$KD_DEFINITION`): K (compact) or L (long: each record padded to
//! a multiple of 80 bytes), R (float32) or D (float64), B (big-endian IEEE binary) or F (text in
//! fixed fields of 10 or 20 characters; a field that is not a number is NaN), then I. A binary data
//! block must hold exactly the records the header announces, padded to a multiple of 80 bytes:
//! anything else (a truncated download, a lost byte) is an error rather than misaligned heights.
//!
//! Not supported (an error, not ignored): reference-line slope or banking, `$ROAD_CRG_MODS`,
//! `$ROAD_CRG_OPTS` and `$ROAD_CRG_FILE` entries, a reference line given by x/y channels. The
//! reference line's heading (phi) does not change heights and is skipped. Distances along a wheel
//! path are taken as u (the reference-line arc length), not the offset line's own arc length.

use super::profile::Profile;
use crate::error::InputError;
use crate::limits;
use std::path::Path;

/// An OpenCRG road surface: heights on a regular (u, v) grid, u along the reference line and v to its left.
#[derive(Debug, Clone, PartialEq)]
pub struct CrgSurface {
    /// First u of the grid, m.
    pub u_start: f64,
    pub(crate) u_increment: f64,
    pub(crate) v_right: f64,
    pub(crate) v_increment: f64,
    /// Grid points along u.
    pub nu: usize,
    /// Grid points across v.
    pub nv: usize,
    /// z[i·nv + j] at u_start + i·du, v_right + j·dv, relative to z(u_start, 0), m.
    z: Vec<f64>,
}

#[derive(Clone, Copy, PartialEq)]
enum Encoding {
    Binary,
    Text,
}

struct Layout {
    long: bool,
    double: bool,
    encoding: Encoding,
}

/// A channel of a record, by what it carries.
#[derive(Clone, Copy, PartialEq)]
enum Channel {
    Skip,
    /// A long section at this grid index.
    Z(usize),
}

impl CrgSurface {
    /// Reads and parses the OpenCRG file at `path`.
    pub fn read(path: &Path) -> Result<CrgSurface, InputError> {
        let bytes = std::fs::read(path).map_err(|e| InputError::io(path, &e))?;
        CrgSurface::parse(&bytes, path)
    }

    /// Parses OpenCRG `bytes`, with `path` naming the file in errors.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<CrgSurface, InputError> {
        let at = |line: usize, rule: String| InputError::new(path, format!("line {line}"), rule);
        let mut pos = 0;
        let mut line_no = 0;
        let mut section = String::new();
        let mut road = std::collections::HashMap::<String, (f64, usize)>::new();
        let mut layout: Option<Layout> = None;
        let mut u_def: Option<(f64, f64, usize)> = None;
        let mut defs: Vec<(usize, String)> = Vec::new();
        let data_start = loop {
            if pos >= bytes.len() {
                return Err(InputError::whole_file(
                    path,
                    "no data section (a line of `$$$$…`) after the header",
                ));
            }
            let end = bytes[pos..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(bytes.len(), |k| pos + k);
            let line = String::from_utf8_lossy(&bytes[pos..end]);
            let line = line.trim_end_matches('\r').trim();
            pos = (end + 1).min(bytes.len());
            line_no += 1;
            if line.starts_with("$$$$") {
                break pos;
            }
            if let Some(name) = line.strip_prefix('$') {
                section = name.trim().to_ascii_uppercase();
                continue;
            }
            if section == "CT" || line.is_empty() || line.starts_with('%') || line.starts_with('*')
            {
                continue;
            }
            match section.as_str() {
                "ROAD_CRG" => {
                    let Some((k, v)) = line.split_once('=') else {
                        return Err(at(line_no, format!("expected `key = value`, got `{line}`")));
                    };
                    let value: f64 = v
                        .trim()
                        .parse()
                        .ok()
                        .filter(|x: &f64| x.is_finite())
                        .ok_or_else(|| at(line_no, format!("`{}` is not a finite number", v.trim())))?;
                    road.insert(k.trim().to_ascii_lowercase(), (value, line_no));
                }
                "KD_DEFINITION" => {
                    if let Some(code) = line.strip_prefix("#:") {
                        layout = Some(parse_layout(code.trim()).ok_or_else(|| {
                            at(line_no, format!("unknown data format `{}` (expected e.g. KRBI, LDFI)", code.trim()))
                        })?);
                    } else if let Some(u) = line.strip_prefix("U:") {
                        let parts: Vec<&str> = u.split(',').map(str::trim).collect();
                        if parts.len() >= 4 {
                            let first = parts[2].parse().ok();
                            let inc = parts[3].parse().ok();
                            match (first, inc) {
                                (Some(a), Some(b)) if f64::is_finite(a) && f64::is_finite(b) => {
                                    u_def = Some((a, b, line_no))
                                }
                                _ => return Err(at(line_no, format!("cannot read the u start and increment in `{line}`"))),
                            }
                        }
                    } else if let Some(d) = line.strip_prefix("D:") {
                        defs.push((line_no, d.trim().to_string()));
                    } else {
                        return Err(at(line_no, format!("unexpected line in $KD_DEFINITION: `{line}`")));
                    }
                }
                "ROAD_CRG_MODS" | "ROAD_CRG_OPTS" | "ROAD_CRG_FILE" => {
                    return Err(at(
                        line_no,
                        format!("`${section}` entries (modifiers, options, include files) are not supported"),
                    ))
                }
                _ => {}
            }
        };
        let layout = layout.ok_or_else(|| {
            InputError::whole_file(path, "no data format line (`#:KRBI` …) in $KD_DEFINITION")
        })?;
        let key = |name: &str| road.get(name).copied();
        let need = |name: &str| -> Result<f64, InputError> {
            key(name)
                .map(|v| v.0)
                .ok_or_else(|| InputError::whole_file(path, format!("$ROAD_CRG has no `{name}`")))
        };
        for name in [
            "reference_line_start_s",
            "reference_line_end_s",
            "reference_line_start_b",
            "reference_line_end_b",
        ] {
            if let Some((v, line)) = key(name) {
                if v != 0.0 {
                    return Err(at(
                        line,
                        format!(
                            "`{name}` = {v}: reference-line slope and banking are not supported"
                        ),
                    ));
                }
            }
        }
        // The `U:` line and `$ROAD_CRG` may both state the u grid; they must then agree, or which
        // one the file means is a guess.
        let (u_start, u_increment) = match u_def {
            Some((start, increment, line)) => {
                for (name, value) in [
                    ("reference_line_start_u", start),
                    ("reference_line_increment", increment),
                ] {
                    if let Some((stated, at_line)) = key(name) {
                        if (stated - value).abs() > 1e-9 * value.abs().max(1.0) {
                            return Err(at(
                                at_line,
                                format!("`{name}` = {stated} contradicts the `U:` line {line} ({value})"),
                            ));
                        }
                    }
                }
                (start, increment)
            }
            None => (
                need("reference_line_start_u")?,
                need("reference_line_increment")?,
            ),
        };
        let u_end = need("reference_line_end_u")?;
        let v_right = need("long_section_v_right")?;
        let v_left = need("long_section_v_left")?;
        let v_increment = need("long_section_v_increment")?;
        if !(u_increment > 0.0 && v_increment > 0.0 && u_end > u_start && v_left > v_right) {
            return Err(InputError::whole_file(
                path,
                "the grid needs u and v increments > 0, reference_line_end_u > start and v_left > v_right",
            ));
        }
        // Counted before anything is allocated: a tiny increment would otherwise ask for more
        // memory than the machine has.
        let grid = ((u_end - u_start) / u_increment + 0.5).floor() + 1.0;
        let across = ((v_left - v_right) / v_increment + 0.5).floor() + 1.0;
        limits::sample_count(grid * across, limits::MAX_SAMPLES).map_err(|rule| {
            InputError::whole_file(
                path,
                format!("the grid of {grid} × {across} cells (u × v) {rule}"),
            )
        })?;
        let (nu, nv) = (grid as usize, across as usize);
        let mut channels = Vec::with_capacity(defs.len());
        for (line, d) in &defs {
            let name = d
                .split(',')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase();
            let unit = d.split(',').nth(1).unwrap_or("").trim();
            let channel = if name == "reference line phi" {
                Channel::Skip
            } else if let Some(rest) = name.strip_prefix("long section at v =") {
                let v: f64 = rest
                    .trim()
                    .parse()
                    .map_err(|_| at(*line, format!("cannot read v in `{d}`")))?;
                let j = ((v - v_right) / v_increment).round();
                if (v - v_right - j * v_increment).abs() > 1e-6 || j < 0.0 || j as usize >= nv {
                    return Err(at(
                        *line,
                        format!("v = {v} is not on the grid {v_right}:{v_increment}:{v_left}"),
                    ));
                }
                Channel::Z(j as usize)
            } else if let Some(k) = name.strip_prefix("long section") {
                let k: usize = k
                    .trim()
                    .parse()
                    .map_err(|_| at(*line, format!("cannot read the section number in `{d}`")))?;
                if k == 0 || k > nv {
                    return Err(at(*line, format!("long section {k} is outside 1…{nv}")));
                }
                Channel::Z(k - 1)
            } else {
                return Err(at(*line, format!("channel `{d}` is not supported (only long sections and reference line phi)")));
            };
            if let Channel::Z(_) = channel {
                if unit != "m" {
                    return Err(at(
                        *line,
                        format!("long sections must be in m, got `{unit}`"),
                    ));
                }
            }
            channels.push(channel);
        }
        let mut seen = vec![false; nv];
        for c in &channels {
            if let Channel::Z(j) = c {
                seen[*j] = true;
            }
        }
        if let Some(j) = seen.iter().position(|s| !s) {
            return Err(InputError::whole_file(
                path,
                format!("no channel for long section {}", j + 1),
            ));
        }
        let records = decode(
            &bytes[data_start..],
            &layout,
            channels.len(),
            nu,
            path,
            line_no,
        )?;
        let mut z = vec![f64::NAN; nu * nv];
        for (i, record) in records.chunks_exact(channels.len()).enumerate() {
            for (k, (c, &value)) in channels.iter().zip(record).enumerate() {
                if let Channel::Z(j) = c {
                    // NaN is a missing cell (filled below); an infinite height is no height.
                    if value.is_infinite() {
                        return Err(InputError::whole_file(
                            path,
                            format!(
                                "record {} (u = {}), channel {}: the height is {value}",
                                i + 1,
                                u_start + i as f64 * u_increment,
                                k + 1
                            ),
                        ));
                    }
                    z[i * nv + *j] = value;
                }
            }
        }
        for i in 0..nu {
            fill_nans(&mut z[i * nv..(i + 1) * nv]);
        }
        if z.iter().any(|v| v.is_nan()) {
            return Err(InputError::whole_file(
                path,
                "a record (cross-section) has no valid height at all",
            ));
        }
        let mut surface = CrgSurface {
            u_start,
            u_increment,
            v_right,
            v_increment,
            nu,
            nv,
            z,
        };
        let reference = surface.z_at(u_start, 0.0);
        surface.z.iter_mut().for_each(|v| *v -= reference);
        Ok(surface)
    }

    /// Bilinear height at (u, v), u and v clamped to the grid.
    pub fn z_at(&self, u: f64, v: f64) -> f64 {
        let (i, s) = cell(u, self.u_start, self.u_increment, self.nu);
        let (j, t) = cell(v, self.v_right, self.v_increment, self.nv);
        let g = |i: usize, j: usize| self.z[i * self.nv + j];
        (1.0 - s) * ((1.0 - t) * g(i, j) + t * g(i, j + 1))
            + s * ((1.0 - t) * g(i + 1, j) + t * g(i + 1, j + 1))
    }

    /// Wheel paths at v = offset ± track/2 (left positive), sampled at every u of the grid so that
    /// linear interpolation between samples reproduces the bilinear surface exactly. Distance is
    /// u − u_start.
    pub fn wheel_paths(&self, track: f64, offset: f64) -> Profile {
        let u: Vec<f64> = (0..self.nu)
            .map(|i| self.u_start + i as f64 * self.u_increment)
            .collect();
        Profile {
            distance: u.iter().map(|&ui| ui - self.u_start).collect(),
            left: u
                .iter()
                .map(|&ui| self.z_at(ui, offset + 0.5 * track))
                .collect(),
            right: u
                .iter()
                .map(|&ui| self.z_at(ui, offset - 0.5 * track))
                .collect(),
        }
    }
}

/// Grid cell index (≤ n − 2) and fraction within it for x, clamped to the grid.
fn cell(x: f64, first: f64, inc: f64, n: usize) -> (usize, f64) {
    let r = ((x - first) / inc).clamp(0.0, (n - 1) as f64);
    let i = (r.floor() as usize).min(n - 2);
    (i, r - i as f64)
}

/// The C library's NaN rule for one record (index 0 is the rightmost v).
fn fill_nans(record: &mut [f64]) {
    for j in 1..record.len() {
        if record[j].is_nan() {
            record[j] = record[j - 1];
        }
    }
    for j in (1..record.len()).rev() {
        if record[j - 1].is_nan() && !record[j].is_nan() {
            record[j - 1] = record[j];
        }
    }
}

fn parse_layout(code: &str) -> Option<Layout> {
    let c: Vec<char> = code.to_ascii_uppercase().chars().collect();
    if c.len() != 4 || c[3] != 'I' {
        return None;
    }
    Some(Layout {
        long: match c[0] {
            'K' => false,
            'L' => true,
            _ => return None,
        },
        double: match c[1] {
            'R' => false,
            'D' => true,
            _ => return None,
        },
        encoding: match c[2] {
            'B' => Encoding::Binary,
            'F' => Encoding::Text,
            _ => return None,
        },
    })
}

/// All records' values, `channels` per record, `records` records.
fn decode(
    data: &[u8],
    layout: &Layout,
    channels: usize,
    records: usize,
    path: &Path,
    header_lines: usize,
) -> Result<Vec<f64>, InputError> {
    let width = match (layout.encoding, layout.double) {
        (Encoding::Binary, false) => 4,
        (Encoding::Binary, true) => 8,
        (Encoding::Text, false) => 10,
        (Encoding::Text, true) => 20,
    };
    let mut record = width * channels;
    if layout.long {
        record = record.next_multiple_of(80);
    }
    let mut out = Vec::with_capacity(channels * records);
    match layout.encoding {
        Encoding::Binary => {
            let needed = (record * records).next_multiple_of(80);
            if data.len() != needed {
                return Err(InputError::whole_file(
                    path,
                    format!(
                        "the binary data block is {} bytes, but {records} records of {channels} {} values \
                         need {needed} (padded to a multiple of 80): the file is truncated or damaged",
                        data.len(),
                        if layout.double { "float64" } else { "float32" }
                    ),
                ));
            }
            for r in 0..records {
                let rec = &data[r * record..];
                for c in 0..channels {
                    let b = &rec[c * width..(c + 1) * width];
                    out.push(if layout.double {
                        f64::from_be_bytes(b.try_into().expect("8 bytes"))
                    } else {
                        f32::from_be_bytes(b.try_into().expect("4 bytes")) as f64
                    });
                }
            }
        }
        Encoding::Text => {
            let text = String::from_utf8_lossy(data);
            let mut fields: Vec<(usize, String)> = Vec::with_capacity(channels * records);
            if layout.long {
                // Each record starts on a new line and fills record/80 lines of 80 characters.
                let lines_per = record / 80;
                let lines: Vec<(usize, &str)> = text
                    .lines()
                    .enumerate()
                    .map(|(i, l)| (header_lines + 1 + i, l.trim_end_matches('\r')))
                    .filter(|(_, l)| !l.trim().is_empty())
                    .collect();
                for chunk in lines.chunks(lines_per) {
                    let mut got = 0;
                    for (line, l) in chunk {
                        for f in fixed_fields(l, width) {
                            if got < channels {
                                fields.push((*line, f));
                                got += 1;
                            }
                        }
                    }
                }
            } else {
                let mut line = header_lines + 1;
                let mut current = String::new();
                for ch in text.chars() {
                    match ch {
                        '\n' => line += 1,
                        '\r' => {}
                        _ => {
                            current.push(ch);
                            if current.len() == width {
                                fields.push((line, std::mem::take(&mut current)));
                            }
                        }
                    }
                }
                if !current.trim().is_empty() {
                    fields.push((line, current));
                }
            }
            let needed = channels * records;
            if fields.len() < needed {
                return Err(InputError::whole_file(
                    path,
                    format!(
                        "the data section holds {} values, but {records} records of {channels} channels need {needed}: the file is truncated",
                        fields.len()
                    ),
                ));
            }
            for (_, f) in fields.into_iter().take(needed) {
                out.push(text_value(&f));
            }
        }
    }
    Ok(out)
}

/// Fixed-width fields of a text line (the last may be shorter).
fn fixed_fields(line: &str, width: usize) -> Vec<String> {
    let chars: Vec<char> = line.chars().collect();
    chars
        .chunks(width)
        .map(|c| c.iter().collect::<String>())
        .filter(|f| !f.trim().is_empty())
        .collect()
}

/// A text field as the C library reads it: a number, `**unused**` as 0, anything else NaN.
fn text_value(field: &str) -> f64 {
    let f = field.trim();
    if f == "**unused**" {
        return 0.0;
    }
    if !f.chars().all(|c| "0123456789+-.eEdD".contains(c)) {
        return f64::NAN;
    }
    f.replace(['d', 'D'], "e").parse().unwrap_or(f64::NAN)
}
