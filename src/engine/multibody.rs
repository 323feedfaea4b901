//! The multibody build: the same car assembled from rigid bodies and joints in rapier3d-f64 and
//! stepped by rapier's solver. Why the assembly looks the way it does (wheels at CG height, a
//! tyre joint that locks nothing, a kinematic road, ForceBased motors) is in `docs/multibody.md`,
//! with the measurements behind each choice.
//!
//! World frame = ISO 8855 at static equilibrium: origin at the sprung CG, x forward, y left, z up,
//! gravity along −z. The chassis is level at static equilibrium and every preload sits in a motor
//! target, so t = 0 is exact equilibrium and every channel reads its deviation from it directly.

use crate::channels::{self, Sample, Traces, N_CHANNELS};
use crate::engine::registry::{self, BuildSettings, Entry, Overrides, Table};
use crate::engine::{BuildError, Engine};
use crate::limits;
use crate::model::{wheel_dof, Model, StaticState, VecQ};
use crate::parts::{Parts, Pieces, Tyre};
use crate::road::WheelInputs;
use crate::vehicle::{Corner, Vehicle};
use rapier3d_f64::glamx::EulerRot;
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The build's registry name.
pub const NAME: &str = "multibody";

/// The build's registration: `[multibody]` in scenario files.
pub(crate) const ENTRY: Entry = Entry {
    name: NAME,
    table: Table::One,
    settings: registry::read::<MultibodySettings>,
    linear: false,
};

/// Rotational inertia of each wheel body, kg m². The prismatic joint makes a wheel turn with the
/// chassis, so whatever inertia it has is added to the chassis'; the linear model has none.
/// Zero would mean infinite inertia in rapier (`inv(0) = 0`), so it is small, not zero:
/// 0.01 kg m² is 2e-5 of the sedan's roll inertia.
pub const WHEEL_INERTIA: f64 = 0.01;

/// Gauss–Seidel sweeps over the joints per substep. rapier's default of one leaves the joint
/// impulses unconverged (joints are not warm-started): a car at rest drifts by ~1 µm, the first
/// step kicks the body by ~2e-3 m/s², and the sweep order breaks left/right symmetry (a symmetric
/// car on an in-phase road rolls by 1e-6 rad). Two sweeps hold rest to 1e-12 and symmetry to
/// 1e-11, but at 5 substeps they leave an unconverged error on the cars with anti-roll bars (the
/// bar joint couples the wheels) that is not first order in h_sub, so the extrapolation's coarse
/// run cannot cancel it: SUV 2 Hz roll sine, extrapolated (5, 10) 1.9e-3 with two sweeps (worse
/// than the raw run's 6.0e-4), 2.7e-4 with three, 3.5e-5 with four. Four cost 24 % more
/// instructions per substep than two.
pub const PGS_ITERATIONS: usize = 4;

/// How the chassis→wheel prismatic joints are solved. The tyre joints close kinematic loops
/// through the road and are impulse joints either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum JointFlavour {
    /// Maximal coordinates with constraint impulses (rapier's `ImpulseJointSet`).
    #[default]
    Impulse,
    /// Reduced coordinates (rapier's `MultibodyJointSet`): chassis root, wheels as links.
    Multibody,
}

/// Solver substeps per physics step: 10 000 puts h_sub at 0.1 µs at the default step, a thousand
/// times finer than the convergence studies go (160), and a run at 10 000 already takes minutes.
pub(crate) const MAX_SUBSTEPS: usize = 10_000;

/// The constants of [`MultibodySettings::numerical_error`], each fitted as the largest relative
/// amplitude error any default limit needs between the multibody and nonlinear builds at the
/// defaults (2√2·NRMSE, the peak error, the tube's largest error over half the range; the
/// correlation limit follows the NRMSE's, `compare::Limits::measured`), over every channel of the
/// shipped scenarios and of 80 random cars (the sedan with each parameter within ±30 %, seeded
/// apart from tests/it/false_alarms.rs, on the left and both-sides bumps and the 1 Hz anti-phase
/// and 8 Hz in-phase sines), times a margin of 2, as an NRMSE (over 2√2) and per unit of the step
/// (docs/metrics.md, "The multibody build's numerical error").
///
/// c₁ for a smooth car, raw, s⁻¹: the worst need is 0.0276 at h_sub = 1e-4 s (a random car's
/// left bump, tyre_fr's tube; shipped: 0.0166, the sedan's left bump, tyre_fr's tube).
const SMOOTH_FIRST_ORDER: f64 = 195.0;
/// c₂ for a smooth car, extrapolated, s⁻²: the worst need is 1.06e-3 at h_fine = 1e-4 s,
/// h_coarse = 2e-4 s (a random car's left bump, wheel_rr's peak error; shipped: 4.1e-4, the
/// sedan's left bump, wheel_fr's peak error).
const SMOOTH_SECOND_ORDER: f64 = 37_500.0;
/// c₁ for a car with events, which runs raw, s⁻¹: the worst need is 0.0352 at h_sub = 1e-4 s
/// (SUV bump stop, pitch_acc's tube at the stop's contact; lift-off 0.0305, pothole 0.0196).
const EVENTS_FIRST_ORDER: f64 = 250.0;

/// Physics step settings. In scenario files every key is optional (defaults below).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MultibodySettings {
    /// Physics step, s. Must divide the inputs' step (see [`MultibodyEngine::run`]).
    pub dt: f64,
    /// Solver substeps per physics step (rapier's `num_solver_iterations`): the springs are
    /// integrated at h_sub = dt / substeps, which is what decides accuracy.
    pub substeps: usize,
    /// How each wheel is held to the chassis.
    pub joints: JointFlavour,
    /// Richardson extrapolation: the build runs at `substeps` and at `substeps / 2` (side by
    /// side, 1.5× the substeps of one run) and reports the positions x_f + (x_f − x_c)/(r − 1),
    /// r the ratio of the two substeps, from which every channel is then taken. A car with
    /// events (damper knees, stops, lift-off) runs raw whatever this says: Richardson does not
    /// hold across an event. rapier's error is first
    /// order in h_sub, so the combination cancels it: on the sedan bump the worst channel against
    /// the nonlinear build goes from 1.2e-3 to 4.8e-5 at the default step (docs/multibody.md).
    pub extrapolate: bool,
}

impl Default for MultibodySettings {
    fn default() -> Self {
        MultibodySettings {
            dt: 1.0 / 1000.0,
            substeps: 10,
            joints: JointFlavour::Impulse,
            extrapolate: true,
        }
    }
}

impl MultibodySettings {
    /// The solver's integration step h_sub, s (of the finer run when extrapolating).
    pub fn substep(&self) -> f64 {
        self.dt / self.substeps as f64
    }

