//! Streaming IRI throughput over one million profile samples.
//! Target: at least 20 million samples/s per core (criterion's `thrpt`).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::f64::consts::PI;
use std::hint::black_box;
use twincar::indices::iri::{IriInterval, IriStream};

const SAMPLES: usize = 1_000_000;

fn profile(spacing: f64) -> Vec<f64> {
    (0..SAMPLES)
        .map(|j| {
            let x = j as f64 * spacing;
            0.004 * (2.0 * PI * x / 7.3).sin() + 0.002 * (2.0 * PI * x / 2.1).sin() + 1e-3 * x
        })
        .collect()
}

fn streaming_iri(c: &mut Criterion) {
    let mut group = c.benchmark_group("iri");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    // 0.25 m: plain slope input; 0.05 m: through the 250 mm moving average.
    for spacing in [0.25, 0.05] {
        let elevations = profile(spacing);
        group.bench_function(format!("stream_1M_samples_dx_{spacing}m"), |b| {
            b.iter(|| {
                let mut stream = IriStream::new(0.0, spacing, 100.0).unwrap();
                let mut sum = 0.0;
                let mut sink = |i: IriInterval| sum += i.iri;
                for &y in black_box(&elevations) {
                    stream.push(y, &mut sink).unwrap();
                }
                let overall = stream.finish(&mut sink).unwrap();
                black_box((sum, overall))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, streaming_iri);
criterion_main!(benches);
