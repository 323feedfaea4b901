//! The channels as affine functions of the state and the road: all of them ([`OutputMap`]) or
//! three packed for a loop that evaluates them every sample ([`AccRows`]).

use super::LinearSystem;
use crate::channels::{self, Sample, N_CHANNELS};
use crate::model::{wheel_dof, StaticState, NQ, NX};
use crate::vehicle::Corner;
use nalgebra::{SMatrix, SVector};

/// Every channel as an affine function of the state deviation x, the road-height deviation d and
/// the road rate ẇ: y = S x + H d + R ẇ + y₀. y₀ is zero except for the tyre channels, which are
/// total loads and carry the static load.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputMap {
    state: SMatrix<f64, N_CHANNELS, NX>,
    height: SMatrix<f64, N_CHANNELS, 4>,
    rate: SMatrix<f64, N_CHANNELS, 4>,
    offset: [f64; N_CHANNELS],
}

impl OutputMap {
    /// The map from state and road input to every channel for `system` about `static_state`.
    pub fn new(system: &LinearSystem, static_state: &StaticState) -> OutputMap {
        let ss = &system.state_space;
        let mut state = SMatrix::<f64, N_CHANNELS, NX>::zeros();
        let mut height = SMatrix::<f64, N_CHANNELS, 4>::zeros();
        let mut rate = SMatrix::<f64, N_CHANNELS, 4>::zeros();
        let mut offset = [0.0; N_CHANNELS];
        for dof in 0..3 {
            state[(channels::HEAVE + dof, dof)] = 1.0;
            // The body accelerations are rows of the equations of motion themselves.
            state
                .row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.a.row(NQ + dof));
            height
                .row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.b_height.row(NQ + dof));
            rate.row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.b_rate.row(NQ + dof));
        }
        for corner in Corner::ALL {
            let (i, w) = (corner.index(), wheel_dof(corner));
            let p = system.vehicle.corner(corner);
            state[(channels::wheel(corner), w)] = 1.0;
            let r = system.model.corner_arm[i];
            let susp = channels::susp(corner);
            state[(susp, w)] = 1.0;
            for (b, rb) in r.iter().enumerate() {
                state[(susp, b)] = -rb;
            }
            let tyre = channels::tyre(corner);
            state[(tyre, w)] = -p.tyre_stiffness;
            state[(tyre, NQ + w)] = -p.tyre_damping;
            height[(tyre, i)] = p.tyre_stiffness;
            rate[(tyre, i)] = p.tyre_damping;
            offset[tyre] = static_state.corners[i].tyre_load;
        }
        OutputMap {
            state,
            height,
            rate,
            offset,
        }
    }

    /// All channels.
    pub fn sample(&self, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> Sample {
        let y = self.state * SVector::from(*x)
            + self.height * SVector::from(*d)
            + self.rate * SVector::from(*rate);
        std::array::from_fn(|c| y[c] + self.offset[c])
    }

    /// One channel (index as in [`channels::NAMES`]).
    pub fn channel(&self, c: usize, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> f64 {
        self.offset[c]
            + self.state.row(c).dot(&SVector::from(*x).transpose())
            + self.height.row(c).dot(&SVector::from(*d).transpose())
            + self.rate.row(c).dot(&SVector::from(*rate).transpose())
    }

    /// Three channels (indices as in [`channels::NAMES`]) packed for a loop that evaluates them
    /// every sample: column-major over [x; d; ẇ], the three rows side by side (padded to four),
    /// so the evaluation is a run of independent vector multiply-adds with no reduction.
    pub fn rows(&self, channels: [usize; 3]) -> AccRows {
        let mut columns = [[0.0; 4]; NX + 8];
        for (r, &c) in channels.iter().enumerate() {
            for (j, column) in columns[..NX].iter_mut().enumerate() {
                column[r] = self.state[(c, j)];
            }
            for i in 0..4 {
                columns[NX + i][r] = self.height[(c, i)];
                columns[NX + 4 + i][r] = self.rate[(c, i)];
            }
        }
        let mut offset = [0.0; 4];
        for (r, &c) in channels.iter().enumerate() {
            offset[r] = self.offset[c];
        }
        AccRows { columns, offset }
    }
}

/// Three rows of an [`OutputMap`], packed by [`OutputMap::rows`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccRows {
    pub(super) columns: [[f64; 4]; NX + 8],
    pub(super) offset: [f64; 4],
}

impl AccRows {
    /// The three channels at state deviation `x`, road-height deviation `d` and road rate `rate`.
    #[inline]
    pub fn eval(&self, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> [f64; 3] {
        let mut y = self.offset;
        let inputs = x.iter().chain(d).chain(rate);
        for (column, &z) in self.columns.iter().zip(inputs) {
            for r in 0..4 {
                y[r] += column[r] * z;
            }
        }
        [y[0], y[1], y[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    #[test]
    fn one_channel_is_that_channel_of_the_full_sample() {
        let vehicle = Vehicle::from_toml(
            include_str!("../../scenarios/vehicles/suv.toml"),
            "suv.toml",
        )
        .unwrap();
        let system = LinearSystem::new(&vehicle);
        let outputs = OutputMap::new(&system, &system.static_state([0.01, 0.0, -0.02, 0.005]));
        let x: [f64; NX] = std::array::from_fn(|j| (j as f64 * 0.37).sin() * 0.01);
        let (d, rate) = ([0.003, -0.002, 0.001, 0.004], [0.2, -0.1, 0.05, 0.3]);
        let all = outputs.sample(&x, &d, &rate);
        for (c, value) in all.iter().enumerate() {
            // Equal up to the order of summation.
            let one = outputs.channel(c, &x, &d, &rate);
            assert!(
                (one - value).abs() <= 1e-14 * value.abs().max(1.0),
                "{}: {one} vs {value}",
                channels::NAMES[c]
            );
        }
    }
}
