//! The nonlinear build: the car of the multibody build with the same freedoms and the same linear
//! springs, dampers and tyres, but written as ordinary differential equations in finite rotations
//! and integrated to a tight tolerance, so that what separates it from the rapier build is numerics
//! and what separates it from the analytic build is the geometry the linear model leaves out.
//! The derivation is in `docs/nonlinear.md`.
//!
//! The sprung body is a free rigid body: CG position (x, y, z) from its static place and ZYX Euler
//! angles (roll φ, pitch θ, yaw ψ), R = Rz(ψ)·Ry(θ)·Rx(φ). Each wheel is a point mass that slides
//! along the body's z axis through its corner, at (xᵢ, yᵢ, uᵢ) in body axes; uᵢ is the suspension
//! compression from static, so the wheels sit in the CG plane at rest as in the multibody build.
//! The tyre is a vertical spring and damper from the wheel centre to the road, free horizontally.
//! q = [x, y, z, φ, θ, ψ, u_fl, u_fr, u_rl, u_rr].

use crate::channels::{self, Sample, Traces};
use crate::engine::analytic::Fault;
use crate::engine::ode::{dormand_prince, Events, StepFailure, Tolerance, MAX_STEPS_PER_INTERVAL};
use crate::engine::registry::{self, BuildSettings, Entry, Overrides, Table};
use crate::engine::{BuildError, Engine};
use crate::model::{Model, StaticState};
use crate::parts::{AntiRoll, CornerParts, Parts, Pieces, Tyre};
use crate::road::WheelInputs;
use crate::vehicle::{Corner, CornerParams, Vehicle};
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};
use serde::Deserialize;
use std::path::Path;

/// Number of generalised coordinates.
pub(crate) const NDOF: usize = 10;
/// A vector over the nonlinear build's ten generalised coordinates.
pub type VecN = SVector<f64, NDOF>;
type MatN = SMatrix<f64, NDOF, NDOF>;
/// A body-axes velocity (or acceleration) per unit generalised velocity.
type Jacobian = SMatrix<f64, 3, NDOF>;
/// [q; q̇], what the integrator advances.
type Phase = SVector<f64, { 2 * NDOF }>;

/// Index of the CG's x (forward) position in q, m; the CG position and Euler angles lead q.
pub const X: usize = 0;
/// Index of the CG's y (left) position in q, m.
pub const Y: usize = 1;
/// Index of the CG's z (up) position in q, m.
pub const Z: usize = 2;
/// Index of the roll angle in q, rad.
pub const ROLL: usize = 3;
/// Index of the pitch angle in q, rad.
pub const PITCH: usize = 4;
/// Index of the yaw angle in q, rad.
pub const YAW: usize = 5;

/// Index of a corner's suspension compression in q.
pub fn wheel_dof(corner: Corner) -> usize {
    6 + corner.index()
}

/// Generalised coordinates and their rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Generalised coordinates: CG position and Euler angles, then suspension compressions FL, FR, RL, RR.
    pub q: VecN,
    /// Their rates, q̇.
    pub v: VecN,
}

impl State {
    /// Static equilibrium: every coordinate is measured from it.
    pub fn rest() -> State {
        State {
            q: VecN::zeros(),
            v: VecN::zeros(),
        }
    }

    fn pack(&self) -> Phase {
        let mut y = Phase::zeros();
        y.fixed_rows_mut::<NDOF>(0).copy_from(&self.q);
        y.fixed_rows_mut::<NDOF>(NDOF).copy_from(&self.v);
        y
    }

    fn unpack(y: &Phase) -> State {
        State {
            q: y.fixed_rows::<NDOF>(0).into_owned(),
            v: y.fixed_rows::<NDOF>(NDOF).into_owned(),
        }
    }
}

/// The road under the four wheels at one instant, indexed by [`Corner::index`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RoadPoint {
    /// Height above the height at t = 0, m.
    pub height: [f64; 4],
    /// dz/dt, m/s.
    pub rate: [f64; 4],
}

