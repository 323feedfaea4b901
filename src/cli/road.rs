//! `twincar road …`: ISO 8608 classification of a profile, sampling a road file to CSV or ERD, and
//! plotting a road's wheel paths.

use super::Outcome;
use crate::road::chart::{psd_chart, wheel_paths_chart};
use crate::road::iso8608::classify;
use crate::road::spec::{profile_of, RoadSpec};
use crate::road::{erd, Profile, Road, Side};
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct RoadArgs {
    #[command(subcommand)]
    command: RoadCommand,
}

#[derive(Subcommand)]
enum RoadCommand {
    /// Displacement PSD (Welch), fitted Gd(n0) and waviness w, and the ISO 8608 class of each path.
    Classify {
        /// A measured file (CSV, ERD, OpenCRG, whitespace columns) or a road file (.toml).
        profile: PathBuf,
        /// Write the PSD with the class bands as SVG.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Resample to this spacing first, m (needed for unevenly spaced files).
        #[arg(long)]
        spacing: Option<f64>,
    },
    /// Sample a road file and write it as CSV (distance,left,right) or ERD, by the extension.
    Generate {
        /// Road file (TOML: bump, sine, swept-sine, iso8608, measured; see docs/roads.md).
        road: PathBuf,
        /// Output file: `.csv` for distance,left,right in metres, `.erd` for an ERD file.
        #[arg(long)]
        out: PathBuf,
        /// Sample spacing, m [default: the finest `spacing` of the road's layers, else 0.05].
        #[arg(long)]
        spacing: Option<f64>,
    },
    /// Plot both wheel paths of a measured file or road file as SVG.
    Show {
        /// A measured file (CSV, ERD, OpenCRG, whitespace columns) or a road file (.toml).
        input: PathBuf,
        /// Output SVG file.
        #[arg(long)]
        out: PathBuf,
        /// Spacing to sample a road file at, m.
        #[arg(long)]
        spacing: Option<f64>,
    },
}

pub fn run(args: RoadArgs) -> anyhow::Result<Outcome> {
    match args.command {
        RoadCommand::Classify {
            profile,
            out,
            spacing,
        } => classify_command(&profile, out.as_deref(), spacing),
        RoadCommand::Generate { road, out, spacing } => generate(&road, &out, spacing),
        RoadCommand::Show {
            input,
            out,
            spacing,
        } => show(&input, &out, spacing),
    }
}

fn check_spacing(spacing: Option<f64>) -> anyhow::Result<()> {
    match spacing {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            bail!("--spacing must be a positive number of metres, got {s}")
        }
        _ => Ok(()),
    }
}

fn classify_command(
    path: &Path,
    out: Option<&Path>,
    spacing: Option<f64>,
) -> anyhow::Result<Outcome> {
    check_spacing(spacing)?;
    let profile = profile_of(path, spacing)?;
    let Some(dx) = profile.uniform_spacing() else {
        bail!(
            "{}: samples are not evenly spaced; give --spacing to resample",
            path.display()
        );
    };
    let sides: &[(Side, &str)] = if profile.left == profile.right {
        &[(Side::Left, "both")]
    } else {
        &[(Side::Left, "left"), (Side::Right, "right")]
    };
    println!(
        "{}: {} samples, spacing {dx} m, length {:.1} m",
        path.display(),
        profile.len(),
        profile.extent().1 - profile.extent().0
    );
    println!("path   Gd(n0) [1e-6 m^3]   w      class   band fitted [cycles/m]");
    let mut fits = Vec::new();
    for &(side, name) in sides {
        let (spectrum, fit) = classify(profile.path(side), dx)
            .map_err(|rule| anyhow::anyhow!("{}: {name} path: {rule}", path.display()))?;
        println!(
            "{name:<6} {:>18.2}   {:>5.2}  {:<7} {:.3}–{:.3} ({} third-octave bands)",
            fit.gd_n0 * 1e6,
            fit.waviness,
            fit.class.letter,
            fit.band.0,
            fit.band.1,
            fit.points
        );
        fits.push((name, spectrum, fit));
    }
    if let Some(out) = out {
        let svg = psd_chart(path, &fits)?;
        crate::io::write_file(out, svg)?;
        println!("{}: the PSD and its fit", out.display());
    }
    Ok(Outcome::Success)
}

fn generate(road_file: &Path, out: &Path, spacing: Option<f64>) -> anyhow::Result<Outcome> {
    check_spacing(spacing)?;
    let spec = RoadSpec::load(road_file)?;
    let spacing = spec.sampling_spacing(spacing);
    let road = spec.build()?;
    let (a, b) = road.extent();
    let profile = Profile::sample(&road, a, b, spacing).map_err(|rule| {
        anyhow::anyhow!(
            "{}: sampled at --spacing, the road's {rule}",
            road_file.display()
        )
    })?;
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let staged = crate::io::Output::file(out)?;
    let path = staged.staged(out);
    match ext.as_deref() {
        Some("csv") => profile.write_csv(&path),
        Some("erd") => erd::write(&profile, spacing, &spec.name, &path),
        _ => bail!(
            "--out {}: the extension must be .csv or .erd",
            out.display()
        ),
    }
    .with_context(|| format!("cannot write {}", out.display()))?;
    staged.commit()?;
    println!(
        "{}: {} samples at {spacing} m from {a} m to {b} m",
        out.display(),
        profile.len()
    );
    Ok(Outcome::Success)
}

fn show(input: &Path, out: &Path, spacing: Option<f64>) -> anyhow::Result<Outcome> {
    check_spacing(spacing)?;
    let profile = profile_of(input, spacing)?;
    let svg = wheel_paths_chart(input, &profile)?;
    crate::io::write_file(out, svg)?;
    println!(
        "{}: both wheel paths, {} samples from {} m to {} m",
        out.display(),
        profile.len(),
        profile.extent().0,
        profile.extent().1
    );
    Ok(Outcome::Success)
}
