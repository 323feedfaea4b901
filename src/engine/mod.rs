//! The builds of the car behind one trait. Every build consumes the same [`WheelInputs`] and
//! writes the same [`Traces`] on the inputs' time grid, so the harness can compare any two.

pub mod analytic;
pub mod external;
pub mod multibody;
pub mod nonlinear;

use crate::channels::Traces;
use crate::road::WheelInputs;
use crate::vehicle::Vehicle;

/// Why a build produced no trustworthy traces. Never reported as agreement. Reports keep its
/// kind as data: `{"kind": "diverged", "build": …, "time": …, "body": …, "quantity": …}`.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BuildError {
    /// The state went NaN/infinite, a joint drifted, or energy grew without input.
    #[error("{build} build failed at t = {time:.6} s: {body}: {quantity}")]
    Diverged {
        build: String,
        time: f64,
        /// The body, joint or channel concerned (`chassis`, `wheel_fl`, `tyre joint rl`, …).
        body: String,
        /// What went wrong with it, with the value.
        quantity: String,
    },
    /// The build cannot run these settings (bad step, unsupported option, external command failed).
    #[error("{build} build: {message}")]
    Failed { build: String, message: String },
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

pub trait Engine: Send + Sync {
    /// The build's name as used in scenarios, CSV column suffixes and reports.
    fn name(&self) -> &str;

    /// Drives the car over the per-wheel inputs from static equilibrium at t = 0 and returns every
    /// channel at the inputs' instants.
    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError>;
}
