//! Diagnostic (not a test): does the perturbed start trace as one open curve?
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
use lfd_msgs::point_cloud2;
use lfd_registration::rope::{trace_rope, RopeTraceParams};
use lfd_trial::eval::*;
use lfd_trial::in_process::{look_at, LookMode};

fn main() {
    let d: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.10);
    let setup = InProcessSetup::new(std::path::Path::new("urdf/pr2.urdf")).unwrap();
    let lib = in_process_library(&setup, &LibrarySource::Traced { seed: 1 }).unwrap();
    let SharedLibrary::Traced(segs) = &lib else { panic!() };
    let look0 = &segs[0].look_points;
    println!("library look 0: {} points, traced {:?}", look0.len(), trace_rope(look0, &RopeTraceParams::default()).map(|c| c.length()));
    for seed in 1..=20u64 {
        let mut sim = lfd_demonstrator::scenes::StartState::Standard.sim(setup.sim, setup.model.clone(), seed).unwrap();
        let p = sim.params.rope;
        let shape = lfd_trial::straight_start(p.length, p.radius);
        lfd_sim::node::handle_reset(&mut sim, &lfd_msgs::sim::SimResetRequest::along(&shape, seed as i64));
        let req = lfd_msgs::sim::SimPerturbRequest { distance: d, points: 5, seed: seed as i64, settle_time: 0.0 };
        lfd_sim::node::handle_perturb(&mut sim, &req, d, PERTURB_SETTLE);
        let cloud = point_cloud2::decode(&look_at(&sim, LookMode::Camera, &setup.perception).unwrap().cloud).unwrap().points;
        let t = trace_rope(&cloud, &RopeTraceParams::default());
        let (reg, used) = lfd_registration::rope::register_rope_aware(look0, &cloud, &lfd_registration::RpmParams::transfer(), &RopeTraceParams::default()).unwrap();
        let q = reg.forward.apply(&[0.600, -0.125, 0.743]);
        let n = sim.world.rope.x[26];
        println!("  rope-aware {used}: pin grasp -> ({:.3}, {:.3}), node 26 at ({:.3}, {:.3}), node 54 at ({:.3}, {:.3})", q[0], q[1], n.x, n.y, sim.world.rope.x[54].x, sim.world.rope.x[54].y);
        println!("seed {seed}: {} points, traced {:?}, min self distance {:.4}", cloud.len(), t.map(|c| c.length()), sim.world.rope.min_nonneighbour_distance());
    }
}
