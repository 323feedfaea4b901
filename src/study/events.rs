//! Where a car's nonlinear parts act in a run — a stop touched, a tyre lifted off, a damper
//! driven past its knee — read from the traces of a build that carries the parts exactly (the
//! nonlinear build), and the road amplitude at which each first happens. Each part's limit is
//! its [`Onset`] (`parts/onset.rs`, the rule the analytic build's warnings read too); the
//! envelope study reads these so that an engineer sees "the linear model holds up to 31 mm; the
//! bump stop FL first touches at 28 mm".

use super::Crossing;
use crate::channels::{self, Traces};
pub use crate::parts::onset::EventKind;
use crate::parts::onset::{onsets, Onset, Quantity};
use crate::vehicle::{Corner, Vehicle};

/// The events reported together: the first stop contact, the first lift-off, the first knee.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventGroup {
    /// Bump and rebound stops.
    Stop,
    /// Tyres leaving the road.
    LiftOff,
    /// Damper knees, bump and rebound.
    Knee,
}

impl EventKind {
    /// The group the kind is reported in.
    pub fn group(self) -> EventGroup {
        match self {
            EventKind::BumpStop | EventKind::ReboundStop => EventGroup::Stop,
            EventKind::LiftOff => EventGroup::LiftOff,
            EventKind::BumpKnee | EventKind::ReboundKnee => EventGroup::Knee,
        }
    }

    /// The part's name in a column header: `bump_stop` (with its corner, `bump_stop_fl`).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::BumpStop => "bump_stop",
            EventKind::ReboundStop => "rebound_stop",
            EventKind::LiftOff => "lift_off",
            EventKind::BumpKnee => "bump_knee",
            EventKind::ReboundKnee => "rebound_knee",
        }
    }

    /// What happens, with the corner: "the bump stop FL first touches".
    pub fn describe(self, corner: Corner) -> String {
        let c = corner.suffix().to_uppercase();
        match self {
            EventKind::BumpStop => format!("the bump stop {c} first touches"),
            EventKind::ReboundStop => format!("the rebound stop {c} first touches"),
            EventKind::LiftOff => format!("the tyre {c} first lifts off"),
            EventKind::BumpKnee => format!("the damper {c} first passes its bump knee"),
            EventKind::ReboundKnee => format!("the damper {c} first passes its rebound knee"),
        }
    }
}

/// How near one run came to one part's event.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// The event.
    pub kind: EventKind,
    /// The corner of the part.
    pub corner: Corner,
    /// The run's furthest excursion towards the event over the part's limit (the clearance, the
    /// knee's velocity, the static tyre load): 1 at the event.
    pub reach: f64,
    /// The first sample at which the event has happened, s; `None` if it did not.
    pub time: Option<f64>,
}

/// Every event the parts of `vehicle` can have ([`onsets`], in their order), and how near the run
/// `traces` came to each. The quantities are the traces' own: the stops against `susp_*`
/// (compression from static equilibrium), the tyres against `tyre_*` (total load, its static
/// value the first sample, where every run starts in equilibrium), the damper knees against the
/// compression velocity, the central difference of `susp_*` on the output grid (so a knee is
/// located to one output step). A car without such parts has no events.
pub fn reaches(vehicle: &Vehicle, traces: &Traces) -> Vec<Reach> {
    let time = &traces.time;
    let mut rates: [Option<Vec<f64>>; 4] = Default::default();
    onsets(&vehicle.parts())
        .iter()
        .map(|onset| {
            let c = onset.corner;
            let values: &[f64] = match onset.quantity {
                Quantity::Compression => &traces.columns[channels::susp(c)],
                Quantity::TyreLoad => &traces.columns[channels::tyre(c)],
                Quantity::CompressionRate => rates[c.index()]
                    .get_or_insert_with(|| rate(time, &traces.columns[channels::susp(c)])),
            };
            reach(onset, time, values)
        })
        .collect()
}

/// The reach of `values` (at `time`) towards the onset's limit, measured from rest: from 0 for
/// the travel and its rate (deviations from static equilibrium), from the first sample for a
/// tyre's total load. The event happens at the first sample past the limit.
fn reach(onset: &Onset, time: &[f64], values: &[f64]) -> Reach {
    let rest = match onset.quantity {
        Quantity::TyreLoad => values.first().map_or(0.0, |&v| onset.toward(v)),
        Quantity::Compression | Quantity::CompressionRate => 0.0,
    };
    // > 0 for a part that is not engaged at rest.
    let limit = onset.limit - rest;
    let peak = values
        .iter()
        .map(|&v| onset.toward(v) - rest)
        .fold(0.0, f64::max);
    Reach {
        kind: onset.kind,
        corner: onset.corner,
        reach: if limit > 0.0 {
            peak / limit
        } else if peak > 0.0 {
            f64::INFINITY
        } else {
            0.0
        },
        time: time
            .iter()
            .zip(values)
            .find(|(_, &v)| onset.past(v))
            .map(|(&t, _)| t),
    }
}

/// The rate of `s` on the grid `time`: central differences inside, one-sided at the ends.
fn rate(time: &[f64], s: &[f64]) -> Vec<f64> {
    let n = s.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            if b > a {
                (s[b] - s[a]) / (time[b] - time[a])
            } else {
                0.0
            }
        })
        .collect()
}

