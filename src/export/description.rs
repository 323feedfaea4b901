//! The model description (`modelDescription.xml`) of an exported FMU, FMI 2.0 or 3.0: the
//! variables of [`super::variables`] with the vehicle file's values as start values.

use super::variables::Variable;
use super::{parameters, Fmi, Parameter, MODEL_IDENTIFIER};
use crate::channels::N_CHANNELS;
use crate::engine::analytic::LINEARISATION;
use crate::vehicle::Vehicle;
use std::fmt::Write;

/// The variables in the order the description lists them: time, parameters, inputs, outputs.
fn variables(fmi: Fmi, parameters: &[Parameter]) -> Vec<Variable> {
    let mut all = vec![Variable::Time];
    all.extend((0..parameters.len()).map(Variable::Parameter));
    all.extend((0..4).map(Variable::Height));
    if fmi == Fmi::Three {
        // FMI 3.0 has no call for input derivatives: they are inputs of their own.
        all.extend((0..4).map(Variable::Slope));
    }
    all.extend((0..4).map(Variable::Rate));
    all.extend((0..N_CHANNELS).map(Variable::Output));
    all
}

/// What the model is, for the description attribute: the build, the file and, for a car with
/// nonlinear parts, that this is its linearisation.
fn what(vehicle: &Vehicle, source: &str) -> String {
    let mut text = format!(
        "twincar's analytic 7-DOF linear model of {} ({source}), exact for any communication \
         step; first-order hold of the road heights given their derivatives, held otherwise; the \
         road's rates for the tyre damping as given, else the slope of the held line",
        vehicle.name
    );
    if !vehicle.is_linear() {
        write!(
            text,
            "; the car has nonlinear parts and this is its linearisation, {LINEARISATION}"
        )
        .expect("a String takes any text");
    }
    text
}

/// The model description of `vehicle` (read from the file named `source`) for `fmi`.
pub(super) fn write(vehicle: &Vehicle, source: &str, token: &str, fmi: Fmi) -> String {
    let parameters = parameters(vehicle);
    let vars = variables(fmi, &parameters);
    let mut units: Vec<String> = vars.iter().map(|v| v.unit(&parameters)).collect();
    units.sort();
    units.dedup();
    let mut x = String::new();
    let mut line = |s: String| {
        x.push_str(&s);
        x.push('\n');
    };
    line(r#"<?xml version="1.0" encoding="UTF-8"?>"#.to_string());
    let (version, token_key) = match fmi {
        Fmi::Two => ("2.0", "guid"),
        Fmi::Three => ("3.0", "instantiationToken"),
    };
    line(format!(
        r#"<fmiModelDescription fmiVersion="{version}" modelName="{}" {token_key}="{token}" description="{}" generationTool="twincar {}" variableNamingConvention="structured"{}>"#,
        escape(&vehicle.name),
        escape(&what(vehicle, source)),
        env!("CARGO_PKG_VERSION"),
        if fmi == Fmi::Two {
            r#" numberOfEventIndicators="0""#
        } else {
            ""
        },
    ));
    line(match fmi {
        Fmi::Two => format!(
            r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canNotUseMemoryManagementFunctions="true"/>"#
        ),
        Fmi::Three => format!(
            r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" recommendedIntermediateInputSmoothness="1"/>"#
        ),
    });
    line("  <UnitDefinitions>".to_string());
    for u in &units {
        line(format!(r#"    <Unit name="{}"/>"#, escape(u)));
    }
    line("  </UnitDefinitions>".to_string());
    line(r#"  <DefaultExperiment startTime="0" stepSize="0.001"/>"#.to_string());
    line("  <ModelVariables>".to_string());
    for v in &vars {
        line(variable(*v, fmi, &parameters));
    }
    line("  </ModelVariables>".to_string());
    line("  <ModelStructure>".to_string());
    let outputs: Vec<(usize, &Variable)> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v, Variable::Output(_)))
        .collect();
    match fmi {
        Fmi::Two => {
            // Indices count the variables from 1.
            for section in ["Outputs", "InitialUnknowns"] {
                line(format!("    <{section}>"));
                for (i, _) in &outputs {
                    line(format!(r#"      <Unknown index="{}"/>"#, i + 1));
                }
                line(format!("    </{section}>"));
            }
        }
        Fmi::Three => {
            for element in ["Output", "InitialUnknown"] {
                for (_, v) in &outputs {
                    line(format!(r#"    <{element} valueReference="{}"/>"#, v.vr()));
                }
            }
        }
    }
    line("  </ModelStructure>".to_string());
    line("</fmiModelDescription>".to_string());
    x
}

/// One variable's element.
fn variable(v: Variable, fmi: Fmi, parameters: &[Parameter]) -> String {
    let (causality, variability, start, derivative) = match v {
        Variable::Time => ("independent", "continuous", None, None),
        Variable::Parameter(i) => ("parameter", "fixed", Some(parameters[i].start), None),
        Variable::Height(_) | Variable::Rate(_) => ("input", "continuous", Some(0.0), None),
        Variable::Slope(i) => (
            "input",
            "continuous",
            Some(0.0),
            Some(Variable::Height(i).vr()),
        ),
        Variable::Output(_) => ("output", "continuous", None, None),
    };
    let name = escape(&v.name(parameters));
    let unit = escape(&v.unit(parameters));
    // `{:?}` prints an f64 so that it reads back to the same number.
    let start = start
        .map(|s| format!(r#" start="{s:?}""#))
        .unwrap_or_default();
    match fmi {
        Fmi::Two => format!(
            r#"    <ScalarVariable name="{name}" valueReference="{}" causality="{causality}" variability="{variability}"><Real unit="{unit}"{start}/></ScalarVariable>"#,
            v.vr()
        ),
        Fmi::Three => format!(
            r#"    <Float64 name="{name}" valueReference="{}" causality="{causality}" variability="{variability}" unit="{unit}"{start}{}/>"#,
            v.vr(),
            derivative
                .map(|d| format!(r#" derivative="{d}""#))
                .unwrap_or_default()
        ),
    }
}

/// Text as an XML attribute value.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
