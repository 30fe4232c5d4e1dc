//! The simulated world: rope, table, grippers and the robot's links as obstacles, stepped by
//! extended position-based dynamics (XPBD; Macklin, Müller & Chentanez 2016).
//!
//! Per substep (1 ms by default): predict positions from velocities and gravity, then
//! `iterations` rounds of constraint projection, each in this order —
//! 1. bending: the second-difference constraint xᵢ₋₁ − 2xᵢ + xᵢ₊₁ = 0 with compliance
//!    ℓ³ / EI (the discrete form of the bending energy EI/2 ∫κ² ds);
//! 2. grasps: compliant attachments of held nodes to the jaws, the accumulated force capped;
//! 3. contacts: capsule–capsule self-collision between segments at least two apart, the
//!    rope against the table (a box), the gripper bodies and the robot's links, all with
//!    Coulomb friction on the position-level displacement;
//! 4. inextensibility: all segment-length constraints solved together as one tridiagonal
//!    linear system (J W Jᵀ) Δλ = −C, so one round makes the linearized lengths exact;
//!
//! then velocities from positions and damping. Contacts with the table, the floor, the
//! gripper bodies and the links are inelastic: a node they pushed in the substep leaves no
//! faster along the contact normal than the surface moves. (Without this a deep correction,
//! a rope end squeezed between closing jaws and the table, became 5–7 m/s, and the rope was
//! flung off the table.) Everything runs in a fixed order on one thread:
//! the same start state and commands give bit-identical results.

use lfd_robot::pr2::Arm;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
pub use crate::geometry::MovingCapsule;
use crate::geometry::{closest_segment_params, Aabb};
use crate::gripper::{GraspOutcome, Gripper, GripperParams};
use crate::rope::Rope;

/// Solver and world parameters (`config/sim.yaml`, `physics.*` and `table.*`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsParams {
    /// Substep length (s).
    pub substep: f64,
    /// Constraint iterations per substep.
    pub iterations: usize,
    /// Gravity (m/s², along −z).
    pub gravity: f64,
    /// Contacts with the table, the floor, the grippers and the links are inelastic (see the
    /// module doc). `false` keeps the former elastic velocity update, on which the two-gripper
    /// knot script ([`crate::overhand`]) was tuned: its tests, and the judge's tightening
    /// tests built on that script, run with it.
    #[serde(default = "inelastic_by_default")]
    pub inelastic_contacts: bool,
}

fn inelastic_by_default() -> bool {
    true
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            substep: 1e-3,
            iterations: 8,
            gravity: 9.81,
            inelastic_contacts: true,
        }
    }
}

/// The table: a box in the robot's `base_footprint` frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TableParams {
    /// x range of the top (m).
    pub x: [f64; 2],
    /// y range of the top (m).
    pub y: [f64; 2],
    /// Height of the top (m).
    pub top: f64,
    /// Thickness of the slab (m).
    pub thickness: f64,
}

impl Default for TableParams {
    fn default() -> Self {
        Self {
            x: [0.45, 1.1],
            y: [-0.6, 0.6],
            top: 0.75,
            thickness: 0.05,
        }
    }
}

impl TableParams {
    /// The table as a box.
    pub fn aabb(&self) -> Aabb {
        Aabb {
            min: Vector3::new(self.x[0], self.y[0], self.top - self.thickness),
            max: Vector3::new(self.x[1], self.y[1], self.top),
        }
    }
}

/// Contact counters and tensions of the last step, for tests and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    /// Largest segment tension of the last substep (N).
    pub max_tension: f64,
    /// Largest grasp force of the last substep, per gripper (N).
    pub grasp_force: [f64; 2],
    /// Self-contacts found in the last substep.
    pub self_contacts: usize,
    /// Deepest penetration met in the last substep's final iteration: rope–rope, rope–gripper
    /// or robot, rope–table (m).
    pub depth: [f64; 3],
}

