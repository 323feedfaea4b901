//! SVG line charts returned as strings, so HTML reports can inline them.
//!
//! Text: plotters is built without a font backend (no `ttf`, no `ab_glyph`), so it uses its
//! built-in estimator for label extents and the SVG backend writes every label as a `<text>`
//! element with a generic `font-family`; the browser renders it with its own fonts. No font file
//! is needed, and the only cost is that label boxes are laid out from an estimated glyph width.

use crate::compare::{format_value, Aligned, Signal};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::cmp::Ordering;

/// One line of a chart: `y[i]` at `x[i]`.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Name in the legend.
    pub label: &'a str,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates, one per abscissa.
    pub y: &'a [f64],
}

impl<'a> Series<'a> {
    fn signal(&self) -> Signal<'a> {
        Signal {
            time: self.x,
            values: self.y,
        }
    }
}

/// A chart's title, axis labels (with units) and scales.
#[derive(Debug, Clone, Copy)]
pub struct Axes<'a> {
    /// Shown above the chart.
    pub title: &'a str,
    /// Label of the x axis.
    pub x_label: &'a str,
    /// Label of the y axis.
    pub y_label: &'a str,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
}

/// Why a chart could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// No series given.
    #[error("no series to plot")]
    NoSeries,
    /// A series whose x and y differ in length.
    #[error("series {label}: {x} x values but {y} y values")]
    LengthMismatch {
        /// The series' label.
        label: String,
        /// Number of x values.
        x: usize,
        /// Number of y values.
        y: usize,
    },
    /// A series with no finite point (or none positive on a log axis).
    #[error("series {label}: no point with finite coordinates{}", if *.log { " (positive on the log axes)" } else { "" })]
    NoFiniteData {
        /// The series' label.
        label: String,
        /// Whether a log axis was asked for.
        log: bool,
    },
    /// A series whose x does not increase, so it cannot be differenced.
    #[error("series {label}: x must be strictly increasing to take differences")]
    UnsortedX {
        /// The series' label.
        label: String,
    },
    /// Two series with no common x span to difference over.
    #[error("series {reference} and {candidate} share no span to take differences over")]
    NoOverlap {
        /// The reference series' label.
        reference: String,
        /// The candidate series' label.
        candidate: String,
    },
    /// The plotting backend failed (its message).
    #[error("drawing failed: {0}")]
    Drawing(String),
}

const WIDTH: u32 = 900;
const HEIGHT: u32 = 420;
const DIFF_HEIGHT: u32 = 220;
/// The legend below a chart: entries a row, and a row's height in pixels.
const LEGEND_PER_ROW: usize = 2;
const LEGEND_ROW: u32 = 18;
/// Tableau 10: distinguishable, and the first two (reference blue, candidate red) also in print.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];
/// Series of more than two points per column are reduced to a per-column min/max envelope, one
/// column per pixel of the plotting area (the chart's width less the y label area and margins):
/// a browser draws no finer, and a 44 s trace at 1 kHz put 2 600 points in every path (report.html
/// of the swept sine 1.8 MB; 0.8 MB with the envelope at pixel width).
const ENVELOPE_COLUMNS: usize = (WIDTH - 78 - 2 * 12) as usize;

fn drawing_error<E: std::error::Error>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}

/// A series as runs of drawable points: non-finite points, and non-positive ones on a log axis,
/// break the line rather than being joined over.
struct Runs {
    label: String,
    runs: Vec<Vec<(f64, f64)>>,
}

