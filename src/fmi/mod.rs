//! Importing an FMU (FMI 2.0 and 3.0, Co-Simulation and Model Exchange) as a build of the car:
//! `description` reads the archive and its model description (no FMU code runs), `mapping`
//! resolves a scenario's tables (twincar's inputs, channels and vehicle keys to the FMU's
//! variables) into a [`Plan`], `library` loads the binary behind one `Instance` for both
//! versions, and `run` drives it over [`WheelInputs`](crate::road::WheelInputs).
//!
//! The build `engine::fmu` runs [`run::simulate`] in a worker process (`twincar fmu worker`), so
//! that the FMU's native code cannot take twincar down; [`run::simulate`] is also the in-process
//! entry for a caller that accepts that risk (a test loading an FMU it built).

pub mod description;
mod exchange;
pub mod library;
pub mod mapping;
pub mod run;

pub use mapping::{OutputSpec, Plan};

use std::path::PathBuf;

/// Why an FMU cannot be run as asked, or failed while running.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FmiError {
    /// The file cannot be read.
    #[error("cannot read the FMU {}: {cause}", file.display())]
    Missing {
        /// The `.fmu` file.
        file: PathBuf,
        /// The system's reason.
        cause: String,
    },
    /// The file is not an FMU twincar can read.
    #[error("{} is not a readable FMU: {what}", file.display())]
    Malformed {
        /// The `.fmu` file.
        file: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// The FMU has no binary for this platform.
    #[error("{} has no binary for this platform: no {wanted}; it has {has}", file.display())]
    NoBinary {
        /// The `.fmu` file.
        file: PathBuf,
        /// The path inside the archive looked for.
        wanted: String,
        /// What the archive's `binaries/` holds.
        has: String,
    },
    /// The FMU does not offer the interface asked for.
    #[error("{} offers no {asked} interface (it offers {offered}); set `instance` to one it offers", file.display())]
    NoInterface {
        /// The `.fmu` file.
        file: PathBuf,
        /// The interface asked for (`cs`, `me`).
        asked: &'static str,
        /// The interfaces offered.
        offered: String,
    },
    /// The binary cannot be loaded, or lacks a function twincar calls.
    #[error("cannot load {file}: {cause}")]
    Load {
        /// The shared library.
        file: String,
        /// Why.
        cause: String,
    },
    /// A mapping names a variable the FMU does not have, or one of the wrong kind.
    #[error("key `{key}`: {rule}")]
    Mapping {
        /// The scenario key at fault, within the build's table (`outputs.heave`).
        key: String,
        /// The rule broken, with the FMU's nearest names where one is missing.
        rule: String,
    },
    /// An FMI function returned a status worse than Warning.
    #[error("{function} at t = {time} s returned {status} (the FMU's log is quoted above)")]
    Status {
        /// The FMI function.
        function: String,
        /// The simulation time of the call, s.
        time: f64,
        /// The status, by its FMI name.
        status: String,
    },
    /// An output the mapping reads went NaN or infinite.
    #[error("output `{variable}` (channel {channel}) is {value} at t = {time} s")]
    NotFinite {
        /// The FMU's output variable.
        variable: String,
        /// The twincar channel it maps to.
        channel: &'static str,
        /// When, s.
        time: f64,
        /// The value.
        value: f64,
    },
    /// A sample could not be handed on (the worker's hand-over could not be written).
    #[error("cannot hand over the sample at t = {time} s: {cause}")]
    Handover {
        /// When, s.
        time: f64,
        /// The system's reason.
        cause: String,
    },
    /// The Model Exchange integration failed (a step shrank to nothing or took too many).
    #[error("Model Exchange integration failed at t = {time} s: {what}")]
    Integration {
        /// When, s.
        time: f64,
        /// What went wrong.
        what: String,
    },
}