/// The world.
#[derive(Debug, Clone)]
pub struct World {
    /// The rope.
    pub rope: Rope,
    /// Solver parameters.
    pub physics: PhysicsParams,
    /// The table.
    pub table: TableParams,
    /// The grippers, `[l, r]`.
    pub grippers: [Gripper; 2],
    /// Robot links as obstacles (the arms, set from the robot's link poses each step).
    pub obstacles: Vec<MovingCapsule>,
    /// Simulated time (s).
    pub time: f64,
    /// Statistics of the last substep.
    pub stats: StepStats,
    /// Whether the table is present.
    pub table_enabled: bool,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    x_prev: Vec<Vector3<f64>>,
    w: Vec<f64>,
    bend_lambda: Vec<Vector3<f64>>,
    stretch_lambda: Vec<f64>,
    grasp_lambda: Vec<Vec<Vector3<f64>>>,
    pairs: Vec<(usize, usize)>,
    obstacle_pairs: Vec<(usize, usize)>,
    gripper_caps: Vec<(MovingCapsule, usize)>,
    held_mask: Vec<u8>,
    diag: Vec<f64>,
    off: Vec<f64>,
    rhs: Vec<f64>,
    dir: Vec<Vector3<f64>>,
    /// Per node, the contacts of the substep with the table, the floor, the grippers and the
    /// links, the last one met with each, for the velocity update.
    contacts: Vec<NodeContacts>,
}

/// A node's contact for the velocity update: what was touched, the outward normal, and the
/// velocity of the touched surface there.
#[derive(Debug, Clone, Copy)]
struct Contact {
    surface: usize,
    normal: Vector3<f64>,
    surface_velocity: Vector3<f64>,
}

/// The contacts of one node in a substep, at most [`NodeContacts::MAX`] surfaces (a rope end
/// squeezed between two jaws and the table meets three).
#[derive(Debug, Clone, Copy, Default)]
struct NodeContacts {
    len: usize,
    slots: [Option<Contact>; NodeContacts::MAX],
}

impl NodeContacts {
    const MAX: usize = 4;
    const TABLE: usize = 0;
    const FLOOR: usize = 1;
    /// Surface index of obstacle `oi` (a gripper body or a link).
    const fn obstacle(oi: usize) -> usize {
        oi + 2
    }

    /// Records `c`, replacing an earlier contact with the same surface (the latest
    /// iteration's normal wins), else the last slot when all are taken.
    fn record(&mut self, c: Contact) {
        let k = self.slots[..self.len]
            .iter()
            .position(|s| s.is_some_and(|s| s.surface == c.surface))
            .unwrap_or(self.len.min(Self::MAX - 1));
        self.slots[k] = Some(c);
        self.len = self.len.max(k + 1);
    }

    /// `v` with no velocity away from any surface touched in the substep faster than that
    /// surface moves: contacts are inelastic.
    fn inelastic(&self, mut v: Vector3<f64>) -> Vector3<f64> {
        for c in self.slots[..self.len].iter().flatten() {
            let separating = (v - c.surface_velocity).dot(&c.normal);
            if separating > 0.0 {
                v -= c.normal * separating;
            }
        }
        v
    }
}

/// Index of a gripper by name: "l" → 0, "r" → 1 (also "left"/"right").
///
/// # Errors
/// [`SimError::Unknown`] for any other name.
pub fn gripper_index(name: &str) -> Result<usize, SimError> {
    match name {
        "l" | "left" => Ok(0),
        "r" | "right" => Ok(1),
        other => Err(SimError::Unknown {
            what: "gripper",
            name: other.to_string(),
            known: "l, r".to_string(),
        }),
    }
}

fn depth_max(acc: &mut f64, d: f64) {
    *acc = acc.max(d);
}

fn lerp_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let tr = a.translation.vector.lerp(&b.translation.vector, t);
    let rot = a.rotation.slerp(&b.rotation, t);
    Isometry3::from_parts(Translation3::from(tr), rot)
}

impl World {
    /// A world with the rope, grippers parked at `parked` poses (l, r), and the table.
    pub fn new(
        rope: Rope,
        physics: PhysicsParams,
        table: TableParams,
        gripper: GripperParams,
        parked: [Isometry3<f64>; 2],
    ) -> Self {
        Self {
            rope,
            physics,
            table,
            grippers: [
                Gripper::new("l", gripper, parked[0]),
                Gripper::new("r", gripper, parked[1]),
            ],
            obstacles: Vec::new(),
            time: 0.0,
            stats: StepStats::default(),
            table_enabled: true,
            scratch: Scratch::default(),
        }
    }