fn runs(series: &Series, log_x: bool, log_y: bool) -> Result<Runs, PlotError> {
    if series.x.len() != series.y.len() {
        return Err(PlotError::LengthMismatch {
            label: series.label.to_string(),
            x: series.x.len(),
            y: series.y.len(),
        });
    }
    let drawable = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for (&x, &y) in series.x.iter().zip(series.y) {
        if drawable(x, log_x) && drawable(y, log_y) {
            current.push((x, y));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    if runs.is_empty() {
        return Err(PlotError::NoFiniteData {
            label: series.label.to_string(),
            log: log_x || log_y,
        });
    }
    Ok(Runs {
        label: series.label.to_string(),
        runs,
    })
}

/// Keeps, per x column, the lowest and highest point in their order, so that the drawn envelope
/// and every peak survive.
fn envelope(points: Vec<(f64, f64)>, x_range: (f64, f64), log_x: bool) -> Vec<(f64, f64)> {
    if points.len() <= 2 * ENVELOPE_COLUMNS {
        return points;
    }
    let (x, y): (Vec<f64>, Vec<f64>) = points.into_iter().unzip();
    let (x, ys) = decimate(&x, &[&y], ENVELOPE_COLUMNS, x_range, log_x);
    x.into_iter().zip(ys.into_iter().flatten()).collect()
}

/// The one display decimation (the SVG charts' and the report pages' interactive plots'): the
/// samples `x` (increasing) of several series `ys` on it, cut into `columns` equal columns of
/// `x_range` (of ln x when `log_x`), keep per column two abscissae, its first and last sample's,
/// and for each series its lowest and highest value there, in the order they occur. Every peak
/// of every series keeps its value exactly and moves by less than a column; a column of one or
/// two samples keeps them as they are. Non-finite values are passed over (a column of only
/// those keeps NaN, a gap).
pub(crate) fn decimate(
    x: &[f64],
    ys: &[&[f64]],
    columns: usize,
    x_range: (f64, f64),
    log_x: bool,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let to_axis = |x: f64| if log_x { x.ln() } else { x };
    let (lo, hi) = (to_axis(x_range.0), to_axis(x_range.1));
    let column = |x: f64| {
        let c = ((to_axis(x) - lo) / (hi - lo) * columns as f64).max(0.0) as usize;
        c.min(columns - 1)
    };
    let mut out_x = Vec::with_capacity(2 * columns);
    let mut out_ys: Vec<Vec<f64>> = ys.iter().map(|_| Vec::with_capacity(2 * columns)).collect();
    let mut start = 0;
    while start < x.len() {
        let col = column(x[start]);
        let mut end = start + 1;
        while end < x.len() && column(x[end]) == col {
            end += 1;
        }
        if end - start <= 2 {
            out_x.extend_from_slice(&x[start..end]);
            for (out, y) in out_ys.iter_mut().zip(ys) {
                out.extend_from_slice(&y[start..end]);
            }
        } else {
            out_x.extend([x[start], x[end - 1]]);
            for (out, y) in out_ys.iter_mut().zip(ys) {
                let finite = || (start..end).filter(|&i| y[i].is_finite());
                let by_value = |a: &usize, b: &usize| y[*a].total_cmp(&y[*b]);
                match (finite().min_by(by_value), finite().max_by(by_value)) {
                    (Some(low), Some(high)) => {
                        let (a, b) = if low <= high {
                            (low, high)
                        } else {
                            (high, low)
                        };
                        out.extend([y[a], y[b]]);
                    }
                    _ => out.extend([f64::NAN, f64::NAN]),
                }
            }
        }
        start = end;
    }
    (out_x, out_ys)
}

/// Bounds of all points, widened when flat and padded 5 % on linear axes (log axes by the same
/// fraction of a decade count).
fn bounds(all: &[Runs], pick: impl Fn(&(f64, f64)) -> f64, log: bool) -> (f64, f64) {
    let (lo, hi) = all
        .iter()
        .flat_map(|r| r.runs.iter().flatten())
        .map(pick)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.05).max(0.1);
        (10f64.powf(l - pad), 10f64.powf(h + pad))
    } else {
        let span = hi - lo;
        let pad = if span > 0.0 {
            span * 0.05
        } else {
            lo.abs().max(1.0) * 0.05
        };
        (lo - pad, hi + pad)
    }
}

