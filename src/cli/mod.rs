//! The command line. Each command's arguments and handler live in their own file; this file only
//! routes and turns outcomes into exit codes: 0 success or agreement, 1 disagreement, 2 bad input
//! or a failed build.

mod baseline;
mod check;
mod columns;
mod converge;
mod envelope;
mod export;
mod fmu;
mod frf;
mod iri;
mod modes;
mod point;
mod progress;
mod ride;
mod road;
mod selftest;
mod simulate;
mod sweep;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "twincar",
    version,
    about = "Builds the same full car twice and checks that both builds agree"
)]
/// The `twincar` command line, as clap parses it.
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Drive scenarios through their builds and report whether the builds agree (exit 0 agree,
    /// 1 disagree, 2 bad input or a failed build).
    Check(check::Args),
    /// Road profiles: ISO 8608 classification, sampling road files, plotting wheel paths.
    Road(road::RoadArgs),
    /// Drive one build over a road profile and write every channel as CSV.
    Simulate(simulate::Args),
    /// Natural frequencies, damping ratios and mode shapes of a vehicle.
    Modes(modes::Args),
    /// Frequency responses from road inputs to body, suspension and tyre outputs.
    Frf(frf::Args),
    /// The multibody error against the analytic build as h_sub halves: observed order and the
    /// Richardson floor (exit 1 when the order is outside the scenario's `[convergence] order`).
    Converge(converge::Args),
    /// Inject each known equation fault into the analytic build and check that the shipped
    /// scenarios catch every one and pass the correct model (exit 0 only then).
    Selftest(selftest::Args),
    /// Analytic and nonlinear builds against the multibody build as the road amplitude grows:
    /// where the linear model stops agreeing.
    Envelope(envelope::Args),
    /// Regression baselines of the analytic build: `save` stores its figures and traces, `check`
    /// compares a fresh run with them (exit 1 if anything moved).
    Baseline(baseline::Args),
    /// Run a scenario over a grid of vehicle parameters (`twincar sweep FILE`), or join the
    /// shards of a sharded sweep (`twincar sweep merge SHARD…`).
    Sweep(sweep::Args),
    /// RIDE indices (body accelerations, ISO 2631-1 weighted RMS and VDV) and IRI per interval.
    Ride(ride::Args),
    /// IRI per reporting interval of one or both wheel paths.
    Iri(iri::Args),
    /// Export the verified car: `twincar export fmu VEHICLE.toml --out car.fmu [--fmi 2|3]`.
    Export(export::Args),
    /// FMUs: `inspect` lists an FMU's variables and capabilities and prints a mapping skeleton.
    Fmu(fmu::Args),
}

/// What a command concluded when it ran to the end.
pub(crate) enum Outcome {
    Success,
    /// The builds (or a check against a baseline) disagree: exit 1.
    Disagreement,
    /// A build failed or diverged; what could be reported was: exit 2.
    Error,
}

/// A command piped into a reader that stops early (`twincar modes … | head -2`) ends quietly,
/// killed by SIGPIPE like any Unix filter (status 141 in a shell). Rust's runtime ignores SIGPIPE,
/// which turns the closed pipe into an error that `println!` panics on ("failed printing to
/// stdout: Broken pipe", exit 101); restoring the default is the one rule for every command.
/// Reports are written whole before the line that names them is printed, so a command killed
/// here leaves no half-written output.
fn end_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Runs the `twincar` command line on the process arguments and returns its exit code.
pub fn main() -> ExitCode {
    end_quietly_on_closed_pipe();
    let cli = Cli::parse();
    if let Err(e) = crate::io::clean_up_on_signals() {
        eprintln!("warning: cannot watch for SIGINT/SIGTERM ({e}): an interrupted run may leave a .twincar-tmp-* folder, removed by the next run");
    }
    let result: anyhow::Result<Outcome> = match cli.command {
        Command::Check(args) => check::run(args),
        Command::Road(args) => road::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Modes(args) => modes::run(args),
        Command::Frf(args) => frf::run(args),
        Command::Converge(args) => converge::run(args),
        Command::Selftest(args) => selftest::run(args),
        Command::Envelope(args) => envelope::run(args),
        Command::Baseline(args) => baseline::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Ride(args) => ride::run(args),
        Command::Iri(args) => iri::run(args),
        Command::Export(args) => export::run(args),
        Command::Fmu(args) => fmu::run(args),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::Disagreement) => ExitCode::from(1),
        Ok(Outcome::Error) => ExitCode::from(2),
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
