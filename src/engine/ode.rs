//! The adaptive integrator of twincar's exact builds: Dormand–Prince 5(4) with its dense output
//! and located events, over any state vector ([`OdeState`]): the nonlinear build's fixed-size
//! phase vector and the Model Exchange FMU's state of the size its description declares.

use nalgebra::{DVector, SVector};

/// A state vector the integrator advances: the few operations it needs, each one elementwise in
/// the order the fixed-size arithmetic does it, so that a build's results do not depend on the
/// vector type.
pub(crate) trait OdeState: Clone {
    /// Number of components.
    fn len(&self) -> usize;
    /// Component `i`.
    fn at(&self, i: usize) -> f64;
    /// `self + a·x`.
    fn plus(&self, a: f64, x: &Self) -> Self;
    /// `a·self`.
    fn times(&self, a: f64) -> Self;
}

impl<const N: usize> OdeState for SVector<f64, N> {
    fn len(&self) -> usize {
        N
    }
    fn at(&self, i: usize) -> f64 {
        self[i]
    }
    fn plus(&self, a: f64, x: &Self) -> Self {
        self + x * a
    }
    fn times(&self, a: f64) -> Self {
        self * a
    }
}

impl OdeState for DVector<f64> {
    fn len(&self) -> usize {
        self.nrows()
    }
    fn at(&self, i: usize) -> f64 {
        self[i]
    }
    fn plus(&self, a: f64, x: &Self) -> Self {
        self + x * a
    }
    fn times(&self, a: f64) -> Self {
        self * a
    }
}

/// The mixed error test's tolerances: `atol_q` on the first `split` components (positions),
/// `atol_v` on the rest (rates).
pub(crate) struct Tolerance {
    pub rtol: f64,
    pub atol_q: f64,
    pub atol_v: f64,
    pub split: usize,
}

/// Why a step inside one input interval failed, and how far into the interval, s.
pub(crate) enum StepFailure {
    Singular(f64),
    Underflow(f64),
    TooManySteps(f64),
}

/// The most steps one input interval may take: far beyond what a car needs at any input rate
/// twincar uses, so reaching it means the vehicle's modes are too fast for an explicit method.
pub(crate) const MAX_STEPS_PER_INTERVAL: usize = 100_000;

/// Advances `y` by `length` with Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, Solving ODEs I,
/// II.5) and local extrapolation, its step adapted to the mixed error test
/// ‖err/(atol + rtol·|y|)‖_rms ≤ 1. `h` carries the step size from one interval to the next.
/// `f(τ, y, mode)` is the derivative at time τ into the interval with `mode` held, `None` where it
/// does not exist. With `events`, a step that ends where the mode's event function is negative is
/// cut back to the first zero of that function along the step's dense output, located by
/// bisection to [`EVENT_RESOLUTION`]; the mode switches there and the integration goes on from
/// that point, so no step straddles a change of law.
pub(crate) fn dormand_prince<V: OdeState, Mode>(
    f: impl Fn(f64, &V, &Mode) -> Option<V>,
    mut events: Option<Events<V, Mode>>,
    mode: &mut Mode,
    y: &mut V,
    length: f64,
    h: &mut f64,
    tol: &Tolerance,
) -> Result<(), StepFailure> {
    const C: [f64; 5] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
    const A2: [f64; 1] = [1.0 / 5.0];
    const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    // The fifth-order weights; they are also the last stage's row (first same as last).
    const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    // Fifth- minus fourth-order weights, the last for the stage at the step's end.
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    let combine = |y: &V, h: f64, k: &[&V], a: &[f64]| -> V {
        let mut out = y.clone();
        for (kj, aj) in k.iter().zip(a) {
            out = out.plus(h * aj, kj);
        }
        out
    };
    let mut t = 0.0;
    // The road's rate changes at the interval's start, and with tyre damping so can a tyre's
    // pushing state: the mode is settled afresh where it no longer holds.
    if let Some(ev) = &events {
        if (ev.switch)(0.0, y, mode) < 0.0 {
            *mode = (ev.settle)(0.0, y);
        }
    }
    let mut k1 = f(0.0, y, mode).ok_or(StepFailure::Singular(0.0))?;
    for _ in 0..MAX_STEPS_PER_INTERVAL {
        let remaining = length - t;
        // A step that reaches the interval's end (to within rounding) lands on it exactly.
        let last = *h >= remaining * (1.0 - 1e-9);
        let step = if last { remaining } else { *h };
        // A stage whose state the equations cannot take (overflowed, or past the Euler
        // singularity) fails the step like a large error does: the step shrinks.
        let attempt = || -> Option<(V, [V; 7], f64)> {
            let stage =
                |c: f64, k: &[&V], a: &[f64]| f(t + c * step, &combine(y, step, k, a), mode);
            let k2 = stage(C[0], &[&k1], &A2)?;
            let k3 = stage(C[1], &[&k1, &k2], &A3)?;
            let k4 = stage(C[2], &[&k1, &k2, &k3], &A4)?;
            let k5 = stage(C[3], &[&k1, &k2, &k3, &k4], &A5)?;
            let k6 = stage(C[4], &[&k1, &k2, &k3, &k4, &k5], &A6)?;
            let next = combine(y, step, &[&k1, &k2, &k3, &k4, &k5, &k6], &B);
            let k7 = f(if last { length } else { t + step }, &next, mode)?;
            let zeros = y.times(0.0);
            let err = combine(&zeros, step, &[&k1, &k2, &k3, &k4, &k5, &k6, &k7], &E);
            let n = y.len();
            let mut sum = 0.0;
            for i in 0..n {
                let atol = if i < tol.split {
                    tol.atol_q
                } else {
                    tol.atol_v
                };
                let scale = atol + tol.rtol * y.at(i).abs().max(next.at(i).abs());
                sum += (err.at(i) / scale).powi(2);
            }
            let stages = [k1.clone(), k2, k3, k4, k5, k6, k7];
            Some((next, stages, (sum / n as f64).sqrt()))
        };
        let (accepted, norm) = match attempt() {
            Some((next, k7, norm)) if norm <= 1.0 => (Some((next, k7)), norm),
            Some((_, _, norm)) => (None, norm),
            None => (None, f64::INFINITY),
        };
        // Safety factor and limits on the change of step as in Hairer's DOPRI5.
        let factor = if norm.is_finite() {
            (0.9 * norm.powf(-0.2)).clamp(0.2, 10.0)
        } else {
            0.2
        };
        if let Some((next, stages)) = accepted {
            if let Some(ev) = &mut events {
                let end = if last { length } else { t + step };
                if (ev.switch)(end, &next, mode) < 0.0 {
                    let dense = Dense::new(y, &next, &stages, step);
                    let theta = locate(|th| (ev.switch)(t + th * step, &dense.at(th), mode), step);
                    t += theta * step;
                    *y = dense.at(theta);
                    (ev.located)(t, y);
                    *mode = (ev.settle)(t, y);
                    k1 = f(t, y, mode).ok_or(StepFailure::Singular(t))?;
                    // The step size that was accepted stays the proposal.
                    *h = step * factor;
                    continue;
                }
            }
            *y = next;
            let [_, _, _, _, _, _, k7] = stages;
            k1 = k7;
            // A step cut short to land on the interval's end says nothing about the step size.
            if !last || step >= *h {
                *h = step * factor;
            }
            if last {
                return Ok(());
            }
            t += step;
        } else {
            *h = step * factor.min(1.0);
            if *h <= 16.0 * f64::EPSILON * length {
                return Err(StepFailure::Underflow(t));
            }
        }
    }
    Err(StepFailure::TooManySteps(t))
}

