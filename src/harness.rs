//! The harness: drives a scenario's builds over the same per-wheel inputs and compares every pair
//! of them channel by channel.

use crate::channels::{self, Traces};
use crate::compare::{self, Budget, Build, Check, ScenarioVerdict, Status, Trace};
use crate::engine::BuildError;
use crate::error::InputError;
use crate::limits;
use crate::model::Model;
use crate::modes;
use crate::road::{Road, WheelInputs};
use crate::scenario::{RoadRef, Scenario};
use crate::vehicle::{Corner, Vehicle};
use crate::warning::BuildWarning;

/// Everything one scenario produced.
pub struct Outcome {
    /// The scenario as read, with every override applied.
    pub scenario: Scenario,
    /// The wheel inputs every build was driven over.
    pub inputs: WheelInputs,
    /// Each build's traces, in the scenario's order.
    pub runs: Vec<(String, Result<Traces, BuildError>)>,
    /// One verdict per compared pair: the reference (first build) against each other build, and
    /// with three or more builds every other pair too.
    pub verdicts: Vec<ScenarioVerdict>,
    /// Where any build's run left the model's validity.
    pub warnings: Vec<BuildWarning>,
}

impl Outcome {
    /// The scenario's own verdict: an error anywhere is an error, else any equation check that
    /// fails fails it; a linearisation check's departure does not ([`ScenarioVerdict::gate`]).
    pub fn status(&self) -> Status {
        if let Some(v) = self
            .verdicts
            .iter()
            .find(|v| matches!(v.status, Status::Error(_)))
        {
            return v.status.clone();
        }
        if self.verdicts.iter().any(|v| v.gate() == Status::Fail) {
            Status::Fail
        } else {
            Status::Pass
        }
    }
}

impl Outcome {
    /// Which part of the builds the failing equation checks point at
    /// ([`compare::attribution::attribute`]).
    pub fn attribution(&self) -> Option<compare::attribution::Attribution> {
        let catalogue = &self.scenario.catalogue;
        compare::attribution::attribute(&self.verdicts, |b| catalogue.role(b))
    }
}

pub use crate::engine::registry::Overrides;

/// Loads the scenario's vehicle and road.
pub fn load_inputs(scenario: &Scenario) -> Result<(Vehicle, Box<dyn Road>), InputError> {
    let vehicle = scenario.load_vehicle()?;
    Ok((vehicle, Box::new(road_spec(scenario)?.build()?)))
}

/// The scenario's road as written: its road file, or its inline `[road]` table.
pub fn road_spec(scenario: &Scenario) -> Result<crate::road::RoadSpec, InputError> {
    match &scenario.road {
        RoadRef::File(path) => crate::road::RoadSpec::load(path),
        RoadRef::Inline(table) => {
            // An inline road is a road file's content; errors are placed in the scenario's
            // `road` table.
            let text = toml::to_string(table)
                .map_err(|e| InputError::new(&scenario.file, "table `road`", e.to_string()))?;
            crate::road::RoadSpec::from_toml(&text, &scenario.file).map_err(|e| {
                InputError::new(&e.file, format!("table `road`, {}", e.location), e.rule)
            })
        }
    }
}

/// The frequency a scenario excites its car at, Hz: its speed over the wavelength of a road of
/// one sine ([`crate::road::RoadSpec::wavelength`]); `None` for any other road.
pub fn excitation_frequency(scenario: &Scenario) -> Option<f64> {
    let wavelength = road_spec(scenario).ok()?.wavelength()?;
    Some(scenario.speed / wavelength)
}

/// The per-wheel inputs every build of the scenario consumes, once the run is known to fit: its
/// sample count within [`limits::MAX_SAMPLES`] and the car's fastest mode sampled by the step
/// (see `check_vehicle`).
pub fn wheel_inputs(
    scenario: &Scenario,
    vehicle: &Vehicle,
    road: &dyn Road,
) -> Result<WheelInputs, InputError> {
    check_vehicle(scenario, vehicle)?;
    let (x0, x1) = road.extent();
    let (duration, key) = match scenario.duration {
        Some(d) => (d, "duration"),
        None => ((x1 - x0) / scenario.speed, "dt"),
    };
    let n = limits::samples_over(duration, scenario.dt, limits::MAX_SAMPLES).map_err(|rule| {
        InputError::new(
            &scenario.file,
            format!("key `{key}`"),
            format!("{duration} s at a step of {} s {rule}", scenario.dt),
        )
    })?;
    Ok(WheelInputs::sample(
        road,
        vehicle,
        scenario.speed,
        scenario.dt,
        n,
    ))
}

/// The vehicle must be sampled by the scenario's step ([`modes::check_step`]); the error names
/// the scenario, its `dt` and the vehicle file.
pub(crate) fn check_vehicle(scenario: &Scenario, vehicle: &Vehicle) -> Result<(), InputError> {
    modes::check_step(&Model::new(vehicle), scenario.dt).map_err(|rule| {
        InputError::new(
            &scenario.file,
            "key `dt`",
            format!("{}: {rule}", scenario.vehicle.display()),
        )
    })
}