#[derive(Debug, Clone, PartialEq)]
struct CornerData {
    x: f64,
    y: f64,
    params: CornerParams,
    /// Static suspension force along the body axis (spring and bar together), N.
    spring_preload: f64,
    /// The damper and the stops.
    parts: CornerParts,
    /// The tyre at its static vertical load.
    tyre: Tyre,
    /// The axle's bar, its track, and the corner across the axle.
    bar: AntiRoll,
    track: f64,
    across: usize,
}

/// What holds at a corner over an integration step: the pieces of its laws and whether its tyre
/// pushes. The right-hand side is smooth while it holds; where it changes is an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct CornerMode {
    pieces: Pieces,
    pushing: bool,
}

type Mode = [CornerMode; 4];

/// The mechanical model: one rigid body, four sliding point-mass wheels, vertical tyres.
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    mass: f64,
    /// Principal inertias about the CG in body axes, the wheels' own inertia included.
    inertia: Vector3<f64>,
    gravity: f64,
    corners: [CornerData; 4],
    /// No knot, no stop, bilateral tyres: one mode for ever, no event to look for.
    smooth: bool,
}

/// The body's orientation and angular motion, computed once per state and shared by the corners.
struct BodyMotion {
    rotation: Rotation3<f64>,
    /// ω = E·[φ̇, θ̇, ψ̇] in body axes.
    euler_rates: Matrix3<f64>,
    omega: Vector3<f64>,
    /// Ė·[φ̇, θ̇, ψ̇]: the part of the angular acceleration not proportional to the Euler
    /// accelerations.
    alpha_bias: Vector3<f64>,
    /// The world's vertical in body axes, Rᵀ·e_z.
    up: Vector3<f64>,
}

impl BodyMotion {
    fn new(s: &State) -> BodyMotion {
        let (sf, cf) = s.q[ROLL].sin_cos();
        let (st, ct) = s.q[PITCH].sin_cos();
        let (dphi, dtheta, dpsi) = (s.v[ROLL], s.v[PITCH], s.v[YAW]);
        #[rustfmt::skip]
        let euler_rates = Matrix3::new(
            1.0, 0.0, -st,
            0.0, cf, sf * ct,
            0.0, -sf, cf * ct,
        );
        let omega = euler_rates * Vector3::new(dphi, dtheta, dpsi);
        let alpha_bias = Vector3::new(
            -ct * dtheta * dpsi,
            -sf * dphi * dtheta + (cf * ct * dphi - sf * st * dtheta) * dpsi,
            -cf * dphi * dtheta - (sf * ct * dphi + cf * st * dtheta) * dpsi,
        );
        let rotation = Car::rotation(&s.q);
        let up = rotation.inverse() * Vector3::z();
        BodyMotion {
            rotation,
            euler_rates,
            omega,
            alpha_bias,
            up,
        }
    }
}

/// Where a wheel is and how it moves, in body axes.
struct WheelMotion {
    /// Wheel centre from the CG.
    arm: Vector3<f64>,
    /// Body-axes velocity of the wheel centre per unit q̇.
    jacobian: Jacobian,
    /// Absolute velocity of the wheel centre in body axes.
    velocity: Vector3<f64>,
    /// World height from static, m, and its rate.
    height: f64,
    height_rate: f64,
}

impl Car {
    /// The car standing level on the road's initial heights, carrying the static spring and tyre
    /// loads of `preload` (the linear model's static state). Level, every lever arm is the linear
    /// model's and every force is vertical, so those loads balance gravity exactly here.
    /// `wheel_inertia` (kg m², isotropic) turns with the body, as the multibody build's wheels do.
    /// The vehicle's own parts ([`Vehicle::parts`]).
    pub fn new(vehicle: &Vehicle, preload: &StaticState, wheel_inertia: f64) -> Car {
        Car::with_parts(vehicle, preload, wheel_inertia, &vehicle.parts())
    }

