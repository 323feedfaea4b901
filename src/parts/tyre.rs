//! The tyre's vertical load: a spring and damper from the wheel centre to the road that, when it
//! is unilateral, pushes and never pulls.

/// One tyre at its static load. Deflection δ is measured from static equilibrium (road height
/// minus wheel height, both from static), so the free tyre's compression is
/// δ_total = static_load/kt + δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    /// kt, N/m.
    pub stiffness: f64,
    /// ct, N·s/m.
    pub damping: f64,
    /// The load at static equilibrium, N.
    pub static_load: f64,
    /// False: the linear tyre of the textbook car, which pulls when the wheel would lift.
    pub unilateral: bool,
}

impl Tyre {
    /// The linear law, static_load + kt·δ + ct·δ̇, N.
    pub fn linear_load(&self, deflection: f64, rate: f64) -> f64 {
        self.static_load + self.stiffness * deflection + self.damping * rate
    }

    /// The free tyre's compression δ_total, m: the tyre touches the road while it is positive.
    pub fn compression(&self, deflection: f64) -> f64 {
        self.static_load / self.stiffness + deflection
    }

    /// Whether the tyre pushes: always for a bilateral tyre; a unilateral one only in contact
    /// (δ_total > 0) and while the linear law pushes (kt·δ_total + ct·δ̇ > 0).
    pub fn pushes(&self, deflection: f64, rate: f64) -> bool {
        self.switch(false, deflection, rate) < 0.0
    }

    /// The load, N. Unilateral: max(0, kt·δ_total + ct·δ̇) in contact and 0 out of it. The whole
    /// load is clipped, not the damping term alone: a tyre in contact whose damper would pull
    /// (extending faster than kt/ct·δ_total, so the tread would have to stick to the road)
    /// carries nothing, and the load falls to zero continuously as the linear law does. Out of
    /// contact the damper has nothing to act on, even when the wheel moves towards the road
    /// (kt·δ_total + ct·δ̇ can be positive there). At touch-down with ct > 0 the load jumps from 0
    /// to ct·δ̇: the damper's impact.
    pub fn load(&self, deflection: f64, rate: f64) -> f64 {
        self.load_in(self.pushes(deflection, rate), deflection, rate)
    }

    /// The load with the pushing state given (held over an integration step).
    pub fn load_in(&self, pushing: bool, deflection: f64, rate: f64) -> f64 {
        if pushing {
            self.linear_load(deflection, rate)
        } else {
            0.0
        }
    }

    /// The event function of the pushing state: positive while the state holds, negative once it
    /// has changed. Pushing ends when the compression or the linear load falls through zero; it
    /// starts when both are positive again. Never changes for a bilateral tyre.
    pub fn switch(&self, pushing: bool, deflection: f64, rate: f64) -> f64 {
        if !self.unilateral {
            return if pushing { 1.0 } else { -1.0 };
        }
        // In m: the load divided by kt.
        let load = self.linear_load(deflection, rate) / self.stiffness;
        let contact = self.compression(deflection);
        if pushing {
            contact.min(load)
        } else {
            -contact.min(load)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tyre(unilateral: bool) -> Tyre {
        Tyre {
            stiffness: 2e5,
            damping: 100.0,
            static_load: 3000.0,
            unilateral,
        }
    }

    #[test]
    fn a_unilateral_tyre_pushes_and_never_pulls() {
        let t = tyre(true);
        // 15 mm of static compression.
        assert_eq!(t.compression(-0.015), 0.0);
        assert_eq!(t.load(0.0, 0.0), 3000.0);
        assert_eq!(t.load(-0.02, 0.0), 0.0);
        // Airborne and falling towards the road: the linear law would push, the tyre does not.
        assert!(t.linear_load(-0.016, 40.0) > 0.0);
        assert_eq!(t.load(-0.016, 40.0), 0.0);
        // In contact but extending fast: the damper would pull, the load is clipped to zero.
        assert!(t.linear_load(-0.01, -20.0) < 0.0);
        assert_eq!(t.load(-0.01, -20.0), 0.0);
        // The bilateral tyre pulls.
        assert_eq!(tyre(false).load(-0.02, 0.0), 3000.0 - 2e5 * 0.02);
    }

    #[test]
    fn the_switch_changes_sign_where_the_load_starts_or_stops() {
        let t = tyre(true);
        // Pushing, the switch falls through zero at lift-off (no rate: at δ_total = 0) …
        assert!(t.switch(true, -0.0149, 0.0) > 0.0 && t.switch(true, -0.0151, 0.0) < 0.0);
        // … and, not pushing, rises through zero at touch-down.
        assert!(t.switch(false, -0.0151, 1.0) > 0.0 && t.switch(false, -0.0149, 1.0) < 0.0);
        assert!(t.pushes(-0.0149, 1.0) && !t.pushes(-0.0151, 1.0));
    }
}
