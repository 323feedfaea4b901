//! The numeric domains of every input, in one place: how many samples a run may hold, which speeds
//! and steps are those of a road vehicle's ride, and which vehicle and road values describe a car
//! and a road. Each bound lies orders of magnitude outside real cars and roads and orders of
//! magnitude inside what breaks the arithmetic (an overflowing matrix, an eigen-solver that never
//! converges, an allocation of more memory than the machine has). docs/vehicles.md, docs/roads.md
//! and docs/scenarios.md state the same numbers.

use std::fmt;

/// Samples one series held in memory may have: wheel inputs, traces, a sampled or generated road
/// profile, a CRG grid, an ERD file. A checked run holds about 600 bytes per sample (the inputs,
/// 64 bytes; 152 bytes of traces per build; the comparison's copies), so the limit keeps one
/// scenario near 3 GB; it is 83 minutes of driving at the default 1 ms step, or 250 km of road at
/// a 0.05 m spacing.
pub const MAX_SAMPLES: usize = 5_000_000;

/// Rows `simulate --engine analytic` may stream to its CSV: it holds a block of inputs and outputs
/// at a time, not the run, so the bound is about the output file (some 400 bytes a row: 400 GB)
/// and the time to write it, not about memory.
pub const MAX_STREAMED_SAMPLES: usize = 1_000_000_000;

/// Points a parameter sweep may have (each point is a full run of its scenario).
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// Iterations an eigen- or singular-value solver may take on the 7×7 and 14×14 matrices of the
/// linear model before it is declared not to converge: a car's matrices take under 100, a matrix
/// holding NaN or infinity never converges and would otherwise spin forever.
pub const MAX_SOLVER_ITERATIONS: usize = 10_000;

/// A closed range of a quantity with its unit, and why it is bounded there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Smallest value allowed, in `unit`.
    pub low: f64,
    /// Largest value allowed, in `unit`.
    pub high: f64,
    /// The quantity's SI unit as shown in messages (`""` for a pure number).
    pub unit: &'static str,
}

impl Domain {
    /// The closed range [`low`, `high`] in `unit`.
    pub const fn new(low: f64, high: f64, unit: &'static str) -> Domain {
        Domain { low, high, unit }
    }

    /// The value if it lies in the domain, else the rule broken, with the value.
    pub fn check(&self, value: f64) -> Result<f64, LimitError> {
        if value >= self.low && value <= self.high {
            Ok(value)
        } else {
            Err(LimitError::OutOfDomain {
                domain: *self,
                value,
            })
        }
    }
}

/// A value outside its domain, or a count past its limit: the rule broken, with the value, in
/// words that follow the name of what broke it (`--min-rate must be within …`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LimitError {
    /// A value outside its domain.
    #[error("must be within {domain}, got {}", number(*.value))]
    OutOfDomain {
        /// The range the value must lie in.
        domain: Domain,
        /// The value given.
        value: f64,
    },
    /// A run or resampling that would need more samples than the limit allows.
    #[error("gives {count:.4e} samples, more than the limit of {limit}")]
    TooManySamples {
        /// Samples the request would need.
        count: f64,
        /// Most samples allowed.
        limit: usize,
    },
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        write!(f, "[{}, {}]{unit}", number(self.low), number(self.high))
    }
}

/// A bound or a value as a person reads it: plain between 0.001 and a million, else with an
/// exponent (`1e308`, not 309 digits).
pub fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Vehicle speed: from walking pace to twice a top-speed record of a road car. At lower speeds a
/// road of any length needs more samples than [`MAX_SAMPLES`], and the rear-wheel delay grows
/// without bound.
pub const SPEED: Domain = Domain::new(0.1, 150.0, "m/s");

/// A scenario's output step: a microsecond resolves a 500 kHz band, far above any wheel hop
/// (10–20 Hz); one second still samples body motion (1–2 Hz) at all.
pub(crate) const TIME_STEP: Domain = Domain::new(1e-6, 1.0, "s");

