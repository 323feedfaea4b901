//! The report writers: JUnit structure, HTML content, plots, traces.csv and the atomic folder.

use std::f64::consts::PI;
use std::fs;
use std::path::Path;
use twincar::compare::{compare_scenario, Build, ScenarioVerdict, Status, Tolerances, Trace};
use twincar::engine::BuildError;
use twincar::io::{write_folder, Output, MARKER};
use twincar::report::plot::{line_chart, overlay_with_difference, Axes, PlotError, Series};
use twincar::report::{
    compact_rows, folder_name, html, junit, report_folder, write_report, write_traces_csv,
    ReportError, ScenarioReport, TracesMode, COMPACT_ROWS,
};

const CHANNELS: [&str; 3] = ["heave", "roll", "tyre_fl"];

/// Two builds of a 1.3 Hz response: the candidate on a grid twice as coarse and starting later,
/// with roll 30 % too large so that channel fails.
struct Fixture {
    t_ref: Vec<f64>,
    t_cand: Vec<f64>,
    reference: Vec<Vec<f64>>,
    candidate: Vec<Vec<f64>>,
}

fn wave(t: &[f64], amplitude: f64) -> Vec<f64> {
    t.iter()
        .map(|&x| amplitude * (2.0 * PI * 1.3 * x).sin() * (-0.3 * x).exp())
        .collect()
}

fn fixture() -> Fixture {
    let t_ref: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
    let t_cand: Vec<f64> = (0..=990).map(|i| 0.02 + i as f64 * 2e-3).collect();
    let amplitudes = [0.01, 0.002, 1500.0];
    let reference = amplitudes.iter().map(|&a| wave(&t_ref, a)).collect();
    let scale = [1.0, 1.3, 1.0];
    let candidate = amplitudes
        .iter()
        .zip(scale)
        .map(|(&a, s)| wave(&t_cand, a * s))
        .collect();
    Fixture {
        t_ref,
        t_cand,
        reference,
        candidate,
    }
}

impl Fixture {
    /// The analytic reference and the multibody candidate.
    fn builds(&self) -> (Build<'_>, Build<'_>) {
        (
            build("analytic", &self.t_ref, &self.reference),
            build("multibody", &self.t_cand, &self.candidate),
        )
    }
}

/// The settings of a report whose builds have none.
static NO_SETTINGS: serde_json::Value = serde_json::Value::Null;

/// The report of one comparison with no settings and no warnings, in `folder`.
fn report_of<'a>(
    verdict: &'a ScenarioVerdict,
    reference: &'a Build<'a>,
    candidate: &'a Build<'a>,
    folder: String,
) -> ScenarioReport<'a> {
    ScenarioReport {
        verdict,
        reference,
        candidate,
        settings: &NO_SETTINGS,
        warnings: &[],
        folder,
        excitation: None,
    }
}

fn build<'a>(name: &'a str, t: &'a [f64], values: &'a [Vec<f64>]) -> Build<'a> {
    Build {
        name,
        outcome: Ok(Trace {
            time: t,
            channels: CHANNELS
                .iter()
                .zip(values)
                .map(|(&c, v)| (c, v.as_slice()))
                .collect(),
        }),
    }
}

/// The fixture's candidate stands for a build whose error nobody measured, so its pair is judged
/// with that allowance: heave's small error passes, roll's gross one fails.
fn verdict(reference: &Build, candidate: &Build, scenario: &str) -> ScenarioVerdict {
    compare_scenario(
        scenario,
        &CHANNELS,
        reference,
        candidate,
        1e-4,
        twincar::compare::UNMEASURED_ERROR,
        &Tolerances::default(),
    )
}

#[test]
fn fixture_verdict_fails_only_roll() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "bump");
    let statuses: Vec<&Status> = v.channels.iter().map(|c| &c.status).collect();
    assert_eq!(statuses, [&Status::Pass, &Status::Fail, &Status::Pass]);
    assert_eq!(v.status, Status::Fail);
}

