//! The charts `twincar road` draws: a profile's displacement PSD with its ISO 8608 fit and the
//! class boundaries, and a profile's wheel paths.

use super::iso8608::{self, Fit};
use super::psd::Spectrum;
use super::Profile;
use crate::report::plot::{line_chart, line_chart_with_guides, Axes, PlotError, Series};
use std::path::Path;

/// The measured PSDs, their fits, and the class boundaries (w = 2) over the ISO band.
pub(crate) fn psd_chart(path: &Path, fits: &[(&str, Spectrum, Fit)]) -> Result<String, PlotError> {
    let band: Vec<f64> = (0..=60)
        .map(|k| iso8608::BAND.0 * (iso8608::BAND.1 / iso8608::BAND.0).powf(k as f64 / 60.0))
        .collect();
    let line = |gd: f64, w: f64| -> Vec<f64> {
        band.iter()
            .map(|n| gd * (n / iso8608::N0).powf(-w))
            .collect()
    };
    let classes = iso8608::classes();
    let boundaries: Vec<(String, Vec<f64>)> = classes
        .windows(2)
        .map(|c| {
            (
                format!("{}/{}", c[0].letter, c[1].letter),
                line(c[0].upper, 2.0),
            )
        })
        .collect();
    let fitted: Vec<(String, Vec<f64>)> = fits
        .iter()
        .map(|(name, _, f)| {
            (
                format!(
                    "{name} fit: {:.1}e-6 m³, w {:.2}, class {}",
                    f.gd_n0 * 1e6,
                    f.waviness,
                    f.class.letter
                ),
                line(f.gd_n0, f.waviness),
            )
        })
        .collect();
    // The measured PSD over the ISO band only: outside it (and at n = 0) it says nothing about
    // the class and would stretch the log axes.
    let mut series: Vec<Series> = fits
        .iter()
        .map(|(name, s, _)| {
            let from = s.frequency.partition_point(|&n| n < iso8608::BAND.0).max(1);
            let to = s
                .frequency
                .partition_point(|&n| n <= iso8608::BAND.1)
                .max(from);
            Series {
                label: name,
                x: &s.frequency[from..to],
                y: &s.psd[from..to],
            }
        })
        .collect();
    series.extend(
        fitted
            .iter()
            .map(|(label, y)| Series { label, x: &band, y }),
    );
    series.extend(
        boundaries
            .iter()
            .map(|(label, y)| Series { label, x: &band, y }),
    );
    let title = format!("Displacement PSD: {}", path.display());
    line_chart_with_guides(
        &Axes {
            title: &title,
            x_label: "spatial frequency n [cycles/m]",
            y_label: "Gd(n) [m³]",
            log_x: true,
            log_y: true,
        },
        &series,
        boundaries.len(),
    )
}

/// Both wheel paths of a profile against distance.
pub(crate) fn wheel_paths_chart(input: &Path, profile: &Profile) -> Result<String, PlotError> {
    let title = format!("Wheel paths: {}", input.display());
    line_chart(
        &Axes {
            title: &title,
            x_label: "distance [m]",
            y_label: "height [m]",
            log_x: false,
            log_y: false,
        },
        &[
            Series {
                label: "left",
                x: &profile.distance,
                y: &profile.left,
            },
            Series {
                label: "right",
                x: &profile.distance,
                y: &profile.right,
            },
        ],
    )
}
