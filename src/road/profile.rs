//! A sampled road: distance and the heights of the left and right wheel paths, linearly
//! interpolated between samples.

use super::inputs::{Road, Side};
use super::table::{Scales, Table};
use crate::error::InputError;
use std::io::Write;
use std::path::Path;

/// A road as two wheel paths sampled at common distances: heights in m, from the road's start.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Distance of each sample along the road, m, increasing.
    pub distance: Vec<f64>,
    /// Left wheel path height at each distance, m.
    pub left: Vec<f64>,
    /// Right wheel path height at each distance, m.
    pub right: Vec<f64>,
}

/// Relative tolerance on the spacing for a profile to count as uniformly sampled (exported files
/// print distances to a few decimals).
const UNIFORM_TOLERANCE: f64 = 1e-6;

/// Fraction of a segment's length within which a distance counts as the segment's knot: far
/// above the rounding of sampling arithmetic (1e-16 relative), far below any length that matters
/// (1e-9 of a 25 mm spacing is 25 pm).
pub(crate) const AT_KNOT: f64 = 1e-9;

/// Checks the header of a profile CSV: `distance,left,right` (true: two paths) or
/// `distance,elevation` (false: one path under both wheels). The in-memory reader and the ride
/// pipeline's streaming reader share it, so both accept and refuse the same files.
pub(crate) fn profile_header(path: &Path, header: &[&str]) -> Result<bool, InputError> {
    match header {
        ["distance", "left", "right"] => Ok(true),
        ["distance", "elevation"] => Ok(false),
        _ => Err(InputError::new(
            path,
            "line 1",
            format!(
                "header must be `distance,left,right` or `distance,elevation`, got `{}` ({})",
                header.join(","),
                crate::indices::ride::stream::PICK
            ),
        )),
    }
}

/// A stretch of road that would take more samples than a profile may hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{length} m at a spacing of {spacing} m {rule}")]
pub struct TooManySamples {
    /// Length of the stretch, m.
    pub length: f64,
    /// Spacing asked for, m.
    pub spacing: f64,
    /// The sample-count limit broken.
    pub rule: crate::limits::LimitError,
}

impl Profile {
    /// Reads a CSV with the header `distance,left,right` or `distance,elevation` (one path used on
    /// both sides), metres.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Profile, InputError> {
        let path = path.as_ref();
        let table = Table::read_csv(path, Scales::METRES)?;
        let mut header = vec!["distance"];
        header.extend(table.names.iter().map(String::as_str));
        profile_header(path, &header)?;
        let mut channels = table.channels.into_iter();
        let left = channels.next().unwrap_or_default();
        let right = channels.next().unwrap_or_else(|| left.clone());
        Ok(Profile {
            distance: table.distance,
            left,
            right,
        })
    }

    /// Writes `distance,left,right` with enough digits to read back the same numbers.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> std::io::Result<()> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(out, "distance,left,right")?;
        for i in 0..self.len() {
            writeln!(
                out,
                "{:?},{:?},{:?}",
                self.distance[i], self.left[i], self.right[i]
            )?;
        }
        out.flush()
    }

    /// Samples any road at `x0, x0 + dx, …` up to and including `x1` (within rounding), or the
    /// rule broken when that is more than [`crate::limits::MAX_SAMPLES`] samples.
    pub fn sample(road: &dyn Road, x0: f64, x1: f64, dx: f64) -> Result<Profile, TooManySamples> {
        let n = crate::limits::sample_count(
            ((x1 - x0) / dx + 1e-9).floor() + 1.0,
            crate::limits::MAX_SAMPLES,
        )
        .map_err(|rule| TooManySamples {
            length: x1 - x0,
            spacing: dx,
            rule,
        })?;
        let distance: Vec<f64> = (0..n).map(|k| x0 + k as f64 * dx).collect();
        let left = distance
            .iter()
            .map(|&x| road.height(Side::Left, x))
            .collect();
        let right = distance
            .iter()
            .map(|&x| road.height(Side::Right, x))
            .collect();
        Ok(Profile {
            distance,
            left,
            right,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.distance.len()
    }

    /// Whether the profile has no sample.
    pub fn is_empty(&self) -> bool {
        self.distance.is_empty()
    }

    /// Spacing of the first two samples (the default time step is spacing / speed).
    pub fn spacing(&self) -> f64 {
        self.distance[1] - self.distance[0]
    }

    /// The constant spacing, or None when the samples are not evenly spaced.
    pub fn uniform_spacing(&self) -> Option<f64> {
        let n = self.len();
        let dx = (self.distance[n - 1] - self.distance[0]) / (n - 1) as f64;
        let uniform = self
            .distance
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dx).abs() <= UNIFORM_TOLERANCE * dx.max(1.0));
        uniform.then_some(dx)
    }

    /// Linear resampling onto `first, first + dx, …` within the profile.
    pub fn resampled(&self, dx: f64) -> Result<Profile, TooManySamples> {
        let (x0, x1) = self.extent();
        Profile::sample(self, x0, x1, dx)
    }

    /// The heights of one wheel path, m.
    pub fn path(&self, side: Side) -> &[f64] {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    pub(crate) fn path_mut(&mut self, side: Side) -> &mut Vec<f64> {
        match side {
            Side::Left => &mut self.left,
            Side::Right => &mut self.right,
        }
    }

    /// Index of the segment [x_i, x_{i+1}) holding `x`, or None outside the profile. A distance
    /// within [`AT_KNOT`] of a segment's length short of its right knot is at that knot: sample
    /// instants x0 + v·k·dt that fall on knots land a few ulps short of ~20 % of them, which took
    /// the left-hand slope there instead of the right-hand one the rule promises.
    fn segment(&self, x: f64) -> Option<usize> {
        let d = &self.distance;
        let mut next = d.partition_point(|&xi| xi <= x);
        if next < d.len() {
            let length = if next > 0 {
                d[next] - d[next - 1]
            } else {
                d[1] - d[0]
            };
            if d[next] - x <= AT_KNOT * length {
                next += 1;
            }
        }
        (next >= 1 && next < d.len()).then(|| next - 1)
    }
}

impl Road for Profile {
    /// Linear between samples; before the first sample the first height, after the last the last.
    fn height(&self, side: Side, x: f64) -> f64 {
        let z = self.path(side);
        match self.segment(x) {
            Some(i) => {
                let d = &self.distance;
                let s = (x - d[i]) / (d[i + 1] - d[i]);
                z[i] + s * (z[i + 1] - z[i])
            }
            None if x < self.distance[0] => z[0],
            None => z[z.len() - 1],
        }
    }

    fn slope(&self, side: Side, x: f64) -> f64 {
        let z = self.path(side);
        match self.segment(x) {
            Some(i) => (z[i + 1] - z[i]) / (self.distance[i + 1] - self.distance[i]),
            None => 0.0,
        }
    }

    fn extent(&self) -> (f64, f64) {
        (self.distance[0], self.distance[self.distance.len() - 1])
    }
}
