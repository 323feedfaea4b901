//! Studies that run the builds many times over one scenario and measure how their agreement
//! changes with one setting: the multibody substep (convergence), a deliberate equation fault in
//! the analytic build (mutation self-test) and the road amplitude (linearity envelope). The
//! commands in `cli::{converge, selftest, envelope}` print and plot what these functions return.

use crate::channels::{self, Traces};
use crate::compare::{self, CompareError, Signal, Status, Tolerances};
use crate::engine::analytic::{self, Fault};
use crate::engine::multibody::{self, MultibodySettings};
use crate::engine::{nonlinear, registry, BuildError};
use crate::error::InputError;
use crate::harness::{self, Overrides};
use crate::road::{Road, Side, WheelInputs};
use crate::scenario::Scenario;
use crate::vehicle::{Corner, Vehicle};
use rayon::prelude::*;

pub mod events;
pub mod sensitivity;

/// The body channels whose worst NRMSE is a study's aggregate error: the motions a ride engineer
/// reads first, and the ones both builds compute without a model of the tyre contact.
/// The first six of [`channels::NAMES`].
pub const BODY_CHANNELS: &[&str] = channels::NAMES.split_at(6).0;

/// Why a study could not run to the end.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Bad scenario, vehicle or road input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A build failed or diverged in one of the study's runs.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// A channel could not be compared.
    #[error("{channel}: {source}")]
    Compare {
        /// The channel's name.
        channel: String,
        /// Why it could not be compared.
        source: CompareError,
    },
    /// Study settings that cannot be used (the rule broken).
    #[error("{0}")]
    Settings(String),
}

/// How far one build is from a reference build: NRMSE per channel, as `twincar check` computes
/// it (RMSE over max(reference range, the channel's floor)), and the worst body channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Agreement {
    /// (channel, NRMSE) in the order asked for.
    pub channels: Vec<(String, f64)>,
    /// Largest NRMSE over the [`BODY_CHANNELS`] among `channels`.
    pub aggregate: f64,
    /// The body channel with that NRMSE.
    pub worst: String,
}

impl Agreement {
    /// The NRMSE of `channel`, if it was compared.
    pub fn nrmse(&self, channel: &str) -> Option<f64> {
        self.channels
            .iter()
            .find(|(c, _)| c == channel)
            .map(|(_, x)| *x)
    }
}

/// The NRMSE of `candidate` against `reference`, both on the time grid `time`, with the floor
/// the scenario's tolerances give `channel`.
pub fn nrmse(
    time: &[f64],
    reference: &[f64],
    candidate: &[f64],
    channel: &str,
    tolerances: &Tolerances,
) -> Result<f64, StudyError> {
    let dt = compare::median_step(time);
    // Only the floor of the limits enters the NRMSE; the step and the numerical error scale the
    // pass/fail limits, which a study does not apply.
    let limits = tolerances.resolve(channel, 0.0, 0.0, dt);
    let signal = |values| Signal { time, values };
    compare::metrics(signal(reference), signal(candidate), &limits)
        .map(|m| m.nrmse)
        .map_err(|source| StudyError::Compare {
            channel: channel.to_string(),
            source,
        })
}

/// Per-channel NRMSE of `candidate` against `reference` over `channels`, which must include at
/// least one of the [`BODY_CHANNELS`].
pub fn agreement(
    reference: &Traces,
    candidate: &Traces,
    channels: &[String],
    tolerances: &Tolerances,
) -> Result<Agreement, StudyError> {
    let column = |t: &'_ Traces, c: &str| -> Vec<f64> {
        crate::channels::index_of(c).map_or_else(Vec::new, |i| t.columns[i].clone())
    };
    let mut out = Vec::with_capacity(channels.len());
    for c in channels {
        let e = nrmse(
            &reference.time,
            &column(reference, c),
            &column(candidate, c),
            c,
            tolerances,
        )?;
        out.push((c.clone(), e));
    }
    let (worst, aggregate) = out
        .iter()
        .filter(|(c, _)| BODY_CHANNELS.contains(&c.as_str()))
        .fold(None, |acc: Option<(&String, f64)>, (c, e)| match acc {
            Some((_, best)) if best >= *e => acc,
            _ => Some((c, *e)),
        })
        .ok_or_else(|| {
            StudyError::Settings(format!(
                "the channels compared include none of the body channels {}",
                BODY_CHANNELS.join(", ")
            ))
        })?;
    Ok(Agreement {
        worst: worst.clone(),
        aggregate,
        channels: out,
    })
}

