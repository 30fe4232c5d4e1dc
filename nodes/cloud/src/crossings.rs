//! Crossings of a rope seen from above: where one strand lies on another.
//!
//! A camera above a rope on a table sees one layer almost everywhere: the top of the rope, one
//! diameter above the table. Where the rope crosses itself, it sees the upper strand a further
//! diameter higher. [`count_crossings`] counts the clusters of such raised points. A knot's
//! diagram has a fixed number of crossings (an overhand knot 3, a figure-eight 4), and a loop
//! that was never threaded shows fewer. So the count tells apart ropes that the registration
//! cost, which compares shapes, does not.
//!
//! # Example
//! ```
//! use lfd_cloud::crossings::{count_crossings, CrossingParams};
//! // A rope along y on a table (top at z 0.76), and a second strand across it 1 cm higher.
//! let mut cloud: Vec<[f64; 3]> = (0..100).map(|i| [0.6, -0.5 + 0.01 * i as f64, 0.76]).collect();
//! cloud.extend((0..10).map(|i| [0.55 + 0.01 * i as f64, 0.0, 0.77]));
//! assert_eq!(count_crossings(&cloud, &CrossingParams::default()), 1);
//! ```

/// Settings of [`count_crossings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingParams {
    /// Height above the rope's usual top (the median height of the cloud) from which a point
    /// lies on an upper strand (m); about the rope's diameter, less its sag.
    pub rise: f64,
    /// Longest link between two raised points of one crossing (m).
    pub link: f64,
    /// Fewest raised points that make a crossing.
    pub min_points: usize,
}

impl Default for CrossingParams {
    fn default() -> Self {
        Self {
            rise: 0.006,
            link: 0.02,
            min_points: 2,
        }
    }
}

/// The number of crossings in `cloud` (see the module doc). Points that are not finite are
/// ignored; an empty cloud has none.
pub fn count_crossings(cloud: &[[f64; 3]], params: &CrossingParams) -> usize {
    let mut z: Vec<f64> = cloud
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .map(|p| p[2])
        .collect();
    if z.is_empty() {
        return 0;
    }
    z.sort_by(f64::total_cmp);
    let base = z[z.len() / 2];
    let raised: Vec<[f64; 3]> = cloud
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()) && p[2] > base + params.rise)
        .copied()
        .collect();
    // Single-link clusters, by a flood fill.
    let mut cluster = vec![usize::MAX; raised.len()];
    let mut sizes = Vec::new();
    for seed in 0..raised.len() {
        if cluster[seed] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        cluster[seed] = id;
        let mut stack = vec![seed];
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            for j in 0..raised.len() {
                if cluster[j] == usize::MAX && dist(&raised[i], &raised[j]) < params.link {
                    cluster[j] = id;
                    stack.push(j);
                }
            }
        }
        sizes.push(size);
    }
    sizes.iter().filter(|&&s| s >= params.min_points).count()
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rope along y at the table's rope height, and strands across it 1 cm higher at `ys`.
    fn rope(ys: &[f64]) -> Vec<[f64; 3]> {
        let mut cloud: Vec<[f64; 3]> = (0..100)
            .map(|i| [0.6, -0.5 + 0.01 * i as f64, 0.76])
            .collect();
        for y in ys {
            cloud.extend((0..8).map(|i| [0.56 + 0.01 * i as f64, *y, 0.77]));
        }
        cloud
    }

    #[test]
    fn each_strand_laid_across_is_one_crossing() {
        let p = CrossingParams::default();
        assert_eq!(count_crossings(&rope(&[]), &p), 0);
        assert_eq!(count_crossings(&rope(&[0.0]), &p), 1);
        assert_eq!(count_crossings(&rope(&[-0.3, 0.0, 0.3]), &p), 3);
        // Two strands 1.5 cm apart are one cluster: a knot pulled tight.
        assert_eq!(count_crossings(&rope(&[0.0, 0.015]), &p), 1);
    }

    #[test]
    fn a_lone_raised_point_and_points_that_are_not_finite_are_not_crossings() {
        let p = CrossingParams::default();
        let mut cloud = rope(&[0.0]);
        cloud.push([0.6, 0.3, 0.775]);
        cloud.push([f64::NAN, 0.0, 0.9]);
        cloud.push([0.6, 0.2, f64::INFINITY]);
        assert_eq!(count_crossings(&cloud, &p), 1);
        assert_eq!(count_crossings(&[], &p), 0);
        // Raised by less than `rise`: the same layer.
        let low: Vec<[f64; 3]> = rope(&[0.0])
            .into_iter()
            .map(|q| if q[2] > 0.765 { [q[0], q[1], 0.764] } else { q })
            .collect();
        assert_eq!(count_crossings(&low, &p), 0);
    }
}
