//! Frequency response of the linear model to road inputs:
//! H(jω) = (−ω²M + jωC + K)⁻¹ (K_w + jωC_w), from each wheel and from axle pairs driven in phase
//! and in anti-phase, to the body accelerations, the vertical acceleration at a chosen point of the
//! body, the suspension travel and the dynamic tyre load at each corner.
//!
//! Axle-pair inputs are simultaneous at both wheels: the wheelbase delay of a real road belongs to
//! the road, not to the car's response.

use crate::model::{wheel_dof, Model, NQ};
use crate::vehicle::{Corner, Vehicle};
use nalgebra::{Complex, SMatrix};
use std::f64::consts::PI;

/// A road input: unit amplitude at the wheels with these weights (FL, FR, RL, RR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input {
    /// Short name used in column headers and plots (`fl`, `front_in_phase`, `rear_anti_phase` …).
    pub name: &'static str,
    /// Road height under each wheel per unit input, FL, FR, RL, RR.
    pub weights: [f64; 4],
}

/// The road inputs: each wheel alone, then in-phase and anti-phase pairs.
pub const INPUTS: [Input; 8] = [
    Input {
        name: "fl",
        weights: [1.0, 0.0, 0.0, 0.0],
    },
    Input {
        name: "fr",
        weights: [0.0, 1.0, 0.0, 0.0],
    },
    Input {
        name: "rl",
        weights: [0.0, 0.0, 1.0, 0.0],
    },
    Input {
        name: "rr",
        weights: [0.0, 0.0, 0.0, 1.0],
    },
    Input {
        name: "front_in_phase",
        weights: [1.0, 1.0, 0.0, 0.0],
    },
    // Anti-phase: the left wheel up while the right goes down.
    Input {
        name: "front_anti_phase",
        weights: [1.0, -1.0, 0.0, 0.0],
    },
    Input {
        name: "rear_in_phase",
        weights: [0.0, 0.0, 1.0, 1.0],
    },
    Input {
        name: "rear_anti_phase",
        weights: [0.0, 0.0, 1.0, -1.0],
    },
];

/// Number of responses per input ([`OUTPUTS`]).
pub const N_OUTPUTS: usize = 12;

/// Output names and units (per metre of road input).
pub const OUTPUTS: [(&str, &str); N_OUTPUTS] = [
    ("heave_acc", "(m/s^2)/m"),
    ("roll_acc", "(rad/s^2)/m"),
    ("pitch_acc", "(rad/s^2)/m"),
    ("point_acc", "(m/s^2)/m"),
    ("susp_fl", "m/m"),
    ("susp_fr", "m/m"),
    ("susp_rl", "m/m"),
    ("susp_rr", "m/m"),
    ("tyre_fl", "N/m"),
    ("tyre_fr", "N/m"),
    ("tyre_rl", "N/m"),
    ("tyre_rr", "N/m"),
];

/// Index of the point acceleration among [`OUTPUTS`].
pub const POINT_ACC: usize = 3;

/// Response of every output to a unit input at each wheel, at one angular frequency (rad/s).
/// `point` is (X, Y) in vehicle axes from the CG, whose vertical acceleration is z̈ + Yφ̈ − Xθ̈.
pub fn wheel_response(
    vehicle: &Vehicle,
    model: &Model,
    point: (f64, f64),
    omega: f64,
) -> SMatrix<Complex<f64>, N_OUTPUTS, 4> {
    let jw = Complex::new(0.0, omega);
    let c = |m: f64| Complex::from(m);
    let dynamic =
        model.mass.map(c) * c(-omega * omega) + model.damping.map(c) * jw + model.stiffness.map(c);
    let forcing = model.road_stiffness.map(c) + model.road_damping.map(c) * jw;
    let q: SMatrix<Complex<f64>, NQ, 4> = dynamic
        .lu()
        .solve(&forcing)
        .expect("the dynamic stiffness of a damped or undamped car is regular off resonance");
    let mut out = SMatrix::<Complex<f64>, N_OUTPUTS, 4>::zeros();
    let acc = c(-omega * omega);
    for input in 0..4 {
        for dof in 0..3 {
            out[(dof, input)] = q[(dof, input)] * acc;
        }
        out[(POINT_ACC, input)] =
            (q[(0, input)] + q[(1, input)] * point.1 - q[(2, input)] * point.0) * acc;
        for corner in Corner::ALL {
            let i = corner.index();
            let r = model.corner_arm[i];
            let wheel = q[(wheel_dof(corner), input)];
            out[(4 + i, input)] =
                wheel - (q[(0, input)] * r[0] + q[(1, input)] * r[1] + q[(2, input)] * r[2]);
            let p = vehicle.corner(corner);
            let compression = c(if i == input { 1.0 } else { 0.0 }) - wheel;
            out[(8 + i, input)] = compression * (c(p.tyre_stiffness) + jw * p.tyre_damping);
        }
    }
    out
}

