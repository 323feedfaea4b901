//! Vehicle parameters as users write them (TOML, SI units), their validation, and the geometry every
//! build shares. The equations of motion live in [`crate::model`].

use crate::error::{toml_error, InputError};
use crate::limits::{vehicle as limits, Domain};
use serde::Deserialize;
use std::path::Path;

/// The four corners in the project's fixed order FL, FR, RL, RR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Corner {
    FrontLeft,
    FrontRight,
    RearLeft,
    RearRight,
}

impl Corner {
    pub const ALL: [Corner; 4] = [
        Corner::FrontLeft,
        Corner::FrontRight,
        Corner::RearLeft,
        Corner::RearRight,
    ];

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

    pub fn is_front(self) -> bool {
        matches!(self, Corner::FrontLeft | Corner::FrontRight)
    }

    pub fn is_left(self) -> bool {
        matches!(self, Corner::FrontLeft | Corner::RearLeft)
    }
}

/// What sits at one corner: the unsprung mass, the suspension (at the wheel) and the tyre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerParams {
    pub unsprung_mass: f64,
    pub spring_stiffness: f64,
    pub damping: f64,
    pub tyre_stiffness: f64,
    pub tyre_damping: f64,
}

/// The sprung body: mass, inertias about the CG, and where the axles are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass: f64,
    pub roll_inertia: f64,
    pub pitch_inertia: f64,
    pub yaw_inertia: f64,
    /// a: CG to front axle, m.
    pub cg_to_front_axle: f64,
    /// b: CG to rear axle, m.
    pub cg_to_rear_axle: f64,
    pub track_front: f64,
    pub track_rear: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    pub name: String,
    pub gravity: f64,
    pub body: Body,
    /// Indexed by [`Corner::index`].
    pub corners: [CornerParams; 4],
}

pub const DEFAULT_GRAVITY: f64 = 9.81;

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
        let raw: RawVehicle = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        raw.validate(file)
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

    pub fn corner(&self, corner: Corner) -> &CornerParams {
        &self.corners[corner.index()]
    }

    pub fn wheelbase(&self) -> f64 {
        self.body.cg_to_front_axle + self.body.cg_to_rear_axle
    }

    pub fn total_mass(&self) -> f64 {
        self.body.mass + self.corners.iter().map(|c| c.unsprung_mass).sum::<f64>()
    }

    /// Serialises back to the file format (full per-corner form), for external builds and sweeps.
    pub fn to_toml(&self) -> String {
        let b = &self.body;
        let mut out = format!(
            "name = {:?}\ngravity = {:?}\n\n[body]\nmass = {:?}\nroll_inertia = {:?}\npitch_inertia = {:?}\n\
             yaw_inertia = {:?}\ncg_to_front_axle = {:?}\ncg_to_rear_axle = {:?}\ntrack_front = {:?}\n\
             track_rear = {:?}\n",
            self.name,
            self.gravity,
            b.mass,
            b.roll_inertia,
            b.pitch_inertia,
            b.yaw_inertia,
            b.cg_to_front_axle,
            b.cg_to_rear_axle,
            b.track_front,
            b.track_rear
        );
        for (section, corner) in [("front", Corner::FrontLeft), ("rear", Corner::RearLeft)] {
            out.push_str(&format!(
                "\n[{section}]\n{}",
                corner_toml(self.corner(corner))
            ));
        }
        for corner in Corner::ALL {
            out.push_str(&format!(
                "\n[corners.{}]\n{}",
                corner.key(),
                corner_toml(self.corner(corner))
            ));
        }
        out
    }
}

