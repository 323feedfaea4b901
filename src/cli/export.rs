//! `twincar export fmu`: the analytic car of a vehicle file as an FMU (see `crate::export`).

use crate::export::{self, Fmi};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// A Model Exchange and Co-Simulation FMU of the vehicle's analytic 7-DOF model (its linearisation for a car
    /// with nonlinear parts): road heights in, the 18 channels out, the vehicle keys as
    /// parameters.
    Fmu {
        /// Vehicle file (TOML).
        vehicle: PathBuf,
        /// The FMU to write.
        #[arg(long)]
        out: PathBuf,
        /// FMI version.
        #[arg(long, value_enum, default_value = "2")]
        fmi: Fmi,
    },
}

pub fn run(args: Args) -> anyhow::Result<super::Outcome> {
    let What::Fmu { vehicle, out, fmi } = args.what;
    let library = export::library_for(&std::env::current_exe()?);
    export::write_fmu(&vehicle, &out, fmi, &library)?;
    println!(
        "{}: FMI {} Model Exchange and Co-Simulation FMU of {}",
        out.display(),
        match fmi {
            Fmi::Two => "2.0",
            Fmi::Three => "3.0",
        },
        vehicle.display()
    );
    Ok(super::Outcome::Success)
}
