//! The synthetic rope itself: a smooth random centreline, points sampled on its surface, sensor
//! noise, and small vector helpers.

#[allow(unused_imports)]
use super::*;

/// The rope's centre line at `n_dense` samples equally spaced in arc length (gen_rope's
/// `rope_centerline`).
pub(super) fn rope_centerline(rng: &mut Rng, n_dense: usize, length: f64) -> Vec<[f64; 3]> {
    let ds = if n_dense > 1 {
        length / (n_dense - 1) as f64
    } else {
        length
    };
    let s = |i: usize| i as f64 * ds;

    let mut kappa = vec![0.0; n_dense];
    let bends = rng.int_range(2, 5);
    for _ in 0..bends {
        let centre = rng.uniform_range(0.1, 0.9) * length;
        let width = rng.uniform_range(0.03, 0.08);
        let turn = rng.uniform_range(45.0, 150.0).to_radians() * rng.sign();
        let peak = turn / (width * TAU.sqrt());
        for (i, k) in kappa.iter_mut().enumerate() {
            let u = s(i) - centre;
            *k += peak * (-u * u / (2.0 * width * width)).exp();
        }
    }

    let mut heading = rng.uniform_range(0.0, TAU);
    let mut xy = Vec::with_capacity(n_dense);
    let (mut x, mut y) = (0.0, 0.0);
    for k in &kappa {
        heading += k * ds;
        x += heading.cos() * ds;
        y += heading.sin() * ds;
        xy.push([x, y]);
    }
    let count = n_dense.max(1) as f64;
    let mean_x = xy.iter().map(|p| p[0]).sum::<f64>() / count;
    let mean_y = xy.iter().map(|p| p[1]).sum::<f64>() / count;
    for p in &mut xy {
        p[0] += 0.6 - mean_x;
        p[1] -= mean_y;
    }

    // Lift the later strand where the rope crosses itself, comparing with every 4th earlier
    // sample more than 5 cm back along the rope.
    let rest = TABLE_Z + ROPE_RADIUS;
    let mut z = vec![rest; n_dense];
    let step = ((0.05 / ds) as usize).max(1);
    let crossing2 = 0.012 * 0.012;
    for i in 0..n_dense {
        let Some(j_end) = i.checked_sub(step).filter(|&j| j > 0) else {
            continue;
        };
        let mut best = (f64::INFINITY, 0);
        for j in (0..j_end).step_by(4) {
            let d2 = (xy[j][0] - xy[i][0]).powi(2) + (xy[j][1] - xy[i][1]).powi(2);
            if d2 < best.0 {
                best = (d2, j);
            }
        }
        if best.0 < crossing2 {
            z[i] = z[i].max(z[best.1] + 2.0 * ROPE_RADIUS);
        }
    }

    // Smooth the heights so a lifted part is a bump, not a step: a Gaussian kernel of 61 taps
    // (±3σ), the ends padded with their edge values.
    let half = 30usize;
    let taps: Vec<f64> = (0..=2 * half)
        .map(|t| {
            let u = -3.0 + 6.0 * t as f64 / (2 * half) as f64;
            (-u * u / 2.0).exp()
        })
        .collect();
    let total: f64 = taps.iter().sum();
    let padded = |i: isize| z[i.clamp(0, n_dense as isize - 1) as usize];
    let smoothed: Vec<f64> = (0..n_dense as isize)
        .map(|i| {
            let v: f64 = taps
                .iter()
                .enumerate()
                .map(|(t, w)| w * padded(i + t as isize - half as isize))
                .sum();
            (v / total).max(rest)
        })
        .collect();

    xy.iter()
        .zip(smoothed)
        .map(|(p, z)| [p[0], p[1], z])
        .collect()
}

/// `n` points equally spaced along `centerline`, each moved across the rope by
/// U(−radius, radius) and up onto its top surface (gen_rope's `sample_rope`).
pub(super) fn sample_rope(
    rng: &mut Rng,
    centerline: &[[f64; 3]],
    n: usize,
    radius: f64,
) -> Vec<[f64; 3]> {
    let m = centerline.len();
    if m == 0 {
        return Vec::new();
    }
    let last = (m - 1) as f64;
    let indices: Vec<usize> = (0..n)
        .map(|i| {
            if n == 1 {
                0
            } else if i == n - 1 {
                m - 1
            } else {
                (i as f64 * last / (n - 1) as f64).round_ties_even() as usize
            }
        })
        .collect();
    indices
        .iter()
        .map(|&i| {
            // numpy.gradient: central differences inside, one-sided at the ends.
            let (a, b, h) = match i {
                _ if m == 1 => (0, 0, 1.0),
                0 => (0, 1, 1.0),
                _ if i == m - 1 => (m - 2, m - 1, 1.0),
                _ => (i - 1, i + 1, 2.0),
            };
            let tx = (centerline[b][0] - centerline[a][0]) / h;
            let ty = (centerline[b][1] - centerline[a][1]) / h;
            let len = tx.hypot(ty);
            let (tx, ty) = if len > 0.0 {
                (tx / len, ty / len)
            } else {
                (1.0, 0.0)
            };
            let offset = rng.uniform_range(-radius, radius);
            let p = centerline[i];
            [
                p[0] - ty * offset,
                p[1] + tx * offset,
                p[2] + (radius * radius - offset * offset).max(0.0).sqrt(),
            ]
        })
        .collect()
}

pub(super) fn add_noise(rng: &mut Rng, points: &[[f64; 3]], sigma: f64) -> Vec<[f64; 3]> {
    points
        .iter()
        .map(|p| p.map(|v| v + sigma * rng.normal()))
        .collect()
}

/// `round(fraction · n)` (ties to even, like Python), negative and NaN fractions giving 0.
pub(super) fn fraction_of(fraction: f64, n: usize) -> usize {
    (fraction * n as f64).round_ties_even().max(0.0) as usize
}

pub(super) fn mean(points: &[[f64; 3]]) -> [f64; 3] {
    PointCloud::new(points.to_vec())
        .centroid()
        .unwrap_or([0.0; 3])
}

pub(super) fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum()
}

pub(super) fn norm(v: &[f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
