//! Model Exchange: twincar integrates the FMU's state derivatives with the exact builds'
//! adaptive Dormand–Prince integrator (`engine::ode`) between the inputs' instants, and handles
//! the FMU's events as FMI 2.0 and 3.0 describe: state events where an event indicator changes
//! sign (located along the step's dense output), time events where the FMU's next event time
//! falls (the interval is cut there), step events when `completedIntegratorStep` asks (checked
//! at each instant), each followed by an event-mode iteration that may re-initialise the states.
//!
//! Within an interval the heights are a straight line between the samples and the rates their
//! slope, the first-order hold of the analytic build; at each instant the outputs are read with
//! the sample's own rates.

use super::description::Description;
use super::library::Instance;
use super::mapping::Plan;
use super::run::{input_values, Writer};
use super::FmiError;
use crate::engine::ode::{dormand_prince, Events, StepFailure, Tolerance};
use crate::road::WheelInputs;
use nalgebra::DVector;
use std::cell::RefCell;

/// Relative and absolute tolerances of the integration: an FMU's states carry no nominal scale
/// twincar can trust, so tight absolute ones (a ride model's states are metres and m/s of order
/// 1e-3 to 1; 1e-12 is far below any channel's tolerance).
const RTOL: f64 = 1e-9;
const ATOL: f64 = 1e-12;

/// The FMU with the last error it gave inside a callback of the integrator.
struct Model<'a> {
    fmu: &'a mut dyn Instance,
    error: Option<FmiError>,
    next_time_event: Option<f64>,
}

impl Model<'_> {
    /// Sets time, inputs and states, in the order FMI asks.
    fn at(&mut self, t: f64, plan: &Plan, u: &[f64; 8], x: &DVector<f64>) -> Result<(), FmiError> {
        self.fmu.set_time(t)?;
        let (vrs, values): (Vec<u32>, Vec<f64>) =
            plan.inputs.iter().map(|(i, vr)| (*vr, u[*i])).unzip();
        self.fmu.set(&vrs, &values)?;
        if x.nrows() > 0 {
            self.fmu.set_states(x.as_slice())?;
        }
        Ok(())
    }

    fn keep<T>(&mut self, r: Result<T, FmiError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.error.get_or_insert(e);
                None
            }
        }
    }

    /// One event-mode iteration at the state set, then back to continuous time with the states
    /// the FMU holds (it may have re-initialised them).
    fn event(&mut self, x: &mut DVector<f64>) -> Result<(), FmiError> {
        self.fmu.enter_event_mode()?;
        self.iterate(x)
    }

    /// The discrete-state iteration (also what follows initialisation).
    fn iterate(&mut self, x: &mut DVector<f64>) -> Result<(), FmiError> {
        loop {
            let (again, terminate, next) = self.fmu.update_discrete_states()?;
            if terminate {
                return Err(FmiError::Status {
                    function: "the event iteration".into(),
                    time: f64::NAN,
                    status: "terminateSimulation".into(),
                });
            }
            self.next_time_event = next;
            if !again {
                break;
            }
        }
        self.fmu.enter_continuous_time_mode()?;
        if x.nrows() > 0 {
            self.fmu.get_states(x.as_mut_slice())?;
        }
        Ok(())
    }
}