/// Tick labels of one axis: on a linear axis one notation for the whole axis, fixed-point when
/// its largest magnitude lies in [1e-3, 1e5) (with enough decimals for three significant digits
/// there) and scientific otherwise; values within 1e-9 of the span from zero print as 0, since they are the
/// rounding of a tick meant to be zero.
fn tick_format(bounds: (f64, f64), log: bool) -> impl Fn(&f64) -> String {
    let largest = bounds.0.abs().max(bounds.1.abs());
    let zero = if log {
        0.0
    } else {
        1e-9 * (bounds.1 - bounds.0)
    };
    let fixed = !log && (1e-3..1e5).contains(&largest);
    let decimals = (2.0 - largest.log10().floor()).max(0.0) as usize + 1;
    move |&v: &f64| {
        if v.abs() <= zero {
            return "0".into();
        }
        if fixed {
            let s = format!("{v:.decimals$}");
            return s.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        // Log axes tick at 1, 2, 5 × 10ⁿ: plain numbers read best in the usual range.
        if log && (1e-3..1e5).contains(&v.abs()) {
            return format_value(v);
        }
        // Three significant digits, trailing zeros of the mantissa dropped.
        let rounded: f64 = format!("{v:.2e}").parse().unwrap_or(v);
        format!("{rounded:e}")
    }
}

/// Draws `all` into one chart on `area` with the given coordinate specs.
fn panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    x_spec: X,
    y_spec: Y,
    bounds: [(f64, f64); 2],
    all: &[Runs],
    colours: &[RGBColor],
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let labelled: Vec<(&str, RGBColor)> = all
        .iter()
        .zip(colours.iter().cycle())
        .filter(|(s, _)| !s.label.is_empty())
        .map(|(s, c)| (s.label.as_str(), *c))
        .collect();
    // The legend sits below the chart, never on the data: two entries a row.
    let rows = labelled.len().div_ceil(LEGEND_PER_ROW) as u32;
    let height = area.dim_in_pixel().1;
    let (area, legend_area) = area.split_vertically(height - rows * LEGEND_ROW);
    let mut builder = ChartBuilder::on(&area);
    builder
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(78);
    if !axes.title.is_empty() {
        builder.caption(axes.title, ("sans-serif", 18));
    }
    let mut chart = builder
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(drawing_error)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .x_label_formatter(&tick_format(bounds[0], axes.log_x))
        .y_label_formatter(&tick_format(bounds[1], axes.log_y))
        // Grid lines at the ticks only, none between them: the grid still reads, and a report of
        // 18 channels carries about a thousand fewer <line> elements (70 kB).
        .max_light_lines(0)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(drawing_error)?;
    for (series, colour) in all.iter().zip(colours.iter().cycle()) {
        let style = ShapeStyle::from(colour).stroke_width(1);
        let paths = series
            .runs
            .iter()
            .map(|run| PathElement::new(run.clone(), style));
        chart.draw_series(paths).map_err(drawing_error)?;
    }
    let column = (area.dim_in_pixel().0 as i32 - 90) / LEGEND_PER_ROW as i32;
    for (k, (label, colour)) in labelled.iter().enumerate() {
        let x = 90 + column * (k % LEGEND_PER_ROW) as i32;
        let y = (LEGEND_ROW as usize * (k / LEGEND_PER_ROW)) as i32 + LEGEND_ROW as i32 / 2;
        legend_area
            .draw(&PathElement::new(
                vec![(x, y), (x + 24, y)],
                colour.stroke_width(2),
            ))
            .map_err(drawing_error)?;
        legend_area
            .draw(&Text::new(
                label.to_string(),
                (x + 30, y - 7),
                ("sans-serif", 13),
            ))
            .map_err(drawing_error)?;
    }
    Ok(())
}

/// Picks linear or log coordinates for each axis and draws the panel.
fn panel_scaled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    x: (f64, f64),
    y: (f64, f64),
    all: &[Runs],
    colours: &[RGBColor],
) -> Result<(), PlotError> {
    let lin = |r: (f64, f64)| -> RangedCoordf64 { (r.0..r.1).into() };
    match (axes.log_x, axes.log_y) {
        (false, false) => panel(area, axes, lin(x), lin(y), [x, y], all, colours),
        (true, false) => panel(
            area,
            axes,
            (x.0..x.1).log_scale(),
            lin(y),
            [x, y],
            all,
            colours,
        ),
        (false, true) => panel(
            area,
            axes,
            lin(x),
            (y.0..y.1).log_scale(),
            [x, y],
            all,
            colours,
        ),
        (true, true) => panel(
            area,
            axes,
            (x.0..x.1).log_scale(),
            (y.0..y.1).log_scale(),
            [x, y],
            all,
            colours,
        ),
    }
}

