//! The linear-system kernel: the first-order form of the linear model of [`crate::model`], its
//! exact discretisation and the steppers that stream it, and the channels as affine maps of the
//! state.
//!
//! Between two samples the road under each wheel is a straight line, so the state moves by an exact
//! first-order-hold recurrence x_{k+1} = Φ x_k + Γ₀ d_k + Γ₁ d_{k+1}, with d the road heights
//! measured from those the car stands on at t = 0. Φ, Γ₀ and Γ₁ come from one matrix exponential of
//! the system augmented with the input and its per-step increment (see `docs/model.md`). A classic
//! RK4 integration of the continuous equations with the same piecewise-linear input is the
//! independent check (`RungeKuttaStepper`).
//!
//! The state recurrence ([`Stepper`], [`FusedStepper`]) is separate from the channel evaluation
//! ([`OutputMap`]) so a caller that needs three channels does not pay for eighteen.

mod discretisation;
mod fused;
mod modal;
mod outputs;
mod rk4;
mod simd;
mod stepper;
mod system;

pub use discretisation::Discretisation;
pub use fused::FusedStepper;
pub use outputs::{AccRows, OutputMap};
pub(crate) use rk4::RungeKuttaStepper;
pub use stepper::{Step, Stepper};
pub use system::{LinearSystem, StateSpace};
