//! A scenario's mapping tables resolved against an FMU's model description: which value
//! reference each of twincar's wheel inputs sets, which output each channel reads (and how it is
//! scaled), which parameter each vehicle key sets. The one place the names are checked, so a
//! missing variable is reported with the FMU's names of that kind, nearest first, before any of
//! the FMU's code runs.

use super::description::{Description, Kind, Variable};
use super::FmiError;
use crate::channels;
use crate::engine::registry::edit_distance;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// twincar's wheel inputs an FMU input can take, in the order the plan indexes them: the four
/// heights (m) then the four rates (m/s).
pub const INPUTS: [&str; 8] = [
    "height_fl",
    "height_fr",
    "height_rl",
    "height_rr",
    "rate_fl",
    "rate_fr",
    "rate_rl",
    "rate_rr",
];

/// One channel's source: the FMU's output name, or the name with a transformation.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum OutputSpec {
    /// The FMU's output, taken as it is.
    Name(String),
    /// The FMU's output with `channel = scale · value + offset`, and with `deviation = true`
    /// its own value at t = 0 subtracted first.
    Full(OutputMap),
}

/// The table form of [`OutputSpec`].
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputMap {
    /// The FMU's output variable.
    pub name: String,
    /// Factor to twincar's unit (an output in degrees: π/180); default 1.
    #[serde(default = "one")]
    pub scale: f64,
    /// Added after scaling, in twincar's unit; default 0.
    #[serde(default)]
    pub offset: f64,
    /// Subtract the output's value at t = 0 (before scaling), so that an FMU reporting absolute
    /// values is judged as a deviation from its start.
    #[serde(default)]
    pub deviation: bool,
}

fn one() -> f64 {
    1.0
}

impl OutputSpec {
    /// The table form, the name alone meaning scale 1, offset 0, no deviation.
    pub fn map(&self) -> OutputMap {
        match self {
            OutputSpec::Name(name) => OutputMap {
                name: name.clone(),
                scale: 1.0,
                offset: 0.0,
                deviation: false,
            },
            OutputSpec::Full(m) => m.clone(),
        }
    }
}

/// The transformation of one channel as the run applies it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputPlan {
    /// The FMU's variable (for messages).
    pub name: String,
    /// Its value reference.
    pub vr: u32,
    /// See [`OutputMap`].
    pub scale: f64,
    /// See [`OutputMap`].
    pub offset: f64,
    /// See [`OutputMap`].
    pub deviation: bool,
}

impl OutputPlan {
    /// The channel's value from the FMU's `value`, `first` its value at t = 0.
    pub fn apply(&self, value: f64, first: f64) -> f64 {
        let v = if self.deviation { value - first } else { value };
        self.scale * v + self.offset
    }
}

/// Everything a run needs, resolved: what the FMU worker receives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The `.fmu` file, absolute.
    pub fmu: PathBuf,
    /// The interface run.
    pub kind: Kind,
    /// (index into [`INPUTS`], value reference) of each mapped input.
    pub inputs: Vec<(usize, u32)>,
    /// (height index 0..4, value reference) of each height's first derivative the FMU takes
    /// (Co-Simulation first-order hold); empty when the inputs are held over a step.
    pub derivatives: Vec<(usize, u32)>,
    /// The 18 channels, in [`channels::NAMES`] order.
    pub outputs: Vec<OutputPlan>,
    /// (value reference, value) of each parameter set from the vehicle.
    pub parameters: Vec<(u32, f64)>,
}

/// The interface to run: the one asked for, else Co-Simulation if offered, else Model Exchange.
pub fn interface(
    file: &std::path::Path,
    d: &Description,
    asked: Option<Kind>,
) -> Result<Kind, FmiError> {
    let offered: Vec<Kind> = d.interfaces.iter().map(|i| i.kind).collect();
    match asked {
        Some(k) if offered.contains(&k) => Ok(k),
        Some(k) => Err(FmiError::NoInterface {
            file: file.to_path_buf(),
            asked: k.key(),
            offered: offered
                .iter()
                .map(|k| k.key())
                .collect::<Vec<_>>()
                .join(", "),
        }),
        None => Ok(if offered.contains(&Kind::Cs) {
            Kind::Cs
        } else {
            Kind::Me
        }),
    }
}

