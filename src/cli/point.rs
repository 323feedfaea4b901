//! A point in vehicle axes as options take it: `X,Y` in metres from the CG.

/// `X,Y` (finite numbers, m), or a refusal that shows `example`.
pub(crate) fn parse_point(text: &str, example: &str) -> anyhow::Result<[f64; 2]> {
    let numbers: Option<Vec<f64>> = text.split(',').map(|p| p.trim().parse().ok()).collect();
    match numbers.as_deref() {
        Some(&[x, y]) if x.is_finite() && y.is_finite() => Ok([x, y]),
        _ => anyhow::bail!("`{text}` is not a point: expected `X,Y` in metres, e.g. `{example}`"),
    }
}