/// The scenario's vehicle and its per-wheel inputs over the scenario's road.
pub fn prepare(scenario: &Scenario) -> Result<(Vehicle, WheelInputs), StudyError> {
    let (vehicle, road) = harness::load_inputs(scenario)?;
    let inputs = harness::wheel_inputs(scenario, &vehicle, road.as_ref())?;
    Ok((vehicle, inputs))
}

fn run_build(
    scenario: &Scenario,
    build: &str,
    overrides: &Overrides,
    vehicle: &Vehicle,
    inputs: &WheelInputs,
) -> Result<Traces, BuildError> {
    scenario.engine(build, overrides)?.run(vehicle, inputs)
}

// ---------------------------------------------------------------------------------------------
// Convergence in h_sub

/// A level is judged for the observed order only while its error exceeds this multiple of the
/// Richardson residual (the error left once the first-order term is extrapolated away): nearer
/// the floor, the floor bends the log-log line and the slope no longer measures the order.
pub(crate) const FLOOR_MARGIN: f64 = 5.0;

/// Observed order between successive levels: ln(e_k/e_{k+1}) / ln(h_k/h_{k+1}), which is
/// log2(e_k/e_{k+1}) when the step halves.
pub fn pair_orders(h: &[f64], e: &[f64]) -> Vec<f64> {
    h.windows(2)
        .zip(e.windows(2))
        .map(|(h, e)| (e[0] / e[1]).ln() / (h[0] / h[1]).ln())
        .collect()
}

