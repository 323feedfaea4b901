//! An FMU as a file: its `modelDescription.xml` read from the archive (FMI 2.0 and 3.0): the
//! variables with their causality, variability and unit, the interfaces offered (Co-Simulation,
//! Model Exchange) and where this platform's binary is; the archive unpacked into a folder of
//! its own for the run. Nothing here runs the FMU's code.

use super::FmiError;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Largest unpacked size of an FMU accepted, bytes: a ride model is kilobytes to a few
/// megabytes; this refuses a zip bomb before it fills the disk.
const MAX_UNPACKED: u64 = 1 << 30;

/// The FMI version of a model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Version {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

/// An interface of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Kind {
    /// Co-Simulation: the FMU integrates itself over each communication step.
    Cs,
    /// Model Exchange: the importer integrates the FMU's state derivatives.
    Me,
}

impl Kind {
    /// The name a scenario's `instance` key gives it.
    pub fn key(self) -> &'static str {
        match self {
            Kind::Cs => "cs",
            Kind::Me => "me",
        }
    }
}

/// One interface the FMU offers, as its model description declares it.
#[derive(Debug, Clone, PartialEq)]
pub struct Interface {
    /// The kind of interface.
    pub kind: Kind,
    /// The binary's file name without extension and the functions' prefix in FMI 2.0 statics.
    pub model_identifier: String,
    /// FMI 2.0 CS `canInterpolateInputs`: the FMU takes first derivatives of its inputs.
    pub can_interpolate_inputs: bool,
    /// `canHandleVariableCommunicationStepSize` (CS).
    pub variable_step: bool,
}

/// One variable of the model description.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name.
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// `parameter`, `input`, `output`, `local`, … as written.
    pub causality: String,
    /// `constant`, `fixed`, `tunable`, `discrete`, `continuous` as written (or the default).
    pub variability: String,
    /// The type element (`Real`, `Float64`, `Integer`, …).
    pub type_name: String,
    /// Its unit, "" when none is declared.
    pub unit: String,
    /// Its start value as written, if any.
    pub start: Option<String>,
    /// The variable this one is the derivative of (value reference), if any.
    pub derivative_of: Option<u32>,
    /// Its description, "" when none.
    pub description: String,
}

impl Variable {
    /// Whether it holds a real number (FMI 2.0 `Real`, FMI 3.0 `Float64`).
    pub fn is_real(&self) -> bool {
        matches!(self.type_name.as_str(), "Real" | "Float64")
    }
}

/// What a model description says.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// The FMI version.
    pub version: Version,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (FMI 3.0).
    pub token: String,
    /// `description`, "" when none.
    pub description: String,
    /// `generationTool`, "" when none.
    pub generation_tool: String,
    /// The interfaces offered, Co-Simulation first.
    pub interfaces: Vec<Interface>,
    /// Every variable, in file order.
    pub variables: Vec<Variable>,
    /// Value references of the continuous states, in the order of the state vector (Model
    /// Exchange).
    pub states: Vec<u32>,
    /// `numberOfEventIndicators` (FMI 2.0; FMI 3.0 asks the instance).
    pub event_indicators: usize,
}

impl Description {
    /// The interface of `kind`, if offered.
    pub fn interface(&self, kind: Kind) -> Option<&Interface> {
        self.interfaces.iter().find(|i| i.kind == kind)
    }

    /// The variable named `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The value reference a Co-Simulation importer sets the first derivative of the input
    /// `input` (a value reference) through, for a first-order hold over each step: FMI 2.0 the
    /// input's own, through fmi2SetRealInputDerivatives, where `canInterpolateInputs` is declared;
    /// FMI 3.0 an input declared as its derivative. `None`: the input is held over a step.
    pub fn input_derivative(&self, input: u32) -> Option<u32> {
        match self.version {
            Version::Fmi2 => self
                .interface(Kind::Cs)
                .is_some_and(|i| i.can_interpolate_inputs)
                .then_some(input),
            Version::Fmi3 => self
                .variables
                .iter()
                .find(|u| u.causality == "input" && u.derivative_of == Some(input))
                .map(|u| u.value_reference),
        }
    }

    /// Whether a Co-Simulation run takes the derivative of any input ([`Self::input_derivative`]).
    pub fn takes_input_derivatives(&self) -> bool {
        self.variables
            .iter()
            .any(|v| v.causality == "input" && self.input_derivative(v.value_reference).is_some())
    }

