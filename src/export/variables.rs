//! The exported FMU's variables: their value references, names and units, the one table the
//! model description and the run-time model both read.

use super::car::CarError;
use super::Parameter;
use crate::channels::{self, N_CHANNELS};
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
            Variable::Parameter(i) => parameters[i].unit.clone(),
        }
    }
}
