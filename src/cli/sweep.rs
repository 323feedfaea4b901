//! `twincar sweep SWEEP.toml [--out DIR] [--shard i/n] [--jobs N]` and
//! `twincar sweep merge SHARD.csv… --out FILE`.

use super::Outcome;
use crate::sweep::{self, Shard, Sweep, Table};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub(crate) struct Args {
    #[command(subcommand)]
    merge: Option<Merge>,
    /// The sweep file.
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// Folder for `<sweep>.csv`, its sidecar `<sweep>.json` and `<sweep>.svg` (a shard writes
    /// `<sweep>.shard-<i>-of-<n>.csv` and `.json`).
    #[arg(long, default_value = "reports/sweeps")]
    out: PathBuf,
    /// Run only the points with index ≡ i (mod n), 0 <= i < n, and write a shard table.
    #[arg(long)]
    shard: Option<Shard>,
    /// Points run at once (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run the external commands of the sweep's scenario: the scenario is named by the sweep
    /// file, not on the command line, so they need this consent.
    #[arg(long)]
    allow_external: bool,
}

#[derive(clap::Subcommand)]
enum Merge {
    /// Join shard tables into the table an unsharded run writes (and its plot beside it).
    Merge {
        /// The shard tables `twincar sweep FILE --shard i/n` wrote, every one of the same sweep, each
        /// with the sidecar JSON its run wrote beside it.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// The merged CSV; its sidecar goes beside it with the extension `.json`, the plot with
        /// `.svg`.
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    if let Some(Merge::Merge { shards, out }) = args.merge {
        let tables = shards
            .into_iter()
            .map(|p| Table::read(&p).map(|t| (p, t)))
            .collect::<Result<Vec<_>, _>>()?;
        let merged = sweep::merge(&tables)?;
        return write_table(stage(&out, true)?, &merged, &out, true);
    }
    let file = args
        .file
        .expect("clap requires the file without a subcommand");
    let sweep = Sweep::load(&file)?;
    super::check::consent_to_external([(&sweep.scenario, false)], args.allow_external)?;
    let path = match args.shard {
        Some(s) => args.out.join(format!(
            "{}.shard-{}-of-{}.csv",
            sweep.name, s.index, s.count
        )),
        None => args.out.join(format!("{}.csv", sweep.name)),
    };
    let with_plot = args.shard.is_none();
    // Refused, or staged, before any point runs.
    let out = stage(&path, with_plot)?;
    let count = args
        .shard
        .map_or(sweep.len(), |s| s.points(sweep.len()).len());
    let bar = super::progress::bar(count as u64, super::progress::RUNS);
    bar.set_prefix(format!("sweep {}", sweep.name));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    let table = pool.install(|| sweep::table(&sweep, args.shard, || bar.inc(1)))?;
    bar.finish_and_clear();
    write_table(out, &table, &path, with_plot)
}

/// The table's file (and, with the plot, the plot's beside it) staged.
fn stage(path: &Path, with_plot: bool) -> anyhow::Result<crate::io::Output> {
    let mut targets = vec![path.to_path_buf(), Table::sidecar_path(path)];
    if with_plot {
        targets.push(path.with_extension("svg"));
    }
    Ok(crate::io::Output::files(&targets)?)
}

/// Writes the table (and, for a whole sweep, its plot); exit 2 if any point's build failed.
fn write_table(
    out: crate::io::Output,
    table: &Table,
    path: &Path,
    with_plot: bool,
) -> anyhow::Result<Outcome> {
    let svg_path = path.with_extension("svg");
    let csv = table.to_csv();
    out.write(path, |f| std::io::Write::write_all(f, csv.as_bytes()))?;
    let sidecar = Table::sidecar_path(path);
    out.write(&sidecar, |f| {
        std::io::Write::write_all(f, table.sidecar(&csv).as_bytes())
    })?;
    if with_plot {
        let svg = sweep::plot(table, sweep::varied_columns(table))?;
        out.write(&svg_path, |f| std::io::Write::write_all(f, svg.as_bytes()))?;
    }
    out.commit()?;
    println!("table: {}", path.display());
    println!("sidecar: {}", sidecar.display());
    if with_plot {
        println!("plot: {}", svg_path.display());
    }
    let failed = table
        .rows
        .iter()
        .filter(|r| r.last().is_some_and(|e| !e.is_empty()))
        .count();
    if failed > 0 {
        eprintln!("{failed} points had a failed build: see the `error` column");
        return Ok(Outcome::Error);
    }
    Ok(Outcome::Success)
}
