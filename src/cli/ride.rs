//! `twincar ride`: the RIDE indices and IRI per reporting interval along a measured lane, for one
//! or several vehicle/speed pairs, streamed so that a road of any length runs in bounded memory.

use super::columns::ColumnArgs;
use super::Outcome;
use crate::indices::ride::{self, check, check_spacing, runs, Pair, RideRow, Settings, Source};
use crate::road::filter::Filter;
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use anyhow::bail;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The builds a stretch can be checked against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum CheckBuild {
    Multibody,
}

#[derive(clap::Args)]
pub(crate) struct Args {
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
    #[arg(long)]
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

fn parse_point(text: &str) -> anyhow::Result<[f64; 2]> {
    super::point::parse_point(text, "0,0.4")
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
    settings.check()?;
    check_spacing(args.spacing)?;
    let columns = args.columns.columns(&args.profile)?;
    let source = Source::open(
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

/// An error of the run, naming the profile unless it already names its file (a refused row of a
/// profile is an [`crate::error::InputError`], which does).
fn about(profile: &Path, e: ride::RideError) -> anyhow::Error {
    if e.names_file() {
        e.into()
    } else {
        anyhow::Error::new(e).context(profile.display().to_string())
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
    let mut plot = ride::plot::PlotData::new(pairs.len());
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
