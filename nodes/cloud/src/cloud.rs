//! The point cloud type.

use crate::CloudError;

/// An unorganized point cloud: positions in metres, optionally one colour per point.
///
/// Invariant: when `rgb` is `Some`, it has exactly one entry per point. The constructors
/// enforce it; code that edits the public fields must keep it (the PCD writer checks it and
/// returns [`CloudError::Mismatch`] otherwise).
///
/// ```
/// use lfd_cloud::PointCloud;
///
/// let cloud = PointCloud::new(vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
/// assert_eq!(cloud.len(), 2);
/// let bb = cloud.bounding_box().unwrap();
/// assert_eq!(bb.max, [1.0, 2.0, 3.0]);
/// assert_eq!(bb.center(), [0.5, 1.0, 1.5]);
/// assert!(PointCloud::with_rgb(vec![[0.0; 3]], vec![]).is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// Point positions `[x, y, z]` in metres.
    pub points: Vec<[f64; 3]>,
    /// Per-point colours `[r, g, b]`, if the cloud has them.
    pub rgb: Option<Vec<[u8; 3]>>,
}

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Smallest coordinate along each axis.
    pub min: [f64; 3],
    /// Largest coordinate along each axis.
    pub max: [f64; 3],
}

impl Aabb {
    /// The box's size along each axis (`max - min`).
    pub fn extent(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.max[k] - self.min[k])
    }

    /// The box's centre.
    pub fn center(&self) -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (self.min[k] + self.max[k]))
    }

    /// The box grown by `margin` on every side (shrunk if negative).
    pub fn grown(&self, margin: f64) -> Self {
        Self {
            min: self.min.map(|v| v - margin),
            max: self.max.map(|v| v + margin),
        }
    }

    /// The smallest box holding every point; `None` for no points. NaN coordinates are
    /// ignored.
    pub fn of_points(points: &[[f64; 3]]) -> Option<Self> {
        let first = points.first()?;
        let mut bb = Self {
            min: *first,
            max: *first,
        };
        for p in points {
            bb.min = std::array::from_fn(|k| bb.min[k].min(p[k]));
            bb.max = std::array::from_fn(|k| bb.max[k].max(p[k]));
        }
        Some(bb)
    }
}

impl PointCloud {
    /// A cloud of `points` without colour.
    pub fn new(points: Vec<[f64; 3]>) -> Self {
        Self { points, rgb: None }
    }

    /// A cloud of `points` with one colour per point.
    ///
    /// # Errors
    ///
    /// [`CloudError::Mismatch`] if `rgb` and `points` differ in length.
    pub fn with_rgb(points: Vec<[f64; 3]>, rgb: Vec<[u8; 3]>) -> Result<Self, CloudError> {
        if rgb.len() != points.len() {
            return Err(CloudError::Mismatch {
                what: "rgb",
                expected: points.len(),
                found: rgb.len(),
            });
        }
        Ok(Self {
            points,
            rgb: Some(rgb),
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The axis-aligned bounding box of the points; `None` for an empty cloud.
    pub fn bounding_box(&self) -> Option<Aabb> {
        Aabb::of_points(&self.points)
    }

    /// The mean of the points; `None` for an empty cloud.
    pub fn centroid(&self) -> Option<[f64; 3]> {
        if self.points.is_empty() {
            return None;
        }
        let sum = self.points.iter().fold([0.0; 3], |acc, p| {
            std::array::from_fn::<f64, 3, _>(|k| acc[k] + p[k])
        });
        let n = self.points.len() as f64;
        Some(sum.map(|s| s / n))
    }

    /// Checks the invariant that `rgb`, when present, has one entry per point.
    ///
    /// # Errors
    ///
    /// [`CloudError::Mismatch`] if it does not.
    pub fn validate(&self) -> Result<(), CloudError> {
        match &self.rgb {
            Some(rgb) if rgb.len() != self.points.len() => Err(CloudError::Mismatch {
                what: "rgb",
                expected: self.points.len(),
                found: rgb.len(),
            }),
            _ => Ok(()),
        }
    }
}

impl From<Vec<[f64; 3]>> for PointCloud {
    fn from(points: Vec<[f64; 3]>) -> Self {
        Self::new(points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_and_invariant() {
        let c = PointCloud::new(vec![]);
        assert!(c.is_empty());
        assert_eq!(c.bounding_box(), None);
        assert_eq!(c.centroid(), None);

        let c = PointCloud::with_rgb(vec![[1.0, 2.0, 3.0]], vec![[1, 2, 3]]).unwrap();
        assert!(c.validate().is_ok());
        assert_eq!(c.len(), 1);

        let err = PointCloud::with_rgb(vec![[1.0, 2.0, 3.0]], vec![[1, 2, 3], [4, 5, 6]]);
        let msg = err.unwrap_err().to_string();
        assert!(msg.contains("rgb has 2 entries, expected 1"), "{msg}");

        let bad = PointCloud {
            points: vec![[0.0; 3]],
            rgb: Some(vec![]),
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn bounding_box_and_centroid() {
        let c = PointCloud::from(vec![
            [0.0, -1.0, 2.0],
            [2.0, 1.0, 0.0],
            [1.0, 0.0, f64::NAN],
        ]);
        let bb = c.bounding_box().unwrap();
        assert_eq!(bb.min, [0.0, -1.0, 0.0]);
        assert_eq!(bb.max, [2.0, 1.0, 2.0]);
        assert_eq!(bb.extent(), [2.0, 2.0, 2.0]);
        assert_eq!(bb.grown(0.5).min, [-0.5, -1.5, -0.5]);
        let c = PointCloud::new(vec![[0.0, 0.0, 0.0], [2.0, 4.0, 6.0]]);
        assert_eq!(c.centroid(), Some([1.0, 2.0, 3.0]));
    }
}