/// The FMU's variable `name` of one of `causalities`, or the error listing those it has, nearest
/// to `name` first.
fn find<'a>(
    d: &'a Description,
    key: String,
    name: &str,
    causalities: &[&str],
) -> Result<&'a Variable, FmiError> {
    let wanted = causalities.join(" or ");
    match d.variable(name) {
        Some(v) if causalities.contains(&v.causality.as_str()) && v.is_real() => Ok(v),
        Some(v) => Err(FmiError::Mapping {
            key,
            rule: format!(
                "`{name}` is a {} {} variable of the FMU, not a real {wanted}",
                v.causality, v.type_name
            ),
        }),
        None => {
            let mut names: Vec<&str> = d
                .variables
                .iter()
                .filter(|v| causalities.contains(&v.causality.as_str()))
                .map(|v| v.name.as_str())
                .collect();
            names.sort_by_key(|n| edit_distance(n, name));
            Err(FmiError::Mapping {
                key,
                rule: format!(
                    "the FMU has no {wanted} `{name}`; its {wanted}s are {} (nearest first)",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
            })
        }
    }
}

/// Resolves the tables against the description. `parameters` carries each vehicle key's value
/// already read from the vehicle (key, FMU name, value).
pub fn resolve(
    file: PathBuf,
    d: &Description,
    kind: Kind,
    inputs: &BTreeMap<String, String>,
    outputs: &BTreeMap<String, OutputSpec>,
    parameters: &[(String, String, f64)],
) -> Result<Plan, FmiError> {
    let mut plan_inputs = Vec::new();
    let mut derivatives = Vec::new();
    for (key, name) in inputs {
        let i = INPUTS
            .iter()
            .position(|k| k == key)
            .expect("checked by the settings");
        let v = find(d, format!("inputs.{key}"), name, &["input"])?;
        plan_inputs.push((i, v.value_reference));
        if kind != Kind::Cs || i >= 4 {
            continue;
        }
        // The first-order hold, where the FMU takes the height's derivative.
        if let Some(der) = d.input_derivative(v.value_reference) {
            derivatives.push((i, der));
        }
    }
    let mut plan_outputs = Vec::new();
    for channel in channels::NAMES {
        let spec = outputs.get(channel).expect("checked by the settings").map();
        let v = find(d, format!("outputs.{channel}"), &spec.name, &["output"])?;
        plan_outputs.push(OutputPlan {
            name: spec.name,
            vr: v.value_reference,
            scale: spec.scale,
            offset: spec.offset,
            deviation: spec.deviation,
        });
    }
    let mut plan_parameters = Vec::new();
    for (key, name, value) in parameters {
        let v = find(
            d,
            format!("parameters.{key}"),
            name,
            &["parameter", "calculatedParameter"],
        )?;
        if v.causality != "parameter" || v.variability == "constant" {
            return Err(FmiError::Mapping {
                key: format!("parameters.{key}"),
                rule: format!("`{name}` is {} and cannot be set", v.variability),
            });
        }
        plan_parameters.push((v.value_reference, *value));
    }
    Ok(Plan {
        fmu: file,
        kind,
        inputs: plan_inputs,
        derivatives,
        outputs: plan_outputs,
        parameters: plan_parameters,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviation_subtracts_the_start_before_scale_and_offset() {
        let p = OutputPlan {
            name: "x".into(),
            vr: 0,
            scale: 2.0,
            offset: 0.5,
            deviation: true,
        };
        // (3 − 1)·2 + 0.5
        assert_eq!(p.apply(3.0, 1.0), 4.5);
        let held = OutputPlan {
            deviation: false,
            ..p
        };
        assert_eq!(held.apply(3.0, 1.0), 6.5);
    }
}
