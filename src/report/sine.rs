//! The response of both builds at a sine road's excitation frequency: per channel each build's
//! amplitude there, and the candidate's gain and phase against the reference.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// `y ≈ a·sin(ωt) + b·cos(ωt) + c` by least squares over the samples of `t` in the whole periods
/// of `frequency` from `t[0]`: the amplitude `hypot(a, b)` and phase `atan2(b, a)` of
/// `amplitude·sin(ωt + phase)`. The constant takes up a static load (the tyre channels are total
/// loads) where the grid does not end on a whole period. `None` with less than one period, or
/// fewer than three samples in it.
pub fn fit(t: &[f64], y: &[f64], frequency: f64) -> Option<(f64, f64)> {
    let (&t0, &t1) = (t.first()?, t.last()?);
    let periods = ((t1 - t0) * frequency * (1.0 + 1e-12)).floor();
    if !(periods >= 1.0) {
        return None;
    }
    let end = t0 + periods / frequency;
    let w = 2.0 * PI * frequency;
    // Normal equations of the three columns sin, cos, 1.
    let mut m = Matrix3::zeros();
    let mut r = Vector3::zeros();
    let mut n = 0;
    for (&tk, &yk) in t.iter().zip(y).filter(|(&tk, _)| tk <= end * (1.0 + 1e-15)) {
        if !yk.is_finite() {
            return None;
        }
        let row = Vector3::new((w * (tk - t0)).sin(), (w * (tk - t0)).cos(), 1.0);
        m += row * row.transpose();
        r += row * yk;
        n += 1;
    }
    if n < 3 {
        return None;
    }
    let x = m.lu().solve(&r)?;
    let (a, b) = (x[0], x[1]);
    // Phase against sin(ω t) with t from zero, not from the window's start.
    Some((a.hypot(b), b.atan2(a) - w * t0))
}

/// The gain (candidate amplitude / reference amplitude) and phase (candidate − reference, rad,
/// in (−π, π], positive when the candidate leads) at `frequency`, and both amplitudes; `None`
/// when either fit fails or the reference has no amplitude there.
pub fn gain_phase(
    t: &[f64],
    reference: &[f64],
    candidate: &[f64],
    frequency: f64,
) -> Option<Response> {
    let (r, pr) = fit(t, reference, frequency)?;
    let (c, pc) = fit(t, candidate, frequency)?;
    if !(r > 0.0) {
        return None;
    }
    let d = (pc - pr).rem_euclid(2.0 * PI);
    Some(Response {
        reference: r,
        candidate: c,
        gain: c / r,
        phase: if d > PI { d - 2.0 * PI } else { d },
    })
}

/// One channel's response at the excitation frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// The reference's amplitude, in the channel's unit.
    pub reference: f64,
    /// The candidate's amplitude.
    pub candidate: f64,
    /// candidate / reference.
    pub gain: f64,
    /// Candidate's phase less the reference's, rad.
    pub phase: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of 1 kHz that ends off a whole period of 8 Hz, starting late.
    fn grid() -> Vec<f64> {
        (0..3717).map(|k| 0.25 + k as f64 * 1e-3).collect()
    }

    #[test]
    fn a_delayed_scaled_sine_gives_exactly_its_gain_and_phase() {
        let (f, a, phi, gain, delay) = (8.0, 0.002, 0.3, 1.1, 0.004);
        let w = 2.0 * PI * f;
        let t = grid();
        // A static load under each (different ones), as the tyre channels carry.
        let reference: Vec<f64> = t
            .iter()
            .map(|&t| a * (w * t + phi).sin() + 5444.55)
            .collect();
        let candidate: Vec<f64> = t
            .iter()
            .map(|&t| gain * a * (w * (t - delay) + phi).sin() + 5400.0)
            .collect();
        let r = gain_phase(&t, &reference, &candidate, f).unwrap();
        assert!((r.reference - a).abs() < 1e-12 * 5444.55, "{r:?}");
        assert!((r.gain - gain).abs() < 1e-9, "{r:?}");
        // A delay τ is a phase lag ωτ = 2π·8·0.004 = 0.2011 rad.
        assert!((r.phase + w * delay).abs() < 1e-9, "{r:?}");
        // And the fit's own phase is φ, measured from t = 0.
        let (_, p) = fit(&t, &reference, f).unwrap();
        assert!(((p - phi).rem_euclid(2.0 * PI)).min((phi - p).rem_euclid(2.0 * PI)) < 1e-9);
    }

    #[test]
    fn a_lead_past_half_a_period_wraps_to_a_lag() {
        // Leading by 0.7 of a period is lagging by 0.3 of one.
        let f = 2.0;
        let t = grid();
        let reference: Vec<f64> = t.iter().map(|&t| (2.0 * PI * f * t).sin()).collect();
        let candidate: Vec<f64> = t
            .iter()
            .map(|&t| (2.0 * PI * f * t + 0.7 * 2.0 * PI).sin())
            .collect();
        let r = gain_phase(&t, &reference, &candidate, f).unwrap();
        assert!((r.phase + 0.3 * 2.0 * PI).abs() < 1e-9, "{r:?}");
        assert!((r.gain - 1.0).abs() < 1e-9);
    }

    #[test]
    fn no_response_without_a_period_or_a_reference_amplitude() {
        let t = grid();
        let zero = vec![0.0; t.len()];
        let sine: Vec<f64> = t.iter().map(|&t| (2.0 * PI * 8.0 * t).sin()).collect();
        assert_eq!(gain_phase(&t, &zero, &sine, 8.0), None);
        // 3.7 s holds no whole period of 0.2 Hz.
        assert_eq!(gain_phase(&t, &sine, &sine, 0.2), None);
    }
}