/// Integrates the FMU over `inputs` from its initialised state, writing each instant.
pub(super) fn integrate(
    fmu: &mut dyn Instance,
    d: &Description,
    plan: &Plan,
    inputs: &WheelInputs,
    writer: &mut Writer,
) -> Result<(), FmiError> {
    let n = inputs.len();
    let nz = fmu.event_indicator_count(d.event_indicators)?;
    let mut x = DVector::zeros(d.states.len());
    let model = RefCell::new(Model {
        fmu,
        error: None,
        next_time_event: None,
    });
    model.borrow_mut().iterate(&mut x)?;
    if n == 0 {
        return Ok(());
    }
    writer.read(model.borrow_mut().fmu, 0.0)?;
    let tolerance = Tolerance {
        rtol: RTOL,
        atol_q: ATOL,
        atol_v: ATOL,
        split: x.nrows(),
    };
    let dt = inputs.dt;
    let mut h = dt;
    for k in 0..n - 1 {
        let t0 = inputs.time(k);
        let (h0, h1) = (inputs.heights_at(k), inputs.heights_at(k + 1));
        let slope: [f64; 4] = std::array::from_fn(|i| (h1[i] - h0[i]) / dt);
        let u_at = |tau: f64| -> [f64; 8] {
            let mut u = [0.0; 8];
            for i in 0..4 {
                u[i] = h0[i] + slope[i] * tau;
                u[4 + i] = slope[i];
            }
            u
        };
        let mut start = 0.0;
        while start < dt {
            // A time event inside the interval ends this piece of it.
            let next = model.borrow().next_time_event.map(|te| te - t0);
            let end = match next {
                Some(te) if te > start && te < dt => te,
                _ => dt,
            };
            let derivative = |tau: f64, y: &DVector<f64>, _: &Vec<bool>| {
                let mut m = model.borrow_mut();
                let r = m.at(t0 + start + tau, plan, &u_at(start + tau), y);
                m.keep(r)?;
                let mut dx = DVector::zeros(y.nrows());
                let r = m.fmu.get_derivatives(dx.as_mut_slice());
                m.keep(r)?;
                Some(dx)
            };
            let indicators = |tau: f64, y: &DVector<f64>| -> Vec<f64> {
                let mut m = model.borrow_mut();
                let r = m.at(t0 + start + tau, plan, &u_at(start + tau), y);
                let mut z = vec![0.0; nz];
                if m.keep(r).is_some() {
                    let r = m.fmu.get_event_indicators(&mut z);
                    m.keep(r);
                }
                z
            };
            let switch = |tau: f64, y: &DVector<f64>, signs: &Vec<bool>| {
                indicators(tau, y)
                    .iter()
                    .zip(signs)
                    .map(|(z, up)| if *up { *z } else { -*z })
                    .fold(f64::INFINITY, f64::min)
            };
            let settle = |tau: f64, y: &DVector<f64>| -> Vec<bool> {
                indicators(tau, y).iter().map(|z| *z >= 0.0).collect()
            };
            let mut located = |tau: f64, y: &mut DVector<f64>| {
                let mut m = model.borrow_mut();
                let r = m
                    .at(t0 + start + tau, plan, &u_at(start + tau), y)
                    .and_then(|()| m.event(y));
                m.keep(r);
            };
            let mut signs = settle(0.0, &x);
            let events = (nz > 0).then_some(Events {
                switch: &switch,
                settle: &settle,
                located: &mut located,
            });
            let result = dormand_prince(
                derivative,
                events,
                &mut signs,
                &mut x,
                end - start,
                &mut h,
                &tolerance,
            );
            let mut m = model.borrow_mut();
            if let Some(e) = m.error.take() {
                return Err(e);
            }
            result.map_err(|f| failure(f, t0 + start))?;
            if end < dt {
                // The time event: its iteration at the state reached.
                m.at(t0 + end, plan, &u_at(end), &x)?;
                m.event(&mut x)?;
            }
            start = end;
        }
        let t1 = inputs.time(k + 1);
        let mut m = model.borrow_mut();
        m.at(t1, plan, &input_values(inputs, k + 1), &x)?;
        let (step_event, terminate) = m.fmu.completed_integrator_step()?;
        if terminate {
            return Err(FmiError::Status {
                function: "completedIntegratorStep".into(),
                time: t1,
                status: "terminateSimulation".into(),
            });
        }
        if step_event {
            m.event(&mut x)?;
        }
        writer.read(m.fmu, t1)?;
    }
    Ok(())
}

fn failure(f: StepFailure, start: f64) -> FmiError {
    let (at, what) = match f {
        StepFailure::Singular(at) => (at, "the FMU gave no derivatives".to_string()),
        StepFailure::Underflow(at) => (
            at,
            "the step size fell below rounding: the motion is blowing up".to_string(),
        ),
        StepFailure::TooManySteps(at) => (
            at,
            format!(
                "more than {} steps in one input interval: the model is too stiff for the \
                 explicit method",
                crate::engine::ode::MAX_STEPS_PER_INTERVAL
            ),
        ),
    };
    FmiError::Integration {
        time: start + at,
        what,
    }
}
