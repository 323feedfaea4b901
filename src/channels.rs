//! The output channels every build writes, with one name each, used unchanged in code, CSV, JSON
//! and plots.

use crate::vehicle::Corner;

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

/// A warning a run records: something the build could compute but that the model cannot
/// represent (a tyre leaving the road in a linear model, say).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Warning {
    pub time: f64,
    pub channel: String,
    pub message: String,
}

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

    /// Records a warning for every corner whose total tyre load goes below zero (see
    /// [`LiftOff`]).
    pub fn warn_on_lift_off(&mut self) {
        let mut lift_off = LiftOff::default();
        let mut sample = [0.0; N_CHANNELS];
        for k in 0..self.len() {
            for (v, col) in sample.iter_mut().zip(&self.columns) {
                *v = col[k];
            }
            lift_off.push(self.time[k], &sample);
        }
        self.warnings.extend(lift_off.warnings());
    }

    /// Writes `time` and every channel as CSV.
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

/// Tyres leaving the road, gathered sample by sample so that a streamed run warns as a stored one
/// does: one warning per corner whose total tyre load goes below zero (the wheel would leave the
/// road, which a linear tyre cannot represent), at the first time it happens, with the count of
/// samples affected and the lowest load.
#[derive(Debug, Clone, Default)]
pub struct LiftOff {
    /// Per corner: first time, samples below zero, lowest load.
    corners: [Option<(f64, usize, f64)>; 4],
}

impl LiftOff {
    pub fn push(&mut self, time: f64, sample: &Sample) {
        for corner in Corner::ALL {
            let load = sample[tyre(corner)];
            if load < 0.0 {
                let c = self.corners[corner.index()].get_or_insert((time, 0, f64::INFINITY));
                c.1 += 1;
                c.2 = c.2.min(load);
            }
        }
    }

    pub fn warnings(&self) -> Vec<Warning> {
        Corner::ALL
            .iter()
            .filter_map(|&corner| {
                let (time, count, min) = self.corners[corner.index()]?;
                Some(Warning {
                    time,
                    channel: NAMES[tyre(corner)].to_string(),
                    message: format!(
                        "tyre load below zero at {count} samples from t = {time:.4} s (min {min:.1} N): the wheel \
                         would leave the road, which the linear tyre cannot represent",
                    ),
                })
            })
            .collect()
    }
}

/// Channel CSV written row by row: `time`, then every channel, a stored run's and a streamed
/// run's files alike.
pub struct CsvWriter<W: std::io::Write> {
    writer: csv::Writer<W>,
    row: Vec<String>,
}

impl<W: std::io::Write> CsvWriter<W> {
    pub fn new(out: W) -> csv::Result<Self> {
        let mut writer = csv::Writer::from_writer(out);
        let mut header = vec!["time"];
        header.extend(NAMES);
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
pub fn format_number(v: f64) -> String {
    format!("{v:?}")
}
