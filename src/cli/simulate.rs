//! `twincar simulate`: one build over a road profile, every channel to CSV.

use crate::channels::CsvWriter;
use crate::engine::analytic::{Analytic, Integrator};
use crate::engine::multibody::{JointFlavour, MultibodyEngine, MultibodySettings};
use crate::engine::nonlinear::Nonlinear;
use crate::engine::{BuildError, Engine};
use crate::limits;
use crate::road::{Profile, Road, RoadUnderWheels, WheelInputs};
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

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
    let road_name = args
        .profile
        .as_ref()
        .or(args.road.as_ref())
        .cloned()
        .unwrap_or_default();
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
    if let Err(rule) = limits::TIME_STEP.check(dt) {
        bail!("--dt {rule}");
    }
    // The multibody build integrates explicitly and needs the step to sample the car's fastest
    // mode; the exact recurrence and the adaptive nonlinear build are right at any step.
    if args.engine == EngineChoice::Multibody {
        if let Err(rule) = crate::modes::check_step(&crate::model::Model::new(&vehicle), dt) {
            bail!("{}: at --dt {dt} s, {rule}", args.vehicle.display());
        }
    }
    let (start, end) = road.extent();
    let duration = args.duration.unwrap_or((end - start) / args.speed);
    if !(duration.is_finite() && duration >= 0.0) {
        bail!("--duration must be finite and non-negative, got {duration}");
    }
    // The analytic build streams its rows to the file; the others hold the run in memory.
    let limit = match args.engine {
        EngineChoice::Analytic => limits::MAX_STREAMED_SAMPLES,
        _ => limits::MAX_SAMPLES,
    };
    // The last instant at or before the duration (with a tolerance for the rounding of t/dt).
    let n = limits::sample_count((duration / dt * (1.0 + 1e-12)).floor() + 1.0, limit)
        .map_err(|rule| anyhow::anyhow!("--duration {duration} s at --dt {dt} s {rule}"))?;
    let context = format!(
        "vehicle {}, road {}",
        args.vehicle.display(),
        road_name.display()
    );
    let build_error = |e: BuildError| e.within(&context);
    let warnings = if args.engine == EngineChoice::Analytic {
        let under = RoadUnderWheels::new(road.as_ref(), &vehicle, args.speed, dt);
        let build = Analytic::new(args.integrator);
        let mut warnings = Vec::new();
        write_atomically(&args.out, |file| {
            let mut w = CsvWriter::new(std::io::BufWriter::with_capacity(1 << 16, file))?;
            let mut written = Ok(());
            warnings = build
                .stream(&vehicle, &under, n, |t, sample| {
                    written = w.row(t, sample);
                    written.is_ok()
                })
                .map_err(build_error)?;
            written?;
            Ok(w.finish()?)
        })?;
        warnings
    } else {
        let inputs = WheelInputs::sample(road.as_ref(), &vehicle, args.speed, dt, n);
        let build: Box<dyn Engine> = match args.engine {
            EngineChoice::Multibody => Box::new(MultibodyEngine::new(MultibodySettings {
                dt,
                substeps: args.substeps,
                joints: args.joints,
            })?),
            _ => Box::new(Nonlinear::matching_multibody()),
        };
        let traces = build.run(&vehicle, &inputs).map_err(build_error)?;
        write_atomically(&args.out, |file| Ok(traces.write_csv(file)?))?;
        traces.warnings
    };
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    Ok(super::Outcome::Success)
}

/// A temporary file in `dir` for an output that is renamed into place when complete. tempfile
/// makes its files private (0600); an output file is an ordinary one.
pub(crate) fn output_temp(dir: &Path, prefix: &str) -> anyhow::Result<tempfile::NamedTempFile> {
    #[cfg(unix)]
    let permissions = {
        use std::os::unix::fs::PermissionsExt;
        std::fs::Permissions::from_mode(0o644)
    };
    #[cfg(not(unix))]
    let permissions = std::fs::metadata(dir)?.permissions();
    tempfile::Builder::new()
        .permissions(permissions)
        .prefix(prefix)
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a file in {}", dir.display()))
}

/// Writes through a temporary file in the target's directory and renames it into place, so a
/// failure leaves no half-written file (and an existing one untouched).
pub(crate) fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut std::fs::File) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut temp = output_temp(dir, ".twincar-")?;
    fill(temp.as_file_mut()).with_context(|| format!("cannot write {}", path.display()))?;
    temp.persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
