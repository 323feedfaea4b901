//! The chart of `ride.svg`: the weighted RMS of heave and combined acceleration of every pair and
//! the mean IRI per interval, in bounded memory whatever the road's length.

use super::{Pair, RideInterval, RideRow, STATISTICS};
use crate::report::plot::{stacked, Axes, PlotError, Series};

/// Points kept for the plot: one per interval until there are [`PLOT_POINTS`], then adjacent
/// points merged in pairs, keeping the larger value, so a road of any length draws in bounded
/// memory and its worst stretches stay visible.
const PLOT_POINTS: usize = 2000;

pub(crate) struct PlotData {
    /// Interval start of each point.
    x: Vec<f64>,
    /// Per pair: heave and combined weighted RMS; then the mean IRI.
    y: Vec<Vec<f64>>,
    /// Intervals merged into one point.
    stride: usize,
    /// Intervals gathered into the current point.
    gathered: usize,
}

impl PlotData {
    pub fn new(pairs: usize) -> PlotData {
        PlotData {
            x: Vec::new(),
            y: vec![Vec::new(); 2 * pairs + 1],
            stride: 1,
            gathered: 0,
        }
    }

    fn values(row: &RideRow) -> Vec<f64> {
        let wrms = |p: &Option<RideInterval>, s: usize| {
            p.map_or(f64::NAN, |i| i.values[s * STATISTICS.len() + 2])
        };
        let mut v: Vec<f64> = row
            .pairs
            .iter()
            .flat_map(|p| [wrms(p, 0), wrms(p, 3)])
            .collect();
        v.push(match row.iri {
            [Some(l), Some(r)] => 0.5 * (l + r),
            _ => f64::NAN,
        });
        v
    }

    /// Adds the row of one interval.
    pub fn push(&mut self, row: &RideRow) {
        let values = PlotData::values(row);
        if self.gathered == 0 {
            self.x.push(row.start);
            for (y, v) in self.y.iter_mut().zip(values) {
                y.push(v);
            }
        } else {
            for (y, v) in self.y.iter_mut().zip(values) {
                let last = y.last_mut().expect("a point is open");
                *last = last.max(v);
            }
        }
        self.gathered += 1;
        if self.gathered == self.stride {
            self.gathered = 0;
            if self.x.len() == 2 * PLOT_POINTS {
                self.halve();
            }
        }
    }

    fn halve(&mut self) {
        let merge = |v: &Vec<f64>, keep: fn(f64, f64) -> f64| -> Vec<f64> {
            v.chunks(2)
                .map(|c| c.iter().copied().reduce(keep).unwrap_or(f64::NAN))
                .collect()
        };
        self.x = merge(&self.x, f64::min);
        self.y = self.y.iter().map(|y| merge(y, f64::max)).collect();
        self.stride *= 2;
    }

    /// The SVG chart of the points: per pair heave and combined weighted RMS, and the mean IRI.
    pub(crate) fn chart(&self, pairs: &[Pair]) -> Result<String, PlotError> {
        let suffix = |p: &Pair| {
            if pairs.len() > 1 {
                format!("@{}", p.label)
            } else {
                String::new()
            }
        };
        let mut labels: Vec<String> = pairs
            .iter()
            .flat_map(|p| {
                [
                    format!("heave_acc_wrms{} [m/s²]", suffix(p)),
                    format!("combined_acc_wrms{} [m/s²]", suffix(p)),
                ]
            })
            .collect();
        labels.push("iri_mean [m/km]".to_string());
        let series: Vec<Series> = labels
            .iter()
            .zip(&self.y)
            .map(|(label, y)| Series {
                label,
                x: &self.x,
                y,
            })
            .collect();
        let title = if self.stride > 1 {
            format!(
                "Ride indices per interval (each point the largest of {} intervals)",
                self.stride
            )
        } else {
            "Ride indices per interval".to_string()
        };
        let (wrms, iri) = series.split_at(series.len() - 1);
        stacked(&[
            (
                Axes {
                    title: &title,
                    x_label: "interval start [m]",
                    y_label: "ISO 2631-1 weighted RMS [m/s²]",
                    log_x: false,
                    log_y: false,
                },
                wrms,
            ),
            (
                Axes {
                    title: "",
                    x_label: "interval start [m]",
                    y_label: "IRI [m/km]",
                    log_x: false,
                    log_y: false,
                },
                iri,
            ),
        ])
    }
}
