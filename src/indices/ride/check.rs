//! `--check-with multibody`: a stretch of the road driven by the analytic and the multibody build
//! from the same [`WheelInputs`], both indexed by the same [`Indexer`], so that a user sees how
//! much of each index could be an artefact of the linearisation.

use super::{index_names, value_of_name, Indexer, Pair, RideError, RideInterval, Settings};
use crate::channels::Traces;
use crate::engine::multibody::{self, MultibodySettings};
use crate::engine::{analytic, registry};
use crate::indices::ride::stream::Row;
use crate::road::{Profile, WheelInputs};

/// The part of the profile from `from` to `to`, the front axle starting at `from`.
#[derive(Debug, Clone)]
pub struct Stretch {
    profile: Profile,
    from: f64,
    to: f64,
}

impl Stretch {
    /// The rows of `rows` over [`from`, `to`) m.
    pub fn new(rows: &[Row], from: f64, to: f64) -> Result<Stretch, RideError> {
        if !(from.is_finite() && to.is_finite() && from < to) {
            return Err(RideError::StretchOrder { from, to });
        }
        let (first, last) = (rows[0].distance, rows[rows.len() - 1].distance);
        if !(from >= first && to <= last) {
            return Err(RideError::StretchOutside {
                from,
                to,
                first,
                last,
            });
        }
        let inside: Vec<&Row> = rows
            .iter()
            .filter(|r| r.distance >= from && r.distance <= to)
            .collect();
        if inside.len() < 2 {
            return Err(RideError::StretchRows);
        }
        Ok(Stretch {
            profile: Profile {
                distance: inside.iter().map(|r| r.distance).collect(),
                left: inside.iter().map(|r| r.left).collect(),
                right: inside.iter().map(|r| r.right).collect(),
            },
            from,
            to,
        })
    }
}

/// Both builds' indices of one pair over the stretch.
#[derive(Debug, Clone)]
pub struct PairCheck {
    /// The pair's label.
    pub label: String,
    /// The analytic build's indices, interval by interval.
    pub analytic: Vec<RideInterval>,
    /// The multibody build's indices over the same intervals.
    pub multibody: Vec<RideInterval>,
}

/// Both builds' RIDE indices over one stretch of a profile, pair by pair.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// One per pair, in the order given.
    pub pairs: Vec<PairCheck>,
}

/// |b − a| / max(|a|, |b|): 0 when both are 0, at most 2.
pub fn relative_difference(a: f64, b: f64) -> f64 {
    let scale = a.abs().max(b.abs());
    if scale == 0.0 {
        0.0
    } else {
        (b - a).abs() / scale
    }
}

/// Indexes a build's traces of a run that started with the front axle at `origin` and the car at
/// `speed`: sample k has the CG at origin + v·t_k − a.
pub fn index_traces(
    traces: &Traces,
    settings: &Settings,
    origin: f64,
    speed: f64,
    cg_to_front_axle: f64,
) -> Result<Vec<RideInterval>, RideError> {
    let channel = |name: &str| {
        traces
            .channel(name)
            .ok_or_else(|| RideError::NoChannel(name.to_string()))
    };
    let (t, h, r, p) = (
        traces.time.as_slice(),
        channel("heave_acc")?,
        channel("roll_acc")?,
        channel("pitch_acc")?,
    );
    if t.len() < 2 {
        return Err(RideError::ShortTraces);
    }
    let dt = t[1] - t[0];
    let mut indexer = Indexer::new(settings, origin, 1.0 / dt)?;
    let x_cg = |k: usize| origin + speed * k as f64 * dt - cg_to_front_axle;
    let mut out = Vec::new();
    // The last instant ends the run; like the streamed run it is not a sample of it.
    for k in 0..t.len() - 1 {
        out.extend(indexer.push(x_cg(k), h[k], r[k], p[k])?);
    }
    out.extend(indexer.finish(x_cg(t.len() - 1))?);
    Ok(out)
}

/// Drives every pair over the stretch with both builds at the multibody build's default step.
pub fn run(
    stretch: &Stretch,
    pairs: &[Pair],
    settings: &Settings,
) -> Result<CheckReport, RideError> {
    let multibody = registry::default_engine(multibody::NAME)?;
    let analytic = registry::default_engine(analytic::NAME)?;
    let dt = MultibodySettings::default().dt;
    let mut checks = Vec::with_capacity(pairs.len());
    for pair in pairs {
        let duration = (stretch.to - stretch.from) / pair.speed;
        let n = crate::limits::samples_over(duration, dt, crate::limits::MAX_SAMPLES)
            .map_err(|rule| RideError::StretchSamples { duration, dt, rule })?;
        let inputs = WheelInputs::sample(&stretch.profile, &pair.vehicle, pair.speed, dt, n);
        let index = |traces: &Traces| {
            index_traces(
                traces,
                settings,
                stretch.from,
                pair.speed,
                pair.vehicle.body.cg_to_front_axle,
            )
        };
        let a = analytic.run(&pair.vehicle, &inputs)?;
        let m = multibody.run(&pair.vehicle, &inputs)?;
        checks.push(PairCheck {
            label: pair.label.clone(),
            analytic: index(&a)?,
            multibody: index(&m)?,
        });
    }
    Ok(CheckReport { pairs: checks })
}

