//! A uniform hash grid over a small point set, for radius neighbourhoods (isolated-point
//! filter, Euclidean clustering).

use std::collections::HashMap;

/// Points bucketed into cubes of side `cell`.
pub(crate) struct Grid<'a> {
    points: &'a [[f64; 3]],
    cell: f64,
    buckets: HashMap<[i64; 3], Vec<usize>>,
}

impl<'a> Grid<'a> {
    /// Buckets `points` (finite) into cubes of side `cell` (> 0).
    pub(crate) fn new(points: &'a [[f64; 3]], cell: f64) -> Self {
        let mut buckets: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            buckets.entry(Self::key(p, cell)).or_default().push(i);
        }
        Self {
            points,
            cell,
            buckets,
        }
    }

    fn key(p: &[f64; 3], cell: f64) -> [i64; 3] {
        p.map(|c| (c / cell).floor() as i64)
    }

    /// Calls `visit(j)` for every point `j != i` within `radius` (≤ the cell size) of point
    /// `i`, in increasing order of the bucket scan (deterministic).
    pub(crate) fn neighbours(&self, i: usize, radius: f64, mut visit: impl FnMut(usize)) {
        let p = self.points[i];
        let k = Self::key(&p, self.cell);
        let r2 = radius * radius;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(b) = self.buckets.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    for &j in b {
                        if j == i {
                            continue;
                        }
                        let q = self.points[j];
                        let d2 =
                            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                        if d2 <= r2 {
                            visit(j);
                        }
                    }
                }
            }
        }
    }
}
