//! Where a car's nonlinear parts begin to act — a stop touched, a damper driven past its first
//! knee, a tyre unloaded to zero — as limits on a run's own quantities at each corner. The one
//! rule of each: the analytic build warns where its run passes one (past it, its linearisation is
//! not the car), and the envelope's events find the amplitude at which the exact build's run
//! first does.

use super::Parts;
use crate::vehicle::Corner;

/// What a nonlinear part does for the first time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EventKind {
    /// The compression passes the bump stop's clearance.
    BumpStop,
    /// The extension passes the rebound stop's clearance.
    ReboundStop,
    /// The total tyre load reaches zero: the wheel leaves the road.
    LiftOff,
    /// The compression velocity passes the damper curve's first knot above zero.
    BumpKnee,
    /// The extension velocity passes the damper curve's first knot below zero.
    ReboundKnee,
}

/// The quantity of a run that an [`Onset`] bounds, at its corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Suspension compression from static equilibrium, m (`susp_*`).
    Compression,
    /// Its rate, m/s: the damper's velocity.
    CompressionRate,
    /// Total tyre load, N (`tyre_*`).
    TyreLoad,
}

/// Where one part at one corner begins to act: its quantity, signed towards the event
/// ([`Onset::toward`]), passes `limit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Onset {
    /// The event.
    pub kind: EventKind,
    /// The part's corner.
    pub corner: Corner,
    /// What the limit bounds.
    pub quantity: Quantity,
    /// +1 where the event lies at large values (compression, bump velocity), −1 where it lies
    /// at small ones (extension, rebound velocity, unloading).
    sign: f64,
    /// The limit of the signed quantity: a clearance (m), a knee's speed (m/s), zero load (N).
    pub limit: f64,
}

impl Onset {
    /// The quantity's `value` signed towards the event.
    pub fn toward(&self, value: f64) -> f64 {
        self.sign * value
    }

    /// Whether `value` is past the limit: strictly for a stop or a knee (travel at the clearance
    /// or a velocity at the knot still follows the linearisation), at zero for a tyre (a tyre
    /// that never pulls reaches zero load and holds it while the wheel is off the road).
    pub fn past(&self, value: f64) -> bool {
        let x = self.toward(value);
        match self.kind {
            EventKind::LiftOff => x >= self.limit,
            _ => x > self.limit,
        }
    }
}

/// Every onset of `parts`, corner by corner, each corner's bump stop, rebound stop, bump knee,
/// rebound knee and tyre in that order, those it has: the first knee either side of rest (a
/// knot at rest itself is what the slope at rest averages over, `Damper::slope_at_zero`), and
/// the tyre only where tyres can leave the road. A linear car has none.
pub fn onsets(parts: &Parts) -> Vec<Onset> {
    let mut out = Vec::new();
    for corner in Corner::ALL {
        let p = &parts.corners[corner.index()];
        let mut onset = |kind, quantity, sign, limit| {
            out.push(Onset {
                kind,
                corner,
                quantity,
                sign,
                limit,
            })
        };
        if let Some(stop) = &p.bump_stop {
            onset(
                EventKind::BumpStop,
                Quantity::Compression,
                1.0,
                stop.clearance(),
            );
        }
        if let Some(stop) = &p.rebound_stop {
            let c = stop.clearance();
            onset(EventKind::ReboundStop, Quantity::Compression, -1.0, c);
        }
        let (bump, rebound) = p.damper.first_knees();
        if let Some(knee) = bump {
            onset(EventKind::BumpKnee, Quantity::CompressionRate, 1.0, knee);
        }
        if let Some(knee) = rebound {
            onset(
                EventKind::ReboundKnee,
                Quantity::CompressionRate,
                -1.0,
                -knee,
            );
        }
        if parts.unilateral_tyres {
            onset(EventKind::LiftOff, Quantity::TyreLoad, -1.0, 0.0);
        }
    }
    out
}
