#![warn(missing_docs)]
//! twincar builds the same full car twice — the linear 7-DOF ride model and a rapier multibody
//! assembly — and checks that both builds agree.
//!
//! A user starts from the re-exports below: load a [`Scenario`] (its [`Vehicle`] and road) or
//! build them directly, sample a [`Road`] into [`WheelInputs`], drive a build through the
//! [`Engine`] trait (or the registry behind [`harness::run`]) to get [`Traces`], then compare two
//! builds' traces ([`compare_scenario`] → [`ScenarioVerdict`]) and write the reports
//! ([`write_report`]). The road indices (IRI, ISO 2631-1 comfort, RIDE) are in [`indices`].
//!
//! Conventions throughout: SI units, f64; ISO 8855 axes (x forward, y left, z up; positive roll
//! lifts the left side, positive pitch lowers the nose); corners in the order FL, FR, RL, RR.
//! Outputs are deviations from static equilibrium, except the `tyre_*` channels (total load).

pub mod baseline;
pub mod channels;
pub mod cli;
pub mod compare;
pub mod engine;
pub mod error;
pub mod export;
pub mod fmi;
pub mod frf;
pub mod harness;
pub mod indices;
pub mod io;
pub mod limits;
pub mod linear;
pub mod model;
pub mod modes;
pub mod parts;
pub mod report;
pub mod road;
pub mod scenario;
pub mod speed;
pub mod study;
pub mod sweep;
pub mod vehicle;
pub mod warning;

pub use channels::Traces;
pub use compare::{compare_scenario, ChannelVerdict, ScenarioVerdict, Status, Tolerances};
pub use engine::analytic::Analytic;
pub use engine::external::External;
pub use engine::multibody::MultibodyEngine;
pub use engine::nonlinear::Nonlinear;
pub use engine::{BuildError, Engine};
pub use error::InputError;
pub use harness::{Outcome, Overrides};
pub use model::Model;
pub use report::{write_report, ScenarioReport};
pub use road::{Road, RoadSpec, WheelInputs};
pub use scenario::Scenario;
pub use vehicle::{Corner, Vehicle};
