//! Vehicle parameters as users write them (TOML, SI units), their validation, and the geometry every
//! build shares. The equations of motion live in [`crate::model`].

use crate::error::{toml_error, toml_error_in, InputError};
use crate::parts::{AntiRoll, CornerParts, Parts};
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

pub mod fields;

pub use fields::{Body, CornerParams};

/// The four corners in the project's fixed order FL, FR, RL, RR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Corner {
    /// Front left.
    FrontLeft,
    /// Front right.
    FrontRight,
    /// Rear left.
    RearLeft,
    /// Rear right.
    RearRight,
}

impl Corner {
    /// The four corners in order FL, FR, RL, RR.
    pub const ALL: [Corner; 4] = [
        Corner::FrontLeft,
        Corner::FrontRight,
        Corner::RearLeft,
        Corner::RearRight,
    ];

    /// The corner's position in the order FL, FR, RL, RR: 0 … 3.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The suffix used in channel names: `fl`, `fr`, `rl`, `rr`.
    pub fn suffix(self) -> &'static str {
        ["fl", "fr", "rl", "rr"][self.index()]
    }

    /// The key used in vehicle files: `front_left` …
    pub fn key(self) -> &'static str {
        ["front_left", "front_right", "rear_left", "rear_right"][self.index()]
    }

    /// Whether the corner is on the front axle.
    pub fn is_front(self) -> bool {
        matches!(self, Corner::FrontLeft | Corner::FrontRight)
    }

    /// Whether the corner is on the left side (+y).
    pub fn is_left(self) -> bool {
        matches!(self, Corner::FrontLeft | Corner::RearLeft)
    }
}

/// A full car: the sprung body and its four corners, as read from a vehicle file.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Name shown in reports.
    pub name: String,
    /// Gravitational acceleration, m/s² (9.81 unless the file sets it).
    pub gravity: f64,
    /// The sprung body.
    pub body: Body,
    /// Indexed by [`Corner::index`].
    pub corners: [CornerParams; 4],
    /// Tyres that push and never pull, so a wheel can leave the road (in the builds that can
    /// represent it; the linear model's tyre is bilateral).
    pub tyre_lift_off: bool,
}

pub(crate) const DEFAULT_GRAVITY: f64 = 9.81;

