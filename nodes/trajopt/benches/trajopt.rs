//! Trajectory optimization speed on the synthetic PR2 sweeps of `lfd_trajopt::scenario`
//! (initial trajectory off by 0.15 rad, table present, default options): one arm at 40 and
//! 100 steps, two arms at 50 steps, and one arm whose middle targets push 0.45 m down into
//! the table (partly unreachable: the margin holds, the error remains).
//!
//! Run: `cargo bench -p lfd_trajopt -- --warm-up-time 1 --measurement-time 3`
//! (the per-step evaluation uses every core rayon sees; `RAYON_NUM_THREADS` pins it).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use lfd_robot::RobotModel;
use lfd_trajopt::{optimize, scenario, ScoOptions};

fn bench(c: &mut Criterion) {
    let model =
        RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
            .unwrap();
    let opts = ScoOptions::default();
    let mut g = c.benchmark_group("trajopt");
    g.sample_size(10);
    let table = || vec![scenario::table().unwrap()];
    for (name, arms, steps) in [
        ("right_arm_40_steps", vec!["right"], 40usize),
        ("right_arm_100_steps", vec!["right"], 100),
        ("two_arms_50_steps", vec!["right", "left"], 50),
    ] {
        let (p, _) = scenario::sweep(&model, &arms, steps, 0.15, table()).unwrap();
        let r = optimize(&model, &p, &opts).unwrap();
        eprintln!(
            "{name}: {} QPs, max position error {:.2e} m, status {:?}",
            r.qp_solves,
            r.arms
                .iter()
                .map(|a| a.max_position_error)
                .fold(0.0, f64::max),
            r.status
        );
        g.bench_function(name, |b| {
            b.iter(|| optimize(&model, &p, &opts).unwrap().cost)
        });
    }
    let (mut p, _) = scenario::sweep(&model, &["right"], 40, 0.15, table()).unwrap();
    scenario::push_down(&mut p, 0, 0.45);
    let r = optimize(&model, &p, &opts).unwrap();
    eprintln!(
        "push_into_table_40_steps: {} QPs, min distance {:.5} m, max position error {:.3} m",
        r.qp_solves, r.min_distance, r.arms[0].max_position_error
    );
    g.bench_function("push_into_table_40_steps", |b| {
        b.iter(|| optimize(&model, &p, &opts).unwrap().cost)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