    /// Grippers parked far from the table (used when the robot is not simulated).
    pub fn parked_poses() -> [Isometry3<f64>; 2] {
        [
            Isometry3::from_parts(Translation3::new(0.0, 1.5, 2.0), UnitQuaternion::identity()),
            Isometry3::from_parts(
                Translation3::new(0.0, -1.5, 2.0),
                UnitQuaternion::identity(),
            ),
        ]
    }

    /// Sets where gripper `g` moves during the next [`World::step`] (its tool-frame pose).
    pub fn set_gripper_target(&mut self, g: Arm, pose: Isometry3<f64>) {
        self.grippers[g].target_pose = pose;
    }

    /// Moves gripper `g` there at once (no sweep; for resets and parking).
    pub fn teleport_gripper(&mut self, g: Arm, pose: Isometry3<f64>) {
        let gr = &mut self.grippers[g];
        gr.pose = pose;
        gr.target_pose = pose;
    }

    /// Closes gripper `g` to `opening` (0 = fully closed) with at most `max_force` newtons of
    /// grasp force (≤ 0: the configured cap). The rope nodes between the jaws now are captured
    /// and held where they are relative to the jaws, centred between them; the jaws then stop
    /// at the rope's diameter. With no rope between the jaws, or an opening wider than the
    /// rope (jaws narrowed from 8 to 6 cm do not reach it), nothing is held and the outcome's
    /// `nodes` is empty.
    pub fn close_gripper(&mut self, g: Arm, opening: f64, max_force: f64) -> GraspOutcome {
        let r = self.rope.params.radius;
        let gr = &mut self.grippers[g];
        let opening = opening.clamp(0.0, gr.params.max_opening);
        let reaches = opening < 2.0 * r;
        let nodes: Vec<usize> = (0..self.rope.x.len())
            .filter(|&i| reaches && gr.between_jaws(&self.rope.x[i], r))
            .collect();
        gr.hold_at(&self.rope.x, &nodes);
        gr.closing = true;
        gr.grasp_force = if max_force > 0.0 {
            max_force.min(gr.params.max_grasp_force)
        } else {
            gr.params.max_grasp_force
        };
        let final_opening = if nodes.is_empty() {
            opening
        } else {
            opening.max(2.0 * r)
        };
        gr.target_opening = final_opening;
        GraspOutcome {
            nodes,
            final_opening,
        }
    }

    /// Opens gripper `g` to `opening`, releasing whatever it holds.
    pub fn open_gripper(&mut self, g: Arm, opening: f64) {
        let gr = &mut self.grippers[g];
        let held: Vec<usize> = gr.held.iter().map(|h| h.node).collect();
        gr.releasing.extend(held);
        gr.releasing.sort_unstable();
        gr.releasing.dedup();
        gr.held.clear();
        gr.closing = false;
        gr.target_opening = opening.clamp(0.0, gr.params.max_opening);
    }

    /// Grasps what closing jaws of gripper `g` reach on their way (called while they narrow;
    /// jaws already shut stay empty): when they close on nothing and narrow to the rope's
    /// diameter with rope between them (it came there after the
    /// command, as when the arm still settles), those nodes are held and the jaws stop there,
    /// as a real gripper's would. Without this the jaws went on squeezing the rope, and the
    /// squeezed rope was flung off the table when they opened.
    fn grasp_on_the_way(&mut self, g: usize) {
        let r = self.rope.params.radius;
        let gr = &mut self.grippers[g];
        if !gr.closing || !gr.held.is_empty() || gr.opening > 2.0 * r {
            return;
        }
        let narrowed = gr.opening;
        gr.opening = 2.0 * r;
        let nodes: Vec<usize> = (0..self.rope.x.len())
            .filter(|&i| gr.between_jaws(&self.rope.x[i], r))
            .collect();
        if nodes.is_empty() {
            gr.opening = narrowed;
            return;
        }
        gr.hold_at(&self.rope.x, &nodes);
        gr.target_opening = 2.0 * r;
    }