impl Vehicle {
    /// Reads and validates a vehicle file.
    pub fn load(path: impl AsRef<Path>) -> Result<Vehicle, InputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        Vehicle::from_toml(&text, path)
    }

    /// Parses and validates vehicle TOML; `file` names the source in errors.
    pub fn from_toml(text: &str, file: impl AsRef<Path>) -> Result<Vehicle, InputError> {
        let file = file.as_ref();
        let raw: File<Override> = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        raw.validate(file, text)
    }

    /// x of a corner in body axes (forward positive): +a at the front, −b at the rear.
    pub fn corner_x(&self, corner: Corner) -> f64 {
        if corner.is_front() {
            self.body.cg_to_front_axle
        } else {
            -self.body.cg_to_rear_axle
        }
    }

    /// y of a corner in body axes (left positive): ± half the axle's track.
    pub fn corner_y(&self, corner: Corner) -> f64 {
        let track = if corner.is_front() {
            self.body.track_front
        } else {
            self.body.track_rear
        };
        if corner.is_left() {
            track / 2.0
        } else {
            -track / 2.0
        }
    }

    /// The parameters of one corner.
    pub fn corner(&self, corner: Corner) -> &CornerParams {
        &self.corners[corner.index()]
    }

    /// Front to rear axle, m.
    pub fn wheelbase(&self) -> f64 {
        self.body.cg_to_front_axle + self.body.cg_to_rear_axle
    }

    /// The anti-roll bars, front and rear (each axle's left corner holds its axle's value).
    pub fn anti_roll(&self) -> [AntiRoll; 2] {
        [Corner::FrontLeft, Corner::RearLeft].map(|c| AntiRoll {
            stiffness: self.corner(c).anti_roll_stiffness,
        })
    }

    /// The parts every build that carries them exactly runs: each corner's damper law and
    /// stops, the bars, and the tyres as the file says.
    pub fn parts(&self) -> Parts {
        Parts {
            corners: self.corners.clone().map(|c| CornerParts {
                damper: c.damper_law(),
                bump_stop: c.bump_stop,
                rebound_stop: c.rebound_stop,
            }),
            anti_roll: self.anti_roll(),
            unilateral_tyres: self.tyre_lift_off,
        }
    }

    /// The car linearised at static equilibrium, as the linear model sees it: each damper its
    /// slope at rest, no stops, bilateral tyres; the bars, which are linear, stay.
    pub fn linearised(&self) -> Vehicle {
        let mut v = self.clone();
        for c in &mut v.corners {
            c.damper = None;
            c.bump_stop = None;
            c.rebound_stop = None;
        }
        v.tyre_lift_off = false;
        v
    }

    /// Whether the car is its own linearisation: no damper curve, no stop, bilateral tyres.
    pub fn is_linear(&self) -> bool {
        *self == self.linearised()
    }

    /// Sprung plus the four unsprung masses, kg.
    pub fn total_mass(&self) -> f64 {
        self.body.mass + self.corners.iter().map(|c| c.unsprung_mass).sum::<f64>()
    }

    /// Serialises back to the file format, every corner written out under `[corners.*]`, for
    /// external builds and sweeps.
    pub fn to_toml(&self) -> String {
        // The curves written as the builds carry them, scaled to `damping`, so that a reader
        // needs no scaling rule.
        let axle = |c: Corner| {
            let mut p = self.corner(c).clone();
            if p.damper.is_some() {
                p.damper = Some(p.damper_law());
            }
            p
        };
        // The bar is the axle's: written there, and never as a corner's override.
        let corner = |c: Corner| CornerParams {
            anti_roll_stiffness: 0.0,
            ..axle(c)
        };
        let file = File {
            name: self.name.clone(),
            gravity: self.gravity,
            tyre_lift_off: self.tyre_lift_off,
            body: self.body,
            front: axle(Corner::FrontLeft),
            rear: axle(Corner::RearLeft),
            corners: Corners {
                front_left: Some(corner(Corner::FrontLeft)),
                front_right: Some(corner(Corner::FrontRight)),
                rear_left: Some(corner(Corner::RearLeft)),
                rear_right: Some(corner(Corner::RearRight)),
            },
        };
        toml::to_string(&file).expect("a vehicle serialises")
    }
}

/// The textbook sedan (the shipped sedan without its parts), the linear reference car of the unit
/// tests and, through `tests/it/common/`, of the integration tests.
#[cfg(test)]
pub(crate) fn sedan() -> Vehicle {
    Vehicle::from_toml(
        include_str!("../../tests/fixtures/textbook-sedan.toml"),
        "textbook-sedan.toml",
    )
    .expect("the textbook sedan reads")
}

/// A vehicle file as written: `O` is a corner's override as read (a table of some of the corner
/// keys) or as written (all of them).
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct File<O> {
    name: String,
    #[serde(default = "default_gravity")]
    gravity: f64,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    tyre_lift_off: bool,
    body: Body,
    front: CornerParams,
    rear: CornerParams,
    #[serde(default = "Corners::none")]
    corners: Corners<O>,
}

