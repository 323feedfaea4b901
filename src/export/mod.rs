//! `twincar export fmu`: the analytic car of a vehicle file as an FMU for Model Exchange and
//! Co-Simulation (FMI 2.0 or 3.0). [`description`] writes its model description, [`car`] is the
//! model its shared library runs (the workspace crate `fmu/`, built by `cargo build --release`
//! beside the `twincar` executable), and [`write_fmu`] packs the three into the `.fmu` archive.
//!
//! FMI's own export crate (`fmi-export`) derives one fixed model description per Rust type at
//! compile time and exports FMI 3.0 only; an FMU per vehicle file (its name, its values as start
//! values, its parameters from [`crate::vehicle::fields`]) in both versions needs the description
//! written at export time, so the C interface is implemented directly in `fmu/`.

pub mod car;
mod description;
pub(crate) mod variables;

pub use car::{Car, CarError};

use crate::error::InputError;
use crate::io::{Output, OutputError};
use crate::vehicle::fields::{self, Place, FIELDS};
use crate::vehicle::{Corner, Vehicle};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI version of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Fmi {
    /// FMI 2.0.
    #[value(name = "2")]
    Two,
    /// FMI 3.0.
    #[value(name = "3")]
    Three,
}

impl Fmi {
    /// The folder of the archive that holds the linux x86_64 binary.
    fn platform(self) -> &'static str {
        match self {
            Fmi::Two => "linux64",
            Fmi::Three => "x86_64-linux",
        }
    }
}

/// The model identifier: the shared library's name inside the FMU and the prefix-free FMI
/// functions it exports.
pub const MODEL_IDENTIFIER: &str = "twincar_car";

/// The shared library `cargo build` writes for the FMU, by its file name.
pub const LIBRARY: &str = "libtwincar_car.so";

/// The FMU's shared library for a `twincar` executable at `exe`: in a cargo build tree, in the
/// `deps` folder beside it, where cargo writes it on `cargo build` and on `cargo test` (which,
/// unlike `cargo build`, does not copy it up beside the executable); else beside the executable
/// (an installed copy). The path returned is the one to name in an error when neither exists.
pub fn library_for(exe: &Path) -> PathBuf {
    let beside = exe.with_file_name(LIBRARY);
    let built = exe.with_file_name("deps").join(LIBRARY);
    if built.is_file() {
        built
    } else {
        beside
    }
}

/// Where the vehicle file travels inside the FMU: the shared library reads it at instantiation.
pub const VEHICLE_RESOURCE: &str = "vehicle.toml";

/// One tunable of the FMU: a vehicle-file key, its unit and the file's value.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The dotted key, as in sweeps: `body.mass`, `front.damping`, `corners.rear_left.damping`.
    pub key: String,
    /// Its unit, as CSV headers write it.
    pub unit: String,
    /// The vehicle file's value (for an axle key, its left corner's).
    pub start: f64,
}

/// The FMU's parameters: every key of [`FIELDS`] as a sweep writes it — the top-level and body
/// keys, each axle's keys, then each corner's overridable keys — with `vehicle`'s values.
pub fn parameters(vehicle: &Vehicle) -> Vec<Parameter> {
    let mut keys = Vec::new();
    for f in &FIELDS {
        match f.place {
            Place::Top(_) => keys.push((f.key.to_string(), f)),
            Place::Body(_) => keys.push((format!("body.{}", f.key), f)),
            Place::Corner(_) | Place::Axle(_) => {}
        }
    }
    for axle in ["front", "rear"] {
        for f in FIELDS
            .iter()
            .filter(|f| !matches!(f.place, Place::Top(_) | Place::Body(_)))
        {
            keys.push((format!("{axle}.{}", f.key), f));
        }
    }
    for corner in Corner::ALL {
        for f in FIELDS
            .iter()
            .filter(|f| matches!(f.place, Place::Corner(_)))
        {
            keys.push((format!("corners.{}.{}", corner.key(), f.key), f));
        }
    }
    let mut v = vehicle.clone();
    keys.into_iter()
        .map(|(key, f)| {
            let start = *fields::values_mut(&mut v, &key).expect("a key of the table")[0];
            Parameter {
                key,
                unit: f.column_unit(),
                start,
            }
        })
        .collect()
}