    /// The multibody build's numerical error at these settings on `vehicle`, as an NRMSE whose
    /// budget 2√2·e covers, with a margin of 2, the largest error any default limit needs against
    /// the nonlinear build (which carries the same car exactly) over the shipped scenarios and 80
    /// random cars, scaled with the step by the order the scheme has (docs/metrics.md, "The
    /// multibody build's numerical error"):
    /// - a smooth car (no damper knee, no stop, bilateral tyres), extrapolated: the residual is
    ///   second order, c₂·h_fine·h_coarse; 7.5e-4 at the defaults;
    /// - a smooth car, raw: first order, c₁·h_sub;
    /// - a car with events (stop contact, lift-off, damper knees): Richardson does not hold
    ///   across an event, so the build runs raw and its first-order bound stands (0.025 at the
    ///   defaults: an acceleration's spike at a contact).
    pub fn numerical_error(&self, vehicle: &Vehicle) -> f64 {
        let h = self.substep();
        if !vehicle.parts().is_smooth() {
            EVENTS_FIRST_ORDER * h
        } else if self.extrapolate {
            SMOOTH_SECOND_ORDER * h * self.coarse().substep()
        } else {
            SMOOTH_FIRST_ORDER * h
        }
    }

    /// The coarser run of an extrapolating build: half the substeps (rounded down).
    fn coarse(&self) -> MultibodySettings {
        MultibodySettings {
            substeps: self.substeps / 2,
            ..*self
        }
    }

    pub(crate) fn validate(&self) -> Result<(), BuildError> {
        self.check()
            .map_err(|(key, rule)| failed(format!("{key} {rule}")))
    }

    /// The rules of the settings, as the key and the rule broken: scenario files report them at
    /// their key, the build as its failure. The physics step is a `limits::TIME_STEP`; the
    /// substeps at most `MAX_SUBSTEPS`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        limits::TIME_STEP
            .check(self.dt)
            .map_err(|rule| ("dt", rule.to_string()))?;
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return Err((
                "substeps",
                format!("must be 1 to {MAX_SUBSTEPS}, got {}", self.substeps),
            ));
        }
        if self.extrapolate && self.substeps < 2 {
            return Err((
                "substeps",
                format!(
                    "must be at least 2 with extrapolate = true (the coarser run takes half of \
                     them), got {}",
                    self.substeps
                ),
            ));
        }
        Ok(())
    }

    /// Physics steps per input step: the inputs' step must be an integer multiple of `dt`, so
    /// that every output instant is a physics instant and no output is interpolated.
    pub fn steps_per_sample(&self, input_dt: f64) -> Result<usize, BuildError> {
        let ratio = input_dt / self.dt;
        let m = ratio.round();
        if !(input_dt.is_finite() && input_dt > 0.0) || m < 1.0 || (ratio - m).abs() > 1e-6 * m {
            return Err(failed(format!(
                "the inputs' step {input_dt} s must be an integer multiple of the physics dt {} s \
                 (ratio {ratio})",
                self.dt
            )));
        }
        Ok(m as usize)
    }
}

impl MultibodySettings {
    /// The settings with the study's substeps and extrapolation, where it sets them.
    fn overridden(&self, overrides: &Overrides) -> MultibodySettings {
        MultibodySettings {
            substeps: overrides.substeps.unwrap_or(self.substeps),
            extrapolate: overrides.extrapolate.unwrap_or(self.extrapolate),
            ..*self
        }
    }
}

impl BuildSettings for MultibodySettings {
    fn check(&self) -> Result<(), (&'static str, String)> {
        MultibodySettings::check(self)
    }

    fn check_step(&self, dt: f64) -> Result<(), registry::StepRule> {
        self.steps_per_sample(dt)
            .map(|_| ())
            .map_err(|_| registry::StepRule::NotAMultiple {
                build: NAME,
                key: "multibody.dt",
                step: self.dt,
                dt,
            })
    }

    fn engine(
        &self,
        _: &str,
        _: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError> {
        Ok(Box::new(MultibodyEngine::new(self.overridden(overrides))?))
    }

    /// The substep h_sub.
    fn step(&self, overrides: &Overrides) -> f64 {
        self.overridden(overrides).substep()
    }

    /// The measured error at these settings ([`MultibodySettings::numerical_error`]).
    fn numerical_error(&self, overrides: &Overrides, vehicle: &Vehicle) -> f64 {
        self.overridden(overrides).numerical_error(vehicle)
    }

    fn fixed_step(&self) -> Option<f64> {
        Some(self.dt)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(*self)
    }
}

fn failed(message: impl Into<String>) -> BuildError {
    BuildError::Failed {
        build: NAME.to_string(),
        message: message.into(),
    }
}

fn diverged(time: f64, body: impl Into<String>, quantity: String) -> BuildError {
    BuildError::Diverged {
        build: NAME.to_string(),
        time,
        body: body.into(),
        quantity,
    }
}

/// Bounds of the health checks, three or more orders of magnitude above a healthy run: over the
/// test bump the wheels stay within 2.5e-9 m of their axes at 10 substeps (2.2e-7 m at one), and
/// the chassis within 3.4e-6 m of the origin in x/y and 2.7e-6 rad in yaw.
pub mod bounds {
    /// A wheel centre's distance from its prismatic axis, m.
    pub(crate) const AXIS_OFFSET: f64 = 1e-3;
    /// Chassis CG travel in x or y, m: tyre forces are vertical, so nothing drives it.
    pub(crate) const PLANAR_DRIFT: f64 = 1e-2;
    /// Chassis yaw, rad: vertical forces have no moment about z.
    pub(crate) const YAW_DRIFT: f64 = 1e-2;
    /// Energy may rise over a stretch with the road standing still by this fraction of its value
    /// at the start of the stretch plus [`ENERGY_FLOOR`]. Loose on purpose: the step-end energy of
    /// a first-order integrator oscillates by ~ω·h_sub about its mean, while a diverging run
    /// grows without bound.
    pub(crate) const ENERGY_GROWTH: f64 = 0.25;
    /// J.
    pub(crate) const ENERGY_FLOOR: f64 = 1e-3;
}

/// The build, configured once; [`Engine::run`] assembles a fresh world per run.
#[derive(Debug, Clone, PartialEq)]
pub struct MultibodyEngine {
    settings: MultibodySettings,
    /// `None`: the vehicle's own ([`Vehicle::parts`]).
    parts: Option<Parts>,
}

impl MultibodyEngine {
    /// The build with `settings`, once they are checked.
    pub fn new(settings: MultibodySettings) -> Result<Self, BuildError> {
        settings.validate()?;
        Ok(MultibodyEngine {
            settings,
            parts: None,
        })
    }

    /// The same build carrying `parts`.
    pub fn with_parts(self, parts: Parts) -> MultibodyEngine {
        MultibodyEngine {
            parts: Some(parts),
            ..self
        }
    }

