//! Vehicle parameters as users write them (TOML, SI units), their validation, and the geometry every
//! build shares. The equations of motion live in [`crate::model`].

use crate::error::{toml_error, toml_error_in, InputError};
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

    /// Sprung plus the four unsprung masses, kg.
    pub fn total_mass(&self) -> f64 {
        self.body.mass + self.corners.iter().map(|c| c.unsprung_mass).sum::<f64>()
    }

    /// Serialises back to the file format, every corner written out under `[corners.*]`, for
    /// external builds and sweeps.
    pub fn to_toml(&self) -> String {
        let corner = |c: Corner| Some(*self.corner(c));
        let file = File {
            name: self.name.clone(),
            gravity: self.gravity,
            body: self.body,
            front: *self.corner(Corner::FrontLeft),
            rear: *self.corner(Corner::RearLeft),
            corners: Corners {
                front_left: corner(Corner::FrontLeft),
                front_right: corner(Corner::FrontRight),
                rear_left: corner(Corner::RearLeft),
                rear_right: corner(Corner::RearRight),
            },
        };
        toml::to_string(&file).expect("a vehicle serialises")
    }
}

/// The shipped sedan, the reference car of the unit tests (the integration tests have their own,
/// in `tests/it/common/`).
#[cfg(test)]
pub(crate) fn sedan() -> Vehicle {
    Vehicle::from_toml(
        include_str!("../../scenarios/vehicles/sedan.toml"),
        "sedan.toml",
    )
    .expect("the shipped sedan reads")
}

/// A vehicle file as written: `O` is a corner's override as read (a table of some of the corner
/// keys) or as written (all of them).
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct File<O> {
    name: String,
    #[serde(default = "default_gravity")]
    gravity: f64,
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
        let mut corners = [self.front, self.front, self.rear, self.rear];
        for (params, over) in corners.iter_mut().zip(&overrides) {
            if let Some(over) = over {
                *params = overridden(*params, over.get_ref())
                    .map_err(|e| toml_error_in(file, text, Some(over.span()), &e))?;
            }
        }
        let vehicle = Vehicle {
            name: self.name,
            gravity: self.gravity,
            body: self.body,
            corners,
        };
        fields::check(file, &vehicle, [self.front, self.rear], |corner, key| {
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
fn overridden(axle: CornerParams, over: &toml::Table) -> Result<CornerParams, toml::de::Error> {
    let Ok(toml::Value::Table(mut table)) = toml::Value::try_from(axle) else {
        unreachable!("corner parameters serialise to a table")
    };
    table.extend(over.clone());
    toml::Value::Table(table).try_into()
}
