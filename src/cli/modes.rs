//! `twincar modes`: natural frequencies, damping and shapes of a vehicle's linear model.

use crate::model::{Model, StaticState};
use crate::modes::{modes, COORDINATES};
use crate::vehicle::{Corner, Vehicle};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<super::Outcome> {
    let vehicle = Vehicle::load(&args.vehicle)?;
    let model = Model::new(&vehicle);
    let found = modes(&model).map_err(|e| anyhow::anyhow!("{}: {e}", args.vehicle.display()))?;
    let statics = StaticState::solve(&vehicle, &model, [0.0; 4]);
    if args.json {
        let corners: Vec<_> = Corner::ALL
            .iter()
            .map(|c| {
                serde_json::json!({
                    "corner": c.suffix(),
                    "tyre_load": statics.corners[c.index()].tyre_load,
                    "spring_load": statics.corners[c.index()].spring_load,
                })
            })
            .collect();
        let out = serde_json::json!({
            "coordinates": COORDINATES,
            "modes": found,
            "static_loads": corners,
            "linearised": !vehicle.is_linear(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(super::Outcome::Success);
    }
    println!("{}", vehicle.name);
    if !vehicle.is_linear() {
        println!(
            "the linear model: the car linearised at static equilibrium (each damper at its slope \
             at rest, stops inactive, tyres bilateral)"
        );
    }
    println!(
        "{:<18} {:>12} {:>11} {:>10} {:>9}",
        "mode", "undamped Hz", "natural Hz", "damped Hz", "damping"
    );
    for m in &found {
        println!(
            "{:<18} {:>12.3} {:>11.3} {:>10.3} {:>9.3}",
            m.name, m.undamped_hz, m.natural_hz, m.damped_hz, m.damping_ratio
        );
    }
    println!("\nstatic loads (N)   {:>10} {:>10}", "tyre", "spring");
    for c in Corner::ALL {
        let s = &statics.corners[c.index()];
        println!(
            "{:<18} {:>10.1} {:>10.1}",
            c.key(),
            s.tyre_load,
            s.spring_load
        );
    }
    Ok(super::Outcome::Success)
}