    /// The platform folder under `binaries/` this build of twincar loads from.
    pub fn platform(&self) -> &'static str {
        match self.version {
            Version::Fmi2 => FMI2_PLATFORM,
            Version::Fmi3 => FMI3_PLATFORM,
        }
    }

    /// The version as the FMI functions' prefix spells it.
    pub fn prefix(&self) -> &'static str {
        match self.version {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        }
    }
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
const FMI2_PLATFORM: &str = "linux64";
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
const FMI3_PLATFORM: &str = "x86_64-linux";
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
const FMI2_PLATFORM: &str = "aarch64-linux";
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
const FMI3_PLATFORM: &str = "aarch64-linux";
#[cfg(target_os = "macos")]
const FMI2_PLATFORM: &str = "darwin64";
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
const FMI3_PLATFORM: &str = "x86_64-darwin";
#[cfg(all(target_os = "macos", target_arch = "aarch64"))]
const FMI3_PLATFORM: &str = "aarch64-darwin";

/// The shared library's extension on this platform.
const LIBRARY_EXTENSION: &str = if cfg!(target_os = "macos") {
    "dylib"
} else {
    "so"
};

/// An FMU's archive read where it lies: its model description and the names of its entries,
/// nothing unpacked. What the build's plan and `fmu inspect` need; the worker that runs the FMU
/// unpacks it ([`Archive::unpack`]), once.
pub struct Archive {
    /// The `.fmu` file.
    pub file: PathBuf,
    /// Its model description.
    pub description: Description,
    entries: Vec<String>,
    zip: zip::ZipArchive<std::fs::File>,
}

impl Archive {
    /// Opens `file` and reads its model description from the archive.
    pub fn open(file: &Path) -> Result<Archive, FmiError> {
        let bad = |what: String| malformed(file, what);
        let archive = std::fs::File::open(file).map_err(|e| FmiError::Missing {
            file: file.to_path_buf(),
            cause: e.to_string(),
        })?;
        let mut zip = zip::ZipArchive::new(archive)
            .map_err(|e| bad(format!("not a zip archive (an FMU is one): {e}")))?;
        let entries = zip.file_names().map(str::to_string).collect();
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| e.to_string())
            .and_then(|entry| {
                entry
                    .take(MAX_UNPACKED)
                    .read_to_string(&mut xml)
                    .map_err(|e| e.to_string())
            })
            .map_err(|e| bad(format!("no readable modelDescription.xml: {e}")))?;
        let description = parse(&xml).map_err(|e| bad(format!("modelDescription.xml: {e}")))?;
        Ok(Archive {
            file: file.to_path_buf(),
            description,
            entries,
            zip,
        })
    }

    /// The path inside the archive of this platform's binary of `interface`, or why there is
    /// none (the platforms the FMU has).
    pub fn library(&self, interface: &Interface) -> Result<String, FmiError> {
        binary_in(&self.file, &self.description, &self.entries, interface)
    }

    /// Unpacks the archive into a folder of its own.
    pub fn unpack(mut self) -> Result<Unpacked, FmiError> {
        let file = self.file;
        let bad = |what: String| malformed(&file, what);
        let dir = tempfile::Builder::new()
            .prefix("twincar-fmu-")
            .tempdir()
            .map_err(|e| bad(format!("cannot make a folder to unpack it in: {e}")))?;
        let mut total = 0u64;
        for i in 0..self.zip.len() {
            let mut entry = self
                .zip
                .by_index(i)
                .map_err(|e| bad(format!("entry {i}: {e}")))?;
            // `enclosed_name` refuses absolute paths and `..`: nothing lands outside `dir`.
            let Some(name) = entry.enclosed_name() else {
                return Err(bad(format!("entry `{}` leaves the archive", entry.name())));
            };
            let target = dir.path().join(name);
            if entry.is_dir() {
                std::fs::create_dir_all(&target).map_err(|e| bad(e.to_string()))?;
                continue;
            }
            total += entry.size();
            if total > MAX_UNPACKED {
                return Err(bad(format!("unpacks to more than {MAX_UNPACKED} bytes")));
            }
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).map_err(|e| bad(e.to_string()))?;
            }
            // Written through a 1 MiB buffer: the library of twincar's own FMU is 1.9 MB, which
            // `io::copy`'s 8 KiB buffer wrote in about 240 system calls.
            let out = std::fs::File::create(&target).map_err(|e| bad(e.to_string()))?;
            let mut out = std::io::BufWriter::with_capacity(1 << 20, out);
            std::io::copy(&mut (&mut entry).take(MAX_UNPACKED), &mut out)
                .and_then(|_| out.flush())
                .map_err(|e| bad(format!("entry `{}`: {e}", entry.name())))?;
        }
        Ok(Unpacked {
            file,
            dir,
            description: self.description,
            entries: self.entries,
        })
    }
}

