//! `twincar simulate`: one build over a road profile, every channel to CSV.

use crate::engine::analytic::{Analytic, Integrator};
use crate::engine::multibody::{JointFlavour, MultibodyEngine, MultibodySettings};
use crate::engine::nonlinear::Nonlinear;
use crate::engine::Engine;
use crate::road::{Profile, Road, WheelInputs};
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use anyhow::bail;
use std::path::PathBuf;

/// The builds `simulate` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineChoice {
    Analytic,
    Multibody,
    Nonlinear,
}

#[derive(clap::Args)]
pub struct Args {
    /// Vehicle file (TOML).
    #[arg(long)]
    vehicle: PathBuf,
    /// Road profile CSV: `distance,left,right` or `distance,elevation`, metres.
    #[arg(long, required_unless_present = "road", conflicts_with = "road")]
    profile: Option<PathBuf>,
    /// Road file (TOML: bump, sine, swept-sine, iso8608, measured; see docs/roads.md).
    #[arg(long)]
    road: Option<PathBuf>,
    /// Vehicle speed with its unit, e.g. `80 km/h` or `22.2 m/s`.
    #[arg(long, value_parser = parse_speed)]
    speed: f64,
    /// The build to drive: the analytic 7-DOF model, the rapier multibody car or the nonlinear
    /// finite-rotation build.
    #[arg(long, value_enum, default_value_t = EngineChoice::Analytic)]
    engine: EngineChoice,
    /// How the analytic build steps: `exact` (matrix exponential) or `rk` (Runge–Kutta check).
    #[arg(long, value_enum, default_value_t = Integrator::Exact)]
    integrator: Integrator,
    /// Simulated time, s [default: until the front axle reaches the profile's end].
    #[arg(long)]
    duration: Option<f64>,
    /// Output (and input) time step, s [default: profile spacing / speed for a profile; 1 ms for a
    /// road file and for the multibody build].
    #[arg(long)]
    dt: Option<f64>,
    /// Multibody solver substeps per step (rapier's `num_solver_iterations`); h_sub = dt/substeps.
    #[arg(long, default_value_t = MultibodySettings::default().substeps)]
    substeps: usize,
    /// Multibody chassis→wheel joints: impulse (maximal coordinates) or multibody (reduced).
    #[arg(long, value_enum, default_value_t = JointFlavour::Impulse)]
    joints: JointFlavour,
    /// Output CSV (time and every channel).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<super::Outcome> {
    let vehicle = Vehicle::load(&args.vehicle)?;
    // Refused, or staged, before the build runs.
    let out = crate::io::Output::file(&args.out)?;
    let (road, natural_dt): (Box<dyn Road>, Option<f64>) = match (&args.profile, &args.road) {
        (Some(path), _) => {
            let profile = Profile::read_csv(path)?;
            let dt = profile.spacing() / args.speed;
            (Box::new(profile), Some(dt))
        }
        (None, Some(path)) => (crate::road::load(path)?, None),
        (None, None) => bail!("give a road: --profile P.csv or --road R.toml"),
    };
    let multibody_dt = MultibodySettings::default().dt;
    let dt = match (args.dt, args.engine) {
        (Some(dt), _) => dt,
        (None, EngineChoice::Multibody) => multibody_dt,
        (None, _) => natural_dt.unwrap_or(multibody_dt),
    };
    if !(dt.is_finite() && dt > 0.0) {
        bail!("--dt must be positive and finite, got {dt}");
    }
    let (start, end) = road.extent();
    let duration = args.duration.unwrap_or((end - start) / args.speed);
    if !(duration.is_finite() && duration >= 0.0) {
        bail!("--duration must be finite and non-negative, got {duration}");
    }
    // The last instant at or before the duration (with a tolerance for the rounding of t/dt).
    let n = (duration / dt * (1.0 + 1e-12)).floor() as usize + 1;
    let inputs = WheelInputs::sample(road.as_ref(), &vehicle, args.speed, dt, n);
    let build: Box<dyn Engine> = match args.engine {
        EngineChoice::Analytic => Box::new(Analytic::new(args.integrator)),
        EngineChoice::Multibody => Box::new(MultibodyEngine::new(MultibodySettings {
            dt,
            substeps: args.substeps,
            joints: args.joints,
        })?),
        EngineChoice::Nonlinear => Box::new(Nonlinear::matching_multibody()),
    };
    let traces = build.run(&vehicle, &inputs)?;
    for w in &traces.warnings {
        eprintln!("warning: {w}");
    }
    out.write(&args.out, |file| Ok(traces.write_csv(file)?))?;
    out.commit()?;
    println!(
        "{}: {} samples of {} channels, t = 0 to {} s",
        args.out.display(),
        traces.len(),
        crate::channels::N_CHANNELS,
        crate::channels::format_number(traces.time.last().copied().unwrap_or(0.0))
    );
    Ok(super::Outcome::Success)
}