/// Least-squares slope of ln e against ln h: the order over all the given levels.
pub fn fitted_order(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// [`multibody::richardson`] sample by sample.
pub fn richardson(coarse: &[f64], fine: &[f64], ratio: f64, order: f64) -> Vec<f64> {
    fine.iter()
        .zip(coarse)
        .map(|(f, c)| multibody::richardson(*c, *f, ratio, order))
        .collect()
}

/// The levels judged for the order: those (a leading run, since errors fall with h) whose
/// aggregate error exceeds `FLOOR_MARGIN` × `residual`.
pub fn judged_levels(errors: &[f64], residual: f64) -> usize {
    errors
        .iter()
        .take_while(|&&e| e > FLOOR_MARGIN * residual)
        .count()
}

/// One substep count of a convergence study.
#[derive(Debug, Clone)]
pub struct Level {
    /// Multibody solver substeps per physics step.
    pub substeps: usize,
    /// The spring substep they give, s.
    pub h_sub: f64,
    /// The multibody build at this substep against the analytic build.
    pub agreement: Agreement,
}

/// The order of one channel's error, judged on the levels above its own floor.
#[derive(Debug, Clone)]
pub struct ChannelOrder {
    /// The channel's name.
    pub channel: String,
    /// NRMSE of the Richardson trace: this channel's floor.
    pub residual: f64,
    /// The first `judged` levels lie above `FLOOR_MARGIN` × `residual`.
    pub judged: usize,
    /// Order between successive levels over all levels.
    pub pair_orders: Vec<f64>,
    /// Least-squares order over the judged levels; `None` with fewer than two.
    pub order: Option<f64>,
}

impl ChannelOrder {
    /// The successive pairs among the judged levels whose own order lies outside `band`.
    pub(crate) fn pairs_outside(&self, band: [f64; 2]) -> Vec<usize> {
        (0..self.judged.saturating_sub(1))
            .filter(|&k| !(band[0]..=band[1]).contains(&self.pair_orders[k]))
            .collect()
    }
}

/// How the multibody build's error against the analytic build falls as its substep shrinks.
#[derive(Debug, Clone)]
pub struct Convergence {
    /// The build the multibody runs are measured against: analytic for a linear car, nonlinear
    /// for a car with nonlinear parts.
    pub reference: &'static str,
    /// The order the scheme has in theory: 1 for the raw build, 2 extrapolated. The Richardson
    /// trace below is taken at it.
    pub scheme_order: f64,
    /// One per substep count, coarsest first.
    pub levels: Vec<Level>,
    /// Observed order of the aggregate error between level k and k+1.
    pub pair_orders: Vec<f64>,
    /// Least-squares order of the aggregate error over all levels.
    pub fitted_order: f64,
    /// The Richardson trace (at `scheme_order`) from the two finest levels against the
    /// reference: what is left is not of that order in h_sub (the floor).
    pub extrapolated: Agreement,
    /// Each body channel's order above its own floor. The order is judged per channel because
    /// the floors differ (roll's geometric floor is several times the accelerations'), so the
    /// worst channel changes between levels and the aggregate's slope mixes channels.
    pub orders: Vec<ChannelOrder>,
}

impl Convergence {
    /// The channels whose order can be observed: two or more levels above their floor.
    pub fn observed(&self) -> impl Iterator<Item = &ChannelOrder> {
        self.orders.iter().filter(|o| o.order.is_some())
    }
}

/// The substep counts a convergence study runs by default: the scenario's own list, else five
/// levels doubling from the scenario's substeps.
pub(crate) fn default_substeps(scenario: &Scenario) -> Vec<usize> {
    match scenario
        .convergence
        .as_ref()
        .and_then(|c| c.substeps.as_ref())
    {
        Some(list) => list.iter().map(|&s| s as usize).collect(),
        None => {
            let first = scenario
                .catalogue
                .settings::<MultibodySettings>(multibody::NAME)
                .map_or(MultibodySettings::default().substeps, |m| m.substeps);
            (0..5).map(|k| first << k).collect()
        }
    }
}

/// Runs the raw multibody build of `scenario` (no extrapolation: rapier's own first-order
/// error) at each substep count (at least three, increasing) and the reference once, and
/// measures the error, its order and its floor. `tick` is called after each of the
/// `substeps.len() + 1` runs (a progress bar).
pub fn converge(
    scenario: &Scenario,
    substeps: &[usize],
    tick: impl Fn() + Sync,
) -> Result<Convergence, StudyError> {
    converge_build(scenario, substeps, false, tick)
}

/// [`converge`] of the build with `extrapolate` on or off at every level: extrapolated, the
/// error is second order and the Richardson residual is taken at that order.
pub fn converge_build(
    scenario: &Scenario,
    substeps: &[usize],
    extrapolate: bool,
    tick: impl Fn() + Sync,
) -> Result<Convergence, StudyError> {
    if substeps.len() < 3 || substeps[0] == 0 || substeps.windows(2).any(|w| w[1] <= w[0]) {
        return Err(StudyError::Settings(format!(
            "substeps must be at least three increasing positive counts, got {substeps:?}"
        )));
    }
    let (vehicle, inputs) = prepare(scenario)?;
    // The exact solution of the car's own equations: the linear model's for a linear car; for
    // a car with nonlinear parts the analytic build runs its linearisation, whose departure
    // does not shrink with h_sub (an SUV lift-off run read 0.24 at every level), so the
    // nonlinear build, which carries the parts exactly, is the reference.
    let reference_build = if vehicle.is_linear() {
        analytic::NAME
    } else {
        nonlinear::NAME
    };
    let reference = run_build(
        scenario,
        reference_build,
        &Overrides::default(),
        &vehicle,
        &inputs,
    )?;
    tick();
    let runs: Vec<Traces> = substeps
        .par_iter()
        .map(|&n| {
            let overrides = Overrides {
                substeps: Some(n),
                extrapolate: Some(extrapolate),
                ..Overrides::default()
            };
            let run = run_build(scenario, multibody::NAME, &overrides, &vehicle, &inputs);
            tick();
            run
        })
        .collect::<Result<_, _>>()?;
    let channels = &scenario.channels;
    let tol = &scenario.tolerance;
    let levels: Vec<Level> = substeps
        .iter()
        .zip(&runs)
        .map(|(&n, run)| {
            let overrides = Overrides {
                substeps: Some(n),
                ..Overrides::default()
            };
            Ok(Level {
                substeps: n,
                h_sub: scenario.catalogue.step(multibody::NAME, &overrides),
                agreement: agreement(&reference, run, channels, tol)?,
            })
        })
        .collect::<Result<_, StudyError>>()?;
    let h: Vec<f64> = levels.iter().map(|l| l.h_sub).collect();
    let e: Vec<f64> = levels.iter().map(|l| l.agreement.aggregate).collect();
    let scheme_order = if extrapolate { 2.0 } else { 1.0 };
    let (coarse, fine) = (&runs[runs.len() - 2], &runs[runs.len() - 1]);
    let ratio = h[h.len() - 2] / h[h.len() - 1];
    let extrapolated = Traces {
        time: fine.time.clone(),
        columns: coarse
            .columns
            .iter()
            .zip(&fine.columns)
            .map(|(c, f)| richardson(c, f, ratio, scheme_order))
            .collect(),
        warnings: Vec::new(),
    };
    let extrapolated = agreement(&reference, &extrapolated, channels, tol)?;
    let orders = extrapolated
        .channels
        .iter()
        .filter(|(c, _)| BODY_CHANNELS.contains(&c.as_str()))
        .map(|(c, residual)| {
            let e: Vec<f64> = levels
                .iter()
                .map(|l| l.agreement.nrmse(c).unwrap_or(f64::NAN))
                .collect();
            let judged = judged_levels(&e, *residual);
            ChannelOrder {
                channel: c.clone(),
                residual: *residual,
                judged,
                pair_orders: pair_orders(&h, &e),
                order: (judged >= 2).then(|| fitted_order(&h[..judged], &e[..judged])),
            }
        })
        .collect();
    Ok(Convergence {
        reference: reference_build,
        scheme_order,
        pair_orders: pair_orders(&h, &e),
        fitted_order: fitted_order(&h, &e),
        extrapolated,
        orders,
        levels,
    })
}

// ---------------------------------------------------------------------------------------------
// Mutation self-test

/// Every fault the self-test injects, each into the build it names ([`Fault::build`]).
pub const FAULTS: [Fault; 8] = [
    Fault::FlippedDamper(Corner::FrontLeft),
    Fault::SwappedAxleDistances,
    Fault::RollInertiaOff,
    Fault::RearDelayOmitted,
    Fault::SpringOnRoadHeight,
    Fault::AntiRollSign,
    Fault::BumpReboundSwapped,
    Fault::StopClearanceSign,
];

/// A short name of a fault for tables.
pub(crate) fn fault_label(fault: Option<Fault>) -> String {
    match fault {
        None => "none (correct model)".into(),
        Some(Fault::FlippedDamper(c)) => format!("damper sign flipped {c:?}"),
        Some(Fault::SwappedAxleDistances) => "a and b swapped".into(),
        Some(Fault::RollInertiaOff) => "roll inertia +10 %".into(),
        Some(Fault::RearDelayOmitted) => "rear-wheel delay omitted".into(),
        Some(Fault::SpringOnRoadHeight) => "spring on road height".into(),
        Some(Fault::AntiRollSign) => "anti-roll bar sign flipped".into(),
        Some(Fault::BumpReboundSwapped) => "damper bump/rebound swapped".into(),
        Some(Fault::StopClearanceSign) => "stop clearance sign".into(),
        Some(Fault::Parameter(p)) => format!("{} {:+} %", p.dotted(), 100.0 * p.relative),
    }
}

/// The scenarios a self-test can use: at least two of twincar's own builds (the registry's fixed
/// ones, into which the faults are injected) remain once the declared builds (external
/// commands, FMUs, twincar's exported one included) are dropped: they are slow and not what the
/// faults are judged against. Returns the usable
/// scenarios, their external builds removed, and a line per scenario left out saying why.
pub fn selftest_scenarios(scenarios: Vec<Scenario>) -> (Vec<Scenario>, Vec<String>) {
    let mut usable = Vec::new();
    let mut skipped = Vec::new();
    for mut s in scenarios {
        let (own, declared): (Vec<String>, Vec<String>) = s
            .builds
            .iter()
            .cloned()
            .partition(|b| registry::entry(b).is_some());
        if own.len() < 2 {
            let declared: Vec<String> = declared
                .iter()
                .map(|b| format!("{b} ([{}.{b}])", s.catalogue.kind(b).unwrap_or("?")))
                .collect();
            skipped.push(format!(
                "{}: compared only with {}, which the self-test neither runs nor injects faults into",
                s.name,
                declared.join(", ")
            ));
            continue;
        }
        s.builds = own;
        usable.push(s);
    }
    (usable, skipped)
}

/// How one scenario judged one version of the builds.
#[derive(Debug, Clone)]
pub struct Judgement {
    /// The scenario's (or comparison's) name.
    pub scenario: String,
    /// Every pair's verdict status was pass.
    pub passed: bool,
    /// What failed in the pairs that involve the faulty build (in every pair for the correct
    /// builds): channels, or an error message.
    pub failed: Vec<String>,
}

/// How the scenarios judged one version of the builds.
#[derive(Debug, Clone)]
pub struct FaultResult {
    /// `None` is the correct model.
    pub fault: Option<Fault>,
    /// One per scenario that runs the faulty build (every scenario for the correct model).
    pub judgements: Vec<Judgement>,
}

impl FaultResult {
    /// A fault is caught when some scenario's comparison with the analytic build does not pass.
    pub fn caught(&self) -> bool {
        self.judgements.iter().any(|j| !j.failed.is_empty())
    }

    /// The scenarios that caught it.
    pub fn caught_by(&self) -> impl Iterator<Item = &Judgement> {
        self.judgements.iter().filter(|j| !j.failed.is_empty())
    }
}

/// The mutation self-test: the correct builds, then each injected fault.
#[derive(Debug, Clone)]
pub struct Selftest {
    /// The correct model, which every scenario should pass.
    pub correct: FaultResult,
    /// One per fault, each of which some scenario should catch.
    pub faults: Vec<FaultResult>,
}

impl Selftest {
    /// Every fault caught and the correct model passing every scenario.
    pub fn passed(&self) -> bool {
        self.faults.iter().all(FaultResult::caught)
            && self.correct.judgements.iter().all(|j| j.passed)
    }
}

/// One scenario's vehicle, wheel inputs and each build's run with the correct model: what a
/// study that varies one build compares that build's runs against.
pub(crate) struct Prepared {
    pub(crate) vehicle: Vehicle,
    pub(crate) inputs: WheelInputs,
    pub(crate) runs: Vec<(String, Result<Traces, BuildError>)>,
}

/// Every scenario's builds run once with the correct model (rayon over scenarios), `tick`
/// called after each scenario.
pub(crate) fn prepare_runs(
    scenarios: &[Scenario],
    tick: &(impl Fn() + Sync),
) -> Result<Vec<Prepared>, StudyError> {
    scenarios
        .par_iter()
        .map(|s| {
            let (vehicle, inputs) = prepare(s)?;
            let runs = s
                .builds
                .iter()
                .map(|b| {
                    let traces = run_build(s, b, &Overrides::default(), &vehicle, &inputs);
                    (b.clone(), traces)
                })
                .collect();
            tick();
            Ok(Prepared {
                vehicle,
                inputs,
                runs,
            })
        })
        .collect()
}

/// How `s` judges `runs`: the pairs with `build` in them, or every pair for `None`, read as the
/// run's exit code reads them.
pub(crate) fn judge(
    s: &Scenario,
    vehicle: &Vehicle,
    runs: &[(String, Result<Traces, BuildError>)],
    build: Option<&str>,
) -> Judgement {
    let overrides = Overrides::default();
    let verdicts = harness::compare_runs(s, vehicle, runs, &overrides);
    let mut failed = Vec::new();
    for v in verdicts
        .iter()
        .filter(|v| build.is_none_or(|b| v.reference == b || v.candidate == b))
    {
        // As the run's exit code reads it: a linearisation check that departs is the car's
        // physics, so it neither catches a fault nor raises a false alarm.
        match &v.gate() {
            Status::Pass => {}
            Status::Error(message) => failed.push(format!("error: {message}")),
            Status::Fail => failed.extend(
                v.channels
                    .iter()
                    .filter(|c| c.status != Status::Pass)
                    .map(|c| c.channel.clone()),
            ),
        }
    }
    Judgement {
        scenario: s.name.clone(),
        passed: verdicts.iter().all(|v| v.gate() == Status::Pass),
        failed,
    }
}

/// The faulty build's run in place of its correct one in `p`'s runs, judged by `s` over the
/// pairs with that build; `None` when `s` does not run the build the fault names.
pub(crate) fn judge_fault(s: &Scenario, p: &Prepared, fault: Fault) -> Option<Judgement> {
    let build = fault.build();
    let faulty = p.runs.iter().position(|(b, _)| b == build)?;
    let overrides = Overrides {
        fault: Some(fault),
        ..Overrides::default()
    };
    let mut runs = p.runs.clone();
    runs[faulty].1 = run_build(s, build, &overrides, &p.vehicle, &p.inputs);
    Some(judge(s, &p.vehicle, &runs, Some(build)))
}

/// Runs every scenario's builds once with the correct model, then, for each of `faults`, the
/// build it names alone with the fault in every scenario that runs that build (rayon over fault
/// × scenario), comparing it with the same runs of the other builds: they do not depend on the
/// faulty build. `tick` is called after each scenario's correct runs and after each fault ×
/// scenario case: `scenarios.len() × (1 + faults.len())` times (a progress bar).
pub fn selftest(
    scenarios: &[Scenario],
    faults: &[Fault],
    tick: impl Fn() + Sync,
) -> Result<Selftest, StudyError> {
    let prepared = prepare_runs(scenarios, &tick)?;
    let correct = FaultResult {
        fault: None,
        judgements: scenarios
            .iter()
            .zip(&prepared)
            .map(|(s, p)| judge(s, &p.vehicle, &p.runs, None))
            .collect(),
    };
    let cases: Vec<(usize, usize)> = (0..faults.len())
        .flat_map(|f| (0..scenarios.len()).map(move |k| (f, k)))
        .collect();
    let judged: Vec<Option<Judgement>> = cases
        .par_iter()
        .map(|&(f, k)| {
            let judgement = judge_fault(&scenarios[k], &prepared[k], faults[f]);
            tick();
            judgement
        })
        .collect();
    let mut judged = judged.into_iter();
    let faults = faults
        .iter()
        .map(|&fault| FaultResult {
            fault: Some(fault),
            judgements: judged.by_ref().take(scenarios.len()).flatten().collect(),
        })
        .collect();
    Ok(Selftest { correct, faults })
}

// ---------------------------------------------------------------------------------------------
// Linearity envelope

/// A road with every height and slope multiplied by `factor`: the same shape at another
/// amplitude.
pub struct Scaled<'a> {
    /// The road scaled.
    pub road: &'a dyn Road,
    /// The amplitude factor.
    pub factor: f64,
}