    /// The settings the build runs with.
    pub fn settings(&self) -> &MultibodySettings {
        &self.settings
    }
}

/// Where a configuration sits, as deviations from static equilibrium: the linear model's
/// coordinates q = [z, φ, θ, z_fl, z_fr, z_rl, z_rr] plus what the model does not have.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Configuration {
    /// The linear model's coordinates q, deviations from static equilibrium (m, rad).
    pub q: VecQ,
    /// Suspension compression of each corner, along the chassis z axis.
    pub suspension: [f64; 4],
    /// Each wheel centre's x and y from its prismatic axis, chassis axes: zero for a perfect
    /// joint.
    pub(crate) off_axis: [[f64; 2]; 4],
    /// Chassis CG travel in x and y, and yaw.
    pub planar: [f64; 3],
}

impl Configuration {
    /// The Richardson combination of this configuration (the finer run) with `coarse`, the same
    /// instant at a substep `ratio` times coarser, for an error first order in h_sub. Every
    /// coordinate is combined; the health checks read each run's own.
    fn extrapolated(&self, coarse: &Configuration, ratio: f64) -> Configuration {
        let x = |f: f64, c: f64| richardson(c, f, ratio, 1.0);
        Configuration {
            q: self.q.zip_map(&coarse.q, x),
            suspension: [0, 1, 2, 3].map(|i| x(self.suspension[i], coarse.suspension[i])),
            off_axis: [0, 1, 2, 3]
                .map(|i| [0, 1].map(|k| x(self.off_axis[i][k], coarse.off_axis[i][k]))),
            planar: [0, 1, 2].map(|k| x(self.planar[k], coarse.planar[k])),
        }
    }
}

/// Richardson extrapolation to h → 0 of a quantity whose error is of order `order` in h, from
/// its values at a coarse and a fine step (`ratio` = h_coarse / h_fine): y_fine + (y_fine −
/// y_coarse) / (ratio^order − 1), i.e. 2·y_fine − y_coarse for first order and halving.
pub fn richardson(coarse: f64, fine: f64, ratio: f64, order: f64) -> f64 {
    fine + (fine - coarse) / (ratio.powf(order) - 1.0)
}

