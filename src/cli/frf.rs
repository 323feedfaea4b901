//! `twincar frf`: frequency responses of a vehicle's linear model, as CSV and SVG plots.

use crate::frf::{log_spaced, Frf, INPUTS, OUTPUTS};
use crate::report::plot::{line_chart, Axes, Series};
use crate::vehicle::Vehicle;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Frequency grid: 0.1–30 Hz, log-spaced, 60 points a decade.
const LOW_HZ: f64 = 0.1;
const HIGH_HZ: f64 = 30.0;
const POINTS: usize = 150;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    /// Directory for frf.csv and the plots frf_<output>_magnitude.svg, frf_<output>_phase.svg
    /// (created if missing; those files in it are replaced, nothing else is touched). Without it,
    /// frf.csv goes to standard output and no plot is drawn.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Point of the body whose vertical acceleration `point_acc` is, `X,Y` in metres from the CG
    /// (x forward, y left).
    #[arg(long, value_parser = parse_point, default_value = "0,0")]
    point: (f64, f64),
}

fn parse_point(text: &str) -> anyhow::Result<(f64, f64)> {
    super::point::parse_point(text, "1.2,-0.4").map(|[x, y]| (x, y))
}

pub fn run(args: Args) -> anyhow::Result<super::Outcome> {
    let vehicle = Vehicle::load(&args.vehicle)?;
    let frf = Frf::compute(&vehicle, args.point, &log_spaced(LOW_HZ, HIGH_HZ, POINTS));
    // A model the solver cannot invert (e.g. masses or stiffnesses of 1e300) gives NaN or
    // infinite responses: refused before anything is written.
    if frf
        .values
        .iter()
        .flatten()
        .flatten()
        .any(|h| !(h.re.is_finite() && h.im.is_finite()))
    {
        anyhow::bail!(
            "{}: the linear model has no finite frequency response (its matrices overflow or are \
             singular); check the magnitudes of the masses, stiffnesses and dampings",
            args.vehicle.display()
        );
    }
    let Some(dir) = &args.out else {
        frf.write_csv(std::io::stdout().lock())?;
        return Ok(super::Outcome::Success);
    };
    let csv = dir.join("frf.csv");
    let charts = charts(&frf, dir)?;
    let mut targets = vec![csv.clone()];
    targets.extend(charts.iter().map(|(path, _)| path.clone()));
    let out = crate::io::Output::files(&targets)?;
    out.write(&csv, |file| Ok(frf.write_csv(file)?))?;
    for (path, svg) in &charts {
        out.write(path, |file| std::io::Write::write_all(file, svg.as_bytes()))?;
    }
    out.commit()?;
    println!(
        "{}: {} frequencies from {LOW_HZ} to {HIGH_HZ} Hz, and {} plots beside it",
        csv.display(),
        frf.frequency_hz.len(),
        charts.len()
    );
    Ok(super::Outcome::Success)
}

/// One chart per output and quantity, a curve per single-wheel input: those never vanish, so the
/// log axes stay readable (the axle-pair responses are in the CSV). Each with the path it goes to.
fn charts(frf: &Frf, dir: &Path) -> anyhow::Result<Vec<(PathBuf, String)>> {
    let wheels: Vec<usize> = (0..4).collect();
    let mut out = Vec::new();
    for (o, (output, unit)) in OUTPUTS.iter().enumerate() {
        let magnitudes: Vec<Vec<f64>> = wheels.iter().map(|&i| frf.magnitude(i, o)).collect();
        let phases: Vec<Vec<f64>> = wheels.iter().map(|&i| frf.phase_deg(i, o)).collect();
        let magnitude = format!("|{output}| per road input [{unit}]");
        for (quantity, values, y_label, log_y) in [
            ("magnitude", &magnitudes, magnitude.as_str(), true),
            ("phase", &phases, "phase [deg]", false),
        ] {
            let series: Vec<Series> = wheels
                .iter()
                .map(|&i| Series {
                    label: INPUTS[i].name,
                    x: &frf.frequency_hz,
                    y: &values[i],
                })
                .collect();
            let title = format!("{output} per unit road input at one wheel: {quantity}");
            let axes = Axes {
                title: &title,
                x_label: "frequency [Hz]",
                y_label,
                log_x: true,
                log_y,
            };
            let svg = line_chart(&axes, &series)
                .with_context(|| format!("cannot plot the {quantity} of {output}"))?;
            out.push((dir.join(format!("frf_{output}_{quantity}.svg")), svg));
        }
    }
    Ok(out)
}
