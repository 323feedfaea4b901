//! The anti-roll bar of an axle: a torsion spring on the axle's roll relative to the body.
//!
//! Sign, from the conventions rather than from a textbook's formula. ISO 8855: y to the left,
//! +roll φ lifts the left side. At an axle of track t, left wheel at y = +t/2 and right at −t/2,
//! with s the suspension compression (wheel towards body positive), hold the wheels and roll the
//! body by δφ: the left body corner rises by (t/2)δφ, so s_left falls by (t/2)δφ and s_right
//! rises by as much. The body's roll relative to the axle is therefore
//!
//!   α = (s_right − s_left) / t,
//!
//! and the bar, of rate K in N·m/rad of that relative roll, stores V = ½ K α² = ½ (K/t²)(s_left −
//! s_right)². Virtual work: a compression δs_i at a corner, against a force S_i resisting it (the
//! sense in which a spring's force enters, S = k s), absorbs S_i δs_i, which must equal δV. So
//!
//!   S_left = ∂V/∂s_left = +(K/t²)(s_left − s_right),  S_right = ∂V/∂s_right = −(K/t²)(s_left − s_right).
//!
//! Check against the moment it should give: roll the body by φ on fixed wheels, s_left = −tφ/2,
//! s_right = +tφ/2, so S_left = −Kφ/t (the bar pulls the left corner down) and S_right = +Kφ/t
//! (pushes the right up). Their moment on the body about x is Σ y_i S_i = (t/2)(−Kφ/t) +
//! (−t/2)(Kφ/t) = −Kφ: a restoring moment of exactly K per radian of relative roll, with no net
//! vertical force. Bump in phase (s_left = s_right) leaves it unloaded.

/// Roll stiffness K of one axle's bar, N·m/rad of the axle's roll relative to the body; 0 is no
/// bar.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AntiRoll {
    /// K, N·m/rad of axle roll relative to the body; 0 is no bar.
    pub stiffness: f64,
}

impl AntiRoll {
    /// K/t², N/m: the rate of the force pair per metre of compression difference.
    pub fn wheel_rate(&self, track: f64) -> f64 {
        self.stiffness / (track * track)
    }

    /// The forces resisting compression at the left and the right corner, N (derivation above).
    pub fn forces(&self, track: f64, s_left: f64, s_right: f64) -> [f64; 2] {
        let f = self.wheel_rate(track) * (s_left - s_right);
        [f, -f]
    }

    /// Stored energy, J.
    pub fn energy(&self, track: f64, s_left: f64, s_right: f64) -> f64 {
        0.5 * self.wheel_rate(track) * (s_left - s_right).powi(2)
    }

    /// Whether the axle has no bar (K = 0).
    pub fn is_none(&self) -> bool {
        self.stiffness == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rolled_body_on_fixed_wheels_feels_a_restoring_moment_of_k_per_radian() {
        let (bar, t, phi) = (AntiRoll { stiffness: 30000.0 }, 1.5, 0.01);
        let [left, right] = bar.forces(t, -t / 2.0 * phi, t / 2.0 * phi);
        // Suspension forces push the body up at their corners: moment Σ y·S about x.
        let moment = (t / 2.0) * left + (-t / 2.0) * right;
        assert!((moment + 30000.0 * phi).abs() < 1e-9, "{moment}");
        assert!((left + right).abs() < 1e-12);
        // In-phase bump: no force.
        assert_eq!(bar.forces(t, 0.02, 0.02), [0.0, -0.0]);
    }

    #[test]
    fn the_forces_are_the_gradient_of_the_energy() {
        let (bar, t) = (AntiRoll { stiffness: 20000.0 }, 1.6);
        let (l, r, h) = (0.013, -0.004, 1e-7);
        let [fl, fr] = bar.forces(t, l, r);
        let dl = (bar.energy(t, l + h, r) - bar.energy(t, l - h, r)) / (2.0 * h);
        let dr = (bar.energy(t, l, r + h) - bar.energy(t, l, r - h)) / (2.0 * h);
        assert!((fl - dl).abs() < 1e-6 && (fr - dr).abs() < 1e-6);
    }
}