/// The bodies in the order [`Assembly::check`] reads them: chassis, then wheels FL, FR, RL, RR.
const BODY_NAMES: [&str; 5] = ["chassis", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr"];

/// The rapier world of one car, with the handles and references the build reads it through.
pub struct Assembly {
    /// The rapier world: bodies, joints and solver.
    pub world: PhysicsWorld,
    /// Handle of the chassis body.
    pub chassis: RigidBodyHandle,
    /// Handles of the wheel bodies, FL, FR, RL, RR.
    pub wheels: [RigidBodyHandle; 4],
    /// Handles of the kinematic road bodies under the wheels, FL, FR, RL, RR.
    pub roads: [RigidBodyHandle; 4],
    /// Corner positions in chassis axes (the prismatic anchors).
    anchors: [Vector; 4],
    /// Road heights at t = 0.
    road0: [f64; 4],
    statics: StaticState,
    vehicle: Vehicle,
    joints: JointFlavour,
    parts: Parts,
    /// The motors that carry the piecewise laws, `None` for a smooth car (its motors never change).
    laws: Option<Laws>,
}

/// A suspension joint of either flavour, to rewrite its motor.
#[derive(Clone, Copy)]
enum SuspensionJoint {
    Impulse(ImpulseJointHandle),
    Multibody(MultibodyJointHandle),
}

/// The motors of a car with piecewise laws and what each one carries now. Within a piece every
/// law is affine in the travel and its rate, so one motor carries it exactly, implicitly, like
/// the linear car's springs: stiffness and damping are the piece's slopes, the target its
/// offset. Between steps the pieces are chosen afresh from the state.
struct Laws {
    suspension: [SuspensionJoint; 4],
    tyres: [ImpulseJointHandle; 4],
    held: [(Pieces, bool); 4],
    /// The suspension and tyre deflection rates at the last step's start and that step's
    /// length, to extrapolate where the next step ends.
    last: Option<([f64; 4], [f64; 4], f64)>,
}

/// Where each corner's laws stand: suspension compression and rate, tyre deflection from static
/// and rate.
struct CornerState {
    s: [f64; 4],
    s_rate: [f64; 4],
    tyre: [f64; 4],
    tyre_rate: [f64; 4],
}

impl Assembly {
    /// Builds the car in static equilibrium on a road with heights `road0` under the wheels.
    pub fn new(vehicle: &Vehicle, settings: &MultibodySettings, road0: [f64; 4]) -> Assembly {
        Assembly::with_parts(vehicle, settings, road0, &vehicle.parts())
    }

    /// [`Assembly::new`] carrying `parts`. The bars are joints between the two wheels of an axle
    /// (see `anti_roll_joint`); the damper curves, stops and unilateral tyres are the
    /// suspension and tyre motors, set to the pieces that hold before every step.
    pub fn with_parts(
        vehicle: &Vehicle,
        settings: &MultibodySettings,
        road0: [f64; 4],
        parts: &Parts,
    ) -> Assembly {
        let model = Model::new(vehicle);
        let statics = StaticState::solve(vehicle, &model, road0);
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -vehicle.gravity);
        world.integration_parameters.dt = settings.dt;
        world.integration_parameters.num_solver_iterations = settings.substeps;
        world.integration_parameters.num_internal_pgs_iterations = PGS_ITERATIONS;

        let b = &vehicle.body;
        // can_sleep(false) everywhere: a car at rest must keep responding to the road, and a
        // sleeping road body would stop moving the tyres.
        let chassis = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    b.mass,
                    Vector::new(b.roll_inertia, b.pitch_inertia, b.yaw_inertia),
                )),
        );
        let anchors =
            Corner::ALL.map(|c| Vector::new(vehicle.corner_x(c), vehicle.corner_y(c), 0.0));
        let mut wheels = [chassis; 4];
        let mut roads = [chassis; 4];
        let mut suspension_joints = Vec::with_capacity(4);
        let mut tyre_joints = Vec::with_capacity(4);
        for corner in Corner::ALL {
            let i = corner.index();
            let p = vehicle.corner(corner);
            // At CG height: a wheel off the CG plane would swing sideways as the chassis rolls
            // and add m·h² to the roll and pitch inertias, which the linear model does not have.
            let wheel = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .can_sleep(false)
                    .translation(anchors[i])
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        p.unsprung_mass,
                        Vector::splat(WHEEL_INERTIA),
                    )),
            );
            let road = world.bodies.insert(
                RigidBodyBuilder::kinematic_position_based()
                    .can_sleep(false)
                    .translation(Vector::new(anchors[i].x, anchors[i].y, road0[i])),
            );
            // The motor pushes body 2 by −k(s − target); with s = 0 at static equilibrium the
            // targets carry the preloads: the spring pushes the wheel down by its static load,
            // the tyre pushes it up by its own.
            let st = &statics.corners[i];
            let suspension = PrismaticJointBuilder::new(Vector::Z)
                .local_anchor1(anchors[i])
                .local_anchor2(Vector::ZERO)
                .motor_position(
                    -st.spring_load / p.spring_stiffness,
                    p.spring_stiffness,
                    p.damping,
                )
                .motor_model(MotorModel::ForceBased);
            suspension_joints.push(match settings.joints {
                JointFlavour::Impulse => SuspensionJoint::Impulse(
                    world
                        .impulse_joints
                        .insert(chassis, wheel, suspension, true),
                ),
                JointFlavour::Multibody => SuspensionJoint::Multibody(
                    world
                        .multibody_joints
                        .insert(chassis, wheel, suspension, true)
                        .expect("a chassis with four wheel links is a tree"),
                ),
            });
            // Locks nothing: the loop chassis→wheel→road→(ground) is closed in z only. Locking
            // x/y here over-constrains it against the prismatic joint.
            let tyre = GenericJointBuilder::new(JointAxesMask::empty())
                .local_anchor1(Vector::new(0.0, 0.0, -road0[i]))
                .local_anchor2(Vector::ZERO)
                .motor_position(
                    JointAxis::LinZ,
                    st.tyre_load / p.tyre_stiffness,
                    p.tyre_stiffness,
                    p.tyre_damping,
                )
                .motor_model(JointAxis::LinZ, MotorModel::ForceBased);
            tyre_joints.push(world.impulse_joints.insert(road, wheel, tyre, true));
            wheels[i] = wheel;
            roads[i] = road;
        }
        for (axle, [left, right]) in [[0, 1], [2, 3]].into_iter().enumerate() {
            let bar = parts.anti_roll[axle];
            if !bar.is_none() {
                let track = 2.0 * vehicle.corner_y(Corner::ALL[left]);
                world.impulse_joints.insert(
                    wheels[left],
                    wheels[right],
                    anti_roll_joint(bar.wheel_rate(track)),
                    true,
                );
            }
        }
        let laws = (!parts.is_smooth()).then(|| Laws {
            suspension: [0, 1, 2, 3].map(|i| suspension_joints[i]),
            tyres: [0, 1, 2, 3].map(|i| tyre_joints[i]),
            held: [(Pieces::default(), true); 4],
            last: None,
        });
        let mut assembly = Assembly {
            world,
            chassis,
            wheels,
            roads,
            anchors,
            road0,
            statics,
            vehicle: vehicle.clone(),
            joints: settings.joints,
            parts: parts.clone(),
            laws,
        };
        assembly.hold_laws(true);
        assembly
    }

    /// The tyre of a corner at its static load, with the parts' contact rule.
    fn tyre(&self, corner: Corner) -> Tyre {
        let p = self.vehicle.corner(corner);
        Tyre {
            stiffness: p.tyre_stiffness,
            damping: p.tyre_damping,
            static_load: self.statics.corners[corner.index()].tyre_load,
            unilateral: self.parts.unilateral_tyres,
        }
    }

    /// Each suspension's compression rate, m/s: the wheel's velocity relative to its corner of
    /// the chassis, along the chassis z axis.
    fn suspension_rates(&self) -> [f64; 4] {
        let c = &self.world.bodies[self.chassis];
        let axis = c.rotation() * Vector::Z;
        [0, 1, 2, 3].map(|i| {
            let w = &self.world.bodies[self.wheels[i]];
            let corner = c.position().transform_point(self.anchors[i]);
            let anchor_velocity = c.linvel() + c.angvel().cross(corner - c.translation());
            (w.linvel() - anchor_velocity).dot(axis)
        })
    }

    /// Sets every motor whose piece (or tyre state) has changed to the piece that holds now:
    /// suspension stiffness ks plus the stops' slopes, damping the damper's slope, and the target
    /// where the affine force −k·(s − target) is the piece's; the tyre's motor its own law while
    /// it pushes and nothing while it does not. `force` rewrites all of them.
    fn corner_state(&self) -> CornerState {
        let config = self.configuration();
        let road = self.road();
        let mut state = CornerState {
            s: config.suspension,
            s_rate: self.suspension_rates(),
            tyre: [0.0; 4],
            tyre_rate: [0.0; 4],
        };
        for corner in Corner::ALL {
            let i = corner.index();
            let w = &self.world.bodies[self.wheels[i]];
            state.tyre[i] = (road[i] - self.road0[i]) - config.q[wheel_dof(corner)];
            state.tyre_rate[i] = self.world.bodies[self.roads[i]].linvel().z - w.linvel().z;
        }
        state
    }

    fn hold_laws(&mut self, force: bool) {
        let Some(laws) = &self.laws else { return };
        let now = self.corner_state();
        let mut changes = Vec::new();
        for corner in Corner::ALL {
            let i = corner.index();
            let pieces = self.parts.corners[i].pieces_at(now.s[i], now.s_rate[i]);
            let pushing = self.tyre(corner).pushes(now.tyre[i], now.tyre_rate[i]);
            if force || laws.held[i] != (pieces, pushing) {
                changes.push((i, pieces, pushing));
            }
        }
        for (i, pieces, pushing) in changes {
            let corner = Corner::ALL[i];
            let p = self.vehicle.corner(corner).clone();
            let parts = &self.parts.corners[i];
            // The piece's force resisting compression is F0 + k·s + c·ṡ; read k, c and F0 off
            // the law itself, so the motor cannot disagree with it.
            let at = |s: f64, rate: f64| parts.force_in(&pieces, s, rate);
            let offset = at(0.0, 0.0);
            let c = at(0.0, 1.0) - offset;
            let k = p.spring_stiffness + (at(1.0, 0.0) - offset);
            let preload = self.statics.corners[i].spring_load + offset;
            let laws = self.laws.as_mut().expect("checked above");
            laws.held[i] = (pieces, pushing);
            let (suspension, tyre_joint) = (laws.suspension[i], laws.tyres[i]);
            let set = |data: &mut GenericJoint| {
                data.set_motor(JointAxis::LinX, -preload / k, 0.0, k, c);
            };
            match suspension {
                SuspensionJoint::Impulse(h) => set(&mut self
                    .world
                    .impulse_joints
                    .get_mut(h, true)
                    .expect("built")
                    .data),
                SuspensionJoint::Multibody(h) => {
                    let (body, link) = self.world.multibody_joints.get_mut(h).expect("built");
                    set(&mut body.link_mut(link).expect("built").joint.data)
                }
            }
            // A motor of zero stiffness and damping would be a rigid velocity lock in rapier
            // (its compliance is 1/(h²k + hc)), so a tyre that does not push keeps its law and
            // has its force bounded to zero instead.
            let max_force = if pushing { Real::MAX } else { 0.0 };
            self.world
                .impulse_joints
                .get_mut(tyre_joint, true)
                .expect("built")
                .data
                .set_motor_max_force(JointAxis::LinZ, max_force);
        }
    }

    /// The static equilibrium the world was assembled in.
    pub fn statics(&self) -> &StaticState {
        &self.statics
    }

    /// Where the road under each wheel is to be at the end of the next step; rapier moves the
    /// road bodies there linearly across the substeps.
    pub fn set_road(&mut self, heights: [f64; 4]) {
        for (i, h) in self.roads.iter().enumerate() {
            let road = &mut self.world.bodies[*h];
            let t = road.translation();
            road.set_next_kinematic_translation(Vector::new(t.x, t.y, heights[i]));
        }
    }

    /// Advances the world by one physics step.
    pub fn step(&mut self) {
        self.hold_laws(false);
        self.world.step();
    }

    /// One physics step with the road moving linearly to `heights`. A car with piecewise laws
    /// whose held pieces, extrapolated over the step from the rates now and at the last step,
    /// would change within it takes the step in two, split where the change is predicted, so
    /// that each law switches near its event rather than at the next step's start.
    pub fn advance(&mut self, heights: [f64; 4]) {
        let dt = self.world.integration_parameters.dt;
        let split = self.predicted_event(dt);
        if let Some(tau) = split {
            let from = self.road();
            let part = tau / dt;
            self.world.integration_parameters.dt = tau;
            self.set_road([0, 1, 2, 3].map(|i| from[i] + part * (heights[i] - from[i])));
            self.step();
            self.world.integration_parameters.dt = dt - tau;
        }
        self.set_road(heights);
        self.step();
        self.world.integration_parameters.dt = dt;
    }

    /// The first instant within the next `dt` at which a held piece or tyre state stops
    /// holding, with each corner's state extrapolated linearly (its rates' change over the last
    /// step giving the accelerations) and each event function interpolated linearly between the
    /// step's ends. `None` when none changes, or the change is within 0.1 % of either end.
    fn predicted_event(&mut self, dt: f64) -> Option<f64> {
        let laws = self.laws.as_ref()?;
        let now = self.corner_state();
        let accel = |rate: &[f64; 4], last: &[f64; 4], h: f64| {
            [0, 1, 2, 3].map(|i| (rate[i] - last[i]) / h)
        };
        let (s_acc, tyre_acc) = match laws.last {
            Some((s_last, tyre_last, h)) => (
                accel(&now.s_rate, &s_last, h),
                accel(&now.tyre_rate, &tyre_last, h),
            ),
            None => ([0.0; 4], [0.0; 4]),
        };
        let mut first: Option<f64> = None;
        for corner in Corner::ALL {
            let i = corner.index();
            let (pieces, pushing) = laws.held[i];
            let parts = &self.parts.corners[i];
            let tyre = self.tyre(corner);
            let g = |s: f64, sr: f64, d: f64, dr: f64| {
                let g = parts.switch(&pieces, s, sr);
                if tyre.unilateral {
                    g.min(tyre.switch(pushing, d, dr))
                } else {
                    g
                }
            };
            let g0 = g(now.s[i], now.s_rate[i], now.tyre[i], now.tyre_rate[i]);
            let g1 = g(
                now.s[i] + now.s_rate[i] * dt,
                now.s_rate[i] + s_acc[i] * dt,
                now.tyre[i] + now.tyre_rate[i] * dt,
                now.tyre_rate[i] + tyre_acc[i] * dt,
            );
            if g0 >= 0.0 && g1 < 0.0 {
                let tau = dt * g0 / (g0 - g1);
                first = Some(first.map_or(tau, |t: f64| t.min(tau)));
            }
        }
        self.laws.as_mut().expect("checked above").last = Some((now.s_rate, now.tyre_rate, dt));
        first.filter(|&tau| tau > 1e-3 * dt && tau < (1.0 - 1e-3) * dt)
    }

    /// Road height under each wheel now.
    pub fn road(&self) -> [f64; 4] {
        self.roads.map(|h| self.world.bodies[h].translation().z)
    }

    /// Where the assembly sits now, as deviations from static equilibrium.
    pub fn configuration(&self) -> Configuration {
        let c = &self.world.bodies[self.chassis];
        let pose = *c.position();
        let (yaw, pitch, roll) = c.rotation().to_euler(EulerRot::ZYX);
        let mut q = VecQ::zeros();
        q[0] = pose.translation.z;
        q[1] = roll;
        q[2] = pitch;
        let mut suspension = [0.0; 4];
        let mut off_axis = [[0.0; 2]; 4];
        for corner in Corner::ALL {
            let i = corner.index();
            let w = self.world.bodies[self.wheels[i]].translation();
            q[wheel_dof(corner)] = w.z;
            let local = pose.inverse_transform_point(w) - self.anchors[i];
            suspension[i] = local.z;
            off_axis[i] = [local.x, local.y];
        }
        Configuration {
            q,
            suspension,
            off_axis,
            planar: [pose.translation.x, pose.translation.y, yaw],
        }
    }

    /// Puts the car at coordinates q (deviations from static equilibrium) at rest: chassis at
    /// heave q₀ with roll q₁ and pitch q₂, each wheel on its prismatic axis at height q₃₊ᵢ.
    /// Impulse joints only: reduced-coordinate links take their poses from the joint coordinates,
    /// so moving their bodies would be undone at the next step.
    pub fn displace(&mut self, q: &VecQ) -> Result<(), BuildError> {
        if self.joints != JointFlavour::Impulse {
            return Err(failed(
                "displacing the car is supported with impulse joints only",
            ));
        }
        let rotation = Rotation::from_euler(EulerRot::ZYX, 0.0, q[2], q[1]);
        let pose = Pose::from_parts(Vector::new(0.0, 0.0, q[0]), rotation);
        let axis = rotation * Vector::Z;
        for corner in Corner::ALL {
            let i = corner.index();
            let corner_point = pose.transform_point(self.anchors[i]);
            let slide = (q[wheel_dof(corner)] - corner_point.z) / axis.z;
            let wheel = &mut self.world.bodies[self.wheels[i]];
            wheel.set_position(
                Pose::from_parts(corner_point + axis * slide, rotation),
                true,
            );
            wheel.set_linvel(Vector::ZERO, true);
            wheel.set_angvel(Vector::ZERO, true);
        }
        let chassis = &mut self.world.bodies[self.chassis];
        chassis.set_position(pose, true);
        chassis.set_linvel(Vector::ZERO, true);
        chassis.set_angvel(Vector::ZERO, true);
        Ok(())
    }

    /// Mechanical energy above static equilibrium, J: kinetic energy of the chassis and wheels,
    /// gravity, and the four springs and tyres (½k(s − target)², less its static value).
    pub fn energy(&self) -> f64 {
        self.energy_of(&self.configuration())
    }

    /// [`Self::energy`] with the configuration already read.
    fn energy_of(&self, config: &Configuration) -> f64 {
        let g = self.vehicle.gravity;
        let road = self.road();
        // Kinetic energy from the principal inertias in body axes: rapier's `kinetic_energy`
        // inverts each body's world inverse inertia, which costs more than the rest of the checks.
        let b = &self.vehicle.body;
        let c = &self.world.bodies[self.chassis];
        let omega = c.rotation().inverse() * c.angvel();
        let inertia = Vector::new(b.roll_inertia, b.pitch_inertia, b.yaw_inertia);
        let mut e = 0.5 * (b.mass * c.linvel().length_squared() + (inertia * omega).dot(omega))
            + b.mass * g * config.q[0];
        for corner in Corner::ALL {
            let i = corner.index();
            let p = self.vehicle.corner(corner);
            let st = &self.statics.corners[i];
            let w = &self.world.bodies[self.wheels[i]];
            e += 0.5
                * (p.unsprung_mass * w.linvel().length_squared()
                    + WHEEL_INERTIA * w.angvel().length_squared())
                + p.unsprung_mass * g * config.q[wheel_dof(corner)];
            let spring_target = -st.spring_load / p.spring_stiffness;
            let s = config.suspension[i];
            e += 0.5 * p.spring_stiffness * ((s - spring_target).powi(2) - spring_target.powi(2));
            let tyre_target = st.tyre_load / p.tyre_stiffness;
            let t = config.q[wheel_dof(corner)] - (road[i] - self.road0[i]);
            // A lifted unilateral tyre (t past its free length) stores nothing.
            let squeeze = if self.parts.unilateral_tyres && t > tyre_target {
                0.0
            } else {
                (t - tyre_target).powi(2)
            };
            e += 0.5 * p.tyre_stiffness * (squeeze - tyre_target.powi(2));
            let parts = &self.parts.corners[i];
            if let Some(stop) = &parts.bump_stop {
                e += stop.energy(s);
            }
            if let Some(stop) = &parts.rebound_stop {
                e += stop.energy(-s);
            }
        }
        for (axle, [left, right]) in [[0, 1], [2, 3]].into_iter().enumerate() {
            let track = 2.0 * self.anchors[left].y;
            let (l, r) = (config.suspension[left], config.suspension[right]);
            e += self.parts.anti_roll[axle].energy(track, l, r);
        }
        e
    }

    /// NaN or infinite state, or a joint or the chassis leaving where the model keeps it.
    pub fn check(&self, time: f64) -> Result<Configuration, BuildError> {
        let handles = [
            self.chassis,
            self.wheels[0],
            self.wheels[1],
            self.wheels[2],
            self.wheels[3],
        ];
        for (name, h) in BODY_NAMES.into_iter().zip(handles) {
            let b = &self.world.bodies[h];
            let r = b.rotation();
            let values = [
                ("position", b.translation().is_finite()),
                ("orientation", r.is_finite()),
                ("velocity", b.linvel().is_finite()),
                ("angular velocity", b.angvel().is_finite()),
            ];
            if let Some((what, _)) = values.iter().find(|(_, ok)| !ok) {
                return Err(diverged(
                    time,
                    name,
                    format!("{what} is not finite: {:?}", b.position()),
                ));
            }
        }
        for corner in Corner::ALL {
            let z = self.world.bodies[self.roads[corner.index()]]
                .translation()
                .z;
            if !z.is_finite() {
                return Err(diverged(
                    time,
                    format!("road_{}", corner.suffix()),
                    format!("road height is not finite: {z}"),
                ));
            }
        }
        let config = self.configuration();
        for corner in Corner::ALL {
            let [x, y] = config.off_axis[corner.index()];
            if x * x + y * y > bounds::AXIS_OFFSET * bounds::AXIS_OFFSET {
                return Err(diverged(
                    time,
                    format!("suspension joint {}", corner.suffix()),
                    format!(
                        "wheel {:.3e} m off its prismatic axis (x {x:.3e}, y {y:.3e}; bound {:e} m)",
                        x.hypot(y),
                        bounds::AXIS_OFFSET
                    ),
                ));
            }
        }
        let [x, y, yaw] = config.planar;
        for (what, v, bound) in [
            ("x", x, bounds::PLANAR_DRIFT),
            ("y", y, bounds::PLANAR_DRIFT),
        ] {
            if v.abs() > bound {
                return Err(diverged(
                    time,
                    "chassis",
                    format!("CG drifted {v:.3e} m in {what} (bound {bound:e} m)"),
                ));
            }
        }
        if yaw.abs() > bounds::YAW_DRIFT {
            return Err(diverged(
                time,
                "chassis",
                format!(
                    "yaw drifted to {yaw:.3e} rad (bound {:e} rad)",
                    bounds::YAW_DRIFT
                ),
            ));
        }
        Ok(config)
    }
}