/// The responses over a frequency grid: `values[f][input][output]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    pub(crate) frequency_hz: Vec<f64>,
    /// (X, Y) in m from the CG, vehicle axes, of the point whose vertical acceleration is `point_acc`.
    pub point: (f64, f64),
    /// Complex response per unit road input, indexed `[frequency][input][output]`.
    pub values: Vec<[[Complex<f64>; N_OUTPUTS]; INPUTS.len()]>,
}

impl Frf {
    /// The responses of the linear model of `vehicle` at each of `frequency_hz` (Hz).
    pub fn compute(vehicle: &Vehicle, point: (f64, f64), frequency_hz: &[f64]) -> Frf {
        let model = Model::new(vehicle);
        let values = frequency_hz
            .iter()
            .map(|f| {
                let h = wheel_response(vehicle, &model, point, 2.0 * PI * f);
                INPUTS.map(|input| {
                    std::array::from_fn(|o| {
                        (0..4)
                            .map(|i| h[(o, i)] * input.weights[i])
                            .sum::<Complex<f64>>()
                    })
                })
            })
            .collect();
        Frf {
            frequency_hz: frequency_hz.to_vec(),
            point,
            values,
        }
    }

    /// Magnitude of one input→output pair along the grid.
    pub fn magnitude(&self, input: usize, output: usize) -> Vec<f64> {
        self.values
            .iter()
            .map(|v| v[input][output].norm())
            .collect()
    }

    /// Phase in degrees, unwrapped along the grid so that a plot shows the lag accumulate instead
    /// of jumping. The first value is taken in (−270°, 90°]: a response that starts inverted
    /// (near ±180°) then always starts at −180°, whichever side of 180° rounding put it.
    pub fn phase_deg(&self, input: usize, output: usize) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::with_capacity(self.values.len());
        for v in &self.values {
            let wrapped = v[input][output].arg().to_degrees();
            let phase = match out.last() {
                Some(&prev) => wrapped + 360.0 * ((prev - wrapped) / 360.0).round(),
                None if wrapped > 90.0 => wrapped - 360.0,
                None => wrapped,
            };
            out.push(phase);
        }
        out
    }

    /// CSV: `frequency [Hz]`, then `<output>/<input>_mag [unit]` and `<output>/<input>_phase [deg]`
    /// for every pair, inputs outer.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> csv::Result<()> {
        use crate::channels::column_header;
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec![column_header("frequency", "Hz")];
        let mut columns: Vec<Vec<f64>> = Vec::new();
        for (i, input) in INPUTS.iter().enumerate() {
            for (o, (output, unit)) in OUTPUTS.iter().enumerate() {
                header.push(column_header(&format!("{output}/{}_mag", input.name), unit));
                header.push(column_header(
                    &format!("{output}/{}_phase", input.name),
                    "deg",
                ));
                columns.push(self.magnitude(i, o));
                columns.push(self.phase_deg(i, o));
            }
        }
        w.write_record(&header)?;
        for (k, f) in self.frequency_hz.iter().enumerate() {
            let mut row = vec![crate::channels::format_number(*f)];
            row.extend(columns.iter().map(|c| crate::channels::format_number(c[k])));
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    }
}

/// `n` frequencies from `low` to `high`, evenly spaced in logarithm, both ends included.
pub(crate) fn log_spaced(low: f64, high: f64, n: usize) -> Vec<f64> {
    let (a, b) = (low.ln(), high.ln());
    (0..n)
        .map(|k| (a + (b - a) * k as f64 / (n.max(2) - 1) as f64).exp())
        .collect()
}
