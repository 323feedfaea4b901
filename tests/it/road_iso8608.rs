//! ISO 8608 roads: generated roads carry the PSD they were asked for (variance, fitted class and
//! waviness), and the path relations hold.

use twincar::road::iso8608::{
    self, class_named, classify, psd_integral, Coherence, Iso8608, PathRelation,
};

fn road(class: &str, seed: u64, paths: PathRelation) -> Iso8608 {
    Iso8608 {
        gd_n0: class_named(class).unwrap().mean,
        waviness: 2.0,
        length: 2000.0,
        spacing: 0.1,
        seed,
        band: iso8608::BAND,
        paths,
    }
}

fn variance(z: &[f64]) -> f64 {
    let m = z.iter().sum::<f64>() / z.len() as f64;
    z.iter().map(|v| (v - m).powi(2)).sum::<f64>() / z.len() as f64
}

#[test]
fn class_boundaries_follow_the_standard() {
    // ISO 8608 Table: class A up to 32e-6 m³, each class a factor 4 wider, H from 131072e-6.
    let c = iso8608::classes();
    assert_eq!(c[0].letter, 'A');
    assert!((c[0].upper - 32e-6).abs() < 1e-18);
    assert!((c[1].mean - 64e-6).abs() < 1e-18);
    assert!((c[2].lower - 128e-6).abs() < 1e-18 && (c[2].upper - 512e-6).abs() < 1e-18);
    assert!((c[7].lower - 131_072e-6).abs() < 1e-15);
    assert_eq!(iso8608::class_of(300e-6).letter, 'C');
    assert_eq!(iso8608::class_of(1e-6).letter, 'A');
    assert_eq!(iso8608::class_of(1.0).letter, 'H');
}

#[test]
fn variance_is_the_integral_of_the_psd() {
    let r = road("C", 7, PathRelation::Independent);
    let p = r.generate();
    let n = p.len() - 1; // the last sample closes the period
    let period = n as f64 * r.spacing;
    // Harmonics k/P for k in [ceil(0.011·P), floor(2.83·P)], each carrying its cell of width 1/P.
    let k_lo = (0.011 * period).ceil();
    let k_hi = (2.83 * period).floor();
    let integral = psd_integral(r.gd_n0, 2.0, (k_lo - 0.5) / period, (k_hi + 0.5) / period);
    for z in [&p.left[..n], &p.right[..n]] {
        let v = variance(z);
        assert!(
            (v / integral - 1.0).abs() < 1e-9,
            "variance {v}, integral {integral}"
        );
    }
}

#[test]
fn generated_roads_recover_their_class_and_waviness() {
    for class in ["B", "C", "D"] {
        for seed in [1, 2, 3, 4] {
            let p = road(class, seed, PathRelation::Identical).generate();
            let (_, fit) = classify(&p.left, 0.1).unwrap();
            assert_eq!(
                fit.class.letter.to_string(),
                class,
                "seed {seed}: Gd(n0) = {}",
                fit.gd_n0
            );
            let ratio = fit.gd_n0 / class_named(class).unwrap().mean;
            assert!(
                (0.8..1.25).contains(&ratio),
                "{class} seed {seed}: Gd ratio {ratio}"
            );
            assert!(
                (fit.waviness - 2.0).abs() < 0.1,
                "{class} seed {seed}: w = {}",
                fit.waviness
            );
        }
    }
}

#[test]
fn other_waviness_is_recovered() {
    let r = Iso8608 {
        waviness: 2.5,
        gd_n0: 1e-4,
        ..road("C", 11, PathRelation::Identical)
    };
    let (_, fit) = classify(&r.generate().left, 0.1).unwrap();
    assert!((fit.waviness - 2.5).abs() < 0.1, "w = {}", fit.waviness);
}

#[test]
fn path_relations() {
    let same = road("C", 5, PathRelation::Identical).generate();
    assert_eq!(same.left, same.right);
    let again = road("C", 5, PathRelation::Identical).generate();
    assert_eq!(same, again, "a seed gives the same road");
    assert_ne!(
        road("C", 6, PathRelation::Identical).generate().left,
        same.left
    );

    // Independent paths: uncorrelated (|ρ| small for 2000 m of road).
    let ind = road("C", 5, PathRelation::Independent).generate();
    assert_eq!(
        ind.left, same.left,
        "the left path does not depend on the right's relation"
    );
    let rho = correlation(&ind.left, &ind.right);
    assert!(rho.abs() < 0.2, "ρ = {rho}");

    // Coherent paths keep the PSD (same variance by construction of γ·L + √(1−γ²)·I) and the
    // correlation lies between the two extremes.
    let coh = road(
        "C",
        5,
        PathRelation::Coherent {
            track: 1.5,
            model: Coherence::Isotropic,
        },
    )
    .generate();
    let rho = correlation(&coh.left, &coh.right);
    assert!(rho > 0.5 && rho < 1.0, "ρ = {rho}");
    let v = (variance(&coh.left), variance(&coh.right));
    assert!((v.1 / v.0 - 1.0).abs() < 0.1);
}

#[test]
fn isotropic_coherence_for_w2_is_x_k1() {
    // For w = 2, γ(n) = x·K1(x) with x = 2π·n·B; K1(1) = 0.6019072301972346 (A&S table 9.8).
    let n = 1.0 / (2.0 * std::f64::consts::PI * 1.5);
    let g = Coherence::Isotropic.at(n, 1.5, 2.0);
    assert!((g - 0.601_907_230_197_234_6).abs() < 1e-10, "{g}");
    assert!((Coherence::Isotropic.at(1e-9, 1.5, 2.0) - 1.0).abs() < 1e-6);
    let e = Coherence::Exponential { decay: 2.0 }.at(0.5, 1.5, 2.0);
    assert!((e - (-1.5f64).exp()).abs() < 1e-15);
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (
        a.iter().sum::<f64>() / a.len() as f64,
        b.iter().sum::<f64>() / b.len() as f64,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

/// γ(n) for any w from its definition: the cross-spectrum of two tracks B apart on an isotropic
/// surface over the track PSD, ∫(1+s²)^−(w+1)/2·cos(x·s) ds / ∫(1+s²)^−(w+1)/2 ds, x = 2π·n·B,
/// by direct quadrature (independent of the Bessel-function form the library uses).
#[test]
fn isotropic_coherence_matches_its_definition() {
    let w: f64 = 2.5;
    let (track, n) = (1.5, 0.08);
    let x = 2.0 * std::f64::consts::PI * n * track;
    let (h, s_max) = (1e-3, 400.0);
    let (mut num, mut den) = (0.0, 0.0);
    let mut s: f64 = 0.0;
    while s < s_max {
        let f = (1.0 + s * s).powf(-(w + 1.0) / 2.0);
        let weight = if s == 0.0 { 0.5 } else { 1.0 };
        num += weight * f * (x * s).cos();
        den += weight * f;
        s += h;
    }
    let expected = num / den;
    let got = Coherence::Isotropic.at(n, track, w);
    assert!(
        (got - expected).abs() < 1e-5,
        "γ = {got}, quadrature {expected}"
    );
}
