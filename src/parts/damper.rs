//! The damper: force against the compression velocity, as a piecewise-linear curve.

use super::table::{Piece, Table};
use super::PartsError;
use serde::{Deserialize, Serialize};

/// Damper force–velocity law: velocity in m/s, force in N, both positive in compression (bump),
/// so the force resists the motion that makes it. Piecewise linear through the table's points and
/// continued past the ends with the end slopes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Curve", into = "Curve")]
pub struct Damper {
    table: Table,
    /// The points it was built through; `None` for the linear shorthand, which is a line.
    points: Option<Curve>,
}

/// A damper curve as a vehicle file writes it (`[front.damper]`): velocity in m/s and force in N,
/// compression positive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    /// Compression velocity, m/s, strictly increasing.
    pub velocity: Vec<f64>,
    /// Force at each velocity, N.
    pub force: Vec<f64>,
}

impl TryFrom<Curve> for Damper {
    type Error = PartsError;
    fn try_from(c: Curve) -> Result<Damper, PartsError> {
        Damper::table(&c.velocity, &c.force)
    }
}

impl From<Damper> for Curve {
    /// The points of a table; a linear damper as the line through ±1 m/s.
    fn from(d: Damper) -> Curve {
        let c = d.force(1.0);
        d.points.unwrap_or_else(|| Curve {
            velocity: vec![-1.0, 1.0],
            force: vec![-c, c],
        })
    }
}

/// How far the curve may miss the origin, relative to its largest force: a table read from a dyno
/// sheet with no point at 0 passes through it only to the rounding of its numbers.
const ORIGIN_TOLERANCE: f64 = 1e-9;

impl Damper {
    /// A viscous damper, F = c·v: a straight line with no knot, so it costs the builds no event.
    pub fn linear(c: f64) -> Damper {
        Damper {
            table: Table::line(Piece {
                x0: 0.0,
                f0: 0.0,
                slope: c,
            }),
            points: None,
        }
    }

    /// The curve through (`velocity[i]`, `force[i]`). Rules: at least two points, all finite,
    /// velocities strictly increasing, force non-decreasing (a damper never pushes with the
    /// motion), the curve through (0, 0) (no force at rest, so static equilibrium is the
    /// springs' alone) and rising there (a slope at rest above 0: it is the linearisation, and
    /// the rate a vehicle file's `damping` scales the curve to).
    pub fn table(velocity: &[f64], force: &[f64]) -> Result<Damper, PartsError> {
        super::check_points("damper", "velocity", velocity, force)?;
        let table = Table::through(velocity, force);
        let at_zero = table.value(0.0);
        let largest = force.iter().fold(0.0, |m: f64, f| m.max(f.abs()));
        if at_zero.abs() > ORIGIN_TOLERANCE * largest {
            return Err(PartsError::NotThroughOrigin {
                part: "damper",
                force: at_zero,
            });
        }
        if table.slope_at(0.0) <= 0.0 {
            return Err(PartsError::FlatAtRest { part: "damper" });
        }
        Ok(Damper {
            table,
            points: Some(Curve {
                velocity: velocity.to_vec(),
                force: force.to_vec(),
            }),
        })
    }

    /// The curve with every force multiplied by `k` (> 0): the same shape at another rate.
    /// `k` = 1 is the curve itself, bit for bit.
    pub fn scaled(&self, k: f64) -> Damper {
        if k == 1.0 {
            return self.clone();
        }
        Damper {
            table: self.table.scaled(k),
            points: self.points.as_ref().map(|c| Curve {
                velocity: c.velocity.clone(),
                force: c.force.iter().map(|f| f * k).collect(),
            }),
        }
    }

    /// Whether the damper is the linear shorthand F = c·v rather than a table.
    pub fn is_linear(&self) -> bool {
        self.points.is_none()
    }

    /// Force at compression velocity v, N.
    pub fn force(&self, v: f64) -> f64 {
        self.table.value(v)
    }

    /// dF/dv at v = 0: the linearisation the linear model uses. Where 0 is a knot with a bump
    /// slope c_b and a rebound slope c_r, it is their mean: for a small harmonic velocity
    /// V·sin ωt the force's first harmonic is (c_b + c_r)/2 · V·sin ωt exactly (each half cycle
    /// contributes its slope for half the period), so the mean dissipates the same energy per
    /// cycle as the curve does; the rest, (c_b − c_r)/2·|v|, has no first harmonic and shows up
    /// only as a mean force (jacking) that a linear model cannot carry.
    pub fn slope_at_zero(&self) -> f64 {
        self.table.slope_at(0.0)
    }