/// An axle's anti-roll bar as a joint from the left wheel to the right one that locks nothing and
/// has a ForceBased LinZ motor of the bar's wheel rate K/t², target 0. The prismatic joints turn
/// both wheels with the chassis, so the left wheel's z axis is the chassis' and the motor's
/// coordinate is the right wheel's height above the left along it, s_right − s_left: the motor
/// pushes the right wheel by −K/t²·(s_right − s_left) and the left by the opposite, the bar's
/// pair exactly (`crate::parts::anti_roll`). rapier applies the left wheel's reaction at the right
/// wheel's centre (its free axes snap the anchor there), so the pair's moment reaches the chassis
/// through the left wheel's prismatic joint as the couple the bar puts on the body, and the
/// force stays an implicit spring like the others, first order in h_sub.
fn anti_roll_joint(rate: f64) -> GenericJoint {
    GenericJointBuilder::new(JointAxesMask::empty())
        .local_anchor1(Vector::ZERO)
        .local_anchor2(Vector::ZERO)
        .motor_position(JointAxis::LinZ, 0.0, rate, 0.0)
        .motor_model(JointAxis::LinZ, MotorModel::ForceBased)
        .build()
}

/// Watches energy over stretches where the road stands still: without input it may only fall.
#[derive(Default)]
struct EnergyWatch {
    /// Road heights and energy at the start of the current still stretch.
    still_since: Option<([f64; 4], f64)>,
}

