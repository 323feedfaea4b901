//! Bump and rebound stops: no force until the travel passes the clearance, then pushing back.

use super::table::{Piece, Table};
use super::PartsError;
use serde::{Deserialize, Serialize};

/// How a stop's force grows with its deflection past the clearance.
#[derive(Debug, Clone, PartialEq)]
pub enum StopLaw {
    /// Linear, N/m.
    Stiffness(f64),
    /// Force–deflection points (m, N), from (0, 0), deflection strictly increasing, force
    /// non-decreasing; continued past the last point with the last slope.
    Table {
        /// Deflection past the clearance, m.
        deflection: Vec<f64>,
        /// Force at each deflection, N.
        force: Vec<f64>,
    },
}

/// A stop acting along the suspension travel. `travel` is measured from static equilibrium
/// towards the stop: the compression for a bump stop, the extension for a rebound stop. The force
/// it returns is positive and pushes the travel back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StopFile", into = "StopFile")]
pub struct Stop {
    clearance: f64,
    law: StopLaw,
    table: Table,
}

/// A stop as a vehicle file writes it (`[front.bump_stop]`, `[front.rebound_stop]`): the
/// clearance, m of travel from static equilibrium, and either a stiffness or a force–deflection
/// table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopFile {
    /// Travel from static equilibrium to contact, m.
    pub clearance: f64,
    /// A linear stop, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Deflection past the clearance, m, from 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deflection: Option<Vec<f64>>,
    /// Force at each deflection, N, from 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<Vec<f64>>,
}

impl TryFrom<StopFile> for Stop {
    type Error = PartsError;
    fn try_from(f: StopFile) -> Result<Stop, PartsError> {
        let law = match (f.stiffness, f.deflection, f.force) {
            (Some(k), None, None) => StopLaw::Stiffness(k),
            (None, Some(deflection), Some(force)) => StopLaw::Table { deflection, force },
            (Some(_), _, _) => return Err(PartsError::StopLawChoice("both")),
            (None, None, None) => return Err(PartsError::StopLawChoice("neither")),
            (None, _, _) => {
                return Err(PartsError::StopLawChoice(
                    "one column of a table: give both deflection and force",
                ))
            }
        };
        Stop::new(f.clearance, &law)
    }
}

impl From<Stop> for StopFile {
    fn from(s: Stop) -> StopFile {
        let (stiffness, deflection, force) = match s.law {
            StopLaw::Stiffness(k) => (Some(k), None, None),
            StopLaw::Table { deflection, force } => (None, Some(deflection), Some(force)),
        };
        StopFile {
            clearance: s.clearance,
            stiffness,
            deflection,
            force,
        }
    }
}

impl Stop {
    /// Rules: the clearance is finite and ≥ 0 (a stop already engaged at static equilibrium would
    /// carry static load the static solution knows nothing of); the stiffness finite and > 0; a
    /// table as [`StopLaw::Table`] says.
    pub fn new(clearance: f64, law: &StopLaw) -> Result<Stop, PartsError> {
        if !(clearance.is_finite() && clearance >= 0.0) {
            return Err(PartsError::NegativeClearance(clearance));
        }
        let free = (
            f64::NEG_INFINITY,
            Piece {
                x0: clearance,
                f0: 0.0,
                slope: 0.0,
            },
        );
        let table = match law {
            StopLaw::Stiffness(k) => {
                if !(k.is_finite() && *k > 0.0) {
                    return Err(PartsError::BadStiffness(*k));
                }
                let engaged = Piece {
                    x0: clearance,
                    f0: 0.0,
                    slope: *k,
                };
                Table::from_pieces([free, (clearance, engaged)])
            }
            StopLaw::Table { deflection, force } => {
                super::check_points("stop", "deflection", deflection, force)?;
                if deflection[0] != 0.0 || force[0] != 0.0 {
                    return Err(PartsError::StopTableStart {
                        deflection: deflection[0],
                        force: force[0],
                    });
                }
                let shifted: Vec<f64> = deflection.iter().map(|d| clearance + d).collect();
                let curve = Table::through(&shifted, force);
                let engaged = (0..=curve.knots().len()).map(|j| {
                    let start = curve.bounds(j).0.unwrap_or(clearance);
                    (start, *curve.piece(j))
                });
                Table::from_pieces(std::iter::once(free).chain(engaged))
            }
        };
        Ok(Stop {
            clearance,
            law: law.clone(),
            table,
        })
    }

