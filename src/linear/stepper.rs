//! Streaming the exact recurrence one sample at a time, and the trait every state advance shares.

use super::discretisation::{Discretisation, Packed, COLS, ROWS};
use super::simd::{recurrence, Advance, Simd};
use crate::model::NX;

/// A build's state advance from one sample to the next, given the road heights at the next one.
pub trait Step {
    /// Advances one sample; `heights` are the absolute road heights at the new instant. Returns the
    /// state deviation from static equilibrium, [q; q̇].
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX];
}

/// Streams the exact recurrence.
pub struct Stepper<'a> {
    packed: &'a Packed,
    simd: Simd,
    x: [f64; ROWS],
    reference: [f64; 4],
    d: [f64; 4],
}

impl<'a> Stepper<'a> {
    /// At rest in static equilibrium on a road with `heights` under the wheels.
    pub fn new(disc: &'a Discretisation, heights: [f64; 4]) -> Self {
        Stepper::from_state(disc, [0.0; NX], heights)
    }

    /// From a state deviation `x` (from static equilibrium on `heights`).
    pub fn from_state(disc: &'a Discretisation, x: [f64; NX], heights: [f64; 4]) -> Self {
        let mut padded = [0.0; ROWS];
        padded[..NX].copy_from_slice(&x);
        Stepper {
            packed: &disc.packed,
            simd: Simd::detect(),
            x: padded,
            reference: heights,
            d: [0.0; 4],
        }
    }

    /// The state after the last step: the deviation of [q; q̇] from static equilibrium.
    pub fn state(&self) -> &[f64; NX] {
        self.x.first_chunk().expect("ROWS ≥ NX")
    }
}

impl Advance for Stepper<'_> {
    /// The absolute road heights at the new instant.
    type Input = [f64; 4];
    type Output = ();

    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, heights: [f64; 4]) {
        let mut z = [0.0; COLS];
        z[..4].copy_from_slice(&self.d);
        self.d = std::array::from_fn(|i| heights[i] - self.reference[i]);
        z[4..8].copy_from_slice(&self.d);
        z[8..].copy_from_slice(&self.x[..NX]);
        self.x = recurrence::<FMA, ROWS>(self.packed, &z);
    }
}

impl Step for Stepper<'_> {
    #[inline]
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX] {
        let simd = self.simd;
        simd.run(self, heights);
        self.state()
    }
}
