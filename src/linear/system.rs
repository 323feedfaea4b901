//! The equations the kernel steps: a vehicle, its second-order model and their first-order form.

use crate::model::{MatQ, MatX, MatXW, Model, StaticState, VecX, NQ};
use crate::vehicle::Vehicle;
use nalgebra::Vector4;

/// The first-order form of the model about static equilibrium: ẋ = A x + B_h w + B_r ẇ, with x the
/// deviation of [q; q̇] from static equilibrium and w the deviation of the road heights from those
/// the car stands on at rest. Gravity is absent because static equilibrium absorbs it exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix: [[0, I]; [−M⁻¹K, −M⁻¹C]].
    pub a: MatX,
    /// Input matrix of the road heights: [0; M⁻¹K_w].
    pub b_height: MatXW,
    /// Input matrix of the road rates: [0; M⁻¹C_w].
    pub b_rate: MatXW,
}

impl StateSpace {
    /// The first-order form of `model`.
    pub fn new(model: &Model) -> StateSpace {
        let m_inv = model.mass_inverse();
        let mut a = MatX::zeros();
        a.fixed_view_mut::<NQ, NQ>(0, NQ)
            .copy_from(&MatQ::identity());
        a.fixed_view_mut::<NQ, NQ>(NQ, 0)
            .copy_from(&(-m_inv * model.stiffness));
        a.fixed_view_mut::<NQ, NQ>(NQ, NQ)
            .copy_from(&(-m_inv * model.damping));
        let mut b_height = MatXW::zeros();
        b_height
            .fixed_view_mut::<NQ, 4>(NQ, 0)
            .copy_from(&(m_inv * model.road_stiffness));
        let mut b_rate = MatXW::zeros();
        b_rate
            .fixed_view_mut::<NQ, 4>(NQ, 0)
            .copy_from(&(m_inv * model.road_damping));
        StateSpace {
            a,
            b_height,
            b_rate,
        }
    }

    /// ẋ at state deviation `x`, road-height deviation `d` and road rate `rate`.
    pub(crate) fn derivative(&self, x: &VecX, d: &Vector4<f64>, rate: &Vector4<f64>) -> VecX {
        self.a * x + self.b_height * d + self.b_rate * rate
    }
}

/// The equations one run steps: the vehicle, its model and their first-order form. A build that
/// perturbs the model (the self-test's faults) does so before it builds this, so the kernel
/// never sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSystem {
    /// The vehicle the equations were built from.
    pub vehicle: Vehicle,
    /// Its second-order model (possibly perturbed by a self-test fault).
    pub model: Model,
    /// The model's first-order form.
    pub state_space: StateSpace,
}

impl LinearSystem {
    /// The equations of `vehicle`'s unperturbed model.
    pub fn new(vehicle: &Vehicle) -> LinearSystem {
        LinearSystem::from_model(vehicle.clone(), Model::new(vehicle))
    }

    /// The system of a model assembled (or altered) elsewhere; `vehicle` supplies the corner
    /// parameters the outputs and the static state read.
    pub(crate) fn from_model(vehicle: Vehicle, model: Model) -> LinearSystem {
        let state_space = StateSpace::new(&model);
        LinearSystem {
            vehicle,
            model,
            state_space,
        }
    }

    /// Static equilibrium on a road with these heights under the wheels.
    pub fn static_state(&self, heights: [f64; 4]) -> StaticState {
        StaticState::solve(&self.vehicle, &self.model, heights)
    }
}
