//! Self-contained HTML pages: a report per scenario (verdict table, settings, warnings, an
//! overlay and difference plot for every channel, all SVG inline) and an index over scenarios.

use super::plot::{line_chart, overlay_with_difference, Axes, Series};
use super::ScenarioReport;
use crate::compare::{
    format_value, ChannelVerdict, Check, Counts, ScenarioVerdict, Status, METRICS,
};
use crate::warning;
use std::fmt::Write;

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222}\
table{border-collapse:collapse;margin:0.5em 0 1.5em}\
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right;vertical-align:top}\
th{background:#f0f0f0}td.name,th.name{text-align:left}\
td small{color:#666}\
.pass{background:#d7f0db}.fail{background:#f7d4d4}.error{background:#f9e0b0}\
.warn{background:#ffe066}\
td.bad{background:#f7d4d4;font-weight:bold}\
.badge{padding:2px 10px;border-radius:4px;font-weight:bold}\
pre{background:#f6f6f6;padding:0.5em}section{margin-bottom:2em}";

/// Escapes text for HTML element content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    )
}

fn badge(status: &Status) -> String {
    format!("<span class=\"badge {0}\">{0}</span>", status.label())
}

/// A comparison's verdict as a badge and its cell's class: the status for an equation check; for a
/// linearisation check `holds` (pass's colour) or `departs` (a warning's, since it does not fail
/// the run), marked as such.
fn verdict_badge(v: &ScenarioVerdict) -> (String, &'static str) {
    match (v.check, &v.status) {
        (Check::Linearisation, Status::Pass | Status::Fail) => {
            let class = if v.status == Status::Pass {
                "pass"
            } else {
                "warn"
            };
            let text = format!("{} (linearisation check)", v.label());
            (
                format!("<span class=\"badge {class}\">{text}</span>"),
                class,
            )
        }
        _ => (badge(&v.status), v.status.label()),
    }
}

/// The flag of validity warnings (`warning::flag`), or nothing without any.
fn warn_badge(flag: &str) -> String {
    if flag.is_empty() {
        String::new()
    } else {
        format!("<span class=\"badge warn\">{}</span>", escape(flag))
    }
}

fn verdict_row(out: &mut String, c: &ChannelVerdict) {
    let status = c.status.label();
    let _ = write!(
        out,
        "<tr><td class=\"name\"><a href=\"#ch-{0}\">{0}</a></td><td class=\"{status}\">{status}</td>",
        escape(&c.channel)
    );
    for metric in &METRICS {
        let failed = c.failures.iter().any(|f| metric.owns(&f.metric));
        let value = c.metrics.as_ref().map_or("–".into(), |m| {
            let shown = metric.shown(m);
            match (metric.detail)(m) {
                Some(detail) => format!("{shown} {detail}"),
                None => shown,
            }
        });
        let limit = (metric.limit)(&c.limits)
            .map(|l| format!("<br><small>{}</small>", escape(&metric.bound.limit_text(l))))
            .unwrap_or_default();
        let class = if failed { " class=\"bad\"" } else { "" };
        let _ = write!(out, "<td{class}>{}{limit}</td>", escape(&value));
    }
    let mut why: Vec<String> = c.failures.iter().map(|f| escape(&f.reason)).collect();
    if let Status::Error(message) = &c.status {
        why.push(escape(message));
    }
    why.extend(
        c.notes
            .iter()
            .map(|n| format!("<small>{}</small>", escape(n))),
    );
    let _ = writeln!(out, "<td class=\"name\">{}</td></tr>", why.join("<br>"));
}

/// Flattens JSON into dotted keys and displayed values.
fn flatten(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, String)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                flatten(&key(k), v, out);
            }
        }
        serde_json::Value::Array(items) if items.iter().any(|v| v.is_object()) => {
            for (i, v) in items.iter().enumerate() {
                flatten(&key(&i.to_string()), v, out);
            }
        }
        serde_json::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// The channel's plot: both builds with their difference, or the one build that has a trace.
fn channel_plot(report: &ScenarioReport, channel: &str) -> String {
    let axes = Axes {
        title: channel,
        x_label: "time [s]",
        y_label: channel,
        log_x: false,
        log_y: false,
    };
    let series: Vec<Series> = [report.reference, report.candidate]
        .iter()
        .filter_map(|b| {
            let s = b.outcome.as_ref().ok()?.signal(channel)?;
            Some(Series {
                label: b.name,
                x: s.time,
                y: s.values,
            })
        })
        .collect();
    let svg = match series.as_slice() {
        [r, c] => overlay_with_difference(&axes, *r, *c),
        [] => return "<p>No build has a trace of this channel.</p>\n".into(),
        one => line_chart(&axes, one),
    };
    match svg {
        Ok(svg) => format!("<div class=\"plot\">{svg}</div>\n"),
        Err(e) => format!("<p class=\"error\">Plot: {}</p>\n", escape(&e.to_string())),
    }
}

/// report.html of one scenario.
pub fn scenario_html(report: &ScenarioReport) -> String {
    let v = report.verdict;
    let mut body = String::new();
    let flag = warning::flag(&v.validity);
    let _ = writeln!(
        body,
        "<h1>{} {}</h1>",
        escape(&v.scenario),
        format!("{} {}", verdict_badge(v).0, warn_badge(&flag)).trim_end()
    );
    if let Some(reading) = v.linearisation_reading() {
        let _ = writeln!(
            body,
            "<p><b>Linearisation check</b>: one build runs the car linearised at static \
             equilibrium and the car has nonlinear parts, so this comparison measures where the \
             linear model holds; a departure is the car's physics and does not fail the run. \
             {}.</p>",
            escape(&reading)
        );
    }
    let _ = writeln!(
        body,
        "<p>Reference build <b>{}</b>, candidate build <b>{}</b>, multibody substep h_sub = {} s. \
         <a href=\"traces.csv\">traces.csv</a> · <a href=\"{}index.html\">all scenarios</a></p>",
        escape(&v.reference),
        escape(&v.candidate),
        format_value(v.h_sub),
        // One `../` per level of the report's folder below the index.
        "../".repeat(report.folder.split('/').count())
    );
    let mut warnings: Vec<String> = warning::merge(&v.validity)
        .iter()
        .map(|w| {
            format!(
                "{} {}: {}",
                warn_badge("!"),
                escape(&w.to_string()),
                escape(w.kind.meaning())
            )
        })
        .collect();
    if let Status::Error(message) = &v.status {
        warnings.push(escape(message));
    }
    warnings.extend(v.warnings.iter().map(|w| escape(w)));
    warnings.extend(report.warnings.iter().map(|w| escape(w)));
    if !warnings.is_empty() {
        body.push_str("<h2>Warnings</h2>\n<ul>\n");
        for w in warnings {
            let _ = writeln!(body, "<li>{w}</li>");
        }
        body.push_str("</ul>\n");
    }

    if !v.build_errors.is_empty() {
        body.push_str(
            "<h2>Build errors</h2>\n<table>\n<tr><th class=\"name\">build</th>\
             <th class=\"name\">kind</th><th>time [s]</th><th class=\"name\">body</th>\
             <th class=\"name\">what</th></tr>\n",
        );
        for e in &v.build_errors {
            let fields = e.fields();
            let field = |name: &str| {
                fields
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map_or(String::new(), |(_, value)| escape(value))
            };
            let _ = writeln!(
                body,
                "<tr><td class=\"name\">{}</td><td class=\"name error\">{}</td><td>{}</td>\
                 <td class=\"name\">{}</td><td class=\"name\">{}</td></tr>",
                escape(e.build()),
                field("kind"),
                field("time"),
                field("body"),
                field("what")
            );
        }
        body.push_str("</table>\n");
    }

    body.push_str(
        "<h2>Verdict per channel</h2>\n<table>\n<tr><th class=\"name\">channel</th><th>status</th>",
    );
    for metric in &METRICS {
        let _ = write!(body, "<th>{}</th>", escape(&metric.heading()));
    }
    body.push_str("<th class=\"name\">reasons</th></tr>\n");
    for c in &v.channels {
        verdict_row(&mut body, c);
    }
    body.push_str("</table>\n");

    let mut settings = Vec::new();
    flatten("", report.settings, &mut settings);
    if !settings.is_empty() {
        body.push_str("<h2>Scenario settings</h2>\n<table>\n");
        for (key, value) in settings {
            let _ = writeln!(
                body,
                "<tr><td class=\"name\">{}</td><td class=\"name\">{}</td></tr>",
                escape(&key),
                escape(&value)
            );
        }
        body.push_str("</table>\n");
    }

    body.push_str("<h2>Channels</h2>\n");
    for c in &v.channels {
        let _ = writeln!(
            body,
            "<section id=\"ch-{0}\">\n<h3>{0} {1}</h3>",
            escape(&c.channel),
            badge(&c.status)
        );
        body.push_str(&channel_plot(report, &c.channel));
        body.push_str("</section>\n");
    }
    page(&format!("twincar: {}", v.scenario), &body)
}

/// index.html over scenarios: each row's verdict, channel counts and link (relative path).
pub(crate) fn index_html(rows: &[(&ScenarioVerdict, String)]) -> String {
    let mut body = String::from("<h1>twincar comparison</h1>\n");
    let counts = Counts::of(rows.iter().map(|(v, _)| *v));
    let _ = writeln!(body, "<p>{}.</p>", escape(&counts.to_string()));
    body.push_str(
        "<table>\n<tr><th class=\"name\">scenario</th><th>verdict</th><th>warning</th>\
         <th>channels passed</th><th class=\"name\">builds</th><th class=\"name\">message</th></tr>\n",
    );
    for (v, link) in rows {
        let passed = v
            .channels
            .iter()
            .filter(|c| c.status == Status::Pass)
            .count();
        let message = match (&v.status, v.linearisation_reading()) {
            (Status::Error(m), _) => escape(m),
            (_, Some(reading)) => escape(&reading),
            (Status::Fail, None) => {
                let failing: Vec<String> = v
                    .channels
                    .iter()
                    .filter(|c| c.status != Status::Pass)
                    .map(|c| escape(&c.channel))
                    .collect();
                format!("failing: {}", failing.join(", "))
            }
            (Status::Pass, None) => String::new(),
        };
        let class = verdict_badge(v).1;
        let label = match v.check {
            Check::Equation => v.label().to_string(),
            Check::Linearisation => format!("{} (linearisation)", v.label()),
        };
        let flag = warning::flag(&v.validity);
        // The flag's cell names the warnings in full on hover.
        let warned = if flag.is_empty() {
            "<td>-</td>".to_string()
        } else {
            let lines: Vec<String> = warning::merge(&v.validity)
                .iter()
                .map(ToString::to_string)
                .collect();
            format!(
                "<td class=\"warn\" title=\"{}\">{}</td>",
                escape(&lines.join("\n")),
                escape(&flag)
            )
        };
        let _ = writeln!(
            body,
            "<tr><td class=\"name\"><a href=\"{}\">{}</a></td><td class=\"{class}\">{label}</td>\
             {warned}<td>{passed}/{}</td><td class=\"name\">{} vs {}</td><td class=\"name\">{message}</td></tr>",
            escape(link),
            escape(&v.scenario),
            v.channels.len(),
            escape(&v.reference),
            escape(&v.candidate),
        );
    }
    body.push_str("</table>\n");
    page("twincar comparison", &body)
}
