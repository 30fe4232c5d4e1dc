//! How often the simulated demonstrator ties the overhand knot from each start layout
//! (`lfd_sim::layout`): for layout seeds FIRST..FIRST+N, lays the rope out, runs the overhand
//! script with a trace, and prints the layout's kind and the judge's verdict (as left and after
//! the tightening test), then the count per kind. With `--straighten` the hands first lay the
//! rope straight (the recovery script, `RecoveryScript`), as a person would before tying.
//!
//! ```text
//! cargo run --release -p lfd_demonstrator --example layout_demos -- [--straighten] [FIRST] [N]
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;

use lfd_demonstrator::recovery::RecoveryScript;
use lfd_demonstrator::scenes::{settled_along, StartLayout};
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, SimBackend,
};
use lfd_robot::RobotModel;
use lfd_sim::layout::layout;
use lfd_sim::scenario::Workspace;
use lfd_sim::sim::SimParams;
use lfd_sim::world::TableParams;

fn main() {
    let straighten = std::env::args().any(|a| a == "--straighten");
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter(|a| a != "--straighten")
        .map(|a| a.parse().expect("FIRST and N are integers"))
        .collect();
    let (first, n) = (
        args.first().copied().unwrap_or(0),
        args.get(1).copied().unwrap_or(12),
    );
    let model =
        RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
            .unwrap();
    let params = SimParams::default();
    let mut tally: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for seed in first..first + n {
        let l = layout(
            seed,
            &params.rope,
            &TableParams::default(),
            &Workspace::reach(),
        )
        .unwrap();
        let sim = settled_along(params, model.clone(), &l.shape, seed).unwrap();
        let planner = MotionPlanner::new(model.clone(), MotionParams::default()).unwrap();
        let mut hands = Demonstrator::new(SimBackend::new(sim), planner);
        if straighten {
            if let Err(e) = hands.run(&mut RecoveryScript::new(StartLayout::default())) {
                println!("layout {seed} ({}): straightening failed: {e}", l.kind);
            }
        }
        let r = tie_traced(&mut hands, &mut OverhandScript::new(KnotParams::default()));
        let (line, tied) = match &r {
            Ok(d) => (
                format!(
                    "{} as left, {} tightened, {} segments",
                    d.verdict.kind,
                    d.verdict.tightened_kind,
                    d.segments()
                ),
                d.verdict.is_trefoil(),
            ),
            Err(e) => (format!("failed: {e}"), false),
        };
        println!("layout {seed} ({}): {line}", l.kind);
        let t = tally.entry(l.kind.to_string()).or_default();
        t.0 += usize::from(tied);
        t.1 += 1;
    }
    for (kind, (tied, all)) in &tally {
        println!("{kind}: {tied}/{all} tied");
    }
}