    /// Advances the world by `duration` seconds (rounded to whole substeps, at least one),
    /// moving each gripper linearly from its pose to its target pose over the step.
    pub fn step(&mut self, duration: f64) {
        let dt = self.physics.substep;
        let n = ((duration / dt).round() as usize).max(1);
        let starts: [Isometry3<f64>; 2] = [self.grippers[0].pose, self.grippers[1].pose];
        let ends: [Isometry3<f64>; 2] =
            [self.grippers[0].target_pose, self.grippers[1].target_pose];
        // The links move from where they were to where they are over the whole step, as the
        // grippers do: each substep sees its own part of that motion.
        let links: Vec<MovingCapsule> = self.obstacles.clone();
        for k in 0..n {
            let t = (k + 1) as f64 / n as f64;
            let t_before = k as f64 / n as f64;
            for (o, l) in self.obstacles.iter_mut().zip(&links) {
                *o = l.part(t_before, t);
            }
            let mut before = [Isometry3::identity(); 2];
            let mut before_open = [0.0; 2];
            for g in 0..2 {
                before[g] = self.grippers[g].pose;
                before_open[g] = self.grippers[g].opening;
                let pose = lerp_pose(&starts[g], &ends[g], t);
                let pose = self.above_table(g, pose);
                let gr = &mut self.grippers[g];
                gr.pose = pose;
                let dmax = gr.params.jaw_speed * dt;
                let d = (gr.target_opening - gr.opening).clamp(-dmax, dmax);
                gr.opening += d;
                if d < 0.0 {
                    self.grasp_on_the_way(g);
                }
            }
            self.substep(dt, &before, &before_open);
            for g in 0..2 {
                self.grippers[g].slide_in_jaws(&self.rope.x);
            }
            self.time += dt;
        }
        self.obstacles = links;
    }

    /// `pose` raised, if needed, so that gripper `g`'s body does not dip into the table top
    /// (a gripper pressed onto the table stops there, as a real arm's would).
    fn above_table(&self, g: usize, pose: Isometry3<f64>) -> Isometry3<f64> {
        if !self.table_enabled {
            return pose;
        }
        let gr = &self.grippers[g];
        let t = &self.table;
        let mut lift: f64 = 0.0;
        for c in gr.colliders(&pose, gr.opening) {
            for p in [c.a, c.b] {
                let inside = p.x >= t.x[0] - c.radius
                    && p.x <= t.x[1] + c.radius
                    && p.y >= t.y[0] - c.radius
                    && p.y <= t.y[1] + c.radius;
                if inside {
                    lift = lift.max(t.top - (p.z - c.radius));
                }
            }
        }
        if lift > 0.0 {
            let mut p = pose;
            p.translation.vector.z += lift;
            p
        } else {
            pose
        }
    }