/// An FMU unpacked into a folder of its own (removed when dropped) with its description read.
#[derive(Debug)]
pub struct Unpacked {
    /// The `.fmu` file.
    pub file: PathBuf,
    /// The folder it is unpacked in.
    pub dir: tempfile::TempDir,
    /// Its model description.
    pub description: Description,
    entries: Vec<String>,
}

impl Unpacked {
    /// Unpacks `file` and reads its model description.
    pub fn open(file: &Path) -> Result<Unpacked, FmiError> {
        Archive::open(file)?.unpack()
    }

    /// This platform's binary of `interface`, or why there is none (the platforms the FMU has).
    pub fn library(&self, interface: &Interface) -> Result<PathBuf, FmiError> {
        let inside = binary_in(&self.file, &self.description, &self.entries, interface)?;
        Ok(self.dir.path().join(inside))
    }
}

fn malformed(file: &Path, what: String) -> FmiError {
    FmiError::Malformed {
        file: file.to_path_buf(),
        what,
    }
}

/// The archive path of this platform's binary of `interface` among the archive's `entries`, or
/// why there is none (the platforms under `binaries/`).
fn binary_in(
    file: &Path,
    d: &Description,
    entries: &[String],
    interface: &Interface,
) -> Result<String, FmiError> {
    let wanted = format!(
        "binaries/{}/{}.{LIBRARY_EXTENSION}",
        d.platform(),
        interface.model_identifier
    );
    if entries.iter().any(|e| *e == wanted) {
        return Ok(wanted);
    }
    let mut has: Vec<&str> = entries
        .iter()
        .filter_map(|e| e.strip_prefix("binaries/")?.split('/').next())
        .filter(|p| !p.is_empty())
        .collect();
    has.sort();
    has.dedup();
    Err(FmiError::NoBinary {
        file: file.to_path_buf(),
        wanted,
        has: if has.is_empty() {
            "no binaries at all (a source-only FMU is not compiled by twincar)".into()
        } else {
            format!("binaries for {}", has.join(", "))
        },
    })
}

