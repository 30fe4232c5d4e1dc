//! Diagnostic (not a test): how far the registration maps the demonstrated rope's nodes from
//! where those nodes lie in a perturbed scene, TPS-RPM against the rope-aware fit.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
use lfd_demonstrator::scenes::StartState;
use lfd_msgs::point_cloud2;
use lfd_perception::PerceptionParams;
use lfd_registration::rope::{fit_along_rope, trace_rope, RopeTraceParams};
use lfd_registration::{register, FitParams, RpmParams};
use lfd_robot::RobotModel;
use lfd_sim::scenario::Perturbation;
use lfd_sim::sim::SimParams;
use lfd_trial::in_process::{look_at, LookMode};

fn main() {
    let d: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.10);
    let bend: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-4);
    let model = RobotModel::from_urdf_file("urdf/pr2.urdf").unwrap();
    let perception = PerceptionParams::default();
    let demo = StartState::Standard
        .sim(SimParams::default(), model.clone(), 1)
        .unwrap();
    let demo_cloud =
        point_cloud2::decode(&look_at(&demo, LookMode::Camera, &perception).unwrap().cloud)
            .unwrap()
            .points;
    let tp = RopeTraceParams::default();
    let src = trace_rope(&demo_cloud, &tp);
    println!(
        "demo cloud {} points, traced {:?}",
        demo_cloud.len(),
        src.as_ref().map(|c| c.length())
    );
    for seed in 1..=10u64 {
        let mut sim = StartState::Standard
            .sim(SimParams::default(), model.clone(), seed)
            .unwrap();
        sim.perturb(
            &Perturbation {
                distance: d,
                ..Default::default()
            },
            seed,
        )
        .unwrap();
        sim.step(0.5);
        let cloud =
            point_cloud2::decode(&look_at(&sim, LookMode::Camera, &perception).unwrap().cloud)
                .unwrap()
                .points;
        let err = |f: &lfd_registration::Tps| {
            let e: Vec<f64> = demo
                .world
                .rope
                .x
                .iter()
                .zip(&sim.world.rope.x)
                .map(|(a, b)| {
                    let q = f.apply(&[a.x, a.y, a.z]);
                    ((q[0] - b.x).powi(2) + (q[1] - b.y).powi(2)).sqrt()
                })
                .collect();
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            (mean, e.iter().cloned().fold(0.0, f64::max), e[26], e[78])
        };
        let rpm = register(&demo_cloud, &cloud, &RpmParams::transfer()).unwrap();
        let (m, mx, g26, g78) = err(&rpm.forward);
        print!(
            "seed {seed}: rpm mean {:.1} max {:.1} n26 {:.1} n78 {:.1} mm",
            m * 1e3,
            mx * 1e3,
            g26 * 1e3,
            g78 * 1e3
        );
        match (&src, trace_rope(&cloud, &tp)) {
            (Some(s), Some(t)) => {
                let f = fit_along_rope(
                    s,
                    &t,
                    60,
                    &FitParams {
                        bend,
                        rot_reg: [1e-4, 1e-4, 0.1],
                    },
                )
                .unwrap();
                let (m, mx, g26, g78) = err(&f);
                println!(
                    " | rope (len {:.3}) mean {:.1} max {:.1} n26 {:.1} n78 {:.1} mm",
                    t.length(),
                    m * 1e3,
                    mx * 1e3,
                    g26 * 1e3,
                    g78 * 1e3
                );
            }
            _ => println!(" | rope: not traced"),
        }
    }
}
