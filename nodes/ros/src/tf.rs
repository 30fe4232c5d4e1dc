//! A TF buffer (tf2's `BufferCore` semantics): static and time-stamped dynamic transforms,
//! lookup between any two frames of the tree at a time, interpolating dynamic transforms
//! (linear in translation, slerp in rotation), with clear errors for unknown frames,
//! disconnected trees and extrapolation.

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Isometry3, Translation3};
use thiserror::Error;

/// Time in nanoseconds since the epoch (ROS time).
pub type Nanos = i64;

/// A failed lookup.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TfError {
    /// No transform mentions this frame.
    #[error("frame \"{0}\" does not exist in the TF tree")]
    UnknownFrame(String),
    /// Both frames exist but are in different trees.
    #[error("frames \"{0}\" and \"{1}\" are not connected in the TF tree")]
    NotConnected(String, String),
    /// The requested time is outside the buffered data of one link of the chain.
    #[error(
        "lookup would require extrapolation {direction} for \"{child}\" (parent \"{parent}\"): requested t = {requested:.6} s, data from {earliest:.6} s to {latest:.6} s"
    )]
    Extrapolation {
        /// Child frame of the link.
        child: String,
        /// Its parent.
        parent: String,
        /// "into the past" or "into the future".
        direction: &'static str,
        /// Requested time, seconds.
        requested: f64,
        /// Earliest buffered, seconds.
        earliest: f64,
        /// Latest buffered, seconds.
        latest: f64,
    },
    /// A loop in the parent links.
    #[error("the TF tree has a loop through \"{0}\"")]
    Loop(String),
}

#[derive(Debug, Clone)]
enum Link {
    Static {
        parent: String,
        t: Isometry3<f64>,
    },
    Dynamic {
        parent: String,
        samples: BTreeMap<Nanos, Isometry3<f64>>,
    },
}

/// The buffer.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
    cache: Nanos,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(10_000_000_000)
    }
}

fn secs(t: Nanos) -> f64 {
    t as f64 * 1e-9
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let p = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a.rotation.slerp(&b.rotation, s);
    Isometry3::from_parts(Translation3::from(p), r)
}

impl TfBuffer {
    /// An empty buffer keeping `cache` nanoseconds of dynamic history (tf2: 10 s).
    pub fn new(cache: Nanos) -> Self {
        Self {
            links: HashMap::new(),
            cache,
        }
    }

    /// Adds a transform T_parent_child (maps child coordinates to parent coordinates).
    pub fn insert(
        &mut self,
        parent: &str,
        child: &str,
        t: Isometry3<f64>,
        stamp: Nanos,
        is_static: bool,
    ) {
        let (parent, child) = (strip(parent), strip(child));
        if is_static {
            self.links.insert(
                child.to_string(),
                Link::Static {
                    parent: parent.to_string(),
                    t,
                },
            );
            return;
        }
        let link = self
            .links
            .entry(child.to_string())
            .or_insert_with(|| Link::Dynamic {
                parent: parent.to_string(),
                samples: BTreeMap::new(),
            });
        match link {
            Link::Dynamic { parent: p, samples } => {
                if p != parent {
                    // Re-parenting, as tf2 allows: the history of the old parent is dropped.
                    *p = parent.to_string();
                    samples.clear();
                }
                samples.insert(stamp, t);
                let newest = samples.keys().next_back().copied().unwrap_or(stamp);
                while let Some((&oldest, _)) = samples.iter().next() {
                    if newest - oldest > self.cache {
                        samples.remove(&oldest);
                    } else {
                        break;
                    }
                }
            }
            Link::Static { .. } => {
                *link = Link::Dynamic {
                    parent: parent.to_string(),
                    samples: BTreeMap::from([(stamp, t)]),
                };
            }
        }
    }

    /// True if some transform mentions `frame`.
    pub fn has_frame(&self, frame: &str) -> bool {
        let f = strip(frame);
        self.links.contains_key(f)
            || self.links.values().any(|l| match l {
                Link::Static { parent, .. } | Link::Dynamic { parent, .. } => parent == f,
            })
    }

