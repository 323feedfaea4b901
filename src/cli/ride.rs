//! `twincar ride`: the RIDE indices and IRI per reporting interval along a measured lane, for one
//! or several vehicle/speed pairs, streamed so that a road of any length runs in bounded memory.

use super::columns::ColumnArgs;
use super::Outcome;
use crate::error::InputError;
use crate::indices::ride::stream::{Columns, CsvRows, Row, Uniform};
use crate::indices::ride::{self, check, runs, Pair, RideRow, Settings, Source};
use crate::report::plot::{line_chart, Axes, Series};
use crate::road::filter::Filter;
use crate::road::spec::{profile_of, Format};
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use anyhow::bail;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The builds a stretch can be checked against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CheckBuild {
    Multibody,
}

#[derive(clap::Args)]
pub struct Args {
    /// Measured lane: CSV with `distance,left,right` or `distance,elevation`, or the columns
    /// --distance/--left/--right name (streamed), or any format `twincar road` reads (ERD, whitespace columns, a road file), loaded into memory.
    profile: PathBuf,
    #[command(flatten)]
    columns: ColumnArgs,
    /// Vehicle file (TOML); with --speed, the one pair of the run.
    #[arg(long, requires = "speed", conflicts_with = "runs")]
    vehicle: Option<PathBuf>,
    /// Vehicle speed with its unit, e.g. `80 km/h` or `22.2 m/s`.
    #[arg(long, value_parser = parse_speed, requires = "vehicle")]
    speed: Option<f64>,
    /// Several vehicle/speed pairs from a TOML file (`[[run]]` tables with `vehicle`, `speed`,
    /// optional `label`); one column group per pair.
    #[arg(long)]
    runs: Option<PathBuf>,
    /// Reporting interval along the road, m.
    #[arg(long, default_value_t = 10.0)]
    interval: f64,
    /// Point of the combined vertical acceleration, `X,Y` in vehicle axes from the CG, m.
    #[arg(long, value_parser = parse_point, default_value = "0,0.4")]
    point: [f64; 2],
    /// Slowest rate the car is stepped and the ISO 2631-1 filters run at, Hz: each profile sample
    /// takes the fewest steps that reach it (and exceed the filters' own 200 Hz bound).
    #[arg(long, default_value_t = Settings::default().min_rate)]
    min_rate: f64,
    /// Zero-phase filter applied to both paths first (repeatable, in order): `high-pass:λ[:order]`,
    /// `low-pass:λ[:order]`, `band-pass:λlong:λshort[:order]`, `moving-average:length` (m). The
    /// profile is then held in memory.
    #[arg(long, value_parser = parse_filter)]
    prefilter: Vec<Filter>,
    /// Resample the profile to this spacing, m [default: its first step].
    #[arg(long)]
    spacing: Option<f64>,
    /// Output folder for ride.csv and ride.svg (created if missing).
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// Re-run the stretch [--from, --to) through another build and report the agreement of every
    /// index (written to check.csv).
    #[arg(long, value_enum, requires_all = ["from", "to"])]
    check_with: Option<CheckBuild>,
    /// Start of the checked stretch, m along the profile.
    #[arg(long, requires = "check_with")]
    from: Option<f64>,
    /// End of the checked stretch, m.
    #[arg(long, requires = "check_with")]
    to: Option<f64>,
}

fn parse_point(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let numbers: Option<Vec<f64>> = parts.iter().map(|p| p.parse().ok()).collect();
    match numbers.as_deref() {
        Some(&[x, y]) if x.is_finite() && y.is_finite() => Ok([x, y]),
        _ => Err(format!(
            "`{text}` is not a point: expected `X,Y` in metres, e.g. `0,0.4`"
        )),
    }
}