/// `ride --min-rate`: the rate the car is stepped at. The filters need 200 Hz and docs/indices.md
/// finds nothing changing past 2.7 kHz; 100 kHz is a step of 10 µs.
pub(crate) const STEP_RATE: Domain = Domain::new(1.0, 1e5, "Hz");

/// Vehicle parameters, each spanning from below a go-kart to beyond a loaded heavy truck.
pub mod vehicle {
    use super::Domain;

    /// From a small moon to a hundred times Earth's.
    pub(crate) const GRAVITY: Domain = Domain::new(0.1, 100.0, "m/s^2");
    /// Sprung mass: real cars and trucks have 200–40 000 kg.
    pub(crate) const BODY_MASS: Domain = Domain::new(10.0, 1e6, "kg");
    /// Roll, pitch and yaw inertias: real ones are 50–500 000 kg m².
    pub(crate) const INERTIA: Domain = Domain::new(0.1, 1e8, "kg m^2");
    /// CG to an axle, and the tracks: real ones are 0.5–10 m.
    pub(crate) const LENGTH: Domain = Domain::new(0.01, 100.0, "m");
    /// Unsprung mass per wheel: real ones are 10–1 000 kg.
    pub(crate) const UNSPRUNG_MASS: Domain = Domain::new(0.1, 1e5, "kg");
    /// Spring and tyre rates at the wheel: real ones are 1e4–1e7 N/m.
    pub(crate) const STIFFNESS: Domain = Domain::new(1.0, 1e9, "N/m");
    /// Damper and tyre damping at the wheel: real ones are 0–50 000 N s/m; zero is allowed.
    pub(crate) const DAMPING: Domain = Domain::new(0.0, 1e7, "N s/m");
    /// Anti-roll bar rate per axle: real ones are 0 (none) to about 1e6 N m/rad (a heavy truck).
    pub(crate) const ANTI_ROLL: Domain = Domain::new(0.0, 1e9, "N m/rad");
}

/// Road values.
pub mod road {
    use super::Domain;

    /// A distance along the road (starts, lengths, lead-in and lead-out, wavelengths, spacings):
    /// ten thousand kilometres, where f64 still resolves 2 nm.
    pub(crate) const DISTANCE: Domain = Domain::new(-1e7, 1e7, "m");
    /// A shape's height or amplitude: kerbs are 0.3 m, potholes 0.2 m; beyond 10 m no tyre is on a
    /// road any more.
    pub(crate) const HEIGHT: Domain = Domain::new(-10.0, 10.0, "m");
    /// ISO 8608 Gd(n0): class H is 0.016 m³ at its upper bound.
    pub(crate) const GD_N0: Domain = Domain::new(1e-12, 1.0, "m^3");
    /// ISO 8608 waviness w: measured roads have 1.5–3.5.
    pub(crate) const WAVINESS: Domain = Domain::new(0.1, 10.0, "");
}

/// The number of samples a count in floating point stands for, if it is within `limit`: callers
/// compute the count from their own inputs (with their own rounding) and ask here before
/// allocating, so that a tiny step or a huge length is refused rather than aborting the process.
pub(crate) fn sample_count(count: f64, limit: usize) -> Result<usize, LimitError> {
    if count.is_finite() && count >= 0.0 && count <= limit as f64 {
        Ok(count as usize)
    } else {
        Err(LimitError::TooManySamples { count, limit })
    }
}

/// The samples of a run of `duration` at a step of `dt`: the instants 0, dt, 2·dt, … up to the
/// last at or before `duration`, if within `limit`. Every run (a scenario, `simulate`, a checked
/// stretch) counts them here, so that `check` and `simulate` give the same run the same samples.
/// The quotient is widened by 1e-12 of itself before it is floored, because its rounding error is
/// relative (about 1e-16 of the count): a duration of a whole number of steps keeps its last
/// instant at any count up to [`MAX_STREAMED_SAMPLES`], which an absolute allowance (1e-9) would
/// lose beyond ten million steps.
pub fn samples_over(duration: f64, dt: f64, limit: usize) -> Result<usize, LimitError> {
    sample_count((duration / dt * (1.0 + 1e-12)).floor() + 1.0, limit)
}
