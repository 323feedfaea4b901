//! The HTML pages: a report per compared pair (verdict table, settings, warnings, the
//! interactive plots of every channel and the worst channel's static SVG) and an index over them;
//! their style and scripts are the report's `assets/`.

use super::plot::{overlay_with_difference, Axes, Series};
use super::provenance;
use super::{live, sine, Columns, ScenarioReport};
use crate::compare::{
    format_against, format_limit, ChannelVerdict, Check, Counts, ScenarioVerdict, Status, METRICS,
};
use crate::warning;
use std::fmt::Write;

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

/// A page `root` (a relative path, "" or "../…") below the report's root, which holds the style.
fn page(title: &str, body: &str, root: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{}</title>\n<link rel=\"stylesheet\" href=\"{root}{}/report.css\">\n</head>\n\
         <body>\n{body}</body>\n</html>\n",
        escape(title),
        super::ASSETS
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
            let shown = metric.shown_against(m, &c.limits);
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

/// The static chart of one channel (both builds, their difference below), shown where the page's
/// script does not run: for the comparison's worst channel only, since 18 of them would double a
/// page (50 kB each) and the whole report's 20 MB budget holds the interactive data instead.
fn static_plot(report: &ScenarioReport, channel: &str) -> String {
    let unit = crate::channels::unit_of(channel).unwrap_or("");
    let y_label = format!("{channel} [{unit}]");
    let axes = Axes {
        title: channel,
        x_label: "time [s]",
        y_label: &y_label,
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
    let [r, c] = series.as_slice() else {
        return String::new();
    };
    match overlay_with_difference(&axes, *r, *c) {
        Ok(svg) => format!(
            "<div class=\"static\"><p>The worst channel, drawn without the page's script:</p>\
             {svg}</div>\n"
        ),
        Err(_) => String::new(),
    }
}

/// The channel's plot containers, which the page's script fills: both builds over time, their
/// difference below on its own axis, and their PSDs.
fn channel_plot(has_data: bool, traces: &str) -> String {
    if has_data {
        format!(
            "<div class=\"chart\"><div class=\"time\"></div><div class=\"diff\"></div>\
             <div class=\"psd\"></div></div>\n<noscript><p>The plots are drawn by the page's \
             script; the samples are in <a href=\"{traces}\">traces.csv</a>.</p></noscript>\n"
        )
    } else {
        "<p>No build has a trace of this channel.</p>\n".into()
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
    // The substep only where a multibody build takes part: its limits' defaults are sized by it.
    let substep = if v.h_sub > 0.0 {
        format!(", multibody substep h_sub = {} s", format_limit(v.h_sub))
    } else {
        String::new()
    };
    // One `../` per level of the report's folder below the index; the scenario's folder, which
    // holds traces.csv and the builds' plotted traces, is the first level.
    let depth = report.folder.split('/').count();
    let root = "../".repeat(depth);
    let scenario = "../".repeat(depth - 1);
    let traces = format!("{scenario}traces.csv");
    let _ = writeln!(
        body,
        "<p>Reference build <b>{}</b>, candidate build <b>{}</b>{substep}. \
         <a href=\"{traces}\">traces.csv</a> (every build's samples) · <a href=\"{root}index.html\">all \
         scenarios</a></p>\n<p class=\"hint\">Plots: drag to zoom (every channel's time axis \
         follows), wheel to zoom, shift-drag to pan, double-click to reset, click a legend entry \
         to hide its trace; the cursor's values show in the legends. Plotted traces keep every \
         peak of a {}-column display.</p>",
        escape(&v.reference),
        escape(&v.candidate),
        live::COLUMNS,
    );
    body.push_str(&provenance_line());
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

    tolerances_table(&mut body, v);
    let columns = Columns::of(report);
    if let (Some(frequency), Some(columns)) = (report.excitation, &columns) {
        excitation_table(&mut body, v, columns, frequency);
    }

    let mut settings = Vec::new();
    flatten("", report.settings, &mut settings);
    // Unset keys (null: the default applies) say nothing; the tolerances applied are above.
    settings.retain(|(key, value)| value != "null" && !key.starts_with("tolerance"));
    if !settings.is_empty() {
        body.push_str(
            "<details><summary>Scenario settings: the vehicle's parameters, the road and speed, \
             the builds' settings</summary>\n<table>\n",
        );
        for (key, value) in settings {
            let _ = writeln!(
                body,
                "<tr><td class=\"name\">{}</td><td class=\"name\">{}</td></tr>",
                escape(&key),
                escape(&value)
            );
        }
        body.push_str("</table>\n</details>\n");
    }

    let worst = worst_nrmse(v).map(|(c, _, _)| c);
    body.push_str("<h2>Channels</h2>\n");
    for c in &v.channels {
        let unit = crate::channels::unit_of(&c.channel).unwrap_or("");
        let shown_unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", escape(unit))
        };
        let _ = writeln!(
            body,
            "<section id=\"ch-{0}\">\n<h3>{0}{shown_unit} {1}</h3>\n<div id=\"live-{0}\">",
            escape(&c.channel),
            badge(&c.status)
        );
        let has_data = columns.as_ref().is_some_and(|all| {
            all.channels
                .iter()
                .any(|k| k.name == c.channel && k.per_build.iter().all(Option::is_some))
        });
        body.push_str(&channel_plot(has_data, &traces));
        if worst.is_some_and(|w| w.channel == c.channel) {
            body.push_str(&static_plot(report, &c.channel));
        }
        body.push_str("</div>\n</section>\n");
    }
    if let Some(columns) = &columns {
        body.push_str(&live::scripts(
            columns,
            |name| read_out_digits(v, columns, name),
            &root,
            &scenario,
        ));
    }
    page(&format!("twincar: {}", v.scenario), &body, &root)
}

/// The limits each channel was judged by, as resolved from the scenario's tolerances and the
/// defaults: one row per channel, one column per limit.
fn tolerances_table(body: &mut String, v: &ScenarioVerdict) {
    let rows: Vec<(&str, Vec<(String, String)>)> = v
        .channels
        .iter()
        .map(|c| {
            let mut fields = Vec::new();
            flatten(
                "",
                &serde_json::to_value(&c.limits).unwrap_or_default(),
                &mut fields,
            );
            for (_, value) in &mut fields {
                if let Ok(x) = value.parse::<f64>() {
                    *value = format_limit(x);
                } else if value == "null" {
                    *value = "not checked".into();
                }
            }
            (c.channel.as_str(), fields)
        })
        .collect();
    let Some((_, first)) = rows.first() else {
        return;
    };
    body.push_str(
        "<details><summary>Tolerances applied</summary>\n<p>Each channel's limits as resolved from the scenario's \
         <code>[tolerance]</code> tables and the defaults (in the channel's unit, seconds or a \
         ratio as in the verdict table).</p>\n<table>\n<tr><th class=\"name\">channel</th>",
    );
    for (key, _) in first {
        let _ = write!(body, "<th>{}</th>", escape(key));
    }
    body.push_str("</tr>\n");
    for (channel, fields) in &rows {
        let _ = write!(body, "<tr><td class=\"name\">{}</td>", escape(channel));
        for (_, value) in fields {
            let _ = write!(body, "<td>{}</td>", escape(value));
        }
        body.push_str("</tr>\n");
    }
    body.push_str("</table>\n</details>\n");
}

/// Each channel's response at a sine road's excitation frequency: both builds' amplitudes, the
/// candidate's gain and phase against the reference (over the whole periods of the compared
/// span, [`sine::gain_phase`]).
fn excitation_table(body: &mut String, v: &ScenarioVerdict, columns: &Columns, frequency: f64) {
    let [r, c] = columns.builds.as_slice() else {
        return;
    };
    let _ = writeln!(
        body,
        "<h2>Response at the excitation frequency, {} Hz</h2>\n<p>The road is one sine: each \
         channel fitted with a sine of its frequency (least squares over whole periods of the \
         compared span). The phase is positive where {} leads {}.</p>\n<table>\n<tr>\
         <th class=\"name\">channel</th><th>amplitude, {r}</th><th>amplitude, {c}</th>\
         <th>gain {c} / {r}</th><th>phase [°]</th></tr>",
        format_limit(frequency),
        escape(c),
        escape(r),
        r = escape(r),
        c = escape(c),
    );
    for column in &columns.channels {
        let ([Some(reference), Some(candidate)], Some(channel)) = (
            column.per_build.as_slice(),
            v.channels.iter().find(|k| k.channel == column.name),
        ) else {
            continue;
        };
        let unit = if column.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", escape(column.unit))
        };
        // Each figure with the digits that tell it from its counterpart: the two amplitudes
        // apart, the gain from 1, the phase from 0.
        let cells = match sine::gain_phase(&columns.grid, reference, candidate, frequency) {
            Some(x) => format!(
                "<td>{}{unit}</td><td>{}{unit}</td><td>{}</td><td>{}</td>",
                format_against(x.reference, Some(x.candidate)),
                format_against(x.candidate, Some(x.reference)),
                format_against(x.gain, Some(1.0)),
                format_against(x.phase.to_degrees(), Some(0.0)),
            ),
            None => "<td colspan=\"4\">no response at this frequency</td>".into(),
        };
        let _ = writeln!(
            body,
            "<tr><td class=\"name\">{}</td>{cells}</tr>",
            escape(&channel.channel)
        );
    }
    body.push_str("</table>\n");
}

/// Significant digits of a channel's plot read-out: enough to show its absolute-error limit
/// (or its floor) against the size of its trace.
fn read_out_digits(v: &ScenarioVerdict, columns: &Columns, name: &str) -> usize {
    let Some(verdict) = v.channels.iter().find(|c| c.channel == name) else {
        return 4;
    };
    let scale = columns
        .channels
        .iter()
        .find(|c| c.name == name)
        .map_or(0.0, |c| {
            c.per_build
                .iter()
                .flatten()
                .flatten()
                .fold(0.0_f64, |m, x| m.max(x.abs()))
        });
    let resolution = verdict.limits.max_abs_error.unwrap_or(verdict.limits.floor);
    live::digits_for(scale, resolution)
}

/// Where the page comes from: twincar's version and commit, the time of the run, the machine.
fn provenance_line() -> String {
    format!(
        "<p><small>{} · run {} · on {}</small></p>\n",
        escape(&provenance::version()),
        escape(&provenance::now_utc()),
        escape(&provenance::machine())
    )
}

/// The index's filter box and sortable headings: rows sort by a cell's `data-v` (a number) or
/// its text; the filter keeps rows containing the typed text.
const INDEX_JS: &str = "<script>(function(){\
const t=document.getElementById('index'),rows=()=>[...t.rows].slice(1);\
document.getElementById('filter').addEventListener('input',e=>{const q=e.target.value.toLowerCase();\
for(const r of rows())r.style.display=r.textContent.toLowerCase().includes(q)?'':'none';});\
[...t.rows[0].cells].forEach((th,i)=>th.addEventListener('click',()=>{\
const up=th.dataset.dir!=='up';th.dataset.dir=up?'up':'down';\
const key=r=>{const c=r.cells[i],v=c.dataset.v;return v!==undefined?parseFloat(v):c.textContent.trim();};\
const sorted=rows().sort((a,b)=>{const x=key(a),y=key(b);\
const o=typeof x==='number'&&typeof y==='number'?x-y:String(x).localeCompare(String(y));return up?o:-o;});\
for(const r of sorted)t.tBodies[0].appendChild(r);}));})();</script>\n";

/// The channel whose NRMSE is largest against its limit, with that NRMSE and limit; `None` when
/// no channel has both. Only judged NRMSEs count: a zero channel's is not held to its limit
/// (a channel that passes over it was not judged by it).
fn worst_nrmse(v: &ScenarioVerdict) -> Option<(&ChannelVerdict, f64, f64)> {
    v.channels
        .iter()
        .filter_map(|c| Some((c, c.metrics.as_ref()?.nrmse, c.limits.nrmse?)))
        .filter(|(c, value, limit)| {
            value.is_finite()
                && *limit > 0.0
                && (value <= limit || c.failures.iter().any(|f| f.metric == "nrmse"))
        })
        .max_by(|a, b| (a.1 / a.2).total_cmp(&(b.1 / b.2)))
}

/// index.html over scenarios: each row's verdict, channel counts and link (relative path).
pub(crate) fn index_html(rows: &[(&ScenarioVerdict, String)]) -> String {
    let mut body = String::from("<h1>twincar comparison</h1>\n");
    let counts = Counts::of(rows.iter().map(|(v, _)| *v));
    let _ = writeln!(body, "<p>{}.</p>", escape(&counts.to_string()));
    body.push_str(&provenance_line());
    body.push_str(
        "<input class=\"filter\" id=\"filter\" placeholder=\"filter rows (any text)\">\
         <span class=\"hint\"> click a heading to sort</span>\n<table id=\"index\">\n<tr>\
         <th class=\"name sort\">scenario</th><th class=\"sort\">verdict</th>\
         <th class=\"sort\">warning</th><th class=\"sort\">channels passed</th>\
         <th class=\"name sort\">worst channel</th><th class=\"sort\">worst NRMSE / limit</th>\
         <th class=\"name sort\">builds</th><th class=\"name sort\">message</th></tr>\n",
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
        let (worst_channel, worst_nrmse) = match worst_nrmse(v) {
            Some((c, value, limit)) => {
                let ratio = value / limit;
                let class = if ratio > 1.0 { " class=\"bad\"" } else { "" };
                (
                    format!(
                        "<a href=\"{}#ch-{1}\">{1}</a>",
                        escape(link),
                        escape(&c.channel)
                    ),
                    format!(
                        "<td data-v=\"{ratio}\"{class}>{} <small>≤ {}</small></td>",
                        format_against(value, Some(limit)),
                        format_limit(limit)
                    ),
                )
            }
            None => ("–".into(), "<td data-v=\"-1\">–</td>".into()),
        };
        let _ = writeln!(
            body,
            "<tr><td class=\"name\"><a href=\"{}\">{}</a></td><td class=\"{class}\">{label}</td>\
             {warned}<td data-v=\"{}\">{passed}/{}</td><td class=\"name\">{worst_channel}</td>{worst_nrmse}\
             <td class=\"name\">{} vs {}</td><td class=\"name\">{message}</td></tr>",
            escape(link),
            escape(&v.scenario),
            passed as f64 / v.channels.len().max(1) as f64,
            v.channels.len(),
            escape(&v.reference),
            escape(&v.candidate),
        );
    }
    body.push_str("</table>\n");
    body.push_str(INDEX_JS);
    page("twincar comparison", &body, "")
}