#[test]
fn junit_has_a_testcase_per_channel_and_failures_where_expected() {
    let f = fixture();
    let (r, c) = f.builds();
    let failed_build = Build {
        name: "multibody",
        outcome: Err(BuildError::Failed {
            build: "multibody".into(),
            message: "solver diverged at t = 0.4 s".into(),
        }),
    };
    let verdicts = [
        verdict(&r, &c, "bump"),
        verdict(&r, &failed_build, "pothole <1>"),
    ];
    let xml = junit::junit_xml(&verdicts).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let suites: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testsuite"))
        .collect();
    assert_eq!(suites.len(), 2);
    assert_eq!(suites[1].attribute("name"), Some("pothole <1>"));
    for suite in &suites {
        let cases: Vec<_> = suite
            .children()
            .filter(|n| n.has_tag_name("testcase"))
            .collect();
        let names: Vec<_> = cases.iter().map(|n| n.attribute("name").unwrap()).collect();
        assert_eq!(names, CHANNELS);
    }
    let outcome = |suite: &roxmltree::Node, channel: &str| {
        let case = suite
            .children()
            .find(|n| n.attribute("name") == Some(channel))
            .unwrap();
        case.children().find(|n| n.is_element()).map(|n| {
            (
                n.tag_name().name().to_string(),
                n.attribute("message").unwrap_or("").to_string(),
            )
        })
    };
    assert_eq!(outcome(&suites[0], "heave"), None);
    let (kind, message) = outcome(&suites[0], "roll").unwrap();
    assert_eq!(kind, "failure");
    assert!(message.contains("nrmse"), "{message}");
    for channel in CHANNELS {
        let (kind, message) = outcome(&suites[1], channel).unwrap();
        assert_eq!(kind, "error");
        assert!(message.contains("not compared"), "{message}");
    }
    assert_eq!(doc.root_element().attribute("failures"), Some("1"), "{xml}");
    assert_eq!(doc.root_element().attribute("errors"), Some("3"));
}

#[test]
fn junit_shows_a_scenario_error_no_channel_carries() {
    let f = fixture();
    let r = build("analytic", &f.t_ref, &f.reference);
    let v = compare_scenario("empty", &[], &r, &r, 0.0, 0.0, &Tolerances::default());
    let xml = junit::junit_xml(&[v]).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let case = doc
        .descendants()
        .find(|n| n.has_tag_name("testcase"))
        .unwrap();
    assert_eq!(case.attribute("name"), Some("scenario"));
    assert!(case.children().any(|n| n.has_tag_name("error")));
}

#[test]
fn scenario_html_shows_every_channel_with_a_plot() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "bump & <grind>");
    let settings = serde_json::json!({"road": {"kind": "bump", "height": 0.01}, "speed": 15.0});
    let warnings = vec!["road profile resampled".to_string()];
    let report = ScenarioReport {
        verdict: &v,
        reference: &r,
        candidate: &c,
        settings: &settings,
        warnings: &warnings,
        folder: "bump".into(),
        excitation: None,
    };
    let page = html::scenario_html(&report);
    assert!(page.contains("bump &amp; &lt;grind&gt;"));
    assert!(!page.contains("<grind>"));
    for channel in CHANNELS {
        let section = format!("<section id=\"ch-{channel}\">");
        let start = page
            .find(&section)
            .unwrap_or_else(|| panic!("{channel} missing"));
        let end = page[start..].find("</section>").unwrap() + start;
        // The plot's containers, which the page's script fills from the page's data.
        assert!(
            page[start..end].contains(&format!(
                "<div id=\"live-{channel}\">\n<div class=\"chart\">"
            )),
            "{channel} has no plot"
        );
        let unit = twincar::channels::unit_of(channel).unwrap();
        assert!(page[start..end].contains(&format!("<h3>{channel} [{unit}]")));
    }
    // The difference's data is in the page; the plotting library and the builds' traces are
    // files of the report, loaded by relative paths: it opens with no network.
    assert!(page.contains("id=\"twincar-data\""));
    for file in [
        "../assets/uPlot.iife.min.js",
        "../assets/page.js",
        "builds/analytic.js",
        "builds/multibody.js",
    ] {
        assert!(page.contains(&format!("<script src=\"{file}\">")), "{file}");
    }
    assert!(!page.contains("src=\"http") && !page.contains("href=\"http"));
    assert!(page.contains("road.height"));
    assert!(page.contains("road profile resampled"));
    // Roll's NRMSE cell is the one marked failed.
    let roll_row = page
        .lines()
        .find(|l| l.contains("href=\"#ch-roll\""))
        .unwrap();
    assert!(roll_row.contains("class=\"bad\""));
    let heave_row = page
        .lines()
        .find(|l| l.contains("href=\"#ch-heave\""))
        .unwrap();
    assert!(!heave_row.contains("class=\"bad\""));
}

