//! What the car is driven over, turned into per-wheel inputs that every build consumes identically:
//! road files (layers of analytic shapes, ISO 8608 random roads and measured files), the readers for
//! measured formats (CSV, whitespace columns, ERD, OpenCRG), profile filters and PSD classification.

pub(crate) mod chart;
pub mod crg;
pub mod erd;
pub mod filter;
pub mod inputs;
pub mod iso8608;
pub mod profile;
pub mod psd;
pub mod shapes;
pub mod spec;
pub mod table;

pub(crate) use inputs::behind_front_axle;
pub use inputs::{Road, RoadUnderWheels, Side, WheelInputs};
pub use profile::Profile;
pub use spec::{load, RoadSpec};
