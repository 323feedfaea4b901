//! The suspension parts of a real car and their force laws, the one home of each law: damper
//! force–velocity curves, bump and rebound stops, anti-roll bars and tyres that can lose contact.
//! Pure functions of the travel and its rate, built from plain values (the vehicle file's reader
//! turns keys into these), and read by every build that carries the parts.

pub mod anti_roll;
pub mod damper;
pub mod onset;
pub mod stop;
pub mod table;
pub mod tyre;

pub use anti_roll::AntiRoll;
pub use damper::{Curve, Damper};
pub use stop::{Stop, StopFile, StopLaw};
pub use tyre::Tyre;

use crate::vehicle::{Corner, Vehicle};

/// A part's table or value breaks a rule; each variant names the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PartsError {
    /// A table with fewer than two points.
    #[error("the {part} table needs at least two points, got {got}")]
    TooFewPoints {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// How many points it has.
        got: usize,
    },
    /// A table whose two columns differ in length.
    #[error("the {part} table has {x} {axis} values but {f} forces")]
    LengthMismatch {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// The name of the table's variable (`velocity`, `deflection`).
        axis: &'static str,
        /// How many values of the variable.
        x: usize,
        /// How many forces.
        f: usize,
    },
    /// A point that is not finite.
    #[error("the {part} table's point {index} is not finite")]
    NotFinite {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// The point's index, from 0.
        index: usize,
    },
    /// A table whose variable does not strictly increase.
    #[error("the {part} {axis} values must be strictly increasing, point {index} is not")]
    NotIncreasing {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// The name of the table's variable (`velocity`, `deflection`).
        axis: &'static str,
        /// The point's index, from 0.
        index: usize,
    },
    /// A force that falls where the variable grows.
    #[error("the {part} force must be non-decreasing, point {index} falls")]
    Decreasing {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// The point's index, from 0.
        index: usize,
    },
    /// A damper curve with force at rest, which would move static equilibrium.
    #[error("the {part} curve must pass through (0, 0); it gives {force} N at rest")]
    NotThroughOrigin {
        /// The part whose table it is (`damper`, `bump stop`, …).
        part: &'static str,
        /// The force the curve gives at rest, N.
        force: f64,
    },
    /// A curve with no slope at rest: it cannot be linearised nor scaled to a rate at rest.
    #[error("the {part} curve must rise through (0, 0): its slope at rest is 0")]
    FlatAtRest {
        /// The part whose table it is.
        part: &'static str,
    },
    /// A stop given both a stiffness and a table, or neither.
    #[error("a stop needs either `stiffness` (N/m) or a `deflection`/`force` table, not {0}")]
    StopLawChoice(&'static str),
    /// A stop clearance (m) that is negative or not finite.
    #[error("a stop's clearance must be finite and at least 0 m, got {0}")]
    NegativeClearance(f64),
    /// A stop stiffness (N/m) that is not positive and finite.
    #[error("a stop's stiffness must be finite and positive, got {0} N/m")]
    BadStiffness(f64),
    /// A stop table that does not start at (0, 0).
    #[error("a stop's table must start at (0, 0), got ({deflection} m, {force} N)")]
    StopTableStart {
        /// The first point's deflection, m.
        deflection: f64,
        /// The force there, N.
        force: f64,
    },
    /// An anti-roll stiffness (N·m/rad) that is negative or not finite.
    #[error("an anti-roll stiffness must be finite and at least 0 N m/rad, got {0}")]
    BadAntiRoll(f64),
}

