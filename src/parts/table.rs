//! A piecewise-linear function of one variable, extrapolated with its end slopes: the shape of a
//! damper's force–velocity curve and of a stop's force–travel law. The builds that integrate with
//! events hold one piece fixed over a step, so each piece is an affine function of its own and the
//! knots between pieces are where the events are.

/// One affine piece: value `f0 + slope·(x − x0)`, anchored at a point of the table so that the
/// value at that point is the table's own number, not a difference of large terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// The anchor point's variable.
    pub x0: f64,
    /// The value at the anchor.
    pub f0: f64,
    /// The piece's slope.
    pub slope: f64,
}

impl Piece {
    /// The piece's value at `x`, continued past its ends.
    pub fn value(&self, x: f64) -> f64 {
        self.f0 + self.slope * (x - self.x0)
    }
}

/// Pieces `0..=knots.len()`: piece j holds on \[knots\[j−1\], knots\[j\]), the first from −∞ and the
/// last to +∞. Knots are only where the slope changes, so a straight line has none.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    knots: Vec<f64>,
    pieces: Vec<Piece>,
}

impl Table {
    /// A straight line: no knot, so a linear part costs its builds no event.
    pub fn line(piece: Piece) -> Table {
        Table {
            knots: Vec::new(),
            pieces: vec![piece],
        }
    }

    /// Through the points (x strictly increasing, at least two), continued past the first and the
    /// last with the slope of the first and the last segment. The caller validates the points.
    pub fn through(x: &[f64], f: &[f64]) -> Table {
        let n = x.len();
        let segment = |i: usize| Piece {
            x0: x[i],
            f0: f[i],
            slope: (f[i + 1] - f[i]) / (x[i + 1] - x[i]),
        };
        Table::from_pieces((0..n - 1).map(|i| (x[i], segment(i))))
    }

    /// `start` then the pieces that begin at each given x; consecutive pieces of equal slope are
    /// merged, so their common point is no knot.
    pub fn from_pieces(pieces: impl IntoIterator<Item = (f64, Piece)>) -> Table {
        let mut table = Table {
            knots: Vec::new(),
            pieces: Vec::new(),
        };
        for (start, piece) in pieces {
            match table.pieces.last() {
                None => table.pieces.push(piece),
                Some(last) if last.slope == piece.slope => {}
                Some(_) => {
                    table.knots.push(start);
                    table.pieces.push(piece);
                }
            }
        }
        table
    }

    /// The x where the slope changes, increasing.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Which piece holds at x (a knot belongs to the piece on its right).
    /// The index of the piece that holds at `x`.
    pub fn piece_at(&self, x: f64) -> usize {
        self.knots.partition_point(|&k| k <= x)
    }

    /// Piece `j`.
    pub fn piece(&self, j: usize) -> &Piece {
        &self.pieces[j]
    }

    /// The function's value at `x`.
    pub fn value(&self, x: f64) -> f64 {
        self.pieces[self.piece_at(x)].value(x)
    }

    /// The knots bounding piece j: below (None for the first piece) and above (None for the last).
    pub fn bounds(&self, j: usize) -> (Option<f64>, Option<f64>) {
        let below = j.checked_sub(1).map(|i| self.knots[i]);
        (below, self.knots.get(j).copied())
    }

    /// Every value multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Table {
        Table {
            knots: self.knots.clone(),
            pieces: self
                .pieces
                .iter()
                .map(|p| Piece {
                    x0: p.x0,
                    f0: p.f0 * k,
                    slope: p.slope * k,
                })
                .collect(),
        }
    }

    /// The derivative at x; at a knot, the mean of the slopes on either side.
    pub fn slope_at(&self, x: f64) -> f64 {
        let j = self.piece_at(x);
        match self.bounds(j).0 {
            Some(k) if k == x => 0.5 * (self.pieces[j - 1].slope + self.pieces[j].slope),
            _ => self.pieces[j].slope,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_extrapolates_with_the_end_slopes_and_drops_straight_knots() {
        // Slopes 1, 1, 3: the middle point is no knot.
        let t = Table::through(&[-1.0, 0.0, 1.0, 2.0], &[-1.0, 0.0, 1.0, 4.0]);
        assert_eq!(t.knots(), &[1.0]);
        assert_eq!(t.value(-3.0), -3.0);
        assert_eq!(t.value(0.5), 0.5);
        assert_eq!(t.value(1.5), 2.5);
        assert_eq!(t.value(4.0), 10.0);
        assert_eq!(t.piece_at(1.0), 1);
        assert_eq!(t.bounds(0), (None, Some(1.0)));
        assert_eq!(t.bounds(1), (Some(1.0), None));
        assert_eq!(t.slope_at(1.0), 2.0);
        assert_eq!(t.slope_at(0.9), 1.0);
    }
}
