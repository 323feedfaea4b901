//! IRI against the World Bank TP46 table and the golden car's analytic response.

use nalgebra::Complex;
use std::f64::consts::PI;
use twincar::indices::iri::{
    iri_profile, IriError, IriInterval, IriStream, BASE_LENGTH, C, K1, K2, MU, SPEED,
};

struct Tp46 {
    stations: Vec<f64>,
    /// Elevations in metres (the file is in mm).
    elevations: Vec<f64>,
    /// Cumulative IRI from 0 to each station (m/km); none at station 0.
    cumulative: Vec<Option<f64>>,
}

fn tp46() -> Tp46 {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/roads/tp46/tp46_triangle_bump_iri.csv"
    );
    let mut reader = csv::Reader::from_path(path).expect("TP46 reference file");
    let mut t = Tp46 {
        stations: Vec::new(),
        elevations: Vec::new(),
        cumulative: Vec::new(),
    };
    for record in reader.records() {
        let record = record.unwrap();
        t.stations.push(record[0].parse().unwrap());
        t.elevations
            .push(record[1].parse::<f64>().unwrap() / 1000.0);
        t.cumulative.push(match &record[2] {
            "" => None,
            v => Some(v.parse().unwrap()),
        });
    }
    t
}

/// IRI per 0.25 m interval: one step each, so the running mean is the
/// cumulative IRI of the TP46 table.
fn per_step(stations: &[f64], elevations: &[f64]) -> Vec<IriInterval> {
    iri_profile(stations, elevations, 0.25).unwrap().intervals
}

#[test]
fn reproduces_tp46_table_at_every_station() {
    let t = tp46();
    let steps = per_step(&t.stations, &t.elevations);
    assert_eq!(steps.len(), t.stations.len() - 1);
    let mut sum = 0.0;
    for (j, step) in steps.iter().enumerate() {
        assert_eq!(step.steps, 1);
        assert!(step.complete);
        assert!((step.start - t.stations[j]).abs() < 1e-12);
        assert!((step.end - t.stations[j + 1]).abs() < 1e-12);
        sum += step.iri;
        let cumulative = sum / (j + 1) as f64;
        let expected = t.cumulative[j + 1].unwrap();
        assert!(
            (cumulative - expected).abs() <= 1e-4,
            "station {} m: IRI {cumulative:.6} vs TP46 {expected:.5} m/km",
            t.stations[j + 1]
        );
    }
    // The whole-profile value is the table's last entry.
    let overall = iri_profile(&t.stations, &t.elevations, 10.0)
        .unwrap()
        .overall;
    assert!((overall.iri - t.cumulative.last().unwrap().unwrap()).abs() <= 1e-4);
    assert!((overall.end - 30.0).abs() < 1e-12);
}

#[test]
fn intervals_carry_state_and_recombine_to_the_whole_profile() {
    let t = tp46();
    let report = iri_profile(&t.stations, &t.elevations, 10.0).unwrap();
    // 30 m = three complete 10 m intervals of 40 steps each.
    assert_eq!(report.intervals.len(), 3);
    for (i, interval) in report.intervals.iter().enumerate() {
        assert_eq!(interval.steps, 40);
        assert!(interval.complete);
        assert!((interval.start - 10.0 * i as f64).abs() < 1e-12);
        assert!((interval.end - 10.0 * (i + 1) as f64).abs() < 1e-12);
    }
    // Equal step counts: the mean of the interval IRIs is the profile IRI, which
    // holds only if the state was carried across the boundaries.
    let mean = report.intervals.iter().map(|i| i.iri).sum::<f64>() / 3.0;
    assert!((mean - report.overall.iri).abs() < 1e-12);
    // And the first interval is the cumulative table value at 10 m.
    let at_10 = t.cumulative[40].unwrap();
    assert!((report.intervals[0].iri - at_10).abs() <= 1e-4);
}

#[test]
fn final_partial_interval_reports_its_true_end() {
    let t = tp46();
    // 30 m in 12 m intervals: [0,12), [12,24) complete, [24,30) partial.
    let report = iri_profile(&t.stations, &t.elevations, 12.0).unwrap();
    assert_eq!(report.intervals.len(), 3);
    assert!(report.intervals[0].complete && report.intervals[1].complete);
    let last = report.intervals[2];
    assert!(!last.complete);
    assert_eq!(last.steps, 24);
    assert!((last.start - 24.0).abs() < 1e-12);
    assert!((last.end - 30.0).abs() < 1e-12);
}

