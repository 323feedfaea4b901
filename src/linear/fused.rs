//! The exact recurrence with three output channels evaluated in the same pass, in modal
//! coordinates ([`super::modal`]) or, where A has no usable eigenbasis, densely.

use super::discretisation::{Discretisation, COLS, ROWS};
use super::modal::Modal;
use super::outputs::AccRows;
use super::simd::{recurrence, Advance, Simd};
use super::LinearSystem;
use crate::model::NX;
use nalgebra::SMatrix;

/// Rows of the dense fused recurrence: the state's NX, then three output channels, padded to a
/// multiple of four.
const FUSED_ROWS: usize = 20;

/// The exact recurrence with three output channels evaluated in the same pass. The outputs at t_k
/// are affine in x_k, d_k and the step's rate (d_{k+1} − d_k)/Δt, so one pass per step gives the
/// state at t_{k+1} and the outputs at t_k.
///
/// The pass runs in the modal coordinates of A (`Modal`), which costs a fraction of the dense
/// product; when A has no well-conditioned real eigenbasis (a defective or nearly defective A)
/// it multiplies the dense [Γ₀ | Γ₁ | Φ] with the output rows appended instead. Both are the same
/// exact recurrence and agree to rounding.
pub struct FusedStepper {
    form: Form,
    simd: Simd,
    offset: [f64; 4],
    reference: [f64; 4],
    d: [f64; 4],
}

enum Form {
    Modal(Box<Modal>),
    Dense(Box<Dense>),
}

/// Three output channels over the inputs of one step: y_k = C x_k + E d_k + F d_{k+1}, the rate
/// of the step ahead being (d_{k+1} − d_k)/Δt.
pub(super) struct OutputRows {
    pub(super) state: SMatrix<f64, 3, NX>,
    pub(super) now: SMatrix<f64, 3, 4>,
    pub(super) next: SMatrix<f64, 3, 4>,
}

impl OutputRows {
    fn new(rows: &AccRows, dt: f64) -> OutputRows {
        let inv_dt = 1.0 / dt;
        OutputRows {
            state: SMatrix::from_fn(|c, j| rows.columns[j][c]),
            now: SMatrix::from_fn(|c, i| {
                rows.columns[NX + i][c] - rows.columns[NX + 4 + i][c] * inv_dt
            }),
            next: SMatrix::from_fn(|c, i| rows.columns[NX + 4 + i][c] * inv_dt),
        }
    }
}

impl FusedStepper {
    /// At rest in static equilibrium on a road with `heights` under the wheels; `disc` is the
    /// discretisation of `system` and `rows` are the three channels evaluated at each instant,
    /// with the rate of the step ahead.
    pub fn new(
        system: &LinearSystem,
        disc: &Discretisation,
        rows: &AccRows,
        heights: [f64; 4],
    ) -> FusedStepper {
        let outputs = OutputRows::new(rows, disc.dt);
        let form = match Modal::new(system, disc, &outputs) {
            Some(modal) => Form::Modal(Box::new(modal)),
            None => Form::Dense(Box::new(Dense::new(disc, &outputs))),
        };
        FusedStepper {
            form,
            simd: Simd::detect(),
            offset: [rows.offset[0], rows.offset[1], rows.offset[2], 0.0],
            reference: heights,
            d: [0.0; 4],
        }
    }

    /// Whether the stepper runs in modal coordinates (false: the dense fallback).
    pub fn is_modal(&self) -> bool {
        matches!(self.form, Form::Modal(_))
    }

    /// Advances to the absolute road `heights` at t_{k+1}; returns the three channels at t_k.
    #[inline]
    pub fn step(&mut self, heights: [f64; 4]) -> [f64; 3] {
        let next = std::array::from_fn(|i| heights[i] - self.reference[i]);
        let input = (self.d, next);
        let y = match &mut self.form {
            Form::Modal(modal) => self.simd.run(&mut **modal, input),
            Form::Dense(dense) => self.simd.run(&mut **dense, input),
        };
        self.d = next;
        std::array::from_fn(|c| y[c] + self.offset[c])
    }

    /// The state deviation x at the current instant.
    pub fn state(&self) -> [f64; NX] {
        match &self.form {
            Form::Dense(dense) => dense.x,
            Form::Modal(modal) => modal.state(&self.d),
        }
    }
}

/// [Γ₀ | Γ₁ | Φ] with the output rows appended below the state's, over [d_k; d_{k+1}; x_k].
struct Dense {
    packed: [[f64; FUSED_ROWS]; COLS],
    x: [f64; NX],
}

impl Dense {
    fn new(disc: &Discretisation, outputs: &OutputRows) -> Dense {
        let mut packed = [[0.0; FUSED_ROWS]; COLS];
        for (j, column) in disc.packed.iter().enumerate() {
            packed[j][..ROWS].copy_from_slice(column);
        }
        for c in 0..3 {
            let row = ROWS + c;
            for i in 0..4 {
                packed[i][row] = outputs.now[(c, i)];
                packed[4 + i][row] = outputs.next[(c, i)];
            }
            for j in 0..NX {
                packed[8 + j][row] = outputs.state[(c, j)];
            }
        }
        Dense {
            packed,
            x: [0.0; NX],
        }
    }
}

impl Advance for Dense {
    /// d_k and d_{k+1}.
    type Input = ([f64; 4], [f64; 4]);
    /// The three outputs at t_k, the fourth lane zero.
    type Output = [f64; 4];

    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, (d, next): ([f64; 4], [f64; 4])) -> [f64; 4] {
        let mut z = [0.0; COLS];
        z[..4].copy_from_slice(&d);
        z[4..8].copy_from_slice(&next);
        z[8..].copy_from_slice(&self.x);
        let y = recurrence::<FMA, FUSED_ROWS>(&self.packed, &z);
        self.x.copy_from_slice(&y[..NX]);
        [y[ROWS], y[ROWS + 1], y[ROWS + 2], y[ROWS + 3]]
    }
}
