//! The independent check of the discretisation: classic RK4 of the continuous equations with the
//! same piecewise-linear road.

use super::stepper::Step;
use super::StateSpace;
use crate::model::{VecX, NX};

/// Largest ω·h the RK4 check uses: its global error, about T·ρ⁵h⁴/120 in units of the response,
/// is then near 1e-9 for runs of a few seconds.
const RK_OMEGA_H: f64 = 0.005;

/// Classic RK4 of ẋ = A x + B_h d(t) + B_r ḋ with d linear between samples.
pub(crate) struct RungeKuttaStepper {
    ss: StateSpace,
    substeps: usize,
    h: f64,
    x: VecX,
    reference: [f64; 4],
    d: [f64; 4],
}

impl RungeKuttaStepper {
    /// At rest in static equilibrium on a road with `heights` under the wheels. The sub-step comes
    /// from the spectral radius of A.
    pub fn new(ss: &StateSpace, dt: f64, heights: [f64; 4]) -> Self {
        let radius =
            ss.a.complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
        let substeps = ((dt * radius / RK_OMEGA_H).ceil() as usize).max(1);
        RungeKuttaStepper {
            ss: ss.clone(),
            substeps,
            h: dt / substeps as f64,
            x: VecX::zeros(),
            reference: heights,
            d: [0.0; 4],
        }
    }
}

impl Step for RungeKuttaStepper {
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX] {
        let start = nalgebra::Vector4::from(self.d);
        self.d = std::array::from_fn(|i| heights[i] - self.reference[i]);
        let end = nalgebra::Vector4::from(self.d);
        let rate = (end - start) / (self.h * self.substeps as f64);
        let f = |t: f64, x: &VecX| self.ss.derivative(x, &(start + rate * t), &rate);
        let h = self.h;
        let mut x = self.x;
        for n in 0..self.substeps {
            let t = n as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + h / 2.0, &(x + k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(x + k2 * (h / 2.0)));
            let k4 = f(t + h, &(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        self.x = x;
        &self.x.data.0[0]
    }
}
