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
//! A table with `export = 2` (or 3) and no `path` is the FMU `twincar export fmu --fmi 2` writes
//! for the car the build is given: the FMU twincar deploys, verified through the whole import
//! path (archive, model description, mapping, worker process). Its names are twincar's own, so
//! it takes no mapping tables.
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
use crate::export;
use crate::fmi::description::{Archive, Kind};
use crate::fmi::mapping::{self, OutputSpec, Plan, INPUTS};
use crate::road::WheelInputs;
use crate::vehicle::{fields, Vehicle};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Settings of an FMU build: a `[fmu.NAME]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSettings {
    /// The `.fmu` file, relative to the scenario file's folder; none with [`Self::export`].
    pub path: Option<PathBuf>,
    /// Instead of a file: the FMU twincar exports (FMI 2 or 3) for the car the build runs.
    pub export: Option<u8>,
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
    /// The FMI version of the exported FMU this build runs, if it is one.
    fn exported(&self) -> Option<export::Fmi> {
        match self.export {
            Some(2) => Some(export::Fmi::Two),
            Some(3) => Some(export::Fmi::Three),
            _ => None,
        }
    }

    /// The mapping tables: the scenario's, or for the exported FMU twincar's own names, every
    /// input (the rates too, so that the tyre damping reads the road's own rate, as the
    /// analytic build does) and every channel.
    fn tables(&self) -> (BTreeMap<String, String>, BTreeMap<String, OutputSpec>) {
        if self.export.is_none() {
            return (self.inputs.clone(), self.outputs.clone());
        }
        let inputs = INPUTS.iter().map(|k| (k.to_string(), k.to_string()));
        let outputs = channels::NAMES
            .iter()
            .map(|c| (c.to_string(), OutputSpec::Name(c.to_string())));
        (inputs.collect(), outputs.collect())
    }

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
        match (&self.path, self.export) {
            (Some(_), Some(_)) => {
                return Err((
                    "export",
                    "names the FMU twincar exports, so the table takes no `path`".into(),
                ))
            }
            (None, None) => return Err((
                "path",
                "must name the .fmu file (or ask for twincar's own FMU with `export = 2` or `3`)"
                    .into(),
            )),
            (Some(p), None) if p.as_os_str().is_empty() => {
                return Err(("path", "must name the .fmu file".into()));
            }
            (None, Some(v)) if self.exported().is_none() => {
                return Err((
                    "export",
                    format!("must be 2 or 3 (the FMI version), got {v}"),
                ));
            }
            (None, Some(_)) => {
                let tables = [
                    ("inputs", self.inputs.is_empty()),
                    ("outputs", self.outputs.is_empty()),
                    ("parameters", self.parameters.is_empty()),
                ];
                if let Some((key, _)) = tables.iter().find(|(_, empty)| !empty) {
                    return Err((
                        key,
                        "the exported FMU's names are twincar's own and its parameters the \
                         car's, so `export` takes no mapping tables"
                            .into(),
                    ));
                }
                return self.worker(vec!["twincar".into()]).check();
            }
            (Some(_), None) => {}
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
            "export": self.export,
            "instance": self.instance.map(|i| i.kind().key()),
            "inputs": self.inputs,
            "outputs": self.outputs.iter().map(|(k, v)| (k.clone(), serde_json::to_value(v.map()).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
            "parameters": self.parameters,
            "timeout_s": self.timeout,
        })
    }

    /// The exported FMU runs twincar's analytic car (its damper curves' slopes at rest, its
    /// parts linear): against it a car with parts is a linearisation check, as against the
    /// analytic build.
    fn linear(&self) -> bool {
        self.export.is_some()
    }

    /// The exported FMU is none: its binary is this twincar's own library, built from the
    /// same source, and the car it runs is data the other builds read too.
    fn foreign_code(&self) -> Option<Vec<String>> {
        let path = self.path.as_ref()?;
        Some(vec![format!("FMU {}", path.display())])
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
        let (_folder, file) = self.file(vehicle)?;
        let plan = self.plan(&file, vehicle)?;
        crate::fmi::run::run_plan(&plan, inputs).map_err(|e| self.fail(e))
    }

    /// The FMU file to run and the temporary folder it lives in for an exported FMU: `vehicle`
    /// written as a vehicle file there (the form external builds receive) and exported from it
    /// as `twincar export fmu` writes it, stored rather than deflated
    /// ([`export::write_private_fmu`]).
    fn file(&self, vehicle: &Vehicle) -> Result<(Option<tempfile::TempDir>, PathBuf), BuildError> {
        let Some(fmi) = self.settings.exported() else {
            let path = self
                .settings
                .path
                .as_ref()
                .expect("checked: path or export");
            let file = self.dir.join(path);
            return Ok((None, std::fs::canonicalize(&file).unwrap_or(file)));
        };
        let cannot = |e: &dyn std::fmt::Display| self.fail(format!("cannot export the FMU: {e}"));
        let folder = tempfile::Builder::new()
            .prefix("twincar-fmu-export-")
            .tempdir()
            .map_err(|e| cannot(&e))?;
        let car = folder.path().join(export::VEHICLE_RESOURCE);
        std::fs::write(&car, vehicle.to_toml()).map_err(|e| cannot(&e))?;
        let file = folder.path().join(format!("{}.fmu", self.name));
        let exe = std::env::current_exe().map_err(|e| cannot(&e))?;
        export::write_private_fmu(&car, &file, fmi, &export::library_for(&exe))
            .map_err(|e| cannot(&e))?;
        Ok((Some(folder), file))
    }

    fn fail(&self, message: impl std::fmt::Display) -> BuildError {
        BuildError::Failed {
            build: self.name.clone(),
            message: message.to_string(),
        }
    }

    /// The FMU file, the mapping checked against it and the vehicle's parameter values: what
    /// the worker runs.
    fn plan(&self, file: &Path, vehicle: &Vehicle) -> Result<Plan, BuildError> {
        // Read in place: the worker unpacks the archive, once.
        let fmu = Archive::open(file).map_err(|e| self.fail(e))?;
        let d = &fmu.description;
        let kind = mapping::interface(file, d, self.settings.instance.map(Instance::kind))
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
        let (inputs, outputs) = self.settings.tables();
        mapping::resolve(file.to_path_buf(), d, kind, &inputs, &outputs, &parameters)
            .map_err(|e| self.fail(format!("{}: {e}", file.display())))
    }
}

impl Engine for Fmu {
    fn name(&self) -> &str {
        &self.name
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let (_folder, file) = self.file(vehicle)?;
        let plan = self.plan(&file, vehicle)?;
        let mut file = tempfile::Builder::new()
            .prefix("twincar-fmu-plan-")
            .suffix(".json")
            .tempfile()
            .map_err(|e| self.fail(format!("cannot write the worker's plan: {e}")))?;
        // Serialised first, written once: to the file directly it was a system call a token.
        serde_json::to_vec(&plan)
            .map_err(std::io::Error::other)
            .and_then(|json| file.write_all(&json))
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
        let worker = External::worker(&self.name, self.settings.worker(command), &self.dir);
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
