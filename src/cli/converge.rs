//! `twincar converge SCENARIO`: the multibody build's error against the exact solution of the
//! car's equations (the analytic build for a linear car, the nonlinear build for a car with
//! nonlinear parts) as h_sub halves, its observed order, and the floor left after Richardson
//! extrapolation.

use super::Outcome;
use crate::compare::format_value;
use crate::report::text::table;
use crate::report::{self, plot, ReportError};
use crate::scenario::Scenario;
use crate::study::{self, Convergence, BODY_CHANNELS, FLOOR_MARGIN};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Substep counts to run, increasing (default: the scenario's `[convergence] substeps`, else
    /// five levels doubling from its multibody substeps).
    #[arg(long, value_delimiter = ',')]
    pub substeps: Option<Vec<usize>>,
    /// Measure the extrapolated build (`[multibody] extrapolate`, second order) at each level
    /// instead of the raw one.
    #[arg(long)]
    pub extrapolated: bool,
    /// Folder for convergence.csv and convergence.svg (replaced as a whole); none by default.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let scenario = Scenario::load(&args.scenario)?;
    let substeps = args
        .substeps
        .unwrap_or_else(|| study::default_substeps(&scenario));
    // Refused before the study runs.
    let staged = args
        .out
        .as_deref()
        .map(crate::io::Output::folder)
        .transpose()?;
    let bar = super::progress::bar(substeps.len() as u64 + 1, super::progress::RUNS);
    bar.set_prefix(format!("converge {}", scenario.name));
    let result = study::converge_build(&scenario, &substeps, args.extrapolated, || bar.inc(1));
    bar.finish_and_clear();
    let result = result?;
    print!("{}", summary(&scenario, &result));
    if let (Some(out), Some(staged)) = (&args.out, staged) {
        write(staged, out, &scenario, &result)?;
        println!("written: {}", out.display());
    }
    let Some(spec) = &scenario.convergence else {
        return Ok(Outcome::Success);
    };
    let band = spec.order;
    if result.observed().next().is_none() {
        println!(
            "FAIL: no body channel has two levels above {FLOOR_MARGIN} × its Richardson residual, \
             so the order [{}, {}] the scenario requires cannot be observed: start from fewer \
             substeps",
            band[0], band[1]
        );
        return Ok(Outcome::Disagreement);
    }
    let mut outside = Vec::new();
    for o in result.observed() {
        let order = o.order.unwrap_or(f64::NAN);
        if (band[0]..=band[1]).contains(&order) {
            continue;
        }
        let pairs: Vec<String> = o
            .pairs_outside(band)
            .into_iter()
            .map(|k| {
                format!(
                    "substeps {}→{} ({:.3})",
                    result.levels[k].substeps,
                    result.levels[k + 1].substeps,
                    o.pair_orders[k]
                )
            })
            .collect();
        outside.push(format!(
            "{} order {order:.3}, pairs outside: {}",
            o.channel,
            if pairs.is_empty() {
                "none alone, the fit is".into()
            } else {
                pairs.join(", ")
            }
        ));
    }
    if outside.is_empty() {
        println!(
            "PASS: every observed order within [{}, {}]",
            band[0], band[1]
        );
        Ok(Outcome::Success)
    } else {
        println!(
            "FAIL: order outside [{}, {}]: {}",
            band[0],
            band[1],
            outside.join("; ")
        );
        Ok(Outcome::Disagreement)
    }
}