/// Runs every build of `scenario` and compares them.
pub fn run(scenario: &Scenario, overrides: &Overrides) -> Result<Outcome, InputError> {
    let (vehicle, road) = load_inputs(scenario)?;
    run_vehicle(scenario, &vehicle, road.as_ref(), overrides)
}

/// Runs every build of `scenario` with `vehicle` in place of the scenario's own over the loaded
/// `road` (parameter sweeps load the road once and vary the car).
pub fn run_vehicle(
    scenario: &Scenario,
    vehicle: &Vehicle,
    road: &dyn Road,
    overrides: &Overrides,
) -> Result<Outcome, InputError> {
    let inputs = wheel_inputs(scenario, vehicle, road)?;
    let context = format!(
        "scenario {}, vehicle {}",
        scenario.file.display(),
        scenario.vehicle.display()
    );
    let runs: Vec<(String, Result<Traces, BuildError>)> = scenario
        .builds
        .iter()
        .map(|name| {
            let traces = scenario
                .engine(name, overrides)
                .and_then(|e| e.run(vehicle, &inputs))
                .map_err(|e| e.within(&context));
            (name.clone(), traces)
        })
        .collect();
    let verdicts = compare_runs(scenario, vehicle, &runs, overrides);
    let warnings = build_warnings(&runs);
    Ok(Outcome {
        scenario: scenario.clone(),
        inputs,
        runs,
        verdicts,
        warnings,
    })
}

/// The pairs compared: the reference against each other build, then the remaining pairs.
pub fn pairs(n: usize) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = (1..n).map(|j| (0, j)).collect();
    for i in 1..n {
        for j in i + 1..n {
            out.push((i, j));
        }
    }
    out
}

/// Borrowed traces in the comparison's form.
pub(crate) fn as_build<'a>(name: &'a str, traces: &'a Result<Traces, BuildError>) -> Build<'a> {
    Build {
        name,
        outcome: match traces {
            Ok(t) => Ok(Trace {
                time: &t.time,
                channels: crate::channels::NAMES
                    .iter()
                    .zip(&t.columns)
                    .map(|(n, c)| (*n, c.as_slice()))
                    .collect(),
            }),
            Err(e) => Err(e.clone()),
        },
    }
}

/// The name of one pair's verdict: the scenario's own with two builds, else with the pair.
pub(crate) fn verdict_name(scenario: &Scenario, reference: &str, candidate: &str) -> String {
    if scenario.builds.len() == 2 {
        scenario.name.clone()
    } else {
        format!("{} [{reference} vs {candidate}]", scenario.name)
    }
}

/// The validity warnings of `runs`, each named by its build.
pub(crate) fn build_warnings<'a>(
    runs: impl IntoIterator<Item = &'a (String, Result<Traces, BuildError>)>,
) -> Vec<BuildWarning> {
    runs.into_iter()
        .filter_map(|(name, traces)| Some((name, traces.as_ref().ok()?)))
        .flat_map(|(name, t)| {
            t.warnings.iter().map(|w| BuildWarning {
                build: name.clone(),
                warning: w.clone(),
            })
        })
        .collect()
}

/// What comparing builds `a` and `b` of `scenario` over `vehicle` (the car as the builds were
/// given it) checks: a linearisation check when exactly one of them runs every car linearised
/// (the registry entry's `linear`) and the car is not its own
/// linearisation; otherwise both carry the same car and it is an equation check. A scenario with
/// `linearise = true` gives every build the linearised car, so all its checks are equations.
pub fn check_of(scenario: &Scenario, vehicle: &Vehicle, a: &str, b: &str) -> Check {
    let linear = |name| scenario.catalogue.is_linear(name);
    if linear(a) != linear(b) && !vehicle.is_linear() {
        Check::Linearisation
    } else {
        Check::Equation
    }
}

/// The error budget of comparing builds `a` and `b` of `scenario` over their traces: when exactly
/// one of them is the linear model (the registry entry's `linear`) and the other has finite
/// rotations, the peak body rotation of that other build's run and the second-order motion its
/// tilt gives the car ([`second_order`]); each build's numerical error on `vehicle`
/// ([`registry::Catalogue::numerical_error`]); the coarser step.
pub fn budget(
    scenario: &Scenario,
    vehicle: &Vehicle,
    overrides: &Overrides,
    a: &(String, Result<Traces, BuildError>),
    b: &(String, Result<Traces, BuildError>),
) -> Budget {
    let catalogue = &scenario.catalogue;
    let linear = |name: &str| catalogue.is_linear(name);
    let rotating = match (linear(&a.0), linear(&b.0)) {
        (true, false) => b.1.as_ref().ok(),
        (false, true) => a.1.as_ref().ok(),
        _ => None,
    };
    let (rotation, tilt) = rotating.map_or((0.0, 0.0), rotation_and_tilt);
    Budget {
        rotation,
        second_order: second_order(vehicle, tilt),
        numerical: compare::error_budget(
            catalogue.numerical_error(&a.0, overrides, vehicle)
                + catalogue.numerical_error(&b.0, overrides, vehicle),
        ),
        h_sub: catalogue
            .step(&a.0, overrides)
            .max(catalogue.step(&b.0, overrides)),
    }
}

