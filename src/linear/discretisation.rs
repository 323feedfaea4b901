//! The exact first-order-hold discretisation: between two samples the road under each wheel is a
//! straight line, so the state moves by x_{k+1} = Φ x_k + Γ₀ d_k + Γ₁ d_{k+1} (see `docs/model.md`).

use super::StateSpace;
use crate::model::{MatX, MatXW, NX};
use nalgebra::{SMatrix, SVector};

/// Rows of the packed recurrence: NX padded to a multiple of four f64 (one AVX register).
pub(super) const ROWS: usize = 16;
/// Columns: d_k, d_{k+1}, then the state.
pub(super) const COLS: usize = 8 + NX;
/// [Γ₀ | Γ₁ | Φ] column-major, so that x_{k+1} = Σ_j column_j · z_j is a run of vector FMAs across
/// the outputs. The input columns come first: they do not depend on the previous step, so the
/// processor runs them ahead and only the Φ columns lie on the step-to-step dependency chain.
pub(super) type Packed = [[f64; ROWS]; COLS];

/// The exact first-order-hold recurrence for one time step.
#[derive(Debug, Clone, PartialEq)]
pub struct Discretisation {
    /// Time step, s.
    pub dt: f64,
    /// State transition over one step, Φ = e^{A dt}.
    pub phi: MatX,
    pub(crate) gamma0: MatXW,
    pub(crate) gamma1: MatXW,
    pub(super) packed: Box<Packed>,
}

impl Discretisation {
    /// With ξ = [x; d; v], v = d_{k+1} − d_k the input's increment over the step (constant on it),
    /// dξ/dt = [[A, B_h, B_r/Δt], [0, 0, I/Δt], [0, 0, 0]] ξ, so exp of Δt times that matrix holds
    /// Φ, the response to d_k and the response to v. Scaling the rate by Δt keeps the augmented
    /// matrix balanced.
    pub fn exact(ss: &StateSpace, dt: f64) -> Discretisation {
        const N: usize = NX + 8;
        let mut f = SMatrix::<f64, N, N>::zeros();
        f.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(ss.a * dt));
        f.fixed_view_mut::<NX, 4>(0, NX)
            .copy_from(&(ss.b_height * dt));
        f.fixed_view_mut::<NX, 4>(0, NX + 4).copy_from(&ss.b_rate);
        for i in 0..4 {
            f[(NX + i, NX + 4 + i)] = 1.0;
        }
        let e = f.exp();
        let phi: MatX = e.fixed_view::<NX, NX>(0, 0).into_owned();
        let from_height: MatXW = e.fixed_view::<NX, 4>(0, NX).into_owned();
        let from_increment: MatXW = e.fixed_view::<NX, 4>(0, NX + 4).into_owned();
        // Φx + E_d d_k + E_v (d_{k+1} − d_k)
        let gamma0 = from_height - from_increment;
        let gamma1 = from_increment;
        let mut packed: Box<Packed> = Box::new([[0.0; ROWS]; COLS]);
        for r in 0..NX {
            for j in 0..NX {
                packed[8 + j][r] = phi[(r, j)];
            }
            for i in 0..4 {
                packed[i][r] = gamma0[(r, i)];
                packed[4 + i][r] = gamma1[(r, i)];
            }
        }
        Discretisation {
            dt,
            phi,
            gamma0,
            gamma1,
            packed,
        }
    }

    /// One step of the recurrence from state deviation `x`, road-height deviations `d0` at the
    /// step's start and `d1` at its end: Φ x + Γ₀ d₀ + Γ₁ d₁. The streaming [`super::Stepper`]
    /// carries d from step to step; a caller whose input may jump between steps (an FMU's
    /// importer) gives both ends.
    pub fn advance(&self, x: &[f64; NX], d0: &[f64; 4], d1: &[f64; 4]) -> [f64; NX] {
        let x = self.phi * SVector::from(*x)
            + self.gamma0 * SVector::from(*d0)
            + self.gamma1 * SVector::from(*d1);
        x.into()
    }
}
