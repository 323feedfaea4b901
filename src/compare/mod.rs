//! Agreement metrics between two builds' traces of the same channel, and the verdicts built from
//! them. The reference is the first build, the candidate the second; the candidate is linearly
//! interpolated onto the reference grid over the span both builds cover. Reference samples
//! outside that common span are not compared (never extrapolated); the verdict records the span
//! and warns when it is shorter than either build's own. The metric definitions and the reasoning
//! behind every default tolerance are in docs/metrics.md.
//!
//! By concern: [`signal`] (signals and the common grid, which the plots use too), [`tolerances`]
//! (what a scenario sets and the limits it resolves to), [`measure`] (computing the metrics),
//! [`metric`] (the one list of metrics that judging and every report read), `judge`,
//! [`verdict`] and [`counts`].

pub mod attribution;
pub mod counts;
pub(crate) mod judge;
pub mod measure;
pub mod metric;
pub mod signal;
pub mod tolerances;
pub mod verdict;

pub use counts::Counts;
pub use judge::Failure;
pub use measure::{metrics, Metrics};
pub(crate) use metric::METRICS;
pub use metric::{format_against, format_limit, format_value, Bound};
pub(crate) use signal::{compared_range, interpolate, median_step, Aligned};
pub use signal::{resample, Build, CompareError, Signal, Trace};
pub use tolerances::{
    default_floor, error_budget, first_order_error, geometric_per_radian, Budget,
    ChannelTolerances, Limits, SecondOrder, ToleranceError, Tolerances, UNMEASURED_ERROR,
};
pub use verdict::{
    compare_channel, compare_pair, compare_scenario, ChannelVerdict, Check, ScenarioVerdict, Status,
};