/// The trimmed contents of an SVG document's `text` elements.
fn svg_texts(svg: &str) -> Vec<String> {
    roxmltree::Document::parse(svg)
        .unwrap()
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

#[test]
fn plots_render_text_and_reject_unplottable_data() {
    let x: Vec<f64> = (1..=200).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = x.iter().map(|f| 1.0 / (1.0 + f * f)).collect();
    let axes = Axes {
        title: "FRF heave",
        x_label: "frequency [Hz]",
        y_label: "gain [-]",
        log_x: true,
        log_y: true,
    };
    let svg = line_chart(
        &axes,
        &[Series {
            label: "analytic",
            x: &x,
            y: &y,
        }],
    )
    .unwrap();
    let texts = svg_texts(&svg);
    for label in ["FRF heave", "frequency [Hz]", "gain [-]", "analytic"] {
        assert!(texts.iter().any(|t| t == label), "{label} not in {texts:?}");
    }

    // NaN breaks the line instead of failing the plot; nothing plottable is an error.
    let mut gappy = y.clone();
    gappy[50] = f64::NAN;
    gappy[51] = f64::INFINITY;
    let linear = Axes {
        log_x: false,
        log_y: false,
        ..axes
    };
    let s = Series {
        label: "gappy",
        x: &x,
        y: &gappy,
    };
    assert!(line_chart(&linear, &[s]).is_ok());
    let nan = vec![f64::NAN; x.len()];
    let s = Series {
        label: "nan",
        x: &x,
        y: &nan,
    };
    assert!(matches!(
        line_chart(&linear, &[s]),
        Err(PlotError::NoFiniteData { .. })
    ));
    let empty = Series {
        label: "empty",
        x: &[],
        y: &[],
    };
    assert!(matches!(
        line_chart(&linear, &[empty]),
        Err(PlotError::NoFiniteData { .. })
    ));
    assert!(matches!(line_chart(&linear, &[]), Err(PlotError::NoSeries)));
    let short = Series {
        label: "short",
        x: &x,
        y: &y[..3],
    };
    assert!(matches!(
        line_chart(&linear, &[short]),
        Err(PlotError::LengthMismatch { .. })
    ));
    // Non-positive values cannot go on a log axis.
    let negative: Vec<f64> = y.iter().map(|v| -v).collect();
    let s = Series {
        label: "negative",
        x: &x,
        y: &negative,
    };
    assert!(line_chart(&axes, &[s]).is_err());
}

#[test]
fn overlay_difference_panel_is_candidate_minus_reference() {
    // The candidate is the reference + 0.25 on a coarser grid: the lower panel's y axis must
    // span 0.25 (padded by 5 % of a flat range, i.e. ±0.0125).
    let x: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
    let y: Vec<f64> = x.iter().map(|t| (6.0 * t).sin()).collect();
    let xc: Vec<f64> = (0..=50).map(|i| i as f64 * 0.02).collect();
    let yc: Vec<f64> = xc.iter().map(|t| (6.0 * t).sin() + 0.25).collect();
    let axes = Axes {
        title: "heave",
        x_label: "time [s]",
        y_label: "heave",
        log_x: false,
        log_y: false,
    };
    let svg = overlay_with_difference(
        &axes,
        Series {
            label: "analytic",
            x: &x,
            y: &y,
        },
        Series {
            label: "multibody",
            x: &xc,
            y: &yc,
        },
    )
    .unwrap();
    let texts = svg_texts(&svg);
    assert!(
        texts.iter().any(|t| t == "multibody − analytic"),
        "{texts:?}"
    );
    // Linear interpolation of sin(6t) at 0.02 spacing errs by at most (6·0.02)²/8 = 1.8e-3, so
    // the difference stays within 0.25 ± 0.002 and its tick labels sit between 0.2375 and 0.2625.
    let ticks: Vec<f64> = texts.iter().filter_map(|t| t.parse().ok()).collect();
    assert!(
        ticks.iter().any(|&v| (0.24..=0.26).contains(&v)),
        "{ticks:?}"
    );
}

#[test]
fn traces_csv_has_every_build_once_on_the_reference_grid() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "bump");
    let report = report_of(&v, &r, &c, "bump".into());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("traces.csv");
    write_traces_csv(&path, &[&report], TracesMode::Full).unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "time [s]",
            "heave_analytic [m]",
            "heave_multibody [m]",
            "roll_analytic [rad]",
            "roll_multibody [rad]",
            "tyre_fl_analytic [N]",
            "tyre_fl_multibody [N]",
        ]
    );
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    // Reference grid (1 ms) over the candidate's span [0.02, 2.0] s: 1981 rows.
    assert_eq!(rows.len(), 1981);
    assert!((rows[0][0] - 0.02).abs() < 1e-12);
    for row in &rows {
        // The reference's own samples: the wave itself at the row's time.
        let wave = |a: f64| a * (2.0 * PI * 1.3 * row[0]).sin() * (-0.3 * row[0]).exp();
        assert!((row[1] - wave(0.01)).abs() < 1e-15);
        // Roll is 30 % large in the candidate: their difference is 0.3 of the reference, up to
        // the interpolation of a 1.3 Hz wave at 2 ms, (2π·1.3·0.002)²/8 ≈ 3.3e-5 relative.
        assert!(((row[4] - row[3]) - 0.3 * row[3]).abs() < 1e-4 * 0.002 + 1e-12);
    }
}