    /// Chain from `frame` up to its root: (child, link) pairs.
    fn chain<'a>(&'a self, frame: &'a str) -> Result<Vec<(&'a str, &'a Link)>, TfError> {
        let mut out = Vec::new();
        let mut cur = frame;
        while let Some(link) = self.links.get(cur) {
            if out.len() > 1000 {
                return Err(TfError::Loop(frame.to_string()));
            }
            out.push((cur, link));
            cur = match link {
                Link::Static { parent, .. } | Link::Dynamic { parent, .. } => parent.as_str(),
            };
        }
        Ok(out)
    }

    fn link_at(child: &str, link: &Link, at: Option<Nanos>) -> Result<Isometry3<f64>, TfError> {
        match link {
            Link::Static { t, .. } => Ok(*t),
            Link::Dynamic { parent, samples } => {
                let (Some((&t0, _)), Some((&t1, last))) =
                    (samples.iter().next(), samples.iter().next_back())
                else {
                    return Err(TfError::UnknownFrame(child.to_string()));
                };
                let t = match at {
                    None => return Ok(*last),
                    Some(t) => t,
                };
                if let Some(exact) = samples.get(&t) {
                    return Ok(*exact);
                }
                if t < t0 || t > t1 {
                    return Err(TfError::Extrapolation {
                        child: child.to_string(),
                        parent: parent.clone(),
                        direction: if t < t0 {
                            "into the past"
                        } else {
                            "into the future"
                        },
                        requested: secs(t),
                        earliest: secs(t0),
                        latest: secs(t1),
                    });
                }
                let (&ta, a) = samples
                    .range(..t)
                    .next_back()
                    .ok_or_else(|| TfError::UnknownFrame(child.to_string()))?;
                let (&tb, b) = samples
                    .range(t..)
                    .next()
                    .ok_or_else(|| TfError::UnknownFrame(child.to_string()))?;
                let s = (t - ta) as f64 / (tb - ta) as f64;
                Ok(interpolate(a, b, s))
            }
        }
    }

    /// The latest time at which every dynamic link between the two frames has data (tf2's
    /// "time 0" lookup); `None` if the chain is static.
    fn latest_common(&self, links: &[(&str, &Link)]) -> Option<Nanos> {
        links
            .iter()
            .filter_map(|(_, l)| match l {
                Link::Dynamic { samples, .. } => samples.keys().next_back().copied(),
                Link::Static { .. } => None,
            })
            .min()
    }

    /// T_target_source at `time` (`None`: the latest time all links have), i.e. the transform
    /// that maps coordinates in `source` to coordinates in `target` (tf2 `lookupTransform`).
    ///
    /// # Errors
    /// Unknown frame, frames not connected, or a time outside a link's buffered interval.
    ///
    /// # Example
    /// ```
    /// use lfd_ros::tf::TfBuffer;
    /// use nalgebra::{Isometry3, Vector3};
    /// let mut tf = TfBuffer::default();
    /// tf.insert("base", "arm", Isometry3::translation(1.0, 0.0, 0.0), 0, true);
    /// let t = tf.lookup("base", "arm", None).unwrap();
    /// assert_eq!(t.translation.vector, Vector3::new(1.0, 0.0, 0.0));
    /// ```
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time: Option<Nanos>,
    ) -> Result<Isometry3<f64>, TfError> {
        let (target, source) = (strip(target), strip(source));
        // As tf2: a frame to itself is the identity, known to the buffer or not (a cloud
        // already in the base frame needs no TF publisher).
        if target == source && !target.is_empty() {
            return Ok(Isometry3::identity());
        }
        for f in [target, source] {
            if !self.has_frame(f) {
                return Err(TfError::UnknownFrame(f.to_string()));
            }
        }
        let up_s = self.chain(source)?;
        let up_t = self.chain(target)?;
        let root_of = |chain: &[(&str, &Link)], start: &str| -> String {
            match chain.last() {
                Some((_, Link::Static { parent, .. } | Link::Dynamic { parent, .. })) => {
                    parent.clone()
                }
                None => start.to_string(),
            }
        };
        if root_of(&up_s, source) != root_of(&up_t, target) {
            return Err(TfError::NotConnected(
                target.to_string(),
                source.to_string(),
            ));
        }
        // Frames on the source's path to the root; cut both chains at the first common frame.
        let names_s: Vec<&str> = std::iter::once(source)
            .chain(up_s.iter().map(|(_, l)| match l {
                Link::Static { parent, .. } | Link::Dynamic { parent, .. } => parent.as_str(),
            }))
            .collect();
        let mut cut_t = up_t.len();
        let mut common = root_of(&up_t, target);
        let names_t: Vec<&str> = std::iter::once(target)
            .chain(up_t.iter().map(|(_, l)| match l {
                Link::Static { parent, .. } | Link::Dynamic { parent, .. } => parent.as_str(),
            }))
            .collect();
        for (i, n) in names_t.iter().enumerate() {
            if names_s.contains(n) {
                cut_t = i;
                common = n.to_string();
                break;
            }
        }
        let cut_s = names_s
            .iter()
            .position(|n| *n == common)
            .unwrap_or(up_s.len());
        let path_s = &up_s[..cut_s];
        let path_t = &up_t[..cut_t];
        let at = match time {
            Some(t) => Some(t),
            None => {
                let all: Vec<(&str, &Link)> = path_s.iter().chain(path_t).copied().collect();
                self.latest_common(&all)
            }
        };
        // T_common_source and T_common_target, then T_target_source = T_common_target⁻¹ T_common_source.
        let mut t_cs = Isometry3::identity();
        for (child, link) in path_s.iter().rev() {
            t_cs *= Self::link_at(child, link, at)?;
        }
        let mut t_ct = Isometry3::identity();
        for (child, link) in path_t.iter().rev() {
            t_ct *= Self::link_at(child, link, at)?;
        }
        Ok(t_ct.inverse() * t_cs)
    }
}

