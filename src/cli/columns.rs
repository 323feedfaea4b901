//! The column and unit options of the commands that stream a measured CSV (`iri`, `ride`): the
//! same choices a road file's `measured` layer makes, so that a file such as the TP46 test profile
//! (`station_m,elevation_mm,…`) is read as shipped.

use crate::indices::ride::stream::Columns;
use crate::road::spec::Format;
use crate::road::table::{metres_per, Column, Scales};
use anyhow::bail;
use std::path::Path;

#[derive(clap::Args)]
pub(crate) struct ColumnArgs {
    /// CSV column holding the distance, by header name.
    #[arg(long, default_value = "distance")]
    distance: String,
    /// CSV column of the left wheel path (or of the only one): a header name, or a number counted
    /// from 1 over the columns besides the distance [default: `left,right` or `elevation` by the
    /// header].
    #[arg(long)]
    left: Option<Column>,
    /// CSV column of the right wheel path, as for --left [default: the left one].
    #[arg(long, requires = "left")]
    right: Option<Column>,
    /// Unit of the height columns: m, mm, cm, km, in, ft or mi.
    #[arg(long, default_value = "m")]
    units: String,
    /// Unit of the distance column, as for --units.
    #[arg(long, default_value = "m")]
    distance_units: String,
}

impl ColumnArgs {
    /// The columns to read from `profile`; an error if the options are bad, or are given for a
    /// file that is not a CSV (whose columns a road file's `measured` layer picks).
    pub fn columns(&self, profile: &Path) -> anyhow::Result<Columns> {
        let scale = |option: &str, unit: &str| match metres_per(unit) {
            Some(s) => Ok(s),
            None => {
                bail!("{option}: unknown length unit `{unit}` (known: m, mm, cm, km, in, ft, mi)")
            }
        };
        let columns = Columns {
            distance: self.distance.clone(),
            left: self.left.clone(),
            right: self.right.clone(),
            scales: Scales {
                distance: scale("--distance-units", &self.distance_units)?,
                height: scale("--units", &self.units)?,
            },
        };
        if columns != Columns::default() && Format::of(profile) != Format::Csv {
            bail!(
                "{}: --distance, --left, --right, --units and --distance-units pick the columns of \
                 a CSV; for another format write a road file with a `measured` layer",
                profile.display()
            );
        }
        Ok(columns)
    }
}