/// Three builds of one scenario: the analytic reference, the multibody candidate, and a third
/// whose heave is 2 % large, compared in three pairs.
#[test]
fn a_scenario_of_three_builds_stores_each_builds_traces_once() {
    let f = fixture();
    let (r, c) = f.builds();
    let third: Vec<Vec<f64>> = f
        .reference
        .iter()
        .zip([1.02, 1.0, 1.0])
        .map(|(v, k)| v.iter().map(|x| k * x).collect())
        .collect();
    let n = build("nonlinear", &f.t_ref, &third);
    let pairs = [(&r, &c), (&r, &n), (&c, &n)];
    let verdicts: Vec<ScenarioVerdict> = pairs
        .iter()
        .map(|(a, b)| verdict(a, b, &format!("three [{} vs {}]", a.name, b.name)))
        .collect();
    let reports: Vec<ScenarioReport> = pairs
        .iter()
        .zip(&verdicts)
        .map(|((a, b), v)| report_of(v, a, b, report_folder("three", Some((a.name, b.name)))))
        .collect();
    let parent = tempfile::tempdir().unwrap();
    let target = parent.path().join("report");
    write_report(Output::folder(&target).unwrap(), &reports, TracesMode::Full).unwrap();
    assert_eq!(
        entries(&target.join("three")),
        [
            "analytic-vs-multibody",
            "analytic-vs-nonlinear",
            "builds",
            "multibody-vs-nonlinear",
            "traces.csv"
        ]
    );
    assert_eq!(
        entries(&target.join("three/builds")),
        ["analytic.js", "multibody.js", "nonlinear.js"]
    );
    for (a, b) in pairs.iter().map(|(a, b)| (a.name, b.name)) {
        let folder = target.join(format!("three/{a}-vs-{b}"));
        assert_eq!(entries(&folder), ["report.html"]);
        let page = fs::read_to_string(folder.join("report.html")).unwrap();
        for file in [
            format!("../builds/{a}.js"),
            format!("../builds/{b}.js"),
            "../../assets/page.js".into(),
        ] {
            assert!(page.contains(&format!("<script src=\"{file}\">")), "{file}");
        }
        assert!(page.contains("href=\"../traces.csv\""));
    }
    let mut reader = csv::Reader::from_path(target.join("three/traces.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.len(), 1 + 3 * CHANNELS.len(), "{header:?}");
    assert_eq!(
        &header[1..4],
        [
            "heave_analytic [m]",
            "heave_multibody [m]",
            "heave_nonlinear [m]"
        ]
    );
    for record in reader.records() {
        let row: Vec<f64> = record.unwrap().iter().map(|v| v.parse().unwrap()).collect();
        // The third build on the reference's grid is the reference's samples scaled exactly.
        assert_eq!(row[3], 1.02 * row[1]);
    }
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn report_folder_is_complete() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "bump/10 mm");
    let settings = serde_json::json!({"speed": 10.0});
    let reports = [ScenarioReport {
        verdict: &v,
        reference: &r,
        candidate: &c,
        settings: &settings,
        warnings: &[],
        folder: report_folder("bump/10 mm", None),
        excitation: None,
    }];
    let parent = tempfile::tempdir().unwrap();
    let target = parent.path().join("report");
    let write = || write_report(Output::folder(&target).unwrap(), &reports, TracesMode::Full);
    write().unwrap();
    assert_eq!(
        entries(&target),
        [
            MARKER,
            "assets",
            "bump_10_mm",
            "index.html",
            "junit.xml",
            "summary.json"
        ]
    );
    assert_eq!(
        entries(&target.join("bump_10_mm")),
        ["builds", "report.html", "traces.csv"]
    );
    let index = fs::read_to_string(target.join("index.html")).unwrap();
    assert!(index.contains("href=\"bump_10_mm/report.html\""));
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(target.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["disagree"], 1);
    assert_eq!(summary["comparisons"][0]["channels"][1]["status"], "fail");
    // Only the report itself is left beside it.
    assert_eq!(entries(parent.path()), ["report"]);
    // Writing again replaces it.
    write().unwrap();
    assert_eq!(entries(parent.path()), ["report"]);
}

#[test]
fn failed_write_leaves_nothing_behind() {
    let parent = tempfile::tempdir().unwrap();
    let target = parent.path().join("report");
    let failing = |dir: &Path| -> Result<(), ReportError> {
        fs::write(dir.join("summary.json"), "{}").unwrap();
        fs::create_dir(dir.join("bump")).unwrap();
        fs::write(dir.join("bump/report.html"), "<html>").unwrap();
        Err(ReportError::Serialise {
            what: "junit.xml",
            message: "writer failed midway".into(),
        })
    };
    assert!(write_folder(&target, failing).is_err());
    assert!(
        entries(parent.path()).is_empty(),
        "{:?}",
        entries(parent.path())
    );

    // An existing report survives a failed rewrite untouched.
    write_folder(&target, |dir| -> Result<(), ReportError> {
        fs::write(dir.join("index.html"), "old").unwrap();
        Ok(())
    })
    .unwrap();
    assert!(write_folder(&target, failing).is_err());
    assert_eq!(entries(parent.path()), ["report"]);
    assert_eq!(entries(&target), [MARKER, "index.html"]);
    assert_eq!(
        fs::read_to_string(target.join("index.html")).unwrap(),
        "old"
    );
}

#[test]
fn colliding_scenario_folders_are_refused() {
    assert_eq!(folder_name("bump 10mm"), "bump_10mm");
    assert_eq!(folder_name(".."), "_..");
    let f = fixture();
    let r = build("analytic", &f.t_ref, &f.reference);
    let (a, b) = (verdict(&r, &r, "a b"), verdict(&r, &r, "a_b"));
    let settings = serde_json::Value::Null;
    fn report<'a>(
        v: &'a ScenarioVerdict,
        r: &'a Build<'a>,
        settings: &'a serde_json::Value,
    ) -> ScenarioReport<'a> {
        ScenarioReport {
            verdict: v,
            reference: r,
            candidate: r,
            settings,
            warnings: &[],
            folder: report_folder(&v.scenario, None),
            excitation: None,
        }
    }
    let parent = tempfile::tempdir().unwrap();
    let out = Output::folder(&parent.path().join("out")).unwrap();
    let e = write_report(
        out,
        &[report(&a, &r, &settings), report(&b, &r, &settings)],
        TracesMode::Full,
    )
    .unwrap_err();
    assert!(e.to_string().contains("a_b"), "{e}");
    assert!(entries(parent.path()).is_empty());
}

