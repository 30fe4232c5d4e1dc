//! Isolated-point removal (PCL's `RadiusOutlierRemoval`): specks of rope colour elsewhere on
//! the table, sensor speckle at depth edges.

use crate::grid::Grid;

/// Keeps the points that have at least `min_neighbors` other points within `radius`.
///
/// # Arguments
/// * `points` — finite points.
/// * `radius` — metres; 0 keeps everything.
/// * `min_neighbors` — how many neighbours a point needs to stay.
///
/// # Returns
/// The kept points, in input order.
///
/// # Example
/// ```
/// let mut pts: Vec<[f64; 3]> = (0..10).map(|i| [i as f64 * 0.01, 0.0, 0.0]).collect();
/// pts.push([0.5, 0.5, 0.0]); // a lone speck
/// let kept = lfd_perception::remove_isolated(&pts, 0.025, 2);
/// assert_eq!(kept.len(), 10);
/// ```
pub fn remove_isolated(points: &[[f64; 3]], radius: f64, min_neighbors: usize) -> Vec<[f64; 3]> {
    if radius <= 0.0 || min_neighbors == 0 {
        return points.to_vec();
    }
    let grid = Grid::new(points, radius);
    (0..points.len())
        .filter(|&i| {
            let mut n = 0;
            grid.neighbours(i, radius, |_| n += 1);
            n >= min_neighbors
        })
        .map(|i| points[i])
        .collect()
}
