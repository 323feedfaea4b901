//! The interactive plots of a report page: the page's data (each channel's decimated time traces
//! of both builds and their difference, and their PSDs) as JSON in the page, drawn by the
//! vendored uPlot (MIT, `assets/uPlot.LICENSE`) and `assets/page.js`, all inlined so that a page
//! opens from the file system with no network.

use super::plot::decimate;
use super::Columns;
use serde::Serialize;

/// uPlot 1.6.32 (<https://github.com/leeoniya/uPlot>), its licence, and the page's own script.
const UPLOT_JS: &str = include_str!("assets/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("assets/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("assets/uPlot.LICENSE");
const PAGE_JS: &str = include_str!("assets/page.js");

/// Pixel columns the time plots are decimated to: two samples each, one column per pixel of a
/// plot (at most 1100 px wide less its axis) however long the run. A 52 s run at 1 kHz keeps 2 000
/// of its 52 000 samples per trace; zooming in shows the columns magnified, the samples are in
/// traces.csv.
pub(crate) const COLUMNS: usize = 1000;

/// The highest frequency the PSD views show, Hz: ride and wheel hop lie well below (1–15 Hz).
const PSD_MAX_HZ: f64 = 100.0;

/// Samples per Welch segment at most: 4 096 at 1 kHz resolves 0.24 Hz.
const PSD_SEGMENT: usize = 4096;

/// An array as the page carries it: `value = o + s × code` for each little-endian u16 code in
/// `d` (base64), 65 535 a gap. 1/65 534 of the array's range is finer than any screen draws, and
/// at 2.7 characters a sample a page of 18 channels of 52 s stays near 0.4 MB.
#[derive(Serialize)]
struct Encoded {
    o: f64,
    s: f64,
    d: String,
}

fn encode(values: &[f64]) -> Encoded {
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
    let mut bytes = Vec::with_capacity(2 * values.len());
    for &v in values {
        let code = if !v.is_finite() {
            65535
        } else if s == 0.0 {
            0
        } else {
            ((v - o) / s).round().clamp(0.0, 65534.0) as u16
        };
        bytes.extend(code.to_le_bytes());
    }
    Encoded {
        o,
        s,
        d: base64(&bytes),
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

#[derive(Serialize)]
struct PageData<'a> {
    builds: &'a [&'a str],
    x: Encoded,
    channels: Vec<ChannelData<'a>>,
}

#[derive(Serialize)]
struct ChannelData<'a> {
    name: &'a str,
    unit: &'a str,
    /// Significant digits the read-out shows.
    digits: usize,
    /// Each build's trace, then the difference when there are two.
    ys: Vec<Encoded>,
    psd: Option<PsdData>,
}

#[derive(Serialize)]
struct PsdData {
    f: Encoded,
    /// log10 of each build's PSD, then the difference's.
    ys: Vec<Encoded>,
}

/// Significant digits that show a value of size `scale` to `resolution`: at least 3, at most 7.
pub(crate) fn digits_for(scale: f64, resolution: f64) -> usize {
    if !(scale > 0.0 && resolution > 0.0) || !(scale / resolution).is_finite() {
        return 4;
    }
    ((scale / resolution).log10().ceil() as i64 + 1).clamp(3, 7) as usize
}

/// One-sided PSDs (Welch, Hann segments of up to [`PSD_SEGMENT`] samples) of `traces` on the
/// uniform `grid`, up to [`PSD_MAX_HZ`]; `None` when the run is too short for a spectrum (64
/// samples) or a trace has no power at all (a zero channel has nothing to show on log axes).
fn psd(grid: &[f64], traces: &[&[f64]]) -> Option<PsdData> {
    let n = grid.len();
    if n < 64 {
        return None;
    }
    let spacing = (grid[n - 1] - grid[0]) / (n - 1) as f64;
    let segment = PSD_SEGMENT.min(1 << (n / 2).ilog2());
    let spectra: Vec<_> = traces
        .iter()
        .map(|t| crate::road::psd::welch(t, spacing, segment))
        .collect();
    let first = spectra.first()?;
    let to = first.frequency.partition_point(|&f| f <= PSD_MAX_HZ).max(2);
    let mut ys = Vec::new();
    for s in &spectra {
        let logs: Vec<f64> = s.psd[1..to].iter().map(|p| p.log10()).collect();
        if !logs.iter().any(|v| v.is_finite()) {
            return None;
        }
        ys.push(encode(&logs));
    }
    Some(PsdData {
        f: encode(&first.frequency[1..to]),
        ys,
    })
}

/// The `<style>` and `<script>` elements that draw a page's plots from `columns`: uPlot, its
/// licence, the data and the page's script. `digits` gives each channel's read-out digits.
pub(crate) fn scripts(columns: &Columns, digits: impl Fn(&str) -> usize) -> String {
    let grid = &columns.grid;
    let range = (grid[0], grid[grid.len() - 1]);
    let mut out_x = Vec::new();
    let channels = columns
        .channels
        .iter()
        .filter_map(|c| {
            let mut traces: Vec<&[f64]> = c.per_build.iter().flatten().map(Vec::as_slice).collect();
            if traces.len() != columns.builds.len() {
                return None;
            }
            traces.extend(c.diff.as_deref());
            let (x, ys) = decimate(grid, &traces, COLUMNS, range, false);
            out_x = x;
            Some(ChannelData {
                name: c.name,
                unit: c.unit,
                digits: digits(c.name),
                ys: ys.iter().map(|y| encode(y)).collect(),
                psd: psd(grid, &traces),
            })
        })
        .collect();
    let data = PageData {
        builds: &columns.builds,
        x: encode(&out_x),
        channels,
    };
    // serde_json escapes no '<', so "</script>" in a name could end the element: escape it.
    let json = serde_json::to_string(&data)
        .unwrap_or_else(|_| "{}".into())
        .replace('<', "\\u003c");
    format!(
        "<style>{UPLOT_CSS}</style>\n<script>/*\n{UPLOT_LICENSE}*/\n{UPLOT_JS}</script>\n\
         <script type=\"application/json\" id=\"twincar-data\">{json}</script>\n\
         <script>{PAGE_JS}</script>\n"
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

    #[test]
    fn encoding_keeps_the_extremes_and_marks_gaps() {
        let e = encode(&[-2.0, 0.5, f64::NAN, 3.0]);
        assert_eq!(e.o, -2.0);
        assert!((e.s * 65534.0 - 5.0).abs() < 1e-12);
        // Codes 0, 32767 (0.5 is 2.5/5 of the range), 65535 (gap), 65534.
        let expected: Vec<u8> = [0u16, 32767, 65535, 65534]
            .iter()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        assert_eq!(e.d, base64(&expected));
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
