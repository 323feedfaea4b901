//! The interactive plots of a report: each build's decimated time traces and PSDs, written once
//! per scenario as `builds/<build>.js` (a script that stores them in `window.twincarBuilds`:
//! fetch() is blocked on file://, a `<script src>` is not), and each pair page's own difference
//! and its PSD as JSON in the page. They are drawn by the vendored uPlot (MIT,
//! `assets/uPlot.LICENSE`) and `assets/page.js`, written once into the report's `assets/`, so a
//! page opens from the file system with no network.

use super::plot::decimate;
use super::Columns;
use serde::Serialize;
use std::collections::BTreeMap;

/// The files of the report's `assets/` folder: uPlot 1.6.32 (<https://github.com/leeoniya/uPlot>)
/// and its licence, the pages' style and the page's own script.
pub(crate) const ASSET_FILES: [(&str, &str); 5] = [
    (
        "uPlot.iife.min.js",
        include_str!("assets/uPlot.iife.min.js"),
    ),
    ("uPlot.min.css", include_str!("assets/uPlot.min.css")),
    ("uPlot.LICENSE", include_str!("assets/uPlot.LICENSE")),
    ("report.css", include_str!("assets/report.css")),
    ("page.js", include_str!("assets/page.js")),
];

/// Pixel columns the time plots are decimated to: two samples each, one column per pixel of a
/// plot (at most 1100 px wide less its axis) however long the run. A 52 s run at 1 kHz keeps 2 000
/// of its 52 000 samples per trace; zooming in shows the columns magnified, the samples are in
/// traces.csv.
pub(crate) const COLUMNS: usize = 1000;

/// The highest frequency the PSD views show, Hz: ride and wheel hop lie well below (1–15 Hz).
const PSD_MAX_HZ: f64 = 100.0;

/// Samples per Welch segment at most: 4 096 at 1 kHz resolves 0.24 Hz.
const PSD_SEGMENT: usize = 4096;

/// An array as a page's data carries it: `value = o + s × code` for the `n` u16 codes from
/// index `i` of its [`Pack`], 65 535 a gap. 1/65 534 of the array's range is finer than any
/// screen draws.
#[derive(Serialize)]
struct Encoded {
    o: f64,
    s: f64,
    i: usize,
    n: usize,
}

/// The codes of every array of one file of page data, stored as one zlib stream (base64): each
/// array's codes as differences from the previous code (mod 2¹⁶, the first as it is), all low
/// bytes then all high bytes. Decimated traces change little from sample to sample, so the
/// differences' high bytes are nearly all 0 or 255 and deflate well: the report's plotted
/// traces took 9.5 MB as plain base64 codes and 4.1 MB packed, measured over the shipped
/// scenarios.
#[derive(Default)]
struct Pack {
    codes: Vec<u16>,
}

impl Pack {
    fn add(&mut self, values: &[f64]) -> Encoded {
        let (lo, hi) = values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (o, s) = if lo.is_finite() && hi > lo {
            (lo, (hi - lo) / 65534.0)
        } else {
            (if lo.is_finite() { lo } else { 0.0 }, 0.0)
        };
        let i = self.codes.len();
        let mut previous = 0u16;
        for &v in values {
            let code = if !v.is_finite() {
                65535
            } else if s == 0.0 {
                0
            } else {
                ((v - o) / s).round().clamp(0.0, 65534.0) as u16
            };
            self.codes.push(code.wrapping_sub(previous));
            previous = code;
        }
        Encoded {
            o,
            s,
            i,
            n: values.len(),
        }
    }

    /// The packed codes: zlib of the low bytes then the high bytes, in base64.
    fn finish(self) -> String {
        use std::io::Write;
        let planes: Vec<u8> = (self.codes.iter().map(|c| c.to_le_bytes()[0]))
            .chain(self.codes.iter().map(|c| c.to_le_bytes()[1]))
            .collect();
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        // Writing into memory cannot fail.
        let _ = z.write_all(&planes);
        base64(&z.finish().unwrap_or_default())
    }
}

