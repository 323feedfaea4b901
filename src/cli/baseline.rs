//! `twincar baseline save|check SCENARIO…`: the analytic build's figures stored as a regression
//! guard, and the check that they still hold (exit 1 with what moved, 2 on bad input).

use super::Outcome;
use crate::baseline::{self, BaselineError, DEFAULT_DIR, TOLERANCE};
use crate::harness::Overrides;
use crate::scenario::Scenario;
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand)]
enum Action {
    /// Run the analytic build of each scenario and store its figures and traces.
    Save(Paths),
    /// Run the analytic build again and compare with the stored baseline (exit 1 if it moved).
    Check(Paths),
}

#[derive(clap::Args)]
struct Paths {
    /// Scenario files or folders to search for them; scenarios without an analytic build are
    /// skipped when found in a folder.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Folder holding one baseline folder per scenario.
    #[arg(long, default_value = DEFAULT_DIR)]
    dir: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    match args.action {
        Action::Save(p) => {
            for scenario in analytic_scenarios(&p.paths)? {
                let run = baseline::compute(&scenario, &Overrides::default())?;
                let folder = baseline::folder(&p.dir, &scenario.name);
                run.baseline.save(&folder)?;
                println!("saved {}", folder.display());
            }
            Ok(Outcome::Success)
        }
        Action::Check(p) => {
            let scenarios = analytic_scenarios(&p.paths)?;
            let results: Vec<Result<Vec<baseline::Change>, BaselineError>> = scenarios
                .par_iter()
                .map(|s| baseline::check(s, &p.dir, &Overrides::default()))
                .collect();
            let mut moved = 0;
            for (scenario, result) in scenarios.iter().zip(results) {
                let changes = result?;
                if changes.is_empty() {
                    println!("{}: unchanged", scenario.name);
                } else {
                    moved += 1;
                    println!(
                        "{}: CHANGED, {} figures moved by more than {TOLERANCE:e} of their scale:",
                        scenario.name,
                        changes.len()
                    );
                    print!("{}", baseline::changes_table(&changes));
                }
            }
            println!(
                "{} scenarios: {} unchanged, {moved} changed",
                scenarios.len(),
                scenarios.len() - moved
            );
            Ok(if moved > 0 {
                Outcome::Disagreement
            } else {
                Outcome::Success
            })
        }
    }
}

/// The scenarios under `paths` that have an analytic build. A file named directly must have one.
fn analytic_scenarios(paths: &[PathBuf]) -> anyhow::Result<Vec<Scenario>> {
    let scenarios = super::check::load_all(paths)?;
    let mut kept = Vec::new();
    for s in scenarios {
        if s.builds.iter().any(|b| b == baseline::BUILD) {
            kept.push(s);
        } else if paths.contains(&s.file) {
            return Err(BaselineError::NoAnalytic {
                scenario: s.name,
                file: s.file,
            }
            .into());
        } else {
            eprintln!("skipped {}: no analytic build", s.file.display());
        }
    }
    anyhow::ensure!(
        !kept.is_empty(),
        "no scenario with an analytic build under {paths:?}"
    );
    Ok(kept)
}