    /// [`Car::new`] with the suspension parts given. The stops and the damper carry no static
    /// load (the stops' clearances are ≥ 0, the damper is at rest), nor does the bar: it is
    /// unloaded in the pose the car starts in, so `preload`'s spring loads are the suspension's
    /// whole static force, whichever static solution (with the bar in its stiffness or not)
    /// supplied them.
    pub fn with_parts(
        vehicle: &Vehicle,
        preload: &StaticState,
        wheel_inertia: f64,
        parts: &Parts,
    ) -> Car {
        let b = &vehicle.body;
        let corners = Corner::ALL.map(|corner| {
            let p = vehicle.corner(corner);
            let s = &preload.corners[corner.index()];
            let across = Corner::ALL
                .iter()
                .position(|&c| c.is_front() == corner.is_front() && c != corner)
                .expect("every corner has one across its axle");
            CornerData {
                x: vehicle.corner_x(corner),
                y: vehicle.corner_y(corner),
                params: p.clone(),
                spring_preload: s.spring_load,
                parts: parts.corners[corner.index()].clone(),
                tyre: Tyre {
                    stiffness: p.tyre_stiffness,
                    damping: p.tyre_damping,
                    static_load: s.tyre_load,
                    unilateral: parts.unilateral_tyres,
                },
                bar: *parts.anti_roll_at(corner),
                track: 2.0 * vehicle.corner_y(corner).abs(),
                across,
            }
        });
        Car {
            mass: b.mass,
            inertia: Vector3::new(b.roll_inertia, b.pitch_inertia, b.yaw_inertia)
                + Vector3::repeat(4.0 * wheel_inertia),
            gravity: vehicle.gravity,
            corners,
            smooth: parts.is_smooth(),
        }
    }

    /// Body orientation: body axes to world axes.
    pub fn rotation(q: &VecN) -> Rotation3<f64> {
        Rotation3::from_euler_angles(q[ROLL], q[PITCH], q[YAW])
    }

    /// Angular velocity of the body in world axes.
    pub fn angular_velocity(s: &State) -> Vector3<f64> {
        let m = BodyMotion::new(s);
        m.rotation * m.omega
    }

    fn wheel_motion(&self, body: &BodyMotion, s: &State, corner: Corner) -> WheelMotion {
        let c = &self.corners[corner.index()];
        let dof = wheel_dof(corner);
        let arm = Vector3::new(c.x, c.y, s.q[dof]);
        let mut jacobian = Jacobian::zeros();
        jacobian
            .fixed_view_mut::<3, 3>(0, X)
            .copy_from(body.rotation.inverse().matrix());
        jacobian
            .fixed_view_mut::<3, 3>(0, ROLL)
            .copy_from(&(-arm.cross_matrix() * body.euler_rates));
        jacobian[(2, dof)] = 1.0;
        let velocity = jacobian * s.v;
        WheelMotion {
            arm,
            jacobian,
            velocity,
            height: s.q[Z] + body.up.dot(&arm),
            height_rate: body.up.dot(&velocity),
        }
    }

    /// The tyre's deflection from static and its rate.
    fn tyre_deflection(wheel: &WheelMotion, corner: Corner, road: &RoadPoint) -> (f64, f64) {
        let i = corner.index();
        (
            road.height[i] - wheel.height,
            road.rate[i] - wheel.height_rate,
        )
    }

    fn tyre_force(
        &self,
        pushing: bool,
        wheel: &WheelMotion,
        corner: Corner,
        road: &RoadPoint,
    ) -> f64 {
        let (d, rate) = Car::tyre_deflection(wheel, corner, road);
        self.corners[corner.index()].tyre.load_in(pushing, d, rate)
    }

    /// The suspension force resisting compression along the body axis: spring, damper, stops and
    /// bar, with the pieces of `mode`.
    fn spring_force(&self, mode: &Mode, s: &State, corner: Corner) -> f64 {
        let c = &self.corners[corner.index()];
        let dof = wheel_dof(corner);
        let (u, rate) = (s.q[dof], s.v[dof]);
        let parts = c.parts.force_in(&mode[corner.index()].pieces, u, rate);
        let mut f = c.spring_preload + c.params.spring_stiffness * u + parts;
        if !c.bar.is_none() {
            f += self.bar_force(s, corner);
        }
        f
    }