fn default_gravity() -> f64 {
    DEFAULT_GRAVITY
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct Corners<O> {
    front_left: Option<O>,
    front_right: Option<O>,
    rear_left: Option<O>,
    rear_right: Option<O>,
}

impl<O> Corners<O> {
    /// No corner overridden.
    fn none() -> Self {
        Corners {
            front_left: None,
            front_right: None,
            rear_left: None,
            rear_right: None,
        }
    }
}

/// A corner's override as read: the keys it sets, and where the table is in the file.
type Override = Spanned<toml::Table>;

impl File<Override> {
    fn validate(self, file: &Path, text: &str) -> Result<Vehicle, InputError> {
        if self.name.trim().is_empty() {
            return Err(InputError::new(file, "key `name`", "must not be empty"));
        }
        let c = self.corners;
        let overrides = [c.front_left, c.front_right, c.rear_left, c.rear_right];
        // Whether a section writes `damping` (a written NaN is the range check's to refuse, not a
        // key left out).
        let raw: toml::Table = text.parse().unwrap_or_default();
        let writes = |section: &str| raw.get(section).and_then(|t| t.get("damping")).is_some();
        let front = with_damping(self.front, writes("front"), file, "front")?;
        let rear = with_damping(self.rear, writes("rear"), file, "rear")?;
        let mut corners = [front.clone(), front.clone(), rear.clone(), rear.clone()];
        for ((params, over), corner) in corners.iter_mut().zip(&overrides).zip(Corner::ALL) {
            if let Some(over) = over {
                let section = format!("corners.{}", corner.key());
                if over.get_ref().contains_key("anti_roll_stiffness") {
                    let axle = if corner.is_front() { "front" } else { "rear" };
                    let rule = <toml::de::Error as serde::de::Error>::custom(format!(
                        "`{section}.anti_roll_stiffness`: an anti-roll bar belongs to its axle; \
                         set it in [{axle}]"
                    ));
                    return Err(toml_error_in(file, text, Some(over.span()), &rule));
                }
                let p = overridden(params.clone(), over.get_ref())
                    .map_err(|e| toml_error_in(file, text, Some(over.span()), &e))?;
                // The axle's rate holds unless the corner brings its own curve.
                let o = over.get_ref();
                let written = o.contains_key("damping") || !o.contains_key("damper");
                *params = with_damping(p, written, file, &section)?;
            }
        }
        let vehicle = Vehicle {
            name: self.name,
            gravity: self.gravity,
            body: self.body,
            corners,
            tyre_lift_off: self.tyre_lift_off,
        };
        fields::check(file, &vehicle, [&front, &rear], |corner, key| {
            overrides[corner.index()]
                .as_ref()
                .is_some_and(|o| o.get_ref().contains_key(key))
        })?;
        // Within the limits the model's matrices are finite and its eigen-analysis converges;
        // checked once here so that no later command meets a model it cannot analyse.
        crate::modes::fastest_hz(&crate::model::Model::new(&vehicle))
            .map_err(|e| InputError::whole_file(file, e.to_string()))?;
        Ok(vehicle)
    }
}

/// The axle's corner with the override's keys in place, read by the same serde rules as an axle
/// (so an unknown or mistyped key is refused the same way).
/// A corner's own `damper` curve replaces the axle's, and with no `damping` of its own is taken at
/// its own rate rather than scaled to the axle's.
fn overridden(axle: CornerParams, over: &toml::Table) -> Result<CornerParams, toml::de::Error> {
    let Ok(toml::Value::Table(mut table)) = toml::Value::try_from(axle) else {
        unreachable!("corner parameters serialise to a table")
    };
    if over.contains_key("damper") && !over.contains_key("damping") {
        table.remove("damping");
    }
    table.extend(over.clone());
    toml::Value::Table(table).try_into()
}

/// `damping` as the file gives it or, left out, the damper curve's slope at rest.
fn with_damping(
    mut corner: CornerParams,
    written: bool,
    file: &Path,
    section: &str,
) -> Result<CornerParams, InputError> {
    if written && corner.damper.is_some() && corner.damping == 0.0 {
        // Scaled to 0 the curve is flat at rest, a curve the reader refuses: the file written for
        // external builds and sweeps would not read back.
        return Err(InputError::new(
            file,
            format!("key `{section}.damping`"),
            "scales the `damper` curve to its rate at rest and must be above 0 N s/m",
        ));
    }
    if !written {
        corner.damping = match &corner.damper {
            Some(curve) => curve.slope_at_zero(),
            None => {
                return Err(InputError::new(
                    file,
                    format!("[{section}]"),
                    "missing key `damping`: give `damping` (N s/m) or a `damper` curve",
                ))
            }
        };
    }
    Ok(corner)
}