/// How the integrator finds and crosses the events of a car with piecewise laws.
pub(crate) struct Events<'a, V, Mode> {
    /// The mode's event function at (τ, y): positive while the mode holds.
    pub switch: &'a dyn Fn(f64, &V, &Mode) -> f64,
    /// The mode that holds at (τ, y), asked after `located`.
    pub settle: &'a dyn Fn(f64, &V) -> Mode,
    /// Told every event located, with its time into the interval and the state there.
    /// It may change the state (an FMU's event iteration re-initialises it).
    pub located: &'a mut dyn FnMut(f64, &mut V),
}

/// Events are located to this width in time, s: far below any physical time scale of a car
/// (the wheel hop's period is 0.08 s) and a thousand times the rounding of t ≈ 10 s.
const EVENT_RESOLUTION: f64 = 1e-12;

/// The fraction θ ∈ (0, 1] of a step of length `step` at which `g(θ)` first goes negative, given
/// g(0) ≥ 0 > g(1): bisection until the bracket is [`EVENT_RESOLUTION`] wide, returning its upper
/// end, where the new mode already holds.
fn locate(g: impl Fn(f64) -> f64, step: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while (hi - lo) * step > EVENT_RESOLUTION {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// The continuous extension of a Dormand–Prince step (Hairer, Nørsett & Wanner I, II.6, the
/// dense output of DOPRI5): fourth order, from the step's own stages, so locating an event costs
/// no evaluation of the right-hand side.
struct Dense<V> {
    y0: V,
    diff: V,
    b: V,
    c: V,
    d: V,
}

impl<V: OdeState> Dense<V> {
    fn new(y0: &V, y1: &V, k: &[V; 7], h: f64) -> Dense<V> {
        const D: [f64; 7] = [
            -12715105075.0 / 11282082432.0,
            0.0,
            87487479700.0 / 32700410799.0,
            -10690763975.0 / 1880347072.0,
            701980252875.0 / 199316789632.0,
            -1453857185.0 / 822651844.0,
            69997945.0 / 29380423.0,
        ];
        let diff = y1.plus(-1.0, y0);
        let b = k[0].times(h).plus(-1.0, &diff);
        let c = diff.plus(-h, &k[6]).plus(-1.0, &b);
        let mut d = y0.times(0.0);
        for (kj, dj) in k.iter().zip(D) {
            d = d.plus(h * dj, kj);
        }
        Dense {
            y0: y0.clone(),
            diff,
            b,
            c,
            d,
        }
    }

    /// The state at the fraction θ of the step.
    fn at(&self, theta: f64) -> V {
        let rest = 1.0 - theta;
        let inner = self.b.plus(theta, &self.c.plus(rest, &self.d));
        self.y0.plus(theta, &self.diff.plus(rest, &inner))
    }
}
