//! The analytic build: the linear model of [`crate::model`] stepped exactly by the kernel in
//! [`crate::linear`], or by its RK4 check ([`Integrator::RungeKutta`]). A self-test [`Fault`]
//! changes the vehicle or the model before the kernel is built, so the kernel never sees it.

use crate::channels::{self, Sample, Traces};
use crate::engine::registry::{self, BuildSettings, Entry, Overrides, Table};
use crate::engine::{BuildError, Engine, Streaming};
use crate::linear::{Discretisation, LinearSystem, OutputMap, RungeKuttaStepper, Step, Stepper};
use crate::model::{wheel_dof, Model, VecQ, NQ, NX};
use crate::parts::onset::{onsets, EventKind, Quantity};
use crate::parts::{Curve, Damper, Parts};
use crate::road::{RoadUnderWheels, WheelInputs};
use crate::vehicle::{Corner, Vehicle};
use crate::warning::{Scanner, Warning, WarningKind};
use std::path::Path;

/// How the build advances the state from one sample to the next.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Deserialize,
    serde::Serialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Matrix exponential with first-order hold: exact for a piecewise-linear road.
    #[default]
    Exact,
    /// Classic RK4 of the continuous equations at a sub-step fine enough to agree with the exact
    /// recurrence to about 1e-9: an independent check of the discretisation.
    #[value(name = "rk")]
    #[serde(rename = "rk")]
    RungeKutta,
}

/// A deliberate modelling error, for the harness's mutation self-test: each is a mistake that has
/// been made in practice, injected into one build ([`Fault::build`]), and the comparison of that
/// build with the others must catch it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The damper force at this corner has the wrong sign.
    FlippedDamper(Corner),
    /// a and b exchanged: the CG placed the wrong way between the axles.
    SwappedAxleDistances,
    /// Roll inertia 10 % too large.
    RollInertiaOff,
    /// The rear wheels fed the front wheels' inputs (no wheelbase delay).
    RearDelayOmitted,
    /// The body equation's spring term written ks·(z_body_corner − w) with the road height in place
    /// of the wheel height (an error found in published full-car models).
    SpringOnRoadHeight,
    /// Each anti-roll bar's pair of forces with the wrong sign: the bar pushes the axle further
    /// into roll rather than resisting it (K negated in the linear model).
    AntiRollSign,
    /// Every damper curve mirrored, F(v) → −F(−v): the bump branch given the rebound valving and
    /// the rebound branch the bump valving, as when a curve is entered with extension positive.
    /// The slope at rest, the mean of the two, is unchanged, so only the nonlinear parts show it.
    BumpReboundSwapped,
    /// Each stop's travel taken with the wrong sign: the bump stop engages past its clearance in
    /// extension and the rebound stop past its clearance in compression, each still pushing the
    /// travel back (the two stops of every corner exchanged).
    StopClearanceSign,
    /// One vehicle parameter off by a relative error (the sensitivity study): the dotted key's
    /// values multiplied by 1 + `relative` in the car the model is assembled from.
    Parameter(ParameterError),
}

/// A relative error in one vehicle parameter, named by a dotted key of
/// [`crate::vehicle::fields::resolve`] (`body.mass`, `front.spring_stiffness`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterError {
    /// The section: `body`, `front` or `rear`.
    pub section: &'static str,
    /// The key within it.
    pub key: &'static str,
    /// The error relative to the true value (0.01: 1 % too large).
    pub relative: f64,
}

impl ParameterError {
    /// The dotted key (`front.damping`).
    pub fn dotted(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }
}

/// Ratio of the roll inertia used by [`Fault::RollInertiaOff`] to the true one.
const ROLL_INERTIA_FAULT: f64 = 1.1;

/// The analytic build. `Analytic::default()` steps exactly with no fault.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Analytic {
    integrator: Integrator,
    fault: Option<Fault>,
}

impl Analytic {
    /// The analytic build stepping with `integrator`, no fault.
    pub fn new(integrator: Integrator) -> Self {
        Analytic {
            integrator,
            fault: None,
        }
    }

    /// The same build with a modelling error injected (see [`Fault`]).
    pub fn with_fault(self, fault: Fault) -> Self {
        Analytic {
            fault: Some(fault),
            ..self
        }
    }

    /// How the build steps its equations.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// The modelling error injected, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// What the build feeds its model at one sample: the given heights and rates, or, with
    /// [`Fault::RearDelayOmitted`], the rear wheels given the front wheel of their side.
    fn fed(&self, (mut h, mut r): ([f64; 4], [f64; 4])) -> ([f64; 4], [f64; 4]) {
        if self.fault == Some(Fault::RearDelayOmitted) {
            for (rear, front) in [
                (Corner::RearLeft, Corner::FrontLeft),
                (Corner::RearRight, Corner::FrontRight),
            ] {
                h[rear.index()] = h[front.index()];
                r[rear.index()] = r[front.index()];
            }
        }
        (h, r)
    }
}

