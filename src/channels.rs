//! The output channels every build writes, with one name each, used unchanged in code, CSV, JSON
//! and plots.

use crate::vehicle::Corner;
use crate::warning::{Warning, WarningKind};

/// Number of channels besides `time`.
pub const N_CHANNELS: usize = 18;

/// Channel names in output order (after `time`).
pub const NAMES: [&str; N_CHANNELS] = [
    "heave",
    "roll",
    "pitch",
    "heave_acc",
    "roll_acc",
    "pitch_acc",
    "wheel_fl",
    "wheel_fr",
    "wheel_rl",
    "wheel_rr",
    "susp_fl",
    "susp_fr",
    "susp_rl",
    "susp_rr",
    "tyre_fl",
    "tyre_fr",
    "tyre_rl",
    "tyre_rr",
];

/// SI unit of each channel, in the order of [`NAMES`].
pub(crate) const UNITS: [&str; N_CHANNELS] = [
    "m", "rad", "rad", "m/s^2", "rad/s^2", "rad/s^2", "m", "m", "m", "m", "m", "m", "m", "m", "N",
    "N", "N", "N",
];

/// Column of body heave, m.
pub const HEAVE: usize = 0;
/// Column of body roll, rad (positive lifts the left side).
pub const ROLL: usize = 1;
/// Column of body pitch, rad (positive lowers the nose).
pub const PITCH: usize = 2;
/// Column of body heave acceleration, m/s².
pub const HEAVE_ACC: usize = 3;
/// Column of body roll acceleration, rad/s².
pub const ROLL_ACC: usize = 4;
/// Column of body pitch acceleration, rad/s².
pub const PITCH_ACC: usize = 5;

/// What a channel measures, read from its name by the project's channel naming convention
/// (`heave`, `roll_acc`, `wheel_fl`, …): the one place a channel's quantity is decided, for its
/// default floor and its geometric ratio (docs/metrics.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Body heave, m.
    Heave,
    /// Body roll, rad.
    Roll,
    /// Body pitch, rad.
    Pitch,
    /// Body heave acceleration, m/s².
    HeaveAcc,
    /// Body roll acceleration, rad/s².
    RollAcc,
    /// Body pitch acceleration, rad/s².
    PitchAcc,
    /// A corner's wheel heave, m.
    Wheel,
    /// A corner's suspension deflection, m.
    Susp,
    /// A corner's tyre load, N.
    Tyre,
}

impl Quantity {
    /// The quantity of the channel `name`: its first word, and `_acc` for a body acceleration;
    /// `None` for a name outside the convention (an external build's own channel).
    pub fn of(name: &str) -> Option<Quantity> {
        let first = name.split('_').next().unwrap_or(name);
        Some(match (first, name.ends_with("_acc")) {
            ("heave", false) => Quantity::Heave,
            ("roll", false) => Quantity::Roll,
            ("pitch", false) => Quantity::Pitch,
            ("heave", true) => Quantity::HeaveAcc,
            ("roll", true) => Quantity::RollAcc,
            ("pitch", true) => Quantity::PitchAcc,
            ("wheel", false) => Quantity::Wheel,
            ("susp", false) => Quantity::Susp,
            ("tyre", false) => Quantity::Tyre,
            _ => return None,
        })
    }
}

/// Column of a corner's wheel heave, m.
pub fn wheel(corner: Corner) -> usize {
    6 + corner.index()
}

/// Column of a corner's suspension deflection, m.
pub fn susp(corner: Corner) -> usize {
    10 + corner.index()
}

/// Column of a corner's total tyre load, N.
pub fn tyre(corner: Corner) -> usize {
    14 + corner.index()
}

/// The SI unit of a channel by name.
pub fn unit_of(name: &str) -> Option<&'static str> {
    index_of(name).map(|i| UNITS[i])
}

