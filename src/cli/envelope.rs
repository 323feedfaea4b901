//! `twincar envelope SCENARIO --amplitudes …`: the scenario's road scaled to each peak input
//! amplitude, the analytic and nonlinear builds against the multibody build, and the amplitude
//! where the linear model's error passes a tolerance.

use super::Outcome;
use crate::channels::column_header;
use crate::compare::format_value;
use crate::engine::{analytic, nonlinear};
use crate::report::text::table;
use crate::report::{self, plot, ReportError};
use crate::scenario::Scenario;
use crate::study::events::{EventGroup, FirstEvent};
use crate::study::{self, Crossing, Envelope};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Peak road inputs to run, m, increasing: the road is scaled so that the largest departure
    /// of any wheel's input from its starting height equals each.
    #[arg(long, value_delimiter = ',', required = true)]
    pub amplitudes: Vec<f64>,
    /// Aggregate NRMSE (worst body channel) of analytic vs multibody that bounds the envelope.
    #[arg(long, default_value_t = 0.01)]
    pub tolerance: f64,
    /// Multibody substeps per physics step (default: the scenario's).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Folder for envelope.csv and envelope.svg (both errors and the tolerance against
    /// amplitude), replaced as a whole; none by default.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let scenario = Scenario::load(&args.scenario)?;
    // Refused before the study runs.
    let staged = args
        .out
        .as_deref()
        .map(crate::io::Output::folder)
        .transpose()?;
    let bar = super::progress::bar(args.amplitudes.len() as u64, super::progress::RUNS);
    bar.set_prefix(format!("envelope {}", scenario.name));
    let result = study::envelope(
        &scenario,
        &args.amplitudes,
        args.tolerance,
        args.substeps,
        || bar.inc(1),
    );
    bar.finish_and_clear();
    let result = result?;
    print!("{}", summary(&scenario, &result, args.tolerance));
    if let (Some(out), Some(staged)) = (&args.out, staged) {
        write(staged, out, &scenario, &result, args.tolerance)?;
        println!("written: {}", out.display());
    }
    Ok(Outcome::Success)
}

pub fn summary(scenario: &Scenario, e: &Envelope, tolerance: f64) -> String {
    let mut rows = vec![[
        "amplitude [m]",
        "analytic vs multibody",
        "worst",
        "nonlinear vs multibody",
        "worst",
        "ratio",
    ]
    .map(String::from)
    .to_vec()];
    for p in &e.points {
        rows.push(vec![
            format_value(p.amplitude),
            format_value(p.analytic.aggregate),
            p.analytic.worst.clone(),
            format_value(p.nonlinear.aggregate),
            p.nonlinear.worst.clone(),
            format!("{:.1}", p.analytic.aggregate / p.nonlinear.aggregate),
        ]);
    }
    let mut out = format!(
        "{}: road scaled from its own amplitude {} m; multibody at h_sub {:.3e} s is the \
         reference; NRMSE of the worst body channel\n",
        scenario.name,
        format_value(e.native_amplitude),
        e.h_sub
    );
    out.push_str(&table(&rows));
    out.push_str(&match e.limit {
        Crossing::At(a) => format!(
            "linearity envelope: analytic vs multibody reaches {tolerance} at an amplitude of {} m\n",
            format_value(a)
        ),
        Crossing::Below(a) => format!(
            "linearity envelope: below {} m (analytic vs multibody exceeds {tolerance} already)\n",
            format_value(a)
        ),
        Crossing::Above(a) => format!(
            "linearity envelope: beyond {} m (analytic vs multibody stays within {tolerance})\n",
            format_value(a)
        ),
    });
    for event in &e.events {
        out.push_str(&format!(
            "nonlinear parts (nonlinear build): {}\n",
            event_line(event)
        ));
    }
    out
}

/// Where one group of the car's nonlinear parts first acts, in words.
fn event_line(e: &FirstEvent) -> String {
    let what = e.kind.describe(e.corner);
    let seen = e.seen.map_or(String::new(), |(a, t)| {
        format!(" (from t = {t:.3} s at {} m)", format_value(a))
    });
    match e.amplitude {
        Crossing::At(a) => format!("{what} at an amplitude of {} m{seen}", format_value(a)),
        Crossing::Below(a) => format!(
            "{what} below {} m, the smallest amplitude{seen}",
            format_value(a)
        ),
        Crossing::Above(a) => {
            let none = match e.kind.group() {
                EventGroup::Stop => "no stop contact",
                EventGroup::LiftOff => "no tyre lift-off",
                EventGroup::Knee => "no damper knee passed",
            };
            format!(
                "{none} up to {} m (nearest: {:.0} % of the limit where {what})",
                format_value(a),
                100.0 * e.largest_reach
            )
        }
    }
}

fn write(
    staged: crate::io::Output,
    out: &Path,
    scenario: &Scenario,
    e: &Envelope,
    tolerance: f64,
) -> Result<(), ReportError> {
    let a: Vec<f64> = e.points.iter().map(|p| p.amplitude).collect();
    let analytic: Vec<f64> = e.points.iter().map(|p| p.analytic.aggregate).collect();
    let nonlinear: Vec<f64> = e.points.iter().map(|p| p.nonlinear.aggregate).collect();
    let limit = vec![tolerance; a.len()];
    let title = format!("{}: agreement with the multibody build", scenario.name);
    let svg = plot::line_chart(
        &plot::Axes {
            title: &title,
            x_label: "peak road input [m]",
            y_label: "NRMSE, worst body channel [-]",
            log_x: true,
            log_y: true,
        },
        &[
            plot::Series {
                label: "analytic vs multibody",
                x: &a,
                y: &analytic,
            },
            plot::Series {
                label: "nonlinear vs multibody",
                x: &a,
                y: &nonlinear,
            },
            plot::Series {
                label: "tolerance",
                x: &a,
                y: &limit,
            },
        ],
    )
    .map_err(|err| ReportError::Serialise {
        what: "envelope plot",
        message: err.to_string(),
    })?;
    let names: Vec<&str> = e.points[0]
        .analytic
        .channels
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    let mut header = vec![column_header("amplitude", "m")];
    for build in [analytic::NAME, nonlinear::NAME] {
        header.extend(names.iter().map(|n| format!("{build}_{n}")));
        header.push(format!("{build}_aggregate"));
    }
    // Per part of the car (none for a linear car), in the nonlinear build's run at each
    // amplitude: its reach (1 at the event) and the first time of its event, empty without one.
    for r in &e.points[0].reaches {
        let part = format!("{}_{}", r.kind.name(), r.corner.suffix());
        header.push(column_header(&format!("{part}_reach"), ""));
        header.push(column_header(&format!("{part}_time"), "s"));
    }
    let rows = e.points.iter().map(|p| {
        let mut record = vec![p.amplitude.to_string()];
        for agreement in [&p.analytic, &p.nonlinear] {
            record.extend(agreement.channels.iter().map(|(_, x)| x.to_string()));
            record.push(agreement.aggregate.to_string());
        }
        for r in &p.reaches {
            record.push(r.reach.to_string());
            record.push(r.time.map_or_else(String::new, |t| t.to_string()));
        }
        record
    });
    let csv = report::csv_text(&out.join("envelope.csv"), &header, rows)?;
    report::write_file(&staged.dir().join("envelope.svg"), &svg)?;
    report::write_file(&staged.dir().join("envelope.csv"), &csv)?;
    Ok(staged.commit()?)
}
