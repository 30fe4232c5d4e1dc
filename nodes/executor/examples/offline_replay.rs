//! The executor's treatment of a demonstration, in-process and without DDS, to see which stage
//! loses what: ties the overhand knot with the simulated demonstrator (traced at the control
//! rate, cut where the recorder cuts), then replays it segment by segment from the same start
//! the way `executor_node` does — samples at `--rate` Hz, mini-segments at gripper events
//! ([`split_mini_segments`]), grippers as demonstrated, trajopt on the moving arms
//! ([`plan_request`] → `lfd_trajopt::node::handle_plan`, the trajopt node's settings of the
//! simulated launches) — with the tool poses either as demonstrated (`--transfer none`) or
//! transferred by TPS-RPM from the demonstration's rope to the rope as it lies
//! (`--transfer rope`: both ropes' nodes as the clouds, the transfer setting). Prints, after
//! every segment, how far the rope lies from the demonstrated one and the judge's verdict.
//!
//! ```text
//! cargo run -p lfd_executor --example offline_replay -- [--rate HZ] [--transfer none|rope|camera]
//!     [--resample RAD] [--pose-weight MU] [--max-waypoints N] [--plan trajopt|none]
//!     [--rot-reg R] [--seed N] [--d-pert METRES] [--slow FACTOR] [--damping D] [--friction MU]
//!     [--bending EI]
//!     [--end-node K] [--pin-node K] [--pull-node K] [--pull M] [--exit-margin M]
//!     [--loop-scale S] [--carry M] [--pick-open M] [--tail ACROSS,ALONG]
//!     [--drape-window N] [--drape-height M] [--drape-reach M] [--drape-open M] [--tip-back N]
//!     [--thread-height M]
//!     [--from SEGMENT] [--png PREFIX] [--demo-png PREFIX] [--view X,Y,HALF]
//!     [--demo-gauss] [--demo-nodes K,K,..] [--costs] [--verbose]
//! ```
//! The knot flags set the [`KnotParams`] of the same names (`--carry`: `carry_height`).
//! `--demo-gauss` prints, after every trajectory, gripper command and wait of the
//! demonstration, the nodes each gripper holds and the rope's Gauss code (`O2@31`: node 31
//! passes over crossing 2); `--demo-nodes` adds those nodes' positions and the grippers'.
//! `--png PREFIX` draws the replay after every mini-segment (`PREFIX_sS_mK.png`), the
//! demonstration's rope where it failed if it did (`PREFIX_demo_failed.png`) and the
//! demonstration at every segment's end (`PREFIX_sS_demo.png`), top beside front view;
//! `--demo-png PREFIX` draws the demonstration after every trajectory, gripper command and wait
//! (`PREFIX_NNN.png`); `--view X,Y,HALF` centres the pictures on (X, Y) and shows HALF metres
//! each way (default 0.6,0.0,0.35). `--verbose` prints every mini-segment: where each closing
//! gripper is sent (the nearest rope node to the transferred pose now, and to the demonstrated
//! pose then), the plan's summary and the nodes each gripper holds afterwards.
//! `--costs` prints, before every segment, the registration cost (the cost setting, camera
//! clouds) of the rope as it lies against the start of every demonstrated segment (the last
//! one the "done" state): the choice `FindNearestDemo` would make.
//! `--from SEGMENT` starts the replay where that segment of the demonstration starts: the rope
//! laid out along the demonstrated one there (as `/sim/reset` with that shape would), then
//! perturbed by `--d-pert`, and only the segments from that one on replayed.
//! `--transfer camera` renders both looks with the simulated camera and extracts the rope with
//! perception; `--plan none` executes the demonstration's joints at the waypoints instead of
//! trajopt's plan; `--seed` is the replay's camera-noise and perturbation seed; `--d-pert`
//! perturbs the replay's start rope (paper §5); `--slow` makes every scripted move and wait of
//! the demonstration that many times slower; `--damping`/`--friction`/`--bending` change the
//! rope model of both.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_demonstrator::scenes::{settled_along, StartState};
use lfd_demonstrator::traced::{tie_traced, TracedDemo};
use lfd_demonstrator::{
    Demonstrator, KnotParams, OverhandScript, Planner, PlannerParams, RobotBackend, SimBackend,
};
use lfd_executor::segment::{arm_trajectory, plan_request, split_mini_segments, waypoints};
use lfd_executor::{ArmConfig, DemoMotion};
use lfd_msgs::geometry_msgs::{Point, Pose, Quaternion};
use lfd_perception::{extract_rope, PerceptionParams};
use lfd_registration::{register, registration_cost, transfer_poses, RpmParams};
use lfd_robot::RobotModel;
use lfd_sim::robot::{JointTrajectory, TrajectoryPoint};
use lfd_sim::script::ScriptStep;
use lfd_sim::sim::{Sim, SimParams};
use lfd_trajopt::node::{handle_plan, obstacles_from_params, Planner as TrajoptPlanner};
use lfd_trajopt::ScoOptions;
use nalgebra::{Isometry3, Quaternion as NaQuaternion, Translation3, UnitQuaternion, Vector3};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