#[test]
fn compact_traces_keep_every_columns_extremes_and_bound_the_rows() {
    // 20 000 rows of a 7 Hz sine with one spike up and one down in different columns, placed
    // between the evenly spaced rows: both survive, and the rows stay few.
    let n = 20_000;
    let sine: Vec<f64> = (0..n).map(|i| (i as f64 * 0.0137).sin()).collect();
    let mut spiky = sine.clone();
    spiky[12_345] = 9.0;
    let mut dippy = sine.clone();
    dippy[7_001] = -4.0;
    let columns = [sine, spiky, dippy];
    let rows = compact_rows(n, &columns);
    assert!(
        rows.len() <= COMPACT_ROWS + 1 + 2 * columns.len(),
        "{}",
        rows.len()
    );
    assert!(rows.windows(2).all(|w| w[0] < w[1]));
    assert_eq!((rows[0], *rows.last().unwrap()), (0, n - 1));
    for c in &columns {
        let max = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = c.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(rows.iter().any(|&i| c[i] == max), "max {max} lost");
        assert!(rows.iter().any(|&i| c[i] == min), "min {min} lost");
    }
}

#[test]
fn compact_traces_csv_keeps_the_extremes_of_the_full_one() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "bump");
    let report = report_of(&v, &r, &c, "bump".into());
    let dir = tempfile::tempdir().unwrap();
    let read = |mode| -> Vec<Vec<f64>> {
        let path = dir.path().join("traces.csv");
        write_traces_csv(&path, &[&report], mode).unwrap();
        let mut reader = csv::Reader::from_path(&path).unwrap();
        reader
            .records()
            .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let (full, compact) = (read(TracesMode::Full), read(TracesMode::Compact));
    assert_eq!(full.len(), 1981);
    assert!(compact.len() < full.len() / 3, "{} rows", compact.len());
    for k in 0..full[0].len() {
        let extremes = |rows: &[Vec<f64>]| {
            rows.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[k]), hi.max(r[k]))
                })
        };
        assert_eq!(extremes(&compact), extremes(&full), "column {k}");
    }
    // The difference of the two builds' columns, which traces.csv leaves to its reader, keeps
    // its extremes too: the rows where the builds differ most are kept.
    for k in (1..full[0].len()).step_by(2) {
        let extremes = |rows: &[Vec<f64>]| {
            rows.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[k + 1] - r[k]), hi.max(r[k + 1] - r[k]))
                })
        };
        assert_eq!(
            extremes(&compact),
            extremes(&full),
            "difference of column {k}"
        );
    }
    // Every compact row is a row of the full table.
    assert!(compact.iter().all(|row| full.contains(row)));
}

