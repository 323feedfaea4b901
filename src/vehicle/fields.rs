//! The vehicle's parameters as one table. The structs hold the values (serde reads and writes
//! their keys); `FIELDS` gives every key its domain and where its value lives. Validation, the
//! per-corner overrides, sweeps (keys and units) and the file written for external builds all
//! read these, so a new parameter is one struct field and one row here, plus its physics.

use super::{Corner, Vehicle};
use crate::error::InputError;
use crate::limits::{vehicle as limits, Domain};
use crate::parts::{Damper, Stop};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The sprung body: mass, inertias about the CG, and where the axles are (`[body]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Sprung mass, kg.
    pub mass: f64,
    /// Roll inertia about the CG, kg·m².
    pub roll_inertia: f64,
    /// Pitch inertia about the CG, kg·m².
    pub pitch_inertia: f64,
    /// Yaw inertia about the CG, kg·m².
    pub yaw_inertia: f64,
    /// a: CG to front axle, m.
    pub cg_to_front_axle: f64,
    /// b: CG to rear axle, m.
    pub cg_to_rear_axle: f64,
    /// Front track, m.
    pub track_front: f64,
    /// Rear track, m.
    pub track_rear: f64,
}

/// What sits at one corner: the unsprung mass, the suspension (at the wheel) and the tyre. Written
/// per axle (`[front]`, `[rear]`) and overridden per corner (`[corners.<corner>]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornerParams {
    /// Unsprung mass, kg.
    pub unsprung_mass: f64,
    /// Suspension spring rate at the wheel, N/m.
    pub spring_stiffness: f64,
    /// The damper's rate at rest at the wheel, N·s/m: the linear damper's coefficient or, with a
    /// `damper` curve, the curve's slope at rest, to which it scales the whole curve (a file that
    /// gives a curve and no `damping` reads it from the curve). It is the linearisation the
    /// linear model uses.
    #[serde(default = "from_the_curve")]
    pub damping: f64,
    /// Tyre vertical stiffness, N/m.
    pub tyre_stiffness: f64,
    /// Tyre vertical damping, N·s/m.
    pub tyre_damping: f64,
    /// The axle's anti-roll bar, N·m/rad of axle roll relative to the body; the same at both
    /// corners of an axle (a file and a sweep set it per axle). 0: no bar.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub anti_roll_stiffness: f64,
    /// The damper's force–velocity curve as written; `None`: the linear damper `damping`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damper: Option<Damper>,
    /// The bump stop, on the compression.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_stop: Option<Stop>,
    /// The rebound stop, on the extension.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rebound_stop: Option<Stop>,
}

/// `damping` left out: NaN until the reader takes the curve's slope at rest (or, with no curve,
/// refuses the file for the missing key).
fn from_the_curve() -> f64 {
    f64::NAN
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl CornerParams {
    /// The textbook corner: a linear damper, no bar, no stop.
    pub fn linear(
        unsprung_mass: f64,
        spring_stiffness: f64,
        damping: f64,
        tyre_stiffness: f64,
        tyre_damping: f64,
    ) -> CornerParams {
        CornerParams {
            unsprung_mass,
            spring_stiffness,
            damping,
            tyre_stiffness,
            tyre_damping,
            anti_roll_stiffness: 0.0,
            damper: None,
            bump_stop: None,
            rebound_stop: None,
        }
    }

    /// The damper the builds carry: the curve scaled so that its slope at rest is `damping`, or
    /// the linear damper `damping`.
    pub fn damper_law(&self) -> Damper {
        match &self.damper {
            Some(curve) => curve.scaled(self.damping / curve.slope_at_zero()),
            None => Damper::linear(self.damping),
        }
    }
}

/// One key of a vehicle file.
#[derive(Debug, Clone, Copy)]
pub struct Field {
    /// The key within its section: `mass`, `damping` …
    pub key: &'static str,
    /// The values allowed, with the unit.
    pub domain: Domain,
    /// Where the key is written and where its value lives.
    pub place: Place,
}

/// Where a field is written and where its value lives.
#[derive(Debug, Clone, Copy)]
pub enum Place {
    /// A top-level key (`gravity`).
    Top(fn(&mut Vehicle) -> &mut f64),
    /// `body.<key>`.
    Body(fn(&mut Body) -> &mut f64),
    /// `front.<key>` and `rear.<key>` for both corners of the axle, `corners.<corner>.<key>` for
    /// one.
    Corner(fn(&mut CornerParams) -> &mut f64),
    /// `front.<key>` and `rear.<key>` only: a value of the axle (an anti-roll bar) held at both
    /// of its corners, never overridden per corner.
    Axle(fn(&mut CornerParams) -> &mut f64),
}

/// Every numeric key of a vehicle file, in file order.
pub(crate) const FIELDS: [Field; 15] = [
    top("gravity", limits::GRAVITY, |v| &mut v.gravity),
    body("mass", limits::BODY_MASS, |b| &mut b.mass),
    body("roll_inertia", limits::INERTIA, |b| &mut b.roll_inertia),
    body("pitch_inertia", limits::INERTIA, |b| &mut b.pitch_inertia),
    body("yaw_inertia", limits::INERTIA, |b| &mut b.yaw_inertia),
    body("cg_to_front_axle", limits::LENGTH, |b| {
        &mut b.cg_to_front_axle
    }),
    body("cg_to_rear_axle", limits::LENGTH, |b| {
        &mut b.cg_to_rear_axle
    }),
    body("track_front", limits::LENGTH, |b| &mut b.track_front),
    body("track_rear", limits::LENGTH, |b| &mut b.track_rear),
    corner("unsprung_mass", limits::UNSPRUNG_MASS, |c| {
        &mut c.unsprung_mass
    }),
    corner("spring_stiffness", limits::STIFFNESS, |c| {
        &mut c.spring_stiffness
    }),
    corner("damping", limits::DAMPING, |c| &mut c.damping),
    corner("tyre_stiffness", limits::STIFFNESS, |c| {
        &mut c.tyre_stiffness
    }),
    corner("tyre_damping", limits::DAMPING, |c| &mut c.tyre_damping),
    Field {
        key: "anti_roll_stiffness",
        domain: limits::ANTI_ROLL,
        place: Place::Axle(|c| &mut c.anti_roll_stiffness),
    },
];

const fn top(key: &'static str, domain: Domain, at: fn(&mut Vehicle) -> &mut f64) -> Field {
    Field {
        key,
        domain,
        place: Place::Top(at),
    }
}

const fn body(key: &'static str, domain: Domain, at: fn(&mut Body) -> &mut f64) -> Field {
    Field {
        key,
        domain,
        place: Place::Body(at),
    }
}

const fn corner(key: &'static str, domain: Domain, at: fn(&mut CornerParams) -> &mut f64) -> Field {
    Field {
        key,
        domain,
        place: Place::Corner(at),
    }
}

impl Field {
    /// The unit as a CSV header writes it (`N*s/m`, as the channels do), the domain's unit with
    /// its spaces as `*`.
    pub(crate) fn column_unit(&self) -> String {
        self.domain.unit.replace(' ', "*")
    }

    /// The value checked against the domain; the error names the dotted key and the range.
    fn check(&self, file: &Path, section: &str, value: f64) -> Result<(), InputError> {
        let key = match section {
            "" => self.key.to_string(),
            s => format!("{s}.{}", self.key),
        };
        self.domain
            .check(value)
            .map(drop)
            .map_err(|rule| InputError::new(file, format!("key `{key}`"), rule))
    }

    /// The accessor of a key written in `[front]` and `[rear]`.
    fn axle_field(&self) -> Option<fn(&mut CornerParams) -> &mut f64> {
        match self.place {
            Place::Corner(at) | Place::Axle(at) => Some(at),
            _ => None,
        }
    }

    /// The accessor of a key `[corners.*]` may override.
    fn corner_field(&self) -> Option<fn(&mut CornerParams) -> &mut f64> {
        match self.place {
            Place::Corner(at) => Some(at),
            _ => None,
        }
    }
}

/// Checks every value of the vehicle read from `file` against its domain: the top-level keys, the
/// body, the axles (their values are those of the axles' left corners before any override), then
/// the keys each corner overrides, named `corners.<corner>.<key>`.
pub(super) fn check(
    file: &Path,
    vehicle: &Vehicle,
    axles: [&CornerParams; 2],
    overridden: impl Fn(Corner, &str) -> bool,
) -> Result<(), InputError> {
    let mut v = vehicle.clone();
    for f in &FIELDS {
        match f.place {
            Place::Top(at) => f.check(file, "", *at(&mut v))?,
            Place::Body(at) => f.check(file, "body", *at(&mut v.body))?,
            Place::Corner(_) | Place::Axle(_) => {}
        }
    }
    for (section, axle) in ["front", "rear"].into_iter().zip(axles) {
        for f in &FIELDS {
            if let Some(at) = f.axle_field() {
                f.check(file, section, *at(&mut axle.clone()))?;
            }
        }
    }
    for corner in Corner::ALL {
        for f in &FIELDS {
            if let Some(at) = f.corner_field().filter(|_| overridden(corner, f.key)) {
                let section = format!("corners.{}", corner.key());
                f.check(file, &section, *at(&mut v.corners[corner.index()]))?;
            }
        }
    }
    Ok(())
}

/// A dotted key that names no vehicle parameter.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown vehicle key `{key}`: use gravity, body.{{{}}}, front.<k>, rear.<k> or \
     corners.<{}>.<k> with <k> one of {} (and front.<a>, rear.<a> with <a> one of {}, which \
     belong to the axle)",
    keys(|p| matches!(p, Place::Body(_))).join(","),
    Corner::ALL.map(Corner::key).join("|"),
    keys(|p| matches!(p, Place::Corner(_))).join(", "),
    keys(|p| matches!(p, Place::Axle(_))).join(", ")
)]
pub struct UnknownKey {
    /// The key as written.
    pub key: String,
}