impl Fault {
    /// The build the fault is injected into: the analytic build's equations, or the parts of the
    /// nonlinear build, the one that carries the damper curves and stops exactly and is judged
    /// against the multibody build.
    pub fn build(self) -> &'static str {
        match self {
            Fault::BumpReboundSwapped | Fault::StopClearanceSign => super::nonlinear::NAME,
            _ => NAME,
        }
    }

    /// The vehicle and model the faulty analytic build stands on: the vehicle changed before the
    /// model is assembled, or the assembled matrices changed. [`Fault::RearDelayOmitted`] changes
    /// neither: it is in what the build feeds the model; nor do the faults of other builds.
    pub fn apply(self, vehicle: &Vehicle) -> (Vehicle, Model) {
        let mut vehicle = vehicle.clone();
        match self {
            Fault::FlippedDamper(corner) => {
                let c = &mut vehicle.corners[corner.index()];
                c.damping = -c.damping;
            }
            Fault::SwappedAxleDistances => {
                let b = &mut vehicle.body;
                std::mem::swap(&mut b.cg_to_front_axle, &mut b.cg_to_rear_axle);
            }
            Fault::RollInertiaOff => vehicle.body.roll_inertia *= ROLL_INERTIA_FAULT,
            Fault::Parameter(p) => {
                let values = crate::vehicle::fields::values_mut(&mut vehicle, &p.dotted())
                    .expect("a parameter error names a key of the parameter table");
                for v in values {
                    *v *= 1.0 + p.relative;
                }
            }
            Fault::AntiRollSign => {
                for c in &mut vehicle.corners {
                    c.anti_roll_stiffness = -c.anti_roll_stiffness;
                }
            }
            Fault::RearDelayOmitted
            | Fault::SpringOnRoadHeight
            | Fault::BumpReboundSwapped
            | Fault::StopClearanceSign => {}
        }
        let mut model = Model::new(&vehicle);
        if self == Fault::SpringOnRoadHeight {
            // The correct body force ks·(z_w − r·q_b)·r couples the body to the wheel through
            // K[b, w] = −ks·r_b; the faulty one couples it to the road instead.
            for corner in Corner::ALL {
                let ks = vehicle.corner(corner).spring_stiffness;
                let r = model.corner_arm[corner.index()];
                for (b, rb) in r.iter().enumerate() {
                    model.stiffness[(b, wheel_dof(corner))] += ks * rb;
                    model.road_stiffness[(b, corner.index())] += ks * rb;
                }
            }
        }
        (vehicle, model)
    }

    /// The parts a build that carries them runs with the fault: [`Fault::BumpReboundSwapped`]
    /// and [`Fault::StopClearanceSign`] change them, the other faults leave them as they are.
    pub fn apply_to_parts(self, mut parts: Parts) -> Parts {
        for c in &mut parts.corners {
            match self {
                Fault::BumpReboundSwapped => c.damper = mirrored(&c.damper),
                Fault::StopClearanceSign => std::mem::swap(&mut c.bump_stop, &mut c.rebound_stop),
                _ => {}
            }
        }
        parts
    }
}

/// The damper curve turned half a turn about the origin, F(v) → −F(−v): its points reflected
/// (a linear damper, a line through the origin, is its own mirror).
fn mirrored(damper: &Damper) -> Damper {
    let Curve { velocity, force } = damper.clone().into();
    let velocity: Vec<f64> = velocity.iter().rev().map(|v| -v).collect();
    let force: Vec<f64> = force.iter().rev().map(|f| -f).collect();
    Damper::table(&velocity, &force).expect("a valid curve mirrored is valid: the rules are odd")
}

/// The equations the analytic build steps for `vehicle`, with `fault` (if any) applied to the
/// model first.
pub(crate) fn linear_system(vehicle: &Vehicle, fault: Option<Fault>) -> LinearSystem {
    match fault {
        Some(fault) => {
            let (vehicle, model) = fault.apply(vehicle);
            LinearSystem::from_model(vehicle, model)
        }
        None => LinearSystem::new(vehicle),
    }
}

/// Names of the state components, for divergence reports.
fn state_name(j: usize) -> String {
    const Q: [&str; NQ] = [
        "heave", "roll", "pitch", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
    ];
    if j < NQ {
        Q[j].to_string()
    } else {
        format!("{} rate", Q[j - NQ])
    }
}

