//! The integration tests, one module per subject, in one binary: each test binary links rapier
//! and the whole crate, so one binary instead of one per file cuts the cold build of
//! `cargo test --release` (measured in the commit that made this file).

mod common;

mod analytic;
mod baseline;
mod browser;
mod check;
mod cli;
mod comfort;
mod compare;
mod docs;
mod domains;
mod external;
mod false_alarms;
mod fmi;
mod fmi_export;
mod fuzz;
mod iri;
mod linearisation;
mod linearise;
mod model;
mod multibody;
mod nonlinear;
mod output;
mod parts;
mod plot_style;
mod report;
mod ride;
mod road_cli;
mod road_crg;
mod road_files;
mod road_filters;
mod road_iso8608;
mod road_readers;
mod road_shapes;
mod scenario;
mod studies;
mod sweep;
mod vehicle;
