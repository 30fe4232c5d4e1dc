//! Scenarios: initial rope shapes (seeded random, or a polyline file) and the paper's
//! perturbation protocol (§5: from a given shape, five points uniformly spaced along the rope
//! are each dragged by d_pert in a random horizontal direction, then the rope settles).

use std::path::Path;

use lfd_cloud::rng::Rng;
use nalgebra::Vector3;

use crate::error::SimError;
use crate::layout::{first_fitting, random_heading};
use crate::rope::RopeParams;
use crate::world::{TableParams, World};

/// A region of the table where ropes are laid (base_footprint). The default is where random
/// scenario shapes go ([`seeded_shape`]); [`Workspace::reach`] is where both arms work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// x range (m).
    pub x: [f64; 2],
    /// y range (m).
    pub y: [f64; 2],
}

impl Workspace {
    /// The part of the table both arms reach with the gripper pointing down, where start
    /// layouts are laid ([`crate::layout`]): x from 0.47 m (2 cm in from the table's near
    /// edge) to 0.74 m, y from −0.50 to 0.58 m. The standard straight rope (x = 0.60, y from
    /// −0.45 to 0.55) lies inside, and the simulated PR2 takes a rope end anywhere in it and
    /// lifts it 14 cm (at x = 0.77 m it cannot: `layout_demos`).
    pub fn reach() -> Self {
        Self {
            x: [0.47, 0.74],
            y: [-0.50, 0.58],
        }
    }
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            x: [0.5, 0.95],
            y: [-0.45, 0.45],
        }
    }
}

/// A random smooth rope shape lying flat on the table, without self-contact: the heading is
/// θ(s) = θ₀ + Σₖ aₖ sin(kπs/L + φₖ) (k = 1..4, random aₖ, φₖ), integrated along the length
/// and placed at a random point of `ws` so the whole rope lies inside it. Shapes that touch
/// themselves or leave `ws` are redrawn.
///
/// # Errors
/// [`SimError::BadParameter`] if no shape fits after 200 draws (workspace too small for the
/// rope).
///
/// # Example
/// ```
/// use lfd_sim::rope::RopeParams;
/// use lfd_sim::scenario::{seeded_shape, Workspace};
/// use lfd_sim::world::TableParams;
/// let a = seeded_shape(7, &RopeParams::default(), &TableParams::default(), &Workspace::default()).unwrap();
/// let b = seeded_shape(7, &RopeParams::default(), &TableParams::default(), &Workspace::default()).unwrap();
/// assert_eq!(a, b);
/// assert_eq!(a.len(), 81);
/// ```
pub fn seeded_shape(
    seed: u64,
    rope: &RopeParams,
    table: &TableParams,
    ws: &Workspace,
) -> Result<Vec<[f64; 3]>, SimError> {
    rope.validate()?;
    let mut rng = Rng::seed_from_u64(seed);
    first_fitting(&mut rng, 200, rope, table, ws, &mut |rng| {
        let theta0 = rng.uniform_range(0.0, 2.0 * std::f64::consts::PI);
        (theta0, Box::new(random_heading(rng)))
    })
    .ok_or_else(|| SimError::BadParameter {
        name: "scenario.workspace".into(),
        value: ws.x[1] - ws.x[0],
        reason: "no random rope shape of this length fits the workspace".into(),
    })
}

/// Reads a polyline file: one point per line, `x y z` (metres, `base_footprint`), separated
/// by spaces, tabs or commas; `#` starts a comment; blank lines are skipped.
///
/// # Errors
/// [`SimError::File`] if it cannot be read, [`SimError::Parse`] naming the line of a bad
/// point, [`SimError::TooFewPoints`] for fewer than 2 points.
pub fn read_polyline(path: impl AsRef<Path>) -> Result<Vec<[f64; 3]>, SimError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| SimError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_polyline(&text, &path.display().to_string())
}

