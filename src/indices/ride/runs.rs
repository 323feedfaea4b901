//! The vehicle/speed pairs of one ride run, from a small TOML file:
//!
//! ```toml
//! [[run]]
//! vehicle = "../vehicles/sedan.toml"   # relative to this file's folder
//! speed = "80 km/h"
//! label = "sedan_80kmh"                # optional; default `{vehicle file stem}_{km/h}kmh`
//! ```

use super::Pair;
use crate::error::{toml_error, InputError};
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRuns {
    run: Vec<RawRun>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    vehicle: PathBuf,
    speed: toml::Spanned<String>,
    label: Option<toml::Spanned<String>>,
}

/// Reads a runs file; vehicle paths are taken relative to its folder.
pub(crate) fn load_runs(path: &Path) -> Result<Vec<Pair>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
    let raw: RawRuns = toml::from_str(&text).map_err(|e| toml_error(path, &text, &e))?;
    let line = |span: std::ops::Range<usize>| {
        format!(
            "line {}",
            text[..span.start.min(text.len())].matches('\n').count() + 1
        )
    };
    if raw.run.is_empty() {
        return Err(InputError::whole_file(path, "lists no [[run]]"));
    }
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut pairs: Vec<Pair> = Vec::with_capacity(raw.run.len());
    for (i, run) in raw.run.into_iter().enumerate() {
        let speed = parse_speed(run.speed.get_ref()).map_err(|rule| {
            InputError::new(
                path,
                line(run.speed.span()),
                format!("run {}: speed: {rule}", i + 1),
            )
        })?;
        let file = folder.join(&run.vehicle);
        let vehicle = Vehicle::load(&file)?;
        let stem = file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("vehicle");
        let mut pair = Pair::new(stem, vehicle, speed);
        if let Some(label) = run.label {
            let ok = !label.get_ref().is_empty()
                && label
                    .get_ref()
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            if !ok {
                return Err(InputError::new(
                    path,
                    line(label.span()),
                    format!(
                        "run {}: label `{}` must be letters, digits, `_`, `-` or `.`",
                        i + 1,
                        label.get_ref()
                    ),
                ));
            }
            pair.label = label.into_inner();
        }
        if let Some(other) = pairs.iter().position(|p| p.label == pair.label) {
            return Err(InputError::whole_file(
                path,
                format!(
                    "runs {} and {} are both labelled `{}`: give each a distinct `label`",
                    other + 1,
                    i + 1,
                    pair.label
                ),
            ));
        }
        pairs.push(pair);
    }
    Ok(pairs)
}
