//! `twincar simulate`: one build over a road profile, every channel to CSV.

use crate::channels::CsvWriter;
use crate::engine::analytic::{self, Integrator};
use crate::engine::multibody::{self, JointFlavour, MultibodySettings};
use crate::engine::registry::{self, SettingsError};
use crate::engine::BuildError;
use crate::limits;
use crate::road::{Profile, Road, RoadUnderWheels, WheelInputs};
use crate::speed::parse_speed;
use crate::vehicle::Vehicle;
use anyhow::bail;
use clap::builder::PossibleValuesParser;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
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
    #[arg(long, value_parser = PossibleValuesParser::new(registry::names()), default_value = analytic::NAME)]
    engine: String,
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
    /// Run the car linearised at static equilibrium: each damper at its slope at rest, no stops,
    /// bilateral tyres (the anti-roll bars, being linear, stay). The analytic build always does.
    #[arg(long)]
    linearise: bool,
    /// Output CSV (time and every channel).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<super::Outcome> {
    let mut vehicle = Vehicle::load(&args.vehicle)?;
    if args.linearise {
        vehicle = vehicle.linearised();
    }
    // Refused, or staged, before the build runs.
    let out = crate::io::Output::file(&args.out)?;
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
    let settings = registry::configure(&args.engine, &flag_table(&args)?).map_err(|e| match e {
        SettingsError::Rule { key, rule } => anyhow::anyhow!("--{key} {rule}"),
        SettingsError::Toml(e) => anyhow::anyhow!("--engine {}: {}", args.engine, e.message()),
    })?;
    // A build with a fixed step of its own (the multibody physics step) outputs at it and needs
    // it to sample the car's fastest mode; the exact recurrence and the adaptive nonlinear build
    // are right at any step.
    let dt = match (args.dt, settings.fixed_step()) {
        (Some(dt), _) | (None, Some(dt)) => dt,
        (None, None) => natural_dt.unwrap_or(crate::scenario::DEFAULT_DT),
    };
    if let Err(rule) = limits::TIME_STEP.check(dt) {
        bail!("--dt {rule}");
    }
    if settings.fixed_step().is_some() {
        if let Err(rule) = crate::modes::check_step(&crate::model::Model::new(&vehicle), dt) {
            bail!("{}: at --dt {dt} s, {rule}", args.vehicle.display());
        }
    }
    let build = settings.engine(&args.engine, std::path::Path::new("."), &Default::default())?;
    let (start, end) = road.extent();
    let duration = args.duration.unwrap_or((end - start) / args.speed);
    if !(duration.is_finite() && duration >= 0.0) {
        bail!("--duration must be finite and non-negative, got {duration}");
    }
    // A streaming build (the analytic one) writes its rows as it goes; the others hold the run.
    let limit = match build.streaming() {
        Some(_) => limits::MAX_STREAMED_SAMPLES,
        None => limits::MAX_SAMPLES,
    };
    let n = limits::samples_over(duration, dt, limit)
        .map_err(|rule| anyhow::anyhow!("--duration {duration} s at --dt {dt} s {rule}"))?;
    let context = format!(
        "vehicle {}, road {}",
        args.vehicle.display(),
        road_name.display()
    );
    let build_error = |e: BuildError| e.within(&context);
    // What the file holds, for the line that says what was written.
    let (mut rows, mut last_time) = (0usize, 0.0);
    let warnings = if let Some(streaming) = build.streaming() {
        let under = RoadUnderWheels::new(road.as_ref(), &vehicle, args.speed, dt);
        let mut w = CsvWriter::new(out.create(&args.out)?)?;
        let mut written = Ok(());
        let warnings = streaming
            .stream(&vehicle, &under, n, &mut |t, sample| {
                written = w.row(t, sample);
                last_time = t;
                rows += 1;
                written.is_ok()
            })
            .map_err(build_error)?;
        written?;
        w.finish()?;
        warnings
    } else {
        let inputs = WheelInputs::sample(road.as_ref(), &vehicle, args.speed, dt, n);
        let traces = build.run(&vehicle, &inputs).map_err(build_error)?;
        out.write(&args.out, |file| Ok(traces.write_csv(file)?))?;
        rows = traces.len();
        last_time = traces.time.last().copied().unwrap_or(0.0);
        traces.warnings
    };
    out.commit()?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "{}: {rows} samples of {} channels, t = 0 to {} s",
        args.out.display(),
        crate::channels::N_CHANNELS,
        crate::channels::format_number(last_time)
    );
    Ok(super::Outcome::Success)
}

/// The flags as the keys of each build's scenario table, which the build's registry entry reads
/// and checks as it does a scenario's: `--integrator` is `[analytic] integrator`; `--dt` (when
/// given), `--substeps` and `--joints` are `[multibody] dt`, `substeps` and `joints`, so the
/// multibody build steps at the output step. Only the driven build's table is read.
fn flag_table(args: &Args) -> anyhow::Result<toml::Table> {
    let mut tables = toml::Table::new();
    let mut analytic = toml::Table::new();
    analytic.insert("integrator".into(), toml::Value::try_from(args.integrator)?);
    let mut multibody = toml::Table::new();
    if let Some(dt) = args.dt {
        multibody.insert("dt".into(), dt.into());
    }
    let substeps = i64::try_from(args.substeps).unwrap_or(i64::MAX);
    multibody.insert("substeps".into(), substeps.into());
    multibody.insert("joints".into(), toml::Value::try_from(args.joints)?);
    tables.insert(analytic::NAME.into(), analytic.into());
    tables.insert(multibody::NAME.into(), multibody.into());
    Ok(match tables.remove(&args.engine) {
        Some(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    })
}