/// The largest |roll| or |pitch| of a run, rad, and its largest tilt Δ = 1 − cos φ·cos θ: the
/// share of the body's weight its springs no longer carry along their axes.
fn rotation_and_tilt(t: &Traces) -> (f64, f64) {
    let (roll, pitch) = (&t.columns[channels::ROLL], &t.columns[channels::PITCH]);
    roll.iter()
        .zip(pitch)
        .fold((0.0, 0.0), |(m, d): (f64, f64), (&phi, &theta)| {
            (
                m.max(phi.abs()).max(theta.abs()),
                d.max(1.0 - phi.cos() * theta.cos()),
            )
        })
}

/// What finite rotations give `vehicle` at the tilt Δ ([`compare::SecondOrder`], which has the
/// derivation): each axle's static spring deflection δ = F/k (its static suspension load over its
/// spring rate, the mean of its two corners), extended by Δ with the wheels held where they were.
fn second_order(vehicle: &Vehicle, tilt: f64) -> compare::SecondOrder {
    // A pair with no tilt to size (both builds with finite rotations or both without, or a failed
    // run) pays for no static solve.
    if tilt == 0.0 {
        return compare::SecondOrder::default();
    }
    let statics = crate::model::StaticState::solve(vehicle, &Model::new(vehicle), [0.0; 4]);
    let deflection = |front: bool| {
        Corner::ALL
            .iter()
            .filter(|c| c.is_front() == front)
            .map(|&c| statics.corners[c.index()].spring_load / vehicle.corner(c).spring_stiffness)
            .sum::<f64>()
            / 2.0
    };
    let (front, rear) = (deflection(true), deflection(false));
    let (a, b) = (vehicle.body.cg_to_front_axle, vehicle.body.cg_to_rear_axle);
    compare::SecondOrder {
        heave: tilt * (b * front + a * rear) / (a + b),
        heave_acc: tilt * vehicle.gravity,
        pitch: tilt * (front - rear).abs() / (a + b),
    }
}

/// Compares every pair of `runs` (see [`pairs`]) of `scenario` over `vehicle`, each pair's
/// limits sized by its own [`budget`]. Each verdict belongs to the scenario's group, says what it
/// checks ([`check_of`]) and carries the validity warnings of its two builds.
pub(crate) fn compare_runs(
    scenario: &Scenario,
    vehicle: &Vehicle,
    runs: &[(String, Result<Traces, BuildError>)],
    overrides: &Overrides,
) -> Vec<ScenarioVerdict> {
    let channels: Vec<&str> = scenario.channels.iter().map(String::as_str).collect();
    pairs(runs.len())
        .into_iter()
        .map(|(i, j)| {
            let (a, b) = (
                as_build(&runs[i].0, &runs[i].1),
                as_build(&runs[j].0, &runs[j].1),
            );
            let mut verdict = compare::compare_pair(
                &verdict_name(scenario, &runs[i].0, &runs[j].0),
                &channels,
                &a,
                &b,
                &budget(scenario, vehicle, overrides, &runs[i], &runs[j]),
                &scenario.tolerance,
            );
            verdict.group = scenario.name.clone();
            verdict.check = check_of(scenario, vehicle, &runs[i].0, &runs[j].0);
            verdict.validity = build_warnings([&runs[i], &runs[j]]);
            verdict
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::attribution::{attribute, Role};

    /// The shipped left bump with its three builds, each build's run in turn made 20 % too
    /// large: the cause named is that build's role.
    #[test]
    fn a_departing_build_is_attributed_to_its_role() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/sedan-bump-left.toml"
        );
        let scenario = Scenario::load(file).unwrap();
        let overrides = Overrides::default();
        let outcome = run(&scenario, &overrides).unwrap();
        assert_eq!(outcome.status(), Status::Pass);
        assert_eq!(
            outcome.attribution(),
            None,
            "nothing to attribute when all agree"
        );
        let (vehicle, _) = load_inputs(&scenario).unwrap();
        for (build, cause) in [
            ("analytic", Role::Equations),
            ("nonlinear", Role::Geometry),
            ("multibody", Role::Numerics),
        ] {
            let mut runs = outcome.runs.clone();
            let (_, traces) = runs.iter_mut().find(|(b, _)| b == build).unwrap();
            for column in &mut traces.as_mut().unwrap().columns {
                column.iter_mut().for_each(|v| *v *= 1.2);
            }
            let verdicts = compare_runs(&scenario, &vehicle, &runs, &overrides);
            let a = attribute(&verdicts, |b| scenario.catalogue.role(b)).expect(build);
            assert_eq!(a.cause, cause, "{build}: {}", a.text);
            assert!(a.text.contains(&format!("{build} departs")), "{}", a.text);
        }
    }
}
