//! The tightening test of the judge: is the knot on the table a knot a person would call tied?
//!
//! The judge closes the open rope far above the table, so a tail that merely lies under a
//! strand by its last centimetre closes into the same diagram as a threaded one. A person
//! would take both ends and pull: a real knot draws tight and stays, a drape comes apart.
//! [`tighten`] does that in a copy of the world: the grippers let go and are parked, the arms
//! are taken away, both end nodes are held (pinned) and drawn apart along the line between
//! them, on the table, at [`TightenParams::speed`], each by up to [`TightenParams::pull`]
//! metres. An end stops early once the rope is taut (its most stretched segment longer than
//! [`TightenParams::taut_stretch`] of its rest length: the knot has drawn tight, and pulling
//! harder would only stretch the simulated rope). The ends are then held while the rope
//! settles for [`TightenParams::settle_time`], and [`tightened_verdict`] judges the result.
//!
//! With the defaults (each end 15 cm at 0.2 m/s, taut at 1 % stretch) a loose overhand knot
//! of the 1 m rope is pulled to about half its size and stays a trefoil; a tail laid 2 cm
//! under a strand slides out.
//!
//! # Example
//! ```
//! use lfd_sim::rope::{Rope, RopeParams};
//! use lfd_sim::tighten::{tightened_verdict, TightenParams};
//! use lfd_sim::world::{PhysicsParams, TableParams, World};
//! use lfd_sim::KnotKind;
//! let line: Vec<[f64; 3]> = (0..=20).map(|i| [0.6, -0.5 + 0.05 * i as f64, 0.755]).collect();
//! let rope = Rope::from_polyline(RopeParams::default(), &line).unwrap();
//! let world = World::new(rope, PhysicsParams::default(), TableParams::default(), Default::default(), World::parked_poses());
//! let (report, pulled) = tightened_verdict(&world, &TightenParams::default()).unwrap();
//! assert_eq!(report.kind, KnotKind::Unknot);
//! // A straight rope is taut at once: the ends barely move.
//! assert!((pulled.rope.x[0].y - world.rope.x[0].y).abs() < 0.01);
//! ```

use nalgebra::Vector3;

use crate::error::SimError;
use crate::judge::{judge_knot, KnotReport};
use crate::world::World;

/// Settings of the tightening test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TightenParams {
    /// How far each end is drawn out at most (m).
    pub pull: f64,
    /// How fast each end moves (m/s).
    pub speed: f64,
    /// An end stops once the rope's most stretched segment is this much longer than its rest
    /// length (a fraction: 0.01 = 1 %).
    pub taut_stretch: f64,
    /// Seconds the rope settles afterwards, its ends held.
    pub settle_time: f64,
    /// Time step of the pull (s).
    pub dt: f64,
}

impl Default for TightenParams {
    fn default() -> Self {
        Self {
            pull: 0.15,
            speed: 0.2,
            taut_stretch: 0.01,
            settle_time: 0.5,
            dt: 0.01,
        }
    }
}

impl TightenParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        for (name, v, positive) in [
            ("tighten.pull", self.pull, false),
            ("tighten.speed", self.speed, true),
            ("tighten.taut_stretch", self.taut_stretch, true),
            ("tighten.settle_time", self.settle_time, false),
            ("tighten.dt", self.dt, true),
        ] {
            let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
            if !ok {
                return Err(SimError::BadParameter {
                    name: name.into(),
                    value: v,
                    reason: if positive {
                        "must be finite and > 0".into()
                    } else {
                        "must be finite and ≥ 0".into()
                    },
                });
            }
        }
        Ok(())
    }
}

/// The world after the tightening test (see the module doc); `world` is not changed.
///
/// # Errors
/// [`SimError::BadParameter`] for invalid `params`, [`SimError::TooFewPoints`] for a rope of
/// fewer than 2 nodes.
pub fn tighten(world: &World, params: &TightenParams) -> Result<World, SimError> {
    params.validate()?;
    let n = world.rope.x.len();
    if n < 2 {
        return Err(SimError::TooFewPoints {
            what: "rope",
            got: n,
            need: 2,
        });
    }
    let mut w = world.clone();
    let parked = World::parked_poses();
    for (g, pose) in parked.iter().enumerate() {
        w.grippers[g].held.clear();
        w.grippers[g].releasing.clear();
        w.grippers[g].pose = *pose;
        w.grippers[g].target_pose = *pose;
    }
    w.obstacles.clear();
    let ends = [0, n - 1];
    // Outward directions: along the line between the ends, on the table.
    let mut axis = w.rope.x[n - 1] - w.rope.x[0];
    axis.z = 0.0;
    let axis = if axis.norm() > 1e-6 {
        axis.normalize()
    } else {
        Vector3::x()
    };
    let out = [-axis, axis];
    let was_pinned = [w.rope.pinned[0], w.rope.pinned[n - 1]];
    for &e in &ends {
        w.rope.pinned[e] = true;
        w.rope.v[e] = Vector3::zeros();
    }
    let step = params.speed * params.dt;
    let mut drawn = [0.0f64; 2];
    let mut moving = [true; 2];
    while moving.iter().any(|&m| m) {
        let taut = w.rope.max_stretch() > params.taut_stretch;
        for k in 0..2 {
            if !moving[k] {
                continue;
            }
            if taut || drawn[k] >= params.pull {
                moving[k] = false;
                continue;
            }
            let d = step.min(params.pull - drawn[k]);
            w.rope.x[ends[k]] += out[k] * d;
            drawn[k] += d;
        }
        w.step(params.dt);
    }
    let settle = (params.settle_time / params.dt).round() as usize;
    for _ in 0..settle {
        w.step(params.dt);
    }
    for (k, &e) in ends.iter().enumerate() {
        w.rope.pinned[e] = was_pinned[k];
    }
    Ok(w)
}

/// Judges the rope after [`tighten`] (seen from above, as [`crate::sim::Sim::judge`]), and
/// returns the pulled world with the report (for pictures).
///
/// # Errors
/// As [`tighten`] and [`judge_knot`].
pub fn tightened_verdict(
    world: &World,
    params: &TightenParams,
) -> Result<(KnotReport, World), SimError> {
    let w = tighten(world, params)?;
    let report = judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0])?;
    Ok((report, w))
}