/// Below this fraction of the largest value of the same statistic over the pair's four signals, an
/// index is zero to rounding. The roll indices of a symmetric car on one path under both wheels
/// are ~1e-17 in both builds, whose relative difference then read 99.97 %; a real roll response
/// is within a few decades of the heave one (m/s² and rad/s² compare directly here because a
/// car's half-track and axle distances are of order 1 m).
pub(crate) const ROUNDING: f64 = 1e-9;

/// How an index compares over a stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Agreement {
    /// Both builds give zero to rounding in every interval.
    ZeroToRounding,
    /// The largest relative difference over the intervals where the index is not zero to rounding.
    Worst(f64),
}

impl PairCheck {
    /// [`ROUNDING`] times the largest value of statistic `t` over every signal, interval and build.
    fn floor(&self, t: usize) -> f64 {
        let n_stats = super::STATISTICS.len();
        self.analytic
            .iter()
            .chain(&self.multibody)
            .flat_map(|i| (0..super::SIGNALS.len()).map(move |s| i.values[s * n_stats + t].abs()))
            .fold(0.0, f64::max)
            * ROUNDING
    }

    /// The relative difference of value `v` in an interval, or None when both are zero to
    /// rounding.
    fn difference(&self, a: &RideInterval, m: &RideInterval, v: usize) -> Option<f64> {
        let floor = self.floor(v % super::STATISTICS.len());
        let (x, y) = (a.values[v], m.values[v]);
        (x.abs().max(y.abs()) > floor).then(|| relative_difference(x, y))
    }
}

impl CheckReport {
    /// Per pair and index (in the order of `index_names`): how the builds compare.
    pub fn worst(&self) -> Vec<(String, Vec<Agreement>)> {
        self.pairs
            .iter()
            .map(|c| {
                let worst = (0..super::N_INDICES)
                    .map(|n| {
                        let v = value_of_name(n);
                        c.analytic
                            .iter()
                            .zip(&c.multibody)
                            .filter_map(|(a, m)| c.difference(a, m, v))
                            .reduce(f64::max)
                            .map_or(Agreement::ZeroToRounding, Agreement::Worst)
                    })
                    .collect();
                (c.label.clone(), worst)
            })
            .collect()
    }

    /// A plain-text table of [`CheckReport::worst`].
    pub fn table(&self) -> String {
        let mut out = String::from(
            "largest relative difference multibody vs analytic over the stretch's intervals\n",
        );
        for (label, worst) in self.worst() {
            out.push_str(&format!("{label}:\n"));
            for (name, w) in index_names().iter().zip(worst) {
                match w {
                    Agreement::Worst(w) => out.push_str(&format!("  {name:<22} {w:.3e}\n")),
                    Agreement::ZeroToRounding => {
                        out.push_str(&format!("  {name:<22} zero to rounding in both\n"))
                    }
                }
            }
        }
        out
    }

    /// `pair,start,end,complete,index,analytic,multibody,relative_difference`, one row per pair,
    /// interval and index; the difference is empty where both values are zero to rounding.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> csv::Result<()> {
        use crate::channels::format_number;
        let mut w = csv::Writer::from_writer(out);
        use crate::channels::column_header;
        w.write_record([
            "pair".to_string(),
            column_header("start", "m"),
            column_header("end", "m"),
            "complete".to_string(),
            "index".to_string(),
            // The unit of these two is the index's own, which varies by row.
            analytic::NAME.to_string(),
            multibody::NAME.to_string(),
            "relative_difference".to_string(),
        ])?;
        let names = index_names();
        for c in &self.pairs {
            for (a, m) in c.analytic.iter().zip(&c.multibody) {
                for (n, name) in names.iter().enumerate() {
                    let v = value_of_name(n);
                    w.write_record([
                        c.label.clone(),
                        format_number(a.start),
                        format_number(a.end),
                        a.complete.to_string(),
                        name.clone(),
                        format_number(a.values[v]),
                        format_number(m.values[v]),
                        c.difference(a, m, v).map_or(String::new(), format_number),
                    ])?;
                }
            }
        }
        w.flush()?;
        Ok(())
    }
}