    fn substep(&mut self, dt: f64, grip_before: &[Isometry3<f64>; 2], open_before: &[f64; 2]) {
        let rope = &mut self.rope;
        let p = rope.params;
        let nn = rope.x.len();
        let ns = nn - 1;
        let l = p.segment_length();
        let r = p.radius;
        let s = &mut self.scratch;
        let w_free = 1.0 / p.node_mass();
        s.w.clear();
        s.w.extend(
            rope.pinned
                .iter()
                .map(|&pin| if pin { 0.0 } else { w_free }),
        );
        s.x_prev.clear();
        s.x_prev.extend_from_slice(&rope.x);
        s.contacts.clear();
        s.contacts.resize(nn, NodeContacts::default());
        let inv_dt = 1.0 / dt;
        // Predict.
        let g = Vector3::new(0.0, 0.0, -self.physics.gravity);
        let damp = (-p.damping * dt).exp();
        for i in 0..nn {
            if s.w[i] == 0.0 {
                rope.v[i] = Vector3::zeros();
                continue;
            }
            rope.v[i] = (rope.v[i] + g * dt) * damp;
            rope.x[i] += rope.v[i] * dt;
        }
        // Held nodes (excluded from their gripper's body).
        s.held_mask.clear();
        s.held_mask.resize(nn, 0);
        s.grasp_lambda.resize(2, Vec::new());
        // Nodes let go of stay ghosts to their gripper until its body is clear of them.
        for gr in self.grippers.iter_mut() {
            if gr.releasing.is_empty() {
                continue;
            }
            let caps = gr.colliders(&gr.pose, gr.opening);
            let x = &rope.x;
            let clear = |i: usize| {
                let lo = i.saturating_sub(2);
                let hi = (i + 2).min(nn - 1);
                (lo..hi).all(|k| {
                    caps.iter().all(|c| {
                        crate::geometry::segment_distance(&x[k], &x[k + 1], &c.a, &c.b)
                            > c.radius + r
                    })
                })
            };
            gr.releasing.retain(|&i| i < nn && !clear(i));
        }
        for (gi, gr) in self.grippers.iter().enumerate() {
            // The held nodes and their neighbours: the jaws press on the rope there.
            for &node in gr.held.iter().map(|h| &h.node).chain(gr.releasing.iter()) {
                for k in node.saturating_sub(1)..=(node + 1).min(nn - 1) {
                    s.held_mask[k] |= 1 << gi;
                }
            }
            s.grasp_lambda[gi].clear();
            s.grasp_lambda[gi].resize(gr.held.len(), Vector3::zeros());
        }
        // Gripper bodies as obstacles.
        s.gripper_caps.clear();
        for (gi, gr) in self.grippers.iter().enumerate() {
            let now = gr.colliders(&gr.pose, gr.opening);
            let before = gr.colliders(&grip_before[gi], open_before[gi]);
            for (a, b) in now.into_iter().zip(before) {
                s.gripper_caps
                    .push((MovingCapsule { now: a, before: b }, gi));
            }
        }
        // Broad phase (once per substep, with a margin for the motion within it).
        let margin = 0.5 * l;
        s.pairs.clear();
        let reach = l + 2.0 * r + margin;
        for i in 0..ns {
            let mi = (rope.x[i] + rope.x[i + 1]) * 0.5;
            for j in (i + 2)..ns {
                let mj = (rope.x[j] + rope.x[j + 1]) * 0.5;
                if (mi - mj).norm_squared() < reach * reach {
                    s.pairs.push((i, j));
                }
            }
        }
        s.obstacle_pairs.clear();
        let n_grip = s.gripper_caps.len();
        for (oi, ob) in s
            .gripper_caps
            .iter()
            .map(|(o, _)| o)
            .chain(self.obstacles.iter())
            .enumerate()
        {
            let (c, rad) = ob.now.bounding_sphere();
            let reach = rad + 0.5 * l + r + margin;
            for i in 0..ns {
                let mi = (rope.x[i] + rope.x[i + 1]) * 0.5;
                if (mi - c).norm_squared() < reach * reach {
                    s.obstacle_pairs.push((oi, i));
                }
            }
        }
        s.bend_lambda.clear();
        s.bend_lambda.resize(nn, Vector3::zeros());
        s.stretch_lambda.clear();
        s.stretch_lambda.resize(ns, 0.0);
        let alpha_bend = l * l * l / p.bending_stiffness / (dt * dt);
        let table = self.table.aabb();
        let mut self_contacts = 0;
        let mut deepest = [0.0f64; 3];
        for _ in 0..self.physics.iterations {
            deepest = [0.0; 3];
            // 1. Bending.
            for i in 1..ns {
                let (wa, wb, wc) = (s.w[i - 1], s.w[i], s.w[i + 1]);
                let denom = wa + 4.0 * wb + wc + alpha_bend;
                if denom <= 0.0 {
                    continue;
                }
                let c = rope.x[i - 1] - rope.x[i] * 2.0 + rope.x[i + 1];
                let dl = (-c - s.bend_lambda[i] * alpha_bend) / denom;
                s.bend_lambda[i] += dl;
                rope.x[i - 1] += dl * wa;
                rope.x[i] -= dl * (2.0 * wb);
                rope.x[i + 1] += dl * wc;
            }
            // 2. Grasps.
            for (gi, gr) in self.grippers.iter().enumerate() {
                if gr.held.is_empty() {
                    continue;
                }
                let alpha = gr.params.grasp_compliance / (dt * dt);
                let cap = gr.grasp_force / gr.held.len() as f64 * dt * dt;
                for (hi, h) in gr.held.iter().enumerate() {
                    let wi = s.w[h.node];
                    if wi == 0.0 {
                        continue;
                    }
                    let target = (gr.pose * Point3::from(h.local)).coords;
                    let c = rope.x[h.node] - target;
                    let lam = s.grasp_lambda[gi][hi];
                    let mut new = lam + (-c - lam * alpha) / (wi + alpha);
                    let mag = new.norm();
                    if mag > cap {
                        new *= cap / mag;
                    }
                    rope.x[h.node] += (new - lam) * wi;
                    s.grasp_lambda[gi][hi] = new;
                }
            }
            // 3a. Self-collision with friction.
            let mu = p.self_friction;
            self_contacts = 0;
            for &(i, j) in &s.pairs {
                let (a, b, c, d) = (rope.x[i], rope.x[i + 1], rope.x[j], rope.x[j + 1]);
                let (u, v) = closest_segment_params(&a, &b, &c, &d);
                let pp = a + (b - a) * u;
                let qq = c + (d - c) * v;
                let diff = pp - qq;
                let dist = diff.norm();
                if dist >= 2.0 * r || dist < 1e-12 {
                    continue;
                }
                self_contacts += 1;
                let nrm = diff / dist;
                let depth = 2.0 * r - dist;
                depth_max(&mut deepest[0], depth);
                let ws = [
                    s.w[i] * (1.0 - u) * (1.0 - u),
                    s.w[i + 1] * u * u,
                    s.w[j] * (1.0 - v) * (1.0 - v),
                    s.w[j + 1] * v * v,
                ];
                let wsum: f64 = ws.iter().sum();
                if wsum <= 0.0 {
                    continue;
                }
                // Relative tangential motion of the contact points over the substep.
                let pp0 = s.x_prev[i] + (s.x_prev[i + 1] - s.x_prev[i]) * u;
                let qq0 = s.x_prev[j] + (s.x_prev[j + 1] - s.x_prev[j]) * v;
                let rel = (pp - pp0) - (qq - qq0);
                let rel_t = rel - nrm * rel.dot(&nrm);
                let rt = rel_t.norm();
                let fric = if rt > 1e-15 {
                    rel_t * ((mu * depth).min(rt) / rt)
                } else {
                    Vector3::zeros()
                };
                let corr = (nrm * depth - fric) / wsum;
                rope.x[i] += corr * (s.w[i] * (1.0 - u));
                rope.x[i + 1] += corr * (s.w[i + 1] * u);
                rope.x[j] -= corr * (s.w[j] * (1.0 - v));
                rope.x[j + 1] -= corr * (s.w[j + 1] * v);
            }
            // 3b. Gripper bodies and robot links.
            let mu_c = p.contact_friction;
            for &(oi, i) in &s.obstacle_pairs {
                let (ob, owner) = if oi < n_grip {
                    (&s.gripper_caps[oi].0, Some(s.gripper_caps[oi].1))
                } else {
                    (&self.obstacles[oi - n_grip], None)
                };
                if let Some(gi) = owner {
                    let bit = 1u8 << gi;
                    if s.held_mask[i] & bit != 0 || s.held_mask[i + 1] & bit != 0 {
                        continue;
                    }
                }
                let (a, b) = (rope.x[i], rope.x[i + 1]);
                let cap = &ob.now;
                let (u, v) = closest_segment_params(&a, &b, &cap.a, &cap.b);
                let pp = a + (b - a) * u;
                let qq = cap.a + (cap.b - cap.a) * v;
                let diff = pp - qq;
                let dist = diff.norm();
                let reach = r + cap.radius;
                if dist >= reach {
                    continue;
                }
                let nrm = if dist > 1e-12 {
                    diff / dist
                } else {
                    Vector3::z()
                };
                let depth = reach - dist;
                depth_max(&mut deepest[1], depth);
                let ws = [s.w[i] * (1.0 - u) * (1.0 - u), s.w[i + 1] * u * u];
                let wsum = ws[0] + ws[1];
                if wsum <= 0.0 {
                    continue;
                }
                let pp0 = s.x_prev[i] + (s.x_prev[i + 1] - s.x_prev[i]) * u;
                let qq0 = ob.before.a + (ob.before.b - ob.before.a) * v;
                let rel = (pp - pp0) - (qq - qq0);
                let rel_t = rel - nrm * rel.dot(&nrm);
                let rt = rel_t.norm();
                let fric = if rt > 1e-15 {
                    rel_t * ((mu_c * depth).min(rt) / rt)
                } else {
                    Vector3::zeros()
                };
                let corr = (nrm * depth - fric) / wsum;
                rope.x[i] += corr * (s.w[i] * (1.0 - u));
                rope.x[i + 1] += corr * (s.w[i + 1] * u);
                let touched = Contact {
                    surface: NodeContacts::obstacle(oi),
                    normal: nrm,
                    surface_velocity: (qq - qq0) * inv_dt,
                };
                if u < 1.0 {
                    s.contacts[i].record(touched);
                }
                if u > 0.0 {
                    s.contacts[i + 1].record(touched);
                }
            }
            // 3c. The table (node spheres against the box) and the floor.
            if self.table_enabled {
                for i in 0..nn {
                    if s.w[i] == 0.0 {
                        continue;
                    }
                    let x = rope.x[i];
                    let (nrm, depth) = if table.contains(&x) {
                        // Inside: out through the top.
                        (Vector3::z(), table.max.z - x.z + r)
                    } else {
                        let q = table.closest_point(&x);
                        let d = x - q;
                        let dist = d.norm();
                        if dist >= r || dist < 1e-12 {
                            continue;
                        }
                        (d / dist, r - dist)
                    };
                    depth_max(&mut deepest[2], depth);
                    let mv = x - s.x_prev[i];
                    let mv_t = mv - nrm * mv.dot(&nrm);
                    let mt = mv_t.norm();
                    let fric = if mt > 1e-15 {
                        mv_t * ((mu_c * depth).min(mt) / mt)
                    } else {
                        Vector3::zeros()
                    };
                    rope.x[i] += nrm * depth - fric;
                    s.contacts[i].record(Contact {
                        surface: NodeContacts::TABLE,
                        normal: nrm,
                        surface_velocity: Vector3::zeros(),
                    });
                }
            }
            for i in 0..nn {
                if rope.x[i].z < r && s.w[i] > 0.0 {
                    rope.x[i].z = r;
                    s.contacts[i].record(Contact {
                        surface: NodeContacts::FLOOR,
                        normal: Vector3::z(),
                        surface_velocity: Vector3::zeros(),
                    });
                }
            }
            // 4. Inextensibility: one tridiagonal solve (J W Jᵀ + ε) Δλ = −C.
            s.dir.clear();
            s.diag.clear();
            s.off.clear();
            s.rhs.clear();
            for k in 0..ns {
                let d = rope.x[k + 1] - rope.x[k];
                let len = d.norm();
                let dir = if len > 1e-12 { d / len } else { Vector3::x() };
                s.dir.push(dir);
                s.rhs.push(-(len - l));
            }
            let eps = 1e-9 * w_free;
            for k in 0..ns {
                s.diag.push(s.w[k] + s.w[k + 1] + eps);
                if k + 1 < ns {
                    s.off.push(-s.w[k + 1] * s.dir[k].dot(&s.dir[k + 1]));
                }
            }
            // Thomas algorithm (the matrix is symmetric and diagonally dominant).
            for k in 1..ns {
                let m = s.off[k - 1] / s.diag[k - 1];
                s.diag[k] -= m * s.off[k - 1];
                s.rhs[k] -= m * s.rhs[k - 1];
            }
            s.rhs[ns - 1] /= s.diag[ns - 1];
            for k in (0..ns - 1).rev() {
                s.rhs[k] = (s.rhs[k] - s.off[k] * s.rhs[k + 1]) / s.diag[k];
            }
            for k in 0..ns {
                let dl = s.rhs[k];
                s.stretch_lambda[k] += dl;
                let dx = s.dir[k] * dl;
                rope.x[k] -= dx * s.w[k];
                rope.x[k + 1] += dx * s.w[k + 1];
            }
        }
        // Velocities. Contacts are inelastic: a node pushed out of the table, a gripper or a
        // link leaves no faster along the contact normal than that surface moves. Without this
        // the position correction of a deep contact (a rope end squeezed between closing jaws
        // and the table) becomes a velocity of metres per second, and the rope is flung.
        for i in 0..nn {
            let v = (rope.x[i] - s.x_prev[i]) * inv_dt;
            rope.v[i] = if self.physics.inelastic_contacts {
                s.contacts[i].inelastic(v)
            } else {
                v
            };
        }
        let inv_dt2 = inv_dt * inv_dt;
        self.stats.max_tension = s
            .stretch_lambda
            .iter()
            .map(|l| -l * inv_dt2)
            .fold(0.0, f64::max);
        for gi in 0..2 {
            self.stats.grasp_force[gi] = s.grasp_lambda[gi]
                .iter()
                .fold(Vector3::zeros(), |acc, l| acc + l)
                .norm()
                * inv_dt2;
        }
        self.stats.self_contacts = self_contacts;
        self.stats.depth = deepest;
    }
}