#[test]
fn straight_line_and_pure_grade_give_zero() {
    let dx = 0.25;
    let stations: Vec<f64> = (0..4001).map(|j| j as f64 * dx).collect();
    for (offset, grade) in [(0.0, 0.0), (3.0, 0.0), (-2.0, 0.05), (1.0, -0.08)] {
        let elevations: Vec<f64> = stations.iter().map(|x| offset + grade * x).collect();
        let report = iri_profile(&stations, &elevations, 100.0).unwrap();
        assert_eq!(report.intervals.len(), 10);
        for interval in &report.intervals {
            assert!(
                interval.iri.abs() < 1e-9,
                "grade {grade}: {} m/km",
                interval.iri
            );
        }
    }
}

/// Deterministic rough profile (sum of incommensurate sines plus a grade).
fn rough_profile(n: usize, dx: f64) -> (Vec<f64>, Vec<f64>) {
    let stations: Vec<f64> = (0..n).map(|j| j as f64 * dx).collect();
    let elevations = stations
        .iter()
        .map(|&x| {
            0.004 * (2.0 * PI * x / 7.3).sin()
                + 0.002 * (2.0 * PI * x / 2.1 + 0.4).sin()
                + 0.001 * (2.0 * PI * x / 0.93 + 1.1).sin()
                + 0.01 * x
        })
        .collect();
    (stations, elevations)
}

#[test]
fn linear_in_amplitude() {
    let (stations, elevations) = rough_profile(2001, 0.25);
    let base = iri_profile(&stations, &elevations, 50.0).unwrap();
    for scale in [3.7, -2.0, 1e-3] {
        let scaled: Vec<f64> = elevations.iter().map(|y| scale * y).collect();
        let report = iri_profile(&stations, &scaled, 50.0).unwrap();
        for (a, b) in report.intervals.iter().zip(&base.intervals) {
            assert!((a.iri - scale.abs() * b.iri).abs() <= 1e-12 * b.iri.max(1.0));
        }
    }
}

fn sinc(u: f64) -> f64 {
    if u == 0.0 {
        1.0
    } else {
        u.sin() / u
    }
}

/// Analytic IRI (m/km) of a sine of wavelength `lambda` and amplitude `a` (m)
/// sampled at `dx` and smoothed over `base` = k·dx, in steady state.
///
/// Golden car (per unit sprung mass) driven by elevation y:
///   z̈s = −c(żs − żu) − k2(zs − zu),
///   mu z̈u = c(żs − żu) + k2(zs − zu) + k1(y − zu),
/// whose relative-velocity response is
///   H(s) = s(Zs − Zu)/Y = −k1 s³ / [(mu s² + k1)(s² + c s + k2) + (c s + k2) s²].
/// At ω = 2πv/λ the relative velocity is a sine of amplitude |H(jω)|·A_eff and
/// the mean of |sin| is 2/π, so IRI = 1000 · (2/π) · |H(jω)| · A_eff / v.
/// A_eff carries the profile definition, not the model: the smoothed slope
/// (y(x+B) − y(x))/B of a sine has amplitude A·κ·sinc(κB/2), and holding it
/// constant over each step dx multiplies the fundamental by sinc(κ·dx/2).
fn analytic_sine_iri(lambda: f64, a: f64, dx: f64, base: f64) -> f64 {
    let kappa = 2.0 * PI / lambda;
    let s = Complex::new(0.0, kappa * SPEED);
    let h = -K1 * s * s * s / ((MU * s * s + K1) * (s * s + C * s + K2) + (C * s + K2) * s * s);
    let a_eff = a * sinc(kappa * base / 2.0) * sinc(kappa * dx / 2.0);
    1000.0 * 2.0 / PI * h.norm() * a_eff / SPEED
}

fn sine_profile(lambda: f64, a: f64, dx: f64, length: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (length / dx).round() as usize + 1;
    let stations: Vec<f64> = (0..n).map(|j| j as f64 * dx).collect();
    let elevations = stations
        .iter()
        .map(|&x| a * (2.0 * PI * x / lambda).sin())
        .collect();
    (stations, elevations)
}

