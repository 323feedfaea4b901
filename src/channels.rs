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
pub const UNITS: [&str; N_CHANNELS] = [
    "m", "rad", "rad", "m/s^2", "rad/s^2", "rad/s^2", "m", "m", "m", "m", "m", "m", "m", "m", "N",
    "N", "N", "N",
];

pub const HEAVE: usize = 0;
pub const ROLL: usize = 1;
pub const PITCH: usize = 2;
pub const HEAVE_ACC: usize = 3;
pub const ROLL_ACC: usize = 4;
pub const PITCH_ACC: usize = 5;

pub fn wheel(corner: Corner) -> usize {
    6 + corner.index()
}

pub fn susp(corner: Corner) -> usize {
    10 + corner.index()
}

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

/// Index of a channel by name.
pub fn index_of(name: &str) -> Option<usize> {
    NAMES.iter().position(|n| *n == name)
}

/// One sample of every channel.
pub type Sample = [f64; N_CHANNELS];

/// The channels of one run on a uniform time grid, stored by channel so that metrics and plots
/// read contiguous slices.
#[derive(Debug, Clone, PartialEq)]
pub struct Traces {
    pub time: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
    pub warnings: Vec<Warning>,
}

impl Traces {
    pub fn with_capacity(n: usize) -> Self {
        Traces {
            time: Vec::with_capacity(n),
            columns: (0..N_CHANNELS).map(|_| Vec::with_capacity(n)).collect(),
            warnings: Vec::new(),
        }
    }

    pub fn push(&mut self, time: f64, sample: &Sample) {
        self.time.push(time);
        for (col, v) in self.columns.iter_mut().zip(sample) {
            col.push(*v);
        }
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        index_of(name).map(|i| self.columns[i].as_slice())
    }

    /// Records a warning for every corner whose total tyre load goes below zero: the wheel would
    /// leave the road, which a linear tyre cannot represent. One warning per corner, from the
    /// first time it happens, with the lowest load and the count of samples affected.
    pub fn warn_on_lift_off(&mut self) {
        for corner in Corner::ALL {
            let channel = tyre(corner);
            self.warnings.extend(Warning::scan(
                WarningKind::LiftOff,
                NAMES[channel],
                &self.time,
                &self.columns[channel],
                |load| load < 0.0,
            ));
        }
    }

    /// Writes `time` and every channel as CSV.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> csv::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time"];
        header.extend(NAMES);
        w.write_record(&header)?;
        let mut row: Vec<String> = Vec::with_capacity(N_CHANNELS + 1);
        for k in 0..self.len() {
            row.clear();
            row.push(format_number(self.time[k]));
            row.extend(self.columns.iter().map(|c| format_number(c[k])));
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    }
}

/// Shortest text that reads back to the same f64.
pub fn format_number(v: f64) -> String {
    format!("{v:?}")
}