/// What the build runs for a car with nonlinear parts, as its settings state it in every report:
/// the linear model is exact for a car without damper curves, stops or lift-off, and the
/// linearisation of any other; [`Region`] warns when a run leaves where that holds.
pub(crate) const LINEARISATION: &str =
    "linearised at static equilibrium: damper slope at rest, stops \
                             inactive, tyres bilateral (exact for a car without damper curves, \
                             stops or lift-off)";

/// The build's name in scenarios, reports and `simulate --engine`.
pub const NAME: &str = "analytic";

/// The build's registration: `[analytic]` in scenario files.
pub(crate) const ENTRY: Entry = Entry {
    name: NAME,
    table: Table::One,
    settings: registry::read::<AnalyticSettings>,
    // The linear model at static equilibrium, whatever parts the car has.
    linear: true,
};

/// How the analytic build steps in a scenario (`[analytic]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AnalyticSettings {
    #[serde(default)]
    pub integrator: Integrator,
}

impl BuildSettings for AnalyticSettings {
    fn exact(&self) -> bool {
        true
    }

    fn engine(
        &self,
        _: &str,
        _: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError> {
        let build = Analytic::new(self.integrator);
        Ok(Box::new(match overrides.fault_for(NAME) {
            Some(f) => build.with_fault(f),
            None => build,
        }))
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "integrator": format!("{:?}", self.integrator),
            "linearisation": LINEARISATION,
        })
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(*self)
    }
}

impl Streaming for Analytic {
    fn stream(
        &self,
        vehicle: &Vehicle,
        road: &RoadUnderWheels,
        n: usize,
        sink: &mut dyn FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<Warning>, BuildError> {
        Analytic::stream(self, vehicle, road, n, sink)
    }
}

impl Engine for Analytic {
    fn name(&self) -> &str {
        NAME
    }