/// Standard base64 with padding (what the browser's `atob` reads).
fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(TABLE[(n >> (18 - 6 * k)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// One build's plotted traces in a scenario (`builds/<build>.js`): the decimated time grid, and
/// per channel its decimated trace and the log10 of its PSD on the frequencies `f`.
#[derive(Serialize)]
struct BuildData<'a> {
    /// The [`Pack`] the arrays index.
    codes: String,
    x: Encoded,
    f: Option<Encoded>,
    channels: BTreeMap<&'a str, Plotted>,
}

/// A decimated trace and, when it has power, the log10 of its PSD.
#[derive(Serialize)]
struct Plotted {
    y: Encoded,
    psd: Option<Encoded>,
}

/// A pair page's data: its builds (whose traces the page loads from `builds/`), and per channel
/// the difference candidate − reference (computed on the full traces, then decimated onto `x`)
/// and its PSD on `f`.
#[derive(Serialize)]
struct PageData<'a> {
    builds: &'a [&'a str],
    /// The [`Pack`] the arrays index.
    codes: String,
    x: Encoded,
    f: Option<Encoded>,
    channels: Vec<ChannelData<'a>>,
}

#[derive(Serialize)]
struct ChannelData<'a> {
    name: &'a str,
    unit: &'a str,
    /// Significant digits the read-out shows.
    digits: usize,
    diff: Option<Plotted>,
}

/// Significant digits that show a value of size `scale` to `resolution`: at least 3, at most 7.
pub(crate) fn digits_for(scale: f64, resolution: f64) -> usize {
    if !(scale > 0.0 && resolution > 0.0) || !(scale / resolution).is_finite() {
        return 4;
    }
    ((scale / resolution).log10().ceil() as i64 + 1).clamp(3, 7) as usize
}

/// Decimates `traces` on the uniform `grid` to [`COLUMNS`] pixel columns and encodes each with
/// the log10 of its one-sided PSD (Welch, Hann segments of up to [`PSD_SEGMENT`] samples) up to
/// [`PSD_MAX_HZ`]: the grid's decimated abscissae, the PSDs' frequencies (`None` when the run is
/// too short for a spectrum, 64 samples, or there is no trace) and per trace its [`Plotted`], whose
/// PSD is `None` when the trace has no power at all (a zero channel has nothing to show on log
/// axes).
fn plotted(
    pack: &mut Pack,
    grid: &[f64],
    traces: &[&[f64]],
) -> (Encoded, Option<Encoded>, Vec<Plotted>) {
    let n = grid.len();
    let (x, ys) = decimate(grid, traces, COLUMNS, (grid[0], grid[n - 1]), false);
    let spacing = (grid[n - 1] - grid[0]) / (n - 1).max(1) as f64;
    let segment = (n >= 64).then(|| PSD_SEGMENT.min(1 << (n / 2).ilog2()));
    let x = pack.add(&x);
    let mut frequencies = None;
    let plotted = ys
        .iter()
        .zip(traces)
        .map(|(y, full)| {
            let y = pack.add(y);
            let psd = segment.and_then(|m| {
                let s = crate::road::psd::welch(full, spacing, m);
                let to = s.frequency.partition_point(|&f| f <= PSD_MAX_HZ).max(2);
                if frequencies.is_none() {
                    frequencies = Some(pack.add(&s.frequency[1..to]));
                }
                let logs: Vec<f64> = s.psd[1..to].iter().map(|p| p.log10()).collect();
                logs.iter().any(|v| v.is_finite()).then(|| pack.add(&logs))
            });
            Plotted { y, psd }
        })
        .collect();
    (x, frequencies, plotted)
}

/// JSON for a page, with '<' escaped (serde_json escapes none, so "</script>" in a name could
/// end the element it sits in).
fn json(value: &impl Serialize) -> String {
    serde_json::to_string(value)
        .unwrap_or_else(|_| "{}".into())
        .replace('<', "\\u003c")
}

/// `builds/<build>.js` of build `k` of a scenario's `columns`: its decimated traces and PSDs.
pub(crate) fn build_script(columns: &Columns, k: usize) -> String {
    let present: Vec<(&str, &[f64])> = columns
        .channels
        .iter()
        .filter_map(|c| Some((c.name, c.per_build[k].as_deref()?)))
        .collect();
    let traces: Vec<&[f64]> = present.iter().map(|(_, t)| *t).collect();
    let mut pack = Pack::default();
    let (x, f, plotted) = plotted(&mut pack, &columns.grid, &traces);
    let data = BuildData {
        codes: pack.finish(),
        x,
        f,
        channels: present.iter().map(|(n, _)| *n).zip(plotted).collect(),
    };
    format!(
        "(window.twincarBuilds = window.twincarBuilds || {{}})[{}] = {};\n",
        json(&columns.builds[k]),
        json(&data)
    )
}