impl Road for Scaled<'_> {
    fn height(&self, side: Side, x: f64) -> f64 {
        self.factor * self.road.height(side, x)
    }
    fn slope(&self, side: Side, x: f64) -> f64 {
        self.factor * self.road.slope(side, x)
    }
    fn extent(&self) -> (f64, f64) {
        self.road.extent()
    }
}

/// The amplitude of the road as the car meets it: the largest departure of any wheel's input
/// from that wheel's height at t = 0 (where the car starts in equilibrium), m.
pub fn input_amplitude(inputs: &WheelInputs) -> f64 {
    inputs
        .height
        .iter()
        .flat_map(|h| h.iter().map(move |v| (v - h[0]).abs()))
        .fold(0.0, f64::max)
}

/// The builds' agreement at one road amplitude of a linearity envelope.
#[derive(Debug, Clone)]
pub struct EnvelopePoint {
    /// Peak road input, m.
    pub amplitude: f64,
    /// The analytic build against the multibody build.
    pub analytic: Agreement,
    /// The nonlinear build against the multibody build.
    pub nonlinear: Agreement,
    /// How near the nonlinear build's run came to each event of the car's nonlinear parts
    /// (none for a linear car).
    pub reaches: Vec<events::Reach>,
}

/// How the linear builds' agreement with the multibody build changes with road amplitude.
#[derive(Debug, Clone)]
pub struct Envelope {
    /// The scenario road's own amplitude, m (the factor 1).
    pub native_amplitude: f64,
    /// The multibody substep the runs used, s.
    pub h_sub: f64,
    /// One per amplitude, smallest first.
    pub points: Vec<EnvelopePoint>,
    /// The amplitude at which the analytic-vs-multibody aggregate error reaches the tolerance.
    pub limit: Crossing,
    /// Where the car's nonlinear parts first act: the first stop contact, lift-off and damper
    /// knee, each with its amplitude (none for a linear car).
    pub events: Vec<events::FirstEvent>,
}