/// The simulator's settings, with `--damping`, `--friction` and `--bending`.
fn sim_params() -> SimParams {
    let mut params = SimParams::default();
    params.rope.damping = parsed("--damping", params.rope.damping);
    params.rope.contact_friction = parsed("--friction", params.rope.contact_friction);
    params.rope.bending_stiffness = parsed("--bending", params.rope.bending_stiffness);
    params
}

/// A settled simulator with the rope along `shape`, or in the standard start state.
fn fresh(seed: u64, shape: Option<&[[f64; 3]]>) -> SimBackend {
    let sim = match shape {
        Some(shape) => settled_along(sim_params(), model(), shape, seed),
        None => StartState::Standard.sim(sim_params(), model(), seed),
    };
    SimBackend::new(sim.unwrap())
}

fn arg(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .cloned()
        .unwrap_or_else(|| default.to_string())
}

/// The value after `name` parsed, or `default`.
fn parsed<T: std::str::FromStr + ToString>(name: &str, default: T) -> T
where
    T::Err: std::fmt::Debug,
{
    arg(name, &default.to_string()).parse().unwrap()
}

/// The comma-separated numbers after `name`, or those of `default`.
fn numbers(name: &str, default: &str) -> Vec<f64> {
    arg(name, default)
        .split(',')
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().unwrap())
        .collect()
}

/// With `--png PREFIX`, the rope of `world` (top beside front view) into `PREFIX_name.png`.
fn draw(png: &str, world: &lfd_sim::world::World, name: &str) {
    if !png.is_empty() {
        let v = numbers("--view", "0.6,0.0,0.35");
        lfd_sim::render::snapshot_at(world, [v[0], v[1], 0.75], v[2], 300)
            .write_png(format!("{png}_{name}.png"))
            .unwrap();
    }
}

fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}