fn prepare(
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<(Vec<Runs>, (f64, f64)), PlotError> {
    if series.is_empty() {
        return Err(PlotError::NoSeries);
    }
    let mut all = series
        .iter()
        .map(|s| runs(s, log_x, log_y))
        .collect::<Result<Vec<_>, _>>()?;
    let x = bounds(&all, |p| p.0, log_x);
    for s in &mut all {
        s.runs = std::mem::take(&mut s.runs)
            .into_iter()
            .map(|run| envelope(run, x, log_x))
            .collect();
    }
    Ok((all, x))
}

/// A chart of one or more series on shared axes, as an SVG document.
pub fn line_chart(axes: &Axes, series: &[Series]) -> Result<String, PlotError> {
    line_chart_with_guides(axes, series, 0)
}

/// [`line_chart`] whose last `guides` series are reference lines (class boundaries), drawn in
/// greys from light to dark so that no guide takes a data series' colour.
pub fn line_chart_with_guides(
    axes: &Axes,
    series: &[Series],
    guides: usize,
) -> Result<String, PlotError> {
    let (all, x) = prepare(series, axes.log_x, axes.log_y)?;
    let y = bounds(&all, |p| p.1, axes.log_y);
    let data = series.len().saturating_sub(guides);
    let colours: Vec<RGBColor> = (0..series.len())
        .map(|k| {
            if k < data {
                COLOURS[k % COLOURS.len()]
            } else {
                // k ≥ data, so guides ≥ 1 here.
                let grey = (200 - 120 * (k - data) / (guides - 1).max(1)) as u8;
                RGBColor(grey, grey, grey)
            }
        })
        .collect();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        panel_scaled(&root, axes, x, y, &all, &colours)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(svg)
}

/// Charts stacked as one SVG document on one x axis, one panel per y unit (a chart never mixes
/// units on one axis): each panel's series on its own y scale, the x range the union of all.
pub fn stacked(panels: &[(Axes, &[Series])]) -> Result<String, PlotError> {
    let prepared = panels
        .iter()
        .map(|(axes, series)| prepare(series, axes.log_x, axes.log_y))
        .collect::<Result<Vec<_>, _>>()?;
    let x = prepared
        .iter()
        .map(|(_, x)| *x)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
        .ok_or(PlotError::NoSeries)?;
    let mut svg = String::new();
    {
        let height = HEIGHT * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        let areas = root.split_evenly((panels.len(), 1));
        // The colours run on across the panels: no two quantities of one document share one.
        let mut colours = COLOURS.iter().copied().cycle();
        for ((area, (axes, _)), (all, _)) in areas.iter().zip(panels).zip(&prepared) {
            let y = bounds(all, |p| p.1, axes.log_y);
            let own: Vec<RGBColor> = colours.by_ref().take(all.len()).collect();
            panel_scaled(area, axes, x, y, all, &own)?;
        }
        root.present().map_err(drawing_error)?;
    }
    Ok(svg)
}

/// Two panels as one SVG document: both builds overlaid, and below it candidate − reference on
/// the reference grid (the candidate linearly interpolated, over the span both cover). The lower
/// panel shares the upper one's x axis and is always linear in y, since a difference changes
/// sign.
pub fn overlay_with_difference(
    axes: &Axes,
    reference: Series,
    candidate: Series,
) -> Result<String, PlotError> {
    let (all, x) = prepare(&[reference, candidate], axes.log_x, axes.log_y)?;
    let y = bounds(&all, |p| p.1, axes.log_y);
    let (rs, cs) = (&reference, &candidate);
    for s in [rs, cs] {
        if s.x
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(Ordering::Greater))
        {
            return Err(PlotError::UnsortedX {
                label: s.label.to_string(),
            });
        }
    }
    let Some(aligned) = Aligned::of(rs.signal(), cs.signal()) else {
        return Err(PlotError::NoOverlap {
            reference: rs.label.to_string(),
            candidate: cs.label.to_string(),
        });
    };
    let (grid, diff) = (aligned.grid, aligned.difference());
    // The difference is in the channel's unit: the y label's bracket, when it has one.
    let unit = axes
        .y_label
        .rfind(" [")
        .filter(|_| axes.y_label.ends_with(']'))
        .map_or("", |i| &axes.y_label[i..]);
    let diff_label = format!("{} − {}{unit}", cs.label, rs.label);
    let diff_series = Series {
        label: "",
        x: grid,
        y: &diff,
    };
    let (diff_runs, _) = prepare(std::slice::from_ref(&diff_series), axes.log_x, false)?;
    let dy = bounds(&diff_runs, |p| p.1, false);
    let diff_axes = Axes {
        title: "",
        x_label: axes.x_label,
        y_label: &diff_label,
        log_x: axes.log_x,
        log_y: false,
    };
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT + DIFF_HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        let (upper, lower) = root.split_vertically(HEIGHT);
        panel_scaled(&upper, axes, x, y, &all, &COLOURS)?;
        panel_scaled(
            &lower,
            &diff_axes,
            x,
            dy,
            &diff_runs,
            &[RGBColor(90, 90, 90)],
        )?;
        root.present().map_err(drawing_error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_every_extreme_and_bounds_the_point_count() {
        // 200 000 samples of a 50 Hz sine with one spike: the envelope keeps at most two points
        // per column, the lowest and highest, so the spike and the ±1 peaks stay.
        let n = 200_000;
        let mut points: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let x = i as f64 * 1e-4;
                (x, (2.0 * std::f64::consts::PI * 50.0 * x).sin())
            })
            .collect();
        points[123_457].1 = 7.5;
        let x_range = (0.0, points[n - 1].0);
        let kept = envelope(points, x_range, false);
        assert!(kept.len() <= 2 * ENVELOPE_COLUMNS);
        assert!(kept.iter().any(|p| p.1 == 7.5));
        let low = kept.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert!(low < -0.9999);
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