fn keys(placed: impl Fn(&Place) -> bool) -> Vec<&'static str> {
    FIELDS
        .iter()
        .filter(|f| placed(&f.place))
        .map(|f| f.key)
        .collect()
}

/// The field a dotted key names (`gravity`, `body.mass`, `front.damping`,
/// `corners.rear_right.damping`) and the corners it reaches (none for a top-level or body key).
pub fn resolve(key: &str) -> Result<(&'static Field, Vec<Corner>), UnknownKey> {
    let unknown = || UnknownKey {
        key: key.to_string(),
    };
    let field = |name: &str, top: bool, body: bool, axle: bool| {
        FIELDS
            .iter()
            .find(|f| {
                f.key == name
                    && match f.place {
                        Place::Top(_) => top,
                        Place::Body(_) => body,
                        Place::Corner(_) => !top && !body,
                        Place::Axle(_) => axle,
                    }
            })
            .ok_or_else(unknown)
    };
    let parts: Vec<&str> = key.split('.').collect();
    match parts.as_slice() {
        [k] => Ok((field(k, true, false, false)?, Vec::new())),
        ["body", k] => Ok((field(k, false, true, false)?, Vec::new())),
        [axle @ ("front" | "rear"), k] => {
            let front = *axle == "front";
            let corners = Corner::ALL.into_iter().filter(|c| c.is_front() == front);
            Ok((field(k, false, false, true)?, corners.collect()))
        }
        ["corners", corner, k] => {
            let corner = Corner::ALL
                .into_iter()
                .find(|c| c.key() == *corner)
                .ok_or_else(unknown)?;
            Ok((field(k, false, false, false)?, vec![corner]))
        }
        _ => Err(unknown()),
    }
}

/// The values a dotted key names in `vehicle`: one, or both corners of an axle.
pub(crate) fn values_mut<'a>(
    vehicle: &'a mut Vehicle,
    key: &str,
) -> Result<Vec<&'a mut f64>, UnknownKey> {
    let (field, corners) = resolve(key)?;
    Ok(match field.place {
        Place::Top(at) => vec![at(vehicle)],
        Place::Body(at) => vec![at(&mut vehicle.body)],
        Place::Corner(at) | Place::Axle(at) => vehicle
            .corners
            .iter_mut()
            .zip(Corner::ALL)
            .filter(|(_, c)| corners.contains(c))
            .map(|(p, _)| at(p))
            .collect(),
    })
}
