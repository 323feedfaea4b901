//! `twincar iri`: the IRI per reporting interval of one or both wheel paths of a profile.

use super::columns::ColumnArgs;
use super::Outcome;
use crate::channels::column_header;
use crate::indices::iri::{IriInterval, IriStream};
use crate::indices::ride::stream::{CsvRows, Row, Uniform};
use crate::road::spec::{profile_of, Format};
use anyhow::Context;
use std::collections::VecDeque;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// CSV with `distance,elevation` (one path) or `distance,left,right` (two), or the columns
    /// --distance/--left/--right name, streamed; or any format `twincar road` reads, loaded into
    /// memory (two paths unless both are the same).
    profile: PathBuf,
    #[command(flatten)]
    columns: ColumnArgs,
    /// Reporting interval, m.
    #[arg(long, default_value_t = 100.0)]
    interval: f64,
    /// Output CSV: `start,end,iri` for one path, `start,end,iri_left,iri_right,iri_mean` for two
    /// (m, m, m/km) [default: standard output].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The profile's rows one at a time, whichever reader they come from.
type Rows = Box<dyn FnMut() -> anyhow::Result<Option<Row>>>;

pub fn run(args: Args) -> anyhow::Result<Outcome> {
    let columns = args.columns.columns(&args.profile)?;
    let (mut next, two_paths): (Rows, bool) = if Format::of(&args.profile) == Format::Csv {
        let mut csv = CsvRows::open(&args.profile, &columns)?;
        let two = csv.two_paths();
        (Box::new(move || Ok(csv.next_row()?)), two)
    } else {
        let p = profile_of(&args.profile, None)?;
        let two = p.left != p.right;
        let mut i = 0;
        (
            Box::new(move || {
                i += 1;
                Ok((i <= p.len()).then(|| Row {
                    distance: p.distance[i - 1],
                    left: p.left[i - 1],
                    right: p.right[i - 1],
                }))
            }),
            two,
        )
    };
    let context = || args.profile.display().to_string();
    let first = next()?.with_context(|| format!("{}: the profile has no rows", context()))?;
    let second = next()?.with_context(|| format!("{}: the profile needs two rows", context()))?;
    let spacing = second.distance - first.distance;
    let paths = if two_paths { 2 } else { 1 };
    let mut streams: Vec<IriStream> = (0..paths)
        .map(|_| IriStream::new(first.distance, spacing, args.interval))
        .collect::<Result<_, _>>()
        .with_context(context)?;
    // Staged before the profile is read through, so that a refused --out costs nothing.
    let staged = args
        .out
        .as_deref()
        .map(crate::io::Output::file)
        .transpose()?;
    let write = |out: &mut dyn Write| -> anyhow::Result<()> {
        let m = |name: &str| column_header(name, "m");
        let iri = |name: &str| column_header(name, "m/km");
        let header = if two_paths {
            vec![
                m("start"),
                m("end"),
                iri("iri_left"),
                iri("iri_right"),
                iri("iri_mean"),
            ]
        } else {
            vec![m("start"), m("end"), iri("iri")]
        };
        writeln!(out, "{}", header.join(","))?;
        // Each path's intervals, held until the other path has the same one.
        let mut queues: [VecDeque<IriInterval>; 2] = Default::default();
        let flush =
            |queues: &mut [VecDeque<IriInterval>; 2], out: &mut dyn Write| -> std::io::Result<()> {
                use crate::channels::format_number as f;
                while queues[..paths].iter().all(|q| !q.is_empty()) {
                    let l = queues[0].pop_front().expect("not empty");
                    if two_paths {
                        let r = queues[1].pop_front().expect("not empty");
                        let mean = 0.5 * (l.iri + r.iri);
                        writeln!(
                            out,
                            "{},{},{},{},{}",
                            f(l.start),
                            f(l.end),
                            f(l.iri),
                            f(r.iri),
                            f(mean)
                        )?;
                    } else {
                        writeln!(out, "{},{},{}", f(l.start), f(l.end), f(l.iri))?;
                    }
                }
                Ok(())
            };
        let mut uniform = Uniform::new(spacing);
        let mut grid = Vec::new();
        let mut row = Some(first);
        let mut pending = Some(second);
        while let Some(r) = row {
            uniform.push(r, &mut grid);
            for g in grid.drain(..) {
                for (side, stream) in streams.iter_mut().enumerate() {
                    let z = if side == 0 { g.left } else { g.right };
                    stream
                        .push(z, &mut |i| queues[side].push_back(i))
                        .with_context(context)?;
                }
            }
            flush(&mut queues, out)?;
            row = match pending.take() {
                Some(p) => Some(p),
                None => next()?,
            };
        }
        for (side, stream) in streams.into_iter().enumerate() {
            stream
                .finish(&mut |i| queues[side].push_back(i))
                .with_context(context)?;
        }
        flush(&mut queues, out)?;
        out.flush()?;
        Ok(())
    };
    match (staged, &args.out) {
        (Some(staged), Some(path)) => {
            write(&mut staged.create(path)?)?;
            staged.commit()?;
        }
        _ => write(&mut std::io::stdout().lock())?,
    }
    Ok(Outcome::Success)
}
