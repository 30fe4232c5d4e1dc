//! Diagnostic (not a test): after a trial that ended with "no rope in view", where is the rope
//! and does perception see it once the arms are back at their start?
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
use lfd_trial::eval::*;
use lfd_trial::in_process::{look_at, LookMode};

struct L;
impl log::Log for L {
    fn enabled(&self, m: &log::Metadata) -> bool { m.level() <= log::Level::Info && m.target().starts_with("lfd") }
    fn log(&self, r: &log::Record) { if self.enabled(r.metadata()) { eprintln!("{} {}", r.level(), r.args()); } }
    fn flush(&self) {}
}
fn main() {
    log::set_logger(&L).unwrap();
    log::set_max_level(log::LevelFilter::Info);
    let seed: u64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(3);
    let setup = InProcessSetup::new(std::path::Path::new("urdf/pr2.urdf")).unwrap();
    let lib = in_process_library(&setup, &LibrarySource::Traced { seed: 1 }).unwrap();
    let mut r = InProcessRunner::new(setup.clone(), &lib).unwrap();
    let rec = r.run(&TrialSpec { knot: "overhand".into(), d_pert: 0.10, seed }).unwrap();
    println!("{:?} {}", rec.steps.iter().map(|s| s.segment_index).collect::<Vec<_>>(), rec.message);
    let mut sim = r.sim();
    let c = sim.world.rope.x.iter().sum::<nalgebra::Vector3<f64>>() / sim.world.rope.x.len() as f64;
    println!("rope centroid {c:?}");
    for a in lfd_robot::pr2::Arm::BOTH { println!("{a:?} tool at {:?}", sim.robot.tool_pose(a).translation.vector); }
    println!("look now: {:?}", look_at(&sim, LookMode::Camera, &setup.perception).map(|l| l.num_points));
    sim.reset_robot();
    println!("arms at start: {:?}", look_at(&sim, LookMode::Camera, &setup.perception).map(|l| l.num_points));
}