#[test]
fn pair_reports_nest_under_their_scenario_and_link_back_to_the_index() {
    assert_eq!(
        report_folder("sedan three-builds", Some(("analytic", "multibody"))),
        "sedan_three-builds/analytic-vs-multibody"
    );
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "three [analytic vs multibody]");
    let settings = serde_json::Value::Null;
    let reports = [ScenarioReport {
        verdict: &v,
        reference: &r,
        candidate: &c,
        settings: &settings,
        warnings: &[],
        folder: report_folder("three", Some(("analytic", "multibody"))),
        excitation: None,
    }];
    let parent = tempfile::tempdir().unwrap();
    let target = parent.path().join("report");
    write_report(
        Output::folder(&target).unwrap(),
        &reports,
        TracesMode::Compact,
    )
    .unwrap();
    assert_eq!(
        entries(&target.join("three")),
        ["analytic-vs-multibody", "builds", "traces.csv"]
    );
    let page = fs::read_to_string(target.join("three/analytic-vs-multibody/report.html")).unwrap();
    assert!(page.contains("href=\"../../index.html\""));
    let index = fs::read_to_string(target.join("index.html")).unwrap();
    assert!(index.contains("href=\"three/analytic-vs-multibody/report.html\""));
    assert!(!fs::read_dir(&target).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with('_')));
}