    /// The first knee of the curve in bump (above 0 m/s) and in rebound (below): where a run at
    /// small velocities first leaves the slope at rest that linearises it. A knee at rest itself
    /// is not one of them: [`Self::slope_at_zero`] averages over it.
    pub fn first_knees(&self) -> (Option<f64>, Option<f64>) {
        let knots = self.table.knots();
        (
            knots.iter().copied().find(|&v| v > 0.0),
            knots.iter().copied().rev().find(|&v| v < 0.0),
        )
    }

    /// The curve's pieces and knots, for builds that hold a piece fixed over a step.
    pub fn curve(&self) -> &Table {
        &self.table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A typical asymmetric curve: rebound stiffer than bump, a knee at ±0.1 m/s.
    fn asymmetric() -> Damper {
        Damper::table(
            &[-0.5, -0.1, 0.0, 0.1, 0.5],
            &[-2000.0, -800.0, 0.0, 400.0, 800.0],
        )
        .unwrap()
    }

    #[test]
    fn the_curve_interpolates_and_extrapolates_with_its_end_slopes() {
        let d = asymmetric();
        assert_eq!(d.force(0.05), 200.0);
        assert_eq!(d.force(-0.05), -400.0);
        assert_eq!(d.force(0.3), 600.0);
        // Past the ends: 1000 N s/m in bump, 3000 N s/m in rebound.
        assert_eq!(d.force(1.5), 800.0 + 1000.0 * 1.0);
        assert_eq!(d.force(-1.5), -2000.0 - 3000.0 * 1.0);
        assert_eq!(d.curve().knots(), &[-0.1, 0.0, 0.1]);
        assert_eq!(d.first_knees(), (Some(0.1), Some(-0.1)));
        assert_eq!(Damper::linear(1500.0).first_knees(), (None, None));
    }

    #[test]
    fn the_slope_at_zero_is_the_mean_of_bump_and_rebound_at_a_knot() {
        // Rebound 8000 N s/m, bump 4000 N s/m at the origin.
        assert_eq!(asymmetric().slope_at_zero(), 6000.0);
        let symmetric = Damper::table(&[-1.0, 1.0], &[-1500.0, 1500.0]).unwrap();
        assert_eq!(symmetric.slope_at_zero(), 1500.0);
        assert_eq!(Damper::linear(1300.0).slope_at_zero(), 1300.0);
    }

    #[test]
    fn a_linear_damper_is_exactly_c_times_v_with_no_knot() {
        let d = Damper::linear(1500.0);
        for v in [-0.37, 0.0, 1e-9, 2.5] {
            assert_eq!(d.force(v), 1500.0 * v);
        }
        assert!(d.curve().knots().is_empty());
    }

    #[test]
    fn a_table_without_a_point_at_zero_may_pass_through_the_origin() {
        let d = Damper::table(&[-0.2, 0.2, 0.6], &[-600.0, 600.0, 1000.0]).unwrap();
        assert_eq!(d.force(0.0), 0.0);
        assert_eq!(d.slope_at_zero(), 3000.0);
    }

    #[test]
    fn each_rule_is_named() {
        let err = |v: &[f64], f: &[f64]| Damper::table(v, f).unwrap_err();
        assert!(matches!(
            err(&[0.0, 0.0, 1.0], &[0.0, 1.0, 2.0]),
            PartsError::NotIncreasing { index: 1, .. }
        ));
        assert!(matches!(
            err(&[-1.0, 0.0, 1.0], &[-1.0, 0.0, -0.5]),
            PartsError::Decreasing { index: 2, .. }
        ));
        assert!(matches!(
            err(&[-1.0, 0.0, 1.0], &[-1.0, 10.0, 20.0]),
            PartsError::NotThroughOrigin { .. }
        ));
        assert!(matches!(
            err(&[0.0], &[0.0]),
            PartsError::TooFewPoints { .. }
        ));
        assert!(matches!(
            err(&[0.0, 1.0], &[0.0]),
            PartsError::LengthMismatch { .. }
        ));
        assert!(matches!(
            err(&[0.0, f64::NAN], &[0.0, 1.0]),
            PartsError::NotFinite { index: 1, .. }
        ));
        let text = err(&[-1.0, 0.0, 1.0], &[-1.0, 0.0, -0.5]).to_string();
        assert!(
            text.contains("damper") && text.contains("non-decreasing"),
            "{text}"
        );
    }
}