/// Reads a model description (FMI 2.0 or 3.0).
pub fn parse(xml: &str) -> Result<Description, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| e.to_string())?;
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(format!(
            "the root element is <{}>, not <fmiModelDescription>",
            root.tag_name().name()
        ));
    }
    let fmi_version = root.attribute("fmiVersion").unwrap_or("");
    let version = if fmi_version.starts_with("2.") {
        Version::Fmi2
    } else if fmi_version.starts_with("3.") {
        Version::Fmi3
    } else {
        return Err(format!(
            "fmiVersion `{fmi_version}`: twincar imports FMI 2.0 and 3.0"
        ));
    };
    let attr = |n: roxmltree::Node, a: &str| n.attribute(a).unwrap_or("").to_string();
    let token = match version {
        Version::Fmi2 => attr(root, "guid"),
        Version::Fmi3 => attr(root, "instantiationToken"),
    };
    let truthy = |n: roxmltree::Node, a: &str| n.attribute(a) == Some("true");
    let mut interfaces = Vec::new();
    for (tag, kind) in [("CoSimulation", Kind::Cs), ("ModelExchange", Kind::Me)] {
        if let Some(n) = root.children().find(|c| c.has_tag_name(tag)) {
            let model_identifier = attr(n, "modelIdentifier");
            if model_identifier.is_empty() {
                return Err(format!("<{tag}> has no modelIdentifier"));
            }
            interfaces.push(Interface {
                kind,
                model_identifier,
                can_interpolate_inputs: truthy(n, "canInterpolateInputs"),
                variable_step: truthy(n, "canHandleVariableCommunicationStepSize"),
            });
        }
    }
    if interfaces.is_empty() {
        return Err("neither <CoSimulation> nor <ModelExchange>: nothing to run".into());
    }
    let list = root
        .children()
        .find(|c| c.has_tag_name("ModelVariables"))
        .ok_or("no <ModelVariables>")?;
    let mut variables = Vec::new();
    for v in list.children().filter(|c| c.is_element()) {
        // FMI 2.0: <ScalarVariable> with a type child; FMI 3.0: the type is the element.
        let (typed, type_name) = match version {
            Version::Fmi2 => match v.children().find(|c| c.is_element()) {
                Some(t) => (t, t.tag_name().name().to_string()),
                None => continue,
            },
            Version::Fmi3 => (v, v.tag_name().name().to_string()),
        };
        let name = attr(v, "name");
        let value_reference = v
            .attribute("valueReference")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("variable `{name}` has no valueReference"))?;
        let variability = v
            .attribute("variability")
            .unwrap_or(match type_name.as_str() {
                "Real" | "Float64" | "Float32" => "continuous",
                _ => "discrete",
            });
        variables.push(Variable {
            name,
            value_reference,
            causality: v.attribute("causality").unwrap_or("local").to_string(),
            variability: variability.to_string(),
            unit: attr(typed, "unit"),
            start: typed.attribute("start").map(str::to_string),
            derivative_of: typed.attribute("derivative").and_then(|s| s.parse().ok()),
            description: attr(v, "description"),
            type_name,
        });
    }
    let structure = root.children().find(|c| c.has_tag_name("ModelStructure"));
    let states = match (version, structure) {
        (_, None) => Vec::new(),
        // FMI 2.0: <Derivatives><Unknown index=…/> (1-based into ModelVariables), each a
        // variable whose `derivative` is the state's index (1-based).
        (Version::Fmi2, Some(s)) => s
            .children()
            .filter(|c| c.has_tag_name("Derivatives"))
            .flat_map(|d| d.children().filter(|c| c.has_tag_name("Unknown")))
            .map(|u| {
                let der = index_of(u, &variables)?;
                let state = der
                    .derivative_of
                    .and_then(|i| variables.get((i as usize).wrapping_sub(1)))
                    .ok_or_else(|| format!("derivative `{}` names no state", der.name))?;
                Ok(state.value_reference)
            })
            .collect::<Result<_, String>>()?,
        // FMI 3.0: <ContinuousStateDerivative valueReference=…/>, each a variable whose
        // `derivative` is the state's value reference.
        (Version::Fmi3, Some(s)) => s
            .children()
            .filter(|c| c.has_tag_name("ContinuousStateDerivative"))
            .map(|u| {
                let vr: Option<u32> = u.attribute("valueReference").and_then(|s| s.parse().ok());
                variables
                    .iter()
                    .find(|v| Some(v.value_reference) == vr)
                    .and_then(|v| v.derivative_of)
                    .ok_or_else(|| format!("a ContinuousStateDerivative ({vr:?}) names no state"))
            })
            .collect::<Result<_, String>>()?,
    };
    // In FMI 2.0 `derivative` is an index; keep value references in the variables' field.
    if version == Version::Fmi2 {
        let refs: Vec<u32> = variables.iter().map(|v| v.value_reference).collect();
        for v in &mut variables {
            v.derivative_of = v
                .derivative_of
                .and_then(|i| refs.get((i as usize).wrapping_sub(1)).copied());
        }
    }
    Ok(Description {
        version,
        model_name: attr(root, "modelName"),
        token,
        description: attr(root, "description"),
        generation_tool: attr(root, "generationTool"),
        interfaces,
        variables,
        states,
        event_indicators: root
            .attribute("numberOfEventIndicators")
            .and_then(|s| s.parse().ok())
            .unwrap_or(0),
    })
}

fn index_of<'a>(u: roxmltree::Node, variables: &'a [Variable]) -> Result<&'a Variable, String> {
    u.attribute("index")
        .and_then(|s| s.parse::<usize>().ok())
        .and_then(|i| variables.get(i.wrapping_sub(1)))
        .ok_or_else(|| format!("<Unknown index={:?}> is no variable", u.attribute("index")))
}
