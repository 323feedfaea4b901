//! The model description (`modelDescription.xml`) of an exported FMU, FMI 2.0 or 3.0: the
//! variables of [`super::variables`] with the vehicle file's values as start values, Model
//! Exchange and Co-Simulation, and the model structure (which state and input each output and
//! state derivative depends on).

use super::variables::Variable;
use super::{parameters, Fmi, Parameter, MODEL_IDENTIFIER};
use crate::channels::N_CHANNELS;
use crate::engine::analytic::LINEARISATION;
use crate::linear::{LinearSystem, OutputMap};
use crate::model::NX;
use crate::vehicle::{fields, Vehicle};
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
    all.extend((0..NX).map(Variable::State));
    all.extend((0..NX).map(Variable::Derivative));
    all
}

/// Which knowns each output (by channel) and each state derivative depends on: the nonzero
/// entries of the `linear` kernel's matrices (the output map's S, H, R; the system's A, B_h,
/// B_r), read off a generic car, `vehicle` with every parameter moved to a value of its own.
/// A dependency must hold for any parameters the importer may set, and a parameter of the file
/// can be zero (the sedan's tyre damping, a car without anti-roll bars) or balanced (equal left
/// and right springs cancel heave's pull on roll), which would hide an entry that another
/// car has; distinct values for every parameter leave only the structural zeros. A road rate's
/// term reads `der(height_*)` until `rate_*` is set ([`super::Car`]), so in FMI 3.0 (where
/// those are variables) a dependency on the rate is one on the height's derivative too.
fn dependencies(vehicle: &Vehicle, fmi: Fmi) -> (Vec<Vec<Variable>>, Vec<Vec<Variable>>) {
    let mut generic = vehicle.clone();
    for (j, p) in parameters(vehicle).iter().enumerate() {
        // The fractional parts of multiples of the golden ratio: distinct, none zero.
        let theta = ((j + 1) as f64 * 0.618_033_988_749_895).fract();
        for v in fields::values_mut(&mut generic, &p.key).expect("a vehicle key") {
            *v = p.start * (1.0 + 0.5 * theta) + theta;
        }
    }
    let system = LinearSystem::new(&generic);
    let map = OutputMap::new(&system, &system.static_state([0.0; 4]));
    let rate_terms = |i: usize| {
        let mut v = vec![Variable::Rate(i)];
        if fmi == Fmi::Three {
            v.push(Variable::Slope(i));
        }
        v
    };
    let outputs = (0..N_CHANNELS)
        .map(|c| {
            let at = |x: [f64; NX], d: [f64; 4], r: [f64; 4]| map.channel(c, &x, &d, &r);
            let zero = at([0.0; NX], [0.0; 4], [0.0; 4]);
            let mut on: Vec<Variable> = (0..NX)
                .filter(|k| at(unit(*k), [0.0; 4], [0.0; 4]) != zero)
                .map(Variable::State)
                .collect();
            on.extend(
                (0..4)
                    .filter(|i| at([0.0; NX], unit(*i), [0.0; 4]) != zero)
                    .map(Variable::Height),
            );
            for i in (0..4).filter(|i| at([0.0; NX], [0.0; 4], unit(*i)) != zero) {
                on.extend(rate_terms(i));
            }
            on
        })
        .collect();
    let ss = &system.state_space;
    let derivatives = (0..NX)
        .map(|j| {
            let mut on: Vec<Variable> = (0..NX)
                .filter(|k| ss.a[(j, *k)] != 0.0)
                .map(Variable::State)
                .collect();
            on.extend(
                (0..4)
                    .filter(|i| ss.b_height[(j, *i)] != 0.0)
                    .map(Variable::Height),
            );
            for i in (0..4).filter(|i| ss.b_rate[(j, *i)] != 0.0) {
                on.extend(rate_terms(i));
            }
            on
        })
        .collect();
    (outputs, derivatives)
}

/// The unit vector along `k`.
fn unit<const N: usize>(k: usize) -> [f64; N] {
    std::array::from_fn(|m| f64::from(m == k))
}

