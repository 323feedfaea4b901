//! The exported FMU's model at run time: the vehicle file's linear car, its parameters as the
//! importer sets them, the road heights as inputs with their first derivatives, and either the
//! exact recurrence of [`crate::linear`] for whatever communication step the importer asks for
//! (Co-Simulation) or the continuous-time system ẋ = A x + B_h d + B_r ẇ of the same kernel, its
//! state x set and its derivative read by the importer's integrator (Model Exchange). The FMU's
//! shared library (the workspace crate `fmu/`) only translates the FMI calls into these.

use super::variables::{Variable, HEIGHTS_VR, SLOPES_VR};
use super::{parameters, Parameter};
use crate::channels::Sample;
use crate::linear::{Discretisation, LinearSystem, OutputMap};
use crate::model::{VecX, NX};
use crate::vehicle::{fields, Vehicle};
use nalgebra::Vector4;

/// A call the model refuses, with the reason the FMU logs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CarError {
    /// No variable has this value reference.
    #[error("no variable has value reference {0}")]
    Unknown(u32),
    /// The variable cannot be set (an output, time) or not now (a parameter after initialisation).
    #[error("`{0}` cannot be set {1}")]
    NotSettable(String, &'static str),
    /// A parameter outside its domain when the model is built.
    #[error("parameter `{key}`: {rule}")]
    Parameter {
        /// The dotted key.
        key: String,
        /// The domain's rule it breaks.
        rule: String,
    },
    /// A value that is not a finite number.
    #[error("`{0}` set to {1}: not a finite number")]
    NotFinite(String, f64),
    /// A communication step that is not positive and finite.
    #[error("communication step {0} s: must be positive and finite")]
    Step(f64),
    /// The state left the finite numbers (it cannot for a valid car; a guard, not a model).
    #[error("the state is not finite at t = {0} s")]
    Diverged(f64),
    /// A state vector of the wrong length.
    #[error("{0} continuous states given: the FMU has {NX}")]
    States(usize),
}

/// The model behind one FMU instance.
pub struct Car {
    /// The vehicle file's car, before any parameter is set.
    file: Vehicle,
    parameters: Vec<Parameter>,
    /// The parameters' values (their start values until the importer sets them).
    values: Vec<f64>,
    /// Which parameters the importer set: those are applied to the file's car in table order,
    /// the axle keys before the corner keys, as a vehicle file's `[corners.*]` override its axles.
    set: Vec<bool>,
    /// Road heights under the wheels at the current time, m (FL, FR, RL, RR).
    heights: [f64; 4],
    /// Their first time derivatives, m/s: the road is the line through the height with this
    /// slope until the next communication point (zero: the height is held).
    slopes: [f64; 4],
    /// The road's rate under each wheel as the importer last gave it, m/s, if it did: the
    /// output's tyre damping term and accelerations read it (twincar's analytic build reads the
    /// road's own rate at the sample), else the slope, which differs by the road's curvature.
    rates: [Option<f64>; 4],
    time: f64,
    running: Option<Running>,
}

/// The built model, from the end of initialisation on.
struct Running {
    system: LinearSystem,
    outputs: OutputMap,
    /// The heights the car stands on in static equilibrium at t = 0.
    reference: [f64; 4],
    /// State deviation from static equilibrium.
    x: [f64; NX],
    /// The discretisation of each step size asked for so far (an importer uses one or a few).
    steps: Vec<Discretisation>,
}

impl Car {
    /// The model of `vehicle` with every parameter at its start value, standing on a flat road.
    pub fn new(vehicle: Vehicle) -> Car {
        let parameters = parameters(&vehicle);
        let values = parameters.iter().map(|p| p.start).collect();
        Car {
            set: vec![false; parameters.len()],
            file: vehicle,
            parameters,
            values,
            heights: [0.0; 4],
            slopes: [0.0; 4],
            rates: [None; 4],
            time: 0.0,
            running: None,
        }
    }

