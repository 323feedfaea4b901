//! The builds of the car behind one trait. Every build consumes the same [`WheelInputs`] and
//! writes the same [`Traces`] on the inputs' time grid, so the harness can compare any two.
//! Each build is one file here and one line in `BUILDS`.

pub mod analytic;
pub mod external;
pub mod fmu;
pub mod multibody;
pub mod nonlinear;
pub(crate) mod ode;
pub(crate) mod registry;

use crate::channels::{Sample, Traces};
use crate::road::{RoadUnderWheels, WheelInputs};
use crate::vehicle::Vehicle;

/// Every build, in the order messages list them: the one registration of each (see
/// [`registry`]).
pub(crate) const BUILDS: &[registry::Entry] = &[
    analytic::ENTRY,
    multibody::ENTRY,
    nonlinear::ENTRY,
    external::ENTRY,
    fmu::ENTRY,
];

/// Why a build produced no trustworthy traces. Never reported as agreement. Reports keep its
/// kind as data: `{"kind": "diverged", "build": …, "time": …, "body": …, "quantity": …}`.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BuildError {
    /// The state went NaN/infinite, a joint drifted, or energy grew without input.
    #[error("{build} build failed at t = {time:.6} s: {body}: {quantity}")]
    Diverged {
        /// The build's registry name.
        build: String,
        /// When it went wrong, s.
        time: f64,
        /// The body, joint or channel concerned (`chassis`, `wheel_fl`, `tyre joint rl`, …).
        body: String,
        /// What went wrong with it, with the value.
        quantity: String,
    },
    /// The build cannot run these settings (bad step, unsupported option, external command failed).
    #[error("{build} build: {message}")]
    Failed {
        /// The build's registry name.
        build: String,
        /// What it cannot do, with the cause.
        message: String,
    },
}

impl BuildError {
    /// The build that failed.
    pub fn build(&self) -> &str {
        match self {
            BuildError::Diverged { build, .. } | BuildError::Failed { build, .. } => build,
        }
    }

    /// The error as the fields a report shows: its kind (`diverged` or `failed`, as in JSON),
    /// then for a divergence when and where, and what went wrong.
    pub fn fields(&self) -> Vec<(&'static str, String)> {
        match self {
            BuildError::Diverged {
                time,
                body,
                quantity,
                ..
            } => vec![
                ("kind", "diverged".into()),
                ("time", time.to_string()),
                ("body", body.clone()),
                ("what", quantity.clone()),
            ],
            BuildError::Failed { message, .. } => {
                vec![("kind", "failed".into()), ("what", message.clone())]
            }
        }
    }

    /// The same error with where it happened appended (`scenario X, vehicle Y`): a build that
    /// fails numerically is read by someone who must find the file at fault.
    pub fn within(self, context: &str) -> BuildError {
        match self {
            BuildError::Diverged {
                build,
                time,
                body,
                quantity,
            } => BuildError::Diverged {
                build,
                time,
                body,
                quantity: format!("{quantity} ({context})"),
            },
            BuildError::Failed { build, message } => BuildError::Failed {
                build,
                message: format!("{message} ({context})"),
            },
        }
    }
}

/// A build of the car: one way of computing every channel from the same wheel inputs.
pub trait Engine: Send + Sync {
    /// The build's name as used in scenarios, CSV column suffixes and reports.
    fn name(&self) -> &str;

    /// Drives the car over the per-wheel inputs from static equilibrium at t = 0 and returns every
    /// channel at the inputs' instants.
    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError>;

    /// The build's streaming form, if it has one (`simulate` then holds neither the inputs nor
    /// the traces).
    fn streaming(&self) -> Option<&dyn Streaming> {
        None
    }
}

/// A build that can write its run as it goes.
pub trait Streaming {
    /// Drives the car over `n` instants of `road` from static equilibrium, handing each sample to
    /// `sink` (which returns false to stop), and returns the run's validity warnings.
    fn stream(
        &self,
        vehicle: &Vehicle,
        road: &RoadUnderWheels,
        n: usize,
        sink: &mut dyn FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<crate::warning::Warning>, BuildError>;
}
