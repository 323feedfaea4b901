//! Plain-text tables for the terminal: each column padded to its widest cell, two spaces apart.
//! The one writer behind `check`'s verdict table, `converge`, `selftest` and `baseline check`.

/// How a column's cells sit in its width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Right,
}

/// `rows` as lines, every column left-aligned, nothing before a line.
pub fn table<R: AsRef<[String]>>(rows: &[R]) -> String {
    aligned(rows, "", &[])
}

/// `rows` as lines: each prefixed by `indent`, every column padded to its widest cell (counted in
/// characters) as `align` says (columns beyond it left-aligned), two spaces apart, trailing
/// spaces trimmed. Rows may have fewer cells than others.
pub(crate) fn aligned<R: AsRef<[String]>>(rows: &[R], indent: &str, align: &[Align]) -> String {
    let columns = rows.iter().map(|r| r.as_ref().len()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|i| {
            rows.iter()
                .filter_map(|r| r.as_ref().get(i))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for r in rows {
        let cells: Vec<String> = r
            .as_ref()
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (cell, w))| match align.get(i) {
                Some(Align::Right) => format!("{cell:>w$}"),
                _ => format!("{cell:<w$}"),
            })
            .collect();
        out.push_str(format!("{indent}{}", cells.join("  ")).trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_to_the_widest_cell_in_characters_and_trims_line_ends() {
        let rows = [
            vec!["ab".to_string(), "1".into(), "x".into()],
            vec!["ö".to_string(), "234".into()],
        ];
        assert_eq!(table(&rows), "ab  1    x\nö   234\n");
        let right = [Align::Left, Align::Right];
        assert_eq!(aligned(&rows, "  ", &right), "  ab    1  x\n  ö   234\n");
    }
}