impl EnergyWatch {
    fn observe(&mut self, time: f64, road: [f64; 4], energy: f64) -> Result<(), BuildError> {
        if !energy.is_finite() {
            return Err(diverged(time, "car", format!("energy is {energy}")));
        }
        match self.still_since {
            Some((r, e0)) if r == road => {
                let limit = e0 + bounds::ENERGY_GROWTH * e0.abs() + bounds::ENERGY_FLOOR;
                if energy > limit {
                    return Err(diverged(
                        time,
                        "car",
                        format!(
                            "energy grew from {e0:.6e} J to {energy:.6e} J with the road still \
                             (bound {limit:.6e} J)"
                        ),
                    ));
                }
            }
            _ => self.still_since = Some((road, energy)),
        }
        Ok(())
    }
}

impl Engine for MultibodyEngine {
    fn name(&self) -> &str {
        NAME
    }

    /// Steps at the physics dt, m = inputs' dt / physics dt steps per input sample, with the road
    /// linearly interpolated between samples (and continued two samples past the last at its last
    /// rate, which the derivatives at the last sample need). Outputs are taken at the input
    /// instants, which are physics instants, so none is interpolated.
    ///
    /// Accelerations and the wheel velocities in the tyre damping force are fourth-order central
    /// differences of the output positions centred on t_k (`second_difference`): no lag, and an
    /// amplitude error of (ωΔ)⁴/90 (2.6e-6 at 20 Hz with Δ = 1 ms) where the three-point quotient
    /// had (ωΔ)²/12 (1.3e-3), which was the larger part of what separated rapier from the exact
    /// builds over the bump. The car is at rest before t = 0, so x_{−2} = x_{−1} = x_0.
    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        if inputs.len() == 0 {
            return Err(failed("the inputs hold no samples"));
        }
        self.settings.steps_per_sample(inputs.dt)?;
        check_inputs(inputs)?;
        let parts = match &self.parts {
            Some(parts) => parts.clone(),
            None => vehicle.parts(),
        };
        let run = |settings: &MultibodySettings| stepped(settings, vehicle, inputs, &parts);
        // Across an event (a stop's contact, a lift-off, a damper knee) the two runs switch laws
        // on different steps, the error is no longer a smooth series in h_sub and the combination
        // puts a spike into the accelerations there (SUV lift-off: one sample outside the tube
        // in heave_acc, roll_acc and pitch_acc at the defaults, though its NRMSE falls from
        // 4.6e-3 to 1.3e-3). So a car with events runs raw.
        if !self.settings.extrapolate || !parts.is_smooth() {
            let (assembly, configs) = run(&self.settings)?;
            return Ok(traces(&assembly, inputs, &configs));
        }
        // The two runs are independent: side by side they cost one run's wall time on two cores.
        let coarse = self.settings.coarse();
        let (fine, coarse_run) = rayon::join(|| run(&self.settings), || run(&coarse));
        let (assembly, fine) = fine?;
        let (_, coarse_run) = coarse_run?;
        let ratio = self.settings.substeps as f64 / coarse.substeps as f64;
        let configs: Vec<Configuration> = fine
            .iter()
            .zip(&coarse_run)
            .map(|(f, c)| f.extrapolated(c, ratio))
            .collect();
        Ok(traces(&assembly, inputs, &configs))
    }
}