/// Parses polyline text (see [`read_polyline`]); `name` is used in error messages.
///
/// # Errors
/// As [`read_polyline`].
///
/// # Example
/// ```
/// use lfd_sim::scenario::parse_polyline;
/// let p = parse_polyline("# rope\n0.6 0 0.755\n0.9, 0.1, 0.755\n", "<input>").unwrap();
/// assert_eq!(p.len(), 2);
/// assert!(parse_polyline("0.6 0\n", "<input>").is_err());
/// ```
pub fn parse_polyline(text: &str, name: &str) -> Result<Vec<[f64; 3]>, SimError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let fields: Vec<&str> = body
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let bad = |message: String| SimError::Parse {
            path: name.to_string(),
            line: k + 1,
            message,
        };
        if fields.len() != 3 {
            return Err(bad(format!(
                "expected 3 numbers (x y z), found {} field(s)",
                fields.len()
            )));
        }
        let mut p = [0.0; 3];
        for (c, f) in fields.iter().enumerate() {
            p[c] = f
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("{f:?} is not a finite number")))?;
        }
        out.push(p);
    }
    if out.len() < 2 {
        return Err(SimError::TooFewPoints {
            what: "polyline file",
            got: out.len(),
            need: 2,
        });
    }
    Ok(out)
}

/// Parameters of the perturbation (paper §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Drag distance d_pert (m).
    pub distance: f64,
    /// Number of points dragged (the paper: 5).
    pub points: usize,
    /// Seconds the drag takes.
    pub drag_time: f64,
    /// Seconds of settling afterwards.
    pub settle_time: f64,
    /// A drag ends at least this far in from the table top's edges (m), as a person
    /// perturbing the rope for a trial keeps it on the table; negative: drags may leave it.
    pub table_margin: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            distance: 0.05,
            points: 5,
            drag_time: 0.5,
            settle_time: 1.0,
            table_margin: 0.03,
        }
    }
}

/// Applies the perturbation: `points` nodes uniformly spaced along the rope (at the centres of
/// equal parts) are each dragged by `distance` in a random horizontal direction (drawn from
/// `seed`), one after the other, each over `drag_time` (held as a moving pin), then the rope
/// is left to settle for `settle_time`.
///
/// With the table present (and `table_margin` ≥ 0) the rope stays on the table, as a person
/// perturbing it for a trial keeps it there: a drag whose end would lie outside the table top
/// less `table_margin` takes another random direction (after 64 draws, the direction towards
/// the table's centre), and where the settled rope still hangs over an edge the perturbation
/// starts again from the rope as it was, with every direction drawn anew (up to 16 times; the
/// last is kept). The redraws come from a generator of their own, so a perturbation that
/// stays on the table is the same as without the rule. Why: start layouts lie as near as 2 cm
/// to the table's near edge, and a 10 cm drag towards the robot left the rope hanging over
/// it; it slid to the floor before the robot first looked (tuning layouts 501–530 at d_pert
/// 10 cm: 12 of 30 trials).
///
/// # Returns
/// The drags, in order.
///
/// # Errors
/// [`SimError::BadParameter`] for a negative or non-finite distance or time, or zero points.
pub fn perturb(world: &mut World, pert: &Perturbation, seed: u64) -> Result<Vec<Drag>, SimError> {
    for (name, v) in [
        ("perturbation.distance", pert.distance),
        ("perturbation.drag_time", pert.drag_time),
        ("perturbation.settle_time", pert.settle_time),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimError::BadParameter {
                name: name.into(),
                value: v,
                reason: "must be finite and ≥ 0".into(),
            });
        }
    }
    let nodes = world.rope.x.len();
    if pert.points == 0 || pert.points > nodes {
        return Err(SimError::BadParameter {
            name: "perturbation.points".into(),
            value: pert.points as f64,
            reason: format!("must be in 1..={nodes}"),
        });
    }
    let mut rng = Rng::seed_from_u64(seed);
    let picks: Vec<(usize, f64)> = (0..pert.points)
        .map(|k| {
            let i = (((k as f64 + 0.5) / pert.points as f64) * (nodes - 1) as f64).round() as usize;
            (i, rng.uniform_range(0.0, 2.0 * std::f64::consts::PI))
        })
        .collect();
    let keep_on = world.table_enabled && pert.table_margin >= 0.0;
    let start_world = world.clone();
    let mut out = Vec::new();
    for attempt in 0..PERTURB_ATTEMPTS {
        if attempt > 0 {
            *world = start_world.clone();
        }
        out = drag_and_settle(world, pert, &picks, seed, attempt);
        if !keep_on || rope_on_table(world) {
            break;
        }
    }
    Ok(out)
}