/// Checks every 100 m interval after the start-up transient (the golden car's
/// slowest mode, the body at ~1.3 Hz with ~40 % damping, decays by e⁻¹⁰ within
/// 200 m). Each interval holds whole periods of the sine.
fn check_sine(lambda: f64, dx: f64, base: f64, tolerance: f64) {
    let a = 0.005;
    let (stations, elevations) = sine_profile(lambda, a, dx, 600.0);
    let expected = analytic_sine_iri(lambda, a, dx, base);
    let report = iri_profile(&stations, &elevations, 100.0).unwrap();
    for interval in report
        .intervals
        .iter()
        .filter(|i| i.start >= 200.0 && i.complete)
    {
        let rel = (interval.iri - expected).abs() / expected;
        assert!(
            rel <= tolerance,
            "λ = {lambda} m, dx = {dx} m, [{}, {}): IRI {} vs analytic {expected} m/km ({rel:e})",
            interval.start,
            interval.end,
            interval.iri
        );
    }
}

#[test]
fn long_sines_match_golden_car_gain_without_smoothing() {
    // dx = 0.25 m: no moving average. The remaining deviations from the analytic
    // value are the sampled mean of |sin| over N = λ/dx samples per period
    // (the Fourier series of |sin| bounds its relative error by
    // Σ_j 2/(j²N²) = π²/(3N²): 3.3e-4 at λ = 25 m, 8e-5 at 50 m) and the slope
    // images at 2π/dx ± κ (below 1e-4 for λ ≥ 25 m); hence 5e-4.
    for lambda in [25.0, 50.0] {
        check_sine(lambda, 0.25, 0.25, 5e-4);
    }
}

#[test]
fn sines_match_golden_car_gain_through_the_moving_average() {
    // dx = 0.01 m, so the 250 mm moving average (k = 25) is active. With N ≥ 200
    // samples per period the sampled |sin| mean is within π²/(3N²) ≤ 8.2e-5 of
    // 2/π and the images at 2π/dx are negligible, so the analytic gain
    // including the moving average's sinc(κ·0.125 m) must hold to 1e-4.
    let stream = IriStream::new(0.0, 0.01, 100.0).unwrap();
    assert_eq!(stream.moving_average_samples(), 25);
    for lambda in [2.0, 4.0, 5.0, 10.0, 20.0, 25.0] {
        check_sine(lambda, 0.01, BASE_LENGTH, 1e-4);
    }
}

/// Linear interpolation of the TP46 profile onto a finer grid.
fn resample(t: &Tp46, dx: f64) -> (Vec<f64>, Vec<f64>) {
    let coarse = t.stations[1] - t.stations[0];
    let n = ((t.stations.last().unwrap() - t.stations[0]) / dx).round() as usize + 1;
    let stations: Vec<f64> = (0..n).map(|j| j as f64 * dx).collect();
    let elevations = stations
        .iter()
        .map(|&x| {
            let i = ((x / coarse).floor() as usize).min(t.stations.len() - 2);
            let w = (x - t.stations[i]) / coarse;
            t.elevations[i] * (1.0 - w) + t.elevations[i + 1] * w
        })
        .collect();
    (stations, elevations)
}

#[test]
fn finer_spacing_through_moving_average_gives_close_to_the_same_iri() {
    // The TP46 road is piecewise linear with its kinks on the 0.25 m grid, so at
    // 0.25 m the slope input is the road's exact slope. Resampled at 0.05 m the
    // 250 mm moving average (k = 5) is active and smooths that slope over
    // 0.25 m, multiplying the road's content at wavenumber κ by sinc(κ·0.125 m).
    // At the wheel-hop wavelength (≈ 2.2 m at 80 km/h), the shortest the golden
    // car responds to strongly, that factor is 0.979, so the cumulative IRI may
    // differ by up to 2 %, once the bump has been entered (from 2 m on; before
    // that both are a few steps of a small transient).
    let t = tp46();
    let (stations, elevations) = resample(&t, 0.05);
    let fine = per_step(&stations, &elevations);
    let coarse = per_step(&t.stations, &t.elevations);
    // The fine run stops 0.2 m early: the moving average's look-ahead.
    assert_eq!(fine.len(), coarse.len());
    assert!(!fine.last().unwrap().complete);
    assert_eq!(fine.last().unwrap().steps, 1);
    assert!((fine.last().unwrap().end - 29.8).abs() < 1e-9);
    let (mut sum_fine, mut sum_coarse, mut steps_fine) = (0.0, 0.0, 0);
    for (f, c) in fine.iter().zip(&coarse) {
        sum_fine += f.iri * f.steps as f64;
        steps_fine += f.steps;
        sum_coarse += c.iri;
        if c.end >= 2.0 && f.complete {
            assert_eq!(f.steps, 5);
            let cumulative_fine = sum_fine / steps_fine as f64;
            let cumulative_coarse = sum_coarse * 5.0 / steps_fine as f64;
            let rel = (cumulative_fine / cumulative_coarse - 1.0).abs();
            assert!(
                rel <= 0.02,
                "to {} m: {cumulative_fine} m/km at 0.05 m vs {cumulative_coarse} m/km at 0.25 m",
                c.end
            );
        }
    }
}