/// A CSV column header that carries its unit, `heave_acc [m/s^2]`: every CSV twincar writes names
/// its columns this way, so that a reader never has to look the unit up. Dimensionless columns
/// (counts, flags, names) are written bare.
pub fn column_header(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The name part of a header written by [`column_header`]: `heave_acc` of `heave_acc [m/s^2]`.
pub(crate) fn header_name(header: &str) -> &str {
    match header.strip_suffix(']').and_then(|h| h.rsplit_once(" [")) {
        Some((name, _)) => name,
        None => header,
    }
}

/// Index of a channel by name.
pub(crate) fn index_of(name: &str) -> Option<usize> {
    NAMES.iter().position(|n| *n == name)
}

/// One sample of every channel.
pub type Sample = [f64; N_CHANNELS];

/// The channels of one run on a uniform time grid, stored by channel so that metrics and plots
/// read contiguous slices.
#[derive(Debug, Clone, PartialEq)]
pub struct Traces {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// One column per channel, in the order of [`NAMES`], each as long as `time`.
    pub columns: Vec<Vec<f64>>,
    /// Validity warnings the run raised (lift-off and the like).
    pub warnings: Vec<Warning>,
}

impl Traces {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Traces {
            time: Vec::with_capacity(n),
            columns: (0..N_CHANNELS).map(|_| Vec::with_capacity(n)).collect(),
            warnings: Vec::new(),
        }
    }

    /// Appends one sample of every channel at `time`.
    pub fn push(&mut self, time: f64, sample: &Sample) {
        self.time.push(time);
        for (col, v) in self.columns.iter_mut().zip(sample) {
            col.push(*v);
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the run holds no sample.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The column of the channel `name`, if there is such a channel.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        index_of(name).map(|i| self.columns[i].as_slice())
    }

    /// Records a warning for every corner whose total tyre load goes below zero: the wheel would
    /// leave the road, which a linear tyre cannot represent. One warning per corner, from the
    /// first time it happens, with the lowest load and the count of samples affected.
    pub(crate) fn warn_on_lift_off(&mut self) {
        for corner in Corner::ALL {
            let channel = tyre(corner);
            self.warnings.extend(Warning::scan(
                WarningKind::LiftOff,
                NAMES[channel],
                &self.time,
                &self.columns[channel],
                lifts_off,
            ));
        }
    }

    /// Writes `time` and every channel as CSV, each column header with its unit.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> csv::Result<()> {
        let mut w = CsvWriter::new(out)?;
        let mut sample = [0.0; N_CHANNELS];
        for k in 0..self.len() {
            for (v, col) in sample.iter_mut().zip(&self.columns) {
                *v = col[k];
            }
            w.row(self.time[k], &sample)?;
        }
        w.finish()
    }
}

/// Whether a total tyre load means the wheel has left the road.
pub(crate) fn lifts_off(load: f64) -> bool {
    load < 0.0
}

/// Channel CSV written row by row: `time`, then every channel, a stored run's and a streamed
/// run's files alike.
pub(crate) struct CsvWriter<W: std::io::Write> {
    writer: csv::Writer<W>,
    row: Vec<String>,
}

impl<W: std::io::Write> CsvWriter<W> {
    pub fn new(out: W) -> csv::Result<Self> {
        let mut writer = csv::Writer::from_writer(out);
        let mut header = vec![column_header("time", "s")];
        header.extend(NAMES.iter().zip(UNITS).map(|(n, u)| column_header(n, u)));
        writer.write_record(&header)?;
        Ok(CsvWriter {
            writer,
            row: Vec::with_capacity(N_CHANNELS + 1),
        })
    }

    pub fn row(&mut self, time: f64, sample: &Sample) -> csv::Result<()> {
        self.row.clear();
        self.row.push(format_number(time));
        self.row.extend(sample.iter().map(|&v| format_number(v)));
        self.writer.write_record(&self.row)
    }

    pub fn finish(mut self) -> csv::Result<()> {
        self.writer.flush()?;
        Ok(())
    }
}

/// Shortest text that reads back to the same f64.
pub(crate) fn format_number(v: f64) -> String {
    format!("{v:?}")
}