/// Steps the car with `settings` over `inputs` (checked by the caller) and returns the world and
/// the configurations at the n + 2 output instants t_0 … t_{n+1}: m = inputs' dt / physics dt
/// physics steps per input sample, the road linearly interpolated between samples and continued
/// two samples past the last at its last rate, which the derivatives at the last sample need.
/// Every health check runs after every physics step.
fn stepped(
    settings: &MultibodySettings,
    vehicle: &Vehicle,
    inputs: &WheelInputs,
    parts: &Parts,
) -> Result<(Assembly, Vec<Configuration>), BuildError> {
    let n = inputs.len();
    let m = settings.steps_per_sample(inputs.dt)?;
    let mut assembly = Assembly::with_parts(vehicle, settings, inputs.heights_at(0), parts);
    let mut energy = EnergyWatch::default();
    let h = settings.dt;
    let mut configs = Vec::with_capacity(n + STENCIL_REACH);
    configs.push(assembly.check(0.0)?);
    // The road past the last sample continues at its last rate.
    let road_at = |j: usize| {
        if j < n {
            return inputs.heights_at(j);
        }
        let (last, rates) = (inputs.heights_at(n - 1), inputs.rates_at(n - 1));
        let ahead = (j + 1 - n) as f64 * inputs.dt;
        [0, 1, 2, 3].map(|i| last[i] + rates[i] * ahead)
    };
    for k in 0..n + STENCIL_REACH - 1 {
        let (from, to) = (road_at(k), road_at(k + 1));
        for j in 1..=m {
            let s = j as f64 / m as f64;
            assembly.advance([0, 1, 2, 3].map(|i| from[i] + s * (to[i] - from[i])));
            let time = (k * m + j) as f64 * h;
            let config = assembly.check(time)?;
            energy.observe(time, assembly.road(), assembly.energy_of(&config))?;
            if j == m {
                configs.push(config);
            }
        }
    }
    Ok((assembly, configs))
}

/// A non-finite road is bad input, not a divergence: rapier would carry on with a road body that
/// never moved there.
fn check_inputs(inputs: &WheelInputs) -> Result<(), BuildError> {
    for corner in Corner::ALL {
        let i = corner.index();
        for (what, series) in [("height", &inputs.height[i]), ("rate", &inputs.rate[i])] {
            if series.len() != inputs.len() {
                return Err(failed(format!(
                    "road {what} under wheel {} has {} samples, the front left {}",
                    corner.suffix(),
                    series.len(),
                    inputs.len()
                )));
            }
            if let Some(k) = series.iter().position(|v| !v.is_finite()) {
                return Err(failed(format!(
                    "road {what} under wheel {} at sample {k} (t = {:.6} s) is {}",
                    corner.suffix(),
                    inputs.time(k),
                    series[k]
                )));
            }
        }
    }
    Ok(())
}

/// How many output instants past t_k the central differences reach.
const STENCIL_REACH: usize = 2;

/// The fourth-order central second difference (−x₊₂ + 16x₊₁ − 30x₀ + 16x₋₁ − x₋₂)/(12Δ²) of
/// `x = [x_{k−2}, …, x_{k+2}]`: error −Δ⁴x⁽⁶⁾/90.
fn second_difference(x: [f64; 5], dt: f64) -> f64 {
    (-(x[4] + x[0]) + 16.0 * (x[3] + x[1]) - 30.0 * x[2]) / (12.0 * dt * dt)
}

/// The fourth-order central first difference (−x₊₂ + 8x₊₁ − 8x₋₁ + x₋₂)/(12Δ): error Δ⁴x⁽⁵⁾/30.
fn first_difference(x: [f64; 5], dt: f64) -> f64 {
    (8.0 * (x[3] - x[1]) - (x[4] - x[0])) / (12.0 * dt)
}

