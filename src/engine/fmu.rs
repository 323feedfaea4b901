//! A build that is an FMU (FMI 2.0 or 3.0, Co-Simulation or Model Exchange): a car deployed
//! from Simulink, a Modelica tool or in-house code, verified as it is. Each `[fmu.NAME]` table
//! of a scenario is the build `NAME` (docs/fmi.md):
//!
//! ```toml
//! [fmu.car7]
//! path = "fmu/car7-fmi2.fmu"          # relative to the scenario file
//! instance = "cs"                     # or "me"; default Co-Simulation when offered
//! [fmu.car7.inputs]                   # twincar's wheel inputs → the FMU's inputs
//! height_fl = "road_fl"               # … height_rr, and optionally rate_fl … rate_rr
//! [fmu.car7.outputs]                  # every channel → the FMU's output
//! heave = { name = "body.z", deviation = true }
//! roll = { name = "body.roll_deg", scale = 0.017453292519943295 }
//! [fmu.car7.parameters]               # vehicle keys → the FMU's parameters
//! "body.mass" = "m_body"
//! ```
//!
//! An FMU is native code from wherever the scenario came from, so it is run under the rules of
//! an external command (`external.rs`): only with the user's consent (`external::consent`), and
//! in a process of its own — twincar re-executes itself as `twincar fmu worker PLAN` under the
//! external contract, in its own process group with the timeout and bounded reads, so a crash,
//! an endless step or a NaN is this build's failure and twincar carries on. Everything that can
//! be checked without running the FMU's code (the archive, its description, the mapping's names,
//! the platform's binary) is checked here first.