/// Where a rising error passes a tolerance among sampled amplitudes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crossing {
    /// Already above the tolerance at the smallest amplitude.
    Below(f64),
    /// Interpolated in log-log between the bracketing amplitudes, m.
    At(f64),
    /// Still within the tolerance at the largest amplitude.
    Above(f64),
}

/// The first amplitude where `errors` pass `tolerance`, linear in ln(amplitude) and ln(error)
/// between the bracketing samples.
pub fn crossing(amplitudes: &[f64], errors: &[f64], tolerance: f64) -> Crossing {
    match errors.iter().position(|&e| e > tolerance) {
        Some(0) => Crossing::Below(amplitudes[0]),
        None => Crossing::Above(amplitudes[amplitudes.len() - 1]),
        Some(k) => {
            let (a0, a1) = (amplitudes[k - 1].ln(), amplitudes[k].ln());
            let (e0, e1) = (errors[k - 1].ln(), errors[k].ln());
            Crossing::At((a0 + (tolerance.ln() - e0) * (a1 - a0) / (e1 - e0)).exp())
        }
    }
}

/// Drives the analytic, multibody and nonlinear builds over the scenario's road scaled to each
/// peak input amplitude (m, increasing) and measures the analytic and nonlinear builds against
/// the multibody one, and where the car's nonlinear parts first act on the nonlinear build's
/// runs (the build that carries every part exactly, events located by its integrator). `substeps` overrides the scenario's multibody substeps. `tick` is called
/// after each amplitude's three runs (a progress bar).
pub fn envelope(
    scenario: &Scenario,
    amplitudes: &[f64],
    tolerance: f64,
    substeps: Option<usize>,
    tick: impl Fn() + Sync,
) -> Result<Envelope, StudyError> {
    if amplitudes.is_empty()
        || amplitudes.iter().any(|a| !(a.is_finite() && *a > 0.0))
        || amplitudes.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(StudyError::Settings(format!(
            "amplitudes must be positive, finite and increasing, got {amplitudes:?}"
        )));
    }
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(StudyError::Settings(format!(
            "tolerance must be positive and finite, got {tolerance}"
        )));
    }
    let (vehicle, road) = harness::load_inputs(scenario)?;
    let native = input_amplitude(&harness::wheel_inputs(scenario, &vehicle, road.as_ref())?);
    if native == 0.0 {
        return Err(StudyError::Input(InputError::whole_file(
            &scenario.file,
            "the road is flat under the wheels: there is no amplitude to scale",
        )));
    }
    // The raw build: the envelope separates the geometric error, which grows with the amplitude,
    // from rapier's own first-order error, which does not.
    let overrides = Overrides {
        substeps,
        extrapolate: Some(false),
        ..Overrides::default()
    };
    let points: Vec<EnvelopePoint> = amplitudes
        .par_iter()
        .map(|&amplitude| {
            let scaled = Scaled {
                road: road.as_ref(),
                factor: amplitude / native,
            };
            let inputs = harness::wheel_inputs(scenario, &vehicle, &scaled)?;
            let run = |b| run_build(scenario, b, &overrides, &vehicle, &inputs);
            let multibody = run(multibody::NAME)?;
            let (channels, tol) = (&scenario.channels, &scenario.tolerance);
            let exact = run(nonlinear::NAME)?;
            let point = EnvelopePoint {
                amplitude,
                analytic: agreement(&multibody, &run(analytic::NAME)?, channels, tol)?,
                nonlinear: agreement(&multibody, &exact, channels, tol)?,
                reaches: events::reaches(&vehicle, &exact),
            };
            tick();
            Ok(point)
        })
        .collect::<Result<_, StudyError>>()?;
    let errors: Vec<f64> = points.iter().map(|p| p.analytic.aggregate).collect();
    let reaches: Vec<Vec<events::Reach>> = points.iter().map(|p| p.reaches.clone()).collect();
    Ok(Envelope {
        native_amplitude: native,
        h_sub: scenario.catalogue.step(multibody::NAME, &overrides),
        limit: crossing(amplitudes, &errors, tolerance),
        events: events::first_events(amplitudes, &reaches),
        points,
    })
}