fn parse_filter(text: &str) -> Result<Filter, String> {
    let mut parts = text.split(':').map(str::trim);
    let kind = parts.next().unwrap_or("");
    let numbers: Vec<f64> = parts
        .map(|p| {
            p.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| format!("`{p}` in `{text}` is not a positive number"))
        })
        .collect::<Result<_, _>>()?;
    let order = |v: Option<&f64>| -> Result<usize, String> {
        match v {
            None => Ok(2),
            Some(&o) if o.fract() == 0.0 && (1.0..=8.0).contains(&o) => Ok(o as usize),
            Some(o) => Err(format!("filter order must be 1 to 8, got {o}")),
        }
    };
    let usage = || {
        format!(
            "`{text}` is not a filter: use high-pass:λ[:order], low-pass:λ[:order], \
             band-pass:λlong:λshort[:order] or moving-average:length"
        )
    };
    match (kind, numbers.len()) {
        ("high-pass", 1 | 2) => Ok(Filter::HighPass {
            wavelength: numbers[0],
            order: order(numbers.get(1))?,
        }),
        ("low-pass", 1 | 2) => Ok(Filter::LowPass {
            wavelength: numbers[0],
            order: order(numbers.get(1))?,
        }),
        ("band-pass", 2 | 3) if numbers[0] > numbers[1] => Ok(Filter::BandPass {
            long: numbers[0],
            short: numbers[1],
            order: order(numbers.get(2))?,
        }),
        ("moving-average", 1) => Ok(Filter::MovingAverage { length: numbers[0] }),
        _ => Err(usage()),
    }
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let pairs = match (&args.runs, &args.vehicle, args.speed) {
        (Some(file), _, _) => runs::load_runs(file)?,
        (None, Some(file), Some(speed)) => {
            let stem = file
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("vehicle");
            vec![Pair::new(stem, Vehicle::load(file)?, speed)]
        }
        _ => bail!("give --vehicle and --speed, or --runs"),
    };
    let settings = Settings {
        interval: args.interval,
        point: args.point,
        min_rate: args.min_rate,
    };
    if let Err(rule) = crate::limits::STEP_RATE.check(settings.min_rate) {
        bail!("--min-rate {rule}");
    }
    if !(settings.interval.is_finite() && settings.interval > 0.0) {
        bail!(
            "--interval must be positive and finite, got {}",
            settings.interval
        );
    }
    if let Some(dx) = args.spacing {
        if !(dx.is_finite() && dx > 0.0) {
            bail!("--spacing must be positive and finite, got {dx}");
        }
    }
    let columns = args.columns.columns(&args.profile)?;
    let source = open_source(
        &args.profile,
        &columns,
        args.spacing,
        &args.prefilter,
        args.check_with.is_some(),
    )?;
    let checked = match (args.check_with, args.from, args.to) {
        (Some(CheckBuild::Multibody), Some(from), Some(to)) => {
            let Source::Rows(rows) = &source else {
                unreachable!("a checked run holds its profile in memory")
            };
            Some(check::Stretch::new(rows, from, to).map_err(|e| about(&args.profile, e))?)
        }
        _ => None,
    };
    write_outputs(&args, source, &pairs, &settings, checked)
}

/// The profile as rows: a two-path or one-path CSV streamed from disk; anything else, or a
/// profile to pre-filter or check (`in_memory`), loaded whole.
fn open_source(
    path: &Path,
    columns: &Columns,
    spacing: Option<f64>,
    prefilter: &[Filter],
    in_memory: bool,
) -> anyhow::Result<Source> {
    let in_memory = in_memory || !prefilter.is_empty() || Format::of(path) != Format::Csv;
    if !in_memory {
        return Ok(Source::Csv(CsvRows::open(path, columns)?));
    }
    let mut rows = if Format::of(path) == Format::Csv {
        let mut csv = CsvRows::open(path, columns)?;
        let mut rows = Vec::new();
        while let Some(row) = csv.next_row()? {
            rows.push(row);
        }
        rows
    } else {
        let p = profile_of(path, None)?;
        (0..p.len())
            .map(|i| Row {
                distance: p.distance[i],
                left: p.left[i],
                right: p.right[i],
            })
            .collect()
    };
    if rows.len() < 2 {
        bail!("{}: the profile needs at least two rows", path.display());
    }
    let dx = spacing.unwrap_or(rows[1].distance - rows[0].distance);
    let mut uniform = Uniform::new(dx);
    let mut grid = Vec::with_capacity(rows.len());
    for row in rows.drain(..) {
        uniform.push(row, &mut grid);
    }
    for filter in prefilter {
        let distance: Vec<f64> = grid.iter().map(|r| r.distance).collect();
        for side in 0..2 {
            let z: Vec<f64> = grid
                .iter()
                .map(|r| if side == 0 { r.left } else { r.right })
                .collect();
            let filtered = filter
                .apply(&distance, &z, dx)
                .map_err(|rule| anyhow::anyhow!("{}: --prefilter: {rule}", path.display()))?;
            for (r, v) in grid.iter_mut().zip(filtered) {
                if side == 0 {
                    r.left = v;
                } else {
                    r.right = v;
                }
            }
        }
    }
    Ok(Source::Rows(grid))
}