/// The table rules a damper and a stop share: two points or more, equal lengths, finite,
/// x strictly increasing, force non-decreasing.
fn check_points(
    part: &'static str,
    axis: &'static str,
    x: &[f64],
    f: &[f64],
) -> Result<(), PartsError> {
    if x.len() != f.len() {
        return Err(PartsError::LengthMismatch {
            part,
            axis,
            x: x.len(),
            f: f.len(),
        });
    }
    if x.len() < 2 {
        return Err(PartsError::TooFewPoints { part, got: x.len() });
    }
    if let Some(index) = (0..x.len()).find(|&i| !(x[i].is_finite() && f[i].is_finite())) {
        return Err(PartsError::NotFinite { part, index });
    }
    if let Some(index) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
        return Err(PartsError::NotIncreasing { part, axis, index });
    }
    if let Some(index) = (1..x.len()).find(|&i| f[i] < f[i - 1]) {
        return Err(PartsError::Decreasing { part, index });
    }
    Ok(())
}

/// What sits at one corner besides the linear spring.
#[derive(Debug, Clone, PartialEq)]
pub struct CornerParts {
    /// The damper's force–velocity law (compression positive).
    pub damper: Damper,
    /// Acts on the compression.
    pub bump_stop: Option<Stop>,
    /// Acts on the extension.
    pub rebound_stop: Option<Stop>,
}

/// Which piece of each of a corner's piecewise laws holds: fixed over an integration step, so
/// that the force is an affine function of the travel and its rate within the step and the knots
/// are events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Pieces {
    /// The damper curve's piece.
    pub damper: usize,
    /// The bump stop's piece (0: not in contact).
    pub bump: usize,
    /// The rebound stop's piece (0: not in contact).
    pub rebound: usize,
}

impl CornerParts {
    /// The force resisting compression from the damper and the stops at compression s and its
    /// rate, N (the spring and the bar are added by the caller).
    pub fn force(&self, s: f64, rate: f64) -> f64 {
        self.force_in(&self.pieces_at(s, rate), s, rate)
    }

    /// The pieces that hold at compression s and its rate.
    pub fn pieces_at(&self, s: f64, rate: f64) -> Pieces {
        Pieces {
            damper: self.damper.curve().piece_at(rate),
            bump: self.bump_stop.as_ref().map_or(0, |t| t.curve().piece_at(s)),
            rebound: self
                .rebound_stop
                .as_ref()
                .map_or(0, |t| t.curve().piece_at(-s)),
        }
    }

    /// [`Self::force`] with the pieces given: each law continued along its piece.
    pub fn force_in(&self, pieces: &Pieces, s: f64, rate: f64) -> f64 {
        let mut f = self.damper.curve().piece(pieces.damper).value(rate);
        if let Some(stop) = &self.bump_stop {
            f += stop.curve().piece(pieces.bump).value(s);
        }
        if let Some(stop) = &self.rebound_stop {
            f -= stop.curve().piece(pieces.rebound).value(-s);
        }
        f
    }

    /// The event function of the pieces: the least distance from a variable to the knots that
    /// bound its piece (m/s for the damper, m for the stops), positive while every variable stays
    /// inside its piece, negative once one has left. +∞ when no law has a knot.
    pub fn switch(&self, pieces: &Pieces, s: f64, rate: f64) -> f64 {
        let inside = |table: &table::Table, j: usize, x: f64| {
            let (below, above) = table.bounds(j);
            below
                .map_or(f64::INFINITY, |k| x - k)
                .min(above.map_or(f64::INFINITY, |k| k - x))
        };
        let mut g = inside(self.damper.curve(), pieces.damper, rate);
        if let Some(stop) = &self.bump_stop {
            g = g.min(inside(stop.curve(), pieces.bump, s));
        }
        if let Some(stop) = &self.rebound_stop {
            g = g.min(inside(stop.curve(), pieces.rebound, -s));
        }
        g
    }
}

/// The parts of one car.
#[derive(Debug, Clone, PartialEq)]
pub struct Parts {
    /// Indexed by [`Corner::index`].
    pub corners: [CornerParts; 4],
    /// Front and rear.
    pub anti_roll: [AntiRoll; 2],
    /// Tyres that push and never pull (in the builds that can represent lift-off).
    pub unilateral_tyres: bool,
}