/// The elements that draw a pair page's plots from `columns` (the pair's): uPlot's style, uPlot,
/// its builds' traces (in `<scenario>builds/`), the page's difference data and the page's script
/// (in `<root>assets/`); `root` and `scenario` are the relative paths from the page to the
/// report's root and to its scenario's folder. `digits` gives each channel's read-out digits.
pub(crate) fn scripts(
    columns: &Columns,
    digits: impl Fn(&str) -> usize,
    root: &str,
    scenario: &str,
) -> String {
    let drawn: Vec<_> = columns
        .channels
        .iter()
        .filter(|c| c.per_build.iter().all(Option::is_some))
        .collect();
    let diffs: Vec<&[f64]> = drawn.iter().filter_map(|c| c.diff.as_deref()).collect();
    let mut pack = Pack::default();
    let (x, f, mut plotted) = plotted(&mut pack, &columns.grid, &diffs);
    plotted.reverse();
    let channels = drawn
        .iter()
        .map(|c| ChannelData {
            name: c.name,
            unit: c.unit,
            digits: digits(c.name),
            diff: c.diff.as_ref().and_then(|_| plotted.pop()),
        })
        .collect();
    let data = PageData {
        builds: &columns.builds,
        codes: pack.finish(),
        x,
        f,
        channels,
    };
    let builds: String = columns
        .builds
        .iter()
        .map(|b| {
            format!(
                "<script src=\"{scenario}{}/{}\"></script>\n",
                super::BUILDS,
                super::html::escape(&super::build_script(b))
            )
        })
        .collect();
    let assets = format!("{root}{}", super::ASSETS);
    format!(
        "<link rel=\"stylesheet\" href=\"{assets}/uPlot.min.css\">\n\
         <script src=\"{assets}/uPlot.iife.min.js\"></script>\n{builds}\
         <script type=\"application/json\" id=\"twincar-data\">{}</script>\n\
         <script src=\"{assets}/page.js\"></script>\n",
        json(&data)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard_alphabet_and_padding() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    /// The codes a [`Pack`] holds, unpacked as page.js does: base64, inflate, the two byte
    /// planes joined, the differences summed.
    fn unpacked(packed: &str, e: &Encoded) -> Vec<u16> {
        use std::io::Read;
        const TABLE: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let sextets: Vec<u32> = packed
            .bytes()
            .filter(|&b| b != b'=')
            .map(|b| TABLE.find(b as char).unwrap() as u32)
            .collect();
        let bytes: Vec<u8> = sextets
            .chunks(4)
            .flat_map(|c| {
                let n = c
                    .iter()
                    .enumerate()
                    .fold(0, |n, (k, s)| n | s << (18 - 6 * k));
                (0..c.len() - 1).map(move |k| (n >> (16 - 8 * k)) as u8)
            })
            .collect();
        let mut planes = Vec::new();
        flate2::read::ZlibDecoder::new(&bytes[..])
            .read_to_end(&mut planes)
            .unwrap();
        let half = planes.len() / 2;
        let mut code = 0u16;
        (e.i..e.i + e.n)
            .map(|k| {
                code = code.wrapping_add(u16::from_le_bytes([planes[k], planes[half + k]]));
                code
            })
            .collect()
    }

    #[test]
    fn packing_keeps_the_extremes_and_marks_gaps() {
        let mut pack = Pack::default();
        let before = pack.add(&[7.0, 7.0]);
        let e = pack.add(&[-2.0, 0.5, f64::NAN, 3.0]);
        assert_eq!((e.o, e.i, e.n), (-2.0, 2, 4));
        assert!((e.s * 65534.0 - 5.0).abs() < 1e-12);
        let packed = pack.finish();
        // A flat array is all code 0 at its value.
        assert_eq!((before.o, before.s), (7.0, 0.0));
        assert_eq!(unpacked(&packed, &before), [0, 0]);
        // Codes 0, 32767 (0.5 is 2.5/5 of the range), 65535 (gap), 65534.
        assert_eq!(unpacked(&packed, &e), [0, 32767, 65535, 65534]);
    }

    #[test]
    fn digits_resolve_the_tolerance() {
        // A 0.05 m trace held to 1e-5 m needs 5 significant digits to show the tolerance.
        assert_eq!(digits_for(0.05, 1e-5), 5);
        assert_eq!(digits_for(1.0, 0.5), 3);
        assert_eq!(digits_for(1.0, 1e-12), 7);
        assert_eq!(digits_for(0.0, 1e-3), 4);
    }
}
