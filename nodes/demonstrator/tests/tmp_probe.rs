#![allow(clippy::unwrap_used, missing_docs)]
use lfd_demonstrator::scenes::{StartLayout, StartState};
use lfd_demonstrator::*;
use lfd_robot::RobotModel;
use lfd_sim::sim::{Sim, SimParams};
#[test]
#[ignore]
fn lat() {
    let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    let lat: Vec<f64> = std::env::var("LAT").unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    let n: usize = std::env::var("N").map(|s| s.parse().unwrap()).unwrap_or(1);
    let jobs: Vec<(f64, usize)> = lat.iter().flat_map(|&l| (0..n).map(move |k| (l, k))).collect();
    std::thread::scope(|sc| {
        for ch in jobs.chunks(jobs.len().div_ceil(2)) {
            let model = model.clone();
            sc.spawn(move || for &(l, k) in ch {
                let st = StartState::series("moved", k, 7, 0.0).unwrap();
                let params = SimParams::default();
                let shape = st.shape(&StartLayout::default(), 1.0, 0.005);
                let mut sim = Sim::new(params, model.clone(), &shape, 1).unwrap();
                sim.step(0.5);
                let mut b = SimBackend::new(sim);
                b.latency = l;
                let mut d = Demonstrator::new(b, Planner::new(model.clone(), PlannerParams::default()).unwrap());
                let lac: usize = std::env::var("LAC").map(|s| s.parse().unwrap()).unwrap_or(3);
                let r = d.run(&mut OverhandScript::new(KnotParams { lift_after_crossing: lac, ..KnotParams::default() })).map(|_| ());
                let v = d.backend.judge().unwrap();
                println!("latency {l} k {k}: {:?} {}", r.err().map(|e| e.to_string()), v.kind);
            });
        }
    });
}

#[test]
#[ignore]
fn snap() {
    use lfd_demonstrator::Script;
    let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    let l: f64 = std::env::var("LAT").unwrap().parse().unwrap();
    let params = SimParams::default();
    let shape = StartState::Standard.shape(&StartLayout::default(), 1.0, 0.005);
    let mut sim = Sim::new(params, model.clone(), &shape, 1).unwrap();
    sim.step(0.5);
    let mut b = SimBackend::new(sim);
    b.latency = l;
    let mut d = Demonstrator::new(b, Planner::new(model.clone(), PlannerParams::default()).unwrap());
    let mut sc = OverhandScript::new(KnotParams::default());
    let mut rep = RunReport::default();
    for ph in 0..2 {
        let rs = d.backend.rope().unwrap();
        let steps = sc.next_phase(&rs).unwrap().unwrap();
        let mut shots = Vec::new();
        for st in &steps {
            d.run_steps(std::slice::from_ref(st), ph, &mut rep).unwrap();
            shots.push(lfd_sim::render::snapshot_at(&d.backend.sim.world, [0.62, 0.0, 0.75], 0.22, 240));
        }
        let cols = 7;
        let rows = shots.len().div_ceil(cols);
        let mut sheet = lfd_sim::render::Image::new(cols * 240, rows * 240, [255, 255, 255]);
        for (i, im) in shots.iter().enumerate() { sheet.paste(im, (i % cols) * 240, (i / cols) * 240); }
        sheet.write_png(format!("/tmp/snap/lat{l}_phase{ph}.png")).unwrap();
    }
}

#[test]
#[ignore]
fn bisect() {
    use lfd_demonstrator::Script;
    let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    let target: usize = std::env::var("PH").unwrap().parse().unwrap();
    let range: Vec<usize> = std::env::var("STEPS").map(|s| s.split('-').map(|x| x.parse().unwrap()).collect()).unwrap_or(vec![0, 100]);
    for k in 0..3 {
        let st = StartState::series("moved", k, 7, 0.0).unwrap();
        let shape = st.shape(&StartLayout::default(), 1.0, 0.005);
        let mut sim = Sim::new(SimParams::default(), model.clone(), &shape, 1).unwrap();
        sim.step(0.5);
        let mut d = Demonstrator::new(SimBackend::new(sim), Planner::new(model.clone(), PlannerParams::default()).unwrap());
        let mut sc = OverhandScript::new(KnotParams::default());
        let mut rep = RunReport::default();
        let mut ph = 0;
        while let Some(steps) = sc.next_phase(&d.backend.rope().unwrap()).unwrap() {
            for (i, stp) in steps.iter().enumerate() {
                d.backend.latency = if ph == target && i >= range[0] && i <= range[1] { 0.1 } else { 0.0 };
                d.run_steps(std::slice::from_ref(stp), ph, &mut rep).unwrap();
            }
            ph += 1;
        }
        println!("k {k} latency in phase {target} steps {range:?}: {}", d.backend.judge().unwrap().kind);
    }
}
