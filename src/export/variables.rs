//! The exported FMU's variables: their value references, names and units, the one table the
//! model description and the run-time model both read.

use super::car::CarError;
use super::Parameter;
use crate::channels::{self, N_CHANNELS};
use crate::model::{wheel_dof, NQ, NX};
use crate::vehicle::Corner;

/// `time`, the independent variable.
pub(crate) const TIME_VR: u32 = 0;
/// The first of the 18 outputs, in the order of [`channels::NAMES`].
pub(crate) const OUTPUTS_VR: u32 = 1;
/// The first of the four road heights `height_fl … height_rr`.
pub(crate) const HEIGHTS_VR: u32 = 101;
/// The first of their derivatives (FMI 3.0 variables `der(height_fl)` …; FMI 2.0 sets them
/// through `fmi2SetRealInputDerivatives` on the heights).
pub(crate) const SLOPES_VR: u32 = 111;
/// The first of the road's rates under the wheels, `rate_fl … rate_rr`: what the tyre damping
/// reads at a communication point when the importer gives it (else the held line's slope).
pub(crate) const RATES_VR: u32 = 121;
/// The first of the 14 continuous states (Model Exchange), the `linear` kernel's state x: the
/// deviations from static equilibrium of q = [heave, roll, pitch, wheel_fl … wheel_rr], then of
/// their rates q̇.
pub(crate) const STATES_VR: u32 = 201;
/// The first of the states' derivatives ẋ, in the states' order.
pub(crate) const DERIVATIVES_VR: u32 = 231;
/// The first parameter, in the order of [`super::parameters`].
pub(crate) const PARAMETERS_VR: u32 = 1001;

/// A variable of the FMU, by what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variable {
    Time,
    /// A channel index.
    Output(usize),
    /// A corner index.
    Height(usize),
    Slope(usize),
    /// A corner index.
    Rate(usize),
    /// An index into the state x.
    State(usize),
    /// An index into the state x: the derivative of that state.
    Derivative(usize),
    /// An index into the parameters.
    Parameter(usize),
}

impl Variable {
    /// The variable a value reference names, given how many parameters there are.
    pub(crate) fn of(vr: u32, parameters: usize) -> Result<Variable, CarError> {
        let within = |first: u32, n: usize| (first..first + n as u32).contains(&vr);
        let index = |first: u32| (vr - first) as usize;
        if vr == TIME_VR {
            Ok(Variable::Time)
        } else if within(OUTPUTS_VR, N_CHANNELS) {
            Ok(Variable::Output(index(OUTPUTS_VR)))
        } else if within(HEIGHTS_VR, 4) {
            Ok(Variable::Height(index(HEIGHTS_VR)))
        } else if within(SLOPES_VR, 4) {
            Ok(Variable::Slope(index(SLOPES_VR)))
        } else if within(RATES_VR, 4) {
            Ok(Variable::Rate(index(RATES_VR)))
        } else if within(STATES_VR, NX) {
            Ok(Variable::State(index(STATES_VR)))
        } else if within(DERIVATIVES_VR, NX) {
            Ok(Variable::Derivative(index(DERIVATIVES_VR)))
        } else if within(PARAMETERS_VR, parameters) {
            Ok(Variable::Parameter(index(PARAMETERS_VR)))
        } else {
            Err(CarError::Unknown(vr))
        }
    }

    /// The variable's value reference.
    pub(crate) fn vr(self) -> u32 {
        match self {
            Variable::Time => TIME_VR,
            Variable::Output(c) => OUTPUTS_VR + c as u32,
            Variable::Height(i) => HEIGHTS_VR + i as u32,
            Variable::Slope(i) => SLOPES_VR + i as u32,
            Variable::Rate(i) => RATES_VR + i as u32,
            Variable::State(j) => STATES_VR + j as u32,
            Variable::Derivative(j) => DERIVATIVES_VR + j as u32,
            Variable::Parameter(i) => PARAMETERS_VR + i as u32,
        }
    }

    /// The variable's name in the model description.
    pub(crate) fn name(self, parameters: &[Parameter]) -> String {
        match self {
            Variable::Time => "time".to_string(),
            Variable::Output(c) => channels::NAMES[c].to_string(),
            Variable::Height(i) => format!("height_{}", Corner::ALL[i].suffix()),
            Variable::Slope(i) => format!("der(height_{})", Corner::ALL[i].suffix()),
            Variable::Rate(i) => format!("rate_{}", Corner::ALL[i].suffix()),
            Variable::State(j) => state_name(j),
            Variable::Derivative(j) => format!("der({})", state_name(j)),
            Variable::Parameter(i) => parameters[i].key.clone(),
        }
    }

    /// The variable's SI unit.
    pub(crate) fn unit(self, parameters: &[Parameter]) -> String {
        match self {
            Variable::Time => "s".to_string(),
            Variable::Output(c) => channels::UNITS[c].to_string(),
            Variable::Height(_) => "m".to_string(),
            Variable::Slope(_) | Variable::Rate(_) => "m/s".to_string(),
            Variable::State(j) => state_unit(j, 0),
            Variable::Derivative(j) => state_unit(j, 1),
            Variable::Parameter(i) => parameters[i].unit.clone(),
        }
    }
}

/// The channel that reads coordinate `j` of q itself (heave, roll, pitch, a wheel's heave).
fn coordinate(j: usize) -> usize {
    match Corner::ALL.into_iter().find(|c| wheel_dof(*c) == j) {
        Some(corner) => channels::wheel(corner),
        None => [channels::HEAVE, channels::ROLL, channels::PITCH][j],
    }
}

/// The unit of the `extra`-th time derivative of state j (a position or, from NQ on, a rate).
fn state_unit(j: usize, extra: usize) -> String {
    let unit = channels::UNITS[coordinate(j % NQ)];
    match j / NQ + extra {
        0 => unit.to_string(),
        1 => format!("{unit}/s"),
        _ => format!("{unit}/s^2"),
    }
}

/// State j's name: `state.heave` … `state.wheel_rr`, then their rates `state.heave_rate` ….
fn state_name(j: usize) -> String {
    let name = channels::NAMES[coordinate(j % NQ)];
    if j < NQ {
        format!("state.{name}")
    } else {
        format!("state.{name}_rate")
    }
}
