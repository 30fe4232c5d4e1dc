//! The rope: parameters and state of the discrete elastic rod that the XPBD solver
//! ([`crate::world`]) steps. Nodes `x[0] … x[n]` joined by `n` segments of equal rest length;
//! each segment is a capsule of the rope's radius.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::geometry::segment_distance;

/// Physical and numerical parameters of the rope (`config/sim.yaml`, `rope.*`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RopeParams {
    /// Number of segments (nodes = segments + 1).
    pub segments: usize,
    /// Total rest length (m).
    pub length: f64,
    /// Radius of the rope (m).
    pub radius: f64,
    /// Mass per metre (kg/m).
    pub mass_per_length: f64,
    /// Bending stiffness EI (N·m²) of the second-difference bending constraint.
    pub bending_stiffness: f64,
    /// Coulomb friction coefficient rope–rope.
    pub self_friction: f64,
    /// Coulomb friction coefficient rope–table and rope–robot.
    pub contact_friction: f64,
    /// Velocity damping rate (1/s): v ← v·exp(−damping·dt).
    pub damping: f64,
}

impl Default for RopeParams {
    /// The prototype's rope — 80 segments of a 1 m rope, radius 5 mm, μ = 0.5 — with
    /// EI = 3e-5 N·m² rather than the prototype's 5e-4: a rope lying on a table should stay
    /// where it is laid, as a cotton rope does. At 0.05 kg/m the gravity bending length
    /// (EI/ρg)^⅓ is 3.9 cm at 3e-5 (10 cm at 5e-4): at 5e-4 and 2e-4 loops laid on the table
    /// spring open, and at 1e-4 and 5e-5 a tail laid beside a strand springs away from it when
    /// the strand is draped over its tip, so the simulated demonstrator's knot (draped and
    /// threaded from above) ties at 3e-5 only (`offline_replay --bending`).
    fn default() -> Self {
        Self {
            segments: 80,
            length: 1.0,
            radius: 0.005,
            mass_per_length: 0.05,
            bending_stiffness: 3e-5,
            self_friction: 0.5,
            contact_friction: 0.5,
            damping: 1.0,
        }
    }
}

impl RopeParams {
    /// Rest length of one segment.
    pub fn segment_length(&self) -> f64 {
        self.length / self.segments as f64
    }

    /// Mass of one node (the rope's mass shared equally).
    pub fn node_mass(&self) -> f64 {
        self.mass_per_length * self.length / (self.segments + 1) as f64
    }

    /// Checks every value is in range.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] naming the first bad value.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(SimError::BadParameter {
                name: format!("rope.{name}"),
                value,
                reason: reason.to_string(),
            })
        };
        if !(4..=1000).contains(&self.segments) {
            return bad("segments", self.segments as f64, "must be in 4..=1000");
        }
        for (name, v) in [
            ("length", self.length),
            ("radius", self.radius),
            ("mass_per_length", self.mass_per_length),
            ("bending_stiffness", self.bending_stiffness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "must be finite and > 0");
            }
        }
        for (name, v) in [
            ("self_friction", self.self_friction),
            ("contact_friction", self.contact_friction),
            ("damping", self.damping),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and ≥ 0");
            }
        }
        if self.segment_length() < self.radius {
            return bad(
                "segments",
                self.segments as f64,
                "segments must be at least one radius long (length / segments ≥ radius)",
            );
        }
        Ok(())
    }
}

/// The rope's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Rope {
    /// Parameters.
    pub params: RopeParams,
    /// Node positions (m), `segments + 1` of them.
    pub x: Vec<Vector3<f64>>,
    /// Node velocities (m/s).
    pub v: Vec<Vector3<f64>>,
    /// Pinned nodes (infinite mass, held in place), by index.
    pub pinned: Vec<bool>,
}

