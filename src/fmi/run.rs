//! Driving an FMU over the wheel inputs: the FMI calling sequence of each interface, writing
//! twincar's 18 channels at the inputs' instants.
//!
//! Co-Simulation: at each instant t_k the mapped inputs are set, then (first-order hold) each
//! height's slope (h_{k+1} − h_k)/dt as its first derivative, the outputs read, and one
//! `doStep(t_k, dt)` taken. Without input derivatives the FMU holds the inputs over the step,
//! which differs from twincar's first-order hold by O(dt).
//!
//! Model Exchange: twincar integrates the FMU's state derivatives between instants with its own
//! adaptive Dormand–Prince integrator (`engine::ode`), the heights a straight line and the rates
//! their slope across the interval, as the analytic build's hold; state events are located on
//! the event indicators' sign changes, step events follow `completedIntegratorStep`, time events
//! end a step at the time the FMU asks for, and each event is an event-mode iteration.

use super::description::{Description, Kind};
use super::library::{self, Instance};
use super::mapping::Plan;
use super::FmiError;
use crate::channels::{self, Sample, Traces, N_CHANNELS};
use crate::road::WheelInputs;
use std::path::Path;

/// The mapped inputs' values at instant `k`: heights then rates, as [`super::mapping::INPUTS`].
pub(super) fn input_values(inputs: &WheelInputs, k: usize) -> [f64; 8] {
    let mut u = [0.0; 8];
    u[..4].copy_from_slice(&inputs.heights_at(k));
    u[4..].copy_from_slice(&inputs.rates_at(k));
    u
}

/// Where the samples of a run go as the FMU produces them: [`Traces`] in memory, or the FMU
/// worker's hand-over written row by row (`engine::external::TracesOut`), so that the worker
/// holds no traces of its own (300 s at 1 ms are 46 MB: their page faults and teardown cost
/// the worker about as much as its run loop, perf).
pub trait Sink {
    /// Appends the sample at `time`.
    fn push(&mut self, time: f64, sample: &Sample) -> std::io::Result<()>;
}

impl Sink for Traces {
    fn push(&mut self, time: f64, sample: &Sample) -> std::io::Result<()> {
        Traces::push(self, time, sample);
        Ok(())
    }
}

/// Runs `plan` over `inputs` in this process: the FMU unpacked afresh, its binary loaded. The
/// entry for a caller that runs an FMU it trusts (its own build): a crash in the FMU's code is
/// then the caller's crash.
pub fn run_plan(plan: &Plan, inputs: &WheelInputs) -> Result<Traces, FmiError> {
    let mut traces = Traces::with_capacity(inputs.len());
    run_plan_into(plan, inputs, &mut traces)?;
    Ok(traces)
}

/// [`run_plan`] with each sample handed to `sink` as it is read: the FMU worker's whole work.
pub fn run_plan_into(
    plan: &Plan,
    inputs: &WheelInputs,
    sink: &mut dyn Sink,
) -> Result<(), FmiError> {
    let fmu = super::description::Unpacked::open(&plan.fmu)?;
    let d = &fmu.description;
    let interface = d
        .interface(plan.kind)
        .ok_or_else(|| FmiError::NoInterface {
            file: plan.fmu.clone(),
            asked: plan.kind.key(),
            offered: d
                .interfaces
                .iter()
                .map(|i| i.kind.key())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    let library = fmu.library(interface)?;
    let resources = fmu.dir.path().join("resources");
    simulate(plan, d, &library, &resources, inputs, sink)
}

/// Runs `plan` (its FMU described by `d`, its binary at `library`) over `inputs` into `sink`.
fn simulate(
    plan: &Plan,
    d: &Description,
    library: &Path,
    resources: &Path,
    inputs: &WheelInputs,
    sink: &mut dyn Sink,
) -> Result<(), FmiError> {
    let interface = d.interface(plan.kind).expect("resolved by the mapping");
    let mut fmu = library::instantiate(d, interface, library, resources)?;
    let n = inputs.len();
    let vrs: Vec<u32> = plan.inputs.iter().map(|(_, vr)| *vr).collect();
    // Buffers kept for the whole run, not two allocations a step: the exported sedan FMU's own
    // code (every FMI call of a step) takes 0.4 µs a step (benches/user_path.rs).
    let mut values = vec![0.0; vrs.len()];
    let mut set_inputs = |fmu: &mut dyn Instance, u: &[f64; 8]| -> Result<(), FmiError> {
        for (v, (i, _)) in values.iter_mut().zip(&plan.inputs) {
            *v = u[*i];
        }
        fmu.set(&vrs, &values)
    };
    fmu.enter_initialisation(0.0)?;
    let (pvrs, pvalues): (Vec<u32>, Vec<f64>) = plan.parameters.iter().copied().unzip();
    fmu.set(&pvrs, &pvalues)?;
    if n > 0 {
        set_inputs(fmu.as_mut(), &input_values(inputs, 0))?;
    }
    fmu.exit_initialisation()?;
    let mut writer = Writer::new(plan, sink);
    match plan.kind {
        Kind::Cs => {
            let dvrs: Vec<u32> = plan.derivatives.iter().map(|(_, vr)| *vr).collect();
            let mut slopes = vec![0.0; dvrs.len()];
            for k in 0..n {
                set_inputs(fmu.as_mut(), &input_values(inputs, k))?;
                if k + 1 < n && !dvrs.is_empty() {
                    let (h0, h1) = (inputs.heights_at(k), inputs.heights_at(k + 1));
                    for (s, (i, _)) in slopes.iter_mut().zip(&plan.derivatives) {
                        *s = (h1[*i] - h0[*i]) / inputs.dt;
                    }
                    fmu.set_input_derivatives(&dvrs, &slopes)?;
                }
                writer.read(fmu.as_mut(), inputs.time(k))?;
                if k + 1 < n {
                    fmu.do_step(inputs.time(k), inputs.dt)?;
                }
            }
        }
        Kind::Me => super::exchange::integrate(fmu.as_mut(), d, plan, inputs, &mut writer)?,
    }
    Ok(())
}

/// Reads the outputs into channels at each instant: the t = 0 values kept for `deviation`,
/// every value checked finite.
pub(super) struct Writer<'a> {
    plan: &'a Plan,
    vrs: Vec<u32>,
    first: Option<Sample>,
    sink: &'a mut dyn Sink,
}

impl<'a> Writer<'a> {
    fn new(plan: &'a Plan, sink: &'a mut dyn Sink) -> Writer<'a> {
        Writer {
            plan,
            vrs: plan.outputs.iter().map(|o| o.vr).collect(),
            first: None,
            sink,
        }
    }

    /// Reads the outputs at time `t` and appends them as one sample.
    pub(super) fn read(&mut self, fmu: &mut dyn Instance, t: f64) -> Result<(), FmiError> {
        let mut raw = [0.0; N_CHANNELS];
        fmu.get(&self.vrs, &mut raw)?;
        for (j, v) in raw.iter().enumerate() {
            if !v.is_finite() {
                return Err(FmiError::NotFinite {
                    variable: self.plan.outputs[j].name.clone(),
                    channel: channels::NAMES[j],
                    time: t,
                    value: *v,
                });
            }
        }
        let first = *self.first.get_or_insert(raw);
        let mut sample = [0.0; N_CHANNELS];
        for (j, s) in sample.iter_mut().enumerate() {
            *s = self.plan.outputs[j].apply(raw[j], first[j]);
        }
        self.sink.push(t, &sample).map_err(|e| FmiError::Handover {
            time: t,
            cause: e.to_string(),
        })
    }
}