use super::external::{External, ExternalSettings};
use super::registry::{self, BuildSettings, Entry, Overrides, Table};
use super::{BuildError, Engine};
use crate::channels::{self, Traces};
use crate::fmi::description::{Kind, Unpacked};
use crate::fmi::mapping::{self, OutputSpec, Plan, INPUTS};
use crate::road::WheelInputs;
use crate::vehicle::{fields, Vehicle};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Settings of an FMU build: a `[fmu.NAME]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSettings {
    /// The `.fmu` file, relative to the scenario file's folder.
    pub path: PathBuf,
    /// The interface to run, `cs` or `me`; default Co-Simulation when the FMU offers it.
    pub instance: Option<Instance>,
    /// twincar's wheel inputs (`height_fl` … `height_rr`, `rate_fl` … `rate_rr`) → the FMU's
    /// input names; the four heights are required.
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// Every one of the 18 channels → the FMU's output, with an optional scale, offset and
    /// deviation.
    #[serde(default)]
    pub outputs: BTreeMap<String, OutputSpec>,
    /// Vehicle-file keys (`body.mass`, `front.spring_stiffness`, `corners.front_left.damping`)
    /// → the FMU's parameter names; the FMU's own start values stand for the rest.
    #[serde(default)]
    pub parameters: BTreeMap<String, String>,
    /// Seconds before the FMU's worker is killed and the build fails; default as for an
    /// external command.
    pub timeout: Option<f64>,
}

/// The `instance` key's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Instance {
    /// Co-Simulation.
    Cs,
    /// Model Exchange.
    Me,
}

impl Instance {
    fn kind(self) -> Kind {
        match self {
            Instance::Cs => Kind::Cs,
            Instance::Me => Kind::Me,
        }
    }
}

/// The kind's registration: each `[fmu.NAME]` table of a scenario is the build `NAME`.
pub(crate) const ENTRY: Entry = Entry {
    name: "fmu",
    table: Table::Named,
    settings: registry::read::<FmuSettings>,
    linear: false,
};

impl FmuSettings {
    /// The external-command settings the worker runs under (its timeout's rule is theirs).
    fn worker(&self, command: Vec<String>) -> ExternalSettings {
        ExternalSettings {
            command,
            timeout: self.timeout,
            env: Vec::new(),
            step: None,
            keep_work: None,
        }
    }
}

impl BuildSettings for FmuSettings {
    fn check(&self) -> Result<(), (&'static str, String)> {
        if self.path.as_os_str().is_empty() {
            return Err(("path", "must name the .fmu file".into()));
        }
        if let Some(k) = self.inputs.keys().find(|k| !INPUTS.contains(&k.as_str())) {
            return Err((
                "inputs",
                format!(
                    "`{k}` is not a twincar input: they are {}",
                    INPUTS.join(", ")
                ),
            ));
        }
        let heights: Vec<&str> = INPUTS[..4]
            .iter()
            .copied()
            .filter(|h| !self.inputs.contains_key(*h))
            .collect();
        if !heights.is_empty() {
            return Err((
                "inputs",
                format!("must map every road height; missing {}", heights.join(", ")),
            ));
        }
        if let Some(k) = self
            .outputs
            .keys()
            .find(|k| channels::index_of(k).is_none())
        {
            return Err((
                "outputs",
                format!(
                    "`{k}` is not a channel: they are {}",
                    channels::NAMES.join(", ")
                ),
            ));
        }
        let missing: Vec<&str> = channels::NAMES
            .into_iter()
            .filter(|c| !self.outputs.contains_key(*c))
            .collect();
        if !missing.is_empty() {
            return Err((
                "outputs",
                format!("must map every channel; missing {}", missing.join(", ")),
            ));
        }
        for spec in self.outputs.values() {
            let m = spec.map();
            if !(m.scale.is_finite() && m.scale != 0.0 && m.offset.is_finite()) {
                return Err((
                    "outputs",
                    format!(
                        "`{}`: scale must be finite and non-zero and offset finite, got {} and {}",
                        m.name, m.scale, m.offset
                    ),
                ));
            }
        }
        if let Some(Err(e)) = self
            .parameters
            .keys()
            .map(|k| fields::resolve(k))
            .find(Result::is_err)
        {
            return Err(("parameters", e.to_string()));
        }
        self.worker(vec!["twincar".into()])
            .check()
            .map_err(|(key, rule)| (key, rule))
    }

    fn engine(&self, name: &str, dir: &Path, _: &Overrides) -> Result<Box<dyn Engine>, BuildError> {
        Ok(Box::new(Fmu {
            name: name.to_string(),
            settings: self.clone(),
            dir: dir.to_path_buf(),
        }))
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "path": self.path,
            "instance": self.instance.map(|i| i.kind().key()),
            "inputs": self.inputs,
            "outputs": self.outputs.iter().map(|(k, v)| (k.clone(), serde_json::to_value(v.map()).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
            "parameters": self.parameters,
            "timeout_s": self.timeout,
        })
    }

    fn foreign_code(&self) -> Option<Vec<String>> {
        Some(vec![format!("FMU {}", self.path.display())])
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(self.clone())
    }
}

/// An FMU build: its settings and the folder its path is relative to.
#[derive(Debug, Clone)]
pub struct Fmu {
    name: String,
    settings: FmuSettings,
    dir: PathBuf,
}

impl Fmu {
    /// The build `name` running `settings` (checked), its path relative to `dir`: for a caller
    /// outside a scenario (`toml::from_str::<FmuSettings>` reads the table).
    pub fn new(name: &str, settings: FmuSettings, dir: &Path) -> Result<Fmu, BuildError> {
        let fmu = Fmu {
            name: name.to_string(),
            settings,
            dir: dir.to_path_buf(),
        };
        BuildSettings::check(&fmu.settings)
            .map_err(|(key, rule)| fmu.fail(format!("key `{key}`: {rule}")))?;
        Ok(fmu)
    }

    /// Runs the FMU in this process, without the worker's containment: for a caller running an
    /// FMU it built itself (a test), where a crash in the FMU may end the caller.
    /// [`Engine::run`] is the contained form.
    pub fn run_in_process(
        &self,
        vehicle: &Vehicle,
        inputs: &WheelInputs,
    ) -> Result<Traces, BuildError> {
        let plan = self.plan(vehicle)?;
        crate::fmi::run::run_plan(&plan, inputs).map_err(|e| self.fail(e))
    }

    fn fail(&self, message: impl std::fmt::Display) -> BuildError {
        BuildError::Failed {
            build: self.name.clone(),
            message: message.to_string(),
        }
    }

    /// The FMU file, the mapping checked against it and the vehicle's parameter values: what
    /// the worker runs.
    pub fn plan(&self, vehicle: &Vehicle) -> Result<Plan, BuildError> {
        let file = self.dir.join(&self.settings.path);
        let file = std::fs::canonicalize(&file).unwrap_or(file);
        let fmu = Unpacked::open(&file).map_err(|e| self.fail(e))?;
        let d = &fmu.description;
        let kind = mapping::interface(&file, d, self.settings.instance.map(Instance::kind))
            .map_err(|e| self.fail(e))?;
        fmu.library(d.interface(kind).expect("offered"))
            .map_err(|e| self.fail(e))?;
        let mut parameters = Vec::new();
        for (key, name) in &self.settings.parameters {
            let mut v = vehicle.clone();
            let values: Vec<f64> = fields::values_mut(&mut v, key)
                .map_err(|e| self.fail(format!("key `parameters.{key}`: {e}")))?
                .into_iter()
                .map(|x| *x)
                .collect();
            if values.iter().any(|x| *x != values[0]) {
                return Err(self.fail(format!(
                    "key `parameters.{key}`: the vehicle's corners differ ({values:?}); map each \
                     corner's key (`corners.<corner>.…`) to a parameter of its own"
                )));
            }
            parameters.push((key.clone(), name.clone(), values[0]));
        }
        mapping::resolve(
            file.clone(),
            d,
            kind,
            &self.settings.inputs,
            &self.settings.outputs,
            &parameters,
        )
        .map_err(|e| self.fail(format!("{}: {e}", file.display())))
    }
}

impl Engine for Fmu {
    fn name(&self) -> &str {
        &self.name
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let plan = self.plan(vehicle)?;
        let mut file = tempfile::Builder::new()
            .prefix("twincar-fmu-plan-")
            .suffix(".json")
            .tempfile()
            .map_err(|e| self.fail(format!("cannot write the worker's plan: {e}")))?;
        serde_json::to_writer(&mut file, &plan)
            .map_err(|e| self.fail(format!("cannot write the worker's plan: {e}")))?;
        let exe = std::env::current_exe()
            .map_err(|e| self.fail(format!("cannot find twincar's own program: {e}")))?;
        let command = vec![
            exe.display().to_string(),
            "fmu".into(),
            "worker".into(),
            file.path().display().to_string(),
        ];
        let shown = format!("`{}`", command.join(" "));
        let worker = External::new(&self.name, self.settings.worker(command), &self.dir);
        worker.run(vehicle, inputs).map_err(|e| match e {
            // The worker's command line is twincar's business: name the FMU instead.
            BuildError::Failed { build, message } => BuildError::Failed {
                build,
                message: message.replace(&shown, &format!("the FMU {}", plan.fmu.display())),
            },
            other => other,
        })
    }
}
