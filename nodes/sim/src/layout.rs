//! Start layouts a person would lay out on the table: straight, an arc, an S, a U, a loose loop
//! or a random smooth curve, each seeded and within both arms' reach (issue 19: the
//! many-demonstrations regime starts from many states, not one straight rope).
//!
//! Every layout is a heading function θ(s) along the rope's length, integrated into a flat curve
//! on the table, turned and placed at random so that it lies inside [`Workspace::reach`], redrawn
//! while it leaves the region or comes within 2.4 rope radii of itself. Seed k draws kind
//! [`LayoutKind::ALL`]`[k % 6]`, so seeds 0–5 give one of each and every sixth seed the same
//! kind; everything else (the shape's parameters, turn, place) comes from the seed's stream.
//!
//! | kind | θ(s), s ∈ [0, 1] along the rope | drawn |
//! | --- | --- | --- |
//! | straight | θ₀ | θ₀ within 0.35 rad of across the table (±y) |
//! | arc | θ₀ + T (s − ½) | total turn \|T\| ∈ [0.8, 2.0] rad |
//! | S | θ₀ + A sin 2πs | \|A\| ∈ [0.5, 1.0] rad |
//! | U | θ₀ + T (b(s; 0.35, 0.65) − ½) | \|T\| ∈ [3.0, 3.4] rad: half a turn |
//! | loop | θ₀ + T (b(s; 0.25, 0.75) − ½) | \|T\| ∈ [3.7, 4.0] rad: a loose loop, its ends turned back toward each other without crossing |
//! | random | θ₀ + Σₖ aₖ sin(kπs + φₖ), k = 1..4 | aₖ ~ N(0, (1.2/k)²) ([`crate::scenario::seeded_shape`]'s) |
//!
//! b(s; a, b) rises linearly from 0 at s = a to 1 at s = b (constant curvature between), so a
//! U's and a loop's ends stay straight. (A loop turned further, with straight ends, would bring
//! its ends against each other, and the region is 27 cm deep.)
//!
//! ```
//! use lfd_sim::layout::{layout, LayoutKind};
//! use lfd_sim::scenario::Workspace;
//! use lfd_sim::rope::RopeParams;
//! use lfd_sim::world::TableParams;
//! let l = layout(3, &RopeParams::default(), &TableParams::default(), &Workspace::reach()).unwrap();
//! assert_eq!(l.kind, LayoutKind::U);
//! assert_eq!(l.shape.len(), 81);
//! assert!((3.0..=3.4).contains(&l.turn().abs()));
//! ```

use std::f64::consts::PI;

use lfd_cloud::rng::Rng;
use nalgebra::Vector3;

use crate::error::SimError;
use crate::geometry::segment_distance;
use crate::rope::RopeParams;
use crate::scenario::Workspace;
use crate::world::TableParams;

/// The kinds of layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LayoutKind {
    /// Straight, across the table.
    Straight,
    /// A constant-curvature arc.
    Arc,
    /// An S: one wave.
    S,
    /// A U: half a turn in the middle.
    U,
    /// A loose loop: two thirds of a turn, not crossing itself.
    Loop,
    /// A random smooth curve.
    Random,
}

impl LayoutKind {
    /// Every kind, in seed order.
    pub const ALL: [LayoutKind; 6] = [
        LayoutKind::Straight,
        LayoutKind::Arc,
        LayoutKind::S,
        LayoutKind::U,
        LayoutKind::Loop,
        LayoutKind::Random,
    ];

    /// The kind seed `seed` draws.
    pub fn of_seed(seed: u64) -> Self {
        Self::ALL[(seed % Self::ALL.len() as u64) as usize]
    }

    /// Its name: `straight`, `arc`, `s`, `u`, `loop`, `random`.
    pub fn name(self) -> &'static str {
        match self {
            LayoutKind::Straight => "straight",
            LayoutKind::Arc => "arc",
            LayoutKind::S => "s",
            LayoutKind::U => "u",
            LayoutKind::Loop => "loop",
            LayoutKind::Random => "random",
        }
    }
}

impl std::fmt::Display for LayoutKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A start layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The seed it was drawn from.
    pub seed: u64,
    /// Its kind.
    pub kind: LayoutKind,
    /// The rope's nodes (segments + 1 points, equal chords, on the table).
    pub shape: Vec<[f64; 3]>,
}

impl Layout {
    /// The rope's total turn from its first segment's heading to its last one's (rad,
    /// counter-clockwise positive).
    pub fn turn(&self) -> f64 {
        let heading = |a: &[f64; 3], b: &[f64; 3]| (b[1] - a[1]).atan2(b[0] - a[0]);
        let mut total = 0.0;
        let mut last: Option<f64> = None;
        for w in self.shape.windows(2) {
            let h = heading(&w[0], &w[1]);
            if let Some(l) = last {
                let mut d = h - l;
                while d > PI {
                    d -= 2.0 * PI;
                }
                while d < -PI {
                    d += 2.0 * PI;
                }
                total += d;
            }
            last = Some(h);
        }
        total
    }
}

/// 0 before `a`, 1 after `b`, linear between: constant curvature over [a, b].
fn ramp(a: f64, b: f64, s: f64) -> f64 {
    ((s - a) / (b - a)).clamp(0.0, 1.0)
}

/// A heading function θ(s) − θ₀, s ∈ [0, 1] along the rope (rad).
pub(crate) type Heading = Box<dyn Fn(f64) -> f64>;