/// The amplitude at which one part's event first happens, over runs at increasing `amplitudes`
/// (`reaches[k]` the part's reach at amplitude k). Below the event the part is idle, so where the
/// rest of the car is linear the reach grows in proportion to the amplitude: the event's
/// amplitude is the last amplitude without it over its reach, kept within the bracket of the
/// last amplitude without and the first with the event (which bounds it whatever the car).
pub fn event_amplitude(amplitudes: &[f64], reaches: &[&Reach]) -> Crossing {
    match reaches.iter().position(|r| r.time.is_some()) {
        Some(0) => Crossing::Below(amplitudes[0]),
        None => Crossing::Above(amplitudes[amplitudes.len() - 1]),
        Some(k) => {
            let (below, above) = (amplitudes[k - 1], amplitudes[k]);
            let r = reaches[k - 1].reach;
            let proportional = if r > 0.0 { below / r } else { above };
            Crossing::At(proportional.clamp(below, above))
        }
    }
}

/// The first time one group of events happens over an amplitude series.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstEvent {
    /// The event and its corner: the earliest in amplitude of its group (for a group that never
    /// happens, the part that came nearest at the largest amplitude).
    pub kind: EventKind,
    /// The part's corner.
    pub corner: Corner,
    /// The amplitude at which it first happens ([`event_amplitude`]), m.
    pub amplitude: Crossing,
    /// The first smallest sampled amplitude at which it happened, m, with the run's first time
    /// of it, s.
    pub seen: Option<(f64, f64)>,
    /// Its reach at the largest amplitude.
    pub largest_reach: f64,
}

/// One [`FirstEvent`] per group the car has parts for, stops first, then lift-off, then knees;
/// `runs[k]` the reaches at `amplitudes[k]`, every run listing the same parts in the same order
/// (the same car).
pub fn first_events(amplitudes: &[f64], runs: &[Vec<Reach>]) -> Vec<FirstEvent> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let per_part: Vec<FirstEvent> = (0..first.len())
        .map(|j| {
            let series: Vec<&Reach> = runs.iter().map(|r| &r[j]).collect();
            let seen = amplitudes
                .iter()
                .zip(&series)
                .find_map(|(&a, r)| r.time.map(|t| (a, t)));
            FirstEvent {
                kind: first[j].kind,
                corner: first[j].corner,
                amplitude: event_amplitude(amplitudes, &series),
                seen,
                largest_reach: series.last().map_or(0.0, |r| r.reach),
            }
        })
        .collect();
    let order = |e: &FirstEvent| match e.amplitude {
        Crossing::Below(a) => (0, a),
        Crossing::At(a) => (1, a),
        // Never happened: the nearest first.
        Crossing::Above(_) => (2, -e.largest_reach),
    };
    let mut out: Vec<FirstEvent> = Vec::new();
    for group in [EventGroup::Stop, EventGroup::LiftOff, EventGroup::Knee] {
        let earliest = per_part
            .iter()
            .filter(|e| e.kind.group() == group)
            .min_by(|a, b| {
                order(a)
                    .partial_cmp(&order(b))
                    .expect("amplitudes are finite")
            });
        out.extend(earliest.cloned());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reached(reach: f64, time: Option<f64>) -> Reach {
        Reach {
            kind: EventKind::BumpStop,
            corner: Corner::FrontLeft,
            reach,
            time,
        }
    }

    #[test]
    fn the_event_amplitude_is_proportional_from_below_and_kept_in_its_bracket() {
        let a = [0.01, 0.02, 0.04];
        // Linear below the event: half the clearance at 0.02 m, so contact at 0.04 m… which the
        // run at 0.04 m (contact there) brackets.
        let r = [
            reached(0.25, None),
            reached(0.5, None),
            reached(1.0, Some(1.2)),
        ];
        assert_eq!(
            event_amplitude(&a, &r.iter().collect::<Vec<_>>()),
            Crossing::At(0.04)
        );
        // A reach that rose slower than the amplitude is kept within the bracket.
        let r = [
            reached(0.25, None),
            reached(0.2, None),
            reached(1.1, Some(1.0)),
        ];
        assert_eq!(
            event_amplitude(&a, &r.iter().collect::<Vec<_>>()),
            Crossing::At(0.04)
        );
        let r = [
            reached(0.25, None),
            reached(0.8, None),
            reached(1.1, Some(1.0)),
        ];
        match event_amplitude(&a, &r.iter().collect::<Vec<_>>()) {
            Crossing::At(x) => assert!((x - 0.025).abs() < 1e-12, "{x}"),
            other => panic!("{other:?}"),
        }
        let r = [reached(1.5, Some(0.1)), reached(3.0, Some(0.1))];
        assert_eq!(
            event_amplitude(&a[..2], &r.iter().collect::<Vec<_>>()),
            Crossing::Below(0.01)
        );
    }

    #[test]
    fn the_rate_is_the_central_difference() {
        let t = [0.0, 0.1, 0.2, 0.3];
        let s = [0.0, 1.0, 4.0, 9.0];
        for (got, want) in rate(&t, &s).iter().zip([10.0, 20.0, 40.0, 50.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }
}