/// The FMU's GUID (FMI 2.0) or instantiation token (FMI 3.0): a hash of what the FMU is made of
/// (the vehicle file's text, the FMI version, twincar's version), so that the same export gives
/// the same token and the shared library can check that it was given its own description.
pub fn token(vehicle_text: &str, fmi: Fmi) -> String {
    let hash = crate::sweep::sha256_of_parts(&[
        vehicle_text.as_bytes().to_vec(),
        format!("{fmi:?}").into_bytes(),
        env!("CARGO_PKG_VERSION").as_bytes().to_vec(),
    ]);
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hash[0..8],
        &hash[8..12],
        &hash[12..16],
        &hash[16..20],
        &hash[20..32]
    )
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The vehicle file is unreadable or invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The FMU's shared library is not where `cargo build` puts it.
    #[error(
        "{}: the FMU's shared library is missing; `cargo build --release` builds it beside the \
         twincar executable",
        .0.display()
    )]
    Library(PathBuf),
    /// The output would replace the vehicle file or the library.
    #[error("{}: --out names an input of the export; give the FMU a file name of its own", .0.display())]
    OverInput(PathBuf),
    /// The archive could not be written.
    #[error("{}: {error}", path.display())]
    Zip {
        /// The FMU being written.
        path: PathBuf,
        /// What went wrong.
        error: String,
    },
    /// This platform's shared library cannot go in an FMU for linux x86_64.
    #[error("the FMU carries a binary for linux x86_64, and this twincar was built for another platform")]
    Platform,
}

/// Writes the FMU of the vehicle file `vehicle` to `out`, with the shared library `library`;
/// staged and put in place whole by [`Output`], never over an input.
pub fn write_fmu(vehicle: &Path, out: &Path, fmi: Fmi, library: &Path) -> Result<(), ExportError> {
    write_archive(vehicle, out, fmi, library, true)
}

/// [`write_fmu`] with its entries stored, not deflated: the FMU a build with `export = 2|3`
/// writes into its run's folder and unpacks at once, where compressing the library only costs.
pub fn write_private_fmu(
    vehicle: &Path,
    out: &Path,
    fmi: Fmi,
    library: &Path,
) -> Result<(), ExportError> {
    write_archive(vehicle, out, fmi, library, false)
}

fn write_archive(
    vehicle: &Path,
    out: &Path,
    fmi: Fmi,
    library: &Path,
    deflate: bool,
) -> Result<(), ExportError> {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return Err(ExportError::Platform);
    }
    let text = std::fs::read_to_string(vehicle).map_err(|e| InputError::io(vehicle, &e))?;
    let car = Vehicle::from_toml(&text, vehicle)?;
    if !library.is_file() {
        return Err(ExportError::Library(library.to_path_buf()));
    }
    let same = |a: &Path| match (a.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same(vehicle) || same(library) {
        return Err(ExportError::OverInput(out.to_path_buf()));
    }
    let binary = std::fs::read(library).map_err(|e| InputError::io(library, &e))?;
    let source = vehicle
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let xml = description::write(&car, &source, &token(&text, fmi), fmi);
    let output = Output::file(out)?;
    let zip_error = |e: &dyn std::fmt::Display| ExportError::Zip {
        path: out.to_path_buf(),
        error: e.to_string(),
    };
    let mut zip = zip::ZipWriter::new(output.create(out)?);
    // Deflate's fastest level: `twincar export fmu` of the sedan (a 1.9 MB library) takes 35 ms
    // instead of the default level's 105 ms, for an FMU of 963 kB instead of 759 kB. A build with
    // `export = 2` exports once a run and unpacks at once, so it stores: 1.6 ms to write instead
    // of 12.9 (benches/user_path.rs).
    let options = if deflate {
        zip::write::SimpleFileOptions::default().compression_level(Some(1))
    } else {
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored)
    };
    let entries = [
        ("modelDescription.xml".to_string(), xml.as_bytes()),
        (
            format!("binaries/{}/{MODEL_IDENTIFIER}.so", fmi.platform()),
            &binary,
        ),
        (format!("resources/{VEHICLE_RESOURCE}"), text.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| zip_error(&e))?;
        zip.write_all(bytes).map_err(|e| zip_error(&e))?;
    }
    zip.finish()
        .map_err(|e| zip_error(&e))?
        .flush()
        .map_err(|e| zip_error(&e))?;
    output.commit()?;
    Ok(())
}
