//! The style rules every command's plots follow, read from the SVG each command writes: every
//! axis label carries a unit in brackets, every legend lies below its chart's data area, and no
//! two labelled series (data, fits, class boundaries) share a colour.

use crate::cli::shipped;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Every `.svg` under `dir`.
fn svgs(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.is_dir() {
            out.extend(svgs(&path));
        } else if path.extension().is_some_and(|x| x == "svg") {
            out.push(path);
        }
    }
    out
}

/// The style rules of one chart. The chart writer (plotters) draws the y label rotated by 270°,
/// the x label raised by half an ex below the axis, tick labels centred or right-aligned, the
/// title centred, and legend entries left-aligned beside their swatch.
fn check_style(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let name = path.display();
    let texts: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .collect();
    let content = |n: &roxmltree::Node| n.text().unwrap_or("").trim().to_string();
    let y = |n: &roxmltree::Node| n.attribute("y").unwrap().parse::<f64>().unwrap();
    let y_labels: Vec<_> = texts
        .iter()
        .filter(|n| {
            n.attribute("transform")
                .is_some_and(|t| t.starts_with("rotate(270"))
        })
        .collect();
    let x_labels: Vec<_> = texts
        .iter()
        .filter(|n| n.attribute("dy") == Some("-0.5ex"))
        .collect();
    assert!(
        !y_labels.is_empty() && !x_labels.is_empty(),
        "{name}: no axis labels"
    );
    for label in y_labels.iter().chain(&x_labels) {
        let label = content(label);
        let unit = label
            .strip_suffix(']')
            .and_then(|l| l.rsplit_once(" ["))
            .map(|(_, u)| u);
        assert!(
            unit.is_some_and(|u| !u.is_empty()),
            "{name}: axis label {label:?} has no unit in brackets"
        );
    }
    // Legend entries lie below an x axis (their chart's), never on the data above it.
    let legend: Vec<_> = texts
        .iter()
        .filter(|n| n.attribute("text-anchor") == Some("start"))
        .collect();
    let top_axis = x_labels.iter().map(|n| y(n)).fold(f64::INFINITY, f64::min);
    for entry in &legend {
        assert!(
            y(entry) > top_axis,
            "{name}: legend entry {:?} at y = {} lies on the data (the x axis is at {top_axis})",
            content(entry),
            y(entry)
        );
    }
    // Each labelled series has a colour no other one has: as many distinct line colours as
    // legend entries (each entry's swatch is a line of its series' colour; the axes are black,
    // which no series takes).
    let strokes: std::collections::BTreeSet<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter_map(|n| n.attribute("stroke"))
        .filter(|s| *s != "#000000")
        .collect();
    if legend.len() > 1 {
        assert_eq!(
            strokes.len(),
            legend.len(),
            "{name}: {} legend entries but line colours {strokes:?}",
            legend.len()
        );
    }
}

fn twincar(args: &[&str], dir: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_commands_plots_carry_units_keep_legends_off_the_data_and_colours_apart() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sedan = crate::common::sedan_path();
    let short = crate::cli::short_scenario(d);
    std::fs::write(
        d.join("sweep.toml"),
        "scenario = \"short.toml\"\nmode = \"zip\"\n[[vary]]\nkey = \"front.damping\"\n\
         scale = { from = 0.8, to = 1.2, steps = 3 }\n",
    )
    .unwrap();
    let road = shipped("scenarios/roads/iso8608-c.toml");
    let measured = shipped("scenarios/roads/sorel-544m/profile_1.txt");
    let short = short.to_string_lossy().into_owned();
    let commands: [&[&str]; 7] = [
        &["frf", &sedan, "--out", "frf"],
        &["road", "classify", &road, "--out", "classify/psd.svg"],
        &["road", "show", &road, "--out", "show/paths.svg"],
        &[
            "converge",
            &short,
            "--substeps",
            "1,2,4",
            "--out",
            "converge",
        ],
        &[
            "envelope",
            &short,
            "--amplitudes",
            "0.01,0.02",
            "--substeps",
            "5",
            "--out",
            "envelope",
        ],
        &["sweep", "sweep.toml", "--out", "sweeps"],
        &[
            "ride",
            &measured,
            "--vehicle",
            &sedan,
            "--speed",
            "80 km/h",
            "--out",
            "ride",
        ],
    ];
    for folder in ["classify", "show"] {
        std::fs::create_dir(d.join(folder)).unwrap();
    }
    for args in commands {
        let folder = d.join(args[args.len() - 1].split('/').next().unwrap());
        twincar(args, d);
        let charts = svgs(&folder);
        assert!(!charts.is_empty(), "{args:?} wrote no chart");
        for chart in charts {
            check_style(&chart);
        }
    }
}