    /// The bar's force resisting compression at a corner.
    fn bar_force(&self, s: &State, corner: Corner) -> f64 {
        let c = &self.corners[corner.index()];
        let (own, across) = (
            s.q[wheel_dof(corner)],
            s.q[wheel_dof(Corner::ALL[c.across])],
        );
        if corner.is_left() {
            c.bar.forces(c.track, own, across)[0]
        } else {
            c.bar.forces(c.track, across, own)[1]
        }
    }

    /// The mode that holds at a state: each law's piece and each tyre's pushing state there.
    fn mode(&self, s: &State, road: &RoadPoint) -> Mode {
        let body = (!self.smooth).then(|| BodyMotion::new(s));
        Corner::ALL.map(|corner| {
            let c = &self.corners[corner.index()];
            let dof = wheel_dof(corner);
            let pushing = match &body {
                None => true,
                Some(body) => {
                    let w = self.wheel_motion(body, s, corner);
                    let (d, rate) = Car::tyre_deflection(&w, corner, road);
                    c.tyre.pushes(d, rate)
                }
            };
            CornerMode {
                pieces: c.parts.pieces_at(s.q[dof], s.v[dof]),
                pushing,
            }
        })
    }

    /// The event function of a mode: positive while it holds at the state, negative once any
    /// corner's law has left its piece or any tyre has started or stopped pushing (the least of
    /// the corners' [`CornerParts::switch`] and [`Tyre::switch`], each in its own unit).
    fn switch(&self, mode: &Mode, s: &State, road: &RoadPoint) -> f64 {
        let body = BodyMotion::new(s);
        Corner::ALL.iter().fold(f64::INFINITY, |g, &corner| {
            let c = &self.corners[corner.index()];
            let dof = wheel_dof(corner);
            let m = &mode[corner.index()];
            let mut g = g.min(c.parts.switch(&m.pieces, s.q[dof], s.v[dof]));
            if c.tyre.unilateral {
                let w = self.wheel_motion(&body, s, corner);
                let (d, rate) = Car::tyre_deflection(&w, corner, road);
                g = g.min(c.tyre.switch(m.pushing, d, rate));
            }
            g
        })
    }

    /// World position of a wheel centre from the CG's static position, m.
    pub fn wheel_position(&self, s: &State, corner: Corner) -> Vector3<f64> {
        let body = BodyMotion::new(s);
        let w = self.wheel_motion(&body, s, corner);
        Vector3::new(s.q[X], s.q[Y], s.q[Z]) + body.rotation * w.arm
    }

    /// World velocity of a wheel centre, m/s.
    pub fn wheel_velocity(&self, s: &State, corner: Corner) -> Vector3<f64> {
        let body = BodyMotion::new(s);
        body.rotation * self.wheel_motion(&body, s, corner).velocity
    }

    /// q̈ by Newton–Euler projected on the coordinates: M(q)·q̈ = Σ Jᵀ(f − m·J̇q̇) over the body's
    /// translation, its rotation (Euler's equations in body axes) and the four wheels, plus the
    /// suspension forces, which act on their own coordinates. `None` where M is singular (the Euler
    /// angles at ±90° pitch).
    pub fn acceleration(&self, s: &State, road: &RoadPoint) -> Option<VecN> {
        self.acceleration_in(&self.mode(s, road), s, road)
    }

