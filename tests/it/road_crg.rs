//! OpenCRG reader against heights computed by the ASAM OpenCRG C library on the same file.

use std::path::{Path, PathBuf};
use twincar::road::crg::CrgSurface;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/roads/belgian-block")
}

fn oracle() -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(data().join("asam_capi_oracle_subset.csv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| l.starts_with("z,"))
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .skip(1)
                .take(3)
                .map(|v| v.parse().unwrap())
                .collect();
            (f[0], f[1], f[2])
        })
        .collect()
}

#[test]
fn binary_heights_match_the_asam_c_library() {
    let crg = CrgSurface::read(&data().join("belgian_block.crg")).unwrap();
    assert_eq!((crg.nu, crg.nv), (1001, 341));
    let points = oracle();
    assert_eq!(points.len(), 36);
    for (u, v, z) in points {
        let got = crg.z_at(u, v);
        assert!((got - z).abs() < 1e-9, "z({u}, {v}) = {got}, C library {z}");
    }
}

/// The grid's float32 values in record order.
fn binary_values() -> (Vec<u8>, usize, Vec<f32>) {
    let bytes = std::fs::read(data().join("belgian_block.crg")).unwrap();
    let start = bytes
        .windows(73)
        .position(|w| w[..72].iter().all(|&b| b == b'$') && w[72] == b'\n')
        .unwrap()
        + 73;
    let values = (0..1001 * 342)
        .map(|k| f32::from_be_bytes(bytes[start + 4 * k..start + 4 * k + 4].try_into().unwrap()))
        .collect();
    (bytes, start, values)
}

/// Compact text (KRFI): a stream of 10-character fields, line breaks anywhere between fields.
#[test]
fn compact_text_form_reads_like_the_binary() {
    let (bytes, start, values) = binary_values();
    let mut text = String::from_utf8_lossy(&bytes[..start]).replace("#:KRBI", "#:KRFI");
    for (k, v) in values.iter().enumerate() {
        text.push_str(&if v.is_nan() {
            "       NaN".to_string()
        } else {
            format!("{:>10.6}", v)
        });
        if k % 7 == 6 {
            text.push('\n');
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("compact.crg");
    std::fs::write(&path, text).unwrap();
    let from_text = CrgSurface::read(&path).unwrap();
    for (u, v, z) in oracle() {
        assert!((from_text.z_at(u, v) - z).abs() < 1e-6);
    }
}

/// The same grid written as text (LRFI: 10-character fields, records padded to 80-character
/// lines; NaN cells as a non-numeric field) must read back to the same surface.
#[test]
fn text_form_reads_like_the_binary() {
    let (bytes, start, values) = binary_values();
    let header = String::from_utf8_lossy(&bytes[..start]).replace("#:KRBI", "#:LRFI");
    let mut text = header;
    let per_record = 342;
    for r in 0..1001 {
        let mut line = String::new();
        for c in 0..per_record {
            let v = values[r * per_record + c];
            let field = if v.is_nan() {
                "       NaN".to_string()
            } else {
                format!("{:>10.6}", v)
            };
            line.push_str(&field);
            if line.len() == 80 {
                text.push_str(&line);
                text.push('\n');
                line.clear();
            }
        }
        if !line.is_empty() {
            text.push_str(&line);
            text.push('\n');
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("belgian_text.crg");
    std::fs::write(&path, text).unwrap();
    let from_text = CrgSurface::read(&path).unwrap();
    let from_binary = CrgSurface::read(&data().join("belgian_block.crg")).unwrap();
    // Six decimals in the text: heights agree to half a micrometre.
    for (u, v, _) in oracle() {
        assert!((from_text.z_at(u, v) - from_binary.z_at(u, v)).abs() < 1e-6);
    }
}

fn damaged(cut: impl Fn(&mut Vec<u8>)) -> String {
    let mut bytes = std::fs::read(data().join("belgian_block.crg")).unwrap();
    cut(&mut bytes);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.crg");
    std::fs::write(&path, bytes).unwrap();
    let err = CrgSurface::read(&path).unwrap_err();
    assert_eq!(err.file, path);
    err.to_string()
}

/// The upstream repository once shipped this file 5 bytes short in the middle of the grid.
#[test]
fn five_bytes_lost_mid_grid_is_an_error() {
    let msg = damaged(|b| {
        let at = 9880 + 93 * 342 * 4;
        b.drain(at..at + 5);
    });
    assert!(msg.contains("1369435 bytes"), "{msg}");
    assert!(msg.contains("truncated or damaged"), "{msg}");
}

#[test]
fn truncated_end_is_an_error() {
    let msg = damaged(|b| b.truncate(b.len() - 1000));
    assert!(msg.contains("truncated"), "{msg}");
}

#[test]
fn wheel_paths_sit_on_the_grid_lines() {
    let crg = CrgSurface::read(&data().join("belgian_block.crg")).unwrap();
    let p = crg.wheel_paths(1.5, 0.0);
    // The provenance's derived file takes the grid columns v = ±0.75 m exactly.
    let text = std::fs::read_to_string(data().join("belgian_block_wheelpaths.csv")).unwrap();
    for (i, l) in text.lines().skip(1).enumerate() {
        let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        assert!((p.distance[i] - (f[0] - 730.0)).abs() < 1e-9);
        assert!((p.left[i] - f[1]).abs() < 1e-7, "row {i}");
        assert!((p.right[i] - f[2]).abs() < 1e-7, "row {i}");
    }
}
