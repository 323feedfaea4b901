//! Errors about what a user handed us. Every one names the file, where in it, and the rule broken,
//! because the person reading it is fixing a file by hand.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: the CLI maps it to exit code 2 and writes nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file at fault, as the user named it.
    pub file: PathBuf,
    /// Where in the file: `key front.damping`, `line 12`, `line 3, column 2` …; empty when the
    /// whole file is at fault (missing, unreadable, empty).
    pub location: String,
    /// The rule broken, in words that say what to fix.
    pub rule: String,
}

impl InputError {
    /// An error about `file` at `location` (empty for the whole file), breaking `rule`.
    pub fn new(
        file: impl AsRef<Path>,
        location: impl Into<String>,
        rule: impl fmt::Display,
    ) -> Self {
        InputError {
            file: file.as_ref().to_path_buf(),
            location: location.into(),
            rule: rule.to_string(),
        }
    }

    pub(crate) fn whole_file(file: impl AsRef<Path>, rule: impl fmt::Display) -> Self {
        Self::new(file, "", rule)
    }

    /// The file could not be read at all.
    pub fn io(file: impl AsRef<Path>, err: &std::io::Error) -> Self {
        Self::whole_file(file, format!("cannot read: {err}"))
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.location.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.rule)
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.location,
                self.rule
            )
        }
    }
}

impl std::error::Error for InputError {}

/// A `toml` parse error as an [`InputError`]: toml reports the line and column and, for missing or
/// unknown keys, the key; we keep its words and add the file.
pub(crate) fn toml_error(file: impl AsRef<Path>, text: &str, err: &toml::de::Error) -> InputError {
    toml_error_in(file, text, err.span(), err)
}

/// [`toml_error`] for an error whose span toml does not know (a table re-read after it was
/// parsed, such as a corner's override merged onto its axle): `span` is where that table is in
/// `text`.
pub(crate) fn toml_error_in(
    file: impl AsRef<Path>,
    text: &str,
    span: Option<std::ops::Range<usize>>,
    err: &toml::de::Error,
) -> InputError {
    let location = match span {
        Some(span) => {
            let start = unknown_key_within(text, span.clone(), err.message()).unwrap_or(span.start);
            let line = text[..start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}")
        }
        None => String::new(),
    };
    InputError::new(file, location, err.message().trim().to_string())
}

/// Where the unknown key of an `unknown field` error is written in the table that starts at
/// `span`. A table read through an internally tagged enum (a road layer, chosen by its `kind`) is
/// buffered before its fields are matched, so toml's span is the table's header: a misspelt key
/// on line 11 was reported at the header on line 4.
fn unknown_key_within(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<usize> {
    let key = message.strip_prefix("unknown field `")?.split('`').next()?;
    let mut offset = span.start;
    for (i, line) in text.get(span.start..)?.split_inclusive('\n').enumerate() {
        let t = line.trim_start();
        if i > 0 && t.starts_with('[') {
            // The next table: the key is not in this one.
            return None;
        }
        let rest = match t.strip_prefix('"') {
            Some(quoted) => quoted.strip_prefix(key).and_then(|r| r.strip_prefix('"')),
            None => t.strip_prefix(key),
        };
        if rest.is_some_and(|r| r.trim_start().starts_with('=')) {
            return Some(offset + line.len() - t.len());
        }
        offset += line.len();
    }
    None
}