    /// [`Self::acceleration`] with every law held on the pieces of `mode`.
    fn acceleration_in(&self, mode: &Mode, s: &State, road: &RoadPoint) -> Option<VecN> {
        let body = BodyMotion::new(s);
        let mut mass = MatN::zeros();
        let mut force = VecN::zeros();
        for i in X..=Z {
            mass[(i, i)] = self.mass;
        }
        force[Z] = -self.mass * self.gravity;

        let mut rotation = Jacobian::zeros();
        rotation
            .fixed_view_mut::<3, 3>(0, ROLL)
            .copy_from(&body.euler_rates);
        let inertia = Matrix3::from_diagonal(&self.inertia);
        mass += rotation.transpose() * inertia * rotation;
        force -= rotation.transpose()
            * (inertia * body.alpha_bias + body.omega.cross(&(inertia * body.omega)));

        for corner in Corner::ALL {
            let c = &self.corners[corner.index()];
            let dof = wheel_dof(corner);
            let w = self.wheel_motion(&body, s, corner);
            let slide = Vector3::new(0.0, 0.0, s.v[dof]);
            let bias = body.alpha_bias.cross(&w.arm)
                + body.omega.cross(&body.omega.cross(&w.arm))
                + 2.0 * body.omega.cross(&slide);
            let tyre = self.tyre_force(mode[corner.index()].pushing, &w, corner, road);
            let external = body.up * (tyre - c.params.unsprung_mass * self.gravity);
            mass += w.jacobian.transpose() * w.jacobian * c.params.unsprung_mass;
            force += w.jacobian.transpose() * (external - bias * c.params.unsprung_mass);
            force[dof] -= self.spring_force(mode, s, corner);
        }
        mass.cholesky().map(|m| m.solve(&force))
    }

    /// Kinetic plus potential energy (gravity, springs, stops, bars, tyres) with the road at
    /// `road_height` (from its t = 0 heights), J. Constant when nothing damps and the road stands
    /// still.
    pub fn energy(&self, s: &State, road_height: [f64; 4]) -> f64 {
        let body = BodyMotion::new(s);
        let cg_velocity = Vector3::new(s.v[X], s.v[Y], s.v[Z]);
        let mut energy = 0.5 * self.mass * cg_velocity.norm_squared()
            + 0.5 * body.omega.dot(&self.inertia.component_mul(&body.omega))
            + self.mass * self.gravity * s.q[Z];
        for corner in Corner::ALL {
            let c = &self.corners[corner.index()];
            let w = self.wheel_motion(&body, s, corner);
            let u = s.q[wheel_dof(corner)];
            let spring = c.spring_preload + c.params.spring_stiffness * u;
            let tyre = c
                .tyre
                .linear_load(road_height[corner.index()] - w.height, 0.0);
            // A lifted tyre stores nothing.
            let tyre_energy = if c.tyre.unilateral && tyre < 0.0 {
                0.0
            } else {
                tyre * tyre / (2.0 * c.tyre.stiffness)
            };
            energy += 0.5 * c.params.unsprung_mass * w.velocity.norm_squared()
                + c.params.unsprung_mass * self.gravity * w.height
                + spring * spring / (2.0 * c.params.spring_stiffness)
                + tyre_energy;
            if let Some(stop) = &c.parts.bump_stop {
                energy += stop.energy(u);
            }
            if let Some(stop) = &c.parts.rebound_stop {
                energy += stop.energy(-u);
            }
            if corner.is_left() {
                energy += c
                    .bar
                    .energy(c.track, u, s.q[wheel_dof(Corner::ALL[c.across])]);
            }
        }
        energy
    }

    /// Every output channel for a state, its acceleration and the road it stands on.
    pub fn sample(&self, s: &State, acceleration: &VecN, road: &RoadPoint) -> Sample {
        let body = BodyMotion::new(s);
        let mode = self.mode(s, road);
        let mut out = [0.0; channels::N_CHANNELS];
        out[channels::HEAVE] = s.q[Z];
        out[channels::ROLL] = s.q[ROLL];
        out[channels::PITCH] = s.q[PITCH];
        out[channels::HEAVE_ACC] = acceleration[Z];
        out[channels::ROLL_ACC] = acceleration[ROLL];
        out[channels::PITCH_ACC] = acceleration[PITCH];
        for corner in Corner::ALL {
            let w = self.wheel_motion(&body, s, corner);
            out[channels::wheel(corner)] = w.height;
            out[channels::susp(corner)] = s.q[wheel_dof(corner)];
            out[channels::tyre(corner)] =
                self.tyre_force(mode[corner.index()].pushing, &w, corner, road);
        }
        out
    }