#[test]
fn streaming_in_chunks_equals_one_pass() {
    let (stations, elevations) = rough_profile(4001, 0.05);
    let whole = iri_profile(&stations, &elevations, 20.0).unwrap();
    let mut stream = IriStream::new(0.0, 0.05, 20.0).unwrap();
    let mut intervals = Vec::new();
    let mut sink = |i: IriInterval| intervals.push(i);
    for &y in &elevations {
        stream.push(y, &mut sink).unwrap();
    }
    let overall = stream.finish(&mut sink).unwrap();
    assert_eq!(overall, whole.overall);
    assert_eq!(intervals, whole.intervals);
    assert_eq!(intervals.len(), 10);
}

#[test]
fn bad_profiles_are_reported() {
    let (stations, elevations) = rough_profile(100, 0.25);
    // 99 steps of 0.25 m = 24.75 m is fine; 40 samples (9.75 m) is too short.
    assert!(matches!(
        iri_profile(&stations[..40], &elevations[..40], 10.0),
        Err(IriError::ProfileTooShort {
            samples: 40,
            required,
            ..
        }) if (required - 11.0).abs() < 1e-12
    ));
    let mut gap = stations.clone();
    for x in &mut gap[50..] {
        *x += 0.25;
    }
    let gap_result = iri_profile(&gap, &elevations, 10.0);
    assert!(
        matches!(
            gap_result,
            Err(IriError::NonUniformSpacing { sample: 50, .. })
        ),
        "{gap_result:?}"
    );
    let mut holed = elevations.clone();
    holed[70] = f64::NAN;
    assert!(matches!(
        iri_profile(&stations, &holed, 10.0),
        Err(IriError::NonFiniteElevation { sample: 70, station, .. }) if (station - 17.5).abs() < 1e-12
    ));
    assert!(matches!(
        iri_profile(&stations, &elevations[..99], 10.0),
        Err(IriError::LengthMismatch { .. })
    ));
    assert!(matches!(
        IriStream::new(0.0, 0.0, 10.0),
        Err(IriError::InvalidSpacing { .. })
    ));
    assert!(IriStream::new(0.0, 0.25, -1.0).is_err());
}

/// The shipped TP46 file (`station_m,elevation_mm,…`) is rated by `twincar iri` as shipped, its
/// columns picked on the command line by name or by number, and matches the published table.
#[test]
fn iri_command_reads_the_tp46_file_as_shipped() {
    let t = tp46();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/roads/tp46/tp46_triangle_bump_iri.csv"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("iri.csv");
    for left in ["elevation_mm", "1"] {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_twincar"))
            .args(["iri", path, "--distance", "station_m", "--left", left])
            .args(["--units", "mm", "--interval", "10", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("start [m],end [m],iri [m/km]"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 3);
        // The first interval's IRI is the table's cumulative value at 10 m.
        assert_eq!(rows[0][..2], [0.0, 10.0]);
        let expected = t.cumulative[40].unwrap();
        assert!(
            (rows[0][2] - expected).abs() <= 1e-4,
            "{} vs {expected}",
            rows[0][2]
        );
    }
    // Without the options, the header is refused with the way to pick columns.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(["iri", path, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        stderr.contains("line 1") && stderr.contains("--distance"),
        "{stderr}"
    );
}