/// How many times [`perturb`] draws the drags' directions anew before it keeps a rope that
/// did not stay on the table.
const PERTURB_ATTEMPTS: u64 = 16;

/// Whether every node of the rope lies on the table top (above it, within its edges).
fn rope_on_table(world: &World) -> bool {
    let t = &world.table;
    let r = world.rope.params.radius;
    world.rope.x.iter().all(|p| {
        p.z >= t.top + 0.5 * r && p.x >= t.x[0] && p.x <= t.x[1] && p.y >= t.y[0] && p.y <= t.y[1]
    })
}

/// One attempt of [`perturb`]: the drags of `picks` (attempt 0: in their drawn directions),
/// then settling.
fn drag_and_settle(
    world: &mut World,
    pert: &Perturbation,
    picks: &[(usize, f64)],
    seed: u64,
    attempt: u64,
) -> Vec<Drag> {
    let dt = 0.01;
    let steps = ((pert.drag_time / dt).round() as usize).max(1);
    let mut out = Vec::with_capacity(picks.len());
    let mut rng = Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15_u64.wrapping_mul(attempt + 1));
    // One point after the other, as a hand would: a single moving pin never over-constrains
    // the inextensible rope.
    for &(i, phi) in picks {
        let start = world.rope.x[i];
        let phi = if attempt == 0 {
            phi
        } else {
            rng.uniform_range(0.0, 2.0 * std::f64::consts::PI)
        };
        let phi = on_table_direction(world, pert, start, phi, &mut rng);
        let was = world.rope.pinned[i];
        world.rope.pinned[i] = true;
        let dir = Vector3::new(phi.cos(), phi.sin(), 0.0);
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let t = t * t * (3.0 - 2.0 * t);
            world.rope.x[i] = start + dir * (pert.distance * t);
            world.step(dt);
        }
        world.rope.pinned[i] = was;
        out.push(Drag {
            node: i,
            direction: phi,
            moved: world.rope.x[i] - start,
        });
    }
    let settle = (pert.settle_time / dt).round() as usize;
    for _ in 0..settle {
        world.step(dt);
    }
    out
}

/// `phi`, or where a drag by `pert.distance` from `start` along it would end off the table
/// top less `pert.table_margin`, another direction that stays on (see [`perturb`]).
fn on_table_direction(
    world: &World,
    pert: &Perturbation,
    start: Vector3<f64>,
    phi: f64,
    rng: &mut Rng,
) -> f64 {
    let t = &world.table;
    let m = pert.table_margin;
    if !world.table_enabled || m < 0.0 {
        return phi;
    }
    let on = |phi: f64| {
        let (x, y) = (
            start.x + pert.distance * phi.cos(),
            start.y + pert.distance * phi.sin(),
        );
        x >= t.x[0] + m && x <= t.x[1] - m && y >= t.y[0] + m && y <= t.y[1] - m
    };
    if on(phi) {
        return phi;
    }
    for _ in 0..64 {
        let phi = rng.uniform_range(0.0, 2.0 * std::f64::consts::PI);
        if on(phi) {
            return phi;
        }
    }
    let (cx, cy) = (0.5 * (t.x[0] + t.x[1]), 0.5 * (t.y[0] + t.y[1]));
    (cy - start.y).atan2(cx - start.x)
}

/// One drag of [`perturb`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drag {
    /// The node dragged.
    pub node: usize,
    /// Direction (radians from +x).
    pub direction: f64,
    /// How far it moved during its drag (m, world frame).
    pub moved: Vector3<f64>,
}
