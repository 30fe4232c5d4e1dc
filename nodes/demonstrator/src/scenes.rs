//! Start states of the rope for demonstrations: the standard straight rope where segment 0 of
//! a knot demonstration starts (within both arms' reach), moved and turned a little, or
//! perturbed by the paper's protocol (§5).

use lfd_robot::RobotModel;
use lfd_sim::error::SimError;
use lfd_sim::scenario::Perturbation;
use lfd_sim::sim::{Sim, SimParams};

/// Seconds a freshly laid-out rope is left to settle before anything touches it.
pub const SETTLE_TIME: f64 = 0.3;

/// A simulator with the rope laid out along `shape` and left to settle ([`SETTLE_TIME`]), as
/// `/sim/reset` with that shape leaves it.
///
/// # Errors
/// As [`Sim::new`].
pub fn settled_along(
    params: SimParams,
    model: RobotModel,
    shape: &[[f64; 3]],
    seed: u64,
) -> Result<Sim, SimError> {
    let mut sim = Sim::new(params, model, shape, seed)?;
    sim.step(SETTLE_TIME);
    Ok(sim)
}

/// Where the standard start rope lies: straight, along +y from `start`, on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartLayout {
    /// Node 0 (x, y; m, base_footprint).
    pub start: [f64; 2],
    /// Table top height (m).
    pub table_top: f64,
}

impl Default for StartLayout {
    /// x = 0.60 m, y from −0.45 m: the loop (16 cm across the rope toward +x) and the tunnel's
    /// exit stay within the PR2's reach with the gripper pointing down (≈ 0.65–0.75 m ahead
    /// with the torso at 0.2 m), the end's tail on the table (its near edge is at 0.45 m).
    fn default() -> Self {
        Self {
            start: [0.60, -0.45],
            table_top: 0.75,
        }
    }
}

/// A start state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartState {
    /// The standard straight rope.
    Standard,
    /// The standard rope moved by (dx, dy) m and turned by `angle` rad about its middle.
    Moved {
        /// Shift along x (m).
        dx: f64,
        /// Shift along y (m).
        dy: f64,
        /// Rotation about z (rad).
        angle: f64,
    },
    /// The standard rope perturbed by the paper's protocol with `seed`.
    Perturbed {
        /// Seed of the drag directions.
        seed: u64,
        /// Drag distance d_pert (m).
        distance: f64,
    },
}

impl StartState {
    /// The polyline the rope is laid along (the perturbation comes after, see
    /// [`StartState::perturbation`]).
    pub fn shape(&self, layout: &StartLayout, length: f64, radius: f64) -> Vec<[f64; 3]> {
        let z = layout.table_top + radius;
        let [x0, y0] = layout.start;
        let (dx, dy, a) = match *self {
            StartState::Moved { dx, dy, angle } => (dx, dy, angle),
            _ => (0.0, 0.0, 0.0),
        };
        let mid = [x0, y0 + 0.5 * length];
        let (c, s) = (a.cos(), a.sin());
        [-0.5 * length, 0.5 * length]
            .iter()
            .map(|t| [mid[0] - s * t + dx, mid[1] + c * t + dy, z])
            .collect()
    }

    /// A simulator with the rope in this start state (the default [`StartLayout`], the rope of
    /// `params`): laid out, perturbed if the state says so, and left to settle
    /// ([`SETTLE_TIME`]).
    ///
    /// # Errors
    /// As [`Sim::new`] and [`Sim::perturb`].
    pub fn sim(&self, params: SimParams, model: RobotModel, seed: u64) -> Result<Sim, SimError> {
        let shape = self.shape(
            &StartLayout::default(),
            params.rope.length,
            params.rope.radius,
        );
        let mut sim = Sim::new(params, model, &shape, seed)?;
        if let Some((p, pseed)) = self.perturbation() {
            sim.perturb(&p, pseed)?;
        }
        sim.step(SETTLE_TIME);
        Ok(sim)
    }

    /// The perturbation to apply after laying the rope, with its seed.
    pub fn perturbation(&self) -> Option<(Perturbation, u64)> {
        match *self {
            StartState::Perturbed { seed, distance } => Some((
                Perturbation {
                    distance,
                    ..Perturbation::default()
                },
                seed,
            )),
            _ => None,
        }
    }

    /// The `k`-th start state of a series of `variation`: "none" (always standard),
    /// "moved" (standard first, then moved and turned by up to 3 cm and 8° drawn from
    /// `seed` + k) or "perturbed" (standard first, then perturbed by up to `distance`).
    ///
    /// # Errors
    /// An unknown variation name.
    pub fn series(variation: &str, k: usize, seed: u64, distance: f64) -> Result<Self, String> {
        if k == 0 {
            return match variation {
                "none" | "moved" | "perturbed" => Ok(StartState::Standard),
                other => Err(format!(
                    "unknown variation {other:?} (none, moved, perturbed)"
                )),
            };
        }
        let mut rng = lfd_cloud::rng::Rng::seed_from_u64(seed.wrapping_add(k as u64));
        match variation {
            "none" => Ok(StartState::Standard),
            "moved" => Ok(StartState::Moved {
                dx: rng.uniform_range(-0.02, 0.02),
                dy: rng.uniform_range(-0.03, 0.03),
                angle: rng.uniform_range(-0.14, 0.14),
            }),
            "perturbed" => Ok(StartState::Perturbed {
                seed: seed.wrapping_add(k as u64),
                distance,
            }),
            other => Err(format!(
                "unknown variation {other:?} (none, moved, perturbed)"
            )),
        }
    }
}