impl Rope {
    /// A rope at rest along the polyline `shape`, resampled to the parameters' node count by
    /// arc length and scaled to the rope's length if the polyline's length differs (the shape
    /// is kept, its first point fixed).
    ///
    /// # Errors
    /// Invalid parameters, fewer than 2 points, a non-finite point, or a zero-length polyline.
    ///
    /// # Example
    /// ```
    /// use lfd_sim::rope::{Rope, RopeParams};
    /// let rope = Rope::from_polyline(RopeParams::default(), &[[0.0, 0.0, 0.8], [1.0, 0.0, 0.8]]).unwrap();
    /// assert_eq!(rope.x.len(), 81);
    /// assert!(rope.max_stretch() < 1e-12);
    /// ```
    pub fn from_polyline(params: RopeParams, shape: &[[f64; 3]]) -> Result<Self, SimError> {
        params.validate()?;
        if shape.len() < 2 {
            return Err(SimError::TooFewPoints {
                what: "rope polyline",
                got: shape.len(),
                need: 2,
            });
        }
        if let Some((i, p)) = shape
            .iter()
            .enumerate()
            .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
        {
            return Err(SimError::NonFinite {
                what: "rope polyline point",
                index: i,
                value: *p,
            });
        }
        let pts: Vec<Vector3<f64>> = shape.iter().map(|p| Vector3::from(*p)).collect();
        let x = resample_equal_chords(&pts, params.segments, params.segment_length())?;
        let n = x.len();
        Ok(Self {
            params,
            x,
            v: vec![Vector3::zeros(); n],
            pinned: vec![false; n],
        })
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.x.len()
    }

    /// The centerline as plain arrays.
    pub fn centerline(&self) -> Vec<[f64; 3]> {
        self.x.iter().map(|p| [p.x, p.y, p.z]).collect()
    }

    /// Largest relative stretch |ℓᵢ − ℓ| / ℓ over the segments.
    pub fn max_stretch(&self) -> f64 {
        let l = self.params.segment_length();
        self.x
            .windows(2)
            .map(|w| ((w[1] - w[0]).norm() - l).abs() / l)
            .fold(0.0, f64::max)
    }

    /// Total length of the centerline now.
    pub fn current_length(&self) -> f64 {
        self.x.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Smallest distance between the axes of two segments that are not neighbours (|i − j| ≥
    /// 2), i.e. of segments the self-collision keeps apart; compare with the diameter.
    pub fn min_nonneighbour_distance(&self) -> f64 {
        let n = self.x.len() - 1;
        let mut best = f64::INFINITY;
        let reach = self.params.segment_length() + 2.0 * self.params.radius;
        for i in 0..n {
            let mi = (self.x[i] + self.x[i + 1]) * 0.5;
            for j in (i + 2)..n {
                let mj = (self.x[j] + self.x[j + 1]) * 0.5;
                if (mi - mj).norm() > reach + best.min(1.0) {
                    continue;
                }
                let d = segment_distance(&self.x[i], &self.x[i + 1], &self.x[j], &self.x[j + 1]);
                best = best.min(d);
            }
        }
        best
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.params.node_mass() * self.v.iter().map(|v| v.norm_squared()).sum::<f64>()
    }
}

/// Walks along the polyline placing `segments + 1` nodes with consecutive chords of length
/// `chord` (scaled so the nodes span the polyline's arc length if it differs from
/// `segments · chord`, then rescaled about the first point).
fn resample_equal_chords(
    pts: &[Vector3<f64>],
    segments: usize,
    chord: f64,
) -> Result<Vec<Vector3<f64>>, SimError> {
    let mut cum = vec![0.0];
    for w in pts.windows(2) {
        cum.push(cum[cum.len() - 1] + (w[1] - w[0]).norm());
    }
    let total = cum[cum.len() - 1];
    if total.is_nan() || total <= 1e-9 {
        return Err(SimError::TooFewPoints {
            what: "rope polyline (distinct points)",
            got: 1,
            need: 2,
        });
    }
    let at = |s: f64| -> Vector3<f64> {
        let k = cum.partition_point(|&c| c <= s).clamp(1, pts.len() - 1);
        let seg = cum[k] - cum[k - 1];
        let t = if seg > 0.0 {
            ((s - cum[k - 1]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        pts[k - 1] + (pts[k] - pts[k - 1]) * t
    };
    let raw: Vec<Vector3<f64>> = (0..=segments)
        .map(|i| at(total * i as f64 / segments as f64))
        .collect();
    // Make every chord exactly `chord` long by walking along the resampled directions.
    let mut out = Vec::with_capacity(raw.len());
    out.push(raw[0]);
    for i in 1..raw.len() {
        let d = raw[i] - raw[i - 1];
        let dir = if d.norm() > 1e-12 {
            d.normalize()
        } else {
            Vector3::x()
        };
        let prev = out[i - 1];
        out.push(prev + dir * chord);
    }
    Ok(out)
}