/// The heading function of one draw of `kind`, relative to θ₀.
fn heading(kind: LayoutKind, rng: &mut Rng) -> Heading {
    match kind {
        LayoutKind::Straight => Box::new(|_| 0.0),
        LayoutKind::Arc => {
            let t = rng.sign() * rng.uniform_range(0.8, 2.0);
            Box::new(move |s| t * (s - 0.5))
        }
        LayoutKind::S => {
            let a = rng.sign() * rng.uniform_range(0.5, 1.0);
            Box::new(move |s| a * (2.0 * PI * s).sin())
        }
        LayoutKind::U => {
            let t = rng.sign() * rng.uniform_range(3.0, 3.4);
            Box::new(move |s| t * (ramp(0.35, 0.65, s) - 0.5))
        }
        LayoutKind::Loop => {
            let t = rng.sign() * rng.uniform_range(3.7, 4.0);
            Box::new(move |s| t * (ramp(0.25, 0.75, s) - 0.5))
        }
        LayoutKind::Random => Box::new(random_heading(rng)),
    }
}

/// θ(s) − θ₀ of a random smooth curve: Σₖ aₖ sin(kπs + φₖ), k = 1..4, aₖ ~ N(0, (1.2/k)²).
pub(crate) fn random_heading(rng: &mut Rng) -> impl Fn(f64) -> f64 {
    let terms: Vec<(f64, f64)> = (1..=4)
        .map(|k| {
            (
                rng.normal() * 1.2 / k as f64,
                rng.uniform_range(0.0, 2.0 * PI),
            )
        })
        .collect();
    move |s| {
        terms
            .iter()
            .enumerate()
            .map(|(k, (a, ph))| a * ((k + 1) as f64 * PI * s + ph).sin())
            .sum()
    }
}

/// The flat curve of `segments` chords of length `l` from the origin, at height `z`, with
/// heading `theta0 + dtheta(s)` at each chord's middle.
fn integrate(
    segments: usize,
    l: f64,
    z: f64,
    theta0: f64,
    dtheta: &dyn Fn(f64) -> f64,
) -> Vec<Vector3<f64>> {
    let mut pts = vec![Vector3::new(0.0, 0.0, z)];
    for i in 0..segments {
        let s = (i as f64 + 0.5) / segments as f64;
        let th = theta0 + dtheta(s);
        let last = pts[pts.len() - 1];
        pts.push(last + Vector3::new(th.cos(), th.sin(), 0.0) * l);
    }
    pts
}

/// Moves `pts` to a random place with all of them inside `x` × `y`, or `None` if they do not
/// fit.
fn place(pts: &mut [Vector3<f64>], x: [f64; 2], y: [f64; 2], rng: &mut Rng) -> Option<()> {
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for p in pts.iter() {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    if w > x[1] - x[0] || h > y[1] - y[0] {
        return None;
    }
    let ox = rng.uniform_range(x[0], x[1] - w) - lo.x;
    let oy = rng.uniform_range(y[0], y[1] - h) - lo.y;
    for p in pts.iter_mut() {
        p.x += ox;
        p.y += oy;
    }
    Some(())
}

/// Whether two non-adjacent segments of the polyline `p` come closer than `min_dist`.
fn touches_itself(p: &[Vector3<f64>], min_dist: f64) -> bool {
    let n = p.len() - 1;
    (0..n).any(|i| {
        ((i + 2)..n).any(|j| segment_distance(&p[i], &p[i + 1], &p[j], &p[j + 1]) < min_dist)
    })
}

/// Up to `tries` draws of a flat rope, each `draw(rng)` = (θ₀, θ(s) − θ₀): integrated at the
/// height of `rope` on `table`, placed at random inside `region`, kept if it fits and is clear
/// of itself (2.4 radii). The rope's nodes, or `None` if no draw fitted.
pub(crate) fn first_fitting(
    rng: &mut Rng,
    tries: usize,
    rope: &RopeParams,
    table: &TableParams,
    region: &Workspace,
    draw: &mut dyn FnMut(&mut Rng) -> (f64, Heading),
) -> Option<Vec<[f64; 3]>> {
    let z = table.top + rope.radius;
    for _ in 0..tries {
        let (theta0, dtheta) = draw(rng);
        let mut pts = integrate(rope.segments, rope.segment_length(), z, theta0, &*dtheta);
        if place(&mut pts, region.x, region.y, rng).is_none() {
            continue;
        }
        if touches_itself(&pts, 2.4 * rope.radius) {
            continue;
        }
        return Some(pts.iter().map(|p| [p.x, p.y, p.z]).collect());
    }
    None
}

/// The layout of seed `seed` (see the module doc) for `rope` on `table`, inside `region`
/// ([`Workspace::reach`] for layouts the simulated PR2 can work on).
///
/// # Errors
/// [`SimError::BadParameter`] for a bad rope, or if no draw of the seed's kind fits the region
/// in 500 tries (a region too small for the rope).
pub fn layout(
    seed: u64,
    rope: &RopeParams,
    table: &TableParams,
    region: &Workspace,
) -> Result<Layout, SimError> {
    rope.validate()?;
    let kind = LayoutKind::of_seed(seed);
    let mut rng = Rng::seed_from_u64(seed);
    let shape = first_fitting(&mut rng, 500, rope, table, region, &mut |rng| {
        let dtheta = heading(kind, rng);
        // Across the table (±y), turned a little for a straight rope; any way for the others.
        let theta0 = if kind == LayoutKind::Straight {
            rng.sign() * 0.5 * PI + rng.uniform_range(-0.35, 0.35)
        } else {
            rng.uniform_range(0.0, 2.0 * PI)
        };
        (theta0, dtheta)
    })
    .ok_or_else(|| SimError::BadParameter {
        name: "layout.region".into(),
        value: region.x[1] - region.x[0],
        reason: format!("no {kind} layout of this rope fits the region in 500 draws"),
    })?;
    Ok(Layout { seed, kind, shape })
}
