//! Euclidean clustering (PCL's `EuclideanClusterExtraction`): points closer than a tolerance
//! are connected; a rope seen whole is one cluster, an occluded one a few.

use crate::grid::Grid;

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Splits `points` into clusters of points connected by links shorter than `tolerance`.
///
/// # Returns
/// The clusters as lists of point indices (each ascending), largest first (ties: the cluster
/// with the smallest first index first).
///
/// # Example
/// ```
/// let pts = [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [1.0, 0.0, 0.0]];
/// let c = lfd_perception::euclidean_clusters(&pts, 0.02);
/// assert_eq!(c, vec![vec![0, 1], vec![2]]);
/// ```
pub fn euclidean_clusters(points: &[[f64; 3]], tolerance: f64) -> Vec<Vec<usize>> {
    let grid = Grid::new(points, tolerance);
    let mut parent: Vec<usize> = (0..points.len()).collect();
    for i in 0..points.len() {
        grid.neighbours(i, tolerance, |j| {
            if j > i {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        });
    }
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..points.len() {
        let r = find(&mut parent, i);
        by_root.entry(r).or_default().push(i);
    }
    let mut clusters: Vec<Vec<usize>> = by_root.into_values().collect();
    clusters.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    clusters
}