    /// The fastest undamped rate a corner can have, ω = √((ks + kt)/m_u), rad/s: it turns the
    /// displacement tolerance into a velocity tolerance.
    fn fastest_rate(&self) -> f64 {
        self.corners
            .iter()
            .map(|c| {
                ((c.params.spring_stiffness + c.tyre.stiffness) / c.params.unsprung_mass).sqrt()
            })
            .fold(0.0, f64::max)
    }
}

/// The nonlinear build with its integration tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct Nonlinear {
    /// Relative tolerance of the Dormand–Prince 5(4) error estimate.
    pub rtol: f64,
    /// Absolute tolerance on coordinates, m or rad; velocities get it times the fastest corner
    /// rate, so that both bound the same displacement error in the wheel-hop mode.
    pub atol: f64,
    /// Rotational inertia of each wheel (isotropic, kg m²). The wheels cannot turn relative to the
    /// body, so it adds to the body's inertia. 0 matches the linear model's point-mass wheels.
    pub wheel_inertia: f64,
    /// The suspension parts; `None` is the vehicle's own ([`Vehicle::parts`]).
    pub parts: Option<Parts>,
    /// A self-test fault in the parts it runs ([`Fault::apply_to_parts`]).
    pub fault: Option<Fault>,
}

impl Nonlinear {
    /// The build in the multibody build's idealisation to the last detail: its wheels carry the
    /// same small rotational inertia, which the body gains through the joints (0.04 kg m² on a
    /// 450 kg m² roll inertia is a 9e-5 relative difference, the size of the residual this build
    /// exists to explain). The harness and `simulate` use this one.
    pub fn matching_multibody() -> Nonlinear {
        Nonlinear {
            wheel_inertia: crate::engine::multibody::WHEEL_INERTIA,
            ..Nonlinear::default()
        }
    }

    /// The same build carrying `parts`.
    pub fn with_parts(self, parts: Parts) -> Nonlinear {
        Nonlinear {
            parts: Some(parts),
            ..self
        }
    }
}

impl Default for Nonlinear {
    fn default() -> Self {
        Nonlinear {
            rtol: 1e-10,
            atol: 1e-12,
            wheel_inertia: 0.0,
            parts: None,
            fault: None,
        }
    }
}

/// The build's name in scenarios, reports and `simulate --engine`.
pub const NAME: &str = "nonlinear";

/// The build's registration: it takes no settings in scenario files.
pub(crate) const ENTRY: Entry = Entry {
    name: NAME,
    table: Table::None,
    settings: registry::read::<NonlinearSettings>,
    linear: false,
};

/// The nonlinear build has no scenario table: it always runs [`Nonlinear::matching_multibody`]
/// (with the self-test fault of the overrides when it names this build).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NonlinearSettings {}

impl BuildSettings for NonlinearSettings {
    fn exact(&self) -> bool {
        true
    }