/// The table and the conclusions, as printed.
pub fn summary(scenario: &Scenario, c: &Convergence) -> String {
    let channels: Vec<&str> = BODY_CHANNELS
        .iter()
        .copied()
        .filter(|b| scenario.channels.iter().any(|c| c == b))
        .collect();
    let mut header: Vec<String> = ["substeps", "h_sub [s]"].map(String::from).to_vec();
    header.extend(channels.iter().map(|c| c.to_string()));
    header.extend(["aggregate", "order"].map(String::from));
    let mut rows = vec![header];
    for (k, level) in c.levels.iter().enumerate() {
        let mut row = vec![level.substeps.to_string(), format!("{:.3e}", level.h_sub)];
        row.extend(
            channels
                .iter()
                .map(|ch| level.agreement.nrmse(ch).map_or("-".into(), format_value)),
        );
        row.push(format_value(level.agreement.aggregate));
        row.push(match k {
            0 => String::new(),
            _ => format!("{:.3}", c.pair_orders[k - 1]),
        });
        rows.push(row);
    }
    let mut extrapolated = vec!["h→0".to_string(), "Richardson".to_string()];
    extrapolated.extend(
        channels
            .iter()
            .map(|ch| c.extrapolated.nrmse(ch).map_or("-".into(), format_value)),
    );
    extrapolated.push(format_value(c.extrapolated.aggregate));
    rows.push(extrapolated);

    let n = c.levels.len();
    let mut out = format!(
        "{}: multibody{} against {}, NRMSE of the body channels (aggregate = worst)\n",
        scenario.name,
        if c.scheme_order == 1.0 {
            ""
        } else {
            " extrapolated"
        },
        c.reference
    );
    out.push_str(&table(&rows));
    out.push_str(&format!(
        "order column: ln(e_k-1/e_k)/ln(h_k-1/h_k) (log2 of the error ratio when h_sub halves)\n\
         Richardson h→0 from substeps {} and {} ({} order): residual {} ({}), the floor not \
         {} order in h_sub\n",
        c.levels[n - 2].substeps,
        c.levels[n - 1].substeps,
        ordinal(c.scheme_order),
        format_value(c.extrapolated.aggregate),
        c.extrapolated.worst,
        ordinal(c.scheme_order),
    ));
    out.push_str(&format!(
        "fitted order, all {n} levels: {:.3}\n",
        c.fitted_order
    ));
    let mut rows = vec![[
        "channel",
        "floor (residual)",
        "levels above 5×floor",
        "order there",
    ]
    .map(String::from)
    .to_vec()];
    for o in &c.orders {
        rows.push(vec![
            o.channel.clone(),
            format_value(o.residual),
            match o.judged {
                0 => "none".into(),
                j => format!(
                    "{j} (substeps {}…{})",
                    c.levels[0].substeps,
                    c.levels[j - 1].substeps
                ),
            },
            o.order.map_or("-".into(), |x| format!("{x:.3}")),
        ]);
    }
    out.push_str(&format!(
        "observed order per channel, judged on the levels whose error exceeds {FLOOR_MARGIN} × the \
         channel's Richardson residual:\n"
    ));
    out.push_str(&table(&rows));
    out
}

fn write(
    staged: crate::io::Output,
    out: &Path,
    scenario: &Scenario,
    c: &Convergence,
) -> Result<(), ReportError> {
    // Ascending h_sub for the plot.
    let h: Vec<f64> = c.levels.iter().rev().map(|l| l.h_sub).collect();
    let e: Vec<f64> = c
        .levels
        .iter()
        .rev()
        .map(|l| l.agreement.aggregate)
        .collect();
    let (h_max, e_max) = (h[h.len() - 1], e[e.len() - 1]);
    let slope_one: Vec<f64> = h.iter().map(|x| e_max * x / h_max).collect();
    let floor = vec![c.extrapolated.aggregate; h.len()];
    let label = format!("multibody vs {}", c.reference);
    let title = format!("{}: {label}", scenario.name);
    let svg = plot::line_chart(
        &plot::Axes {
            title: &title,
            x_label: "h_sub [s]",
            y_label: "NRMSE, worst body channel [-]",
            log_x: true,
            log_y: true,
        },
        &[
            plot::Series {
                label: &label,
                x: &h,
                y: &e,
            },
            plot::Series {
                label: "slope 1",
                x: &h,
                y: &slope_one,
            },
            plot::Series {
                label: "Richardson residual (floor)",
                x: &h,
                y: &floor,
            },
        ],
    )
    .map_err(|e| ReportError::Serialise {
        what: "convergence plot",
        message: e.to_string(),
    })?;
    let names = c.levels[0]
        .agreement
        .channels
        .iter()
        .map(|(n, _)| n.clone());
    let mut header = vec!["substeps".to_string(), "h_sub".to_string()];
    header.extend(names);
    header.push("aggregate".into());
    let rows = c
        .levels
        .iter()
        .map(|l| (l.substeps.to_string(), l.h_sub.to_string(), &l.agreement))
        .chain([("richardson".into(), "0".into(), &c.extrapolated)])
        .map(|(substeps, h_sub, a)| {
            let mut record = vec![substeps, h_sub];
            record.extend(a.channels.iter().map(|(_, x)| x.to_string()));
            record.push(a.aggregate.to_string());
            record
        });
    let csv = report::csv_text(&out.join("convergence.csv"), &header, rows)?;
    report::write_file(&staged.dir().join("convergence.svg"), &svg)?;
    report::write_file(&staged.dir().join("convergence.csv"), &csv)?;
    Ok(staged.commit()?)
}

/// "first" or "second": the scheme's order in words.
fn ordinal(order: f64) -> &'static str {
    if order == 1.0 {
        "first"
    } else {
        "second"
    }
}