/// An error of the run, naming the profile unless it already names its file (a refused row of a
/// profile is an [`InputError`], which does).
fn about(profile: &Path, e: anyhow::Error) -> anyhow::Error {
    if e.chain().any(|c| c.is::<InputError>()) {
        e
    } else {
        e.context(profile.display().to_string())
    }
}

fn write_outputs(
    args: &Args,
    source: Source,
    pairs: &[Pair],
    settings: &Settings,
    checked: Option<check::Stretch>,
) -> anyhow::Result<Outcome> {
    let target = args.out.join("ride.csv");
    let (check_csv, svg_path) = (args.out.join("check.csv"), args.out.join("ride.svg"));
    let mut targets = vec![target.clone(), svg_path.clone()];
    if checked.is_some() {
        targets.push(check_csv.clone());
    }
    // Every file is staged, and put in place together once all are complete; a failed run leaves
    // nothing, not even the folder made for it.
    let out = crate::io::Output::files(&targets)?;
    let mut writer = out.create(&target)?;
    writeln!(writer, "{}", ride::csv_header(pairs).join(","))?;
    let bar = super::progress::bar(
        source.total(),
        "{bar:40} {percent:>3}% {elapsed_precise} eta {eta}",
    );
    let mut plot = PlotData::new(pairs.len());
    let spacing = args.spacing;
    let summary = ride::run(
        source,
        spacing,
        pairs,
        settings,
        |row: &RideRow| {
            writeln!(writer, "{}", ride::csv_record(row).join(","))?;
            plot.push(row);
            Ok(())
        },
        &|position| bar.set_position(position),
    )
    .map_err(|e| about(&args.profile, e))?;
    bar.finish_and_clear();
    writer.flush()?;
    drop(writer);
    // Everything that can fail runs before the first file is put in place.
    let svg = plot.chart(pairs)?;
    // The check informs; no tolerance decides it, since how far a linear model may be from the
    // multibody car depends on the road's amplitude and the user's purpose.
    let report = match &checked {
        Some(stretch) => Some(check::run(stretch, pairs, settings)?),
        None => None,
    };
    if let Some(report) = &report {
        print!("{}", report.table());
        out.write(&check_csv, |f| Ok(report.write_csv(f)?))?;
    }
    out.write(&svg_path, |f| f.write_all(svg.as_bytes()))?;
    out.commit()?;
    eprintln!(
        "{}: {} intervals over {:.1} m to {}",
        args.profile.display(),
        summary.intervals,
        summary.last_distance - summary.first_distance,
        target.display()
    );
    Ok(Outcome::Success)
}

/// Points kept for the plot: one per interval until there are [`PLOT_POINTS`], then adjacent
/// points merged in pairs, keeping the larger value, so a road of any length draws in bounded
/// memory and its worst stretches stay visible.
const PLOT_POINTS: usize = 2000;

struct PlotData {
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
    fn new(pairs: usize) -> PlotData {
        PlotData {
            x: Vec::new(),
            y: vec![Vec::new(); 2 * pairs + 1],
            stride: 1,
            gathered: 0,
        }
    }

    fn values(row: &RideRow) -> Vec<f64> {
        let wrms = |p: &Option<ride::RideInterval>, s: usize| {
            p.map_or(f64::NAN, |i| i.values[s * ride::STATISTICS.len() + 2])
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

    fn push(&mut self, row: &RideRow) {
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

    fn chart(&self, pairs: &[Pair]) -> anyhow::Result<String> {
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
                    format!("heave_acc_wrms{} (m/s²)", suffix(p)),
                    format!("combined_acc_wrms{} (m/s²)", suffix(p)),
                ]
            })
            .collect();
        labels.push("iri_mean (m/km)".to_string());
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
        let axes = Axes {
            title: &title,
            x_label: "interval start (m)",
            y_label: "ISO 2631-1 weighted RMS (m/s²); IRI (m/km)",
            log_x: false,
            log_y: false,
        };
        Ok(line_chart(&axes, &series)?)
    }
}
