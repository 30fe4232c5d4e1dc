//! Perception speed: one 640×480 XYZRGB frame (307 200 points) through the whole rope
//! extraction (target ≤ 10 ms on one core).

use criterion::{criterion_group, criterion_main, Criterion};
use lfd_perception::synth::{render_frame, SceneSpec};
use lfd_perception::{extract_rope, PerceptionParams};

fn bench(c: &mut Criterion) {
    let frame = render_frame(&SceneSpec::default());
    let params = PerceptionParams::red_rope();
    let mut g = c.benchmark_group("perception");
    g.bench_function("extract_rope_640x480", |b| {
        b.iter(|| extract_rope(&frame.cloud, &frame.base_from_camera, &params))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