fn strip(frame: &str) -> &str {
    frame.trim_start_matches('/')
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, UnitQuaternion, Vector3};

    const S: Nanos = 1_000_000_000;

    fn iso(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    }

    /// base_footprint → torso (static) → head (dynamic, yaw 0 → 90° over 1 s) → camera
    /// (static); base_footprint → r_gripper (dynamic).
    fn robot() -> TfBuffer {
        let mut tf = TfBuffer::default();
        tf.insert("base_footprint", "torso", iso(0.0, 0.0, 1.0, 0.0), 0, true);
        tf.insert("torso", "head", iso(0.1, 0.0, 0.2, 0.0), 10 * S, false);
        tf.insert(
            "torso",
            "head",
            iso(0.1, 0.0, 0.2, std::f64::consts::FRAC_PI_2),
            11 * S,
            false,
        );
        tf.insert("head", "camera", iso(0.05, 0.0, 0.0, 0.0), 0, true);
        tf.insert(
            "/base_footprint",
            "r_gripper",
            iso(0.6, -0.2, 0.8, 0.0),
            10 * S,
            false,
        );
        tf.insert(
            "base_footprint",
            "r_gripper",
            iso(0.7, -0.2, 0.8, 0.0),
            12 * S,
            false,
        );
        tf
    }

    #[test]
    fn chain_of_static_and_dynamic_matches_hand_computation() {
        let tf = robot();
        // At t = 10.5 s the head yaw is 45°: camera origin in the base frame is
        // torso (0,0,1) + head (0.1,0,0.2) + R(45°)(0.05,0,0).
        let t = tf
            .lookup("base_footprint", "camera", Some(10 * S + S / 2))
            .unwrap();
        let o = t * Point3::origin();
        let c = std::f64::consts::FRAC_1_SQRT_2 * 0.05;
        assert!((o - Point3::new(0.1 + c, c, 1.2)).norm() < 1e-12, "{o}");
        let yaw = t.rotation.euler_angles().2;
        assert!((yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // Gripper in the camera frame at 11 s (gripper at x = 0.65, head yaw 90°):
        // p_cam = R_cam⁻¹ (p_grip − o_cam) with o_cam = (0.1, 0.05, 1.2).
        let t = tf.lookup("camera", "r_gripper", Some(11 * S)).unwrap();
        let p = t * Point3::origin();
        let d = Vector3::new(0.65 - 0.1, -0.2 - 0.05, 0.8 - 1.2);
        let want = Vector3::new(d.y, -d.x, d.z);
        assert!((p.coords - want).norm() < 1e-12, "{p} vs {want}");
        // And the inverse lookup is the inverse.
        let back = tf.lookup("r_gripper", "camera", Some(11 * S)).unwrap();
        assert!(((back * t).to_homogeneous() - nalgebra::Matrix4::identity()).norm() < 1e-12);
    }

    #[test]
    fn latest_common_time_is_used_without_a_time() {
        let tf = robot();
        // Latest common time of head (11 s) and gripper (12 s) is 11 s.
        let t = tf.lookup("camera", "r_gripper", None).unwrap();
        let t11 = tf.lookup("camera", "r_gripper", Some(11 * S)).unwrap();
        assert!((t.to_homogeneous() - t11.to_homogeneous()).norm() < 1e-12);
    }

    /// As tf2: a frame to itself is the identity even with no transform published at all (a
    /// cloud already in base_footprint was refused: "frame base_footprint does not exist").
    #[test]
    fn a_frame_to_itself_is_the_identity_without_any_transform() {
        let empty = TfBuffer::default();
        let t = empty
            .lookup("base_footprint", "/base_footprint", Some(3 * S))
            .unwrap();
        assert_eq!(t, Isometry3::identity());
        assert!(empty.lookup("base_footprint", "odom", None).is_err());
        assert!(empty.lookup("", "", None).is_err());
    }

    #[test]
    fn unknown_frames_and_extrapolation_are_errors() {
        let tf = robot();
        let e = tf.lookup("base_footprint", "l_gripper", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "frame \"l_gripper\" does not exist in the TF tree"
        );
        let e = tf
            .lookup("base_footprint", "camera", Some(9 * S))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("extrapolation into the past for \"head\"")
                && e.to_string()
                    .contains("requested t = 9.000000 s, data from 10.000000 s to 11.000000 s"),
            "{e}"
        );
        let e = tf
            .lookup("base_footprint", "camera", Some(12 * S))
            .unwrap_err();
        assert!(e.to_string().contains("into the future"), "{e}");
        let mut other = robot();
        other.insert("map", "odom", Isometry3::identity(), 0, true);
        let e = other.lookup("map", "camera", None).unwrap_err();
        assert!(matches!(e, TfError::NotConnected(..)), "{e}");
    }

    #[test]
    fn old_samples_leave_the_cache() {
        let mut tf = TfBuffer::new(2 * S);
        for i in 0..10 {
            tf.insert("a", "b", iso(i as f64, 0.0, 0.0, 0.0), i * S, false);
        }
        assert!(tf.lookup("a", "b", Some(8 * S)).is_ok());
        assert!(matches!(
            tf.lookup("a", "b", Some(6 * S)),
            Err(TfError::Extrapolation { .. })
        ));
    }
}