    /// The values of the variables `vrs` into `values`: outputs are evaluated at the current
    /// state and inputs, once for all of them.
    pub fn get(&self, vrs: &[u32], values: &mut [f64]) -> Result<(), CarError> {
        let (mut sample, mut derivatives) = (None, None);
        for (vr, value) in vrs.iter().zip(values) {
            *value = match Variable::of(*vr, self.parameters.len())? {
                Variable::Time => self.time,
                Variable::Height(i) => self.heights[i],
                Variable::Slope(i) => self.slopes[i],
                Variable::Rate(i) => self.rate(i),
                Variable::Parameter(i) => self.values[i],
                Variable::Output(c) => {
                    let y = match &sample {
                        Some(y) => y,
                        None => sample.insert(self.sample()?),
                    };
                    y[c]
                }
                Variable::State(j) => self.states()[j],
                Variable::Derivative(j) => {
                    let dx = match &derivatives {
                        Some(dx) => dx,
                        None => derivatives.insert(self.derivatives()?),
                    };
                    dx[j]
                }
            };
        }
        Ok(())
    }

    /// The current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the time (Model Exchange: the importer's integrator moves it). The model is time
    /// invariant, so this only changes what [`Self::time`] reports.
    pub fn set_time(&mut self, time: f64) -> Result<(), CarError> {
        if !time.is_finite() {
            return Err(CarError::NotFinite("time".into(), time));
        }
        self.time = time;
        Ok(())
    }

    /// The continuous states x (Model Exchange), the deviations from static equilibrium:
    /// zero until the run starts, the car at rest.
    pub fn states(&self) -> [f64; NX] {
        self.running.as_ref().map_or([0.0; NX], |run| run.x)
    }