/// What the model is, for the description attribute: the build, the file and, for a car with
/// nonlinear parts, that this is its linearisation.
fn what(vehicle: &Vehicle, source: &str) -> String {
    let mut text = format!(
        "twincar's analytic 7-DOF linear model of {} ({source}). Co-Simulation: exact for any \
         communication step; first-order hold of the road heights given their derivatives, held \
         otherwise. Model Exchange: the 14 states are the deviations from static equilibrium of \
         heave, roll, pitch, the wheels' heaves and their rates. Both: the road's rates for the \
         tyre damping as given, else the heights' derivatives (zero unless set)",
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
            r#"  <ModelExchange modelIdentifier="{MODEL_IDENTIFIER}" completedIntegratorStepNotNeeded="true" canNotUseMemoryManagementFunctions="true"/>"#
        ),
        Fmi::Three => format!(
            r#"  <ModelExchange modelIdentifier="{MODEL_IDENTIFIER}" needsCompletedIntegratorStep="false"/>"#
        ),
    });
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
        line(variable(*v, fmi, &parameters, &vars));
    }
    line("  </ModelVariables>".to_string());
    line("  <ModelStructure>".to_string());
    let (outputs, derivatives) = dependencies(vehicle, fmi);
    let unknowns: Vec<(Variable, &Vec<Variable>)> = (0..N_CHANNELS)
        .map(|c| (Variable::Output(c), &outputs[c]))
        .chain((0..NX).map(|j| (Variable::Derivative(j), &derivatives[j])))
        .collect();
    // The initial unknowns: the outputs, the states (calculated: the car starts at rest) and
    // their derivatives; their dependencies at initialisation are left to the default (all
    // the knowns), the parameters included, which the static equilibrium reads.
    let initial: Vec<Variable> = (0..N_CHANNELS)
        .map(Variable::Output)
        .chain((0..NX).map(Variable::State))
        .chain((0..NX).map(Variable::Derivative))
        .collect();
    let reference = |v: &Variable| reference(*v, fmi, &vars);
    let list = |on: &[Variable]| {
        let mut refs: Vec<u32> = on.iter().map(reference).collect();
        refs.sort_unstable();
        let refs: Vec<String> = refs.iter().map(u32::to_string).collect();
        refs.join(" ")
    };
    match fmi {
        Fmi::Two => {
            for (section, kind) in [("Outputs", true), ("Derivatives", false)] {
                line(format!("    <{section}>"));
                for (v, on) in unknowns
                    .iter()
                    .filter(|(v, _)| matches!(v, Variable::Output(_)) == kind)
                {
                    line(format!(
                        r#"      <Unknown index="{}" dependencies="{}"/>"#,
                        reference(v),
                        list(on)
                    ));
                }
                line(format!("    </{section}>"));
            }
            line("    <InitialUnknowns>".to_string());
            for v in &initial {
                line(format!(r#"      <Unknown index="{}"/>"#, reference(v)));
            }
            line("    </InitialUnknowns>".to_string());
        }
        Fmi::Three => {
            for (v, on) in &unknowns {
                let element = match v {
                    Variable::Output(_) => "Output",
                    _ => "ContinuousStateDerivative",
                };
                line(format!(
                    r#"    <{element} valueReference="{}" dependencies="{}"/>"#,
                    reference(v),
                    list(on)
                ));
            }
            for v in &initial {
                line(format!(
                    r#"    <InitialUnknown valueReference="{}"/>"#,
                    reference(v)
                ));
            }
        }
    }
    line("  </ModelStructure>".to_string());
    line("</fmiModelDescription>".to_string());
    x
}

/// How the model structure and the `derivative` attribute refer to a variable: FMI 2.0 by its
/// index in the list (from 1), FMI 3.0 by its value reference.
fn reference(v: Variable, fmi: Fmi, vars: &[Variable]) -> u32 {
    match fmi {
        Fmi::Two => {
            vars.iter()
                .position(|w| *w == v)
                .expect("a listed variable") as u32
                + 1
        }
        Fmi::Three => v.vr(),
    }
}

/// One variable's element.
fn variable(v: Variable, fmi: Fmi, parameters: &[Parameter], vars: &[Variable]) -> String {
    let (causality, variability, start, derivative) = match v {
        Variable::Time => ("independent", "continuous", None, None),
        Variable::Parameter(i) => ("parameter", "fixed", Some(parameters[i].start), None),
        Variable::Height(_) | Variable::Rate(_) => ("input", "continuous", Some(0.0), None),
        Variable::Slope(i) => ("input", "continuous", Some(0.0), Some(Variable::Height(i))),
        Variable::Output(_) => ("output", "continuous", None, None),
        // Local and calculated (the default for a local): the car starts at rest.
        Variable::State(_) => ("local", "continuous", None, None),
        Variable::Derivative(j) => ("local", "continuous", None, Some(Variable::State(j))),
    };
    let derivative = derivative.map(|d| reference(d, fmi, vars));
    let name = escape(&v.name(parameters));
    let unit = escape(&v.unit(parameters));
    // `{:?}` prints an f64 so that it reads back to the same number.
    let start = start
        .map(|s| format!(r#" start="{s:?}""#))
        .unwrap_or_default();
    let derivative = derivative
        .map(|d| format!(r#" derivative="{d}""#))
        .unwrap_or_default();
    match fmi {
        Fmi::Two => format!(
            r#"    <ScalarVariable name="{name}" valueReference="{}" causality="{causality}" variability="{variability}"><Real unit="{unit}"{start}{derivative}/></ScalarVariable>"#,
            v.vr()
        ),
        Fmi::Three => format!(
            r#"    <Float64 name="{name}" valueReference="{}" causality="{causality}" variability="{variability}" unit="{unit}"{start}{derivative}/>"#,
            v.vr()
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