fn to_pose(p: &Isometry3<f64>) -> Pose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    Pose {
        position: Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

fn to_iso(p: &Pose) -> Isometry3<f64> {
    let o = &p.orientation;
    Isometry3::from_parts(
        Translation3::new(p.position.x, p.position.y, p.position.z),
        UnitQuaternion::from_quaternion(NaQuaternion::new(o.w, o.x, o.y, o.z)),
    )
}

/// Segment `s` of `demo` as the demo library would hand it out (`GetDemo`), sampled at `rate`.
fn motion(demo: &TracedDemo, model: &RobotModel, s: usize, rate: f64) -> DemoMotion {
    let ks = demo.sampled(s, rate);
    let t0 = demo.trace[ks[0]].time;
    let frames = ["r_gripper_tool_frame", "l_gripper_tool_frame"];
    DemoMotion {
        demo_id: "traced".into(),
        segment_index: s as u32,
        frame_id: "base_footprint".into(),
        joint_names: model.joints().iter().map(|j| j.name.clone()).collect(),
        positions_tj: ks.iter().map(|&k| demo.trace[k].q.clone()).collect(),
        times_t: ks.iter().map(|&k| demo.trace[k].time - t0).collect(),
        tool_frames: frames.iter().map(|f| f.to_string()).collect(),
        tool_poses_ft: frames
            .iter()
            .map(|f| {
                ks.iter()
                    .map(|&k| to_pose(&model.link_pose(&demo.trace[k].q, f).unwrap()))
                    .collect()
            })
            .collect(),
        // Tool frame order r, l; the trace's openings are l, r.
        grippers_tf: ks
            .iter()
            .map(|&k| vec![demo.trace[k].openings[1], demo.trace[k].openings[0]])
            .collect(),
    }
}

/// The rope cloud perception extracts from the simulated camera's view of `sim`.
fn look(sim: &Sim) -> Vec<[f64; 3]> {
    let mut sim = sim.clone();
    let frame = sim.render();
    let msg = lfd_sim::node::cloud_message(
        &frame,
        "head_mount_kinect_rgb_optical_frame",
        Default::default(),
    );
    extract_rope(&msg, &sim.camera_pose(), &PerceptionParams::default())
        .unwrap()
        .points
}

/// A script with every move and wait `factor` times slower.
struct Slowed {
    inner: OverhandScript,
    factor: f64,
}

impl lfd_demonstrator::Script for Slowed {
    fn next_phase(
        &mut self,
        rope: &lfd_demonstrator::RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, lfd_demonstrator::DemoError> {
        let k = self.factor;
        Ok(self.inner.next_phase(rope)?.map(|steps| {
            steps
                .into_iter()
                .map(|mut st| {
                    match &mut st {
                        ScriptStep::Move { duration, .. }
                        | ScriptStep::MoveBoth { duration, .. }
                        | ScriptStep::MoveToHeight { duration, .. }
                        | ScriptStep::Wait { duration } => *duration *= k,
                        _ => {}
                    }
                    st
                })
                .collect()
        }))
    }
    fn name(&self) -> &str {
        "slowed overhand knot"
    }
}

/// Registers `src` onto `tgt` (the transfer setting with `rot_reg` on every axis) and moves
/// every tool trajectory of `m` through the map.
fn transfer(m: &DemoMotion, src: &[[f64; 3]], tgt: &[[f64; 3]], rot_reg: f64) -> Vec<Vec<Pose>> {
    let params = RpmParams {
        rot_reg: [rot_reg; 3],
        ..RpmParams::transfer()
    };
    let reg = register(src, tgt, &params).unwrap();
    m.tool_poses_ft
        .iter()
        .map(|poses| {
            let isos: Vec<_> = poses.iter().map(to_iso).collect();
            transfer_poses(&reg.forward, &isos)
                .unwrap()
                .iter()
                .map(to_pose)
                .collect()
        })
        .collect()
}

fn main() {
    let rate: f64 = parsed("--rate", 5.0);
    let transfer_mode = arg("--transfer", "none");
    let rot_reg: f64 = parsed("--rot-reg", 0.1);
    let model = model();
    let seed: u64 = parsed("--seed", 1);
    let mut d = Demonstrator::new(
        fresh(1, None),
        Planner::new(model.clone(), PlannerParams::default()).unwrap(),
    );
    let k = KnotParams::default();
    let knot = KnotParams {
        end_node: parsed("--end-node", k.end_node),
        pin_node: parsed("--pin-node", k.pin_node),
        pull_node: parsed("--pull-node", k.pull_node),
        pull: parsed("--pull", k.pull),
        exit_margin: parsed("--exit-margin", k.exit_margin),
        loop_scale: parsed("--loop-scale", k.loop_scale),
        carry_height: parsed("--carry", k.carry_height),
        pick_open: parsed("--pick-open", k.pick_open),
        tail: match numbers("--tail", "")[..] {
            [across, along] => [across, along],
            _ => k.tail,
        },
        drape_window: parsed("--drape-window", k.drape_window),
        drape_height: parsed("--drape-height", k.drape_height),
        drape_reach: parsed("--drape-reach", k.drape_reach),
        drape_open: parsed("--drape-open", k.drape_open),
        tip_back: parsed("--tip-back", k.tip_back),
        thread_height: parsed("--thread-height", k.thread_height),
        ..k
    };
    let slow: f64 = parsed("--slow", 1.0);
    let mut script = Slowed {
        inner: OverhandScript::new(knot),
        factor: slow,
    };
    let png = arg("--png", "");
    let demo_png = arg("--demo-png", "");
    if !demo_png.is_empty() || flag("--demo-gauss") {
        d.backend.frames = Some(Vec::new());
    }
    let tied = tie_traced(&mut d, &mut script);
    for (k, w) in d
        .backend
        .frames
        .take()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        draw(&demo_png, w, &format!("{k:03}"));
        if flag("--demo-gauss") {
            let code = lfd_sim::judge::gauss_code(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
            let code: Vec<String> = code
                .iter()
                .map(|(t, c, over)| format!("{}{}@{:.0}", if *over { "O" } else { "U" }, c, t))
                .collect();
            let held: Vec<Vec<usize>> = w
                .grippers
                .iter()
                .map(|g| g.held.iter().map(|h| h.node).collect())
                .collect();
            println!(
                "frame {k:03}: held l {:?} r {:?}; {}",
                held[0],
                held[1],
                code.join(" ")
            );
            let list = arg("--demo-nodes", "");
            if !list.is_empty() {
                for n in list.split(',').map(|t| t.parse::<usize>().unwrap()) {
                    let p = w.rope.x[n];
                    println!("    node {n}: {:.3} {:.3} {:.3}", p.x, p.y, p.z);
                }
                for g in &w.grippers {
                    let t = g.pose.translation.vector;
                    println!(
                        "    gripper {}: {:.3} {:.3} {:.3} open {:.3}",
                        g.name, t.x, t.y, t.z, g.opening
                    );
                }
            }
        }
    }
    let demo = match tied {
        Ok(demo) => demo,
        Err(e) => {
            draw(&png, &d.backend.sim.world, "demo_failed");
            panic!("the demonstration failed: {e}");
        }
    };
    println!("demonstration: {:?}", demo.verdict);

    // trajopt as the simulated launches run it (config/trajopt.yaml, self_collision off).
    let obstacles =
        obstacles_from_params(&[0.775, 0.0, 0.675], &[0.65, 1.2, 0.05], &[], &[]).unwrap();
    let options = ScoOptions {
        pose_weight: parsed("--pose-weight", 20.0),
        collision_margin: 0.01,
        collision_check_distance: 0.04,
        self_collision: false,
        max_qp_solves: 100,
        ..ScoOptions::default()
    };
    let mut planner = TrajoptPlanner::new(
        model.clone(),
        "torso_lift_link",
        "r_gripper_tool_frame",
        "l_gripper_tool_frame",
        obstacles,
        options,
    )
    .unwrap();
    planner.resample_max_step = parsed("--resample", 0.03);
    let raw = arg("--plan", "trajopt") == "none";
    let max_waypoints: usize = parsed("--max-waypoints", 40);
    let arms = ArmConfig::pr2();
    // Sim gripper index of each executor arm (right = 1, left = 0).
    let sim_gripper = [1usize, 0];
    let from: usize = parsed("--from", 0);
    assert!(
        from < demo.segments(),
        "--from {from}: the demonstration has {} segments",
        demo.segments()
    );
    // From a later segment: laid out along the demonstration's rope where it starts, as
    // `/sim/reset` with that shape does.
    let from_shape: Vec<[f64; 3]> = demo.ropes[from].iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut r = fresh(seed, (from > 0).then_some(from_shape.as_slice()));
    let d_pert: f64 = parsed("--d-pert", 0.0);
    if d_pert > 0.0 {
        let pert = lfd_sim::scenario::Perturbation {
            distance: d_pert,
            ..Default::default()
        };
        r.sim.perturb(&pert, seed).unwrap();
        r.sim.step(0.5);
    }
    let mut last: Vec<Option<f64>> = vec![None; arms.len()];
    // With `--costs`, the look at every segment's start (the last: the "done" state), taken
    // once, in the replay's scene with the demonstration's rope (arms parked there too).
    let segment_looks: Vec<Vec<[f64; 3]>> = if flag("--costs") {
        demo.ropes[..demo.ropes.len() - 1]
            .iter()
            .map(|rope| {
                let mut demo_sim = r.sim.clone();
                demo_sim.world.rope.x = rope.clone();
                look(&demo_sim)
            })
            .collect()
    } else {
        Vec::new()
    };
    for s in from..demo.segments() {
        if !segment_looks.is_empty() {
            // The nearest-segment choice the executor would make here: the registration cost
            // (the cost setting) of the scene against every segment's start, camera clouds.
            let scene = look(&r.sim);
            let line: Vec<String> = segment_looks
                .iter()
                .enumerate()
                .map(|(k, cloud)| {
                    let c = registration_cost(cloud, &scene, &RpmParams::cost()).unwrap();
                    format!("{k}: {:.2e}", c.total)
                })
                .collect();
            println!("  before segment {s}: costs {}", line.join(", "));
        }
        if demo.sampled(s, rate).len() < 2 {
            continue;
        }
        let m = motion(&demo, &model, s, rate);
        let transferred: Vec<Vec<Pose>> = match transfer_mode.as_str() {
            "rope" => {
                let cloud = |nodes: &[Vector3<f64>]| -> Vec<[f64; 3]> {
                    nodes.iter().map(|p| [p.x, p.y, p.z]).collect()
                };
                let src = cloud(&demo.ropes[s]);
                let tgt = cloud(&r.rope().unwrap().nodes);
                transfer(&m, &src, &tgt, rot_reg)
            }
            "camera" => {
                // Both looks through the simulated camera and perception, as over DDS: the
                // demonstration's rope rendered in a copy of the replay (arms parked there too).
                let mut demo_sim = r.sim.clone();
                demo_sim.world.rope.x = demo.ropes[s].clone();
                let (src, tgt) = (look(&demo_sim), look(&r.sim));
                transfer(&m, &src, &tgt, rot_reg)
            }
            _ => m.tool_poses_ft.clone(),
        };
        for (f, pose) in transferred.iter().enumerate() {
            let worst = pose
                .iter()
                .zip(&m.tool_poses_ft[f])
                .map(|(b, a)| {
                    let (a, b) = (&a.position, &b.position);
                    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt()
                })
                .fold(0.0, f64::max);
            println!(
                "  segment {s}: {} moved at most {:.1} mm by the transfer",
                m.tool_frames[f],
                worst * 1e3
            );
        }
        // Where the transfer moved each grasp and release (executor arm order r, l).
        for mini in split_mini_segments(&m, &arms, 0.04, 0.02).iter().skip(1) {
            for (f, pose) in transferred.iter().enumerate() {
                let (a, b) = (
                    &m.tool_poses_ft[f][mini.start].position,
                    &pose[mini.start].position,
                );
                let d = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt();
                if d > 0.005 {
                    println!(
                        "  segment {s} sample {}: {} pose moved {:.1} mm by the transfer",
                        mini.start,
                        m.tool_frames[f],
                        d * 1e3
                    );
                }
            }
        }
        let mut worst: f64 = 0.0;
        {
            let mut w = r.sim.world.clone();
            w.rope.x = demo.ropes[s + 1].clone();
            draw(&png, &w, &format!("s{s}_demo"));
        }
        for (k, mini) in split_mini_segments(&m, &arms, 0.04, 0.02)
            .into_iter()
            .enumerate()
        {
            for (i, _) in arms.iter().enumerate() {
                let Some(closed) = mini.closed[i] else {
                    continue;
                };
                let target = if closed {
                    0.0
                } else {
                    mini.opening[i].max(0.04)
                };
                if last[i].is_some_and(|p| (p - target).abs() < 1e-4) {
                    continue;
                }
                r.gripper(sim_gripper[i], target).unwrap();
                last[i] = Some(target);
            }
            if flag("--verbose") {
                // Where each closing gripper is sent: the nearest rope node now (transferred
                // pose) and in the demonstration (demonstrated pose, the rope at the segment's
                // start).
                let nearest = |nodes: &[Vector3<f64>], p: &Pose| {
                    let q = Vector3::new(p.position.x, p.position.y, p.position.z);
                    nodes
                        .iter()
                        .enumerate()
                        .map(|(i, x)| (i, (x - q).norm()))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap()
                };
                for (i, _) in arms.iter().enumerate() {
                    if mini.closed[i] == Some(true) && k > 0 {
                        let now = nearest(&r.rope().unwrap().nodes, &transferred[i][mini.start]);
                        let was = nearest(&demo.ropes[s], &m.tool_poses_ft[i][mini.start]);
                        println!(
                            "  segment {s} mini {k}: {} closes at node {} ({:.1} mm off); demonstrated at node {} ({:.1} mm off)",
                            m.tool_frames[i], now.0, now.1 * 1e3, was.0, was.1 * 1e3
                        );
                    }
                }
            }
            let moving = mini.moving_arms(&arms);
            if moving.is_empty() {
                continue;
            }
            let idx = waypoints(&m.times_t, mini.start, mini.end, max_waypoints);
            let req = plan_request(&m, &transferred, &moving, &idx, 0.0, 0.0).unwrap();
            let mut plan = handle_plan(&planner, Some(&r.sim.robot.q), &req);
            if !plan.success {
                println!("segment {s}: planning failed: {}", plan.message);
                println!("aborted; {:?}", r.judge().unwrap());
                return;
            }
            if raw {
                // The initialization itself: the demonstration's joints at the waypoints.
                plan.trajectory = req.initial.clone();
            }
            for e in &plan.pose_errors {
                worst = worst.max(*e);
            }
            if flag("--verbose") {
                println!("  segment {s} mini {k}: plan: {}", plan.message);
            }
            let trajs: Vec<_> = moving
                .iter()
                .map(|a| {
                    let t = arm_trajectory(&plan.trajectory, a).unwrap();
                    lfd_demonstrator::backend::ArmTrajectory {
                        arm: if a.name == "left" { 0 } else { 1 },
                        trajectory: JointTrajectory {
                            joint_names: t.joint_names.clone(),
                            points: t
                                .points
                                .iter()
                                .map(|p| TrajectoryPoint {
                                    time: p.time_from_start.as_secs_f64(),
                                    positions: p.positions.clone(),
                                    velocities: p.velocities.clone(),
                                })
                                .collect(),
                        },
                    }
                })
                .collect();
            if let Err(e) = r.follow(&trajs) {
                println!("  segment {s}: {e}");
            }
            draw(&png, &r.sim.world, &format!("s{s}_m{k}"));
            if flag("--verbose") {
                let held: Vec<Vec<usize>> = r
                    .sim
                    .world
                    .grippers
                    .iter()
                    .map(|g| g.held.iter().map(|h| h.node).collect())
                    .collect();
                println!(
                    "  segment {s} mini {k}: samples {}..{} closed {:?} moving {:?}; held after (l, r) {:?}",
                    mini.start, mini.end, mini.closed, mini.moving, held
                );
            }
        }
        let dev = demo.deviation(s + 1, &r.rope().unwrap().nodes);
        println!(
            "segment {s}: rope at most {:.1} mm from the demonstration's; worst planned pose error {:.1} mm; {:?}",
            dev * 1e3,
            worst * 1e3,
            r.judge().unwrap()
        );
    }
}