/// The channels at the n input instants from the n + 2 configurations at t_0 … t_{n+1}.
fn traces(assembly: &Assembly, inputs: &WheelInputs, configs: &[Configuration]) -> Traces {
    let n = inputs.len();
    let dt = inputs.dt;
    let mut traces = Traces::with_capacity(n);
    let road0 = inputs.heights_at(0);
    for k in 0..n {
        // Before t = 0 the car stands in equilibrium: x_{−2} = x_{−1} = x_0.
        let stencil = |i: usize| {
            [-2, -1, 0, 1, 2].map(|o: isize| configs[(k as isize + o).max(0) as usize].q[i])
        };
        let now = &configs[k];
        let second = |i: usize| second_difference(stencil(i), dt);
        let mut sample: Sample = [0.0; N_CHANNELS];
        sample[channels::HEAVE] = now.q[0];
        sample[channels::ROLL] = now.q[1];
        sample[channels::PITCH] = now.q[2];
        sample[channels::HEAVE_ACC] = second(0);
        sample[channels::ROLL_ACC] = second(1);
        sample[channels::PITCH_ACC] = second(2);
        let heights = inputs.heights_at(k);
        let rates = inputs.rates_at(k);
        for corner in Corner::ALL {
            let i = corner.index();
            let w = wheel_dof(corner);
            let wheel_rate = first_difference(stencil(w), dt);
            sample[channels::wheel(corner)] = now.q[w];
            sample[channels::susp(corner)] = now.suspension[i];
            sample[channels::tyre(corner)] = assembly
                .tyre(corner)
                .load((heights[i] - road0[i]) - now.q[w], rates[i] - wheel_rate);
        }
        traces.push(inputs.time(k), &sample);
    }
    traces.warn_on_lift_off();
    traces
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::vehicle::sedan;

    #[test]
    fn the_differences_are_exact_to_fifth_degree_and_fourth_order_on_a_sine() {
        // Exact on polynomials up to x⁵, where the error terms Δ⁴x⁽⁶⁾ and Δ⁴x⁽⁵⁾ vanish for
        // the second and the first difference (x⁵'s fifth derivative is not zero: the first
        // difference is checked up to x⁴).
        let dt = 0.01;
        let at =
            |f: &dyn Fn(f64) -> f64, t: f64| [-2.0, -1.0, 0.0, 1.0, 2.0].map(|o| f(t + o * dt));
        let t = 0.3;
        let quintic =
            |x: f64| 1.0 - 2.0 * x + 3.0 * x * x - x.powi(3) + 0.5 * x.powi(4) + x.powi(5);
        let quintic_second = 6.0 - 6.0 * t + 6.0 * t * t + 20.0 * t.powi(3);
        assert!((second_difference(at(&quintic, t), dt) - quintic_second).abs() < 1e-9);
        let quartic = |x: f64| 1.0 - 2.0 * x + 3.0 * x * x - x.powi(3) + 0.5 * x.powi(4);
        let quartic_first = -2.0 + 6.0 * t - 3.0 * t * t + 2.0 * t.powi(3);
        assert!((first_difference(at(&quartic, t), dt) - quartic_first).abs() < 1e-11);
        // On sin ωt the amplitude factors are 1 − (ωΔ)⁴/90 and 1 − (ωΔ)⁴/30 to leading order.
        let (omega, dt) = (2.0 * std::f64::consts::PI * 20.0, 1e-3);
        let u = omega * dt;
        let at = |t: f64| [-2.0, -1.0, 0.0, 1.0, 2.0].map(|o| (omega * (t + o * dt)).sin());
        let t = 0.25 / 20.0; // the sine's crest, where its second derivative is −ω²
        let second = second_difference(at(t), dt) / -(omega * omega);
        assert!((1.0 - second - u.powi(4) / 90.0).abs() < 0.05 * u.powi(4) / 90.0);
        let first = first_difference(at(0.0), dt) / omega;
        assert!((1.0 - first - u.powi(4) / 30.0).abs() < 0.05 * u.powi(4) / 30.0);
    }

    #[test]
    fn a_wheel_off_its_axis_is_a_divergence_naming_the_joint() {
        let mut assembly = Assembly::new(&sedan(), &MultibodySettings::default(), [0.0; 4]);
        assert!(assembly.check(0.0).is_ok());
        let rr = assembly.wheels[Corner::RearRight.index()];
        let t = assembly.world.bodies[rr].translation();
        assembly.world.bodies[rr].set_translation(t + Vector::new(0.0, 2e-3, 0.0), true);
        match assembly.check(1.25) {
            Err(BuildError::Diverged {
                time,
                body,
                quantity,
                ..
            }) => {
                assert_eq!(time, 1.25);
                assert_eq!(body, "suspension joint rr");
                assert!(quantity.contains("off its prismatic axis"), "{quantity}");
            }
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn a_yawing_chassis_is_a_divergence() {
        let mut assembly = Assembly::new(&sedan(), &MultibodySettings::default(), [0.0; 4]);
        let c = assembly.chassis;
        assembly.world.bodies[c].set_rotation(Rotation::from_rotation_z(0.02), true);
        // The wheels stay where they were, so the joints report first unless they are moved too.
        for corner in Corner::ALL {
            let w = assembly.wheels[corner.index()];
            let p = Rotation::from_rotation_z(0.02) * assembly.anchors[corner.index()];
            assembly.world.bodies[w].set_translation(p, true);
        }
        match assembly.check(0.5) {
            Err(BuildError::Diverged { body, quantity, .. }) => {
                assert_eq!(body, "chassis");
                assert!(quantity.contains("yaw"), "{quantity}");
            }
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn energy_may_fall_but_not_grow_while_the_road_stands_still() {
        let mut watch = EnergyWatch::default();
        let road = [0.0; 4];
        assert!(watch.observe(0.0, road, 10.0).is_ok());
        assert!(watch.observe(0.1, road, 9.0).is_ok());
        // The road moves: work is done on the car and a new still stretch starts from there.
        assert!(watch.observe(0.2, [0.01, 0.0, 0.0, 0.0], 20.0).is_ok());
        assert!(watch.observe(0.3, [0.01, 0.0, 0.0, 0.0], 20.5).is_ok());
        match watch.observe(0.4, [0.01, 0.0, 0.0, 0.0], 30.0) {
            Err(BuildError::Diverged {
                time,
                body,
                quantity,
                ..
            }) => {
                assert_eq!(time, 0.4);
                assert_eq!(body, "car");
                assert!(quantity.contains("energy grew"), "{quantity}");
            }
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn reduced_coordinate_assemblies_refuse_to_be_displaced() {
        let settings = MultibodySettings {
            joints: JointFlavour::Multibody,
            ..Default::default()
        };
        let mut assembly = Assembly::new(&sedan(), &settings, [0.0; 4]);
        assert!(assembly.displace(&VecQ::zeros()).is_err());
    }

    #[test]
    fn the_chassis_rotation_signs_are_iso_8855() {
        // A right-handed rotation about +x lifts the left side (+y) and about +y lowers the nose
        // (+x): rapier's rotations read directly as ISO roll and pitch.
        let mut assembly = Assembly::new(&sedan(), &MultibodySettings::default(), [0.0; 4]);
        let mut q = VecQ::zeros();
        q[1] = 0.01;
        q[2] = 0.02;
        assembly.displace(&q).unwrap();
        let c = assembly.world.bodies[assembly.chassis].position();
        let left = c.transform_point(Vector::new(0.0, 1.0, 0.0));
        let nose = c.transform_point(Vector::new(1.0, 0.0, 0.0));
        assert!(left.z > 0.0 && nose.z < 0.0);
        let read = assembly.configuration();
        assert!((read.q[1] - 0.01).abs() < 1e-12 && (read.q[2] - 0.02).abs() < 1e-12);
    }
}