    /// Sets the continuous states x, once initialisation has ended.
    pub fn set_states(&mut self, x: &[f64]) -> Result<(), CarError> {
        let x: [f64; NX] = x.try_into().map_err(|_| CarError::States(x.len()))?;
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(CarError::NotFinite("a continuous state".into(), *v));
        }
        match self.running.as_mut() {
            Some(run) => {
                run.x = x;
                Ok(())
            }
            None => Err(CarError::NotSettable(
                "the continuous states".into(),
                "before initialisation ends",
            )),
        }
    }

    /// ẋ = A x + B_h d + B_r ẇ at the current state and inputs: the `linear` kernel's
    /// continuous-time system, with d the heights' deviation from those at the start and ẇ the
    /// road's rates ([`Self::rate`]).
    pub fn derivatives(&self) -> Result<[f64; NX], CarError> {
        let rates = Vector4::from(std::array::from_fn(|i| self.rate(i)));
        self.at(|run| {
            let d = Vector4::from(self.deviation(run));
            let x = VecX::from(run.x);
            run.system.state_space.derivative(&x, &d, &rates).into()
        })
    }

    /// Sets an input, a slope or (before initialisation ends) a parameter.
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), CarError> {
        let variable = Variable::of(vr, self.parameters.len())?;
        let name = || variable.name(&self.parameters);
        if !value.is_finite() {
            return Err(CarError::NotFinite(name(), value));
        }
        match variable {
            Variable::Height(i) => self.heights[i] = value,
            Variable::Slope(i) => self.slopes[i] = value,
            Variable::Rate(i) => self.rates[i] = Some(value),
            Variable::Parameter(_) if self.running.is_some() => {
                // A changed mass or stiffness moves the static equilibrium the outputs are
                // deviations from, so the parameters are fixed once the run has started.
                return Err(CarError::NotSettable(name(), "after initialisation"));
            }
            Variable::Parameter(i) => {
                self.values[i] = value;
                self.set[i] = true;
            }
            Variable::Time | Variable::Output(_) | Variable::State(_) | Variable::Derivative(_) => {
                return Err(CarError::NotSettable(name(), "(not an input)"))
            }
        }
        Ok(())
    }

    /// The value reference of a height input's derivative, for FMI 2.0's
    /// `fmi2SetRealInputDerivatives`, which names the input itself.
    pub fn slope_of(vr: u32) -> Option<u32> {
        (HEIGHTS_VR..HEIGHTS_VR + 4)
            .contains(&vr)
            .then(|| vr - HEIGHTS_VR + SLOPES_VR)
    }

    /// The vehicle the parameters describe: the file's car with each parameter that was set
    /// applied, every value checked against its domain.
    pub fn vehicle(&self) -> Result<Vehicle, CarError> {
        let mut vehicle = self.file.clone();
        for (i, p) in self
            .parameters
            .iter()
            .enumerate()
            .filter(|(i, _)| self.set[*i])
        {
            let (field, _) = fields::resolve(&p.key).expect("the parameters are vehicle keys");
            field
                .domain
                .check(self.values[i])
                .map_err(|rule| CarError::Parameter {
                    key: p.key.clone(),
                    rule: rule.to_string(),
                })?;
            for v in fields::values_mut(&mut vehicle, &p.key).expect("a vehicle key") {
                *v = self.values[i];
            }
        }
        Ok(vehicle)
    }

    /// Ends initialisation at `time`: builds the linear model of the parameters' car in static
    /// equilibrium on the heights now set.
    pub fn start(&mut self, time: f64) -> Result<(), CarError> {
        self.time = time;
        self.running = Some(self.build()?);
        Ok(())
    }

    fn build(&self) -> Result<Running, CarError> {
        let system = LinearSystem::new(&self.vehicle()?);
        let outputs = OutputMap::new(&system, &system.static_state(self.heights));
        Ok(Running {
            system,
            outputs,
            reference: self.heights,
            x: [0.0; NX],
            steps: Vec::new(),
        })
    }

    /// Advances by `h` seconds: the road under each wheel moves along the line through its height
    /// and slope (first-order hold; a held height when the slope is zero), and the state by the
    /// exact recurrence of that input, x ← Φ x + Γ₀ d₀ + Γ₁ d₁.
    pub fn step(&mut self, h: f64) -> Result<(), CarError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(CarError::Step(h));
        }
        if self.running.is_none() {
            self.start(self.time)?;
        }
        let run = self.running.as_mut().expect("started above");
        let next: [f64; 4] = std::array::from_fn(|i| self.heights[i] + h * self.slopes[i]);
        let d0 = std::array::from_fn(|i| self.heights[i] - run.reference[i]);
        let d1 = std::array::from_fn(|i| next[i] - run.reference[i]);
        let disc = match run.steps.iter().position(|d| d.dt == h) {
            Some(k) => &run.steps[k],
            None => {
                run.steps
                    .push(Discretisation::exact(&run.system.state_space, h));
                run.steps.last().expect("just pushed")
            }
        };
        let x = disc.advance(&run.x, &d0, &d1);
        self.time += h;
        if x.iter().any(|v| !v.is_finite()) {
            return Err(CarError::Diverged(self.time));
        }
        run.x = x;
        self.heights = next;
        Ok(())
    }

    /// The road's rate under wheel `i`: as the importer gave it, else the slope of the line the
    /// FMU holds over the step.
    fn rate(&self, i: usize) -> f64 {
        self.rates[i].unwrap_or(self.slopes[i])
    }

    /// The 18 channels now: from the state, the heights and the road's rates.
    fn sample(&self) -> Result<Sample, CarError> {
        let rates = std::array::from_fn(|i| self.rate(i));
        self.at(|run| run.outputs.sample(&run.x, &self.deviation(run), &rates))
    }

    /// The heights' deviation from those the car stood on at the start.
    fn deviation(&self, run: &Running) -> [f64; 4] {
        std::array::from_fn(|i| self.heights[i] - run.reference[i])
    }

    /// `f` of the running model, or before initialisation ends of the car at rest on the
    /// heights set so far.
    fn at<T>(&self, f: impl Fn(&Running) -> T) -> Result<T, CarError> {
        match &self.running {
            Some(run) => Ok(f(run)),
            None => Ok(f(&self.build()?)),
        }
    }
}