    /// The travel from static equilibrium at which the stop engages, m.
    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// Force pushing the travel back, N: zero up to the clearance.
    pub fn force(&self, travel: f64) -> f64 {
        self.table.value(travel)
    }

    /// The work done compressing the stop to `travel`, J: the integral of its force from the
    /// clearance (exact, piece by piece).
    pub fn energy(&self, travel: f64) -> f64 {
        let t = &self.table;
        (1..=t.piece_at(travel))
            .map(|j| {
                let (from, to) = t.bounds(j);
                let (a, b) = (from.unwrap_or(travel), to.map_or(travel, |k| k.min(travel)));
                let p = t.piece(j);
                0.5 * (b - a) * (p.value(a) + p.value(b))
            })
            .sum()
    }

    /// The law over the travel, the clearance its first knot.
    pub fn curve(&self) -> &Table {
        &self.table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stiff_stop_is_free_to_its_clearance_then_linear() {
        let s = Stop::new(0.03, &StopLaw::Stiffness(1e5)).unwrap();
        assert_eq!(s.force(-0.1), 0.0);
        assert_eq!(s.force(0.03), 0.0);
        assert!((s.force(0.04) - 1e3).abs() < 1e-9);
        assert_eq!(s.curve().knots(), &[0.03]);
    }

    #[test]
    fn a_table_stop_is_shifted_by_its_clearance_and_continued_with_its_last_slope() {
        let law = StopLaw::Table {
            deflection: vec![0.0, 0.01, 0.02],
            force: vec![0.0, 500.0, 2000.0],
        };
        let s = Stop::new(0.02, &law).unwrap();
        assert_eq!(s.force(0.019), 0.0);
        assert!((s.force(0.025) - 250.0).abs() < 1e-9);
        assert!((s.force(0.035) - 1250.0).abs() < 1e-9);
        assert!((s.force(0.05) - (2000.0 + 1.5e5 * 0.01)).abs() < 1e-9);
        assert_eq!(s.curve().knots(), &[0.02, 0.03]);
        // ½·0.01·500 over the first centimetre, then the trapezoid 0.005·(500 + 1250)/2.
        assert!((s.energy(0.035) - (2.5 + 4.375)).abs() < 1e-12);
        assert_eq!(s.energy(0.01), 0.0);
        // A zero clearance engages at static equilibrium with no force there.
        assert_eq!(Stop::new(0.0, &law).unwrap().force(0.0), 0.0);
    }

    #[test]
    fn each_rule_is_named() {
        assert!(matches!(
            Stop::new(-0.01, &StopLaw::Stiffness(1e5)),
            Err(PartsError::NegativeClearance(_))
        ));
        assert!(matches!(
            Stop::new(0.01, &StopLaw::Stiffness(0.0)),
            Err(PartsError::BadStiffness(_))
        ));
        let table = |d: Vec<f64>, f: Vec<f64>| {
            Stop::new(
                0.01,
                &StopLaw::Table {
                    deflection: d,
                    force: f,
                },
            )
            .unwrap_err()
        };
        assert!(matches!(
            table(vec![0.005, 0.01], vec![0.0, 100.0]),
            PartsError::StopTableStart { .. }
        ));
        assert!(matches!(
            table(vec![0.0, 0.01, 0.02], vec![0.0, 100.0, 50.0]),
            PartsError::Decreasing { index: 2, .. }
        ));
        let text = table(vec![0.0, 0.02, 0.01], vec![0.0, 1.0, 2.0]).to_string();
        assert!(
            text.contains("stop deflection") && text.contains("strictly increasing"),
            "{text}"
        );
    }
}
