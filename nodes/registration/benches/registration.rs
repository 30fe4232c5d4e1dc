//! Registration speed: one transfer-setting registration at N = 100, 200, 400, and ranking one
//! N = 200 scene against the 148-demo bench library.
//!
//! Run: `cargo bench -p lfd_registration` (single registrations are single-threaded; the
//! ranking uses every core rayon sees — set `RAYON_NUM_THREADS` to pin it).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lfd_registration::{register, register_prepared, DemoRanker, PreparedCloud, RpmParams};

fn pair(n: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let p = lfd_cloud::synth::make_pair(1000 * n as u64, n);
    (p.src.points, p.tgt.points)
}

fn bench_transfer(c: &mut Criterion) {
    let params = RpmParams::transfer();
    let mut g = c.benchmark_group("transfer_registration");
    g.sample_size(20);
    for n in [100usize, 200, 400] {
        let (src, tgt) = pair(n);
        // Everything: both clouds prepared (eigendecompositions) and 50 iterations.
        g.bench_with_input(BenchmarkId::new("full", n), &n, |b, _| {
            b.iter(|| register(&src, &tgt, &params).map(|r| r.cost.total))
        });
        // The demo's preparation done in advance (as the demo library caches it).
        let demo = PreparedCloud::new("demo", &src, params.scaling).map_err(|e| e.to_string());
        if let Ok(demo) = demo {
            g.bench_with_input(BenchmarkId::new("demo_prepared", n), &n, |b, _| {
                b.iter(|| {
                    PreparedCloud::new("scene", &tgt, params.scaling)
                        .and_then(|s| register_prepared(&demo, &s, &params))
                        .map(|r| r.cost.total)
                })
            });
        }
    }
    g.finish();
}

/// A cloud's points, metres.
type Points = Vec<[f64; 3]>;

/// The bench library's 148 demos and its scene, if the data is there.
fn library148() -> Option<(Vec<Points>, Points)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/library148");
    let read = |p: PathBuf| lfd_cloud::read_pcd(p).ok().map(|c| c.points);
    let demos: Option<Vec<_>> = (0..148)
        .map(|i| read(dir.join(format!("demos/demo{i:03}.pcd"))))
        .collect();
    Some((demos?, read(dir.join("scene.pcd"))?))
}

fn bench_rank(c: &mut Criterion) {
    let Some((demos, scene)) = library148() else {
        eprintln!("tests/data/library148 missing; skipping the ranking benchmark");
        return;
    };
    let ranker = match DemoRanker::new(&demos, RpmParams::cost()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("cannot prepare the library: {e}");
            return;
        }
    };
    let mut g = c.benchmark_group("rank");
    g.sample_size(10);
    // Demos prepared once (as the demo library node keeps them); the scene is prepared and
    // registered against all 148 inside the measurement.
    g.bench_function("148_demos_n200", |b| {
        b.iter(|| ranker.rank(&scene).map(|r| r[0].index))
    });
    g.finish();
}

criterion_group!(benches, bench_transfer, bench_rank);
criterion_main!(benches);