    fn streaming(&self) -> Option<&dyn Streaming> {
        Some(self)
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let failed = |message: String| BuildError::Failed {
            build: self.name().to_string(),
            message,
        };
        if !(inputs.dt.is_finite() && inputs.dt > 0.0) {
            return Err(failed(format!(
                "time step must be positive and finite, got {}",
                inputs.dt
            )));
        }
        if inputs.is_empty() {
            return Err(failed("no input samples".to_string()));
        }
        for corner in Corner::ALL {
            let (h, r) = (&inputs.height[corner.index()], &inputs.rate[corner.index()]);
            if let Some(k) = (0..inputs.len()).find(|&k| !(h[k].is_finite() && r[k].is_finite())) {
                return Err(failed(format!(
                    "road input at wheel {} is not finite at t = {:.6} s",
                    corner.suffix(),
                    inputs.time(k)
                )));
            }
        }
        let mut traces = Traces::with_capacity(inputs.len());
        let region = self.drive(
            vehicle,
            inputs.dt,
            inputs.len(),
            |k| (inputs.heights_at(k), inputs.rates_at(k)),
            |t, sample| {
                traces.push(t, sample);
                true
            },
        )?;
        traces.warnings.extend(region);
        Ok(traces)
    }
}

impl Analytic {
    /// Runs over `n` samples of the road under the wheels without holding them: each sample's
    /// channels go to `sink` as they are computed (it returns false to stop), so memory does not
    /// grow with the run. Returns the warnings a stored run would carry (`Region`).
    pub fn stream(
        &self,
        vehicle: &Vehicle,
        road: &RoadUnderWheels,
        n: usize,
        sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<Warning>, BuildError> {
        self.drive(vehicle, road.dt(), n, |k| road.sample(k), sink)
    }

    /// Steps the model over `n` samples at `dt`, `at(k)` giving the road's heights and rates,
    /// handing every sample (from t = 0) to `sink` until it returns false. Returns its warnings
    /// ([`Region`]).
    fn drive(
        &self,
        vehicle: &Vehicle,
        dt: f64,
        n: usize,
        at: impl Fn(usize) -> ([f64; 4], [f64; 4]),
        sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<Warning>, BuildError> {
        let at = |k| self.fed(at(k));
        let system = linear_system(vehicle, self.fault);
        let start = at(0).0;
        let outputs = OutputMap::new(&system, &system.static_state(start));
        let mut region = Region::new(vehicle, &system.model);
        match self.integrator {
            Integrator::Exact => {
                let disc = Discretisation::exact(&system.state_space, dt);
                let stepper = Stepper::new(&disc, start);
                self.step_all(stepper, dt, n, at, &outputs, &mut region, sink)
            }
            Integrator::RungeKutta => self.step_all(
                RungeKuttaStepper::new(&system.state_space, dt, start),
                dt,
                n,
                at,
                &outputs,
                &mut region,
                sink,
            ),
        }?;
        Ok(region.warnings())
    }

    #[allow(clippy::too_many_arguments)]
    fn step_all(
        &self,
        mut stepper: impl Step,
        dt: f64,
        n: usize,
        at: impl Fn(usize) -> ([f64; 4], [f64; 4]),
        outputs: &OutputMap,
        region: &mut Region<'_>,
        mut sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<(), BuildError> {
        let (start, rate0) = at(0);
        let rest = outputs.sample(&[0.0; NX], &[0.0; 4], &rate0);
        region.push(0.0, &[0.0; NX], &rest);
        if !sink(0.0, &rest) {
            return Ok(());
        }
        for k in 1..n {
            let (h, rate) = at(k);
            let time = k as f64 * dt;
            let x = stepper.step(h);
            if let Some(j) = x.iter().position(|v| !v.is_finite()) {
                return Err(BuildError::Diverged {
                    build: self.name().to_string(),
                    time,
                    body: "chassis".to_string(),
                    quantity: format!("state {} is {}", state_name(j), x[j]),
                });
            }
            let deviation = std::array::from_fn(|i| h[i] - start[i]);
            let sample = outputs.sample(x, &deviation, &rate);
            region.push(time, x, &sample);
            if !sink(time, &sample) {
                return Ok(());
            }
        }
        Ok(())
    }
}

/// Where the linearisation at static equilibrium holds for a car with nonlinear parts, and the
/// run's first excursions out of it: one scanner per onset of the car's parts (`parts::onset`: a
/// stop's clearance, a damper curve's first knee either side of rest, a tyre that can lift
/// reaching zero load). On a car whose tyres are bilateral the tyre's limit is the lift-off every
/// build warns of instead: one fact, one warning — "tyre unloaded" where the file's tyres can
/// lift (the linearisation's bilateral tyre departs from the car), "lift-off" where they cannot
/// (the car itself departs from a real one).
struct Region<'m> {
    limits: Vec<Limit>,
    /// The model, to read the compression rate off the state.
    model: &'m Model,
}

/// One limit of [`Region`] at one corner.
struct Limit {
    corner: Corner,
    quantity: Quantity,
    /// Whether a value of the quantity is past the limit.
    outside: Box<dyn Fn(f64) -> bool>,
    scanner: Scanner,
}

impl<'m> Region<'m> {
    fn new(vehicle: &Vehicle, model: &'m Model) -> Region<'m> {
        let parts = vehicle.parts();
        let limit = |kind, corner, quantity, outside: Box<dyn Fn(f64) -> bool>| {
            let channel = match quantity {
                Quantity::TyreLoad => channels::tyre(corner),
                _ => channels::susp(corner),
            };
            Limit {
                corner,
                quantity,
                outside,
                scanner: Scanner::new(kind, channels::NAMES[channel]),
            }
        };
        let mut limits = Vec::new();
        if !parts.unilateral_tyres {
            limits.extend(Corner::ALL.map(|c| {
                let lifts = Box::new(channels::lifts_off);
                limit(WarningKind::LiftOff, c, Quantity::TyreLoad, lifts)
            }));
        }
        limits.extend(onsets(&parts).into_iter().map(|onset| {
            let kind = match onset.kind {
                EventKind::BumpStop => WarningKind::BumpStop,
                EventKind::ReboundStop => WarningKind::ReboundStop,
                EventKind::BumpKnee => WarningKind::DamperBumpKnee,
                EventKind::ReboundKnee => WarningKind::DamperReboundKnee,
                EventKind::LiftOff => WarningKind::TyreUnloaded,
            };
            let past = Box::new(move |v| onset.past(v));
            limit(kind, onset.corner, onset.quantity, past)
        }));
        Region { limits, model }
    }

    /// The state deviation `x` and the channels `sample` at `time`.
    fn push(&mut self, time: f64, x: &[f64; NX], sample: &Sample) {
        for limit in &mut self.limits {
            let c = limit.corner;
            let value = match limit.quantity {
                Quantity::Compression => sample[channels::susp(c)],
                Quantity::TyreLoad => sample[channels::tyre(c)],
                Quantity::CompressionRate => {
                    let rates = VecQ::from_column_slice(&x[NQ..]);
                    self.model.suspension_compression(&rates, c)
                }
            };
            limit.scanner.push(time, value, (limit.outside)(value));
        }
    }

    fn warnings(self) -> Vec<Warning> {
        self.limits
            .into_iter()
            .filter_map(|l| l.scanner.finish())
            .collect()
    }
}
