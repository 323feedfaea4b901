//! Analytic road shapes: evaluated in closed form (height and slope) so that every sample a build
//! takes lies exactly on the shape, whatever its time step.

use super::inputs::{Road, Side};
use serde::Deserialize;
use std::f64::consts::PI;

/// Which wheel paths a shape lies under; the other path stays flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WheelPaths {
    /// The left wheel path only.
    Left,
    /// The right wheel path only.
    Right,
    /// Both wheel paths.
    Both,
}

impl WheelPaths {
    /// Whether the shape lies under the wheel path of `side`.
    pub fn covers(self, side: Side) -> bool {
        matches!(
            (self, side),
            (WheelPaths::Both, _)
                | (WheelPaths::Left, Side::Left)
                | (WheelPaths::Right, Side::Right)
        )
    }
}

/// The profile of a [`Bump`] along the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BumpShape {
    /// A step up of `height` over the whole length (a kerb-like block).
    Rectangular,
    /// h/2·(1 − cos 2πu/L): smooth at both ends in height, kinked in slope.
    HalfCosine,
    /// Straight up to `height` at mid-length and straight down again.
    Triangular,
}

/// One bump of length L starting at `start` (u = x − start ∈ [0, L)), zero elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// Its profile along the road.
    pub shape: BumpShape,
    /// Peak height, m (negative for a dip).
    pub height: f64,
    /// L, m.
    pub length: f64,
    /// Distance where it starts, m.
    pub start: f64,
    /// Which wheel paths it lies under.
    pub paths: WheelPaths,
}

impl Bump {
    /// (height, slope) at u along the bump, for u inside [0, L).
    fn local(&self, u: f64) -> (f64, f64) {
        let (h, l) = (self.height, self.length);
        match self.shape {
            BumpShape::Rectangular => (h, 0.0),
            BumpShape::HalfCosine => {
                let k = 2.0 * PI / l;
                (0.5 * h * (1.0 - (k * u).cos()), 0.5 * h * k * (k * u).sin())
            }
            BumpShape::Triangular => {
                if u < 0.5 * l {
                    (2.0 * h * u / l, 2.0 * h / l)
                } else {
                    (2.0 * h * (l - u) / l, -2.0 * h / l)
                }
            }
        }
    }

    fn at(&self, side: Side, x: f64) -> (f64, f64) {
        let u = x - self.start;
        if !self.paths.covers(side) || u < 0.0 || u >= self.length {
            return (0.0, 0.0);
        }
        self.local(u)
    }
}

impl Road for Bump {
    /// The rectangular bump's edges are steps: its slope is zero everywhere it is defined.
    fn height(&self, side: Side, x: f64) -> f64 {
        self.at(side, x).0
    }

    fn slope(&self, side: Side, x: f64) -> f64 {
        self.at(side, x).1
    }

    fn extent(&self) -> (f64, f64) {
        (self.start, self.start + self.length)
    }
}

/// How the spatial frequency of a sine changes along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sweep {
    /// One wavelength, m.
    Fixed {
        /// Wavelength, m.
        wavelength: f64,
    },
    /// Spatial frequency n(u) = n1·(n2/n1)^(u/L), cycles/m: equal distance per octave.
    Log {
        /// Spatial frequency at the start, cycles/m.
        n1: f64,
        /// Spatial frequency at the end, cycles/m.
        n2: f64,
    },
    /// n(u) = n1 + (n2 − n1)·u/L.
    Linear {
        /// Spatial frequency at the start, cycles/m.
        n1: f64,
        /// Spatial frequency at the end, cycles/m.
        n2: f64,
    },
}

/// A sine (or swept sine) of displacement amplitude A over [start, start + length): the left path
/// is A·e(u)·sin θ(u), the right path A·e(u)·sin(θ(u) + φ), so φ = 0 is in phase and φ = π
/// anti-phase (the right path leads by φ). e(u) rises from 0 to 1 over the fade-in as
/// (1 − cos πu/F)/2 and falls likewise over the fade-out, so height and slope start and end at 0
/// and the car is not kicked by a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// A, m.
    pub amplitude: f64,
    /// How the spatial frequency runs along the sine.
    pub sweep: Sweep,
    /// φ, radians.
    pub phase: f64,
    /// Distance where it starts, m.
    pub start: f64,
    /// Its length, m.
    pub length: f64,
    /// F, the length of the fade-in, m.
    pub fade_in: f64,
    /// The length of the fade-out, m.
    pub fade_out: f64,
}

impl Sine {
    /// θ(u) and dθ/du.
    fn phase_at(&self, u: f64) -> (f64, f64) {
        match self.sweep {
            Sweep::Fixed { wavelength } => {
                let k = 2.0 * PI / wavelength;
                (k * u, k)
            }
            Sweep::Log { n1, n2 } => {
                let l = self.length;
                let r = (n2 / n1).ln();
                if r.abs() < 1e-12 {
                    (2.0 * PI * n1 * u, 2.0 * PI * n1)
                } else {
                    let g = (r * u / l).exp();
                    (2.0 * PI * n1 * l / r * (g - 1.0), 2.0 * PI * n1 * g)
                }
            }
            Sweep::Linear { n1, n2 } => {
                let c = (n2 - n1) / self.length;
                (
                    2.0 * PI * (n1 * u + 0.5 * c * u * u),
                    2.0 * PI * (n1 + c * u),
                )
            }
        }
    }

    /// Spatial frequency at u, cycles/m (for plots and frequency-response checks).
    pub fn frequency_at(&self, u: f64) -> f64 {
        self.phase_at(u).1 / (2.0 * PI)
    }

    /// Envelope e(u) and de/du.
    fn envelope(&self, u: f64) -> (f64, f64) {
        let ramp = |s: f64, f: f64| -> (f64, f64) {
            if f > 0.0 && s < f {
                (
                    0.5 * (1.0 - (PI * s / f).cos()),
                    0.5 * PI / f * (PI * s / f).sin(),
                )
            } else {
                (1.0, 0.0)
            }
        };
        let (a, da) = ramp(u, self.fade_in);
        let (b, db) = ramp(self.length - u, self.fade_out);
        (a * b, da * b - a * db)
    }

    fn at(&self, side: Side, x: f64) -> (f64, f64) {
        let u = x - self.start;
        if u < 0.0 || u >= self.length {
            return (0.0, 0.0);
        }
        let (theta, dtheta) = self.phase_at(u);
        let theta = match side {
            Side::Left => theta,
            Side::Right => theta + self.phase,
        };
        let (e, de) = self.envelope(u);
        let (s, c) = theta.sin_cos();
        (
            self.amplitude * e * s,
            self.amplitude * (de * s + e * dtheta * c),
        )
    }
}

impl Road for Sine {
    fn height(&self, side: Side, x: f64) -> f64 {
        self.at(side, x).0
    }

    fn slope(&self, side: Side, x: f64) -> f64 {
        self.at(side, x).1
    }

    fn extent(&self) -> (f64, f64) {
        (self.start, self.start + self.length)
    }
}