    fn engine(
        &self,
        _: &str,
        _: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError> {
        Ok(Box::new(Nonlinear {
            fault: overrides.fault_for(NAME),
            ..Nonlinear::matching_multibody()
        }))
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(*self)
    }
}

/// Past this pitch the Euler angles are too close to their singularity at ±90° to be trusted.
const PITCH_LIMIT: f64 = 1.4;

const SINGULAR: &str = "the mass matrix is singular (Euler angles at ±90° pitch)";

impl StepFailure {
    fn into_error(self, interval_start: f64) -> BuildError {
        match self {
            StepFailure::Singular(at) => {
                diverged(interval_start + at, "chassis", SINGULAR.to_string())
            }
            StepFailure::Underflow(at) => diverged(
                interval_start + at,
                "chassis",
                "the step size fell below rounding: the motion is blowing up".to_string(),
            ),
            StepFailure::TooManySteps(at) => failed(format!(
                "more than {MAX_STEPS_PER_INTERVAL} steps in the input interval at t = {} s: \
                 the model is too stiff for the explicit method",
                interval_start + at
            )),
        }
    }
}

fn failed(message: String) -> BuildError {
    BuildError::Failed {
        build: NAME.to_string(),
        message,
    }
}

fn diverged(time: f64, body: &str, quantity: String) -> BuildError {
    BuildError::Diverged {
        build: NAME.to_string(),
        time,
        body: body.to_string(),
        quantity,
    }
}

/// The body a coordinate belongs to and the coordinate's name, for error messages.
fn describe(dof: usize) -> (String, &'static str) {
    const NAMES: [&str; NDOF] = [
        "x", "y", "heave", "roll", "pitch", "yaw", "susp_fl", "susp_fr", "susp_rl", "susp_rr",
    ];
    let body = match Corner::ALL.iter().find(|&&c| wheel_dof(c) == dof) {
        Some(corner) => format!("wheel_{}", corner.suffix()),
        None => "chassis".to_string(),
    };
    (body, NAMES[dof])
}

impl Nonlinear {
    fn check_settings(&self, inputs: &WheelInputs) -> Result<(), BuildError> {
        for (name, value) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(failed(format!(
                    "{name} must be positive and finite, got {value}"
                )));
            }
        }
        if !(self.wheel_inertia.is_finite() && self.wheel_inertia >= 0.0) {
            return Err(failed(format!(
                "wheel_inertia must be finite and non-negative, got {}",
                self.wheel_inertia
            )));
        }
        if !(inputs.dt.is_finite() && inputs.dt > 0.0) {
            return Err(failed(format!(
                "the input step must be positive and finite, got {}",
                inputs.dt
            )));
        }
        if inputs.is_empty() {
            return Err(failed("the inputs have no samples".to_string()));
        }
        for corner in Corner::ALL {
            let i = corner.index();
            for (what, values) in [("height", &inputs.height[i]), ("rate", &inputs.rate[i])] {
                if values.len() != inputs.len() {
                    return Err(failed(format!(
                        "the inputs have {} road {what} samples at {} but {} heights at {}",
                        values.len(),
                        corner.key(),
                        inputs.len(),
                        Corner::FrontLeft.key()
                    )));
                }
                if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                    return Err(failed(format!(
                        "road {what} under {} at sample {k} (t = {} s) is {}",
                        corner.key(),
                        inputs.time(k),
                        values[k]
                    )));
                }
            }
        }
        Ok(())
    }

    /// Integrates the car from `start` over the inputs, with the road heights interpolated
    /// linearly between the inputs' instants and their rate the slope of that interpolation, the
    /// road the multibody build's kinematic road bodies follow. Each interval is integrated on its own, so the kinks of the input fall on step
    /// boundaries and cost the method no order.
    /// `observe` sees every instant t_k with the state and the road there: its height, and the
    /// inputs' own rate at t_k, which is what the other builds report the instants with. An error
    /// from `observe` stops the run.
    pub fn simulate(
        &self,
        car: &Car,
        inputs: &WheelInputs,
        start: State,
        observe: impl FnMut(usize, &State, &RoadPoint) -> Result<(), BuildError>,
    ) -> Result<(), BuildError> {
        self.simulate_events(car, inputs, start, observe, |_, _| {})
    }

    /// [`Self::simulate`], telling `event` the time of every located event (a stop's contact or
    /// release, a damper knee, a tyre's lift-off or touch-down) and the state there.
    pub fn simulate_events(
        &self,
        car: &Car,
        inputs: &WheelInputs,
        start: State,
        mut observe: impl FnMut(usize, &State, &RoadPoint) -> Result<(), BuildError>,
        mut event: impl FnMut(f64, &State),
    ) -> Result<(), BuildError> {
        self.check_settings(inputs)?;
        let n = inputs.len();
        let dt = inputs.dt;
        let initial = inputs.heights_at(0);
        let height = |k: usize| {
            let h = inputs.heights_at(k);
            [0, 1, 2, 3].map(|i| h[i] - initial[i])
        };
        let slope = |k: usize| {
            let (a, b) = (height(k), height(k + 1));
            [0, 1, 2, 3].map(|i| (b[i] - a[i]) / dt)
        };
        let tolerance = Tolerance {
            rtol: self.rtol,
            atol_q: self.atol,
            atol_v: self.atol * car.fastest_rate(),
            split: NDOF,
        };
        let road = |k: usize| RoadPoint {
            height: height(k),
            rate: inputs.rates_at(k),
        };
        observe(0, &start, &road(0))?;
        let mut y = start.pack();
        let mut h = dt;
        let mut mode = car.mode(&start, &road(0));
        for k in 0..n - 1 {
            let (w0, rate) = (height(k), slope(k));
            let road_at = |tau: f64| RoadPoint {
                height: [0, 1, 2, 3].map(|i| w0[i] + rate[i] * tau),
                rate,
            };
            let derivative = |tau: f64, y: &Phase, mode: &Mode| -> Option<Phase> {
                let s = State::unpack(y);
                let a = car.acceleration_in(mode, &s, &road_at(tau))?;
                let mut d = Phase::zeros();
                d.fixed_rows_mut::<NDOF>(0).copy_from(&s.v);
                d.fixed_rows_mut::<NDOF>(NDOF).copy_from(&a);
                Some(d)
            };
            let t0 = inputs.time(k);
            let switch = |tau: f64, y: &Phase, mode: &Mode| {
                car.switch(mode, &State::unpack(y), &road_at(tau))
            };
            let settle = |tau: f64, y: &Phase| car.mode(&State::unpack(y), &road_at(tau));
            let mut located = |tau: f64, y: &mut Phase| event(t0 + tau, &State::unpack(y));
            let events = (!car.smooth).then_some(Events {
                switch: &switch,
                settle: &settle,
                located: &mut located,
            });
            dormand_prince(
                derivative, events, &mut mode, &mut y, dt, &mut h, &tolerance,
            )
            .map_err(|f| f.into_error(t0))?;
            if let Some(i) = y.iter().position(|v| !v.is_finite()) {
                let (body, name) = describe(i % NDOF);
                let what = if i < NDOF { "" } else { " rate" };
                return Err(diverged(
                    inputs.time(k + 1),
                    &body,
                    format!("{name}{what} is {}", y[i]),
                ));
            }
            if y[PITCH].abs() > PITCH_LIMIT {
                return Err(diverged(
                    inputs.time(k + 1),
                    "chassis",
                    format!(
                        "pitch {} rad is near ±90°, where the Euler angles are singular",
                        y[PITCH]
                    ),
                ));
            }
            observe(k + 1, &State::unpack(&y), &road(k + 1))?;
        }
        Ok(())
    }
}

impl Engine for Nonlinear {
    fn name(&self) -> &str {
        NAME
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        self.check_settings(inputs)?;
        // The analytic build's static state, so that both builds carry the same preloads.
        let preload = StaticState::solve(vehicle, &Model::new(vehicle), inputs.heights_at(0));
        let parts = match &self.parts {
            Some(parts) => parts.clone(),
            None => vehicle.parts(),
        };
        let parts = match self.fault {
            Some(fault) => fault.apply_to_parts(parts),
            None => parts,
        };
        let car = Car::with_parts(vehicle, &preload, self.wheel_inertia, &parts);
        let mut traces = Traces::with_capacity(inputs.len());
        self.simulate(&car, inputs, State::rest(), |k, s, road| {
            let a = car
                .acceleration(s, road)
                .ok_or_else(|| diverged(inputs.time(k), "chassis", SINGULAR.to_string()))?;
            traces.push(inputs.time(k), &car.sample(s, &a, road));
            Ok(())
        })?;
        traces.warn_on_lift_off();
        Ok(traces)
    }
}