impl Parts {
    /// The parts of the vehicle's linearisation ([`Vehicle::linearised`]): each corner's
    /// viscous damper at its rate at rest, no stop, bilateral tyres, the bars as they are.
    pub fn linear(vehicle: &Vehicle) -> Parts {
        vehicle.linearised().parts()
    }

    /// An axle's bar, validated.
    pub fn with_anti_roll(mut self, front: f64, rear: f64) -> Result<Parts, PartsError> {
        for k in [front, rear] {
            if !(k.is_finite() && k >= 0.0) {
                return Err(PartsError::BadAntiRoll(k));
            }
        }
        self.anti_roll = [AntiRoll { stiffness: front }, AntiRoll { stiffness: rear }];
        Ok(self)
    }

    /// The bar of the corner's axle.
    pub fn anti_roll_at(&self, corner: Corner) -> &AntiRoll {
        &self.anti_roll[usize::from(!corner.is_front())]
    }

    /// Whether every part is linear (no knot, no stop, bilateral tyres): the builds then run the
    /// textbook car's code path, with no event to locate.
    pub fn is_smooth(&self) -> bool {
        !self.unilateral_tyres
            && self.corners.iter().all(|c| {
                c.damper.curve().knots().is_empty()
                    && c.bump_stop.is_none()
                    && c.rebound_stop.is_none()
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::sedan;

    #[test]
    fn the_linear_parts_are_the_vehicle_files_dampers_and_nothing_else() {
        let v = sedan();
        let p = Parts::linear(&v);
        assert!(p.is_smooth());
        for c in Corner::ALL {
            let cp = &p.corners[c.index()];
            assert_eq!(cp.force(0.01, 0.2), v.corner(c).damping * 0.2);
        }
        assert!(p.anti_roll.iter().all(AntiRoll::is_none));
        assert!(matches!(
            p.with_anti_roll(-1.0, 0.0),
            Err(PartsError::BadAntiRoll(_))
        ));
    }

    #[test]
    fn stops_push_the_travel_back_on_their_own_side() {
        let mut p = Parts::linear(&sedan()).corners[0].clone();
        p.damper = Damper::linear(0.0);
        p.bump_stop = Some(Stop::new(0.05, &StopLaw::Stiffness(1e5)).unwrap());
        p.rebound_stop = Some(Stop::new(0.08, &StopLaw::Stiffness(2e5)).unwrap());
        assert_eq!(p.force(0.0, 0.0), 0.0);
        // 1 cm past the bump stop resists compression; 1 cm past the rebound stop resists
        // extension (a force towards compression: negative in the compression sense).
        assert!((p.force(0.06, 0.0) - 1e3).abs() < 1e-9);
        assert!((p.force(-0.09, 0.0) + 2e3).abs() < 1e-9);
    }

    #[test]
    fn the_switch_is_positive_inside_the_pieces_and_negative_past_a_knot() {
        let mut p = Parts::linear(&sedan()).corners[0].clone();
        p.damper = Damper::table(&[-1.0, 0.0, 1.0], &[-3000.0, 0.0, 1000.0]).unwrap();
        p.bump_stop = Some(Stop::new(0.05, &StopLaw::Stiffness(1e5)).unwrap());
        let held = p.pieces_at(0.01, 0.2);
        assert_eq!(
            held,
            Pieces {
                damper: 1,
                bump: 0,
                rebound: 0
            }
        );
        // 0.04 m from the stop, 0.2 m/s from the damper's knee: the nearer, in its own unit.
        assert!((p.switch(&held, 0.01, 0.2) - 0.04).abs() < 1e-15);
        assert!(p.switch(&held, 0.01, -0.1) < 0.0);
        assert!(p.switch(&held, 0.06, 0.2) < 0.0);
        // Held past the knee, the law is continued along its piece.
        assert_eq!(p.force_in(&held, 0.0, -0.1), -100.0);
        assert_eq!(p.force(0.0, -0.1), -300.0);
    }
}