fn corner_toml(c: &CornerParams) -> String {
    format!(
        "unsprung_mass = {:?}\nspring_stiffness = {:?}\ndamping = {:?}\ntyre_stiffness = {:?}\ntyre_damping = {:?}\n",
        c.unsprung_mass, c.spring_stiffness, c.damping, c.tyre_stiffness, c.tyre_damping
    )
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    name: String,
    gravity: Option<f64>,
    body: RawBody,
    front: RawAxle,
    rear: RawAxle,
    #[serde(default)]
    corners: RawCorners,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    mass: f64,
    roll_inertia: f64,
    pitch_inertia: f64,
    yaw_inertia: f64,
    cg_to_front_axle: f64,
    cg_to_rear_axle: f64,
    track_front: f64,
    track_rear: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxle {
    unsprung_mass: f64,
    spring_stiffness: f64,
    damping: f64,
    tyre_stiffness: f64,
    tyre_damping: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCorners {
    front_left: Option<RawOverride>,
    front_right: Option<RawOverride>,
    rear_left: Option<RawOverride>,
    rear_right: Option<RawOverride>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOverride {
    unsprung_mass: Option<f64>,
    spring_stiffness: Option<f64>,
    damping: Option<f64>,
    tyre_stiffness: Option<f64>,
    tyre_damping: Option<f64>,
}

/// Checks a value against its domain; the error names the key and the allowed range.
fn check(file: &Path, key: &str, value: f64, domain: Domain) -> Result<f64, InputError> {
    domain
        .check(value)
        .map_err(|rule| InputError::new(file, format!("key `{key}`"), rule))
}

impl RawVehicle {
    fn validate(self, file: &Path) -> Result<Vehicle, InputError> {
        if self.name.trim().is_empty() {
            return Err(InputError::new(file, "key `name`", "must not be empty"));
        }
        let gravity = check(
            file,
            "gravity",
            self.gravity.unwrap_or(DEFAULT_GRAVITY),
            limits::GRAVITY,
        )?;
        let b = &self.body;
        let body_key =
            |key: &str, v: f64, domain: Domain| check(file, &format!("body.{key}"), v, domain);
        let body = Body {
            mass: body_key("mass", b.mass, limits::BODY_MASS)?,
            roll_inertia: body_key("roll_inertia", b.roll_inertia, limits::INERTIA)?,
            pitch_inertia: body_key("pitch_inertia", b.pitch_inertia, limits::INERTIA)?,
            yaw_inertia: body_key("yaw_inertia", b.yaw_inertia, limits::INERTIA)?,
            cg_to_front_axle: body_key("cg_to_front_axle", b.cg_to_front_axle, limits::LENGTH)?,
            cg_to_rear_axle: body_key("cg_to_rear_axle", b.cg_to_rear_axle, limits::LENGTH)?,
            track_front: body_key("track_front", b.track_front, limits::LENGTH)?,
            track_rear: body_key("track_rear", b.track_rear, limits::LENGTH)?,
        };
        let front = self.front.validate(file, "front")?;
        let rear = self.rear.validate(file, "rear")?;
        let overrides = [
            self.corners.front_left,
            self.corners.front_right,
            self.corners.rear_left,
            self.corners.rear_right,
        ];
        let mut corners = [front, front, rear, rear];
        for (corner, over) in Corner::ALL.into_iter().zip(overrides) {
            if let Some(over) = over {
                over.apply(file, corner, &mut corners[corner.index()])?;
            }
        }
        let vehicle = Vehicle {
            name: self.name,
            gravity,
            body,
            corners,
        };
        // Within the limits the model's matrices are finite and its eigen-analysis converges;
        // checked once here so that no later command meets a model it cannot analyse.
        crate::modes::fastest_hz(&crate::model::Model::new(&vehicle))
            .map_err(|e| InputError::whole_file(file, e.to_string()))?;
        Ok(vehicle)
    }
}

/// The five corner keys with the domain of each; one list so that the axle sections and the
/// per-corner overrides cannot drift apart.
const CORNER_KEYS: [(&str, Domain); 5] = [
    ("unsprung_mass", limits::UNSPRUNG_MASS),
    ("spring_stiffness", limits::STIFFNESS),
    ("damping", limits::DAMPING),
    ("tyre_stiffness", limits::STIFFNESS),
    ("tyre_damping", limits::DAMPING),
];

fn corner_fields(c: &mut CornerParams) -> [&mut f64; 5] {
    [
        &mut c.unsprung_mass,
        &mut c.spring_stiffness,
        &mut c.damping,
        &mut c.tyre_stiffness,
        &mut c.tyre_damping,
    ]
}

impl RawAxle {
    fn validate(&self, file: &Path, section: &str) -> Result<CornerParams, InputError> {
        let mut c = CornerParams {
            unsprung_mass: self.unsprung_mass,
            spring_stiffness: self.spring_stiffness,
            damping: self.damping,
            tyre_stiffness: self.tyre_stiffness,
            tyre_damping: self.tyre_damping,
        };
        for ((key, domain), field) in CORNER_KEYS.iter().zip(corner_fields(&mut c)) {
            check(file, &format!("{section}.{key}"), *field, *domain)?;
        }
        Ok(c)
    }
}

impl RawOverride {
    fn apply(self, file: &Path, corner: Corner, c: &mut CornerParams) -> Result<(), InputError> {
        let values = [
            self.unsprung_mass,
            self.spring_stiffness,
            self.damping,
            self.tyre_stiffness,
            self.tyre_damping,
        ];
        for (((key, domain), field), value) in CORNER_KEYS.iter().zip(corner_fields(c)).zip(values)
        {
            if let Some(v) = value {
                *field = check(file, &format!("corners.{}.{key}", corner.key()), v, *domain)?;
            }
        }
        Ok(())
    }
}