#[test]
fn a_build_error_keeps_its_kind_in_json_html_and_junit() {
    let f = fixture();
    let r = build("analytic", &f.t_ref, &f.reference);
    let diverged = Build {
        name: "multibody",
        outcome: Err(BuildError::Diverged {
            build: "multibody".into(),
            time: 0.4,
            body: "wheel_fl".into(),
            quantity: "speed 1e9 m/s".into(),
        }),
    };
    let failed = Build {
        name: "nonlinear",
        outcome: Err(BuildError::Failed {
            build: "nonlinear".into(),
            message: "step too large".into(),
        }),
    };
    let v = verdict(&diverged, &failed, "pothole");
    assert!(matches!(v.status, Status::Error(_)));

    // summary.json: the kind and, for a divergence, its time and body are fields, not only text.
    let json = serde_json::to_value(&v).unwrap();
    let errors = json["build_errors"].as_array().unwrap();
    assert_eq!(errors.len(), 2);
    assert_eq!(errors[0]["kind"], "diverged");
    assert_eq!(errors[0]["build"], "multibody");
    assert_eq!(errors[0]["time"], 0.4);
    assert_eq!(errors[0]["body"], "wheel_fl");
    assert_eq!(errors[1]["kind"], "failed");
    assert_eq!(errors[1]["message"], "step too large");
    let back: ScenarioVerdict = serde_json::from_value(json).unwrap();
    assert_eq!(back.build_errors, v.build_errors);
    // A comparison without a build error has no such key: summary.json stays as it was.
    let c = build("multibody", &f.t_cand, &f.candidate);
    let ok = serde_json::to_value(verdict(&r, &c, "bump")).unwrap();
    assert!(ok.get("build_errors").is_none());

    // report.html: a row per build error, the kind and body in their own cells.
    let settings = serde_json::json!({});
    let report = ScenarioReport {
        verdict: &v,
        reference: &diverged,
        candidate: &failed,
        settings: &settings,
        warnings: &[],
        folder: "pothole".into(),
        excitation: None,
    };
    let page = html::scenario_html(&report);
    assert!(page.contains("<h2>Build errors</h2>"));
    let row = |build: &str| {
        page.lines()
            .find(|l| l.starts_with(&format!("<tr><td class=\"name\">{build}</td>")))
            .unwrap_or_else(|| panic!("no build error row for {build}"))
            .to_string()
    };
    assert!(row("multibody").contains(">diverged</td><td>0.4</td><td class=\"name\">wheel_fl<"));
    assert!(row("nonlinear").contains(">failed</td><td></td><td class=\"name\"></td>"));

    // junit.xml: the same fields as suite properties.
    let xml = junit::junit_xml(std::slice::from_ref(&v)).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let property = |name: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name("property") && n.attribute("name") == Some(name))
            .and_then(|n| n.attribute("value"))
            .map(str::to_string)
    };
    assert_eq!(
        property("build_error.multibody.kind").as_deref(),
        Some("diverged")
    );
    assert_eq!(
        property("build_error.multibody.time").as_deref(),
        Some("0.4")
    );
    assert_eq!(
        property("build_error.multibody.body").as_deref(),
        Some("wheel_fl")
    );
    assert_eq!(
        property("build_error.nonlinear.kind").as_deref(),
        Some("failed")
    );
    assert_eq!(property("build_error.nonlinear.time"), None);
}

/// The page of a sine road gives each channel's gain and phase at its frequency: the candidate's
/// roll is the reference's × 1.3 on a coarser grid, its heave and tyre load the same, so the
/// fit's gains are 1.3 and 1 and the phases 0, up to the interpolation of a 1.3 Hz wave at 2 ms
/// ((2π·1.3·0.002)²/8 ≈ 3.3e-5 relative).
#[test]
fn a_sine_roads_page_gives_each_channels_gain_and_phase() {
    let f = fixture();
    let (r, c) = f.builds();
    let v = verdict(&r, &c, "sine");
    let mut report = report_of(&v, &r, &c, "sine".into());
    let page = html::scenario_html(&report);
    assert!(!page.contains("excitation frequency"));
    report.excitation = Some(1.3);
    let page = html::scenario_html(&report);
    let table = &page[page
        .find("<h2>Response at the excitation frequency, 1.3 Hz</h2>")
        .expect("no response table")..];
    let table = &table[..table.find("</table>").unwrap()];
    for (channel, gain) in [("heave", 1.0), ("roll", 1.3), ("tyre_fl", 1.0)] {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("<tr><td class=\"name\">{channel}</td>")))
            .unwrap_or_else(|| panic!("no row for {channel}: {table}"));
        let cells: Vec<f64> = row
            .split("<td>")
            .skip(1)
            .map(|c| {
                let text = c.split("</td>").next().unwrap();
                text.split(' ').next().unwrap().parse().unwrap()
            })
            .collect();
        let [reference, candidate, shown_gain, phase] = cells[..] else {
            panic!("{row}");
        };
        assert!((shown_gain - gain).abs() < 1e-3 * gain, "{row}");
        assert!((candidate / reference - gain).abs() < 2e-3 * gain, "{row}");
        assert!(phase.abs() < 0.01, "{row}");
    }
}
